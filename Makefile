# armswarm developer commands. `make demo` and `make test` create .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench html docs-images clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/armswarm plan --robot planar5 --scene paper-2 --goal 22 22 --method pso-c --swarm-tol tol --seed 0 --html out/demo.html

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m armswarm.bench.run_all

# pages and screenshots in out/ (tracked docs/*.png change only with `make docs-images`)
html: $(STAMP)
	$(BIN)/python examples/paper_scenes_html.py --out out/paper-html --screenshots out/paper-html

docs-images: $(STAMP)
	$(BIN)/python examples/paper_scenes_html.py --out out/paper-html --screenshots docs

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache

"""Small things users notice: progress when piped, broken pipes, help text, plurals, reprs, file names."""

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

import armswarm as aw
from armswarm.progress import ProgressLines

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "armswarm", *args], capture_output=True, text=True, timeout=120,
                          **kwargs)


def test_progress_lines_say_done_total_rate_and_time_left(capsys):
    lines = ProgressLines(4, "batch", "goal", interval_s=0.0)
    lines.update(1)
    lines.update(1)
    lines.close()
    lines.close()  # once
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("batch: 1/4 goal (25%), ") and "left" in err[0]
    assert err[1].startswith("batch: 2/4 goals (50%), ")
    assert err[2].startswith("batch: 2/4 goals (50%), ") and len(err) == 3


def test_progress_lines_wait_for_their_interval(capsys):
    lines = ProgressLines(1000, "sweep", "run", interval_s=3600)
    for _ in range(999):
        lines.update()
    assert capsys.readouterr().err == ""
    lines.update()
    lines.close()
    assert capsys.readouterr().err.strip().startswith("sweep: 1000/1000 runs (100%)")


def test_a_piped_batch_prints_progress_lines_and_quiet_silences_them(tmp_path):
    (tmp_path / "g.csv").write_text("x,y\n22,22\n20,10\n")
    args = ["batch", "--goals", str(tmp_path / "g.csv"), "--workers", "1"]
    out = run_cli(*args, "--out", str(tmp_path / "a.csv"))
    assert "batch: 2/2 goals (100%)" in out.stderr
    out = run_cli(*args, "--out", str(tmp_path / "b.csv"), "--quiet")
    assert out.stderr == ""


def _all_parsers(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _all_parsers(sub)


def test_help_texts_have_no_raw_rst_markup():
    from armswarm.cli import build_parser

    parsers = list(_all_parsers(build_parser()))
    assert len(parsers) >= 8  # armswarm, plan, bench, bench paper, bench ik, sweep, batch, robots
    for parser in parsers:
        text = parser.format_help()
        assert "`" not in text and ":func:" not in text and ":class:" not in text, parser.prog


def test_a_reader_that_closes_the_pipe_ends_the_command_quietly():
    proc = subprocess.Popen([sys.executable, "-m", "armswarm", "plan", "--goal", "22", "22", "--seed", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # like `| head -0`: gone before the summary is printed
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and "Traceback" not in err and "BrokenPipe" not in err


def test_an_existing_batch_output_is_refused_in_each_context_s_own_words(planar5, tmp_path, capsys):
    from armswarm.batch import BatchGoal, run_batch
    from armswarm.cli import main

    (tmp_path / "g.csv").write_text("x,y\n22,22\n")
    out = tmp_path / "o.csv"
    out.write_text("something\n")
    with pytest.raises(aw.InvalidInputError, match=r"resume it \(resume=True\) or replace it \(overwrite=True\)$"):
        run_batch(planar5, [BatchGoal("a", (22.0, 22.0, 0.0))], out)
    assert main(["batch", "--goals", str(tmp_path / "g.csv"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "already exists; add --resume" in err and "--overwrite to replace it" in err and "=True" not in err
    assert out.read_text() == "something\n"


def test_counts_read_in_the_singular_for_one():
    from armswarm.wording import plural

    assert plural(1, "iteration") == "1 iteration" and plural(0, "iteration") == "0 iterations"
    assert plural(1, "self-collision pair") == "1 self-collision pair" and plural(2, "axis", "axes") == "2 axes"
    res = aw.minimize(lambda X: (X**2).sum(axis=1), [(-5, 5)] * 2, method="de", seed=0, max_iter=1, pop_size=16)
    assert "1 iteration " in res.message and "iterations" not in res.message


def test_printing_a_minimize_result_is_short_and_says_the_outcome():
    res = aw.minimize(lambda X: (X**2).sum(axis=1), [(-5, 5)] * 40, method="de", seed=0, max_iter=30)
    text = repr(res)
    assert str(res) == text and len(text) < 500 and "\n" not in text
    assert text.startswith("OptimizeResult(method='de', success=True") and f"n_evals={res.n_evals}" in text
    assert f"fun={res.fun:.6g}" in text and "population" not in text and "history" not in text
    assert res.population.shape == (60, 40)  # everything is still there


def test_html_outputs_get_their_extension_and_other_suffixes_are_refused(planar5, tmp_path, capsys):
    from armswarm.checks import html_path
    from armswarm.cli import main

    assert html_path(tmp_path / "page") == tmp_path / "page.html"
    assert html_path("a.HTM") == Path("a.HTM") and html_path("out/x.html") == Path("out/x.html")
    with pytest.raises(aw.InvalidInputError, match=r"ends in '\.png'"):
        html_path("plan.png")
    written = aw.plan(planar5, (22, 22), seed=0).save_html(tmp_path / "noext")
    assert written == tmp_path / "noext.html" and written.is_file() and not (tmp_path / "noext").exists()
    assert main(["plan", "--goal", "22", "22", "--html", str(tmp_path / "p.png")]) == 2
    assert "--html is an HTML file" in capsys.readouterr().err and not (tmp_path / "p.png").exists()


def test_make_html_leaves_the_tracked_docs_images_alone():
    makefile = (ROOT / "Makefile").read_text()
    recipe = makefile.split("\nhtml:", 1)[1].split("\n\n", 1)[0]
    assert "examples/paper_scenes_html.py" in recipe and "docs" not in recipe.replace("docs-images", "")
    assert "--screenshots docs" in makefile.split("\ndocs-images:", 1)[1].split("\n\n", 1)[0]


def test_the_tour_s_plan_html_is_ignored_by_git():
    out = subprocess.run(["git", "check-ignore", "-q", "plan.html"], cwd=ROOT)
    if out.returncode == 128:
        pytest.skip("not a git checkout")
    assert out.returncode == 0


def test_the_screenshot_tool_names_the_viz_extra_when_playwright_is_missing(monkeypatch):
    from armswarm.viz.browser import BrowserNotFoundError, chromium

    monkeypatch.setitem(sys.modules, "playwright.sync_api", None)  # import fails as if not installed
    with pytest.raises(BrowserNotFoundError, match=r"pip install 'armswarm\[viz\]'"):
        with chromium():
            pass

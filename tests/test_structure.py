"""The structure the contributor docs promise: light choice names, the planner registry, file and function sizes."""

from __future__ import annotations

import ast
import dataclasses
import pathlib

import numpy as np
import pytest
from import_graph import import_target

import armswarm as aw
from armswarm.choices import PLANNERS, path_planner, register_planner
from armswarm.errors import InvalidInputError

SRC = pathlib.Path(aw.__file__).parent
HEAVY = {"pinocchio", "coal", "numba", "yourdfpy", "meshcat", "trimesh", "toppra", "ompl", "dask", "distributed"}


def _module_file(name: str) -> pathlib.Path | None:
    rel = pathlib.Path(*name.split(".")[1:])
    for candidate in (SRC / rel / "__init__.py", (SRC / rel).with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _top_level_imports(name: str) -> set[str]:
    """What importing module ``name`` imports at once (statements at module level, not inside functions)."""
    file = _module_file(name)
    package = name if file.name == "__init__.py" else name.rsplit(".", 1)[0]
    out: set[str] = set()
    stack = list(ast.parse(file.read_text()).body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.If, ast.Try)):
            stack += [*node.body, *getattr(node, "orelse", []), *getattr(node, "finalbody", []),
                      *(s for h in getattr(node, "handlers", []) for s in h.body)]
        elif isinstance(node, ast.ImportFrom):
            target = import_target(node, package)
            out.add(target)
            out |= {f"{target}.{a.name}" for a in node.names if _module_file(f"{target}.{a.name}") is not None}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return out


def _loaded_by(name: str) -> set[str]:
    """Every module importing ``name`` loads (its packages' ``__init__`` too, but armswarm's own face)."""
    seen: set[str] = set()
    todo = [name]
    while todo:
        module = todo.pop()
        if module in seen or module == "armswarm":  # the package's face is not the module's doing
            continue
        seen.add(module)
        parts = module.split(".")
        if parts[0] != "armswarm" or _module_file(module) is None:
            continue
        parents = [".".join(parts[:k]) for k in range(2, len(parts))]
        todo += [*_top_level_imports(module), *parents]
    return seen


def test_the_settings_value_loads_no_pinocchio_no_planner_and_no_robot():
    loaded = _loaded_by("armswarm.settings")
    assert not {m.split(".")[0] for m in loaded} & HEAVY, sorted(m for m in loaded if m.split(".")[0] in HEAVY)
    assert not {m for m in loaded if m.startswith(("armswarm.path", "armswarm.robot", "armswarm.collision"))}
    assert _loaded_by("armswarm.choices") <= {"armswarm.choices", "armswarm.errors", "__future__", "importlib",
                                              "collections.abc", "dataclasses", "typing", "difflib"}


def test_every_bundled_planner_is_registered_with_its_function():
    assert "armswarm" in PLANNERS and PLANNERS["armswarm"].fast_model_first and PLANNERS["armswarm"].iterations
    assert {f"ompl:{name}" for name in aw.choices.OMPL_PLANNERS} <= set(PLANNERS)
    assert aw.path.ompl_backend.PLANNERS == aw.choices.OMPL_PLANNERS  # the tuple of names it always had
    assert PLANNERS["armswarm"].function() is aw.path.rrt.plan_path
    assert PLANNERS["ompl:BITstar"].function() is aw.path.ompl_backend.plan_path_ompl
    assert PLANNERS["ompl:BITstar"].options == {"planner": "BITstar"} and not PLANNERS["ompl:BITstar"].iterations
    assert aw.path.PLANNERS is PLANNERS


def test_a_registered_planner_is_what_plan_runs_with_the_documented_call(planar5):
    calls = []
    real = PLANNERS["armswarm"].function()

    def wrapped(motion, start, goals, rng, *, max_iter, time_budget_s):
        calls.append((goals.shape, max_iter, time_budget_s, isinstance(rng, np.random.Generator)))
        return real(motion, start, goals, rng, max_iter=max_iter, time_budget_s=time_budget_s)

    register_planner("test:wrapped", wrapped, summary="RRT-Connect, counted")
    try:
        start = np.radians([-67.1, 86.1, 85.7, 74.3, 51.4])  # behind obstacle 1: no straight segment
        p = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=0, path_planner="test:wrapped",
                    path_max_iter=700, path_time_budget_s=9.0, strategy="swarm")
        assert "'test:NAME' with NAME one of wrapped" in aw.choices.planner_choices()
        with pytest.raises(InvalidInputError, match="registered already"):
            register_planner("test:wrapped", wrapped, summary="again")
    finally:
        del PLANNERS["test:wrapped"]
    assert p.success and p.path_info.certified and p.path_info.method == "rrt-connect"
    assert len(calls) >= 1
    (goal_count, nq), max_iter, budget, is_rng = calls[0][0], *calls[0][1:]
    assert nq == 5 and goal_count >= 1 and max_iter == 700 and 0 < budget <= 9.0 and is_rng


def test_a_planner_bounded_by_time_only_gets_a_warning_for_path_max_iter(monkeypatch):
    monkeypatch.setitem(PLANNERS, "test:timed", dataclasses.replace(PLANNERS["armswarm"], name="test:timed",
                                                                     iterations=False))
    ignored = dict(aw.PlanSettings.from_options(path_planner="test:timed", path_max_iter=10).ignored_options())
    assert "path_max_iter" in ignored and "'test:timed'" in ignored["path_max_iter"]
    assert "path_max_iter" not in dict(aw.PlanSettings.from_options(path_max_iter=10).ignored_options())


@pytest.mark.parametrize("bad, words", [("rrt", "'armswarm' or 'ompl:NAME' with NAME one of RRTConnect"),
                                        (3, "must be a string"), ("ompl:Nope", "AORRTC; got 'ompl:Nope'")])
def test_an_unknown_planner_name_lists_the_registered_ones(bad, words):
    with pytest.raises(InvalidInputError, match="path_planner") as err:
        path_planner(bad)
    assert words in str(err.value)


@pytest.mark.parametrize("name, target", [("", print), (" x", print), ("x", "no_colon"), ("x", 3)])
def test_a_bad_registration_is_refused(name, target):
    with pytest.raises(InvalidInputError):
        register_planner(name, target, summary="bad")
    assert name not in PLANNERS or name == ""


def test_a_plan_is_frozen_and_its_flat_names_read_its_parts(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0, method="pso-c")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.q = np.zeros(5)
    with pytest.raises(AttributeError):
        p.iterations = 3
    assert p.iterations == p.search.iterations > 0 and p.history is p.search.history
    assert p.path is p.path_info.path and p.trajectory.duration > 0
    # the batch/sweep CSV header is a contract (resume compares it): these columns, in this order
    assert list(p.row()) == ["success", "status", "error", "rotation_error", "clearance", "swarm_error",
                             "swarm_success", "found_by", "local_solves", "polished", "iterations", "evaluations",
                             "swarm_time_s", "time_s", "method", "seed", "q0", "q1", "q2", "q3", "q4",
                             "path_waypoints", "duration_s", "message"]
    d = p.to_dict()
    assert d["q"] == p.q.tolist() and d["path"] == p.path.tolist() and d["rotation_error"] is None
    assert d["joint_names"] == list(planar5.joint_names) and d["trajectory"]["joint_names"] == d["joint_names"]
    assert {k for k in d} & {k for k in p.row()} == {"success", "status", "error", "rotation_error", "clearance",
                                                     "swarm_error", "swarm_success", "found_by", "local_solves",
                                                     "polished", "iterations", "evaluations", "swarm_time_s",
                                                     "time_s", "method", "seed", "duration_s", "message"}


def test_rows_that_keep_a_subset_of_a_plan_name_real_columns(planar5):
    from armswarm.result import row_columns

    assert row_columns("success", "time_s") == ("success", "time_s")
    for bad in ("succes", "q", "path"):  # a typo, the vector (it expands to q0..), a JSON-only key
        with pytest.raises(ValueError, match=bad):
            row_columns("success", bad)
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0, path=False)
    assert p.pick(("status", "error")) == {"status": p.status, "error": p.error}


def _sizes(count_docstrings: bool = False) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """(lines, file) of every source file and (lines, file:function) of every function: its body without
    the docstring, or (``count_docstrings``) every line from ``def`` to its end."""
    files, functions = [], []
    for f in sorted(SRC.rglob("*.py")):
        text = f.read_text()
        files.append((len(text.splitlines()), str(f.relative_to(SRC))))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = node.body
                doc = body[0] if body and isinstance(body[0], ast.Expr) and isinstance(
                    getattr(body[0], "value", None), ast.Constant) and isinstance(body[0].value.value, str) else None
                skip = 0 if doc is None or count_docstrings else doc.end_lineno - doc.lineno + 1
                lines = node.end_lineno - node.lineno + 1 - skip
                functions.append((lines, f"{f.relative_to(SRC)}:{node.name}"))
    return files, functions


def test_no_source_file_over_600_lines_and_at_most_four_functions_over_60():
    files, functions = _sizes()
    assert not [f for f in files if f[0] > 600], sorted(f for f in files if f[0] > 600)
    long = sorted((f for f in functions if f[0] > 60), reverse=True)
    assert len(long) <= 4, long
    by_all_lines = [f for f in _sizes(count_docstrings=True)[1] if f[0] > 60]
    assert len(by_all_lines) <= 4, sorted(by_all_lines, reverse=True)


def test_every_part_of_a_search_report_is_a_read_only_name_of_the_plan():
    from armswarm.result import Plan, SearchReport

    for f in dataclasses.fields(SearchReport):
        assert isinstance(getattr(Plan, f.name, None), property), f.name
    assert isinstance(Plan.path, property)


def test_path_to_some_goal_still_takes_a_planner_by_name():
    from armswarm.path.goals import _registered

    assert _registered(None) is PLANNERS["armswarm"] and _registered("armswarm") is PLANNERS["armswarm"]
    assert _registered("RRTConnect") is PLANNERS["ompl:RRTConnect"] is _registered("ompl:RRTConnect")
    with pytest.raises(InvalidInputError, match="path_planner"):
        _registered("Nope")

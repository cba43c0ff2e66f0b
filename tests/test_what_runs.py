"""What the caller asked for is what runs (issue 22): a named method runs its swarm, the default
pipeline says which stage answered, and an option without effect in the pipeline that runs warns."""

import csv
import json
import shlex
import warnings
from pathlib import Path

import numpy as np
import pytest

import armswarm as aw
from armswarm.batch import BatchGoal, run_batch
from armswarm.cli import main
from armswarm.errors import OptionIgnoredWarning
from armswarm.optim import METHODS
from armswarm.report import pipeline_name
from armswarm.search import SearchResult

ROOT = Path(__file__).resolve().parents[1]
GOAL = (22, 22)


# ----------------------------------------------------------------- 1. a named method runs
def seen_by(seen):
    """A callback that records the iterations it is shown."""
    return lambda state: seen.append(state.iteration)


def test_each_named_method_runs_its_own_swarm_and_calls_the_callback_every_iteration(planar5):
    scene, answers = aw.paper_scene(2), {}
    for method in METHODS:
        seen: list[int] = []
        p = aw.plan(planar5, GOAL, scene, method=method, seed=0, path=False, callback=seen_by(seen))
        # the same as asking for the paper's pipeline by name: the swarm first, then the polish
        paper = aw.plan(planar5, GOAL, scene, method=method, seed=0, path=False, strategy="swarm")
        np.testing.assert_array_equal(p.q, paper.q)
        assert p.success and p.method == method and p.found_by == "swarm" and p.iterations >= 1
        assert seen == list(range(p.iterations + 1))  # iteration 0 (the initial swarm), then every one
        assert p.swarm_q is not None and p.from_swarm and f"{method.upper()} swarm" in p.message
        answers[method] = p.q
    # five optimisers, five answers (the default pipeline gave all five the same local solve)
    assert len({tuple(np.round(q, 9)) for q in answers.values()}) == len(METHODS)


def test_without_a_method_the_fast_pipeline_runs_and_says_which_stage_answered(planar5):
    p = aw.plan(planar5, GOAL, aw.paper_scene(2), seed=0, path=False)
    assert (p.method, p.found_by, p.iterations, p.swarm_q) == ("auto: local solve", "start", 0, None)
    inside = aw.plan(planar5, (35, 20), aw.paper_scene(2), seed=0, path=False)  # in the second obstacle
    assert (inside.status, inside.method, inside.found_by) == ("infeasible", "no search", "")
    assert "method auto: local solve" in p.summary()
    seeds = aw.plan(planar5, (30, 0), aw.paper_scene(2), seed=0, path=False)
    assert seeds.success and seeds.found_by == "seeds" and seeds.method == "auto: seeds"
    # above the first obstacle: local solves find no free answer, the manifold swarm does
    swarm = aw.plan(planar5, (0, 40), aw.paper_scene(2), seed=0, path=False)
    assert swarm.success and swarm.found_by == "swarm" and swarm.method == "auto: swarm (pso-c)"
    assert swarm.iterations >= 1 and "the swarm's" in swarm.summary()
    # strategy="auto" named with a method keeps the default pipeline, whose manifold swarm uses that rule
    auto = aw.plan(planar5, GOAL, aw.paper_scene(2), method="de", strategy="auto", seed=0, path=False)
    assert auto.method == "auto: local solve"


def test_the_reported_method_names_the_stage_of_the_default_pipeline():
    problem = aw.build_problem(aw.load_robot("planar5"), GOAL, aw.paper_scene(2))
    swarm = aw.build_problem(aw.load_robot("planar5"), GOAL, aw.paper_scene(2), method="qpso-w")

    def found(found_by, ran_swarm, solves):
        return SearchResult(np.zeros(5), found_by, True, False, 1.0, swarm=object() if ran_swarm else None,
                            local_solves=solves)

    assert pipeline_name(problem, found("swarm", True, 80)) == "auto: swarm (pso-c)"
    assert pipeline_name(problem, found("seeds", True, 900)) == "auto: seeds after swarm (pso-c)"
    assert pipeline_name(problem, found("", True, 900)) == "auto: swarm (pso-c)"  # the last stage that ran
    assert pipeline_name(problem, found("", False, 49)) == "auto: seeds"
    assert pipeline_name(problem, found("", False, 1)) == "auto: local solve"
    assert pipeline_name(swarm, found("", True, 0)) == "qpso-w"


def test_the_cli_runs_the_named_method_and_reports_the_default_pipeline_otherwise(capsys):
    base = ["plan", "--robot", "planar5", "--scene", "paper-2", "--goal", "22", "22", "--seed", "0", "--no-path",
            "--json"]
    assert main([*base, "--method", "de"]) == 0
    named = json.loads(capsys.readouterr().out)
    assert named["method"] == "de" and named["found_by"] == "swarm" and named["iterations"] >= 1
    assert main(base) == 0
    default = json.loads(capsys.readouterr().out)
    assert default["method"] == "auto: local solve" and default["iterations"] == 0


def test_make_demo_shows_the_papers_method_at_work(capsys):
    line = next(t for t in (ROOT / "Makefile").read_text().splitlines() if "armswarm plan" in t and "demo" in t)
    args = shlex.split(line.split("armswarm", 1)[1])
    args = [a for i, a in enumerate(args) if a != "--html" and (i == 0 or args[i - 1] != "--html")]
    assert main([*args, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    # PSO-C's swarm alone met the paper's tolerance (its loop count), then the polish finished
    assert data["method"] == "pso-c" and data["iterations"] >= 2 and data["swarm_success"] and data["success"]
    assert data["swarm_error"] <= 0.1 and data["error"] < 1e-6


def test_a_batch_with_a_method_runs_its_swarm_for_every_goal(planar5, tmp_path):
    goals = [BatchGoal("a", (22.0, 22.0, 0.0)), BatchGoal("b", (20.0, 10.0, 0.0))]
    for options, swarm in (({"method": "qpso-c"}, True), ({}, False)):
        out = tmp_path / f"{swarm}.csv"
        run_batch(planar5, goals, out, scene=aw.paper_scene(2), seed=0, **options)
        rows = list(csv.DictReader(out.open()))
        assert all(r["success"] == "True" for r in rows)
        # the swarm ran (its error is reported; its initial population may already be near enough)
        assert all((r["swarm_error"] != "nan") == swarm for r in rows), rows


def test_a_sweep_named_method_is_the_swarm_even_with_the_coarse_hand_over(planar5):
    s = aw.PlanSettings.from_options(aw.PlanSettings(swarm_tol="auto"), method="pso-w")
    assert not s.local_first and s.strategy == "swarm"
    assert aw.PlanSettings.from_options(method="pso-w", strategy="auto").local_first


# ----------------------------------------------------------------- 2. no silent options
@pytest.mark.parametrize("options, name, when", [
    ({"penalty": "clearance"}, "penalty", "name a method"),
    ({"swarm_tol": 2.0}, "swarm_tol", "name a method"),
    ({"pop_size": 60 * 2}, "pop_size", "capped at 16"),
    ({"method": "de", "prefer": "clearance"}, "prefer", "leave method and strategy unset"),
    ({"path": False, "timing": "stop"}, "timing", "path=True"),
    ({"path": False, "path_max_iter": 10}, "path_max_iter", "path=True"),
    ({"path_planner": "ompl:RRTConnect", "path_max_iter": 10}, "path_max_iter", "path_planner='armswarm'"),
    ({"method": "de", "max_iter": 30, "restart_after": 40}, "restart_after", "max_iter > restart_after"),
])
def test_an_option_without_effect_is_named_with_when_it_would_apply(options, name, when):
    ignored = dict(aw.PlanSettings.from_options(**options).ignored_options())
    assert list(ignored) == [name]
    assert f"{name}=" in ignored[name] and when in ignored[name]


def test_default_options_and_options_that_apply_warn_of_nothing():
    for options in ({}, {"method": "de"}, {"penalty": "clearance", "method": "de"}, {"prefer": "clearance"},
                    {"pop_size": 12}, {"path_max_iter": 10}, {"swarm_tol": "tol", "penalty": "clearance"}):
        assert aw.PlanSettings.from_options(**options).ignored_options() == [], options


def test_plan_warns_at_the_callers_line_and_not_for_what_applies(planar5):
    with pytest.warns(OptionIgnoredWarning, match="penalty='clearance' has no effect") as caught:
        aw.plan(planar5, GOAL, aw.paper_scene(2), penalty="clearance", seed=0, path=False)
    assert {Path(w.filename).name for w in caught} == {Path(__file__).name}
    with pytest.warns(OptionIgnoredWarning, match="rot_tol=0.02 has no effect on a position goal"):
        aw.plan(planar5, GOAL, aw.paper_scene(2), rot_tol=0.02, seed=0, path=False)
    with pytest.warns(OptionIgnoredWarning, match="callback was not called"):
        aw.plan(planar5, GOAL, aw.paper_scene(2), callback=lambda s: None, seed=0, path=False)
    with pytest.warns(OptionIgnoredWarning, match="method has no effect with a JointGoal"):
        aw.plan(planar5, aw.JointGoal(np.full(5, 0.3)), aw.paper_scene(2), method="de", seed=0, path=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", OptionIgnoredWarning)
        aw.plan(planar5, GOAL, aw.paper_scene(2), method="de", penalty="clearance", seed=0, path=False)
        aw.plan(planar5, GOAL, aw.paper_scene(2), seed=0, path=False)


def test_values_that_contradict_each_other_are_refused_before_anything_runs(planar5):
    with pytest.raises(aw.InvalidInputError, match=r"swarm_tol=5 with polish=False.*asks for 0\.1"):
        aw.plan(planar5, GOAL, aw.paper_scene(2), method="de", swarm_tol=5.0, polish=False, tol=0.1)
    p = aw.plan(planar5, GOAL, aw.paper_scene(2), method="de", swarm_tol=0.05, polish=False, seed=0, path=False)
    assert p.status in ("converged", "max_iter", "time_budget")  # deeper than the tolerance: allowed


def test_a_batch_warns_once_not_once_per_goal(planar5):
    goals = [(22, 22), (20, 10), (25, 5)]
    with pytest.warns(OptionIgnoredWarning) as caught:
        aw.solve_many(planar5, goals, aw.paper_scene(2), penalty="clearance", rot_tol=0.05)
    assert sorted(str(w.message).split("=")[0] for w in caught) == ["penalty", "rot_tol"]


def test_the_cli_prints_each_warning_as_one_line(capsys):
    assert main(["plan", "--robot", "planar5", "--scene", "paper-2", "--goal", "22", "22", "--seed", "0",
                 "--no-path", "--penalty", "clearance", "--timing", "stop"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert [line.split(" has no effect")[0] for line in err] == [
        "armswarm: warning: penalty='clearance'", "armswarm: warning: timing='stop'"]

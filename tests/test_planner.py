"""plan(): verified goal configurations, honest failures, bad input, repeatability, polish."""

import math

import numpy as np
import pytest
from geometry2d import arm_hits_polygons, arm_self_intersects, planar_chain_points

import armswarm as aw
from armswarm.optim import METHODS, Solver
from armswarm.scenarios import PAPER_OBSTACLE_1, PAPER_OBSTACLE_2

LENGTHS = np.full(5, 10.0)
POLYGONS = [PAPER_OBSTACLE_1, PAPER_OBSTACLE_2]


def independently_valid(q, goal=(22.0, 22.0), tol=0.1):
    """The paper's success test, by closed-form FK and 2-D geometry (no Pinocchio, no coal)."""
    points = planar_chain_points(q, LENGTHS)
    error = np.linalg.norm(points[-1] - np.asarray(goal))
    return error <= tol and not arm_hits_polygons(points, POLYGONS) and not arm_self_intersects(points)


@pytest.mark.parametrize("swarm_tol", ["auto", "tol"])
@pytest.mark.parametrize("method", METHODS)
def test_every_method_finds_a_verified_configuration_in_the_two_obstacle_scene(planar5, method, swarm_tol):
    for seed in range(3):
        p = aw.plan(planar5, (22, 22), aw.paper_scene(2), method=method, seed=seed, swarm_tol=swarm_tol,
                    strategy="swarm")
        assert p.success and p.status == "converged", p.message
        assert independently_valid(p.q)
        assert p.error <= p.swarm_error
        assert p.swarm_success == (p.swarm_error <= 0.1)  # DE may need the polish to finish
        assert p.clearance > 0 and p.evaluations >= 60
        assert len(p.history) == p.iterations + 1
        # the swarm stopped at its hand-over cost: reach / 10 = 5 ("auto"), or the tolerance
        handover = 5.0 if swarm_tol == "auto" else 0.1
        assert p.history[-1] <= handover or len(p.history) == 501  # or the swarm ran all 500 iterations


def test_auto_hands_over_at_a_tenth_of_the_reach_and_means_tol_without_polish(planar5):
    goal, scene = (22, 22), aw.paper_scene(2)
    auto = aw.plan(planar5, goal, scene, seed=3, path=False, strategy="swarm")
    coarse = aw.plan(planar5, goal, scene, seed=3, path=False, swarm_tol=0.1 * planar5.reach, strategy="swarm")
    np.testing.assert_array_equal(auto.q, coarse.q)
    assert auto.iterations == coarse.iterations and auto.evaluations == coarse.evaluations
    raw = aw.plan(planar5, goal, scene, seed=3, path=False, polish=False, strategy="swarm")
    paper = aw.plan(planar5, goal, scene, seed=3, path=False, polish=False, swarm_tol="tol")
    np.testing.assert_array_equal(raw.q, paper.q)
    assert raw.swarm_success and raw.swarm_error <= 0.1  # without a polish the swarm must finish alone
    assert auto.evaluations < paper.evaluations  # the hand-over saves swarm iterations


def test_the_same_seed_gives_the_same_plan_and_other_seeds_differ(planar5):
    a = aw.plan(planar5, (22, 22), aw.paper_scene(2), method="qpso-c", seed=7, strategy="swarm")
    b = aw.plan(planar5, (22, 22), aw.paper_scene(2), method="qpso-c", seed=7, strategy="swarm")
    c = aw.plan(planar5, (22, 22), aw.paper_scene(2), method="qpso-c", seed=8, strategy="swarm")
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations and a.evaluations == b.evaluations
    assert not np.array_equal(a.q, c.q)


def test_polish_never_worsens_the_answer_nor_makes_it_collide(planar5):
    for seed in range(15):
        raw = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=seed, polish=False, path=False, strategy="swarm")
        fine = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=seed, polish=True, path=False, swarm_tol="tol")
        np.testing.assert_array_equal(raw.q, fine.q) if not fine.polished else None
        assert fine.error <= raw.error
        assert fine.swarm_error == pytest.approx(raw.error)  # the paper's number is the swarm's
        assert independently_valid(fine.q, tol=raw.error + 1e-12)
    assert fine.error < 1e-6 * planar5.reach


def test_a_goal_beyond_the_reach_is_an_honest_unreachable_result(planar5):
    p = aw.plan(planar5, (80, 0), seed=0, max_iter=50)
    assert not p.success and p.status == "unreachable"
    assert "reach 50" in p.message
    assert p.error == pytest.approx(30.0, abs=1e-3)  # best effort: the straight arm, 80 - 50 short
    assert p.q.shape == (5,)


def test_a_goal_inside_an_obstacle_is_infeasible_and_names_it(planar5):
    p = aw.plan(planar5, (0, 12), aw.paper_scene(2), seed=0, max_iter=30)
    assert not p.success and p.status == "infeasible"
    assert "obstacle1" in p.message and "obstacle2" not in p.message


def test_a_base_inside_an_obstacle_is_infeasible_not_an_exception(planar5):
    cage = aw.Box(size=(4, 4, 4), center=(0, 0, 0), name="cage")
    p = aw.plan(planar5, (22, 22), [cage], seed=0)
    assert not p.success and p.status == "infeasible" and p.iterations == 0
    assert "base lies inside cage" in p.message


def test_a_base_standing_on_an_obstacle_surface_is_not_inside_it(planar5):
    floor = aw.Box(size=(100, 100, 2), center=(0, 0, -1), name="floor")  # top face at z = 0
    assert aw.Scene([floor]).obstacles_containing([0, 0, 0]) == []
    assert aw.Scene([floor]).obstacles_containing([0, 0, -0.5]) == ["floor"]


def test_a_corridor_that_leaves_no_free_configuration_is_reported_infeasible(planar5):
    # The straight start lies in a corridor 0.4 wide; any joint outside the 2.5 deg band tilts a
    # 10-long link by more than 0.2, so every configuration the swarm may try touches a wall.
    corridor = aw.Scene([aw.Box(size=(120, 59.8, 4), center=(0, 30.1, 0), name="upper"),
                         aw.Box(size=(120, 59.8, 4), center=(0, -30.1, 0), name="lower")])
    assert not planar5.in_collision(np.zeros(5), corridor)
    p = aw.plan(planar5, (40, 0), corridor, seed=0, max_iter=30)
    assert not p.success and p.status == "infeasible"
    assert "configurations tried collides" in p.message


def test_stopping_on_the_iteration_budget_is_reported_as_max_iter(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0, tol=1e-12, max_iter=3, polish=False, strategy="swarm")
    assert not p.success and p.status == "max_iter" and p.iterations == 3
    assert "3 iterations" in p.message


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(goal=(1.0, float("nan"))), "goal must be finite"),
    (dict(goal=(1.0, 2.0, 3.0, 4.0)), "goal must be a position"),
    (dict(goal=(22, 22), start=np.zeros(4)), "start must be 5 finite joint values"),
    (dict(goal=(22, 22), start=np.full(5, 2.0)), "outside the joint limits: joint1=2"),
    (dict(goal=(22, 22), method="ga"), "unknown method 'ga'; valid choices: de, pso-w"),
    (dict(goal=(22, 22), penalty="soft"), "unknown penalty 'soft'"),
    (dict(goal=(22, 22), tol=0.0), "tol must be a finite number > 0"),
    (dict(goal=(22, 22), swarm_tol="coarse"), "unknown swarm_tol 'coarse'; valid choices: auto, tol"),
    (dict(goal=(22, 22), swarm_tol=-1.0), "swarm_tol must be 'auto', 'tol' or a finite number > 0"),
])
def test_bad_input_is_a_value_error_naming_the_problem(planar5, kwargs, match):
    with pytest.raises(ValueError, match=match) as info:
        aw.plan(planar5, obstacles=aw.paper_scene(2), seed=0, **kwargs)
    assert isinstance(info.value, aw.ArmswarmError)


def test_a_start_in_collision_names_the_link_and_the_obstacle(planar5):
    start = np.array([math.radians(60), 0, 0, 0, 0])
    with pytest.raises(ValueError, match="link2_0 with obstacle:obstacle1"):
        aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=0)


def test_the_singularity_band_keeps_every_evaluated_joint_out_of_it(planar5):
    band = math.radians(2.5)
    seen = []
    aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=3, strategy="swarm",
            callback=lambda s: seen.append(np.abs(s.X).min()))
    assert seen and min(seen) >= band
    seen.clear()
    aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=3, singularity_band_deg=0, strategy="swarm",
            callback=lambda s: seen.append(np.abs(s.X).min()), max_iter=30, tol=1e-9)
    assert min(seen) < band  # off: joints are free to come near zero


def test_planar_detection_and_the_reach_scaled_default_tolerance(planar5):
    assert planar5.is_planar
    assert aw.planner.default_tol(planar5.reach) == pytest.approx(0.1)
    spatial = aw.Robot.from_urdf_string("""<robot name="s"><link name="a"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint><link name="b"/>
      <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint><link name="c"/>
      <joint name="t" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="1 0 0"/></joint>
      <link name="tip"/></robot>""")
    assert not spatial.is_planar
    goal = [0.5, 0.5, 1 + math.sqrt(0.5)]  # on the unit sphere about the second joint: reachable
    p = aw.plan(spatial, goal, seed=0)
    assert p.success and np.linalg.norm(spatial.fk(p.q) - goal) <= p.tol


def test_the_smooth_clearance_penalty_also_reaches_verified_goals(planar5):
    for seed in range(3):
        p = aw.plan(planar5, (22, 22), aw.paper_scene(2), penalty="clearance", seed=seed, strategy="swarm")
        assert p.success and independently_valid(p.q)


def test_plan_summary_and_dict_carry_the_result(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(1), seed=0)
    d = p.to_dict()
    assert d["success"] is True and d["status"] == "converged" and len(d["q"]) == 5
    assert {"success", "status", "message", "q", "error", "clearance", "iterations", "evaluations",
            "time_s"} <= d.keys()
    assert "SUCCESS [converged]" in p.summary()


def test_swarm_fields_describe_where_the_swarm_last_stopped_after_a_resumed_run(planar5, monkeypatch):
    """A goal the polish cannot finish from the first hand-over: the swarm resumes, and the swarm_*
    fields, history and the per-iteration record all describe its final run."""
    runs = []
    run = Solver.run
    monkeypatch.setattr(Solver, "run", lambda self, *a, **k: runs.append(self.iteration) or run(self, *a, **k))
    seen = []
    goal = (28.2, 39.31)
    p = aw.plan(planar5, goal, aw.paper_scene(2), seed=0, path=False, strategy="swarm",
                callback=lambda s: seen.append(s.iteration))
    assert len(runs) > 1 and runs[-1] > 0  # the swarm resumed past its first hand-over
    assert p.success
    assert p.swarm_error == pytest.approx(np.linalg.norm(planar5.fk(p.swarm_q)[:2] - goal))
    assert len(p.swarm_best) == len(p.history) == p.iterations + 1
    assert seen == list(range(p.iterations + 1))  # each iteration shown to the callback once


def test_swarm_tol_none_is_the_papers_setting(planar5):
    a = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=5, path=False, swarm_tol=None)
    b = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=5, path=False, swarm_tol="tol")
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations and a.swarm_success

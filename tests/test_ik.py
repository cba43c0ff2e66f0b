"""Collision-free IK with plan()'s default strategy: local solves first, the swarm on the goal's
self-motion manifold when they fail; start-aware answers, a time budget, fast honest failure."""

import math
import time

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.library import example_robot_data_dir
from armswarm.settings import PlanSettings


def independent_pose(robot: aw.Robot, q: np.ndarray) -> np.ndarray:
    """The tip pose by a Pinocchio model built separately from the same URDF."""
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(robot.tip)].homogeneous


@pytest.mark.parametrize("name", ["panda-lite", "kinova"])
def test_free_space_pose_goals_are_met_on_the_bundled_7_dof_arms(name, rng):
    robot = aw.load_robot(name)
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    fid = model.getFrameId(robot.tip)
    solved = 0
    for k in range(25):
        q_goal = rng.uniform(robot.lower, robot.upper)
        if robot.in_collision(q_goal):
            continue
        pose = robot.fk_pose(q_goal)
        p = aw.plan(robot, pose, tol=1e-3, rot_tol=0.01, seed=k, path=False)
        assert p.success, p.message
        pin.framesForwardKinematics(model, data, p.q)
        reached = data.oMf[fid]
        assert np.linalg.norm(reached.translation - pose[:3, 3]) <= 1e-3
        assert np.linalg.norm(pin.log3(pose[:3, :3].T @ reached.rotation)) <= 0.01
        assert not robot.in_collision(p.q) and robot.within_limits(p.q)
        solved += 1
    assert solved >= 15


def test_a_goal_near_the_start_is_reached_from_the_start_with_small_joint_moves(panda_lite, rng):
    moves = []
    for k in range(10):
        start = rng.uniform(panda_lite.lower, panda_lite.upper)
        if panda_lite.in_collision(start):
            continue
        direction = rng.normal(size=3)
        goal = panda_lite.fk(start) + 0.02 * direction / np.linalg.norm(direction)
        p = aw.plan(panda_lite, goal, start=start, tol=1e-3, seed=k, path=False)
        assert p.success, p.message
        assert p.found_by == "start" and p.iterations == 0
        moves.append(np.degrees(np.abs(p.q - start).max()))
    assert len(moves) >= 6 and np.median(moves) <= 10.0


def test_among_free_goal_configurations_the_nearest_to_the_start_or_the_clearest_is_kept(planar5, rng):
    from armswarm.search import _preferred_order

    scene = aw.paper_scene(2)
    Q = rng.uniform(planar5.lower, planar5.upper, size=(200, 5))
    free = Q[~planar5.in_collision(Q, scene)][:12]
    start = free[0] + 0.3
    near = aw.build_problem(planar5, (22, 22), scene, start=np.clip(start, planar5.lower, planar5.upper))
    order = _preferred_order(near, free)
    distance = np.linalg.norm(free - near.start, axis=1)
    assert list(order) == list(np.argsort(distance, kind="stable"))
    clear = aw.build_problem(planar5, (22, 22), scene, prefer="clearance")
    order = _preferred_order(clear, free)
    clearance = planar5.clearance(free, scene)
    assert np.all(np.diff(clearance[order]) <= 1e-12)  # most clearance first


def test_a_goal_beyond_the_reach_fails_at_once_with_the_closest_configuration(panda_lite):
    goal = np.array([3.0, 0.0, 0.5])
    p = aw.plan(panda_lite, goal, seed=0, path=False)
    assert not p.success and p.status == "unreachable"
    assert p.local_solves == 1 and p.iterations == 0 and p.evaluations <= 40  # one local solve, no search
    distance = np.linalg.norm(goal - panda_lite.base_position)
    assert distance - panda_lite.reach <= p.error <= distance  # as close as the arm gets
    assert "reach" in p.message and "closest configuration" in p.message


def test_an_unreachable_goal_inside_a_sealed_box_stops_at_the_time_budget(panda_lite):
    # A hollow box around the goal: every configuration that puts the tip there crosses a wall.
    c, h, t = np.array([0.5, 0.0, 0.4]), 0.08, 0.01
    walls = [aw.Box(size, c + offset, name=f"wall{i}") for i, (size, offset) in enumerate([
        ((2 * h, 2 * h, t), (0, 0, h)), ((2 * h, 2 * h, t), (0, 0, -h)), ((t, 2 * h, 2 * h), (h, 0, 0)),
        ((t, 2 * h, 2 * h), (-h, 0, 0)), ((2 * h, t, 2 * h), (0, h, 0)), ((2 * h, t, 2 * h), (0, -h, 0))])]
    assert aw.Scene(walls).obstacles_containing(c) == []  # not inside an obstacle: no up-front verdict
    budget = 0.3
    started = time.perf_counter()
    # max_iter far beyond what 0.3 s allows: only the budget can stop this search
    p = aw.plan(panda_lite, c, walls, seed=0, path=False, time_budget_s=budget, max_iter=100_000)
    elapsed = time.perf_counter() - started
    assert not p.success and p.status == "time_budget"
    assert "time budget of 0.3 s" in p.message and "closest" in p.message
    assert elapsed <= budget + 0.5  # the budget bounds the search (a loose bound: machines are shared)
    assert not panda_lite.in_collision(p.q, walls)  # the closest collision-free configuration is returned


def test_the_same_seed_gives_the_same_answer_and_the_search_uses_its_seed(planar5):
    start = np.radians([-67.1, 86.1, 85.7, 74.3, 51.4])
    a = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=11, path=False)
    b = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=11, path=False)
    np.testing.assert_array_equal(a.q, b.q)
    assert (a.found_by, a.local_solves, a.evaluations) == (b.found_by, b.local_solves, b.evaluations)


def test_auto_strategy_options_are_checked(planar5):
    for bad, match in [(dict(strategy="greedy"), "unknown strategy 'greedy'"),
                       (dict(prefer="nearest"), "unknown prefer 'nearest'"),
                       (dict(time_budget_s=0), "time_budget_s must be a finite time in seconds > 0"),
                       (dict(time_budget_s=float("nan")), "time_budget_s must be")]:
        with pytest.raises(aw.InvalidInputError, match=match):
            aw.plan(planar5, (22, 22), **bad)
    assert PlanSettings.from_options(swarm_tol="tol").local_first is False  # the paper's setting: swarm alone
    assert PlanSettings.from_options(time_budget_s=None).time_budget_s is None


def test_x0_seeds_the_local_solves(panda_lite, rng):
    q_goal = rng.uniform(panda_lite.lower, panda_lite.upper)
    while panda_lite.in_collision(q_goal):
        q_goal = rng.uniform(panda_lite.lower, panda_lite.upper)
    far_start = np.clip(q_goal + 2.0, panda_lite.lower, panda_lite.upper)
    p = aw.plan(panda_lite, panda_lite.fk(q_goal), start=far_start, x0=q_goal, seed=0, path=False, tol=1e-3)
    assert p.success
    assert np.abs(p.q - q_goal).max() < 0.05  # the given seed is the goal's own configuration: kept


@pytest.mark.skipif(example_robot_data_dir() is None, reason="needs the 'robots' extra (example-robot-data)")
@pytest.mark.parametrize("family", ["enclosure", "poles"])
def test_clutter_goals_are_solved_and_verified_by_the_independent_exact_checker(family):
    from armswarm.bench.clutter_targets import sample_targets
    from armswarm.bench.exact_check import ExactPoseChecker

    robot = aw.load_robot("panda")
    scene = aw.load_scene(family)
    targets = sample_targets(robot, scene, 6, seed=5)
    checker = ExactPoseChecker(robot, scene)
    for i in range(len(targets)):
        for mode in ("position", "pose"):
            goal = targets.goal(i, mode)
            p = aw.plan(robot, goal, scene, tol=1e-3, rot_tol=0.01, seed=i, path=False)
            assert p.success, (mode, p.message)
            verdict = checker.check(p.q, goal, 1e-3, 0.01 if mode == "pose" else None)
            assert verdict.ok, (mode, verdict)
    assert math.isfinite(p.clearance)


def test_plans_in_threads_on_one_robot_equal_the_serial_plans_bit_for_bit(panda_lite):
    """#24: ``clearance`` differed by one ulp in 12 of 200 threaded plans."""
    from concurrent.futures import ThreadPoolExecutor

    scene = aw.Scene([aw.Box((0.2, 0.2, 0.2), (0.5, 0.2, 0.3)), aw.Sphere(0.08, (0.3, -0.3, 0.5))])
    goals = [(0.4 + 0.02 * i, -0.1, 0.5) for i in range(12)]

    def run(i):
        p = aw.plan(panda_lite, goals[i], scene, seed=i, path=False)
        return p.q.tobytes(), p.clearance, p.error

    serial = [run(i) for i in range(len(goals))]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(run, [i for _ in range(4) for i in range(len(goals))]))
    assert threaded == serial * 4

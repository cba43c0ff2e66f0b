"""Paths and trajectories: certified collision-free motion, RRT-Connect, shortcutting, timing."""

import math

import numpy as np
import pytest
from geometry2d import arm_hits_polygons, arm_self_intersects, planar_chain_points

import armswarm as aw
from armswarm.path import MotionChecker, Trajectory, joint_limits_for_timing, motion_bound, plan_path
from armswarm.scenarios import PAPER_OBSTACLE_1, PAPER_OBSTACLE_2

LENGTHS = np.full(5, 10.0)
# A start from which the straight joint-space line to the goal configuration crosses obstacle 1.
START_BEHIND_OBSTACLE_1 = np.radians([-67.1, 86.1, 85.7, 74.3, 51.4])


def dense(path: np.ndarray, per_segment: int = 400) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per_segment)[:, None]
    return np.concatenate([a + s * (b - a) for a, b in zip(path[:-1], path[1:])])


def free_2d(q: np.ndarray, lengths=LENGTHS, polygons=(PAPER_OBSTACLE_1, PAPER_OBSTACLE_2)) -> bool:
    points = planar_chain_points(q, lengths)
    return not arm_hits_polygons(points, polygons) and not arm_self_intersects(points)


def test_motion_radii_of_the_planar_arm_are_the_distal_lengths(planar5):
    np.testing.assert_allclose(planar5.motion_radii, [50, 40, 30, 20, 10])


def test_the_motion_bound_really_bounds_how_far_any_point_moves(planar5, rng):
    radii = planar5.motion_radii
    for _ in range(300):
        a = rng.uniform(planar5.lower, planar5.upper)
        b = np.clip(a + rng.normal(scale=0.2, size=5), planar5.lower, planar5.upper)
        moved = np.linalg.norm(planar_chain_points(b, LENGTHS) - planar_chain_points(a, LENGTHS), axis=1).max()
        assert moved <= motion_bound(radii, a, b) + 1e-12


def test_a_path_around_obstacle_1_is_collision_free_when_densely_resampled(planar5):
    scene = aw.paper_scene(2)
    start = START_BEHIND_OBSTACLE_1
    p = aw.plan(planar5, (22, 22), scene, start=start, seed=0)
    assert p.success, p.message
    straight = dense(np.array([start, p.q]))
    assert not all(free_2d(q, polygons=[PAPER_OBSTACLE_1]) for q in straight)  # the straight line is blocked
    np.testing.assert_array_equal(p.path[0], start)
    np.testing.assert_array_equal(p.path[-1], p.q)
    assert p.path_info.method == "rrt-connect"
    assert all(free_2d(q) for q in dense(p.path))


def test_the_trajectory_starts_at_0_increases_and_respects_the_joint_limits(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=START_BEHIND_OBSTACLE_1, seed=0)
    traj = p.trajectory
    assert traj.t[0] == 0.0 and np.all(np.diff(traj.t) > 0)
    assert traj.t[-1] == pytest.approx(traj.duration)
    np.testing.assert_allclose(traj.q[0], p.path[0], atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], p.path[-1], atol=1e-12)
    v_max, a_max = joint_limits_for_timing(planar5)
    assert np.all(np.abs(traj.qd) <= v_max * (1 + 1e-9))
    # Accelerations from finite differences of the sampled velocities stay within the limit.
    fine = traj.sample(1e-4)
    acc = np.diff(fine.qd, axis=0) / np.diff(fine.t)[:, None]
    assert np.all(np.abs(acc) <= a_max * (1 + 1e-6))
    # The velocity integrates to the motion (independent check of q against qd).
    travelled = (0.5 * (fine.qd[1:] + fine.qd[:-1]) * np.diff(fine.t)[:, None]).sum(axis=0)
    np.testing.assert_allclose(fine.q[0] + travelled, fine.q[-1], atol=1e-6)


def test_sampling_at_a_fixed_rate_keeps_the_motion(planar5):
    path = np.array([np.zeros(5), np.full(5, 0.5), np.array([0.5, -0.2, 0.3, 0.1, 0.0])])
    traj = Trajectory(path, *joint_limits_for_timing(planar5))
    resampled = traj.sample(0.05)
    assert resampled.duration == traj.duration
    assert np.all(np.diff(resampled.t) <= 0.05 + 1e-12)
    q, _ = traj.evaluate(resampled.t)
    np.testing.assert_allclose(resampled.q, q)
    with pytest.raises(ValueError, match="dt must be"):
        traj.sample(0.0)


def test_a_single_joint_move_is_the_closed_form_trapezoid():
    robot = aw.Robot.planar([1.0, 1.0], limits=math.pi)
    # Move joint 1 by 2 rad at v = 1 rad/s, a = 2 rad/s^2: accelerate 0.5 s (0.25 rad), cruise 1.5 s.
    traj = Trajectory.stopping_at_waypoints(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([1.0, 1.0]),
                                            np.array([2.0, 2.0]))
    assert traj.duration == pytest.approx(0.5 + 1.5 + 0.5)
    q, qd = traj.evaluate(np.array([0.25, 0.5, 1.0, 2.25]))
    np.testing.assert_allclose(q[:, 0], [0.0625, 0.25, 0.75, 2.0 - 0.0625])
    np.testing.assert_allclose(qd[:, 0], [0.5, 1.0, 1.0, 0.5])
    assert robot.nq == 2


def test_the_proof_never_calls_a_colliding_segment_free_and_the_sampled_check_mostly_agrees(planar5, rng):
    scene = aw.paper_scene(2)
    motion = MotionChecker(planar5.collision_world(scene))
    disagreements = proven_free = 0
    for _ in range(80):
        a = rng.uniform(planar5.lower, planar5.upper)
        b = np.clip(a + rng.normal(scale=0.3, size=5), planar5.lower, planar5.upper)
        if planar5.in_collision(np.array([a, b]), scene).any():
            continue
        exact = all(free_2d(q) for q in dense(np.array([a, b]), 500))
        proven = motion.certify(np.array([a, b]))[0]
        assert not (proven and not exact)  # the proof is conservative
        proven_free += proven
        disagreements += motion.segment_free(a, b) != exact
    assert proven_free > 10  # and not vacuous
    assert disagreements < 5


def test_certification_rejects_a_segment_that_dips_into_an_obstacle(planar5):
    motion = MotionChecker(planar5.collision_world(aw.paper_scene(1)))
    a = np.radians([-30.0, 0, 0, 0, 0])
    b = np.radians([75.0, 0, 0, 0, 0])  # sweeping up to 75 deg crosses obstacle 1
    assert not motion.certify(np.array([a, b]))[0]
    c = np.radians([10.0, 0, 0, 0, 0])
    assert motion.certify(np.array([a, c]))[0]


def _narrow_passage():
    # Two-link arm; a ball sits on the straight joint-space route (link 1 along +x). Links must
    # fold through the gap between the ball and a bar above it to get by.
    robot = aw.Robot.planar([10.0, 10.0], limits=math.radians(170))
    scene = aw.Scene([aw.Sphere(radius=3.5, center=(15.5, 0.0, 0.0), name="ball"),
                      aw.Box(size=(30, 4, 4), center=(10.0, 13.0, 0.0), name="bar")])
    return robot, scene, np.radians([-120.0, 0.0]), np.radians([120.0, 0.0])


def test_a_narrow_passage_defeats_the_straight_line_but_not_rrt_connect():
    robot, scene, start, goal = _narrow_passage()
    assert not robot.in_collision(np.array([start, goal]), scene).any()
    assert not MotionChecker(robot.collision_world(scene), resolution=0.1).segment_free(start, goal)
    motion = MotionChecker(robot.collision_world(scene))
    result = plan_path(motion, start, goal, np.random.default_rng(0))
    assert result.method == "rrt-connect" and result.path is not None
    assert motion.certify(result.path)[0]
    assert result.length <= result.raw_length + 1e-12
    # The ball as a circumscribed 24-gon (it contains the circle: avoiding it is the stronger test).
    r = 3.5 / math.cos(math.pi / 24)
    polygons = [[(15.5 + r * math.cos(t), r * math.sin(t)) for t in np.linspace(0, 2 * math.pi, 24, endpoint=False)],
                [(-5, 11), (25, 11), (25, 15), (-5, 15)]]
    for q in dense(result.path, 150):
        assert not arm_hits_polygons(planar_chain_points(q, [10.0, 10.0]), polygons)


def test_rrt_connect_is_repeatable_with_a_seed():
    robot, scene, start, goal = _narrow_passage()
    motion = MotionChecker(robot.collision_world(scene))
    a = plan_path(motion, start, goal, np.random.default_rng(5))
    b = plan_path(motion, start, goal, np.random.default_rng(5))
    np.testing.assert_array_equal(a.path, b.path)


def test_no_passage_is_an_honest_no_path_with_the_goal_configuration_returned():
    # Link 1 cannot pass the post at (10, 0) whatever link 2 does, and the +-90 deg limits stop it
    # going round the back: start (below) and goal (above) are in different free components.
    robot = aw.Robot.planar([10.0, 10.0], limits=math.pi / 2)
    post = aw.Box(size=(4, 6, 4), center=(10.0, 0.0, 0.0), name="post")
    start = np.radians([-60.0, 0.0])
    goal_xy = (20 * math.cos(math.radians(60)), 20 * math.sin(math.radians(60)))
    p = aw.plan(robot, goal_xy, [post], start=start, seed=0, path_max_iter=500)
    assert not p.success and p.status == "no_path"
    assert p.error <= p.tol and p.path is None and p.trajectory is None
    assert "RRT-Connect found no collision-free path in 500 iterations" in p.message


def test_the_swarm_prefers_a_goal_configuration_reachable_in_a_straight_line(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(0), seed=0)
    assert p.success and p.path_info.method == "straight" and len(p.path) == 2


def test_collision_margin_counts_near_contacts(planar5, rng):
    scene = aw.paper_scene(2)
    Q = rng.uniform(planar5.lower, planar5.upper, size=(1000, 5))
    d = planar5.clearance(Q, scene, self_collision=False)
    hit = planar5.in_collision(Q, scene, self_collision=False, margin=1.0)
    away = np.abs(d - 1.0) > 1e-6
    assert np.array_equal(hit[away], d[away] < 1.0)
    with pytest.raises(ValueError, match="margin"):
        planar5.in_collision(Q[0], scene, margin=-1)


def test_rrt_grows_from_several_goal_configurations_at_once_and_then_from_spares(planar5, monkeypatch):
    import dataclasses

    import armswarm.path.goals as goals_module
    from armswarm.path import PLANNERS, PathResult

    real, calls = PLANNERS["armswarm"].function(), []

    def first_search_fails(motion, start, goal, rng, **kw):
        calls.append(np.atleast_2d(goal).copy())
        if len(calls) == 1:
            return PathResult(None, "none", 0.0, 0.0, 7, 0.0, "RRT-Connect found no collision-free path in 7 iterations")
        return real(motion, start, goal, rng, **kw)

    monkeypatch.setitem(PLANNERS, "armswarm", dataclasses.replace(PLANNERS["armswarm"], target=first_search_fails))
    monkeypatch.setattr(goals_module, "fast_path", lambda *args, **kw: None)  # the sampled planner's fallbacks
    start = np.radians([-67.1, 86.1, 85.7, 74.3, 51.4])  # behind obstacle 1: no straight segment
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=0, strategy="swarm")
    assert p.success and p.path_info.method == "rrt-connect"
    assert len(calls) == 2
    first, spares = calls
    assert len(first) >= 2  # the search's distinct answers, all roots of one goal tree
    assert min(np.linalg.norm(a - b) for a in first for b in spares) > 1e-3  # spares are other configurations
    assert any(np.array_equal(p.q, g) for g in spares)  # the path ends at one of them
    np.testing.assert_array_equal(p.path[-1], p.q)
    assert p.path_info.iterations > 7
    for g in (*first, *spares):  # every root meets the goal
        assert np.linalg.norm(planar5.fk(g)[:2] - np.array([22.0, 22.0])) <= 0.1 + 1e-9


def test_a_goal_tree_with_several_roots_ends_the_path_at_one_of_them(planar5):
    scene = aw.paper_scene(2)
    motion = MotionChecker(planar5.collision_world(scene))
    goals = np.array([aw.plan(planar5, (22, 22), scene, seed=s, path=False).q for s in range(3)])
    result = plan_path(motion, START_BEHIND_OBSTACLE_1, goals, np.random.default_rng(0))
    assert result.certified and any(np.array_equal(result.path[-1], g) for g in goals)
    assert all(free_2d(q) for q in dense(result.path))


def test_segment_samples_come_in_bisection_order_and_the_batch_stops_at_a_collision(planar5, rng):
    from armswarm.path.motion import _bisection_order

    for n in (1, 2, 7, 64, 100):
        order = _bisection_order(n).astype(int)
        assert sorted(order) == list(range(n + 1)) and list(order[:2]) == [n, 0]
    assert list(_bisection_order(8).astype(int)) == [8, 0, 4, 2, 6, 1, 3, 5, 7]
    scene = aw.paper_scene(2)
    for _ in range(30):  # the early-stopping query agrees with the full one, free and colliding batches alike
        Q = rng.uniform(planar5.lower, planar5.upper, size=(int(rng.integers(1, 40)), 5))
        assert planar5.any_in_collision(Q, scene) == bool(planar5.in_collision(Q, scene).any())
        assert planar5.any_in_collision(Q, scene, margin=0.5) == bool(planar5.in_collision(Q, scene, margin=0.5).any())
    assert not planar5.any_in_collision(np.zeros((0, 5)), scene)


# ----------------------------------------------------------------------------- timing (toppra and stop)
toppra_needed = pytest.mark.skipif(not aw.path.toppra_available(), reason="toppra is not installed (the 'path' extra)")


def _zigzag():
    return np.array([np.zeros(5), np.full(5, 0.5), np.array([0.5, -0.2, 0.3, 0.1, 0.0]), np.full(5, -0.3)])


@pytest.mark.parametrize("timing", ["stop", pytest.param("toppra", marks=toppra_needed)])
def test_samples_fall_at_exactly_k_dt_with_the_last_at_the_duration(planar5, timing):
    traj = Trajectory(_zigzag(), *joint_limits_for_timing(planar5), dt=0.1, timing=timing)
    k = np.arange(len(traj.t) - 1)
    np.testing.assert_array_equal(traj.t[:-1], k * 0.1)  # exactly, not duration / (n - 1)
    assert traj.t[-1] == pytest.approx(traj.duration) and traj.t[-1] - traj.t[-2] <= 0.1 + 1e-12
    np.testing.assert_allclose(traj.q[0], _zigzag()[0], atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], _zigzag()[-1], atol=1e-9)
    assert traj.qd.shape == traj.qdd.shape == traj.q.shape


@pytest.mark.parametrize("timing", ["stop", pytest.param("toppra", marks=toppra_needed)])
@pytest.mark.parametrize("scales", [(1.0, 1.0), (0.5, 0.25)])
def test_velocity_and_acceleration_stay_within_the_scaled_limits(planar5, timing, scales):
    v, a = joint_limits_for_timing(planar5, velocity_scale=scales[0], acceleration_scale=scales[1])
    v_full, a_full = joint_limits_for_timing(planar5)
    np.testing.assert_allclose(v, v_full * scales[0])
    np.testing.assert_allclose(a, a_full * scales[1])
    traj = Trajectory(_zigzag(), v, a, dt=0.01, timing=timing).sample(1e-4)
    assert np.all(np.abs(traj.qd) <= v * (1 + 1e-9))
    assert np.all(np.abs(traj.qdd) <= a * (1 + 1e-9))
    # finite differences, independent of the reported derivatives
    acc = np.diff(traj.qd, axis=0) / np.diff(traj.t)[:, None]
    assert np.all(np.abs(acc) <= a * (1 + 1e-6))
    vel = np.diff(traj.q, axis=0) / np.diff(traj.t)[:, None]
    assert np.all(np.abs(vel) <= v * (1 + 1e-6))
    np.testing.assert_allclose(traj.qd[1:-1], 0.5 * (vel[1:] + vel[:-1]), atol=1e-3 * v.max())


@toppra_needed
def test_toppra_passes_through_waypoints_without_stopping_and_is_faster(planar5):
    limits = joint_limits_for_timing(planar5)
    arc = np.array([[np.cos(u), np.sin(u), 0.5 * u, 0.0, -0.2 * u] for u in np.linspace(0, 1.5, 8)])  # gentle bends
    smooth = Trajectory(arc, *limits, timing="toppra")
    stop = Trajectory(arc, *limits, timing="stop")
    assert smooth.timing == "toppra" and stop.timing == "stop"
    assert smooth.duration < stop.duration
    speeds = np.linalg.norm(smooth.qd, axis=1)
    assert speeds[len(speeds) // 2] > 0  # moving mid-way; the stop timing rests at each waypoint
    assert speeds[0] == 0 and speeds[-1] == 0


def test_scales_outside_0_1_are_refused(planar5):
    for bad in (0.0, 1.5, float("nan"), True):
        with pytest.raises(aw.InvalidInputError, match="velocity_scale"):
            joint_limits_for_timing(planar5, velocity_scale=bad)
        with pytest.raises(aw.InvalidInputError, match="velocity_scale"):
            aw.plan(planar5, (22, 22), velocity_scale=bad)


def test_the_trajectory_dict_is_shaped_like_a_joint_trajectory(planar5):
    traj = Trajectory(_zigzag(), *joint_limits_for_timing(planar5), dt=0.5, timing="stop")
    d = traj.to_dict(planar5.joint_names)
    assert d["joint_names"] == list(planar5.joint_names)
    assert len(d["points"]) == len(traj.t)
    first, last = d["points"][0], d["points"][-1]
    assert set(first) == {"positions", "velocities", "accelerations", "time_from_start"}
    assert first["time_from_start"] == 0.0 and last["time_from_start"] == pytest.approx(traj.duration)
    np.testing.assert_allclose(last["positions"], _zigzag()[-1], atol=1e-12)


def test_the_timed_motion_is_proven_as_executed(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=START_BEHIND_OBSTACLE_1, seed=0)
    assert p.success
    traj = p.trajectory
    assert all(free_2d(q) for q in traj.sample(1e-3).q)  # independent 2-D check of the executed motion


# ----------------------------------------------------------------------------- padding
def test_padding_keeps_the_goal_and_the_whole_path_that_far_from_the_obstacles(planar5):
    scene = aw.paper_scene(2)
    padding = 1.0
    p = aw.plan(planar5, (22, 22), scene, start=START_BEHIND_OBSTACLE_1, seed=0, padding=padding)
    assert p.success, p.message
    robot_world = planar5.collision_world(scene, self_collision=False)
    # an independent measure: exact distance of the links to the obstacles, without self pairs or padding
    along = robot_world.clearance(p.trajectory.sample(1e-3).q)
    assert along.min() >= padding - 1e-9
    unpadded = aw.plan(planar5, (22, 22), scene, start=START_BEHIND_OBSTACLE_1, seed=0)
    assert robot_world.clearance(unpadded.trajectory.sample(1e-3).q).min() < padding  # the padding mattered


def test_padding_that_cannot_be_kept_is_an_honest_failure(planar5):
    # the goal point is 2 from a ball's surface: the tip cannot keep a padding of 3 there
    scene = aw.Scene([aw.Sphere(radius=2.0, center=(26.0, 22.0, 0.0), name="ball")])
    assert aw.plan(planar5, (22, 22), scene, seed=0, padding=1.0).success
    p = aw.plan(planar5, (22, 22), scene, seed=0, padding=3.0, max_iter=50, time_budget_s=0.5)
    assert not p.success and p.status != "converged"
    with pytest.raises(aw.InvalidInputError, match="closer than padding=30"):
        aw.plan(planar5, (22, 22), aw.paper_scene(2), padding=30.0)
    with pytest.raises(aw.InvalidInputError, match="padding"):
        aw.plan(planar5, (22, 22), padding=-1.0)


# ----------------------------------------------------------------------------- joint-space goals
def test_a_joint_goal_is_reached_exactly_by_a_proven_path(planar5):
    scene = aw.paper_scene(2)
    target = aw.plan(planar5, (22, 22), scene, seed=0, path=False).q  # some free configuration
    p = aw.plan(planar5, aw.JointGoal(target), scene, start=START_BEHIND_OBSTACLE_1, seed=1)
    assert p.success, p.message
    assert p.found_by == "given" and "joint goal" in p.message
    np.testing.assert_array_equal(p.q, target)
    np.testing.assert_array_equal(p.path[-1], target)
    np.testing.assert_array_equal(p.path[0], START_BEHIND_OBSTACLE_1)
    assert all(free_2d(q) for q in dense(p.path))
    assert p.error == pytest.approx(0.0, abs=1e-9)


def test_a_colliding_or_malformed_joint_goal_is_refused_honestly(planar5):
    scene = aw.paper_scene(2)
    inside = np.radians([30.0, 0, 0, 0, 0])  # straight through obstacle 1
    assert planar5.in_collision(inside, scene)
    p = aw.plan(planar5, aw.JointGoal(inside), scene)
    assert not p.success and p.status == "infeasible" and "joint goal collides" in p.message
    with pytest.raises(aw.InvalidInputError, match="joint goal must be 5 finite"):
        aw.plan(planar5, aw.JointGoal([0.0, 1.0]), scene)
    with pytest.raises(aw.InvalidInputError, match="outside the joint limits"):
        aw.plan(planar5, aw.JointGoal([0, 0, 0, 0, 10.0]), scene)
    with pytest.raises(aw.InvalidInputError, match="joint goal 'ready' is not a named state"):
        aw.plan(planar5, aw.JointGoal("ready"), scene)  # planar5 has no named states
    with pytest.raises(aw.InvalidInputError, match="joint goal must be"):
        aw.plan(planar5, aw.JointGoal({"a": 1}), scene)


def test_a_joint_goal_can_be_a_named_state(panda):
    p = aw.plan(panda, aw.JointGoal("default"), start=np.zeros(7) + 0.1 * (panda.lower + panda.upper), seed=0)
    assert p.success, p.message
    np.testing.assert_array_equal(p.q, panda.named_states["default"])


# ----------------------------------------------------------------------------- OMPL backend
ompl_needed = pytest.mark.skipif(not aw.path.ompl_backend.ompl_available(),
                                 reason="OMPL's Python bindings are not installed (the 'ompl' extra)")


@ompl_needed
@pytest.mark.parametrize("planner", ["RRTConnect", "PRM"])
def test_an_ompl_planner_gives_a_path_proven_like_ours(planar5, planner):
    scene = aw.paper_scene(2)
    ours = aw.plan(planar5, (22, 22), scene, start=START_BEHIND_OBSTACLE_1, seed=0)
    theirs = aw.plan(planar5, (22, 22), scene, start=START_BEHIND_OBSTACLE_1, seed=0, path_planner=f"ompl:{planner}",
                     path_time_budget_s=2.0)
    assert ours.success and theirs.success, theirs.message
    assert theirs.path_info.method == f"ompl:{planner}" and theirs.path_info.certified
    np.testing.assert_array_equal(theirs.path[0], START_BEHIND_OBSTACLE_1)
    np.testing.assert_array_equal(theirs.path[-1], theirs.q)
    assert all(free_2d(q) for q in dense(theirs.path))  # independent 2-D check
    assert all(free_2d(q) for q in theirs.trajectory.sample(1e-3).q)


def test_an_unknown_path_planner_is_refused_with_the_choices(planar5):
    with pytest.raises(aw.InvalidInputError, match="RRTConnect"):
        aw.plan(planar5, (22, 22), path_planner="ompl:RRTConect")
    with pytest.raises(aw.InvalidInputError, match="path_planner"):
        aw.plan(planar5, (22, 22), path_planner="rrt")


def test_a_rung_hint_changes_the_cost_of_the_ladder_not_its_answer(planar5, rng):
    motion = MotionChecker(planar5.collision_world(aw.paper_scene(2)))
    Q = rng.uniform(planar5.lower, planar5.upper, size=(300, 5))
    plain = motion.rung_of(Q)
    assert (plain < 0).any() and (plain == motion.margins[0]).any() and (plain == motion.margins[-1]).any()
    for hint in (rng.choice([*motion.margins, 0.0, 1e-9], size=len(Q)), np.full(len(Q), motion.margins[-1])):
        np.testing.assert_array_equal(motion.rung_of(Q, hint=hint), plain)
    # and each rung is right: free at its margin, colliding at the next coarser one
    for k, margin in enumerate(motion.margins):
        at = plain == margin
        assert not motion._rung(k).collide(planar5.to_pinocchio(Q[at])).any()
        if k > 0:
            assert motion._rung(k - 1).collide(planar5.to_pinocchio(Q[at])).all()


def test_no_path_from_a_start_at_its_limits_says_so(planar5, monkeypatch):
    import armswarm.planner as planner_module
    from armswarm.path import PathResult

    def no_path(motion, goal, start, q_best, *args, **kw):
        return q_best, PathResult(None, "none", 0.0, 0.0, 5, 0.0, "RRT-Connect found no collision-free path in 5 iterations")

    monkeypatch.setattr(planner_module, "path_to_some_goal", no_path)
    roomy = np.array([0.4, -0.7, -1.4, -1.5, 0.9])
    start = np.array([0.4, -0.7, -1.4, -1.5, planar5.upper[4]])
    assert planar5.clearance(start, aw.paper_scene(2)) > 1.0 and planar5.clearance(roomy, aw.paper_scene(2)) > 1.0
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=start, seed=0)
    assert p.status == "no_path" and not p.success
    assert "joints at their limits" in p.message and planar5.joint_names[4] in p.message
    free = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=roomy, seed=0)
    assert free.status == "no_path" and "limits" not in free.message  # a roomy start gets no such note


@toppra_needed
def test_auto_timing_is_never_slower_than_stopping_and_a_single_segment_is_its_trapezoid(planar5):
    limits = joint_limits_for_timing(planar5)
    arc = np.array([[np.cos(u), np.sin(u), 0.5 * u, 0.0, -0.2 * u] for u in np.linspace(0, 1.5, 8)])
    for path in (_zigzag(), arc, _zigzag()[:2]):
        auto = Trajectory(path, *limits)
        stop = Trajectory(path, *limits, timing="stop")
        assert auto.duration <= stop.duration
    assert Trajectory(arc, *limits).timing == "blend"  # gentle bends: the blended motion wins
    assert Trajectory(arc, *limits, timing="toppra").duration < Trajectory(arc, *limits, timing="stop").duration
    assert Trajectory(_zigzag()[:2], *limits).timing == "stop"
    assert Trajectory(_zigzag()[:2], *limits, timing="toppra").timing == "toppra"  # when asked for


def test_the_fast_model_never_calls_free_what_coal_counts_as_touching(planar5):
    """A polished configuration that leaves link 2 about 1e-6 from obstacle 1: coal counts shapes nearer
    than its GJK tolerance (1e-6) as touching, so the fast model (which is tighter) must not call it free."""
    scene = aw.paper_scene(2)
    q = np.array([0.5743910909088579, 0.20365824375771469, 0.46959667166787, -0.027257745050575797,
                  -0.3002612186040743])
    world = planar5.collision_world(scene)
    assert world.in_collision(q)
    assert not world.fast.free(q[None])[0]
    assert world.collides(q)
    p = aw.plan(planar5, (28.2, 39.31), scene, seed=0, path=False, strategy="swarm")
    assert p.success and not world.in_collision(p.q)


@pytest.mark.parametrize("timing", ["auto", "blend", "stop", pytest.param("toppra", marks=toppra_needed)])
@pytest.mark.parametrize("waypoints", [
    [[0.0, 0.0, 0.0]],                                                   # one waypoint
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],                                  # a repeated one
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],  # a duplicate inside
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0 + 1e-12, 0.0, 0.0], [1.0, 1.0, 0.0]],  # a nearly repeated one
    [[0.0, 0.0, 0.0], [1e-4, 0.0, 0.0], [1e-4, 1e-4, 0.0]],              # segments below the joint resolution
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1e-12]],  # the end repeats its predecessor
])
def test_every_timing_handles_degenerate_paths(waypoints, timing):
    """Degenerate paths are cleaned before timing: every timing starts and ends on the given ends, at
    rest, within the limits, and never raises (toppra on duplicates once raised 'x must be strictly
    increasing')."""
    W = np.array(waypoints)
    v, a = np.array([1.0, 2.0, 0.5]), np.array([2.0, 1.0, 3.0])
    trajectory = Trajectory(W, v, a, dt=1e-3, timing=timing)
    q, qd, qdd = trajectory.q, trajectory.qd, trajectory.qdd
    np.testing.assert_allclose(q[0], W[0], atol=1e-9)
    np.testing.assert_allclose(q[-1], W[-1], atol=1e-9)
    assert np.all(np.abs(qd) <= v * (1 + 1e-6)) and np.all(np.abs(qdd) <= a * (1 + 1e-6))
    np.testing.assert_allclose(qd[-1], 0.0, atol=1e-9)
    assert trajectory.duration >= 0 and np.all(np.isfinite(q))

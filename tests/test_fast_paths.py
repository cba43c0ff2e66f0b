"""What the fast model changed around it: the exact answers it screens, the light pair-by-pair checks, the
compiled local IK, and the blend timing whose corners it proves."""

import numpy as np
import pytest

import armswarm as aw
from armswarm.collision import CollisionWorld
from armswarm.goal import Goal
from armswarm.path import MotionChecker
from armswarm.path.timing import Trajectory, joint_limits_for_timing, timed_and_proven


@pytest.fixture(scope="module")
def mbm_panda():
    return aw.load_robot("mbm-panda")


@pytest.fixture(scope="module")
def cage(mbm_panda):
    from pathlib import Path

    return aw.Scene.from_moveit(Path(__file__).parent / "data" / "mbm" / "cage_panda" / "scene0001.yaml")


def test_fast_first_answers_equal_coal_everywhere(mbm_panda, cage, rng):
    """in_collision_fast_first and collides answer exactly what coal answers (the fast model only spares
    coal calls where it proves a configuration free)."""
    world = mbm_panda.collision_world(cage)
    Q = rng.uniform(mbm_panda.lower, mbm_panda.upper, size=(300, mbm_panda.nq))
    exact = world.in_collision(Q)
    assert 20 < exact.sum() < 280  # both kinds present
    np.testing.assert_array_equal(world.in_collision_fast_first(Q), exact)
    assert [world.collides(q) for q in Q[:60]] == list(exact[:60])


def test_sample_verdicts_are_the_fast_models_and_each_sample_is_checked_once(mbm_panda, cage, rng, monkeypatch):
    world = CollisionWorld(mbm_panda, cage)  # a world of its own: no verdicts kept yet
    samples = mbm_panda.uniform_samples[0]
    first = rng.choice(len(samples), 60, replace=False)
    verdicts = world.samples_proven_free(first)
    np.testing.assert_array_equal(verdicts, world.fast.free(samples[first]))
    assert verdicts.any() and not verdicts.all()
    checked = []
    free = world.fast.free
    monkeypatch.setattr(world.fast, "free", lambda Q: checked.append(len(Q)) or free(Q))
    again = np.concatenate([first[:30], rng.choice(len(samples), 20, replace=False)])
    np.testing.assert_array_equal(world.samples_proven_free(again), free(samples[again]))
    new = len(np.setdiff1d(again, first))
    assert checked == ([new] if new else [])  # only the samples not met before, in one call


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_light_checks_equal_the_full_world_model(mbm_panda, cage, rng, padding):
    """A world checks a few configurations pair by pair with coal before its Pinocchio model exists; the
    answers (collision and clearance) equal the full model's, on the meshes and on the hulls."""
    Q = rng.uniform(mbm_panda.lower, mbm_panda.upper, size=(25, mbm_panda.nq))
    for robot in (mbm_panda, mbm_panda.convex_hulls):
        full = CollisionWorld(robot, cage, padding=padding)
        full.geometry  # noqa: B018 - built: batched checks on Pinocchio's model
        hit, clearance = full.in_collision(Q), full.clearance(Q)
        for q, h, c in zip(Q, hit, clearance):
            light = CollisionWorld(robot, cage, padding=padding)
            assert light.in_collision(q) == h
            d = light.clearance(q)
            assert (d <= 0 and c <= 0) or d == pytest.approx(c, abs=1e-7)
            assert "geometry" not in light.__dict__  # answered without building the model


@pytest.mark.parametrize("name", ["planar5", "panda-lite", "mbm-panda"])
def test_the_compiled_local_solve_converges_as_often_and_its_answers_verify(name, rng):
    """solve_local on the fast model's kinematics: as many seeds converge as with the Python loop, and each
    answer's reported cost is its residual by Pinocchio's forward kinematics."""
    from armswarm import refine

    robot = aw.load_robot(name)
    python = compiled = 0
    for _ in range(25):
        q_goal = rng.uniform(robot.lower, robot.upper)
        goal = Goal.parse(robot.fk(q_goal) if robot.is_planar else robot.fk_pose(q_goal), reach=robot.reach)
        seed = rng.uniform(robot.lower, robot.upper)
        _, cost_py, _ = refine._levenberg_marquardt(robot, goal, seed, 1e-9 * robot.reach, 40, None,
                                                    refine.INITIAL_DAMPING_PER_REACH * robot.reach)
        q, cost, _ = refine.solve_local(robot, goal, seed, max_steps=40)
        python += cost_py < 1e-6 * robot.reach
        compiled += cost < 1e-6 * robot.reach
        position, angle = goal.errors(robot.fk_pose(q))
        assert np.hypot(position, goal.rotation_weight * angle) == pytest.approx(cost, abs=1e-9)
        assert robot.within_limits(q)
    assert compiled >= python - 2


def test_blend_timing_passes_a_corner_it_cannot_prove_at_rest(planar5, monkeypatch):
    """A corner whose arc the fast model cannot prove is passed at rest (the other corners stay blended):
    the motion then follows the proven polyline exactly there; when no corner can be proven, the motion
    stops at every waypoint (or is the stop timing itself)."""
    path = np.array([[0.0, 0.0, 0.0, 0.0, 0.0], [0.9, 0.0, 0.0, 0.0, 0.0], [0.9, 0.0, 0.0, 0.0, 1.2],
                     [0.3, 0.6, 0.0, 0.0, 1.2]])
    limits = joint_limits_for_timing(planar5)
    world = planar5.collision_world(aw.Scene())
    motion = MotionChecker(world)
    blended = Trajectory(path, *limits, timing="blend")
    assert list(blended.corner_waypoints) == [1, 2]
    refused = 2  # the second corner's arc "collides"

    def prove_arcs(arcs):  # each arc's corner: the waypoint nearest its middle
        middles = arcs[:, 0] + 0.5 * arcs[:, 1] + 0.125 * arcs[:, 2]
        corner = np.argmin(np.linalg.norm(middles[:, None] - path[None], axis=2), axis=1)
        return corner != refused, 0

    monkeypatch.setattr(type(world.fast), "prove_arcs", lambda self, arcs: prove_arcs(arcs))
    timed = timed_and_proven(motion, path, *limits, "blend", fast_only=True)
    assert timed.timing == "blend" and timed.stops == (2,) and list(timed.corner_waypoints) == [1]
    q, qd = timed.evaluate(np.linspace(0, timed.duration, 4001))
    near = np.linalg.norm(q - path[2], axis=1)
    assert near.min() < 1e-6 and np.abs(qd[np.argmin(near)]).max() < 1e-2  # it reaches the corner, at rest
    monkeypatch.setattr(type(world.fast), "prove_arcs", lambda self, arcs: (np.zeros(len(arcs), dtype=bool), 0))
    timed = timed_and_proven(motion, path, *limits, "auto", fast_only=True)
    assert timed.timing == "stop" or set(timed.stops) == {1, 2}


def test_the_compiled_rotation_error_is_pinocchios_log_also_near_pi(rng):
    """rotation_error(R0, R) = log3(R0 R^T) (the pose residual of the compiled IK and the retreat chains),
    including rotations within 1e-7 of pi, where the skew part vanishes and the axis comes from the
    symmetric part."""
    import pinocchio as pin

    from armswarm.fast.tip import rotation_error

    for _ in range(300):
        R0, R = pin.exp3(rng.normal(size=3) * 2), pin.exp3(rng.normal(size=3) * 2)
        reference = pin.log3(R0 @ R.T)
        if np.linalg.norm(reference) < np.pi - 0.2:
            np.testing.assert_allclose(rotation_error(R0, R), reference, atol=1e-12)
    for angle in (np.pi - 0.1, np.pi - 1e-3, np.pi - 1e-5, np.pi - 1e-7):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R0 = pin.exp3(rng.normal(size=3))
        R = pin.exp3(-axis * angle) @ R0  # R0 R^T = exp(axis * angle)
        np.testing.assert_allclose(rotation_error(R0, R), axis * angle, atol=1e-9)

"""The search geometry never refuses what the exact geometry allows (issue #24 item 2): a UR5 loaded
without its SRDF collides in its convex hulls in a third of its configurations where the meshes are free;
a start or joint goal there switches the search to the meshes, and the message says which geometry decided."""

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.bench import hull_agreement
from armswarm.library import example_robot_data_dir

pytestmark = pytest.mark.skipif(example_robot_data_dir() is None,
                                reason="needs the 'robots' extra (example-robot-data)")


def ur5_without_srdf() -> aw.Robot:
    share = example_robot_data_dir()
    return aw.Robot.from_urdf(share / "robots/ur_description/urdf/ur5_robot.urdf", tip="tool0",
                              package_dirs=[share.parent])


@pytest.fixture(scope="module")
def ur5():
    return ur5_without_srdf()


@pytest.fixture(scope="module")
def configurations(ur5):
    """(hull-only colliding configurations, configurations free in both), from seeded uniform samples."""
    Q = np.random.default_rng(0).uniform(ur5.lower, ur5.upper, (300, ur5.nq))
    exact, hulls = np.asarray(ur5.in_collision(Q)), np.asarray(ur5.convex_hulls.in_collision(Q))
    hull_only = Q[hulls & ~exact]
    hull_only = hull_only[np.asarray(ur5.clearance(hull_only)) > 0.005]  # clearly free on the meshes
    return hull_only, Q[~hulls & ~exact]


def dense_free(robot: aw.Robot, path: np.ndarray, step_rad: float = 0.005) -> bool:
    """Every point of the piecewise-linear path at most ``step_rad`` apart per joint, on ``robot``'s meshes."""
    points = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.abs(b - a).max() / step_rad)))
        points.append(a + (np.arange(1, n + 1) / n)[:, None] * (b - a))
    return not np.asarray(robot.in_collision(np.concatenate(points))).any()


def test_a_joint_goal_colliding_only_in_the_hulls_is_reached_on_the_meshes(ur5, configurations):
    hull_only, free = configurations
    goal, start = hull_only[0], free[0]
    assert ur5.convex_hulls.in_collision(goal) and not ur5.in_collision(goal)  # the premise
    p = aw.plan(ur5, aw.JointGoal(goal), (), start=start, seed=0)
    assert p.success, p.message
    assert "searched on the exact geometry: the joint goal collides with the convex hulls" in p.message
    assert "but not with the meshes" in p.message
    np.testing.assert_allclose(p.path[-1], goal, atol=1e-12)
    assert dense_free(ur5_without_srdf(), p.path)  # a second model built from the same URDF


def test_a_start_colliding_only_in_the_hulls_plans_on_the_meshes(ur5, configurations):
    hull_only, free = configurations
    start, target = hull_only[1], free[1]
    p = aw.plan(ur5, ur5.fk_pose(target), (), start=start, seed=0)
    assert p.success, p.message
    assert "searched on the exact geometry: the start collides with the convex hulls" in p.message
    assert not ur5_without_srdf().in_collision(p.q)
    assert dense_free(ur5_without_srdf(), p.path)


def test_a_start_free_in_the_hulls_keeps_the_hulls(ur5, configurations):
    _, free = configurations
    p = aw.plan(ur5, ur5.fk_pose(free[3]), (), start=free[2], seed=0, path=False)
    assert p.success and "exact geometry" not in p.message


def test_a_joint_goal_colliding_on_the_meshes_is_still_refused(ur5):
    Q = np.random.default_rng(1).uniform(ur5.lower, ur5.upper, (200, ur5.nq))
    colliding = Q[np.asarray(ur5.in_collision(Q))][0]
    free = Q[~np.asarray(ur5.convex_hulls.in_collision(Q))][0]
    p = aw.plan(ur5, aw.JointGoal(colliding), (), start=free, seed=0)
    assert not p.success and p.status == "infeasible" and "the joint goal collides" in p.message


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_mesh_distances_pair_by_pair_equal_pinocchios_every_pair_distances(ur5, padding):
    scene = aw.Scene([aw.Box((0.3, 0.3, 0.3), (0.45, 0.2, 0.3)), aw.Sphere(0.1, (-0.3, 0.3, 0.5))])
    world = ur5.collision_world(scene, padding=padding)
    Q = np.random.default_rng(2).uniform(ur5.lower, ur5.upper, (30, ur5.nq))
    Qp = ur5.to_pinocchio(Q)
    ours = world.distance(Qp)  # meshes: pair by pair, hulls first
    geometry, data, gdata = world._built()
    reference = []
    for q in Qp:  # Pinocchio's own: every pair, meshes throughout
        pin.computeDistances(world.model, data, geometry, gdata, q)
        reference.append(min(r.min_distance - pad for r, pad in zip(gdata.distanceResults, world._pair_padding)))
    np.testing.assert_allclose(ours, reference, atol=1e-9)


def test_hulls_never_free_where_the_meshes_collide_and_the_ur5_without_srdf_disagrees_often():
    rows = hull_agreement.run(samples=300)
    assert rows and all(r["meshes_only"] == 0.0 for r in rows)  # hulls contain the meshes
    ur5_plain = next(r for r in rows if r["robot"] == "ur5" and not r["srdf"])
    assert ur5_plain["hulls_only"] > 0.1  # the audit measured 32.8%
    assert "| ur5 |" in hull_agreement.markdown(rows)

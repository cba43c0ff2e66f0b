"""Real arms from URDF with meshes (example-robot-data): kinematics, verified plans, pose goals, hulls."""

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.library import example_robot_data_dir

pytestmark = pytest.mark.skipif(example_robot_data_dir() is None, reason="needs the 'robots' extra")

ARMS = ["panda", "ur5"]


@pytest.fixture(scope="module", params=ARMS)
def arm(request) -> aw.Robot:
    return aw.load_robot(request.param)


def _independent_model(robot: aw.Robot):
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    locked = [j for j in model.names[1:] if j not in robot.joint_names]
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    return model


def test_fk_agrees_with_pinocchio_called_directly(arm, rng):
    model = _independent_model(arm)
    data = model.createData()
    fid = model.getFrameId(arm.tip)
    Q = rng.uniform(arm.lower, arm.upper, size=(100, arm.nq))
    expected = []
    for q in Q:
        pin.framesForwardKinematics(model, data, q)
        expected.append(data.oMf[fid].homogeneous.copy())
    np.testing.assert_allclose(arm.fk_pose(Q), expected, atol=1e-12)
    assert any(g.meshPath for g in arm.collision_model.geometryObjects)


def test_a_plan_among_boxes_succeeds_and_is_verified_on_the_exact_meshes(arm, rng):
    scene = aw.Scene([aw.Box((0.3, 0.3, 0.3), (0.45, 0.3, 0.35), name="crate"),
                      aw.Box((0.05, 0.8, 0.6), (0.0, -0.55, 0.3), name="wall")])
    while True:
        q_goal = rng.uniform(arm.lower, arm.upper)
        if not arm.in_collision(q_goal, scene):
            break
    goal = arm.fk(q_goal)
    p = aw.plan(arm, goal, scene, tol=1e-3, seed=1, start=arm.clip(np.zeros(arm.nq))
                if not arm.in_collision(arm.clip(np.zeros(arm.nq)), scene) else q_goal)
    assert p.success, p.message
    assert np.linalg.norm(arm.fk(p.q) - goal) <= 1e-3
    assert not arm.in_collision(p.q, scene)  # exact meshes, not the hulls the search used
    # hull clearance is a lower bound, to GJK's precision (coal's default tolerance 1e-6: a micrometre)
    assert arm.clearance(p.q, scene) >= min(p.clearance, p.fixed_clearance) - 1e-6
    assert p.path is not None and np.array_equal(p.path[-1], p.q)


def test_a_pose_goal_is_met_to_both_tolerances(arm, rng):
    q_goal = rng.uniform(arm.lower, arm.upper)
    while arm.in_collision(q_goal):
        q_goal = rng.uniform(arm.lower, arm.upper)
    pose = pin.SE3(arm.fk_pose(q_goal))
    p = aw.plan(arm, pose, tol=1e-3, rot_tol=1e-2, seed=0, path=False)
    assert p.success, p.message
    reached = arm.fk_pose(p.q)
    assert np.linalg.norm(reached[:3, 3] - pose.translation) <= 1e-3
    angle = np.linalg.norm(pin.log3(pose.rotation.T @ reached[:3, :3]))
    assert angle <= 1e-2 and p.rotation_error == pytest.approx(angle, abs=1e-9)
    # the same goal as a 4x4 matrix is the same goal
    q2 = aw.plan(arm, pose.homogeneous, tol=1e-3, rot_tol=1e-2, seed=0, path=False).q
    np.testing.assert_array_equal(q2, p.q)


def test_convex_hulls_contain_the_meshes(rng):
    panda = aw.load_robot("panda")
    hulls = panda.with_convex_hulls()
    assert panda.has_meshes and not hulls.has_meshes
    scene = aw.load_scene("shelf")
    Q = rng.uniform(panda.lower, panda.upper, size=(300, 7))
    mesh_hit, hull_hit = panda.in_collision(Q, scene), hulls.in_collision(Q, scene)
    assert not np.any(mesh_hit & ~hull_hit)  # free with hulls => free with meshes
    assert hulls.clearance(Q[:20], scene).tolist() <= panda.clearance(Q[:20], scene).tolist() or np.all(
        hulls.clearance(Q[:20], scene) <= panda.clearance(Q[:20], scene) + 1e-9)


def test_the_catalogue_says_what_is_available():
    rows = {r["name"]: r for r in aw.robot_catalogue()}
    assert rows["planar5"]["available"] and rows["panda-lite"]["available"]
    assert rows["panda"]["available"] and rows["panda"]["source"] == "example-robot-data"


def test_panda_lite_has_the_real_pandas_kinematics(rng):
    lite, panda = aw.load_robot("panda-lite"), aw.load_robot("panda", tip="panda_link8")
    Q = rng.uniform(lite.lower, lite.upper, size=(200, 7))
    np.testing.assert_allclose(lite.fk(Q), panda.fk(Q), atol=1e-12)
    np.testing.assert_allclose(lite.lower, panda.lower, atol=1e-4)


@pytest.mark.parametrize("geometry", ["exact", "convex"])
def test_the_broad_phase_gives_the_answers_of_the_exhaustive_pair_loop(arm, geometry, rng):
    """Worlds with volumetric geometry use coal's AABB tree; it must agree with checking every pair."""
    from armswarm.collision import CollisionWorld
    from armswarm.problem import search_robot

    robot = search_robot(arm, geometry)
    scene = aw.load_scene("shelf")
    world = robot.collision_world(scene)
    assert world.broadphase
    exhaustive = CollisionWorld(robot, scene)
    exhaustive.broadphase = False  # the plain GeometryPool over every pair
    Q = np.ascontiguousarray(rng.uniform(arm.lower, arm.upper, size=(400 if geometry == "convex" else 150, arm.nq)))
    hit = world.collide(Q)
    np.testing.assert_array_equal(hit, exhaustive.collide(Q))
    assert 0.05 < hit.mean() < 0.95  # both answers occur, so the agreement means something
    # the single-configuration call takes the same route
    assert [world.collide_one(q) for q in Q[:40]] == list(exhaustive.collide(Q[:40]))
    # with a margin (Pinocchio inflates the boxes): floating obstacles, so that both answers occur
    floating = aw.Scene([aw.Box((0.3, 0.3, 0.3), (0.5, 0.3, 0.4)), aw.Sphere(0.15, (0.2, -0.5, 0.6))])
    for margin in (0.005, 0.05):
        near = robot.collision_world(floating, self_collision=False, margin=margin)
        every = CollisionWorld(robot, floating, self_collision=False, margin=margin)
        every.broadphase = False
        hit = near.collide(Q)
        assert near.broadphase and hit.sum() >= 5 and (~hit).sum() >= 5
        np.testing.assert_array_equal(hit, every.collide(Q))

"""Robot: kinematics and collision of URDF arms, checked against closed forms and a 2-D geometry test."""

import math
import pickle

import numpy as np
import pinocchio as pin
import pytest
from geometry2d import (
    arm_hits_polygons,
    arm_self_intersects,
    arm_self_signed_separation,
    arm_signed_separation,
    planar_chain_points,
    segment_polygon_boundary_distance,
)

import armswarm as aw
from armswarm.scenarios import PAPER_OBSTACLE_1, PAPER_OBSTACLE_2

LENGTHS = np.full(5, 10.0)


def test_planar5_fk_matches_the_closed_form_sum_of_link_vectors(planar5, rng):
    Q = rng.uniform(planar5.lower, planar5.upper, size=(2000, 5))
    expected = np.array([planar_chain_points(q, LENGTHS)[-1] for q in Q])
    tips = planar5.fk(Q)
    assert tips.shape == (2000, 3)
    np.testing.assert_allclose(tips[:, :2], expected, atol=1e-9)
    np.testing.assert_allclose(tips[:, 2], 0.0, atol=1e-12)


def test_fk_of_one_configuration_is_one_point_and_pose_rotation_is_the_heading(planar5):
    q = np.deg2rad([30.0, -20.0, 45.0, 10.0, -60.0])
    assert planar5.fk(q).shape == (3,)
    pose = planar5.fk_pose(q)
    heading = q.sum()
    np.testing.assert_allclose(pose[:2, :2], [[math.cos(heading), -math.sin(heading)],
                                              [math.sin(heading), math.cos(heading)]], atol=1e-12)
    np.testing.assert_allclose(pose[:2, 3], planar_chain_points(q, LENGTHS)[-1], atol=1e-9)


def test_planar5_limits_and_reach_are_the_documented_assumptions(planar5):
    np.testing.assert_allclose(planar5.lower, -np.pi / 2)
    np.testing.assert_allclose(planar5.upper, np.pi / 2)
    assert planar5.nq == 5 and planar5.reach == pytest.approx(50.0)
    assert planar5.joint_names == [f"joint{i}" for i in range(1, 6)]
    assert planar5.tip == "tip"


def test_generated_planar_arm_has_its_own_lengths_and_limits():
    robot = aw.Robot.planar([3.0, 2.0, 1.0], limits=[(-1.0, 2.0), (-0.5, 0.5), (-3.0, 3.0)])
    q = np.array([0.3, -0.2, 1.1])
    np.testing.assert_allclose(robot.fk(q)[:2], planar_chain_points(q, [3.0, 2.0, 1.0])[-1], atol=1e-12)
    np.testing.assert_allclose(robot.lower, [-1.0, -0.5, -3.0])
    assert robot.reach == pytest.approx(6.0)


def test_collisions_agree_with_an_independent_2d_segment_polygon_test(planar5, rng):
    scene = aw.paper_scene(2)
    polygons = [PAPER_OBSTACLE_1, PAPER_OBSTACLE_2]
    Q = rng.uniform(planar5.lower, planar5.upper, size=(4000, 5))
    ours = planar5.in_collision(Q, scene, self_collision=False)
    checked = 0
    for q, hit in zip(Q, ours):
        points = planar_chain_points(q, LENGTHS)
        if abs(arm_signed_separation(points, polygons)) <= 1e-3:
            continue  # grazing contact: either answer is within numerical tolerance
        assert hit == arm_hits_polygons(points, polygons), q
        checked += 1
    assert checked > 3900
    assert 0.2 < ours.mean() < 0.9  # both outcomes well represented


def test_self_collisions_agree_with_2d_crossings_of_non_adjacent_links(rng):
    robot = aw.Robot.planar([10.0] * 5, limits=math.radians(170))
    Q = rng.uniform(robot.lower, robot.upper, size=(3000, 5))
    ours = robot.in_collision(Q)
    checked = 0
    for q, hit in zip(Q, ours):
        points = planar_chain_points(q, LENGTHS)
        if abs(arm_self_signed_separation(points)) <= 1e-3:
            continue
        assert hit == arm_self_intersects(points), q
        checked += 1
    assert checked > 2900 and 0.05 < ours.mean() < 0.95


def test_a_folded_arm_collides_with_itself_unless_self_collision_is_off():
    robot = aw.Robot.planar([10.0] * 4, limits=math.radians(170))
    folded = np.radians([0.0, 135.0, 135.0, 0.0])  # link 3 comes back across link 1
    assert robot.in_collision(folded)
    assert not robot.in_collision(folded, self_collision=False)
    assert ("link1_0", "link3_0") in robot.colliding_pairs(folded)
    assert robot.clearance(folded) <= 1e-9


def test_clearance_sign_agrees_with_collision_and_equals_2d_distance_when_free(planar5, rng):
    scene = aw.paper_scene(2)
    polygons = [PAPER_OBSTACLE_1, PAPER_OBSTACLE_2]
    Q = rng.uniform(planar5.lower, planar5.upper, size=(500, 5))
    hit = planar5.in_collision(Q, scene, self_collision=False)
    dist = planar5.clearance(Q, scene, self_collision=False)
    away = np.abs(dist) > 1e-3
    assert np.all((dist[away] < 0) == hit[away])
    for q, d, h in zip(Q[:200], dist[:200], hit[:200]):
        if not h:
            points = planar_chain_points(q, LENGTHS)
            expected = min(segment_polygon_boundary_distance(points[i], points[i + 1], poly)
                           for i in range(5) for poly in polygons)
            assert d == pytest.approx(expected, abs=1e-6)


def test_penetration_depth_of_a_link_through_a_rectangle_is_the_in_plane_depth(planar5):
    # Straight arm at 60 deg: link 2, (5, 8.66) -> (10, 17.32), runs right through obstacle 1. The
    # shallowest way out is sideways, perpendicular to the link, past the corner (11, 8).
    q = np.array([math.radians(60.0), 0, 0, 0, 0])
    depth = 11 * math.sin(math.radians(60)) - 8 * math.cos(math.radians(60))
    d = planar5.clearance(q, [aw.Prism(PAPER_OBSTACLE_1)], self_collision=False)
    assert d == pytest.approx(-depth, abs=1e-6)


def test_single_and_batched_queries_agree(planar5, rng):
    scene = aw.paper_scene(1)
    Q = rng.uniform(planar5.lower, planar5.upper, size=(40, 5))
    batched = planar5.in_collision(Q, scene)
    assert [planar5.in_collision(q, scene) for q in Q] == batched.tolist()
    np.testing.assert_allclose([planar5.clearance(q, scene) for q in Q], planar5.clearance(Q, scene))


def test_bad_configurations_are_refused_with_the_expected_shape(planar5):
    with pytest.raises(aw.InvalidInputError, match=r"shape \(S, 5\) or \(5,\)"):
        planar5.fk(np.zeros(4))
    with pytest.raises(ValueError, match="NaN"):
        planar5.in_collision([0, 0, np.nan, 0, 0])


def test_missing_urdf_is_a_file_not_found_error_naming_the_file(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(FileNotFoundError, match="nope.urdf") as info:
        aw.Robot.from_urdf(missing)
    assert isinstance(info.value, aw.ArmswarmError) and isinstance(info.value, ValueError)


def test_malformed_urdf_names_the_file_and_the_line(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x">\n<link name="a">\n</robot>\n')
    with pytest.raises(aw.RobotModelError, match=r"bad.urdf.*line 3"):
        aw.Robot.from_urdf(bad)


def test_urdf_without_movable_joint_is_refused(tmp_path):
    path = tmp_path / "static.urdf"
    path.write_text('<robot name="static"><link name="a"/></robot>')
    with pytest.raises(aw.RobotModelError, match="no movable joint"):
        aw.Robot.from_urdf(path)


def test_wrong_tip_lists_the_frames_that_exist():
    with pytest.raises(aw.UnknownChoiceError, match="link3") as info:
        aw.Robot.from_urdf(aw.robot_path("planar5"), tip="hand")
    assert "hand" in str(info.value) and "tip" in info.value.choices


def test_tip_defaults_to_the_last_link_of_the_chain():
    robot = aw.Robot.from_urdf(aw.robot_path("planar5"))
    assert robot.tip == "tip"
    assert aw.Robot.from_urdf(aw.robot_path("planar5"), tip="link3").fk(np.zeros(5))[0] == pytest.approx(20.0)


def test_continuous_joints_get_two_turns_and_correct_fk():
    urdf = """<robot name="c"><link name="base"/>
      <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
      <link name="arm"/>
      <joint name="lift" type="prismatic"><parent link="arm"/><child link="hand"/><origin xyz="2 0 0"/>
        <axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
      <link name="hand"/></robot>"""
    robot = aw.Robot.from_urdf_string(urdf)
    np.testing.assert_allclose(robot.lower, [-2 * np.pi, 0.0])
    np.testing.assert_allclose(robot.upper, [2 * np.pi, 0.5])
    assert robot.continuous.tolist() == [True, False]
    for angle in (2.0, 5.0, -4.0):  # beyond +-pi too: the same placement as a turn less
        q = np.array([angle, 0.25])
        np.testing.assert_allclose(robot.fk(q), [2.25 * math.cos(angle), 2.25 * math.sin(angle), 0.0], atol=1e-12)
    assert robot.reach == pytest.approx(2.5)


def test_a_continuous_joint_moves_the_short_way_across_pi():
    """#24: a goal 0.28 rad away across pi got a 2.9 rad motion."""
    urdf = """<robot name="c"><link name="base"/>
      <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
      <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><box size="1 0.1 0.1"/></geometry></collision></link>
      <joint name="bend" type="revolute"><parent link="arm"/><child link="hand"/><origin xyz="1 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="hand"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.1 0.1"/></geometry></collision>
      </link></robot>"""
    robot = aw.Robot.from_urdf_string(urdf)
    start, goal = np.array([3.0, 0.5]), np.array([-3.0, 0.5])
    p = aw.plan(robot, aw.JointGoal(goal), (), start=start, seed=0)
    assert p.success, p.message
    travel = np.abs(np.diff(p.path, axis=0)).sum(axis=0)
    assert travel[0] == pytest.approx(2 * np.pi - 6.0, abs=1e-9)  # 0.283 rad, not 6
    assert p.q[0] == pytest.approx(2 * np.pi - 3.0) and p.q[1] == 0.5
    np.testing.assert_allclose(robot.fk_pose(p.q), robot.fk_pose(goal), atol=1e-12)  # the same placement


def test_multi_dof_joints_are_refused_with_the_joint_named():
    urdf = """<robot name="f"><link name="world"/><joint name="float" type="floating"><parent link="world"/>
      <child link="body"/></joint><link name="body"/></robot>"""
    with pytest.raises(aw.RobotModelError, match="'float'.*only 1-DOF"):
        aw.Robot.from_urdf_string(urdf)


def test_robots_survive_pickling_for_worker_processes(planar5, rng):
    Q = rng.uniform(planar5.lower, planar5.upper, size=(20, 5))
    clone = pickle.loads(pickle.dumps(planar5))
    np.testing.assert_array_equal(clone.fk(Q), planar5.fk(Q))
    scene = aw.paper_scene(2)
    np.testing.assert_array_equal(clone.in_collision(Q, scene), planar5.in_collision(Q, scene))


def test_bundled_robot_is_found_as_package_data_and_unknown_names_list_the_valid_ones():
    assert aw.robot_path("planar5").is_file()
    with pytest.raises(aw.UnknownChoiceError, match="planar5"):
        aw.load_robot("r2d2")


def test_a_3d_mesh_arm_matches_pinocchio_called_directly(rng):
    from armswarm.library import example_robot_data_dir

    share = example_robot_data_dir()
    if share is None:
        pytest.skip("example-robot-data is not installed (extra 'robots')")
    urdf = share / "robots/panda_description/urdf/panda.urdf"
    robot = aw.Robot.from_urdf(urdf, tip="panda_link8", package_dirs=[share.parent])
    assert robot.nq == 9 and robot.collision_model.ngeoms > 5
    assert any(g.meshPath.endswith(".stl") for g in robot.collision_model.geometryObjects)

    model = pin.buildModelFromUrdf(str(urdf))
    geom = pin.buildGeomFromUrdf(model, str(urdf), pin.COLLISION, package_dirs=[str(share.parent)])
    data = model.createData()
    Q = rng.uniform(robot.lower, robot.upper, size=(50, robot.nq))
    fid = model.getFrameId("panda_link8")
    expected = []
    for q in Q:
        pin.framesForwardKinematics(model, data, q)
        expected.append(data.oMf[fid].translation.copy())
    np.testing.assert_allclose(robot.fk(Q), expected, atol=1e-12)

    box = aw.Box(size=(0.3, 0.3, 0.3), center=(0.45, 0.0, 0.4))
    for shape, placement in box.pieces():
        bid = geom.addGeometryObject(pin.GeometryObject("box", 0, 0, placement, shape))
    for i in range(bid):
        geom.addCollisionPair(pin.CollisionPair(i, bid))
    gdata = pin.GeometryData(geom)
    by_hand = [pin.computeCollisions(model, data, geom, gdata, q, True) for q in Q]
    assert robot.in_collision(Q, [box], self_collision=False).tolist() == by_hand


def test_zero_radius_links_are_checked_pair_by_pair_not_by_the_broad_phase(planar5, rng):
    """coal's AABB tree never tests a box without volume (a segment link): such worlds check every pair."""
    from geometry2d import arm_hits_polygons, arm_self_intersects, planar_chain_points

    from armswarm.scenarios import PAPER_OBSTACLE_1, PAPER_OBSTACLE_2

    world = planar5.collision_world(aw.paper_scene(2))
    assert not world.broadphase
    thick = aw.Robot.planar([10.0] * 5, link_radius=1e-3).collision_world(aw.paper_scene(2))
    assert thick.broadphase
    Q = rng.uniform(planar5.lower, planar5.upper, size=(300, 5))
    expected = []
    for q in Q:
        points = planar_chain_points(q, np.full(5, 10.0))
        expected.append(arm_hits_polygons(points, [PAPER_OBSTACLE_1, PAPER_OBSTACLE_2]) or arm_self_intersects(points))
    assert 0.1 < np.mean(expected) < 0.9
    np.testing.assert_array_equal(world.collide(Q), expected)


def _modified_dh_tip(rows, q):
    """Tip position of a modified (Craig) D-H chain by the textbook product of 4x4 transforms."""
    M = np.eye(4)
    for (a, d, alpha), theta in zip(rows, q):
        ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
        M = M @ np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d],
                          [0, 0, 0, 1]])
    return M[:3, 3]


def test_the_bundled_kinova_gen3_has_the_published_kinematics(rng):
    from armswarm.urdf import GEN3_DH

    gen3 = aw.load_robot("kinova")
    assert gen3.nq == 7 and gen3.tip == "flange"
    # Kinova's joint positions at the zero configuration: the flange 1.1873 m up, 24.6 mm aside
    np.testing.assert_allclose(gen3.fk(np.zeros(7)), [0.0, -0.0246, 1.1873], atol=1e-12)
    np.testing.assert_allclose(np.degrees(gen3.upper[[1, 3, 5]]), [128.9, 147.8, 120.3])
    Q = rng.uniform(gen3.lower, gen3.upper, size=(50, 7))
    np.testing.assert_allclose(gen3.fk(Q), [_modified_dh_tip(GEN3_DH, q) for q in Q], atol=1e-12)
    # the base column is collision geometry: a box round it makes every configuration collide
    post = aw.Box((0.04, 0.04, 0.1), (0.0, 0.0, 0.1))
    assert gen3.in_collision(Q, [post]).all()
    shelf = aw.load_scene("shelf")
    free = Q[~gen3.in_collision(Q, shelf)]
    goal = gen3.fk(free[0])  # reachable and feasible by construction
    p = aw.plan(gen3, goal, shelf, tol=1e-3, seed=0, path=False)
    assert p.success and np.linalg.norm(gen3.fk(p.q) - goal) <= 1e-3 and not gen3.in_collision(p.q, shelf)


def test_the_bundled_dh_arms_are_what_their_generator_writes():
    """robots/*.urdf say how to regenerate them; the bodies must match that call exactly."""
    import re

    from armswarm.library import robot_path
    from armswarm.urdf import (
        GEN3_DH,
        GEN3_FLANGE,
        GEN3_LIMITS,
        PANDA_DH,
        PANDA_FLANGE,
        PANDA_LIMITS,
        PANDA_VELOCITIES,
        modified_dh_urdf,
    )

    expected = {
        "panda-lite": modified_dh_urdf(PANDA_DH, PANDA_LIMITS, velocities=PANDA_VELOCITIES, flange=PANDA_FLANGE,
                                       link_radius=0.06, name="panda_lite"),
        "kinova": modified_dh_urdf(GEN3_DH, GEN3_LIMITS, flange=GEN3_FLANGE, link_radius=0.05, base_capsule=True,
                                   name="kinova_gen3"),
    }
    for name, text in expected.items():
        body = re.sub(r"<!--.*?-->\n", "", robot_path(name).read_text(), flags=re.S)
        assert body.strip() == text.strip(), name


def test_a_capsule_deep_in_a_box_is_a_collision_for_every_query():
    """coal 3.0.3 misses this penetration when a collision request computes no contact; the worlds ask for
    contacts. Independent oracle: the centre of the capsule's axis lies inside the box."""
    import pinocchio as pin

    from armswarm.clutter import clutter_scene

    kinova = aw.load_robot("kinova")
    scene = clutter_scene("enclosure", 594238, robot=kinova)
    q = np.array([-2.8021424258917338, -0.98998881898801794, 1.9294642231261609, 1.0650461286415835,
                  0.5056561167004745, 1.6428820723578537, 1.0840288030851064])
    world = kinova.collision_world(scene)
    data, gdata = world.model.createData(), pin.GeometryData(world.geometry)
    pin.updateGeometryPlacements(world.model, data, world.geometry, gdata, kinova.to_pinocchio(q[None])[0])
    capsule = world.geometry.getGeometryId("link6_0")
    box = next(i for i, o in enumerate(world.geometry.geometryObjects) if "enclosure-top" in o.name)
    centre = gdata.oMg[box].actInv(gdata.oMg[capsule].translation)
    assert np.all(np.abs(centre) < world.geometry.geometryObjects[box].geometry.halfSide)
    assert world.in_collision(q) and world.collides(q)
    assert world.any_in_collision(q[None]) and kinova.in_collision(q, scene)
    assert kinova.clearance(q, scene) < -0.1


def test_a_one_joint_arm_plans():
    robot = aw.Robot.planar([10.0])
    assert robot.is_planar and robot.tip_jacobian([0.3]).shape == (6, 1)
    result = aw.plan(robot, (0.0, 10.0), seed=0)
    assert result.success and abs(result.q[0] - np.pi / 2) < 1e-6  # the only configuration that reaches it
    assert not aw.plan(robot, (3.0, 0.0), seed=0, max_iter=20).success  # inside the reach, off the circle


def test_planar_robot_names_are_escaped_in_the_urdf():
    name = 'arm" /><link name="evil"/><robot name="x & <y>'
    robot = aw.Robot.planar([10.0, 10.0], name=name)
    assert robot.name == name and robot.nq == 2
    assert "evil" not in [f.name for f in robot.model.frames]

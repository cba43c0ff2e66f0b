"""Getting a robot in: Pinocchio models (RobotWrapper, (model, collision_model)) and SRDF named states."""

import json
import pickle

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.library import example_robot_data_dir, robot_path

needs_erd = pytest.mark.skipif(example_robot_data_dir() is None, reason="needs the 'robots' extra (example-robot-data)")
PANDA_FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


def _random_configurations(robot, n, seed=0):
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper, (n, robot.nq))


def test_a_robot_from_separately_built_pinocchio_models_answers_like_the_urdf_robot():
    path = str(robot_path("panda-lite"))
    model, collision, visual = pin.buildModelsFromUrdf(path)  # Pinocchio's own loader, not armswarm's
    ours = aw.Robot.from_pinocchio((model, collision, visual), tip="flange")
    reference = aw.load_robot("panda-lite")
    assert ours.joint_names == reference.joint_names and ours.tip == reference.tip
    assert ours.self_collision_pairs == reference.self_collision_pairs
    Q = _random_configurations(reference, 200)
    np.testing.assert_allclose(ours.fk_pose(Q), reference.fk_pose(Q), atol=1e-12)
    scene = aw.load_scene("shelf")
    hits = reference.in_collision(Q, scene)
    assert 0 < hits.sum() < len(Q)  # the comparison sees both answers
    np.testing.assert_array_equal(ours.in_collision(Q, scene), hits)
    np.testing.assert_allclose(ours.clearance(Q, scene), reference.clearance(Q, scene), atol=1e-12)


def test_the_pinocchio_models_are_copied_so_later_changes_do_not_leak_in():
    model, collision, _ = pin.buildModelsFromUrdf(str(robot_path("panda-lite")))
    robot = aw.Robot.from_pinocchio(model, collision_model=collision, tip="flange")
    q = np.zeros(robot.nq) + 0.1
    before = robot.fk(q)
    model.jointPlacements[1] = pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0]))
    np.testing.assert_array_equal(robot.fk(q), before)


@needs_erd
def test_a_robot_wrapper_with_locked_fingers_and_an_srdf_is_the_catalogue_panda():
    share = example_robot_data_dir()
    reference = aw.load_robot("panda")
    wrapper = pin.RobotWrapper.BuildFromURDF(str(robot_path("panda")), [str(share.parent)])
    robot = aw.Robot.from_pinocchio(wrapper, tip="panda_hand_tcp", locked_joints=PANDA_FINGERS,
                                    srdf=reference.srdf_path)
    assert robot.nq == 7 and robot.joint_names == reference.joint_names
    assert robot.self_collision_pairs == reference.self_collision_pairs
    assert robot.named_states.keys() == reference.named_states.keys()
    Q = _random_configurations(reference, 40, seed=1)
    np.testing.assert_allclose(robot.fk_pose(Q), reference.fk_pose(Q), atol=1e-12)
    scene = aw.load_scene("shelf")
    np.testing.assert_array_equal(robot.in_collision(Q, scene), reference.in_collision(Q, scene))
    # aw.Robot(wrapper) is the same conversion; worker processes get it through pickling
    again = pickle.loads(pickle.dumps(aw.Robot(wrapper, tip="panda_hand_tcp", locked_joints=PANDA_FINGERS)))
    np.testing.assert_allclose(again.fk(Q), reference.fk(Q), atol=1e-12)
    assert again.visual_model is not None and again.visual_model.ngeoms > 0


def test_pickled_pinocchio_robots_and_their_hulls_come_back_equal():
    model, collision, _ = pin.buildModelsFromUrdf(str(robot_path("panda-lite")))
    robot = aw.Robot.from_pinocchio((model, collision), tip="flange")
    back = pickle.loads(pickle.dumps(robot))
    Q = _random_configurations(robot, 50, seed=2)
    scene = aw.load_scene("shelf")
    np.testing.assert_array_equal(back.fk(Q), robot.fk(Q))
    np.testing.assert_array_equal(back.in_collision(Q, scene), robot.in_collision(Q, scene))


def test_plan_with_a_wrapper_names_the_conversion_and_bad_inputs_say_what_is_accepted():
    model, collision, _ = pin.buildModelsFromUrdf(str(robot_path("planar5")))
    with pytest.raises(aw.InvalidInputError, match=r"Robot\.from_pinocchio"):
        aw.plan((model, collision), (22, 22))
    with pytest.raises(aw.InvalidInputError, match="collision_model="):
        aw.Robot.from_pinocchio(model)
    with pytest.raises(aw.InvalidInputError, match="RobotWrapper"):
        aw.Robot.from_pinocchio("arm.urdf")
    with pytest.raises(aw.InvalidInputError, match=r"Robot\(\) takes URDF text"):
        aw.Robot(b"<robot/>")
    # the converted robot plans like the URDF one
    robot = aw.Robot.from_pinocchio((model, collision), tip="tip")
    assert aw.plan(robot, (22, 22), aw.paper_scene(2), seed=0).success


# ----------------------------------------------------------------- SRDF named states
SRDF = """<?xml version="1.0"?>
<robot name="planar5">
  <group name="arm"><chain base_link="base_link" tip_link="tip"/></group>
  <group_state name="folded" group="arm">
    <joint name="joint1" value="0.5"/><joint name="joint2" value="1.5"/><joint name="joint3" value="1.5"/>
    <joint name="joint4" value="1.5"/><joint name="joint5" value="1.5"/>
  </group_state>
  <group_state name="raised" group="arm">
    <joint name="joint1" value="1.2"/><joint name="gripper" value="0.04"/>
  </group_state>
</robot>
"""


@pytest.fixture
def planar_with_states(tmp_path):
    srdf = tmp_path / "planar5.srdf"
    srdf.write_text(SRDF)
    return aw.load_robot("planar5", srdf=srdf)


def test_named_states_come_from_the_srdf_group_states(planar_with_states):
    states = planar_with_states.named_states
    assert list(states) == ["folded", "raised"]
    np.testing.assert_array_equal(states["folded"], [0.5, 1.5, 1.5, 1.5, 1.5])
    # joints a state does not name stay at the reference (zeros clipped); joints of no such name are ignored
    np.testing.assert_array_equal(states["raised"], [1.2, 0, 0, 0, 0])
    assert aw.load_robot("planar5").named_states == {}


def test_a_named_start_is_that_configuration_and_unknown_names_list_the_known(planar_with_states):
    robot = planar_with_states
    plan = aw.plan(robot, (22, 22), start="raised", seed=0)
    np.testing.assert_array_equal(plan.start, robot.named_states["raised"])
    np.testing.assert_array_equal(plan.path[0], robot.named_states["raised"])
    with pytest.raises(aw.UnknownChoiceError, match="folded, raised"):
        aw.plan(robot, (22, 22), start="ready")
    with pytest.raises(aw.InvalidInputError, match="has none"):
        aw.plan(aw.load_robot("planar5"), (22, 22), start="ready")


def test_a_colliding_start_names_pair_clearance_limits_and_a_free_named_state(planar_with_states):
    robot = planar_with_states
    # "folded" folds the arm onto itself (joints at the paper's 90 deg limits would, too)
    folded = robot.named_states["folded"]
    assert robot.in_collision(folded)
    scene = aw.paper_scene(0)
    start = np.array([0.0, np.pi / 2, np.pi / 2, np.pi / 2, 0.0])  # a closed square: link 4 crosses link 1
    assert robot.in_collision(start)
    with pytest.raises(aw.InvalidInputError) as info:
        aw.plan(robot, (22, 22), scene, start=start)
    text = str(info.value)
    pair = robot.colliding_pairs(start)[0]
    assert f"{pair[0]} with {pair[1]}" in text
    assert f"clearance {robot.clearance(start):.3g}" in text
    assert "joint2=1.571 (upper limit), joint3=1.571 (upper limit), joint4=1.571 (upper limit)" in text
    assert "joint1=" not in text and "joint5=" not in text
    assert "start='raised' (free: raised)" in text


@needs_erd
def test_the_panda_has_its_srdf_default_state_and_plans_from_it(panda):
    assert list(panda.named_states) == ["default"]
    np.testing.assert_allclose(panda.named_states["default"], [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])
    plan = aw.plan(panda, (0.5, 0.2, 0.5), start="default", seed=0, tol=1e-3)
    assert plan.success
    np.testing.assert_array_equal(plan.start, panda.named_states["default"])


def test_the_cli_starts_from_a_named_state_of_an_srdf(tmp_path, capsys):
    from armswarm.cli import main

    srdf = tmp_path / "planar5.srdf"
    srdf.write_text(SRDF)
    assert main(["plan", "--goal", "22", "22", "--seed", "0", "--srdf", str(srdf), "--start", "raised", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["start"] == [1.2, 0, 0, 0, 0]
    assert main(["plan", "--goal", "22", "22", "--srdf", str(srdf), "--start", "ready"]) == 2
    assert "unknown named state of 'planar5' 'ready'; valid choices: folded, raised" in capsys.readouterr().err

"""plan_cartesian(): straight tool lines, re-checked with kinematics and collision models built apart from armswarm's."""

import json

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.bench.exact_check import independent_model
from armswarm.cli import main

Q_PANDA = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q_PLANAR = np.array([0.5, -0.4, -0.4, -0.3, -0.2])


class Kinematics:
    """The tip's pose by a Pinocchio model built afresh from the robot's URDF (not armswarm's Robot)."""

    def __init__(self, robot):
        self.model = pin.buildModelFromUrdf(str(robot.urdf_path))
        assert [self.model.names[j] for j in range(1, self.model.njoints)] == list(robot.joint_names)
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(robot.tip)

    def poses(self, Q):
        out = []
        for q in np.atleast_2d(Q):
            pin.framesForwardKinematics(self.model, self.data, q)
            out.append(self.data.oMf[self.frame].homogeneous.copy())
        return np.array(out)


def dense(path, per_segment=200):
    """Points along every straight joint segment of ``path``, with their fraction-based line parameters."""
    f = np.linspace(0.0, 1.0, per_segment + 1)
    return np.concatenate([a + f[:, None] * (b - a) for a, b in zip(path[:-1], path[1:])])


def distance_to_segment(points, a, b):
    d = b - a
    f = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(points - (a + f[:, None] * d), axis=1)


def angle(Ra, Rb):
    return float(np.linalg.norm(pin.log3(Ra.T @ Rb)))


def test_a_20_cm_line_in_free_space_is_followed_within_1_mm_and_001_rad_on_an_independent_model(panda_lite):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    end = pose0[:3, 3] + [0.0, 0.2, 0.0]
    result = aw.plan_cartesian(panda_lite, [end], start=Q_PANDA)
    assert result.success and result.status == "followed" and result.fraction == 1.0
    assert result.max_deviation == 1e-3 and result.max_rotation_deviation == 0.01
    kin = Kinematics(panda_lite)
    np.testing.assert_array_equal(result.path[0], Q_PANDA)
    for Q in (dense(result.path), result.trajectory.sample(1e-3).q):  # the joint polyline, then the timed motion
        poses = kin.poses(Q)
        off_line = distance_to_segment(poses[:, :3, 3], pose0[:3, 3], end)
        turned = max(angle(pose0[:3, :3], R) for R in poses[:, :3, :3])
        assert off_line.max() <= 1e-3 and turned <= 0.01
        assert off_line.max() <= result.deviation + 1e-12 and turned <= result.rotation_deviation + 1e-12  # a bound
    assert np.linalg.norm(kin.poses(result.path[-1])[0, :3, 3] - end) <= 1e-4
    assert np.all(np.diff(result.path_s) > 0) and result.path_s[-1] == 1.0


def test_the_timed_motion_keeps_the_joint_limits_and_runs_from_the_start_to_the_end(panda_lite):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    result = aw.plan_cartesian(panda_lite, [pose0[:3, 3] + [0.1, 0.0, -0.1]], start=Q_PANDA, velocity_scale=0.5)
    traj = result.trajectory
    v, a = aw.path.joint_limits_for_timing(panda_lite, velocity_scale=0.5)
    assert np.all(np.abs(traj.qd) <= v * (1 + 1e-9)) and np.all(np.abs(traj.qdd) <= a * (1 + 1e-9))
    np.testing.assert_allclose(traj.q[0], Q_PANDA, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], result.path[-1], atol=1e-12)
    # velocity integrates to the motion: the samples are one consistent curve
    fine = traj.sample(1e-4)
    np.testing.assert_allclose(np.diff(fine.q, axis=0), 0.5 * (fine.qd[1:] + fine.qd[:-1]) * np.diff(fine.t)[:, None],
                               atol=1e-6)
    stopped = aw.plan_cartesian(panda_lite, [pose0[:3, 3] + [0.1, 0.0, -0.1]], start=Q_PANDA, timing="stop")
    assert stopped.trajectory.timing == "stop" and stopped.trajectory.duration > traj.duration


def test_a_line_through_a_box_stops_before_it_and_the_prefix_is_free_on_an_independent_exact_model(panda_lite):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    end = pose0[:3, 3] + [0.3, 0.0, 0.0]
    wall = aw.Box(size=(0.05, 0.6, 0.6), center=pose0[:3, 3] + [0.2, 0.0, 0.0], name="wall")
    result = aw.plan_cartesian(panda_lite, [end], [wall], start=Q_PANDA)
    assert not result.success and result.status == "collision" and 0 < result.fraction < 1
    assert "wall" in result.reason and result.reason in result.message
    model, geometry = independent_model(panda_lite, aw.Scene([wall]))
    data, gdata = model.createData(), pin.GeometryData(geometry)
    for q in [*dense(result.path, 50), *result.trajectory.sample(2e-3).q]:
        assert not pin.computeCollisions(model, data, geometry, gdata, q, True)
    # and the line really is blocked: the arm in the wall somewhere between the end of the prefix and the line's end
    rest = aw.plan_cartesian(panda_lite, [end], start=Q_PANDA)
    beyond = dense(rest.path[np.searchsorted(rest.path_s, result.path_s[-1]):], 20)
    assert any(pin.computeCollisions(model, data, geometry, gdata, q, True) for q in beyond)


def test_a_line_out_of_reach_stops_where_the_workspace_ends_and_says_so(panda_lite):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    end = pose0[:3, 3] + [1.0, 0.0, 0.0]
    result = aw.plan_cartesian(panda_lite, [end], start=Q_PANDA)
    assert not result.success and result.status == "out_of_reach" and 0 < result.fraction < 1
    assert "workspace" in result.reason and result.segment == 0
    poses = Kinematics(panda_lite).poses(dense(result.path, 50))
    assert distance_to_segment(poses[:, :3, 3], pose0[:3, 3], end).max() <= 1e-3
    # the prefix reaches as far along the line as the fraction says
    reached = Kinematics(panda_lite).poses(result.path[-1])[0, :3, 3]
    assert np.linalg.norm(reached - pose0[:3, 3]) == pytest.approx(result.fraction * 1.0, abs=1e-3)


def test_a_pose_line_turns_by_slerp_on_the_independent_model(panda_lite):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    turned = pose0.copy()
    turned[:3, :3] = pin.exp3(np.array([0.0, 0.0, 0.4])) @ pose0[:3, :3]
    turned[:3, 3] += [0.0, 0.1, 0.0]
    last = turned.copy()
    last[:3, 3] += [0.0, 0.0, 0.1]
    result = aw.plan_cartesian(panda_lite, [pin.SE3(turned), last], start=Q_PANDA)
    assert result.success and result.segment == 1
    kin = Kinematics(panda_lite)
    commanded = [pose0, turned, last]
    for a, b, sa, sb in zip(result.path[:-1], result.path[1:], result.path_s[:-1], result.path_s[1:]):
        f = np.linspace(0, 1, 41)
        poses = kin.poses(a + f[:, None] * (b - a))
        k = int(np.floor(min(sa, sb)))
        A, B = commanded[k], commanded[k + 1]
        assert distance_to_segment(poses[:, :3, 3], A[:3, 3], B[:3, 3]).max() <= 1e-3
        omega = pin.log3(A[:3, :3].T @ B[:3, :3])
        for x, R in zip(sa + f * (sb - sa) - k, poses[:, :3, :3]):
            assert angle(A[:3, :3] @ pin.exp3(x * omega), R) <= 0.01


def test_the_planar_arm_follows_a_line_in_its_plane_with_a_default_of_a_thousandth_of_its_reach(planar5):
    pose0 = planar5.fk_pose(Q_PLANAR)
    end = pose0[:3, 3] + [-8.0, 4.0, 0.0]
    result = aw.plan_cartesian(planar5, [end[:2].tolist() + [0.0]], start=Q_PLANAR)
    assert result.success and result.max_deviation == pytest.approx(50 / 1000)
    poses = Kinematics(planar5).poses(dense(result.path))
    assert distance_to_segment(poses[:, :3, 3], pose0[:3, 3], end).max() <= 0.05
    assert np.abs(poses[:, 2, 3]).max() <= 1e-9
    assert max(angle(pose0[:3, :3], R) for R in poses[:, :3, :3]) <= 0.01
    folded = aw.plan_cartesian(planar5, [(pose0[:3, 3] * 0.1).tolist()], start=Q_PLANAR)
    assert folded.status == "joint_limit" and 0 < folded.fraction < 1 and "limit" in folded.reason


def test_the_same_call_gives_the_same_path_and_the_page_draws_the_line(panda_lite, tmp_path):
    pose0 = panda_lite.fk_pose(Q_PANDA)
    a = aw.plan_cartesian(panda_lite, [pose0[:3, 3] + [0.0, -0.1, 0.0]], start=Q_PANDA)
    b = aw.plan_cartesian(panda_lite, [pose0[:3, 3] + [0.0, -0.1, 0.0]], start=Q_PANDA)
    np.testing.assert_array_equal(a.path, b.path)
    page = a.save_html(tmp_path / "line.html")
    assert "commanded line" in page.read_text()
    data = json.loads(json.dumps(a.to_dict()))
    assert data["success"] and data["fraction"] == 1.0 and len(data["path"]) == len(a.path)
    assert data["joint_names"] == list(panda_lite.joint_names)
    assert "SUCCESS [followed]" in a.summary()


@pytest.mark.parametrize("poses, words", [
    ([], "empty"),
    (np.zeros((0, 3)), "empty"),
    ([[0.5, np.nan, 0.5]], "finite"),
    ([[0.5, 0.1, 0.5, 0.2]], "pose 0"),
    (np.zeros((2, 3, 3)), "shape"),
    ("up", "poses must be"),
])
def test_bad_poses_are_refused_with_what_is_allowed(panda_lite, poses, words):
    with pytest.raises(aw.InvalidInputError, match=words):
        aw.plan_cartesian(panda_lite, poses, start=Q_PANDA)


def test_bad_options_are_refused(panda_lite):
    end = [panda_lite.fk_pose(Q_PANDA)[:3, 3] + [0.1, 0, 0]]
    with pytest.raises(aw.InvalidInputError, match="max_deviation"):
        aw.plan_cartesian(panda_lite, end, start=Q_PANDA, max_deviation=-1)
    with pytest.raises(aw.UnknownChoiceError, match="padding"):
        aw.plan_cartesian(panda_lite, end, start=Q_PANDA, paddin=0.01)
    with pytest.raises(aw.InvalidInputError, match="toppra"):
        aw.plan_cartesian(panda_lite, end, start=Q_PANDA, timing="toppra")
    with pytest.raises(aw.InvalidInputError, match="no motion"):
        aw.plan_cartesian(panda_lite, [panda_lite.fk(Q_PANDA)], start=Q_PANDA)


def test_the_cli_exits_0_when_followed_1_when_partial_2_on_bad_input(capsys):
    start = ["--start", *map(str, Q_PANDA)]
    x, y, z = (f"{v:.6f}" for v in aw.load_robot("panda-lite").fk(Q_PANDA))  # argparse reads -1e-16 as an option
    assert main(["plan", "--robot", "panda-lite", "--cartesian", x, "0.1", z, *start]) == 0
    assert "SUCCESS [followed]" in capsys.readouterr().out
    code = main(["plan", "--robot", "panda-lite", "--cartesian", str(float(x) + 1.0), y, z, *start, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 1 and data["status"] == "out_of_reach" and 0 < data["fraction"] < 1
    assert main(["plan", "--robot", "panda-lite", "--cartesian", x, y, *start]) == 2
    assert "three values each" in capsys.readouterr().err


def test_the_mesh_panda_follows_a_line_down_onto_a_table_checked_on_its_hulls_and_its_meshes(panda):
    start = panda.named_states["default"]
    pose0 = panda.fk_pose(start)
    end = pose0[:3, 3] + [0.0, 0.0, -0.2]
    table = aw.Box(size=(0.2, 0.2, 0.05), center=(end[0], end[1], end[2] - 0.06), name="table")
    result = aw.plan_cartesian(panda, [end], [table], start=start)
    assert result.success and result.deviation <= 1e-3
    model, geometry = independent_model(panda, aw.Scene([table]))  # the URDF's meshes, the fingers locked
    data, gdata = model.createData(), pin.GeometryData(geometry)
    frame = model.getFrameId(panda.tip)
    for q in dense(result.path, 50):
        assert not pin.computeCollisions(model, data, geometry, gdata, q, True)
        pin.framesForwardKinematics(model, data, q)
        assert distance_to_segment(data.oMf[frame].translation[None], pose0[:3, 3], end)[0] <= 1e-3

"""Results out and pose goals in: joint names in JSON and CSV, the batch IK API, orientations everywhere."""

import csv
import json
import math

import numpy as np
import pytest

import armswarm as aw
from armswarm.batch import BatchGoal, read_goals, run_batch, solution_columns
from armswarm.cli import main
from armswarm.executor import Executor, task_seed

GOALS = [(22, 22), (20, 10), (30, 0), (0, 30), (10, 25), (90, 0)]  # planar5; the last beyond its reach


def rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rx(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def quaternion_by_hand(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def angle_between(Ra, Rb):
    return math.acos(max(-1.0, min(1.0, (np.trace(Ra.T @ Rb) - 1) / 2)))


# ----------------------------------------------------------------- joint names, tip frame, null rotation error
def test_to_dict_names_the_joints_and_tip_and_a_position_goal_has_no_rotation_error(planar5):
    data = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0).to_dict()
    assert data["joint_names"] == ["joint1", "joint2", "joint3", "joint4", "joint5"] and data["tip_frame"] == "tip"
    assert len(data["q"]) == len(data["joint_names"])
    assert data["rotation_error"] is None and data["rot_tol"] is None
    json.dumps(data)


def test_a_pose_plan_reports_its_rotation_error_in_json_and_row(panda_lite):
    pose = panda_lite.fk_pose(panda_lite.clip([0.3, -0.4, 0.1, -2.0, 0.2, 1.8, 0.5]))
    result = aw.plan(panda_lite, pose, seed=0, tol=1e-3)
    assert result.success
    angle = angle_between(pose[:3, :3], panda_lite.fk_pose(result.q)[:3, :3])
    assert result.to_dict()["rotation_error"] == pytest.approx(angle, abs=1e-7)
    assert result.row()["rotation_error"] == pytest.approx(angle, abs=1e-7)


# ----------------------------------------------------------------- solve_many
def test_solve_many_gives_arrays_that_reach_the_goals_and_match_the_batch_csv(planar5, tmp_path):
    scene = aw.paper_scene(2)
    many = aw.solve_many(planar5, GOALS, scene, seed=3)
    assert many.q.shape == (6, 5) and many.success.shape == many.error.shape == many.status.shape == (6,)
    assert list(many.status[:-1]) == ["converged"] * 5 and many.status[-1] == "unreachable"
    assert many.success.tolist() == [True] * 5 + [False]
    positions = np.array([(x, y, 0.0) for x, y in GOALS])
    np.testing.assert_allclose(many.error, np.linalg.norm(planar5.fk(many.q) - positions, axis=1), atol=1e-12)
    assert np.all(many.error[:5] <= 0.1) and not planar5.in_collision(many.q[:5], scene).any()
    assert np.isnan(many.rotation_error).all() and many.joint_names == tuple(planar5.joint_names)
    assert many.seed.tolist() == [task_seed(3, str(i)) for i in range(6)]
    assert "5 of 6 goals solved" in repr(many)
    # the same goals as a goals CSV without ids: the same answers
    (tmp_path / "g.csv").write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in GOALS))
    run_batch(planar5, read_goals(tmp_path / "g.csv"), tmp_path / "out.csv", scene=scene, seed=3)
    with open(tmp_path / "out.csv", newline="") as fh:
        rows = {r["id"]: r for r in csv.DictReader(fh)}
    for i in range(6):
        assert [float(rows[str(i)][f"q{j}"]) for j in range(5)] == many.q[i].tolist()
        # equal, not close: both are the rounded clearance (one ulp apart in threaded plan() calls, #24)
        assert float(rows[str(i)]["clearance"]) == many.clearance[i]
        assert float(rows[str(i)]["error"]) == many.error[i] and rows[str(i)]["success"] == str(many.success[i])


def test_solve_many_is_the_same_on_every_executor_and_takes_pose_arrays(panda_lite):
    rng = np.random.default_rng(7)
    poses = panda_lite.fk_pose(rng.uniform(panda_lite.lower, panda_lite.upper, (3, 7)) * 0.6)
    here = aw.solve_many(panda_lite, poses, seed=1, tol=1e-3)
    with Executor(workers=2, progress=False) as pool:
        there = aw.solve_many(panda_lite, poses, seed=1, tol=1e-3, executor=pool)
    np.testing.assert_array_equal(here.q, there.q)
    np.testing.assert_array_equal(here.success, there.success)
    assert here.success.all()
    for pose, q, rot in zip(poses, here.q, here.rotation_error):
        reached = panda_lite.fk_pose(q)
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) <= 1e-3
        assert rot == pytest.approx(angle_between(pose[:3, :3], reached[:3, :3]), abs=1e-7) and rot <= 0.01


def test_solve_many_refuses_bad_goals_with_the_index(planar5):
    with pytest.raises(aw.InvalidInputError, match=r"goals\[1\]"):
        aw.solve_many(planar5, [(1, 2), (1, 2, 3, 4, 5)])
    with pytest.raises(aw.InvalidInputError, match="empty"):
        aw.solve_many(planar5, [])


# ----------------------------------------------------------------- pose goals in the goals CSV
def test_goal_orientations_from_quaternion_or_rpy_columns(tmp_path):
    (tmp_path / "q.csv").write_text("id,x,y,z,qw,qx,qy,qz\na,1,2,3,0,0,0,1\nb,1,2,3,,,,\n")
    a, b = read_goals(tmp_path / "q.csv")
    np.testing.assert_allclose(quaternion_by_hand(*a.orientation), rz(math.pi), atol=1e-12)
    assert b.orientation is None  # empty orientation cells: a position goal
    roll, pitch, yaw = 0.3, -0.5, 1.1
    (tmp_path / "r.csv").write_text(f"x,y,z,Roll,Pitch,Yaw\n1,2,3,{roll},{pitch},{yaw}\n")
    (goal,) = read_goals(tmp_path / "r.csv")
    # URDF rpy: about the fixed x, then y, then z axes
    np.testing.assert_allclose(quaternion_by_hand(*goal.orientation), rz(yaw) @ ry(pitch) @ rx(roll), atol=1e-12)
    assert goal.orientation[0] >= 0


@pytest.mark.parametrize("text, message", [
    ("x,y,z,qw,qx,qy\n1,2,3,1,0,0\n", "not qz"),
    ("x,y,z,qw,qx,qy,qz,roll,pitch,yaw\n1,2,3,1,0,0,0,0,0,0\n", "keep one"),
    ("x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,1\n", "line 2: a quaternion .* norm 1"),
    ("x,y,z,roll,pitch,yaw\n1,2,3,0,,0\n", "line 2: pitch = '' is not a number"),
])
def test_bad_orientation_columns_are_refused_with_the_line(tmp_path, text, message):
    (tmp_path / "g.csv").write_text(text)
    with pytest.raises(aw.InvalidInputError, match=message):
        read_goals(tmp_path / "g.csv")


def test_a_pose_batch_writes_orientation_rotation_error_and_joint_named_columns(panda_lite, tmp_path):
    q_goal = panda_lite.clip([0.3, -0.4, 0.1, -2.0, 0.2, 1.8, 0.5])
    pose = panda_lite.fk_pose(q_goal)
    w, x, y, z = aw.batch.matrix_quaternion(pose[:3, :3])
    (tmp_path / "g.csv").write_text(f"id,x,y,z,qw,qx,qy,qz\np,{','.join(repr(float(v)) for v in pose[:3, 3])},{w},{x},{y},{z}\n"
                                    f"only,0.5,0.1,0.4,,,,\n")
    out = tmp_path / "out.csv"
    run_batch(panda_lite, read_goals(tmp_path / "g.csv"), out, seed=0, tol=1e-3)
    with open(out, newline="") as fh:
        rows = {r["id"]: r for r in csv.DictReader(fh)}
        fh.seek(0)
        header = next(csv.reader(fh))
    assert header == solution_columns(panda_lite.joint_names, pose=True)
    assert header[4:8] == ["qw", "qx", "qy", "qz"] and "rotation_error" in header
    row = rows["p"]
    q = np.array([float(row[name]) for name in panda_lite.joint_names])
    assert q.tolist() == [float(row[f"q{i}"]) for i in range(7)]  # named columns repeat q0..q6
    assert row["success"] == "True"
    reached = panda_lite.fk_pose(q)
    goal_rotation = quaternion_by_hand(*(float(row[c]) for c in ("qw", "qx", "qy", "qz")))
    assert float(row["rotation_error"]) == pytest.approx(angle_between(goal_rotation, reached[:3, :3]), abs=1e-7)
    assert float(row["rotation_error"]) <= 0.01
    assert rows["only"]["qw"] == "" and rows["only"]["rotation_error"] == ""


def test_batch_json_names_the_joints_and_the_summary_says_attempted(planar5, tmp_path, capsys):
    (tmp_path / "g.csv").write_text("x,y\n22,22\n90,0\n")
    args = ["batch", "--goals", str(tmp_path / "g.csv"), "--out", str(tmp_path / "o.csv"), "--workers", "1"]
    assert main([*args, "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["joint_names"] == planar5.joint_names and data["tip_frame"] == "tip"
    assert main([*args, "--overwrite"]) == 1
    out = capsys.readouterr().out
    assert "1 of 2 goals solved, 1 failed; 2 goals attempted in this run" in out and "solved now" not in out


# ----------------------------------------------------------------- pose goals on the command line
def test_cli_pose_goals_with_rpy_or_quaternion_are_the_same_goal(capsys):
    yaw = 0.7
    base = ["plan", "--robot", "panda-lite", "--goal", "0.4", "0.2", "0.5", "--seed", "0", "--json"]
    main([*base, "--rpy", "3.141592653589793", "0", str(yaw)])
    by_rpy = json.loads(capsys.readouterr().out)
    expected = rz(yaw) @ rx(math.pi)
    w, x, y, z = aw.batch.matrix_quaternion(expected)
    main([*base, "--quat", repr(w), repr(x), repr(y), repr(z)])
    by_quat = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(by_rpy["goal_rotation"], expected, atol=1e-12)
    np.testing.assert_allclose(by_quat["goal_rotation"], expected, atol=1e-12)
    assert by_rpy["success"] and by_rpy["rotation_error"] <= 0.01
    assert main(["plan", "--goal", "1", "2", "--quat", "1", "0", "0", "0"]) == 2
    assert "needs --goal X Y Z" in capsys.readouterr().err
    assert main(["plan", "--goal", "1", "2", "3", "--quat", "2", "0", "0", "0"]) == 2
    assert "norm 1" in capsys.readouterr().err


def test_goals_json_takes_positions_quaternions_rpy_and_4x4_poses(tmp_path):
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rz(0.4) @ rx(0.2), [0.1, 0.2, 0.3]
    items = [{"id": "p", "position": [1, 2, 3]}, {"position": [1, 2, 0], "quat": [0, 1, 0, 0]},
             {"position": [1, 2, 3], "rpy": [0.2, 0, 0.4]}, {"pose": pose.tolist()}]
    (tmp_path / "g.json").write_text(json.dumps(items))
    goals = read_goals(tmp_path / "g.json")
    assert [g.id for g in goals] == ["p", "1", "2", "3"]
    assert goals[0] == BatchGoal("p", (1.0, 2.0, 3.0), None) and goals[1].position == (1.0, 2.0, 0.0)
    np.testing.assert_allclose(quaternion_by_hand(*goals[1].orientation), rx(math.pi), atol=1e-12)
    for g in goals[2:]:
        np.testing.assert_allclose(quaternion_by_hand(*g.orientation), pose[:3, :3], atol=1e-12)
    np.testing.assert_allclose(goals[3].position, pose[:3, 3])
    (tmp_path / "bad.json").write_text(json.dumps([{"position": [1, 2, 3], "quat": [1, 0, 0, 0], "rpy": [0, 0, 0]}]))
    with pytest.raises(aw.InvalidInputError, match="goal 0: a pose needs exactly one orientation"):
        read_goals(tmp_path / "bad.json")
    (tmp_path / "bad.json").write_text(json.dumps([{"pose": np.eye(3).tolist()}]))
    with pytest.raises(aw.InvalidInputError, match="goal 0:"):
        read_goals(tmp_path / "bad.json")


def test_joint_names_that_clash_with_csv_columns_get_a_prefix(tmp_path):
    from armswarm.urdf import planar_urdf

    urdf = planar_urdf([10, 10], name="clash").replace('"joint1"', '"x"').replace('"joint2"', '"status"')
    robot = aw.Robot.from_urdf_string(urdf, tip="tip")
    assert robot.joint_names == ["x", "status"]
    out = tmp_path / "o.csv"
    run_batch(robot, [BatchGoal("a", (12.0, 5.0, 0.0))], out)
    with open(out, newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert list(row)[-5:-3] == ["q_x", "q_status"]
    assert (row["q_x"], row["q_status"]) == (row["q0"], row["q1"]) and row["x"] == "12.0"

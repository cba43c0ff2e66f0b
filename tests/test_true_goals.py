"""Nothing true is refused (issue 22): a tool point between open fingers, the nearest full-turn
equivalent, orientations copied from other tools, and the smaller items of the same pass."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest
import yaml

import armswarm as aw
from armswarm import search
from armswarm.bench.mbm import parse_request
from armswarm.cli import main
from armswarm.goal import Goal, pose_matrix
from armswarm.library import example_robot_data_dir, robot_path
from armswarm.problem import infeasible_reason
from armswarm.result import Plan, SearchReport
from armswarm.viz.arm import ArmDrawing
from armswarm.viz.plan_html import INLINE_MAX_FACES

needs_erd = pytest.mark.skipif(example_robot_data_dir() is None, reason="needs the 'robots' extra (example-robot-data)")
MBM = "tests/data/mbm"


# ----------------------------------------------------------------- 3. a grasp pose is not "inside an obstacle"
def test_a_cube_between_the_open_fingers_is_no_reason_to_refuse_the_grasp_pose():
    robot = aw.load_robot("mbm-panda")  # tip panda_grasptarget, between fingers fixed open
    q = robot.named_states["ready"]
    pose = robot.fk_pose(q)
    cube = aw.Box((0.03, 0.03, 0.03), tuple(pose[:3, 3]), name="cube")
    assert cube.name in aw.Scene([cube]).obstacles_containing(pose[:3, 3])  # the tool point is inside the cube
    assert not robot.in_collision(q, [cube])  # and q, a witness, reaches the pose collision-free
    assert not robot.tip_inside_body
    assert infeasible_reason(aw.build_problem(robot, pose, [cube], start=q)) is None
    p = aw.plan(robot, pose, [cube], start=q, seed=0, path=False)
    assert p.success and p.status == "converged"


def test_the_motionbenchmaker_cage_grasp_pose_is_planned_not_refused():
    robot = aw.load_robot("mbm-panda")
    scene = aw.Scene.from_moveit(f"{MBM}/cage_panda/scene0001.yaml")
    with open(f"{MBM}/cage_panda/request0001.yaml") as f:
        start, q_goal = parse_request(yaml.safe_load(f), robot.joint_names)
    pose = robot.fk_pose(q_goal)
    assert scene.obstacles_containing(pose[:3, 3]) == ["Cube1"]  # the object to grasp holds the tool point
    assert not robot.in_collision(q_goal, scene)  # the benchmark's own goal configuration is free
    problem = aw.build_problem(robot, pose, scene, start=start)
    assert infeasible_reason(problem) is None


def test_a_flange_tip_inside_an_obstacle_is_still_refused_at_once(panda_lite):
    q = panda_lite.clip(np.full(7, 0.4))
    tip = panda_lite.fk(q)
    box = aw.Box((0.1, 0.1, 0.1), tuple(tip), name="crate")
    assert panda_lite.tip_inside_body  # the flange lies in the last link's own geometry
    p = aw.plan(panda_lite, tip, [box], seed=0)
    assert p.status == "infeasible" and "goal lies inside crate" in p.message and p.evaluations == 0


# ----------------------------------------------------------------- 4. the nearest full-turn equivalent
def _by_brute_force(robot, q, start):
    """Each joint of ``q`` at the value q_j + 2 pi m (m in -3..3) nearest ``start_j`` within the limits,
    for revolute joints whose range spans a full turn."""
    out = q.copy()
    for j in range(robot.nq):
        if robot.upper[j] - robot.lower[j] < 2 * math.pi - 1e-9:
            continue
        values = [q[j] + 2 * math.pi * m for m in range(-3, 4)]
        values = [v for v in values if robot.lower[j] - 1e-9 <= v <= robot.upper[j] + 1e-9]
        out[j] = min(values, key=lambda v: abs(v - start[j]))
    return out


@needs_erd
def test_a_ur5_answer_a_full_turn_away_gets_the_equivalent_nearest_the_start(monkeypatch):
    ur5 = aw.load_robot("ur5")  # every joint but the elbow has limits of +-2 pi
    start = ur5.clip(np.zeros(6))
    pose = ur5.fk_pose(np.array([-2.059, -4.395, -0.312, 3.724, -3.385, -5.629]))
    near = aw.plan(ur5, pose, (), start=start, seed=0, path=False)
    with monkeypatch.context() as m:  # the same search without the choice of turns
        m.setattr(search, "nearest_turns", lambda robot, Q, reference: np.array(Q, dtype=float))
        m.setattr(search, "_nearest_turns", lambda problem, q: q)
        raw = aw.plan(ur5, pose, (), start=start, seed=0, path=False)
    assert raw.found_by == near.found_by == "start"  # the local solve from the start...
    assert np.abs(raw.q - start).max() > math.pi  # ...lands some joint more than half a turn away
    np.testing.assert_allclose(near.q, _by_brute_force(ur5, raw.q, start), atol=1e-12)
    assert np.abs(near.q - start).max() <= math.pi + 1e-9
    np.testing.assert_allclose(ur5.fk_pose(near.q), ur5.fk_pose(raw.q), atol=1e-9)  # the same pose
    assert near.success and not ur5.in_collision(near.q) and ur5.within_limits(near.q)


@needs_erd
def test_the_paper_pipeline_on_a_ur5_also_answers_with_the_nearest_turns():
    ur5 = aw.load_robot("ur5")
    start = ur5.clip(np.full(6, 0.2))
    for seed in range(3):
        p = aw.plan(ur5, (0.3, 0.3, 0.4), (), start=start, method="pso-c", seed=seed, path=False)
        assert p.success
        np.testing.assert_allclose(p.q, _by_brute_force(ur5, p.q, start), atol=1e-12)


# ----------------------------------------------------------------- 5. orientations copied from other tools
def test_a_quaternion_copied_with_four_digits_is_normalised_and_a_bad_one_says_how_to_fix_it():
    exact = pose_matrix([0.5, 0.0, 0.5], quat=[math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0])
    np.testing.assert_allclose(pose_matrix([0.5, 0.0, 0.5], quat=[0.7071, 0, 0.7071, 0]), exact, atol=1e-12)
    with pytest.raises(aw.InvalidInputError) as info:
        pose_matrix([0.5, 0.0, 0.5], quat=[0.7, 0, 0.7, 0])
    assert all(word in str(info.value) for word in ("norm 0.989949", "within 0.001", "divide it by its norm"))


def test_a_pin_se3_from_a_not_quite_unit_quaternion_is_the_rotation_meant():
    R = pin.Quaternion(0.7071, 0, 0.7071, 0).matrix()  # Eigen does not normalise: R R^T is 4e-5 off
    assert 1e-6 < np.abs(R @ R.T - np.eye(3)).max() <= 1e-4
    goal = Goal.parse(pin.SE3(R, np.array([0.5, 0.0, 0.5])), reach=1.0)
    np.testing.assert_allclose(goal.rotation @ goal.rotation.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(goal.rotation, exact_rotation := pose_matrix([0, 0, 0], rpy=[0, math.pi / 2, 0])[:3, :3],
                               atol=1e-4)
    assert np.linalg.det(exact_rotation) == pytest.approx(1.0)
    far = np.eye(4)
    far[2, 2] = 1.01
    with pytest.raises(aw.InvalidInputError) as info:
        Goal.parse(far, reach=1.0)
    assert all(w in str(info.value) for w in ("differs from the identity by 0.02", "tolerance 0.0001", "SVD"))
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(aw.InvalidInputError, match="a reflection"):
        Goal.parse(mirror, reach=1.0)


def test_the_cli_notes_the_normalised_quaternion_in_one_line(capsys):
    code = main(["plan", "--robot", "panda-lite", "--goal", "0.5", "0", "0.5", "--quat", "0.7071", "0", "0.7071", "0",
                 "--seed", "0", "--no-path"])
    err = capsys.readouterr().err.splitlines()
    assert code == 0 and err == ["armswarm: note: --quat 0.7071 0 0.7071 0 has norm 0.99999; normalised to "
                                 "0.707107 0 0.707107 0"]
    assert main(["plan", "--robot", "panda-lite", "--goal", "0.5", "0", "0.5", "--quat", "0.7", "0", "0.7", "0"]) == 2
    assert "(norm 0.989949); divide it by its norm" in capsys.readouterr().err


# ----------------------------------------------------------------- 6. the smaller items
@needs_erd
def test_a_panda_robot_wrapper_gets_the_catalogue_tip_and_locked_fingers():
    share = example_robot_data_dir()
    reference = aw.load_robot("panda")
    wrapper = pin.RobotWrapper.BuildFromURDF(str(robot_path("panda")), [str(share.parent)])
    robot = aw.Robot.from_pinocchio(wrapper)
    assert (robot.nq, robot.tip, robot.joint_names) == (7, reference.tip, reference.joint_names)
    assert robot.locked_joints == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0} == reference.locked_joints
    Q = reference.clip(np.random.default_rng(3).uniform(reference.lower, reference.upper, (5, 7)))
    np.testing.assert_allclose(robot.fk_pose(Q), reference.fk_pose(Q), atol=1e-12)
    kept = aw.Robot.from_pinocchio(wrapper, locked_joints={})  # asked to lock nothing: the fingers move
    assert kept.nq == 9 and kept.locked_joints == {}


def test_an_arm_without_a_gripper_keeps_its_last_link_as_the_tip(planar5, panda_lite):
    model, collision, _ = pin.buildModelsFromUrdf(str(robot_path("panda-lite")))
    robot = aw.Robot.from_pinocchio((model, collision))
    assert robot.nq == 7 and robot.locked_joints == {} and robot.tip == panda_lite.tip


@needs_erd
def test_a_panda_plans_inline_view_is_light_and_the_saved_page_keeps_the_meshes(tmp_path):
    panda = aw.load_robot("panda")
    light = ArmDrawing(panda, max_faces=INLINE_MAX_FACES)
    assert sum(len(p.mesh[1]) for p in light.parts) <= INLINE_MAX_FACES and 0 < light.cell < 0.02 * panda.reach
    assert [p.name for p in light.parts] == [p.name for p in ArmDrawing(panda, visuals=True, max_faces=None).parts]
    p = aw.plan(panda, (0.5, 0.2, 0.5), (), seed=0, path=False)
    inline = p._repr_html_()
    page = p.save_html(tmp_path / "plan.html").read_text()
    assert len(inline) < 2_000_000 < 4_000_000 < len(page)


@needs_erd
def test_the_clearance_is_the_moving_links_and_the_base_on_the_table_is_apart():
    panda, shelf = aw.load_robot("panda"), aw.load_scene("shelf")
    p = aw.plan(panda, (0.45, 0.0, 0.6), shelf, seed=0, path=False)
    assert p.success
    # the base stands 5 mm above the table in every configuration
    assert p.fixed_clearance == pytest.approx(0.005, abs=1e-4)
    assert p.clearance > 0.02 > p.fixed_clearance
    hulls = panda.convex_hulls  # the geometry the plan searched and measured on
    assert min(p.clearance, p.fixed_clearance) == pytest.approx(float(hulls.clearance(p.q, shelf)), abs=1e-5)
    # independently: without the table, the base is far from everything and the moving links set the minimum
    without_table = aw.Scene([ob for ob in shelf if ob.name != "table"])
    # (the fast model's GJK bounds lie its 2e-6 slack below coal's distances on the same hulls)
    assert float(hulls.clearance(p.q, without_table)) - 1e-5 <= p.clearance <= float(hulls.clearance(p.q, without_table))
    assert f"(links fixed to the world: {p.fixed_clearance:.4g})" in p.summary()


def test_an_unreachable_goal_says_whether_its_closest_configuration_collides(planar5):
    wall = aw.Scene([aw.Box((4, 4, 4), (0, 45, 0), name="wall")])
    p = aw.plan(planar5, (0, 60), wall, seed=0, path=False)
    assert p.status == "unreachable" and planar5.in_collision(p.q, wall)
    assert "it is in collision (link5_0 with obstacle:wall:0)" in p.message
    free = aw.plan(planar5, (0, 60), (), seed=0, path=False)
    assert free.status == "unreachable" and "it is collision-free" in free.message


def _plan(**fields):
    base = dict(success=False, status="max_iter", message="", q=np.zeros(5), error=0.094, clearance=1.0,
                time_s=0.1, method="auto: swarm (pso-c)", goal=np.zeros(3), tol=0.1, start=np.zeros(5))
    search = dict(iterations=100, evaluations=5000, history=np.zeros(3), swarm_error=2.1e-7, swarm_time_s=0.05,
                  polished=False, found_by="", swarm_q=np.ones(5))
    own = {k: v for k, v in fields.items() if k in base}
    return Plan(**{**base, **own}, search=SearchReport(**{**search, **{k: v for k, v in fields.items() if k not in own}}))


def test_the_summary_never_pairs_a_small_swarm_error_with_a_large_one_unexplained():
    text = _plan().summary()  # the manifold swarm's best is on the goal but collides: q is elsewhere
    assert "then no polish" not in text
    assert "error 9.400e-02 (from the closest configuration seen; the swarm's best: error 2.1e-07, not a " \
           "collision-free answer)" in text
    assert "(the swarm's 2.47, polished)" in _plan(from_swarm=True, polished=True, swarm_error=2.47,
                                                   error=1e-9).summary()
    assert "(the swarm's answer as it was)" in _plan(from_swarm=True, swarm_error=0.05, error=0.05).summary()


def test_rotation_error_of_a_position_goal_is_nan_null_and_nan(planar5, panda_lite):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0, path=False)
    many = aw.solve_many(planar5, [(22, 22)], aw.paper_scene(2))
    assert math.isnan(p.rotation_error) and p.to_dict()["rotation_error"] is None and math.isnan(many.rotation_error[0])
    assert json.loads(json.dumps(p.to_dict()))["rotation_error"] is None
    pose = panda_lite.fk_pose(panda_lite.clip(np.full(7, 0.3)))
    q = aw.plan(panda_lite, pose, (), seed=0, path=False)
    many = aw.solve_many(panda_lite, [pose])
    assert q.rotation_error == q.to_dict()["rotation_error"] <= 0.01
    assert many.rotation_error[0] == pytest.approx(q.rotation_error, abs=1e-9)  # its goal went through a quaternion


def test_no_path_with_a_trajectory_file_is_refused_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "f.csv"
    assert main(["plan", "--goal", "22", "22", "--no-path", "--trajectory-csv", str(out)]) == 2
    assert "--no-path plans none" in capsys.readouterr().err and not out.exists()


def test_misspelt_names_get_a_suggestion(planar5, capsys):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--goal", "22", "22", "--sede", "0"])
    assert info.value.code == 2
    assert "unrecognized arguments: --sede 0 (--sede: did you mean --seed?) (see armswarm plan --help)" in \
        capsys.readouterr().err
    with pytest.raises(aw.UnknownChoiceError, match="unknown plan\\(\\) option 'methd'; did you mean 'method'\\?"):
        aw.plan(planar5, (22, 22), methd="de")


def test_a_scene_rotation_in_degrees_is_refused_with_the_radians_to_write(tmp_path):
    path = tmp_path / "deg.toml"
    path.write_text('[[obstacles]]\ntype = "box"\ncenter = [0.5, 0, 0.3]\nsize = [0.1, 0.2, 0.3]\n'
                    'rotation = [0, 0, 45]\n')
    with pytest.raises(aw.SceneError, match=r"45 is more than a full turn.*rotation = \[0\.0, 0\.0, 0\.7854\]"):
        aw.Scene.from_file(path)
    path.write_text(path.read_text().replace("45", "0.7854"))
    box = aw.Scene.from_file(path).obstacles[0]
    np.testing.assert_allclose(np.array(box.rotation), pose_matrix([0, 0, 0], rpy=[0, 0, 0.7854])[:3, :3], atol=1e-12)


def test_batch_takes_a_start_and_plans_time_budget(planar5, tmp_path, capsys):
    from armswarm.cli import build_parser

    plan_args = build_parser().parse_args(["plan", "--goal", "1", "1"])
    batch_args = build_parser().parse_args(["batch", "--goals", "g.csv", "--out", "o.csv"])
    assert batch_args.time_budget == plan_args.time_budget == aw.PlanSettings().time_budget_s
    goals, out = tmp_path / "goals.csv", tmp_path / "out.csv"
    goals.write_text("x,y\n22,22\n")
    start = ["-0.3", "0.2", "0.2", "0.2", "0.2"]
    args = ["batch", "--goals", str(goals), "--out", str(out), "--workers", "1", "--quiet", "--scene", "paper-2"]
    assert main([*args, "--start", *start]) == 0
    row = next(iter(__import__("csv").DictReader(out.open())))
    expected = aw.plan(planar5, (22, 22), aw.paper_scene(2), start=[float(v) for v in start],
                       seed=aw.executor.task_seed(0, "0"), path=False)
    np.testing.assert_array_equal([float(row[f"q{i}"]) for i in range(5)], expected.q)
    assert json.loads((tmp_path / "out.csv.meta.json").read_text())["start"] == [float(v) for v in start]
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2  # another start (the default) than the file's
    assert "start: [-0.3, 0.2, 0.2, 0.2, 0.2] in the file, 'the default' now" in capsys.readouterr().err


def test_the_readme_says_what_trajectory_sample_returns(planar5):
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    line = next(t for t in readme.splitlines() if "plan.trajectory.sample(0.01)" in t)
    assert "(t, q, qd, qdd)" not in line
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0)
    sampled = p.trajectory.sample(0.01)
    assert isinstance(sampled, type(p.trajectory))
    assert all(getattr(sampled, name).shape[0] == len(sampled.t) for name in ("q", "qd", "qdd"))
    np.testing.assert_allclose(np.diff(sampled.t)[:-1], 0.01, atol=1e-12)  # to the end of the motion
    assert sampled.t[-1] == pytest.approx(p.trajectory.duration)

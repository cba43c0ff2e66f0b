"""``armswarm bench mbm``: the MotionBenchMaker problems, the independent exact path checker, the command."""

import csv
import math
import sys
import tarfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.bench import mbm
from armswarm.bench.exact_check import ExactPathChecker
from armswarm.cli import main

DATA = Path(__file__).parent / "data" / "mbm"
NAMES = [f"panda_joint{i}" for i in range(1, 8)]
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def urdf() -> Path:
    return aw.robot_path("mbm-panda")


def test_the_bundled_mbm_panda_loads_with_its_srdf():
    robot = aw.load_robot("mbm-panda")
    assert robot.nq == 7 and robot.joint_names == NAMES and robot.tip == "panda_grasptarget"
    np.testing.assert_allclose(robot.named_states["ready"], READY)
    assert len(robot.self_collision_pairs) == 21 and not robot.dropped_self_pairs  # the SRDF's exceptions
    row = next(r for r in aw.robot_catalogue() if r["name"] == "mbm-panda")
    assert row["available"] and row["source"] == "bundled"
    folder = aw.robot_path("mbm-panda").parent
    assert (folder / "LICENSE").is_file() and "Apache" in (folder / "NOTICE").read_text()


def test_the_request_parser_reads_start_and_goal_by_joint_name():
    request = {
        "start_state": {"joint_state": {
            "name": ["panda_finger_joint1", *reversed(NAMES), "panda_finger_joint2"],
            "position": [0.035, 7, 6, 5, 4, 3, 2, 1, 0.035]}},
        "goal_constraints": [{"joint_constraints": [
            {"joint_name": n, "position": 0.1 * (i + 1), "tolerance_above": 1e-4} for i, n in enumerate(NAMES)]}],
        "planner_id": "RRTConnect", "allowed_planning_time": 60,
    }
    start, goal = mbm.parse_request(request, NAMES)
    np.testing.assert_array_equal(start, [1, 2, 3, 4, 5, 6, 7])
    np.testing.assert_allclose(goal, 0.1 * np.arange(1, 8))
    del request["goal_constraints"][0]["joint_constraints"][3]
    with pytest.raises(aw.InvalidInputError, match="panda_joint4"):
        mbm.parse_request(request, NAMES)
    with pytest.raises(aw.InvalidInputError, match="start_state"):
        mbm.parse_request({"goal_constraints": []}, NAMES)


def test_problems_load_from_a_folder_and_from_a_tarball_alike(tmp_path):
    from_dir = mbm.load_problems(DATA, ["box", "cage"], per_scenario=2)
    assert [p.name for p in from_dir] == ["box/0001", "box/0002", "cage/0001", "cage/0002"]
    np.testing.assert_allclose(from_dir[0].start, READY)
    tar = tmp_path / "problems.tar.bz2"
    with tarfile.open(tar, "w:bz2") as fh:
        fh.add(DATA, arcname="problems")
    for source in (tar, tmp_path):  # the tarball itself, or the folder that holds it
        from_tar = mbm.load_problems(source, ["box", "cage"], per_scenario=2)
        assert [p.name for p in from_tar] == [p.name for p in from_dir]
        for a, b in zip(from_tar, from_dir):
            np.testing.assert_array_equal(a.goal, b.goal)
            assert a.scene == b.scene


def test_a_missing_problem_set_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMSWARM_MBM", str(tmp_path / "nowhere"))
    with pytest.raises(aw.InvalidInputError, match="ARMSWARM_MBM"):
        mbm.load_problems()
    with pytest.raises(aw.InvalidInputError, match="no <scenario>_panda"):
        mbm.load_problems(tmp_path)


def test_the_primitives_are_read_as_armswarm_reads_them(rng):
    """Two independent readings of the same YAML (bench's and Scene.from_moveit) and two models of the
    robot (the exact checker's and armswarm's) agree on random configurations."""
    problem = mbm.load_problems(DATA, ["bookshelf_small"], per_scenario=1)[0]
    prims = mbm.primitives(problem.scene)
    assert {p.kind for p in prims} == {"box", "cylinder"}
    checker = mbm.exact_checker(problem)
    robot = aw.load_robot("mbm-panda")
    Q = rng.uniform(robot.lower, robot.upper, size=(150, 7))
    ours = robot.in_collision(Q, aw.Scene.from_moveit(problem.scene))
    theirs = np.array([checker.collides(q) for q in Q])
    assert 0.1 < theirs.mean() < 0.9
    np.testing.assert_array_equal(ours, theirs)


def _hand_point(checker: ExactPathChecker, q) -> np.ndarray:
    """A point inside the hand's mesh (its frame origin lies on the mesh's base; 5 cm along its z is inside)."""
    return checker.tip_pose(q, "panda_hand") @ np.array([0.0, 0.0, 0.05, 1.0])


def test_the_exact_checker_flags_a_box_on_a_waypoint_and_between_waypoints(urdf):
    a, b = READY.copy(), READY.copy()
    b[0] += 1.2  # joint 1 swings the hand about 0.37 m
    free = ExactPathChecker(urdf, NAMES, [], srdf_path=urdf.with_suffix(".srdf"), tip="panda_grasptarget")
    path = np.array([a, b])
    verdict = free.check_path(path, a, b, step=mbm.DENSE_STEP_RAD)
    assert verdict.valid and verdict.samples == math.ceil(1.2 / mbm.DENSE_STEP_RAD) + 1
    assert verdict.colliding_samples == 0 and math.isnan(verdict.max_penetration)
    # the wrong end points are caught
    assert not free.check_path(path, b, b, step=mbm.DENSE_STEP_RAD).ends_ok
    assert not free.check_path(path, a, a, step=mbm.DENSE_STEP_RAD).ends_ok

    def with_box(center):  # the checker takes coal shapes (not armswarm's obstacles)
        import coal

        return ExactPathChecker(urdf, NAMES, [("box", coal.Box(0.02, 0.02, 0.02), pin.SE3(np.eye(3), center[:3]))],
                                srdf_path=urdf.with_suffix(".srdf"))

    on_waypoint = with_box(_hand_point(free, b)).check_path(path, a, b, step=mbm.DENSE_STEP_RAD)
    assert not on_waypoint.free and not on_waypoint.valid and on_waypoint.ends_ok
    assert on_waypoint.max_penetration > 0.005 and "panda_hand_0 / obstacle:box" in on_waypoint.first_collision
    between = with_box(_hand_point(free, (a + b) / 2))
    assert not between.collides(a) and not between.collides(b)  # the end points are free ...
    verdict = between.check_path(path, a, b, step=mbm.DENSE_STEP_RAD)
    assert not verdict.free and 0 < verdict.colliding_samples < verdict.samples  # ... the motion is not
    # a coarse check (a step larger than the segment) samples only the free end points
    assert between.check_path(path, a, b, step=2.0).free


def test_the_exact_checker_sees_self_collision_but_not_the_srdfs_exceptions(urdf):
    checker = ExactPathChecker(urdf, NAMES, [], srdf_path=urdf.with_suffix(".srdf"))
    no_srdf = ExactPathChecker(urdf, NAMES, [])  # every pair of links, adjacent ones included
    assert checker.self_pairs == 21 and no_srdf.self_pairs == 55
    assert no_srdf.collides(READY) and not checker.collides(READY)  # adjacent links touch in every pose
    folded = np.array([0.0, 0.0, 0.0, -3.0, 0.0, 0.5, 0.0])  # elbow folded: the hand in link 2
    depth, where = checker.penetration(folded)
    assert checker.collides(folded) and depth > 0.01 and where == "panda_link2_0 / panda_hand_0"
    assert aw.load_robot("mbm-panda").in_collision(folded, aw.Scene([]))  # armswarm agrees


def test_bench_mbm_runs_end_to_end_with_armswarm_and_says_why_peers_are_left_out(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "vamp", None)  # as if VAMP were not installed here
    out = tmp_path / "out"
    code = main(["bench", "mbm", "--problems", str(DATA), "--scenarios", "box,bookshelf_small", "--per-scenario", "1",
                 "--systems", "armswarm,vamp", "--out", str(out), "--quiet"])
    assert code == 0
    captured = capsys.readouterr()
    assert "vamp left out: vamp is not installed" in captured.err
    with (out / "mbm.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["system"], r["scenario"], r["problem"]) for r in rows] == [("armswarm", "box", "1"),
                                                                         ("armswarm", "bookshelf_small", "1")]
    assert all(r["found"] == "True" and r["valid"] == "True" and r["ends_ok"] == "True" for r in rows)
    assert all(float(r["time_ms"]) > 0 and int(r["samples"]) > 10 for r in rows)
    # plan() inside the wall time, the path stage inside plan()
    assert all(0 < float(r["planner_time_ms"]) < float(r["plan_time_ms"]) < float(r["time_ms"]) for r in rows)
    md = (out / "mbm.md").read_text()
    assert "| all | armswarm | 2 | 2 | 2 (100%) | 0 |" in md
    assert "Where armswarm's wall time goes" in md
    assert "vamp (vamp is not installed" in md and "699 of 700" in md  # left out, and VAMP's published figures
    assert md in captured.out


@pytest.mark.parametrize("peer", ["roboplan", "vamp"])
def test_an_installed_peer_runs_and_is_checked(peer, tmp_path):
    pytest.importorskip(peer, reason=f"the {peer} peer is optional; make test needs no peer")
    problems = mbm.load_problems(DATA, ["box"], per_scenario=1)
    left_out = {}
    rows = mbm.run(problems, [peer], left_out=left_out)
    assert not left_out and len(rows) == 1 and rows[0]["system"] == peer
    assert rows[0]["found"] and rows[0]["ends_ok"] and rows[0]["samples"] > 10
    paths = mbm.write_outputs(rows, tmp_path, left_out)
    assert f"| all | {peer} | 1 | 1 |" in paths["md"].read_text()


@pytest.mark.parametrize("args", [["--systems", "armswarm,nope"], ["--scenarios", "shelf"], ["--per-scenario", "0"]])
def test_bench_mbm_bad_input_is_one_line_and_exit_2(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "mbm", "--problems", str(DATA), *args])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_bench_mbm_without_problems_is_exit_2(tmp_path, capsys):
    assert main(["bench", "mbm", "--problems", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2
    assert "MotionBenchMaker problems not found" in capsys.readouterr().err


def test_make_bench_says_why_when_the_problems_are_missing(tmp_path):
    from armswarm.bench import run_all

    md, plot, rows = run_all.run_mbm(str(tmp_path), 1, str(tmp_path / "none"))
    assert md.startswith("Not run on this machine: MotionBenchMaker problems not found") and not plot and rows == []
    section = run_all._mbm_section(md, plot, 10)
    assert section.startswith("## Paths on MotionBenchMaker") and "problems 1-10 of each" in section


def test_the_time_split_is_the_medians_of_each_part():
    from armswarm.bench.mbm_report import time_split

    rows = [{"system": "armswarm", "time_ms": w, "plan_time_ms": p, "planner_time_ms": q}
            for w, p, q in [(10.0, 9.0, 5.0), (20.0, 17.0, 10.0), (30.0, 26.0, 2.0)]]
    rows.append({"system": "vamp", "time_ms": 2.0, "plan_time_ms": math.nan, "planner_time_ms": 0.5})
    (split,) = time_split(rows)  # vamp has no plan(): left out
    assert split == {"system": "armswarm", "problems": 3, "wall_ms": 20.0, "scene_ms": 3.0, "path_ms": 5.0,
                     "rest_ms": 7.0}

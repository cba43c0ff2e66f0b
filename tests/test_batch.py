"""Batch solving: goals CSV in, one streamed row per goal out, resume after an interruption."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

import armswarm as aw
from armswarm.batch import BatchGoal, completed_goals, read_goals, record_path, run_batch, solution_columns
from armswarm.cli import main
from armswarm.errors import InvalidInputError
from armswarm.executor import Executor, task_seed

# Reachable goals around the paper's two rectangles (planar5, reach 50).
GOALS = [("a", 22, 22), ("b", 20, 10), ("c", 30, 0), ("d", 0, 30), ("e", -20, 20), ("f", 25, -15),
         ("g", 10, 25), ("h", 35, 5)]


def write_goals(path, goals=GOALS, header="id,x,y"):
    path.write_text(header + "\n" + "".join(f"{i},{x},{y}\n" for i, x, y in goals))
    return path


def read_rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def without_time(rows):
    """Rows by id without the wall time, every other cell as written (the clearance column is rounded by
    the batch, so that it is the same whatever the process's query history)."""
    return sorted(({k: v for k, v in r.items() if k != "time_s"} for r in rows), key=lambda r: r["id"])


@pytest.fixture(scope="module")
def scene():
    return aw.paper_scene(2)


@pytest.fixture(scope="module")
def full_run(tmp_path_factory, planar5, scene):
    """The reference: every goal solved in this process, uninterrupted."""
    out = tmp_path_factory.mktemp("full") / "solutions.csv"
    result = run_batch(planar5, [BatchGoal(i, (x, y, 0.0)) for i, x, y in GOALS], out, scene=scene, seed=0)
    return out, result


def test_read_goals_with_and_without_ids(tmp_path):
    goals = read_goals(write_goals(tmp_path / "g.csv"))
    assert [g.id for g in goals] == list("abcdefgh") and goals[0].position == (22.0, 22.0, 0.0)
    (tmp_path / "n.csv").write_text("\ufeffX, Y ,z,note\n1,2,3,first\n\n4,5,6,second\n")  # BOM, spaces, extras
    goals = read_goals(tmp_path / "n.csv")
    assert [(g.id, g.position) for g in goals] == [("0", (1.0, 2.0, 3.0)), ("1", (4.0, 5.0, 6.0))]


@pytest.mark.parametrize("text, message", [
    ("", "is empty"),
    ("x,z\n1,2\n", "no y column"),
    ("x,y\n", "no goal"),
    ("x,y\n1,abc\n", "line 2: y = 'abc' is not a number"),
    ("x,y\n1,inf\n", "not finite"),
    ("id,x,y\nq,1,2\nq,3,4\n", "id 'q' already used on line 2"),
    ("id,x,y\n,1,2\n", "non-empty"),
    ("x,y,z\n1,2\n", "2 values for 3 columns"),
])
def test_bad_goal_files_are_refused_with_the_line(tmp_path, text, message):
    (tmp_path / "g.csv").write_text(text)
    with pytest.raises(InvalidInputError, match=message):
        read_goals(tmp_path / "g.csv")


def test_a_missing_goals_file_is_a_file_not_found_input_error(tmp_path):
    with pytest.raises(FileNotFoundError) as info:
        read_goals(tmp_path / "nope.csv")
    assert isinstance(info.value, InvalidInputError)


def test_one_row_per_goal_with_q_columns_and_seeds_from_the_goal_id(full_run, planar5):
    out, result = full_run
    rows = read_rows(out)
    assert list(rows[0]) == solution_columns(planar5.joint_names)
    assert sorted(r["id"] for r in rows) == sorted(i for i, _, _ in GOALS)
    assert (result.goals, result.ran, result.done_before) == (8, 8, 0)
    assert result.solved == sum(r["success"] == "True" for r in rows) and result.solved + result.failed == 8
    for r in rows:
        assert int(r["seed"]) == task_seed(0, r["id"])
        q = [float(r[f"q{i}"]) for i in range(5)]
        goal = [float(r["x"]), float(r["y"]), float(r["z"])]
        if r["success"] == "True":  # q really reaches the goal, to the written error
            assert abs(float(sum((a - b) ** 2 for a, b in zip(planar5.fk(q), goal)) ** 0.5) - float(r["error"])) < 1e-9
            assert float(r["error"]) <= 0.1 and r["path_waypoints"] == "" and r["status"] == "converged"


def test_resume_after_a_line_cut_mid_write_completes_without_duplicates(full_run, planar5, scene, tmp_path):
    reference, _ = full_run
    lines = reference.read_bytes().splitlines(keepends=True)
    out = tmp_path / "cut.csv"
    out.write_bytes(b"".join(lines[:4]) + lines[4][:25])  # header, 3 rows, and a row cut mid-write
    record_path(out).write_bytes(record_path(reference).read_bytes())
    assert completed_goals(out, solution_columns(planar5.joint_names)) == {r["id"]: r["success"] == "True"
                                                         for r in read_rows(reference)[:3]}
    assert not out.read_bytes().endswith(b"\n")  # reading changes nothing
    goals = [BatchGoal(i, (x, y, 0.0)) for i, x, y in GOALS]
    with Executor(workers=2, progress=False) as pool:
        result = run_batch(planar5, goals, out, scene=scene, seed=0, resume=True, executor=pool)
    assert (result.done_before, result.ran) == (3, 5)
    assert out.read_text().count("id,x,y") == 1
    assert without_time(read_rows(out)) == without_time(read_rows(reference))  # same rows as uninterrupted


def test_resume_when_even_the_header_was_cut(planar5, tmp_path):
    out = tmp_path / "h.csv"
    out.write_text("id,x,y,z,succ")
    result = run_batch(planar5, [BatchGoal("a", (22.0, 22.0, 0.0))], out, resume=True)
    assert result.ran == 1 and [r["id"] for r in read_rows(out)] == ["a"]


def test_an_existing_output_is_kept_unless_resumed_or_overwritten(full_run, planar5, scene, tmp_path):
    out = tmp_path / "o.csv"
    out.write_bytes(full_run[0].read_bytes())
    record_path(out).write_bytes(record_path(full_run[0]).read_bytes())
    goals = [BatchGoal("a", (22.0, 22.0, 0.0))]
    with pytest.raises(InvalidInputError, match="already exists; resume it"):
        run_batch(planar5, goals, out)
    with pytest.raises(InvalidInputError, match="exclude each other"):
        run_batch(planar5, goals, out, resume=True, overwrite=True)
    other = aw.Robot.planar([10, 10, 10])
    with pytest.raises(InvalidInputError, match="another robot"):
        run_batch(other, goals, out, resume=True)
    result = run_batch(planar5, goals, out, scene=scene, resume=True)  # "a" is there: nothing to do
    assert (result.ran, result.done_before) == (0, 1)
    result = run_batch(planar5, goals, out, overwrite=True)
    assert result.ran == 1 and len(read_rows(out)) == 1


def test_batch_killed_in_a_subprocess_then_resumed_has_every_goal_once(tmp_path, capsys):
    # Many cheap goals, so that the run is still going when we see its first rows, whatever the load.
    many = [(f"g{k:03d}", 10 + (k % 20) * 1.5, -15 + (k // 20) * 3) for k in range(200)]
    goals = write_goals(tmp_path / "goals.csv", many)
    out = tmp_path / "solutions.csv"
    args = ["batch", "--goals", str(goals), "--out", str(out), "--method", "pso-c", "--max-iter", "20",
            "--seed", "3", "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "armswarm", *args, "--workers", "1"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and out.read_bytes().count(b"\n") >= 4:  # header + 3 goals written
            break
        time.sleep(0.005)
    running = proc.poll() is None
    if running:
        os.kill(proc.pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=30)
    assert running, f"the batch finished before it could be interrupted: {err.decode()}"
    before = [r["id"] for r in read_rows(out)]
    assert 3 <= len(before) < len(many)
    code = main([*args, "--resume", "--workers", "2", "--json"])
    assert code in (0, 1)
    summary = json.loads(capsys.readouterr().out)
    assert summary["done_before"] == len(before) and summary["ran"] == len(many) - len(before)
    ids = [r["id"] for r in read_rows(out)]
    assert sorted(ids) == [i for i, _, _ in many]  # every goal exactly once
    assert ids[:len(before)] == before              # the finished rows were kept as they were


def test_batch_command_summary_exit_codes_and_path_option(tmp_path, capsys):
    goals = tmp_path / "g.csv"
    goals.write_text("id,x,y\nnear,22,22\nfar,90,0\n")
    out = tmp_path / "s.csv"
    code = main(["batch", "--goals", str(goals), "--out", str(out), "--path", "--max-iter", "30",
                 "--workers", "1", "--quiet"])
    assert code == 1  # "far" is beyond the reach: an honest failure
    assert "1 of 2 goals solved, 1 failed" in capsys.readouterr().out
    rows = {r["id"]: r for r in read_rows(out)}
    assert rows["far"]["status"] == "unreachable" and rows["far"]["success"] == "False"
    assert int(rows["near"]["path_waypoints"]) >= 2 and float(rows["near"]["duration_s"]) > 0  # --path
    assert main(["batch", "--goals", str(goals), "--out", str(out), "--workers", "1"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["batch", "--goals", str(tmp_path / "none.csv"), "--out", str(out)]) == 2
    with pytest.raises(SystemExit) as info:  # argparse: --resume and --overwrite exclude each other
        main(["batch", "--goals", str(goals), "--out", str(out), "--resume", "--overwrite"])
    assert info.value.code == 2


def test_the_clearance_column_is_rounded_to_1e_5_of_the_reach(full_run, planar5, scene):
    from armswarm.batch import round_clearance

    for r in read_rows(full_run[0]):  # reach 50: 5e-4 units, so 4 decimals
        q = [float(r[f"q{i}"]) for i in range(5)]
        assert r["clearance"] == repr(round(float(planar5.clearance(q, scene)), 4))
    assert round_clearance(1.2345678901234567, 1.0) == 1.23457 and round_clearance(math.inf, 50.0) == math.inf
    assert repr(round_clearance(-1e-9, 50.0)) == "0.0"

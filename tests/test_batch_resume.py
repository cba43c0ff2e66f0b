"""Fault tests of batch --resume: stale rows, files that are not ours, two runs on one output, a full disk."""

import csv
import errno
import fcntl
import json
import os
import subprocess
import sys
import time

import pytest

from armswarm import batch
from armswarm.batch import BatchGoal, record_path, run_batch
from armswarm.cli import main
from armswarm.errors import InvalidInputError

FAST = ["--max-iter", "20", "--workers", "1", "--quiet"]


def run(goals, out, *extra):
    return main(["batch", "--goals", str(goals), "--out", str(out), "--scene", "paper-2", *FAST, *extra])


def ids_and_positions(path):
    with open(path, newline="") as fh:
        return [(r["id"], float(r["x"]), float(r["y"])) for r in csv.DictReader(fh)]


@pytest.fixture
def solved(tmp_path):
    """The issue's reproduction: three goals without an id column, solved."""
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n-20,25\n30,5\n")
    out = tmp_path / "o.csv"
    assert run(goals, out) in (0, 1)
    return goals, out


def test_inserting_a_goal_in_a_file_without_ids_is_refused_not_misread(solved, capsys):
    goals, out = solved
    before = out.read_bytes()
    goals.write_text("x,y\n10,40\n22,22\n-20,25\n30,5\n")  # every id shifts by one
    capsys.readouterr()
    assert run(goals, out, "--resume") == 2
    err = capsys.readouterr().err
    assert "other goals under the same ids" in err and "id '0' on line 2: (22.0, 22.0, 0.0) in the file" in err
    assert "(10.0, 40.0, 0.0) asked for" in err and "id column" in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == before  # left as it was


def test_moved_goals_with_explicit_ids_are_refused(tmp_path):
    goals = [BatchGoal("a", (22.0, 22.0, 0.0)), BatchGoal("b", (20.0, 10.0, 0.0))]
    out = tmp_path / "o.csv"
    run_batch(_planar5(), goals, out, max_iter=20)
    moved = [BatchGoal("a", (22.0, 22.0, 0.0)), BatchGoal("b", (20.0, 10.5, 0.0))]
    with pytest.raises(InvalidInputError, match=r"id 'b' on line \d: \(20.0, 10.0, 0.0\) in the file, "
                                                r"\(20.0, 10.5, 0.0\) asked for"):
        run_batch(_planar5(), moved, out, resume=True, max_iter=20)
    extra = [*goals, BatchGoal("c", (30.0, 0.0, 0.0))]  # the same goals plus one: resumed
    result = run_batch(_planar5(), extra, out, resume=True, max_iter=20)
    assert (result.done_before, result.ran) == (2, 1)
    assert [i for i, _, _ in ids_and_positions(out)] == ["a", "b", "c"]


@pytest.mark.parametrize("change, words", [
    (["--scene", "paper-1"], "scene: 'paper-2' (2 obstacles) in the file, 'paper-1'"),
    (["--method", "de"], "method: 'pso-c' in the file, 'de' now"),
    (["--seed", "3"], "seed: 0 in the file, 3 now"),
    (["--max-iter", "25"], "max_iter: 20 in the file, 25 now"),
    (["--robot", "panda-lite"], "another robot"),  # other columns
])
def test_resuming_another_problem_is_refused_naming_what_differs(solved, capsys, change, words):
    goals, out = solved
    before = out.read_bytes()
    capsys.readouterr()
    assert run(goals, out, "--resume", *change) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == before


def test_rows_without_their_record_are_not_resumed(solved, capsys):
    goals, out = solved
    record_path(out).unlink()
    before = out.read_bytes()
    assert run(goals, out, "--resume") == 2
    assert "has no record o.csv.meta.json" in capsys.readouterr().err and out.read_bytes() == before


@pytest.mark.parametrize("content", [
    b"experiment,score\nrun1,0.91\nrun2,0.87",  # the issue's: last line without newline
    b"experiment,score",                          # one line, no newline
    b"\xff\xfe not text",
])
def test_a_file_that_is_not_ours_is_never_touched(tmp_path, capsys, content):
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n")
    mine = tmp_path / "my.csv"
    mine.write_bytes(content)
    assert run(goals, mine, "--resume") == 2
    assert "left as it is" in capsys.readouterr().err
    assert mine.read_bytes() == content and not record_path(mine).exists()


@pytest.mark.parametrize("mode", [[], ["--resume"], ["--overwrite"]])
def test_out_equal_to_goals_is_refused(tmp_path, capsys, mode):
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n-20,25\n30,5")
    before = goals.read_bytes()
    assert run(goals, goals, *mode) == 2
    assert run(goals, tmp_path / "." / "g.csv", *mode) == 2  # another spelling of the same path
    (tmp_path / "link.csv").symlink_to(goals)
    assert run(goals, tmp_path / "link.csv", *mode) == 2
    (tmp_path / "link.csv").unlink()
    assert "is the goals file" in capsys.readouterr().err
    assert goals.read_bytes() == before


def test_a_second_run_on_a_locked_output_is_refused(solved, capsys):
    goals, out = solved
    before = out.read_bytes()
    fd = os.open(out, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running batch holds it
        assert run(goals, out, "--resume") == 2
        assert "being written by another armswarm batch" in capsys.readouterr().err
    finally:
        os.close(fd)
    assert out.read_bytes() == before
    assert run(goals, out, "--resume") in (0, 1)  # once released, resume works


def test_two_real_resumes_at_once_write_each_goal_once(tmp_path, capsys):
    many = "".join(f"g{k:03d},{10 + (k % 20) * 1.5},{-15 + (k // 20) * 3}\n" for k in range(200))
    goals = tmp_path / "goals.csv"
    goals.write_text("id,x,y\n" + many)
    out = tmp_path / "o.csv"
    args = ["batch", "--goals", str(goals), "--out", str(out), "--max-iter", "20", "--quiet", "--workers", "1"]
    first = subprocess.Popen([sys.executable, "-m", "armswarm", *args], stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and first.poll() is None:
            if out.exists() and out.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.005)
        assert first.poll() is None, first.stderr.read().decode()
        assert main([*args, "--resume"]) == 2  # the second run, while the first writes
        assert "being written by another armswarm batch" in capsys.readouterr().err
    finally:
        first.kill()
        first.communicate(timeout=30)
    assert main([*args, "--resume", "--max-iter", "20"]) in (0, 1)
    ids = [i for i, _, _ in ids_and_positions(out)]
    assert sorted(ids) == [f"g{k:03d}" for k in range(200)]  # every goal exactly once


def test_a_full_disk_stops_cleanly_and_resume_finishes(tmp_path, monkeypatch, capsys):
    goals = tmp_path / "g.csv"
    goals.write_text("id,x,y\na,22,22\nb,20,10\nc,30,0\nd,0,30\n")
    out = tmp_path / "o.csv"
    real_write = batch.output._write_all
    calls = []

    def write_until_full(fd, data):
        calls.append(data)
        if len(calls) == 3:  # the header and one row fit, then half of a row, then the disk is full
            real_write(fd, data[:len(data) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_write(fd, data)

    monkeypatch.setattr(batch.output, "_write_all", write_until_full)
    assert run(goals, out) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "--resume" in err and "Traceback" not in err
    assert out.read_bytes().count(b"\n") == 2 and not out.read_bytes().endswith(b"\n")  # header, a row, a cut row
    monkeypatch.setattr(batch.output, "_write_all", real_write)
    assert run(goals, out, "--resume") in (0, 1)
    assert sorted(i for i, _, _ in ids_and_positions(out)) == ["a", "b", "c", "d"]


def test_output_paths_that_cannot_be_written_are_refused_before_the_work(tmp_path, capsys, monkeypatch):
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n")
    calls = []
    monkeypatch.setattr(batch.running, "solve_goal", lambda task: calls.append(task))
    assert run(goals, tmp_path) == 2
    assert "is a directory" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    assert run(goals, tmp_path / "file" / "o.csv") == 2
    assert "cannot write the output" in capsys.readouterr().err
    real_open = os.open

    def read_only(path, flags, *args):
        if str(path).endswith("ro.csv"):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", read_only)  # root ignores file modes: simulate a read-only file
    assert run(goals, tmp_path / "ro.csv") == 2
    err = capsys.readouterr().err
    assert "cannot write the output" in err and "Permission denied" in err
    assert calls == []  # nothing was solved


def _planar5():
    from armswarm import load_robot

    return load_robot("planar5")


def test_the_record_holds_the_problem(solved):
    _, out = solved
    record = json.loads(record_path(out).read_text())
    assert record["format"] == batch.RECORD_FORMAT and record["seed"] == 0
    assert record["scene"]["name"] == "paper-2" and record["robot"]["nq"] == 5
    assert record["settings"]["method"] == "pso-c" and record["settings"]["max_iter"] == 20


def test_a_pose_goal_whose_orientation_changed_is_refused(tmp_path):
    import math

    out = tmp_path / "o.csv"
    run_batch(_planar5(), [BatchGoal("a", (30.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))], out, max_iter=20)
    turned = (math.cos(0.1), 0.0, 0.0, math.sin(0.1))
    with pytest.raises(InvalidInputError, match=r"id 'a' on line 2: \(30.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0\) in the file"):
        run_batch(_planar5(), [BatchGoal("a", (30.0, 0.0, 0.0), turned)], out, resume=True, max_iter=20)
    result = run_batch(_planar5(), [BatchGoal("a", (30.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))], out, resume=True,
                       max_iter=20)
    assert (result.done_before, result.ran) == (1, 0)


def test_a_crlf_output_resumes_and_keeps_its_line_endings(tmp_path, capsys):
    """#24: a file a Windows tool saved with CRLF was refused as "another robot?" with a raw CR in the message."""
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n20,10\n")
    out = tmp_path / "o.csv"
    assert run(goals, out) == 0
    out.write_bytes(out.read_bytes().replace(b"\n", b"\r\n"))
    goals.write_text("x,y\n22,22\n20,10\n30,0\n")
    capsys.readouterr()
    assert run(goals, out, "--resume") in (0, 1)
    assert "(2 already in the file); 1 goal attempted" in capsys.readouterr().out
    data = out.read_bytes()
    assert data.count(b"\r\n") == data.count(b"\n") == 4  # header and three rows, every line CRLF
    assert [i for i, _, _ in ids_and_positions(out)] == ["0", "1", "2"]


def test_a_header_with_control_characters_is_named_escaped(tmp_path, capsys):
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n")
    out = tmp_path / "o.csv"
    out.write_bytes(b"experiment,\x1bscore\r\nrun1,0.91\r\n")
    assert run(goals, out, "--resume") == 2
    err = capsys.readouterr().err
    assert "its header is experiment,\\x1bscore;" in err and "\r" not in err and "\x1b" not in err


def test_a_row_holding_a_nul_byte_is_refused_not_kept_as_another_goal(solved, capsys):
    """#24: a damaged id ("0" + NUL) was kept as a foreign row and its goal solved again (41 rows for 40)."""
    goals, out = solved
    damaged = out.read_bytes().replace(b"\n0,", b"\n0\x00,", 1)
    out.write_bytes(damaged)
    capsys.readouterr()
    assert run(goals, out, "--resume") == 2
    err = capsys.readouterr().err
    assert "line 2 holds a NUL byte" in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == damaged  # left as it is


@pytest.mark.parametrize("cell", ["a\x00b", "a\tb", "a\x7fb"])
def test_goal_ids_with_control_characters_are_refused(tmp_path, cell):
    path = tmp_path / "g.csv"
    path.write_text(f"id,x,y\n{cell},22,22\n")
    with pytest.raises(InvalidInputError, match="line 2: the id .* without control characters"):
        batch.read_goals(path)
    path = tmp_path / "g.json"
    path.write_text(json.dumps([{"id": cell, "position": [22, 22]}]))
    with pytest.raises(InvalidInputError, match="goal 0: the id"):
        batch.read_goals(path)
    with pytest.raises(InvalidInputError, match="without control characters"):
        run_batch(_planar5(), [BatchGoal(cell, (22.0, 22.0, 0.0))], tmp_path / "o.csv")
    assert not (tmp_path / "o.csv").exists()

"""Outputs to the standard output, devices and pipes (#24 item 3): ``-`` is the standard output, a
device or named pipe is written as it is with nothing beside it, a full device is exit 2 in one line,
and no command prints a traceback."""

import csv
import io
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from armswarm import checks
from armswarm.cli import main

FAST = ["--scene", "paper-2", "--max-iter", "5", "--workers", "1", "--quiet"]
SWEEP = ["sweep", "--runs", "2", "--max-iter", "5", "--workers", "1", "--quiet"]
HEADER = b"id,x,y,z,success,status,"
linux_devices = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full and /dev/null")


@pytest.fixture
def goals(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # anything written beside "-" would land here
    path = tmp_path / "g.csv"
    path.write_text("x,y\n22,22\n20,10\n")  # both solved by local solves: quick
    return path


@pytest.fixture
def fifo(tmp_path):
    """A named pipe and a reader thread that collects what is written into it."""
    path = tmp_path / "pipe"
    os.mkfifo(path)
    got = []
    reader = threading.Thread(target=lambda: got.append(path.read_bytes()), daemon=True)
    reader.start()
    yield path, got, reader
    if reader.is_alive():  # nothing opened it: release the reader
        with open(path, "wb"):
            pass
    reader.join(5)


def nothing_beside(folder: Path, *names: str) -> None:
    left = sorted(p.name for p in folder.iterdir() if p.name not in names)
    assert left == [], f"written beside the stream: {left}"


def test_stream_kind_names_stdout_devices_and_files(tmp_path):
    assert checks.stream_kind("-") == "stdout"
    assert checks.stream_kind(tmp_path / "new.csv") is None and checks.stream_kind(tmp_path) is None
    os.mkfifo(tmp_path / "p")
    assert checks.stream_kind(tmp_path / "p") == "stream"
    if os.path.exists("/dev/null"):
        assert checks.stream_kind("/dev/null") in ("stream", "stdout")  # stdout may be /dev/null itself


def test_batch_out_dash_writes_the_csv_alone_to_stdout(goals, tmp_path, capsys):
    assert main(["batch", "--goals", str(goals), "--out", "-", *FAST]) == 0
    captured = capsys.readouterr()
    rows = list(csv.DictReader(io.StringIO(captured.out)))
    assert captured.out.encode().startswith(HEADER) and [r["id"] for r in rows] == ["0", "1"]
    assert "2 of 2 goals solved" in captured.err and "written to the standard output" in captured.err
    nothing_beside(tmp_path, "g.csv")  # no "-", no "-.meta.json"


def test_batch_json_summary_goes_to_stderr_when_the_csv_is_on_stdout(goals, capsys):
    assert main(["batch", "--goals", str(goals), "--out", "-", "--json", *FAST]) == 0
    captured = capsys.readouterr()
    assert captured.out.encode().startswith(HEADER) and '"out": "-"' in captured.err


@pytest.mark.parametrize("out", ["-", "/dev/null", "pipe"])
def test_resume_is_refused_on_a_stream_before_the_work(goals, tmp_path, capsys, out):
    if out == "/dev/null" and not os.path.exists(out):
        pytest.skip("no /dev/null")
    if out == "pipe":
        os.mkfifo(tmp_path / "pipe")
        out = str(tmp_path / "pipe")  # never opened: refused before
    assert main(["batch", "--goals", str(goals), "--out", out, "--resume", *FAST]) == 2
    err = capsys.readouterr().err
    assert "--resume reads the output back" in err and len(err.strip().splitlines()) == 1


@linux_devices
def test_batch_to_dev_null_writes_nothing_beside_it(goals, capsys):
    assert main(["batch", "--goals", str(goals), "--out", "/dev/null", *FAST]) == 0
    assert "2 of 2 goals solved" in capsys.readouterr().out
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and not os.path.exists("/dev/null.meta.json")


@linux_devices
def test_a_full_device_is_exit_2_in_one_line_before_the_work(goals, capsys, monkeypatch):
    from armswarm import batch

    calls = []
    monkeypatch.setattr(batch.running, "solve_goal", lambda task: calls.append(task))
    assert main(["batch", "--goals", str(goals), "--out", "/dev/full", *FAST]) == 2
    err = capsys.readouterr().err
    assert "/dev/full" in err and "No space left on device" in err and len(err.strip().splitlines()) == 1
    assert calls == [] and not os.path.exists("/dev/full.meta.json")  # the header failed: nothing was solved


def test_batch_into_a_named_pipe(goals, tmp_path, fifo, capsys):
    path, got, reader = fifo
    assert main(["batch", "--goals", str(goals), "--out", str(path), *FAST]) == 0
    reader.join(10)
    assert got[0].startswith(HEADER) and got[0].count(b"\n") == 3
    assert stat.S_ISFIFO(os.stat(path).st_mode)
    nothing_beside(tmp_path, "g.csv", "pipe")


def _cli(args, **kwargs):
    return subprocess.run([sys.executable, "-m", "armswarm", *args], capture_output=False, timeout=120, **kwargs)


def test_batch_out_dev_stdout_redirected_to_a_file_keeps_the_csv_whole(goals, tmp_path):
    if not os.path.exists("/dev/stdout"):
        pytest.skip("no /dev/stdout")
    with open(tmp_path / "o.txt", "wb") as out, open(tmp_path / "err.txt", "wb") as err:
        proc = _cli(["batch", "--goals", str(goals), "--out", "/dev/stdout", *FAST], stdout=out, stderr=err)
    assert proc.returncode == 0
    text = (tmp_path / "o.txt").read_bytes()
    assert text.startswith(HEADER) and text.count(b"\n") == 3 and b"goals solved" not in text  # no summary in it
    assert b"2 of 2 goals solved" in (tmp_path / "err.txt").read_bytes()
    assert not os.path.exists("/dev/stdout.meta.json") and not (tmp_path / "o.txt.meta.json").exists()


def test_batch_out_dev_stdout_into_a_pipe(goals):
    if not os.path.exists("/dev/stdout"):
        pytest.skip("no /dev/stdout")
    proc = _cli(["batch", "--goals", str(goals), "--out", "/dev/stdout", *FAST], stdout=subprocess.PIPE,
                stderr=subprocess.PIPE)
    assert proc.returncode == 0 and b"Traceback" not in proc.stderr
    assert proc.stdout.startswith(HEADER) and proc.stdout.count(b"\n") == 3


def test_sweep_out_dash_writes_the_csv_to_stdout_and_no_plot(goals, tmp_path, capsys):
    assert main([*SWEEP, "--out", "-"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("method,point,run,seed,") and captured.out.count("\n") == 3
    assert "| point |" in captured.err and "written: the standard output" in captured.err
    nothing_beside(tmp_path, "g.csv")  # no "-.png", no "-.part"


def test_sweep_into_a_named_pipe_never_replaces_it(goals, tmp_path, fifo, capsys):
    path, got, reader = fifo
    assert main([*SWEEP, "--out", str(path)]) == 0
    reader.join(10)
    assert got[0].startswith(b"method,point,run,seed,") and stat.S_ISFIFO(os.stat(path).st_mode)
    nothing_beside(tmp_path, "g.csv", "pipe")  # no pipe.part renamed over it, no pipe.png beside it


def test_sweep_plot_to_stdout_and_both_on_stdout_refused(goals, tmp_path, capsysbinary):
    pytest.importorskip("matplotlib")
    assert main([*SWEEP, "--out", str(tmp_path / "s.csv"), "--plot", "-"]) == 0
    captured = capsysbinary.readouterr()
    assert captured.out.startswith(b"\x89PNG\r\n") and b"written: " in captured.err
    assert (tmp_path / "s.csv").read_text().startswith("method,")
    assert main([*SWEEP, "--out", "-", "--plot", "-"]) == 2
    assert b"both the standard output" in capsysbinary.readouterr().err


@pytest.mark.parametrize("option, value, words", [
    ("--html", "-", "not written to the standard output"),
    ("--html", "/dev/stdout", "is the standard output"),
    ("--trajectory-csv", "-", "is the standard output"),
    ("--trajectory-csv", "/dev/stdout", "is the standard output"),
])
def test_plan_outputs_on_its_own_stdout_are_refused_before_the_work(tmp_path, capsys, monkeypatch, option, value,
                                                                    words):
    if value.startswith("/dev/") and not os.path.exists(value):
        pytest.skip("no /dev/stdout")
    import armswarm.cli.plan

    calls = []
    monkeypatch.setattr(armswarm.cli.plan, "plan", lambda *a, **k: calls.append(a))
    monkeypatch.setattr(sys, "stdout", open(tmp_path / "stdout.txt", "w"))  # a real file, as a shell gives
    try:
        if value == "/dev/stdout":
            value = str(tmp_path / "stdout.txt")  # the same file by its name: what /dev/stdout resolves to
        assert main(["plan", "--goal", "22", "22", option, value]) == 2
    finally:
        sys.stdout.close()
        monkeypatch.undo()
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and calls == []


def test_plan_html_a_folder_is_refused_and_never_becomes_folder_html(tmp_path, capsys, monkeypatch):
    import armswarm.cli.plan

    calls = []
    monkeypatch.setattr(armswarm.cli.plan, "plan", lambda *a, **k: calls.append(a))
    (tmp_path / "pages").mkdir()
    for target in [tmp_path / "pages", f"{tmp_path / 'new'}/"]:
        assert main(["plan", "--goal", "22", "22", "--html", str(target)]) == 2
        err = capsys.readouterr().err
        assert "is a folder" in err and len(err.strip().splitlines()) == 1
    assert calls == [] and sorted(p.name for p in tmp_path.iterdir()) == ["pages"]


@linux_devices
def test_html_path_keeps_a_device_as_it_is():
    assert checks.html_path("/dev/full") == Path("/dev/full") and checks.html_path("/dev/null") == Path("/dev/null")


@linux_devices
def test_plan_html_dev_full_is_exit_2_in_one_line_and_creates_nothing(capsys):
    code = main(["plan", "--goal", "22", "22", "--scene", "paper-2", "--seed", "0", "--no-path", "--html", "/dev/full"])
    err = capsys.readouterr().err
    assert code == 2 and "No space left on device" in err and len(err.strip().splitlines()) == 1
    assert not os.path.exists("/dev/full.html")


@linux_devices
def test_plan_trajectory_csv_dev_full_is_exit_2_in_one_line(capsys):
    code = main(["plan", "--goal", "22", "22", "--scene", "paper-2", "--seed", "0", "--timing", "stop",
                 "--trajectory-csv", "/dev/full"])
    err = capsys.readouterr().err
    assert code == 2 and "No space left on device" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("bench", [["paper", "--runs", "1"], ["ik", "--targets", "1"], ["mbm"]])
def test_bench_out_that_is_not_a_folder_is_refused_before_the_work(tmp_path, capsys, bench):
    (tmp_path / "file").write_text("")
    for out in ["-", str(tmp_path / "file"), *(["/dev/null"] if os.path.exists("/dev/null") else [])]:
        assert main(["bench", *bench, "--out", out, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "give a folder" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "-").exists() and not Path("-").exists()


def test_goals_from_the_standard_input_and_from_a_pipe(tmp_path, monkeypatch, capsys):
    from armswarm.batch import read_goals

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"x,y\n22,22\n20,10\n")))
    assert [g.position for g in read_goals("-")] == [(22.0, 22.0, 0.0), (20.0, 10.0, 0.0)]
    pipe = tmp_path / "goals"  # as bash's <(...) gives: a pipe without a suffix, here holding JSON
    os.mkfifo(pipe)
    writer = threading.Thread(target=lambda: pipe.write_bytes(b'[{"id": "a", "position": [22, 22]}]'), daemon=True)
    writer.start()
    assert [(g.id, g.position) for g in read_goals(pipe)] == [("a", (22.0, 22.0, 0.0))]
    writer.join(5)

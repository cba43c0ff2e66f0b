"""Output paths are checked before the work: a directory, a read-only place, a full disk."""

import errno
import os
import sys

import pytest

from armswarm.cli import main

READ_ONLY = "/sys/armswarm-test-output"  # sysfs refuses new files, even to root


@pytest.fixture
def no_work(monkeypatch):
    """Record any planning: none may happen when the output cannot be written."""
    import armswarm.batch
    import armswarm.cli.plan
    import armswarm.sweep

    calls = []
    monkeypatch.setattr(armswarm.cli.plan, "plan", lambda *a, **k: calls.append("plan"))
    monkeypatch.setattr(armswarm.sweep, "run_sweep", lambda *a, **k: calls.append("sweep"))
    monkeypatch.setattr(armswarm.batch.running, "solve_goal", lambda *a, **k: calls.append("batch"))
    return calls


def commands(tmp_path, target):
    goals = tmp_path / "g.csv"
    goals.write_text("x,y\n22,22\n")
    return {
        "plan --html": ["plan", "--goal", "22", "22", "--html", target],
        "sweep": ["sweep", "--runs", "1", "--workers", "1", "--no-plot", "--out", target],
        "sweep plot": ["sweep", "--runs", "1", "--workers", "1", "--out", str(tmp_path / "s.csv"), "--plot", target],
        "batch": ["batch", "--goals", str(goals), "--workers", "1", "--out", target],
    }


@pytest.mark.parametrize("command", ["plan --html", "sweep", "sweep plot", "batch"])
def test_a_directory_as_output_is_refused_before_the_work(tmp_path, capsys, no_work, command):
    (tmp_path / "folder.html").mkdir()  # a name every command takes (plan --html wants .html)
    assert main(commands(tmp_path, str(tmp_path / "folder.html"))[command]) == 2
    err = capsys.readouterr().err
    assert ("is a directory" in err or "is a folder" in err) and len(err.strip().splitlines()) == 1
    assert no_work == []


@pytest.mark.parametrize("command", ["plan --html", "sweep", "sweep plot", "batch"])
def test_a_read_only_output_is_refused_before_the_work(tmp_path, capsys, no_work, command):
    if not (sys.platform.startswith("linux") and os.path.isdir("/sys/kernel")):
        pytest.skip("needs Linux's sysfs as a place where no file can be created")
    assert main(commands(tmp_path, f"{READ_ONLY}.html")[command]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and len(err.strip().splitlines()) == 1
    assert no_work == []


def test_a_sweep_whose_disk_fills_up_at_the_end_says_so(tmp_path, capsys, monkeypatch):
    from armswarm.sweep import SweepResult

    def full(self, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path) + ".part")

    monkeypatch.setattr(SweepResult, "write_csv", full)
    out = tmp_path / "s.csv"
    assert main(["sweep", "--runs", "1", "--workers", "1", "--no-plot", "--max-iter", "5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "s.csv.part" in err and "Traceback" not in err

"""The executor: seeds from task identity, the same results on every backend, retries, clear errors."""

import os
import socket
import sys
import time

import pytest

from armswarm.errors import ArmswarmError, InvalidInputError, UnknownChoiceError
from armswarm.executor import Executor, ExecutorError, SchedulerUnreachableError, Shared, task_seed


# Task functions live at module level so that worker processes can import them.
def square(x: int) -> int:
    return x * x


def refuse_three(x: int) -> int:
    if x == 3:
        raise UnknownChoiceError("colour", "plaid", ["red", "blue"])  # custom __init__: not picklable as is
    return x


def pid_and_shared_id(task: tuple[Shared, int]) -> tuple[int, int]:
    shared, _ = task
    return os.getpid(), id(shared.value)


def pid_and_affinity(_: int) -> tuple[int, tuple[int, ...]]:
    return os.getpid(), tuple(sorted(os.sched_getaffinity(0)))


def die_once(task: tuple[str, int]) -> int:
    """The first call for x == 2 kills its worker process (a marker file remembers it)."""
    marker, x = task
    if x == 2 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return x * 10


def always_die(x: int) -> int:
    os._exit(1)


def test_task_seed_depends_on_the_seed_and_the_identity_only():
    assert task_seed(0, 3) == task_seed(0, 3)
    assert len({task_seed(0, r) for r in range(100)}) == 100
    assert task_seed(0, 3) != task_seed(1, 3)
    assert task_seed(0, "goal-a") == task_seed(0, "goal-a") != task_seed(0, "goal-b")
    assert task_seed(0, 1, 2) != task_seed(0, 2, 1)
    assert 0 <= task_seed(123, "x", 7) < 2**32
    with pytest.raises(InvalidInputError, match=">= 0"):
        task_seed(-1, 0)
    with pytest.raises(InvalidInputError, match="ints >= 0 and strings"):
        task_seed(0, 1.5)


@pytest.mark.parametrize("kwargs, match", [
    ({"workers": 0}, "workers must be an integer >= 1"),
    ({"workers": 2.5}, "workers must be an integer >= 1"),
    ({"workers": 2, "scheduler": "tcp://127.0.0.1:8786"}, "cannot be combined"),
    ({"scheduler": ""}, "scheduler must be"),
    ({"retries": -1}, "retries"),
    ({"connect_timeout_s": 0}, "connect_timeout_s"),
])
def test_bad_arguments_are_refused_with_a_message(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        Executor(**kwargs)


def test_backends_are_chosen_from_workers_and_scheduler():
    assert Executor(workers=1).backend == "in-process"
    assert Executor(workers=2).backend == "processes"
    assert Executor().workers >= 1
    assert Executor(workers=2, scheduler="local").backend == "dask"
    assert Executor(scheduler="tcp://127.0.0.1:8786").backend == "dask"


def test_map_is_ordered_and_map_unordered_yields_every_task_once_on_local_processes():
    tasks = list(range(20))
    with Executor(workers=1) as here:
        expected = here.map(square, tasks)
        assert [t for t, _ in here.map_unordered(square, tasks)] == tasks  # in this process: task order
    with Executor(workers=2, progress=False) as pool:
        assert pool.map(square, tasks) == expected
        pairs = list(pool.map_unordered(square, tasks))
    assert sorted(t for t, _ in pairs) == tasks
    assert all(result == t * t for t, result in pairs)


def test_chunks_give_the_same_results_and_each_task_once():
    tasks = list(range(23))
    with Executor(workers=2, chunk_size=5, progress=False) as pool:
        assert pool.map(square, tasks) == [t * t for t in tasks]
        assert sorted(t for t, _ in pool.map_unordered(square, tasks)) == tasks
        with pytest.raises(InvalidInputError, match="plaid"):
            pool.map(refuse_three, tasks)
    with pytest.raises(InvalidInputError, match="chunk_size"):
        Executor(chunk_size=0)


def test_local_workers_are_pinned_to_one_cpu_each():
    if not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs sched_getaffinity and 2 CPUs")
    with Executor(workers=2, progress=False) as pool:
        seen = set(pool.map(pid_and_affinity, range(12)))
    by_pid = {pid: cpus for pid, cpus in seen}
    assert len(by_pid) == len(seen)  # one affinity per process
    assert all(len(cpus) == 1 for cpus in by_pid.values())
    if len(by_pid) == 2:
        assert len(set(by_pid.values())) == 2  # on different CPUs


def test_an_armswarm_error_in_a_worker_is_raised_in_the_caller():
    with Executor(workers=2, progress=False) as pool, pytest.raises(InvalidInputError, match="plaid"):
        pool.map(refuse_three, range(8))
    with Executor(workers=1) as here, pytest.raises(UnknownChoiceError):
        here.map(refuse_three, range(8))


def test_a_shared_value_is_unpickled_once_per_worker_process():
    shared = Shared(list(range(1000)))
    with Executor(workers=2, progress=False) as pool:
        seen = pool.map(pid_and_shared_id, [(shared, i) for i in range(24)])
    by_pid: dict[int, set[int]] = {}
    for pid, obj in seen:
        by_pid.setdefault(pid, set()).add(obj)
    assert os.getpid() not in by_pid
    assert all(len(ids) == 1 for ids in by_pid.values())  # one copy per process, reused by every task
    assert Executor(workers=1).map(pid_and_shared_id, [(shared, 0)]) == [(os.getpid(), id(shared.value))]


def test_a_dead_local_worker_is_replaced_and_its_tasks_run_again(tmp_path):
    marker = str(tmp_path / "died")
    tasks = [(marker, x) for x in range(8)]
    with Executor(workers=2, progress=False) as pool:
        results = list(pool.map_unordered(die_once, tasks))
    assert os.path.exists(marker)  # a worker did die
    assert sorted(r for _, r in results) == [x * 10 for x in range(8)]  # every task once, none lost


def test_a_task_that_always_kills_its_worker_fails_after_the_retries():
    with Executor(workers=2, retries=1, progress=False) as pool, pytest.raises(ExecutorError, match="died 2 times"):
        pool.map(always_die, [1])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_is_a_clear_error_within_the_timeout():
    address = f"tcp://127.0.0.1:{_free_port()}"
    start = time.perf_counter()
    with pytest.raises(SchedulerUnreachableError, match="cannot reach the Dask scheduler") as info:
        Executor(scheduler=address, connect_timeout_s=1.5).start()
    assert address in str(info.value)
    assert isinstance(info.value, ArmswarmError) and isinstance(info.value, ValueError)
    assert time.perf_counter() - start < 10


def test_dask_without_distributed_installed_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(InvalidInputError, match=r"pip install 'armswarm\[dask\]'"):
        Executor(workers=2, scheduler="local").start()


def _descendants(pid):
    """Every live process under ``pid`` (from /proc: pid -> parent pid)."""
    parent = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = open(f"/proc/{entry}/stat").read()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2:].split()
            if fields[0] != "Z":
                parent[int(entry)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parent.items() if p in frontier} - found
        found |= frontier
    return found


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_kill_9_of_a_batch_leaves_no_worker_fork_server_or_resource_tracker(tmp_path):
    import signal
    import subprocess

    goals = tmp_path / "g.csv"
    goals.write_text("id,x,y\n" + "".join(f"g{k},{10 + (k % 20) * 1.5},{-15 + (k // 20) * 1.5}\n"
                                          for k in range(2000)))
    out = tmp_path / "o.csv"
    proc = subprocess.Popen([sys.executable, "-m", "armswarm", "batch", "--goals", str(goals), "--out", str(out),
                             "--workers", "2", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and out.read_bytes().count(b"\n") > 3:  # workers are solving
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the batch ended before it could be killed"
        helpers = _descendants(proc.pid)
        assert len(helpers) >= 3  # the fork server, two workers (and the resource tracker)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(map(_alive, helpers)):
        time.sleep(0.1)
    left = [p for p in helpers if _alive(p)]
    for p in left:  # do not leave them to the next test
        os.kill(p, signal.SIGKILL)
    assert not left, f"{len(left)} helper processes outlived their parent"


def test_a_scheduler_that_accepts_and_never_answers_times_out():
    pytest.importorskip("distributed")
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    accepted = []

    def accept_and_stay_silent():
        while True:
            try:
                accepted.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept_and_stay_silent, daemon=True).start()
    start = time.perf_counter()
    try:
        with pytest.raises(SchedulerUnreachableError, match="accepted the connection but did not answer"):
            Executor(scheduler=f"tcp://127.0.0.1:{server.getsockname()[1]}", connect_timeout_s=1.0).start()
        assert time.perf_counter() - start < 8 and accepted  # it did connect, then gave up in time
    finally:
        server.close()
        for conn in accepted:
            conn.close()


def test_a_refused_connection_is_reported_as_refused():
    """#24: a closed port was reported as "accepted the connection but did not answer"."""
    pytest.importorskip("distributed")
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()  # nothing listens there now
    with pytest.raises(SchedulerUnreachableError, match="the connection was refused") as info:
        Executor(scheduler=f"tcp://127.0.0.1:{port}", connect_timeout_s=1.0).start()
    assert "accepted the connection" not in str(info.value)


def test_a_server_that_is_no_scheduler_is_named_without_a_crash():
    """An HTTP server on the port (the dashboard's, say): its reply read as a frame length was a MemoryError."""
    pytest.importorskip("distributed")
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)

    def answer_http():
        while True:
            try:
                conn = server.accept()[0]
            except OSError:
                return
            conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 4)

    threading.Thread(target=answer_http, daemon=True).start()
    try:
        with pytest.raises(SchedulerUnreachableError, match="cannot reach the Dask scheduler"):
            Executor(scheduler=f"tcp://127.0.0.1:{server.getsockname()[1]}", connect_timeout_s=1.0).start()
    finally:
        server.close()


def test_a_scheduler_address_that_is_no_url_fails_without_a_traceback(tmp_path):
    pytest.importorskip("distributed")
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "armswarm", "sweep", "--scheduler", "not a url", "--runs", "1",
                           "--no-plot", "--out", str(tmp_path / "s.csv")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "cannot reach the Dask scheduler at 'not a url'" in proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_a_real_scheduler_address_passes_the_probe():
    pytest.importorskip("distributed")
    import logging

    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        with Executor(scheduler=cluster.scheduler_address, connect_timeout_s=10, progress=False) as ex:
            assert ex.map(abs, [-1, -2, 3]) == [1, 2, 3]

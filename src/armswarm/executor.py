"""Run many independent, seeded tasks: in this process, on local worker processes, or on Dask.

``bench``, ``sweep`` and ``batch`` split their work into tasks that depend only on their own
inputs, including a seed derived from the run's seed and the task's identity (:func:`task_seed`),
never from which worker runs it or when. Results are therefore identical on every backend and
for any number of workers; only timings differ.

Backends (:class:`Executor`):

* ``workers=1``: in this process, one task after the other (no pool, no pickling).
* ``workers=N`` (default: every core this process may use): N local worker processes
  (``concurrent.futures.ProcessPoolExecutor`` with the ``forkserver`` start method, so that no
  worker inherits the OpenMP threads of a parent that already ran collision checks). If a worker
  dies, the pool is rebuilt and the unfinished tasks are submitted again (up to ``retries`` times).
  Workers exit as soon as the process that started them dies (kill -9 included); the fork server
  and the resource tracker then exit too.
* ``scheduler="local"``: a ``distributed.LocalCluster`` on this machine, ``workers`` single-threaded
  worker processes, each under a nanny that restarts it if it dies.
* ``scheduler="tcp://host:8786"``: an existing Dask cluster (start one with ``dask scheduler`` and
  ``dask worker tcp://host:8786`` on each machine; every worker needs armswarm installed).

Local worker processes and LocalCluster workers are each pinned to one CPU (``sched_setaffinity``,
Linux). Collision checks run on one thread unless ``ARMSWARM_COLLISION_THREADS`` says otherwise
(:func:`armswarm.collision.default_threads`); a worker pinned to one CPU keeps any OpenMP threads it
is given on that CPU, since N workers x N threads on N cores made tasks 20-40x slower in our
measurements (``armswarm.bench.scale_bench``). Workers of a remote cluster are not pinned: start
them one per CPU, e.g. ``taskset -c K dask worker ADDRESS --nthreads 1``.

On Dask, a task whose worker dies is rescheduled on another worker by the scheduler (up to
``distributed.scheduler.allowed-failures`` deaths, default 3) and a task that raises anything
other than an :class:`~armswarm.ArmswarmError` is retried ``retries`` times (``retries=`` on
``submit``); armswarm's own errors (bad input) are deterministic and raised at once. Each task's
result is yielded exactly once, so a caller that writes results as they come writes each once.

Dask is an optional dependency: ``pip install 'armswarm[dask]'``.
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing
import os
import pickle
import reprlib
import select
import signal
import threading
import time
import uuid
from collections import OrderedDict, deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any, Generic, TypeVar

import numpy as np

from . import checks
from .dask_probe import scheduler_refusal
from .errors import ArmswarmError, InvalidInputError
from .progress import check_progress, progress_bar

__all__ = ["BACKENDS", "Executor", "ExecutorError", "SchedulerUnreachableError", "Shared", "borrowed",
           "default_workers", "task_seed"]

T = TypeVar("T")
R = TypeVar("R")

#: Backend names, as reported by :attr:`Executor.backend`.
BACKENDS = ("in-process", "processes", "dask")
#: Seconds to wait for a Dask scheduler (and for its first worker) before giving up.
DEFAULT_CONNECT_TIMEOUT_S = 5.0
#: How many times a task is run again after its worker died or it raised a non-armswarm error.
DEFAULT_RETRIES = 3
# Tasks in flight per local worker; more keeps workers busy, fewer keeps memory flat on huge batches.
_IN_FLIGHT_PER_WORKER = 4
# Tasks in flight on a Dask cluster (whose size may change while we run).
_DASK_IN_FLIGHT = 1024
# Unpickled shared values kept per worker process (see Shared).
_SHARED_CACHE_SIZE = 8
_SHARED_CACHE: OrderedDict[str, Any] = OrderedDict()


class ExecutorError(ArmswarmError):
    """A task could not be completed: its worker kept dying (more than ``retries`` times)."""


class SchedulerUnreachableError(InvalidInputError):
    """The Dask scheduler address could not be reached, or it has no workers."""


def default_workers() -> int:
    """Worker processes by default: every core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS / Windows
        return max(1, os.cpu_count() or 1)


def _entropy(part: int | str) -> int:
    if isinstance(part, (bool, np.bool_)) or not isinstance(part, (int, np.integer, str)):
        raise InvalidInputError(f"a task identity is made of ints >= 0 and strings, got {part!r}")
    if isinstance(part, str):  # 128 bits of the name: distinct names give distinct seeds in practice
        return int.from_bytes(hashlib.sha256(part.encode("utf-8")).digest()[:16], "little")
    if part < 0:
        raise InvalidInputError(f"seeds and task identities must be integers >= 0, got {part}")
    return int(part)


def task_seed(seed: int, *identity: int | str) -> int:
    """A task's seed (an int in [0, 2**32)) from the run's ``seed`` and the task's ``identity``.

    Uses ``np.random.SeedSequence([seed, *identity])``; strings (e.g. goal ids) enter through
    their SHA-256. The result depends on nothing else: not on the worker, the backend or the order
    in which tasks run, so adding tasks to a run or resuming it leaves every other task unchanged.
    """
    return int(np.random.SeedSequence([_entropy(seed), *map(_entropy, identity)]).generate_state(1)[0])


class Shared(Generic[T]):
    """A read-only value that many tasks share (a robot and its scene, say).

    It travels with every task (pickled once, then the same bytes each time), but each worker
    process unpickles it only once and keeps it, keyed by a random token, so per-process caches on
    the value (a robot's collision world) survive from one task to the next. In this process
    :attr:`value` is the original object.
    """

    __slots__ = ("token", "_value", "_blob")

    def __init__(self, value: T):
        self.token = uuid.uuid4().hex
        self._value = value
        self._blob: bytes | None = None

    @property
    def value(self) -> T:
        """The shared object (do not mutate it: workers would not see the change)."""
        return self._value

    def __reduce__(self):
        if self._blob is None:
            self._blob = pickle.dumps(self._value, protocol=pickle.HIGHEST_PROTOCOL)
        return (_restore_shared, (self.token, self._blob))

    def __repr__(self) -> str:
        return f"Shared({type(self._value).__name__}, token={self.token[:8]})"


def _restore_shared(token: str, blob: bytes) -> Shared:
    value = _SHARED_CACHE.get(token)
    if value is None:
        value = pickle.loads(blob)
        _SHARED_CACHE[token] = value
        while len(_SHARED_CACHE) > _SHARED_CACHE_SIZE:
            _SHARED_CACHE.popitem(last=False)
    else:
        _SHARED_CACHE.move_to_end(token)
    out = Shared.__new__(Shared)
    out.token, out._value, out._blob = token, value, blob
    return out


class _Raised:
    """An ArmswarmError raised by a task, returned as a value so that Dask does not retry it."""

    def __init__(self, exc: ArmswarmError):
        try:  # exceptions with a custom __init__ may not survive pickling: fall back to the base class
            pickle.loads(pickle.dumps(exc))
        except Exception:
            base = InvalidInputError if isinstance(exc, InvalidInputError) else ArmswarmError
            exc = base(str(exc))
        self.exc = exc


class _Chunk:
    """``fn`` over a list of tasks, as one task (see ``Executor(chunk_size=...)``)."""

    def __init__(self, fn: Callable[[Any], Any]):
        self.fn = fn
        self.__name__ = f"{getattr(fn, '__name__', 'task')}-chunk"

    def __call__(self, tasks: list[Any]) -> list[Any]:
        return [self.fn(task) for task in tasks]


def _pin_to_one_cpu(slot: int) -> None:
    """Restrict the calling thread (and the threads it starts) to one CPU, chosen by ``slot``.

    With ``ARMSWARM_COLLISION_THREADS`` > 1 every worker's collision checks start that many OpenMP
    threads (:func:`armswarm.collision.default_threads`); N workers x N threads on N cores makes
    every OpenMP barrier wait for descheduled threads, 10-40x slower per task (BENCHMARKS.md,
    scale). One CPU per worker keeps the process pool's parallelism and nothing else.
    """
    if not hasattr(os, "sched_setaffinity"):  # pragma: no cover - macOS / Windows
        return
    cpus = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpus[slot % len(cpus)]})


def _local_dask_slot() -> int | None:
    """This Dask worker's slot: its name, which a LocalCluster sets to 0..n-1 (kept across restarts)."""
    from distributed import get_worker

    name = get_worker().name
    return name if isinstance(name, int) else None


_PINNED = threading.local()


def _call(fn: Callable[[Any], Any], task: Any, pin_local_dask: bool = False) -> Any:
    if pin_local_dask and not getattr(_PINNED, "done", False):
        slot = _local_dask_slot()
        if slot is not None:
            _pin_to_one_cpu(slot)
        _PINNED.done = True
    try:
        return fn(task)
    except ArmswarmError as exc:
        return _Raised(exc)


def _unwrap(out: Any) -> Any:
    if isinstance(out, _Raised):
        raise out.exc
    return out


def _exit_when_gone(pid: int) -> None:
    """Exit this process (at once, mid-task) as soon as process ``pid`` ends, even by kill -9.

    A pool worker is a child of the fork server, not of the process that uses the pool, and each
    worker keeps the fork server and the resource tracker alive: without this, killing the parent
    leaves them all running. A daemon thread waits on a pidfd of ``pid`` (Linux >= 5.3), else polls it.
    """
    def watch() -> None:
        try:
            fd = os.pidfd_open(pid)
        except ProcessLookupError:
            os._exit(1)
        except (AttributeError, OSError):  # no pidfd here: poll
            while True:
                time.sleep(0.5)
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    os._exit(1)
                except PermissionError:
                    pass
        select.select([fd], [], [])  # readable when the process has ended
        os._exit(1)

    threading.Thread(target=watch, name="armswarm-parent-watch", daemon=True).start()


def _init_pool_worker(counter: Any, parent_pid: int | None = None) -> None:
    # Ctrl-C reaches the whole process group: let the parent handle it and stop the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent_pid is not None:
        _exit_when_gone(parent_pid)
    with counter.get_lock():
        slot = counter.value
        counter.value += 1
    _pin_to_one_cpu(slot)


def _process_context() -> multiprocessing.context.BaseContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        # Preload armswarm in the fork server (it starts once per parent process): workers then
        # fork with numpy, Pinocchio and coal already imported.
        ctx.set_forkserver_preload(["__main__", "armswarm.planner", "armswarm.sweep", "armswarm.batch"])
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - Windows


def _unreachable(address: str, timeout_s: float, why: str) -> SchedulerUnreachableError:
    return SchedulerUnreachableError(
        f"cannot reach the Dask scheduler at {address!r} within {timeout_s:g} s ({why}); start one with "
        "`dask scheduler` and `dask worker <address>`, or use scheduler 'local'")


def _check_workers(workers: Any) -> int | None:
    return checks.count(workers, "workers", none_ok=True)  # None: every core


class Executor:
    """Runs independent tasks on one backend; use it as a context manager.

    Args:
        workers: worker processes (default: all cores); 1 runs tasks in this process. With
            ``scheduler="local"``: the LocalCluster's worker count. Not allowed with a scheduler
            address (that cluster has its own workers).
        scheduler: None (local processes), ``"local"`` (start a ``distributed.LocalCluster``) or the
            address of a Dask scheduler, ``"tcp://host:8786"``.
        progress: show a progress bar on stderr (tasks done / total, rate, ETA); None: only when
            stderr is a terminal; ``"lines"``: a plain line every few seconds (for logs and pipes,
            :mod:`armswarm.progress`).
        retries: extra attempts for a task whose worker died (local processes) or that raised
            something other than an ArmswarmError (Dask).
        connect_timeout_s: seconds to wait for the Dask scheduler, and for its first worker.
        chunk_size: tasks sent to a worker together (local processes and Dask). 1 (default) is
            right for tasks of 10 ms or more; for tasks of a few ms a chunk of 10-50 divides the
            dispatch cost (about 0.5 ms per task on local processes, several ms on Dask). A chunk
            is retried as a whole; each task's result is still yielded once.

    Example::

        with Executor(workers=2) as ex:
            for task, result in ex.map_unordered(fn, tasks):   # as they finish
                ...
            results = ex.map(fn, tasks)                        # in the order of tasks

    ``fn`` and the tasks must be picklable (``fn`` a module-level function) unless ``workers=1``.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, *, progress: bool | None = None,
                 retries: int = DEFAULT_RETRIES, connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
                 chunk_size: int = 1):
        workers = _check_workers(workers)
        if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
            raise InvalidInputError(f"scheduler must be 'local' or a Dask address like tcp://host:8786, "
                                    f"got {scheduler!r}")
        if scheduler is not None and scheduler != "local" and workers is not None:
            raise InvalidInputError(f"workers={workers} cannot be combined with the scheduler address {scheduler!r}: "
                                    "that cluster has its own workers (workers applies to local processes and "
                                    "to scheduler='local')")
        retries = checks.count(retries, "retries", 0)
        connect_timeout_s = checks.positive(connect_timeout_s, "connect_timeout_s", "number of seconds")
        self.chunk_size = checks.count(chunk_size, "chunk_size")
        self.scheduler = scheduler
        self.workers = workers if workers is not None else (default_workers() if scheduler in (None, "local") else None)
        self.progress = check_progress(progress)
        self.retries = int(retries)
        self.connect_timeout_s = float(connect_timeout_s)
        self._pool: ProcessPoolExecutor | None = None
        self._abandoned = False
        self._cluster: Any = None
        self._client: Any = None
        self._started = False

    # ------------------------------------------------------------------ lifecycle
    @property
    def backend(self) -> str:
        """``"in-process"``, ``"processes"`` or ``"dask"``."""
        if self.scheduler is not None:
            return "dask"
        return "in-process" if self.workers == 1 else "processes"

    def __enter__(self) -> Executor:
        self.start()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc_info: object) -> None:
        self.close(wait=exc_type is None)

    def start(self) -> Executor:
        """Start the pool or connect to Dask (done by ``with`` and by the first map; idempotent)."""
        if self._started:
            return self
        if self.backend == "processes":
            self._pool = self._new_pool()
        elif self.backend == "dask":
            self._start_dask()
        self._started = True
        return self

    def close(self, wait: bool = True) -> None:
        """Stop the pool, or disconnect from Dask (and stop the LocalCluster this started).

        ``wait=False`` (after an error or Ctrl-C) stops local workers at once instead of letting
        their current tasks finish.
        """
        if self._pool is not None:
            pool, self._pool = self._pool, None
            if wait:
                pool.shutdown(wait=True, cancel_futures=True)
            else:  # stop the workers at once; the pool then fails its queued futures itself
                # (cancelling them as well trips CPython 3.11's terminate_broken: InvalidStateError)
                for process in list((getattr(pool, "_processes", None) or {}).values()):  # no public API < 3.14
                    if process.is_alive():
                        process.terminate()
                pool.shutdown(wait=False)
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
        self._started = False

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (Dask backend, once started), else None."""
        return self._client

    @property
    def n_workers(self) -> int:
        """Workers that run tasks now (1 in this process; for Dask, the cluster's current count)."""
        if self.backend == "dask" and self._client is not None:
            return len(self._client.scheduler_info()["workers"])
        return int(self.workers or 1)

    def describe(self) -> str:
        """A short phrase for summaries, e.g. ``"2 local processes"``."""
        if self.backend == "in-process":
            return "this process"
        if self.backend == "processes":
            return f"{self.workers} local processes"
        where = "a local Dask cluster" if self.scheduler == "local" else f"Dask at {self.scheduler}"
        return f"{self.n_workers if self._client is not None else self.workers} workers on {where}"

    def _new_pool(self) -> ProcessPoolExecutor:
        ctx = _process_context()
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=_init_pool_worker,
                                   initargs=(ctx.Value("i", 0), os.getpid()))

    def _start_dask(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise InvalidInputError("running on Dask (scheduler=...) needs the optional dependency 'distributed': "
                                    "pip install 'armswarm[dask]'") from exc
        if self.scheduler == "local":
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=logging.ERROR)
            self._client = Client(self._cluster, set_as_default=False)
            return
        address = self.scheduler.strip()
        why = scheduler_refusal(address, self.connect_timeout_s)
        if why is not None:
            raise _unreachable(address, self.connect_timeout_s, why)
        try:
            self._client = Client(address, timeout=self.connect_timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise _unreachable(address, self.connect_timeout_s, str(exc)) from exc
        try:
            self._client.wait_for_workers(1, timeout=self.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            self._client.close()
            self._client = None
            raise SchedulerUnreachableError(f"the Dask scheduler at {address!r} has no workers after "
                                            f"{self.connect_timeout_s:g} s; start some with "
                                            f"`dask worker {address}`") from exc

    # ------------------------------------------------------------------ mapping
    def map(self, fn: Callable[[T], R], tasks: Iterable[T], *, desc: str = "tasks", unit: str = "task") -> list[R]:
        """``[fn(t) for t in tasks]``, run on this executor's backend; results in task order."""
        tasks = list(tasks)
        out: list[Any] = [None] * len(tasks)
        for i, result in self._run(fn, tasks, desc, unit):
            out[i] = result
        return out

    def map_unordered(self, fn: Callable[[T], R], tasks: Iterable[T], *, desc: str = "tasks",
                      unit: str = "task") -> Iterator[tuple[T, R]]:
        """Yield ``(task, fn(task))`` for every task, each exactly once, as they finish.

        In this process the order is the order of ``tasks``; elsewhere it is completion order.
        An ArmswarmError raised by a task is raised here (the remaining tasks are cancelled).
        """
        tasks = list(tasks)
        for i, result in self._run(fn, tasks, desc, unit):
            yield tasks[i], result

    def _run(self, fn: Callable[[Any], Any], tasks: Sequence[Any], desc: str, unit: str) -> Iterator[tuple[int, Any]]:
        self.start()
        runner = {"in-process": self._run_here, "processes": self._run_processes, "dask": self._run_dask}[self.backend]
        size = 1 if self.backend == "in-process" else self.chunk_size
        with progress_bar(len(tasks), desc, unit, self.progress) as bar:
            if size == 1:
                for i, result in runner(fn, tasks):
                    bar.update(1)
                    yield i, result
                return
            chunks = [range(start, min(start + size, len(tasks))) for start in range(0, len(tasks), size)]
            for c, results in runner(_Chunk(fn), [[tasks[i] for i in chunk] for chunk in chunks]):
                bar.update(len(results))
                yield from zip(chunks[c], results)

    def _run_here(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, task in enumerate(tasks):
            yield i, fn(task)

    def _run_processes(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if self._abandoned:  # a previous map stopped early: drop its leftovers
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            self._abandoned = False
        window = _IN_FLIGHT_PER_WORKER * int(self.workers or 1)
        queue = deque(range(len(tasks)))
        attempts = [0] * len(tasks)
        pending: dict[Future, int] = {}
        try:
            while queue or pending:
                while queue and len(pending) < window:
                    i = queue.popleft()
                    pending[self._pool.submit(_call, fn, tasks[i])] = i
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken: list[int] = []
                for fut in sorted(done, key=pending.__getitem__):
                    i = pending.pop(fut)
                    try:
                        out = fut.result()
                    except BrokenProcessPool:
                        broken.append(i)
                        continue
                    yield i, _unwrap(out)
                if broken:  # a worker died: every unfinished task goes again, on a new pool
                    broken += pending.values()
                    pending.clear()
                    for i in broken:
                        attempts[i] += 1
                    worst = max(broken, key=attempts.__getitem__)
                    if attempts[worst] > self.retries:
                        raise ExecutorError(f"task {worst} ({reprlib.repr(tasks[worst])}) did not finish: its worker "
                                            f"process died {attempts[worst]} times (retries={self.retries})")
                    self._pool.shutdown(wait=False)
                    self._pool = self._new_pool()
                    queue.extendleft(sorted(broken, reverse=True))
        finally:  # stopped early (error, Ctrl-C, consumer gone): the pool still holds our tasks
            self._abandoned = bool(pending)

    def _run_dask(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        client = self._client
        pin = self._cluster is not None  # our LocalCluster: one CPU per worker, as for local processes
        prefix = f"{getattr(fn, '__name__', 'task')}-{uuid.uuid4().hex[:8]}"
        by_key: dict[str, int] = {}
        seen: set[int] = set()

        def submit(i: int):
            fut = client.submit(_call, fn, tasks[i], pin, key=f"{prefix}-{i}", retries=self.retries, pure=False)
            by_key[fut.key] = i
            return fut

        upcoming = iter(range(len(tasks)))
        first = [submit(i) for _, i in zip(range(_DASK_IN_FLIGHT), upcoming)]
        running = as_completed(first, loop=client.loop)
        live = {f.key: f for f in first}
        try:
            for fut in running:
                i = by_key[fut.key]
                live.pop(fut.key, None)
                try:
                    out = fut.result()
                except KilledWorker as exc:
                    raise ExecutorError(f"task {i} ({reprlib.repr(tasks[i])}) did not finish: it was running on "
                                        f"every worker that died ({exc})") from exc
                fut.release()
                nxt = next(upcoming, None)
                if nxt is not None:
                    new = submit(nxt)
                    live[new.key] = new
                    running.add(new)
                if i in seen:  # cannot happen with one key per task; guards "written exactly once"
                    continue
                seen.add(i)
                yield i, _unwrap(out)
        finally:
            if live:
                client.cancel(list(live.values()))


@contextmanager
def borrowed(executor: Executor | None) -> Iterator[Executor]:
    """``executor`` for a ``with`` block, left open; None: a new in-process ``Executor(workers=1)``, closed
    when the block ends. What a function taking ``executor=None`` runs its tasks on."""
    if executor is not None:
        yield executor
        return
    with Executor(workers=1) as own:
        yield own

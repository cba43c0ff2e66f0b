"""Sweep throughput on the executor's backends, and what each backend costs per task.

    python -m armswarm.bench.scale_bench [--runs 400] [--tiny-runs 1500]

Two workloads, each one sweep (:func:`armswarm.sweep.run_sweep`) of seeded runs:

* ``paper``: PSO-C in the paper's two-obstacle scene, goal (22, 22), the paper's settings
  (population 60, at most 500 iterations): a typical sweep task (a few ms to tens of ms).
* ``tiny``: PSO-C in free space capped at 3 iterations: a task of about a millisecond, so that
  the backend's own cost per task shows.

Backends: this process as the library runs by default (batched collision checks on one OpenMP
thread per CPU) and pinned to one CPU (one collision thread: the baseline), 2 local processes and
a 2-worker ``distributed.LocalCluster`` (each worker pinned to its own CPU by the executor), each
with single tasks and with chunks of 25. Reported: start-up (pool or cluster, not in the
throughput), the sweep's wall time and runs/s, the speed-up over the 1-CPU baseline, the plan's
own time per run (measured inside ``plan``) and the dispatch cost per task, ``wall x workers /
runs - plan time per run`` (a task's worker time not spent planning: pickling, queues, scheduler,
result handling). Every backend's rows are checked identical to the baseline's (timings aside).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass

from ..executor import Executor
from ..library import load_robot
from ..scenarios import PAPER_GOAL, paper_scene
from ..sweep import TIMING_FIELDS, SweepResult, run_sweep
from ..tables import markdown_table

WORKERS = 2
CHUNK = 25
BASELINE = "this process, 1 CPU"
THREADED = "this process, ARMSWARM_COLLISION_THREADS=2"
# (label, workers, scheduler, chunk_size, pin this process to one CPU, share of the runs)
BACKENDS = (
    (THREADED, 1, None, 1, False, 0.1),  # can be very slow on a busy machine
    (BASELINE, 1, None, 1, True, 1.0),
    ("local processes", WORKERS, None, 1, False, 1.0),
    (f"local processes, chunks of {CHUNK}", WORKERS, None, CHUNK, False, 1.0),
    ("Dask LocalCluster", WORKERS, "local", 1, False, 1.0),
    (f"Dask LocalCluster, chunks of {CHUNK}", WORKERS, "local", CHUNK, False, 1.0),
)


@dataclass(frozen=True)
class ScaleRow:
    """One workload on one backend (times in seconds unless the name says ms)."""

    workload: str
    backend: str
    workers: int
    chunk_size: int
    runs: int
    startup_s: float
    wall_s: float
    runs_per_s: float
    speedup: float
    plan_ms: float
    dispatch_ms: float
    identical: bool


def _workloads(runs: int, tiny_runs: int) -> dict[str, dict]:
    return {
        "paper": dict(scene=paper_scene(2), method="pso-c", grid={"c1": [2.4]}, runs=runs),
        "tiny": dict(scene=paper_scene(0), method="pso-c", grid={"c1": [2.4]}, runs=tiny_runs, max_iter=3),
    }


def _strip(result: SweepResult) -> list[dict]:
    return [{k: v for k, v in r.record().items() if k not in TIMING_FIELDS} for r in result.rows]


def run(runs: int = 400, tiny_runs: int = 1500, seed: int = 0) -> list[ScaleRow]:
    """Measure every workload on every backend (about half a minute on 2 idle cores)."""
    workloads = _workloads(runs, tiny_runs)
    measured: list[tuple[str, str, int, int, float, float, SweepResult]] = []
    for backend, workers, scheduler, chunk, pin_self, share in BACKENDS:
        affinity = os.sched_getaffinity(0) if pin_self and hasattr(os, "sched_setaffinity") else None
        if affinity is not None:
            os.sched_setaffinity(0, {min(affinity)})
        saved_threads = os.environ.get("ARMSWARM_COLLISION_THREADS")
        if backend == THREADED:
            os.environ["ARMSWARM_COLLISION_THREADS"] = "2"
        try:
            robot = load_robot("planar5")  # fresh: its collision worlds take their thread count from now on
            t0 = time.perf_counter()
            with Executor(workers=workers, scheduler=scheduler, progress=False, chunk_size=chunk) as ex:
                startup = time.perf_counter() - t0
                # warm-up, untimed: imports and first collision worlds in every worker are start-up
                run_sweep(robot, paper_scene(2), "pso-c", {"c1": [2.4]}, runs=4 * workers * chunk, seed=seed + 1,
                          goal=PAPER_GOAL, executor=ex)
                for name, spec in workloads.items():
                    spec = dict(spec, runs=max(1, round(spec["runs"] * share)))
                    t = time.perf_counter()
                    result = run_sweep(robot, spec.pop("scene"), spec.pop("method"), spec.pop("grid"), seed=seed,
                                       goal=PAPER_GOAL, executor=ex, **spec)
                    measured.append((name, backend, workers, chunk, startup, time.perf_counter() - t, result))
        finally:
            if affinity is not None:
                os.sched_setaffinity(0, affinity)
            if saved_threads is None:
                os.environ.pop("ARMSWARM_COLLISION_THREADS", None)
            else:
                os.environ["ARMSWARM_COLLISION_THREADS"] = saved_threads
    base = {name: (wall / len(res.rows), _strip(res)) for name, backend, _, _, _, wall, res in measured
            if backend == BASELINE}
    rows = []
    for name, backend, workers, chunk, startup, wall, result in measured:
        n = len(result.rows)
        plan_s = sum(r.time_s for r in result.rows) / n
        same = _strip(result) == base[name][1][:n]  # runs 0..n-1 of the same sweep: the same rows
        rows.append(ScaleRow(name, backend, workers, chunk, n, startup, wall, n / wall, base[name][0] * n / wall,
                             1e3 * plan_s, 1e3 * (wall * workers / n - plan_s), same))
    return rows


def markdown(rows: list[ScaleRow]) -> str:
    """The rows as a Markdown table."""
    header = ("workload", "backend", "workers", "runs", "start-up (s)", "wall (s)", "runs/s", "speed-up vs 1 CPU",
              "plan() per run (ms)", "dispatch per task (ms)", "rows identical")
    return markdown_table(header, ([
        r.workload, r.backend, r.workers, r.runs, f"{r.startup_s:.2f}", f"{r.wall_s:.2f}", f"{r.runs_per_s:.0f}",
        f"{r.speedup:.2f}x", f"{r.plan_ms:.2f}", f"{r.dispatch_ms:.2f}", "yes" if r.identical else "NO",
    ] for r in rows), left=2)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=400, help="runs of the paper workload")
    parser.add_argument("--tiny-runs", type=int, default=1500, help="runs of the tiny workload")
    args = parser.parse_args(argv)
    print(markdown(run(args.runs, args.tiny_runs)))


if __name__ == "__main__":
    main()

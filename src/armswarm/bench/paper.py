"""The seed paper's Tables 3, 4 and 5, regenerated: five methods x three scenes x N seeded runs.

Each run is ``plan(planar5, (22, 22), paper_scene(n), method=..., seed=..., swarm_tol="tol")`` with
the paper's settings (population 60, at most 500 iterations, tolerance 0.1, restart after 50 stalled
loops, 5 elites, the 2.5 deg singularity band; the swarm alone must meet the tolerance). The
paper's three measures are reported as it defines them, before our polish: average error, average
converging time (s) and average loop count; we add
the success rate (error <= 0.1 and collision-free after an independent re-check) and the median
time of a whole ``plan(..., path=False)`` call (goal configuration, polish and checks; the paper
stops at the goal configuration, so the path to it is benchmarked separately in ``path_bench``).
The peer is ``scipy.optimize.differential_evolution(vectorized=True)``
on the same objective, bounds, population size and stopping tolerance.

:func:`speed` times the product instead: ``plan()`` with its defaults (``swarm_tol="auto"``: the
swarm hands over to the polish at reach / 10) in the two-obstacle scene, against the same scipy
peer and against scipy stopped at the same hand-over cost and finished by the same polish, run
by run in one process.
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import executor
from ..library import load_robot
from ..objective import GoalObjective
from ..optim import METHODS
from ..planner import plan
from ..problem import build_problem
from ..progress import progress_bar
from ..refine import polish
from ..result import row_columns
from ..robot import Robot
from ..scenarios import PAPER_GOAL, paper_scene
from ..scene import Scene
from ..tables import markdown_table
from .rows import write_csv

SCENES = (0, 1, 2)
SCENE_TITLES = {0: "Table 3: free space", 1: "Table 4: one obstacle", 2: "Table 5: two obstacles"}
# The seed paper's Tables 3-5: (average error, average converging time [s], average loop count).
PAPER_TABLES: dict[int, dict[str, tuple[float, float, float]]] = {
    0: {"de": (0.0788, 0.4787, 46.8), "pso-c": (0.0589, 0.1724, 9.3), "pso-w": (0.0657, 0.3908, 41.0),
        "qpso-c": (0.0790, 0.1832, 8.1), "qpso-w": (0.0694, 0.3969, 31.7)},
    1: {"de": (0.0715, 0.6028, 42.0), "pso-c": (0.0675, 0.1901, 7.1), "pso-w": (0.0742, 0.5501, 35.4),
        "qpso-c": (0.0676, 0.2534, 8.7), "qpso-w": (0.0632, 0.7313, 48.8)},
    2: {"de": (0.0781, 0.7093, 37.4), "pso-c": (0.0669, 0.2474, 7.7), "pso-w": (0.0679, 0.6803, 35.6),
        "qpso-c": (0.5080, 0.2845, 8.3), "qpso-w": (0.0738, 0.9858, 46.8)},
}
ASSUMPTIONS = [
    "link lengths 10 (reach 50 > |(22, 22)| = 31.1); the paper gives none",
    "joint limits +-90 deg; the paper gives none",
    "links are line segments (capsules of radius 0) tested against the polygon interiors",
    "start (and base) at the zero configuration; goal (22, 22); tolerance 0.1",
    "population 60, at most 500 iterations, restart after 50 loops without improvement, 5 elites",
    "qPSO share moved by quadratic approximation: 0.3",
    "PSO velocity clamp 0.5 x joint range; positions clipped to the limits (velocity zeroed there)",
    "collision weight W = 2 x (reach + |goal - base|) + 1, so any colliding cost exceeds any free one",
    "loop count = iterations until the error first met the tolerance; time = the swarm's wall time",
]
PEER = "scipy-de"
# scipy DE stopped at plan()'s default hand-over cost, then armswarm's polish (speed section only)
PEER_HANDOVER = "scipy-de+polish"
# Not in the paper: DE with the current best as I_r1 (DE/best/1), our documented alternative reading.
VARIANTS: dict[str, tuple[str, dict]] = {"de-best": ("de", {"params": {"base": "best"}})}
COLUMNS = (*METHODS, *VARIANTS, PEER)
# The speed table's column of plan() with every default (method pso-c, local solves first).
LOCAL_FIRST = "defaults"
# RunRow's fields taken from Plan.row().
_RUN_FIELDS = row_columns("success", "swarm_success", "status", "swarm_error", "error", "swarm_time_s", "time_s",
                          "iterations", "evaluations")


@dataclass
class RunRow:
    """One seeded run of one method in one scene."""

    scene: int
    method: str
    run: int
    seed: int
    success: bool
    swarm_success: bool
    status: str
    swarm_error: float
    error: float
    swarm_time_s: float
    time_s: float
    iterations: int
    evaluations: int
    history: list[float] = field(repr=False, default_factory=list)
    mode: str = "paper"  # "paper": the swarm alone meets the tolerance; "default": plan()'s defaults


def task_seed(seed: int, scene: int, method: str, run: int) -> int:
    """A run's seed from the bench seed and the run's identity (never from execution order):
    :func:`armswarm.executor.task_seed` of (scene, the method's column, run)."""
    # both scipy runs share a stream; the defaults column is pso-c's
    method_index = COLUMNS.index({PEER_HANDOVER: PEER, LOCAL_FIRST: "pso-c"}.get(method, method))
    return executor.task_seed(seed, scene, method_index, run)


@functools.cache
def _robot() -> Robot:
    """One planar5 for every run, as a user planning many goals keeps theirs: its collision world
    and pool for a scene are built on the first plan (:func:`cold_start_ms` times that) and reused."""
    return load_robot("planar5")


@functools.cache
def _scene(scene: int) -> Scene:
    return paper_scene(scene)


def cold_start_ms(repeats: int = 5) -> float:
    """Median time (ms) of the first ``plan()`` of a freshly loaded robot in the two-obstacle scene
    (it builds the collision world and its pool), for comparison with the warm runs."""
    times = []
    for r in range(repeats):
        p = plan(load_robot("planar5"), PAPER_GOAL, paper_scene(2), seed=r, path=False)
        times.append(p.time_s)
    return float(np.median(times) * 1e3)


def run_one(scene: int, method: str, run: int, seed: int, mode: str = "paper") -> RunRow:
    """One seeded run; ``mode="paper"``: the swarm alone must meet the tolerance (``swarm_tol="tol"``),
    ``"default"``: the swarm first, handing over to the polish at reach / 10 (``strategy="swarm"``,
    ``swarm_tol="auto"``). The column :data:`LOCAL_FIRST` is ``plan()`` with every default (local
    solves first, the swarm only when they fail)."""
    robot = _robot()
    s = task_seed(seed, scene, method, run)
    if method in (PEER, PEER_HANDOVER):
        return _run_scipy(robot, scene, run, s, handover=method == PEER_HANDOVER, mode=mode)
    if method == LOCAL_FIRST:
        p = plan(robot, PAPER_GOAL, _scene(scene), seed=s, path=False)
    else:
        name, options = VARIANTS.get(method, (method, {}))
        # The paper's problem is the goal configuration: time it without the start -> goal path.
        p = plan(robot, PAPER_GOAL, _scene(scene), method=name, seed=s, path=False, strategy="swarm",
                 swarm_tol="tol" if mode == "paper" else "auto", time_budget_s=None, **options)
    return RunRow(scene, method, run, s, **p.pick(_RUN_FIELDS), history=[float(h) for h in p.history], mode=mode)


def _run_scipy(robot, scene: int, run: int, seed: int, handover: bool = False, mode: str = "paper") -> RunRow:
    """scipy DE on our objective until the best cost is <= the tolerance; with ``handover``, until it
    is <= plan()'s default hand-over cost, then one armswarm polish (timed with it)."""
    from scipy.optimize import differential_evolution

    problem = build_problem(robot, PAPER_GOAL, _scene(scene), tol=0.1)  # plan()'s defaults otherwise
    goal, world, sc = problem.goal, problem.search, problem.scene
    objective = GoalObjective(world, goal)
    tol = goal.tol
    stop_at = problem.handover if handover else tol
    history: list[float] = []

    def stop(intermediate_result) -> bool:
        history.append(float(intermediate_result.fun))
        return intermediate_result.fun <= stop_at

    start = time.perf_counter()
    res = differential_evolution(lambda X: objective(np.ascontiguousarray(X.T)),
                                 np.column_stack([robot.lower, robot.upper]), popsize=12, maxiter=500,
                                 tol=0, atol=0, polish=False, vectorized=True, updating="deferred",
                                 seed=np.random.default_rng(seed), callback=stop)
    q = swarm_q = np.asarray(res.x)
    swarm_time = time.perf_counter() - start
    if handover and res.fun < objective.collision_weight:
        q, _ = polish(world, goal, swarm_q)
    elapsed = time.perf_counter() - start

    def checked(x: np.ndarray) -> tuple[float, bool]:  # (error, within tol and collision-free)
        err = float(np.linalg.norm(robot.fk(x) - goal.position))
        return err, err <= tol and not robot.in_collision(x, sc)

    swarm_error, swarm_success = checked(swarm_q)
    error, success = (swarm_error, swarm_success) if q is swarm_q else checked(q)
    return RunRow(scene, PEER_HANDOVER if handover else PEER, run, seed, success, swarm_success,
                  "converged" if success else "max_iter", swarm_error, error, swarm_time, elapsed, len(history),
                  objective.n_evals, history, mode)


def run(runs: int = 10, seed: int = 0, methods: Sequence[str] = (*METHODS, *VARIANTS),
        scenes: Sequence[int] = SCENES,
        peer: bool = True, progress: bool = True) -> list[RunRow]:
    """All runs, in a fixed order; each run's seed depends only on (seed, scene, method, run)."""
    tasks = [(sc, m, r) for sc in scenes for m in (*methods, *((PEER,) if peer else ())) for r in range(runs)]
    bar = _progress(len(tasks), progress, "paper tables")
    rows = []
    for sc, m, r in tasks:
        rows.append(run_one(sc, m, r, seed))
        bar.update(1)
    bar.close()
    return rows


def speed(runs: int = 100, seed: int = 0, methods: Sequence[str] = (*METHODS, *VARIANTS), scene: int = 2,
          progress: bool = True) -> list[RunRow]:
    """``plan()`` with its defaults in ``scene`` for every method, and both scipy peers, interleaved
    run by run (so the machine's noise spreads evenly over the columns)."""
    columns = (LOCAL_FIRST, *methods, PEER, PEER_HANDOVER)
    bar = _progress(runs * len(columns), progress, "speed")
    rows = []
    for r in range(runs):
        for m in columns:
            rows.append(run_one(scene, m, r, seed, mode="default" if m != PEER else "paper"))
            bar.update(1)
    bar.close()
    return rows


def speed_summary(rows: Sequence[RunRow]) -> dict[str, dict[str, float]]:
    """Per column of :func:`speed`: success rate, median / p95 time, median evaluations, speed-up."""
    out: dict[str, dict[str, float]] = {}
    for m in dict.fromkeys(r.method for r in rows):
        sel = [r for r in rows if r.method == m]
        times = np.array([r.time_s for r in sel])
        out[m] = {"runs": len(sel), "success_rate": float(np.mean([r.success for r in sel])),
                  "median_time_ms": float(np.median(times) * 1e3),
                  "p95_time_ms": float(np.percentile(times, 95) * 1e3),
                  "median_evals": float(np.median([r.evaluations for r in sel])),
                  "median_iterations": float(np.median([r.iterations for r in sel]))}
    if PEER in out:
        for v in out.values():
            v["speedup_vs_scipy"] = out[PEER]["median_time_ms"] / v["median_time_ms"]
    return out


def speed_markdown(rows: Sequence[RunRow]) -> str:
    summary = speed_summary(rows)
    what = {PEER: "scipy DE to the tolerance 0.1", PEER_HANDOVER: "scipy DE to cost 5, then our polish",
            LOCAL_FIRST: "plan() defaults: local solves first"}
    header = ("method", "what runs", "success", "median time per solve (ms)", "p95 (ms)", "median evaluations",
              "median iterations", "speed-up vs scipy DE (median times)")
    return markdown_table(header, ([
        m, what.get(m, "the swarm first, then the polish"), f"{v['success_rate']:.0%}", f"{v['median_time_ms']:.2f}",
        f"{v['p95_time_ms']:.2f}", f"{v['median_evals']:.0f}", f"{v['median_iterations']:.0f}",
        f"{v['speedup_vs_scipy']:.1f}x" if m != PEER and "speedup_vs_scipy" in v else "",
    ] for m, v in summary.items()), left=2)


def _progress(total: int, enabled: bool | str, desc: str):
    return progress_bar(total, desc, "run", enabled)


def aggregate(rows: Sequence[RunRow]) -> dict[int, dict[str, dict[str, float]]]:
    """Per scene and method: the paper's averages, success rate and median times."""
    out: dict[int, dict[str, dict[str, float]]] = {}
    for row in rows:
        out.setdefault(row.scene, {}).setdefault(row.method, {})
    for sc, by_method in out.items():
        for m in by_method:
            sel = [r for r in rows if r.scene == sc and r.method == m]
            by_method[m] = {
                "runs": len(sel),
                "success_rate": float(np.mean([r.success for r in sel])),
                "swarm_success_rate": float(np.mean([r.swarm_success for r in sel])),
                "avg_error": float(np.mean([r.swarm_error for r in sel])),
                "avg_time_s": float(np.mean([r.swarm_time_s for r in sel])),
                "avg_loops": float(np.mean([r.iterations for r in sel])),
                "median_time_s": float(np.median([r.time_s for r in sel])),
                "median_evals": float(np.median([r.evaluations for r in sel])),
            }
    return out


def table_markdown(summary: dict, scene: int) -> str:
    methods = [m for m in COLUMNS if m in summary[scene]]
    paper = PAPER_TABLES[scene]
    header = ["measure", *(c for m in methods for c in ((f"{m} ours", f"{m} paper") if m in paper else (m,)))]

    def cells(key: str, paper_index: int | None, fmt: str) -> list[str]:
        out = []
        for m in methods:
            out.append(format(summary[scene][m][key], fmt))
            if m in paper:
                out.append(format(paper[m][paper_index], fmt) if paper_index is not None else "-")
        return out

    measures = (("average error", "avg_error", 0, ".4f"), ("average converging time (s)", "avg_time_s", 1, ".4f"),
                ("average loop count", "avg_loops", 2, ".1f"),
                ("success, swarm alone (paper's sense)", "swarm_success_rate", None, ".0%"),
                ("success of plan() (after polish)", "success_rate", None, ".0%"),
                ("median time per solve (ms)", "median_time_s_ms", None, ".2f"),
                ("median evaluations", "median_evals", None, ".0f"))
    table = markdown_table(header, ([label, *cells(key, index, fmt)] for label, key, index, fmt in measures))
    return f"**{SCENE_TITLES[scene]}**\n\n{table}"


def _with_ms(summary: dict) -> dict:
    for by_method in summary.values():
        for v in by_method.values():
            v["median_time_s_ms"] = v["median_time_s"] * 1e3
    return summary


def report(rows: Sequence[RunRow]) -> str:
    summary = _with_ms(aggregate(rows))
    runs = max(r.run for r in rows) + 1
    parts = [f"{runs} seeded runs per cell; ours = this machine, paper = the seed's Tables 3-5 (10 runs, their "
             "machine). Each run is `plan(..., swarm_tol=\"tol\", path=False)`: the swarm alone must reach the "
             "tolerance, as in the paper. Error, time and loop count are the swarm's, before armswarm's polish. "
             "`de` follows the "
             "paper's words (I_r1 random, DE/rand/1); `de-best` (not in the paper) takes the current best as "
             "I_r1. Success counts error <= 0.1 and collision-free, re-checked independently."]
    parts += [table_markdown(summary, sc) for sc in sorted(summary)]
    parts.append("Assumptions (the paper leaves these open):\n" + "\n".join(f"- {a}" for a in ASSUMPTIONS))
    return "\n\n".join(parts)


def write_runs_csv(rows: Sequence[RunRow], path: Path) -> Path:
    """One CSV row per run, every :class:`RunRow` field but the history."""
    fields = [f for f in RunRow.__dataclass_fields__ if f != "history"]
    return write_csv(({k: v for k, v in asdict(r).items() if k != "history"} for r in rows), path, fields)


def write_outputs(rows: Sequence[RunRow], out_dir: str | Path) -> dict[str, Path]:
    """CSV of every run, JSON of the aggregates, the Markdown report and a PNG convergence plot."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "paper_runs.csv", "json": out / "paper_tables.json", "md": out / "paper_tables.md",
             "png": out / "paper_convergence.png"}
    write_runs_csv(rows, paths["csv"])
    summary = _with_ms(aggregate(rows))
    paths["json"].write_text(json.dumps({"summary": {str(k): v for k, v in summary.items()},
                                         "paper": {str(k): v for k, v in PAPER_TABLES.items()},
                                         "assumptions": ASSUMPTIONS}, indent=2) + "\n")
    paths["md"].write_text(report(rows) + "\n")
    convergence_plot(rows, paths["png"])
    return paths


def write_speed(rows: Sequence[RunRow], out_dir: str | Path) -> dict[str, Path]:
    """CSV of every :func:`speed` run, JSON of :func:`speed_summary` and a PNG (:func:`speed_plot`)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "speed_runs.csv", "json": out / "speed_summary.json", "png": out / "paper_speed.png"}
    write_runs_csv(rows, paths["csv"])
    paths["json"].write_text(json.dumps(speed_summary(rows), indent=2) + "\n")
    speed_plot(rows, paths["png"])
    return paths


def speed_plot(rows: Sequence[RunRow], path: Path) -> Path:
    """Time per solve of every :func:`speed` column: median bar, 5-95 % whiskers, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = speed_summary(rows)
    names = list(summary)
    times = [np.array([r.time_s for r in rows if r.method == m]) * 1e3 for m in names]
    medians = np.array([np.median(t) for t in times])
    low = medians - np.array([np.percentile(t, 5) for t in times])
    high = np.array([np.percentile(t, 95) for t in times]) - medians
    colours = ["tab:grey" if m in (PEER, PEER_HANDOVER) else "tab:blue" for m in names]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.bar(names, medians, yerr=[low, high], color=colours, capsize=3)
    for x, v in enumerate(summary.values()):
        rate = v["success_rate"]
        label = f"{v['median_time_ms']:.2f} ms" + (f"\n{rate:.0%} success" if rate < 1 else "")
        ax.annotate(label, (x, medians[x]), textcoords="offset points", xytext=(0, 4), ha="center", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per solve (ms), median and 5-95 %")
    ax.set_title("two-obstacle scene: plan(..., path=False) with its defaults (blue) against scipy DE (grey)")
    ax.tick_params(axis="x", rotation=20)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def convergence_plot(rows: Sequence[RunRow], path: Path) -> Path:
    """Median best cost vs iteration, one line per method, one panel per scene (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = sorted({r.scene for r in rows})
    fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 4), sharey=True, squeeze=False)
    for ax, sc in zip(axes[0], scenes):
        for m in COLUMNS:
            hist = [r.history for r in rows if r.scene == sc and r.method == m and r.history]
            if not hist:
                continue
            length = max(len(h) for h in hist)
            # A run that stopped keeps its last best cost: pad so the median covers every run.
            padded = np.array([h + [h[-1]] * (length - len(h)) for h in hist])
            ax.plot(np.median(padded, axis=0), label=m)
        ax.axhline(0.1, color="grey", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_xlim(0, 80)
        ax.set_title(SCENE_TITLES[sc])
        ax.set_xlabel("iteration")
    axes[0][0].set_ylabel("best cost (median over runs)")
    axes[0][-1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

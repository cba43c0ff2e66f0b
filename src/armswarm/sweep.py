"""Parameter sweeps: a Cartesian grid of one method's hyper-parameters x seeded runs.

Every (grid point, run) is one task, ``plan(robot, goal, scene, settings=settings, params=point,
seed=task_seed(seed, run))`` with ``path=False`` and, unless asked otherwise, ``swarm_tol="tol"``
(the paper's problem is the goal configuration, and the swarm alone must meet the tolerance), run on an
:class:`~armswarm.executor.Executor`, so the rows are identical in this process, on local worker
processes and on Dask.

Seeding: a run's seed depends on the sweep's ``seed`` and the run index only, not on the grid point
(common random numbers): run ``r`` of every grid point starts from the same random stream, so the
differences between grid points are the parameters' doing, and adding values to the grid leaves
the existing rows unchanged. Any row can be replayed alone: ``plan(..., params=<its parameters>,
seed=<its seed>, path=False, swarm_tol="tol")``.

CSV (one row per run, sorted by grid point then run): ``method, point`` (index in the full
Cartesian grid, first parameter varying slowest), one column per swept parameter, ``run, seed,
success`` (plan's verified success, after polish), ``swarm_success`` (the swarm alone met the
tolerance collision-free: the paper's success), ``status, swarm_error`` (the paper's error, before
polish), ``error`` (after polish), ``iterations`` (the paper's loop count), ``evaluations,
swarm_time_s, time_s`` (wall times in seconds: the swarm's, and the whole plan's).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import math
import os
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np

from . import checks
from .errors import InvalidInputError, OptionIgnoredWarning, UnknownChoiceError
from .executor import Executor, Shared, borrowed, task_seed
from .optim.params import PARAM_TYPES, check_method, resolve_params
from .planner import plan
from .result import row_columns
from .robot import Robot, as_robot
from .scenarios import PAPER_GOAL
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings
from .tables import markdown_table

__all__ = ["TIMING_FIELDS", "PointSummary", "SkippedPoint", "SweepResult", "SweepRow", "grid_points",
           "check_grid", "parse_param", "plot_sweep", "run_sweep", "sweepable_params", "valid_points"]

#: Row fields that are wall times and so differ from one execution to the next.
TIMING_FIELDS = ("swarm_time_s", "time_s")
# The columns of Plan.row() a sweep keeps, in its CSV's order.
_RESULT_FIELDS = row_columns("success", "swarm_success", "status", "swarm_error", "error", "iterations", "evaluations",
                             *TIMING_FIELDS)
# A range NAME=START:STOP:STEP may not expand to more values than this (a typo guard).
_MAX_RANGE_VALUES = 1000


# --------------------------------------------------------------------------- grid
def sweepable_params(method: str) -> dict[str, type]:
    """The numeric hyper-parameters of ``method`` (name -> ``int`` or ``float``), in dataclass order."""
    cls = PARAM_TYPES[check_method(method)]
    hints = get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if hints[f.name] in (int, float)}


def parse_param(text: str) -> tuple[str, tuple[float, ...]]:
    """``"c1=2.0,2.4,2.8"`` -> ``("c1", (2.0, 2.4, 2.8))``; ``"c1=2:4:0.5"`` is 2, 2.5, ..., 4 (inclusive).

    Names and values are checked against a method by :func:`check_grid`.
    """
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name or not rest.strip():
        raise InvalidInputError(f"a swept parameter is NAME=V1,V2,... or NAME=START:STOP:STEP, got {text!r}")
    what = f"parameter {name}"
    if ":" in rest:
        parts = rest.split(":")
        if len(parts) != 3:
            raise InvalidInputError(f"{what}: a range is START:STOP:STEP, got {rest!r}")
        start, stop, step = (checks.number_text(p, f"{what}:") for p in parts)
        if step <= 0 or stop < start:
            raise InvalidInputError(f"{what}: a range START:STOP:STEP needs STEP > 0 and STOP >= START, got {rest!r}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > _MAX_RANGE_VALUES:
            raise InvalidInputError(f"{what}: {rest!r} gives {count} values (at most {_MAX_RANGE_VALUES})")
        return name, tuple(round(start + k * step, 12) for k in range(count))
    return name, tuple(checks.number_text(v, f"{what}:") for v in rest.split(","))


def check_grid(method: str, grid: Mapping[str, Iterable[float]] | None) -> dict[str, tuple[float, ...]]:
    """``grid`` (parameter name -> values) checked for ``method``: known numeric fields, finite
    numbers, integers for integer fields, no repeated value. Raises :class:`UnknownChoiceError`
    (listing the sweepable names) or :class:`InvalidInputError`."""
    allowed = sweepable_params(method)
    out: dict[str, tuple[float, ...]] = {}
    for name, values in (grid or {}).items():
        if name not in allowed:
            raise UnknownChoiceError(f"{method} parameter to sweep", name, allowed)
        vals = tuple(values)
        if not vals:
            raise InvalidInputError(f"parameter {name} needs at least one value")
        checked = []
        for v in vals:
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(v):
                raise InvalidInputError(f"parameter {name}: values must be finite numbers, got {v!r}")
            if allowed[name] is int:
                if float(v) != int(v):
                    raise InvalidInputError(f"parameter {name} of {method} is an integer, got {v!r}")
                v = int(v)
            else:
                v = float(v)
            checked.append(v)
        repeated = sorted({v for v in checked if checked.count(v) > 1})
        if repeated:
            raise InvalidInputError(f"parameter {name} lists {', '.join(map(str, repeated))} more than once")
        out[name] = tuple(checked)
    return out


def grid_points(grid: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    """The Cartesian product of ``grid`` as dicts, the first parameter varying slowest."""
    names = list(grid)
    return [dict(zip(names, combo)) for combo in itertools.product(*(grid[n] for n in names))]


def valid_points(method: str, grid: Mapping[str, Iterable[float]] | None, *, skip_invalid: bool = False
                 ) -> tuple[list[tuple[int, dict[str, float]]], list[SkippedPoint]]:
    """``(index, point)`` for every grid point ``method`` accepts, and the points it refuses.

    A refused point (e.g. PSO-C with c1 + c2 <= 4) raises :class:`InvalidInputError`, unless
    ``skip_invalid``; no valid point at all always raises.
    """
    points, skipped = [], []
    for index, point in enumerate(grid_points(check_grid(method, grid))):
        try:
            resolve_params(method, point)
        except InvalidInputError as exc:
            if not skip_invalid:
                raise InvalidInputError(f"grid point {point} is not valid for {method}: {exc} (drop it from the "
                                        "grid, or skip such points: skip_invalid=True, --skip-invalid)") from None
            skipped.append(SkippedPoint(index, point, str(exc)))
            continue
        points.append((index, point))
    if not points:
        raise InvalidInputError(f"no valid grid point to run for {method}: {skipped[0].reason}")
    return points, skipped


# --------------------------------------------------------------------------- tasks
@dataclass(frozen=True)
class SweepProblem:
    """What every run of a sweep shares (sent once per worker process)."""

    robot: Robot
    scene: Scene
    goal: tuple[float, ...]
    settings: PlanSettings


@dataclass(frozen=True)
class SweepTask:
    """One run of one grid point."""

    problem: Shared[SweepProblem]
    point: int
    params: tuple[tuple[str, float], ...]
    run: int
    seed: int


@dataclass(frozen=True)
class SweepRow:
    """The outcome of one run (see the module docstring for the fields)."""

    method: str
    point: int
    params: dict[str, float]
    run: int
    seed: int
    success: bool
    swarm_success: bool
    status: str
    swarm_error: float
    error: float
    iterations: int
    evaluations: int
    swarm_time_s: float
    time_s: float

    def record(self) -> dict[str, Any]:
        """The row as flat ``column -> value`` (the CSV's columns, parameters by name)."""
        out: dict[str, Any] = {"method": self.method, "point": self.point, **self.params, "run": self.run,
                               "seed": self.seed}
        out.update({k: getattr(self, k) for k in _RESULT_FIELDS})
        return out


def run_sweep_task(task: SweepTask) -> SweepRow:
    """Run one task (module-level, so worker processes can import it)."""
    p = task.problem.value
    params = dict(task.params)
    with warnings.catch_warnings():  # run_sweep warned once already, not once per run
        warnings.simplefilter("ignore", OptionIgnoredWarning)
        result = plan(p.robot, p.goal, p.scene, seed=task.seed, settings=p.settings, params=params)
    return SweepRow(p.settings.method, task.point, params, task.run, task.seed, **result.pick(_RESULT_FIELDS))


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class SkippedPoint:
    """A grid point the method refuses (e.g. PSO-C with c1 + c2 <= 4), left out with ``skip_invalid``."""

    point: int
    params: dict[str, float]
    reason: str


@dataclass(frozen=True)
class PointSummary:
    """Per grid point: rates over its runs and medians (times in seconds)."""

    point: int
    params: dict[str, float]
    runs: int
    success_rate: float
    swarm_success_rate: float
    median_iterations: float
    median_swarm_error: float
    median_time_s: float


@dataclass
class SweepResult:
    """Rows of a sweep (sorted by grid point, then run) and how it was run.

    Attributes:
        method, grid, runs, seed: what was swept.
        rows: one :class:`SweepRow` per run.
        skipped: grid points left out because the method refuses them (``skip_invalid``).
        backend: where it ran (e.g. ``"2 local processes"``); elapsed_s: wall time [s].
    """

    method: str
    grid: dict[str, tuple[float, ...]]
    runs: int
    seed: int
    rows: list[SweepRow]
    skipped: list[SkippedPoint] = field(default_factory=list)
    backend: str = ""
    elapsed_s: float = 0.0

    @property
    def columns(self) -> list[str]:
        """The CSV header."""
        return ["method", "point", *self.grid, "run", "seed", *_RESULT_FIELDS]

    def summary(self) -> list[PointSummary]:
        """One :class:`PointSummary` per grid point that ran, in grid order."""
        by_point: dict[int, list[SweepRow]] = {}
        for row in self.rows:
            by_point.setdefault(row.point, []).append(row)
        return [PointSummary(point, rows[0].params, len(rows),
                             float(np.mean([r.success for r in rows])),
                             float(np.mean([r.swarm_success for r in rows])),
                             float(np.median([r.iterations for r in rows])),
                             float(np.median([r.swarm_error for r in rows])),
                             float(np.median([r.time_s for r in rows])))
                for point, rows in sorted(by_point.items())]

    def table(self) -> str:
        """The summary as a Markdown table (one line per grid point)."""
        names = list(self.grid)
        head = ["point", *names, "runs", "success", "swarm success", "median iterations", "median swarm error",
                "median time (ms)"]
        body: list[tuple[int, list[str]]] = []
        for s in self.summary():
            body.append((s.point, [str(s.point), *(f"{s.params[n]:g}" for n in names), str(s.runs),
                                   f"{s.success_rate:.0%}", f"{s.swarm_success_rate:.0%}", f"{s.median_iterations:.1f}",
                                   f"{s.median_swarm_error:.4f}", f"{s.median_time_s * 1e3:.2f}"]))
        for sk in self.skipped:
            body.append((sk.point, [str(sk.point), *(f"{sk.params[n]:g}" for n in names), "0",
                                    f"skipped: {sk.reason}"]))
        width = len(head)  # a skipped point's row says why in one cell; pad it to the header
        rows = [[*cells, *[""] * (width - len(cells))] for _, cells in sorted(body, key=lambda b: b[0])]
        return markdown_table(head, rows, left=0)

    def write_csv(self, path: str | os.PathLike) -> Path:
        """Write every row (see the module docstring); replaces ``path`` atomically. Returns the path.

        ``"-"`` (or ``/dev/stdout``) writes to the standard output, and a device or named pipe
        (``/dev/null``) is written as it is, never replaced (:func:`armswarm.checks.stream_kind`)."""
        path = Path(path)
        kind = checks.stream_kind(path)
        if kind is not None:
            text = io.StringIO()
            writer = csv.DictWriter(text, fieldnames=self.columns, lineterminator="\n")
            writer.writeheader()
            writer.writerows(row.record() for row in self.rows)
            _write_stream(path, kind, text.getvalue().encode("utf-8"))
            return path
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".part")
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns, lineterminator="\n")
            writer.writeheader()
            for row in self.rows:
                writer.writerow(row.record())
        os.replace(tmp, path)
        return path

    def plot(self, path: str | os.PathLike) -> Path:
        """PNG of the sweep (see :func:`plot_sweep`)."""
        return plot_sweep(self, path)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: what was swept, per-point summaries and skipped points."""
        return {"method": self.method, "grid": {k: list(v) for k, v in self.grid.items()}, "runs": self.runs,
                "seed": self.seed, "backend": self.backend, "elapsed_s": self.elapsed_s,
                "summary": [dataclasses.asdict(s) for s in self.summary()],
                "skipped": [dataclasses.asdict(s) for s in self.skipped]}


def check_position(goal: Any) -> tuple[float, ...]:
    """A goal position as a tuple of 2 (x, y; z = 0) or 3 finite floats, else InvalidInputError."""
    arr = np.asarray(goal, dtype=float).reshape(-1) if np.ndim(goal) == 1 else None
    if arr is None or arr.shape not in ((2,), (3,)) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"goal must be a position: 2 finite numbers (x, y; z = 0) or 3 (x, y, z), got {goal!r}")
    return tuple(float(v) for v in arr)


def run_sweep(
    robot: Robot,
    scene: ObstacleLike,
    method: str,
    grid: Mapping[str, Iterable[float]] | None = None,
    *,
    runs: int = 10,
    seed: int = 0,
    goal: Sequence[float] = PAPER_GOAL,
    settings: PlanSettings | None = None,
    skip_invalid: bool = False,
    executor: Executor | None = None,
    **options: Any,
) -> SweepResult:
    """Run ``runs`` seeded plans for every point of the Cartesian ``grid`` of ``method``'s parameters.

    Args:
        robot, scene, goal: the problem; goal is a tip position (x, y) or (x, y, z) in the robot's length
            unit, default the paper's (22, 22).
        method: ``"de"``, ``"pso-w"``, ``"pso-c"``, ``"qpso-w"`` or ``"qpso-c"``.
        grid: parameter name -> values, overriding the paper's preset (Table 2); names are the
            numeric fields of the method's dataclass (:func:`sweepable_params`). None or empty:
            the preset alone.
        runs: seeded runs per grid point; seed: the sweep's seed (>= 0), see the module docstring.
        settings, **options: how each run plans, as for :func:`armswarm.plan` (``tol``, ``penalty``,
            ``pop_size``, ``max_iter``, ...); ``path`` is always False, ``swarm_tol`` defaults to
            ``"tol"`` (the swarm alone must meet the tolerance, as in the paper), so that the swarm's
            success rate and loop count measure the swept parameters, and ``time_budget_s`` to None
            (rows never depend on the machine's speed).
        skip_invalid: leave out grid points the method refuses (PSO-C's c1 + c2 <= 4, ...) instead
            of raising; they are listed in ``result.skipped``.
        executor: where to run (default: this process); results do not depend on it.

    Raises:
        InvalidInputError / UnknownChoiceError: a bad name, value or grid point, before any run.
    """
    checked = check_grid(method, grid)
    runs = checks.count(runs, "runs", 1)
    seed = checks.count(seed, "seed", 0)
    robot = as_robot(robot)
    goal_xyz = check_position(goal)
    base = PlanSettings(swarm_tol="tol", time_budget_s=None) if settings is None else settings
    settings = PlanSettings.from_options(base, **options, method=method, path=False)
    settings.warn_ignored(stacklevel=2)

    points, skipped = valid_points(method, checked, skip_invalid=skip_invalid)
    problem = Shared(SweepProblem(robot, as_scene(scene), goal_xyz, settings))
    tasks = [SweepTask(problem, index, tuple(point.items()), run, task_seed(seed, run))
             for index, point in points for run in range(runs)]
    with borrowed(executor) as ex:
        start = time.perf_counter()
        found: dict[tuple[int, int], SweepRow] = {}
        for task, row in ex.map_unordered(run_sweep_task, tasks, desc=f"sweep {method}", unit="run"):
            key = (task.point, task.run)
            if key in found:  # each task is yielded once; never keep a second copy
                continue
            found[key] = row
    rows = [found[(t.point, t.run)] for t in tasks]
    return SweepResult(method, checked, runs, seed, rows, skipped, ex.describe(), time.perf_counter() - start)


# --------------------------------------------------------------------------- plot
def plot_sweep(result: SweepResult, path: str | os.PathLike) -> Path:
    """A PNG of ``result`` next to its CSV.

    Two or more swept parameters (more than one value): heatmaps over the first two of the success
    rate of ``plan()``, the swarm's own success rate (the paper's) and the median iterations; runs of
    the other swept parameters are pooled. One: success rates (bars) and median iterations (line)
    against its values. None: the same for the single point. Needs matplotlib (``pip install 'armswarm[plot]'``).
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise InvalidInputError("the sweep plot needs matplotlib: pip install 'armswarm[plot]'") from exc
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    swept = [n for n, v in result.grid.items() if len(v) > 1]
    title = f"{result.method}: {len(result.rows)} runs, {result.runs} per point"
    if len(swept) >= 2:
        fig = _heatmaps(Figure(figsize=(15, 4.6)), result, swept[0], swept[1])
        if len(swept) > 2:
            title += f" (pooled over {', '.join(swept[2:])})"
    else:
        fig = _line(Figure(figsize=(7, 4.2)), result, swept[0] if swept else None)
    fig.suptitle(title)
    fig.tight_layout()
    kind = checks.stream_kind(path)
    if kind is not None:  # the standard output, /dev/null, a pipe: PNG bytes, written as they are
        png = io.BytesIO()
        fig.savefig(png, dpi=110, format="png")
        _write_stream(path, kind, png.getvalue())
    else:
        fig.savefig(path, dpi=110)
    return path


def _write_stream(path: Path, kind: str, data: bytes) -> None:
    """``data`` to the standard output (``kind == "stdout"``) or to the stream at ``path``, as it is."""
    if kind == "stdout":
        checks.write_stdout(data)
    else:
        with open(path, "wb") as fh:
            fh.write(data)


def _pooled(result: SweepResult, key: tuple[str, ...]) -> dict[tuple[float, ...], list[SweepRow]]:
    out: dict[tuple[float, ...], list[SweepRow]] = {}
    for row in result.rows:
        out.setdefault(tuple(row.params[k] for k in key), []).append(row)
    return out


def _heatmaps(fig, result: SweepResult, x_name: str, y_name: str):
    xs, ys = result.grid[x_name], result.grid[y_name]
    cells = _pooled(result, (x_name, y_name))
    rate, swarm, iters = (np.full((len(ys), len(xs)), np.nan) for _ in range(3))
    for (x, y), rows in cells.items():
        j, i = xs.index(x), ys.index(y)
        rate[i, j] = np.mean([r.success for r in rows])
        swarm[i, j] = np.mean([r.swarm_success for r in rows])
        iters[i, j] = np.median([r.iterations for r in rows])
    panels = ((rate, "success of plan()", "viridis", 1.0, "{:.0%}"),
              (swarm, "success of the swarm alone (paper's)", "viridis", 1.0, "{:.0%}"),
              (iters, "median iterations", "magma_r", None, "{:.0f}"))
    for k, (data, label, cmap, vmax, fmt) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        image = ax.imshow(np.ma.masked_invalid(data), origin="lower", cmap=cmap, vmin=0, vmax=vmax, aspect="auto")
        fig.colorbar(image, ax=ax)
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(x_name)
        ax.set_ylabel(y_name)
        ax.set_title(label, fontsize=10)
        for i in range(len(ys)):
            for j in range(len(xs)):
                text = "n/a" if math.isnan(data[i, j]) else fmt.format(data[i, j])
                ax.text(j, i, text, ha="center", va="center", fontsize=8, color=_ink(image, data[i, j]))
    return fig


def _ink(image, value: float) -> str:
    """Black or white text, whichever reads better on the cell's colour."""
    if math.isnan(value):
        return "black"
    r, g, b, _ = image.cmap(image.norm(value))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


def _line(fig, result: SweepResult, name: str | None):
    ax = fig.add_subplot(1, 1, 1)
    if name is None:
        groups = {("preset",): result.rows}
        xs = [0]
        labels = [", ".join(f"{k}={v[0]:g}" for k, v in result.grid.items()) or "preset"]
    else:
        groups = _pooled(result, (name,))
        xs = list(range(len(result.grid[name])))
        labels = [f"{v:g}" for v in result.grid[name]]
    keys = list(groups) if name is None else [(v,) for v in result.grid[name]]
    rate = [np.mean([r.success for r in groups[k]]) if k in groups else np.nan for k in keys]
    swarm = [np.mean([r.swarm_success for r in groups[k]]) if k in groups else np.nan for k in keys]
    iters = [np.median([r.iterations for r in groups[k]]) if k in groups else np.nan for k in keys]
    ax.bar([x - 0.2 for x in xs], rate, width=0.4, color="tab:blue", alpha=0.7, label="success of plan()")
    ax.bar([x + 0.2 for x in xs], swarm, width=0.4, color="tab:cyan", alpha=0.7, label="swarm alone (paper's)")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate", color="tab:blue")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_xticks(xs, labels)
    ax.set_xlabel(name or "parameters")
    twin = ax.twinx()
    twin.plot(xs, iters, "o-", color="tab:red", label="median iterations")
    twin.set_ylabel("median iterations", color="tab:red")
    finite = [v for v in iters if not math.isnan(v)]
    twin.set_ylim(0, max([1.0, *finite]) * 1.15)
    return fig

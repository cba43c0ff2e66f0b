"""Solve many goals for one robot and scene: goals from a CSV, solutions streamed to a CSV, resumable.

Goals CSV: a header naming ``x`` and ``y`` and optionally ``z`` (default 0) and ``id`` (any order,
any case; other columns are ignored), then one goal position per row in the robot's length unit.
Without an ``id`` column a goal's id is its 0-based row number among the data rows. Ids must be
unique.

Solutions CSV (one row per goal, in the order the goals finish; sort by ``id`` if needed):

    id, x, y, z, success, status, error, clearance, swarm_error, iterations, evaluations, time_s,
    seed, q0 ... q{nq-1}, path_waypoints, duration_s, message

``q0..q{nq-1}`` is the goal configuration (rad, or the length unit for prismatic joints), also
for a failed goal (its best try); ``error`` the tip's distance to the goal after the polish,
``clearance`` the configuration's minimum signed distance to obstacles and itself (``inf`` with
no obstacle); ``time_s`` the plan's wall time [s]; ``seed`` the plan's seed. With ``path=True``
(``--path``) ``success`` also requires a certified collision-free path from the start
configuration, and ``path_waypoints`` / ``duration_s`` describe it; the default is no path
(``path=False``: goal configurations only, several times faster), and those columns are empty.
Floats are written with Python's ``repr``, so they read back exactly.

Streaming and resume: each row is written and flushed as soon as its goal is solved, so an
interrupted run keeps every finished goal. ``resume=True`` reads the file first, drops a final
line cut off mid-write (no trailing newline), and solves only the goals whose id is not there yet;
rows already written, successful or not, are kept (a goal's seed depends only on the batch seed
and its id, so solving it again would give the same row). Resuming with other settings (method,
scene, seed) mixes them in one file: keep them the same.
"""

from __future__ import annotations

import csv
import io
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import checks
from .errors import InvalidInputError
from .executor import Executor, Shared, task_seed
from .planner import plan
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings

__all__ = ["BatchGoal", "BatchResult", "GoalsFileNotFoundError", "Solution", "completed_goals", "read_goals",
           "run_batch", "solution_columns"]


class GoalsFileNotFoundError(InvalidInputError, FileNotFoundError):
    """The goals CSV does not exist."""


@dataclass(frozen=True)
class BatchGoal:
    """One goal: its id (a string) and tip position (x, y, z) in the robot's length unit."""

    id: str
    position: tuple[float, float, float]


def read_goals(path: str | os.PathLike) -> list[BatchGoal]:
    """The goals of a goals CSV (see the module docstring), in file order.

    Raises:
        GoalsFileNotFoundError: no such file.
        InvalidInputError: no x or y column, a value that is not a finite number, an empty or
            repeated id, or no goal at all.
    """
    path = Path(path)
    if not path.is_file():
        raise GoalsFileNotFoundError(f"goals file not found: {path}")
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise InvalidInputError(f"{path} is empty; it needs a header with x, y (and optionally z, id)")
    header = [h.strip().lower() for h in rows[0]]
    missing = [c for c in ("x", "y") if c not in header]
    if missing:
        raise InvalidInputError(f"{path} has no {' or '.join(missing)} column; its header is {rows[0]}, "
                                "expected x, y and optionally z and id")
    col = {name: header.index(name) for name in ("id", "x", "y", "z") if name in header}
    goals: list[BatchGoal] = []
    seen: dict[str, int] = {}
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue  # blank line
        if len(row) < len(header):
            raise InvalidInputError(f"{path} line {line}: {len(row)} values for {len(header)} columns")
        xyz = tuple(checks.number_text(row[col[c]], f"{path} line {line}: {c} =") if c in col else 0.0
                    for c in ("x", "y", "z"))
        goal_id = row[col["id"]].strip() if "id" in col else str(len(goals))
        if not goal_id or "\n" in goal_id or "\r" in goal_id:
            raise InvalidInputError(f"{path} line {line}: the id must be a non-empty single-line string")
        if goal_id in seen:
            raise InvalidInputError(f"{path} line {line}: id {goal_id!r} already used on line {seen[goal_id]}; "
                                    "ids must be unique")
        seen[goal_id] = line
        goals.append(BatchGoal(goal_id, xyz))
    if not goals:
        raise InvalidInputError(f"{path} has a header but no goal")
    return goals


# The columns picked from Plan.row() around the goal configuration q0..q{nq-1}.
_BEFORE_Q = ("success", "status", "error", "clearance", "swarm_error", "iterations", "evaluations", "time_s", "seed")
_AFTER_Q = ("path_waypoints", "duration_s", "message")


def solution_columns(nq: int) -> list[str]:
    """The solutions CSV header for a robot with ``nq`` joints."""
    return ["id", "x", "y", "z", *_BEFORE_Q, *(f"q{i}" for i in range(nq)), *_AFTER_Q]


@dataclass(frozen=True)
class BatchProblem:
    """What every goal of a batch shares (sent once per worker process)."""

    robot: Robot
    scene: Scene
    settings: PlanSettings


@dataclass(frozen=True)
class BatchTask:
    """One goal to solve, with its seed."""

    problem: Shared[BatchProblem]
    goal: BatchGoal
    seed: int

    def __repr__(self) -> str:
        return f"BatchTask(goal={self.goal.id!r}, seed={self.seed})"


@dataclass(frozen=True)
class Solution:
    """One solved (or honestly failed) goal: a row of the solutions CSV (module docstring).

    ``values`` are the row's cells after the id and the position, in :func:`solution_columns` order.
    """

    id: str
    position: tuple[float, float, float]
    values: tuple[Any, ...]

    @property
    def success(self) -> bool:
        return bool(self.values[0])

    def cells(self) -> list[Any]:
        """The row's values in :func:`solution_columns` order (None for an empty cell)."""
        return [self.id, *self.position, *self.values]


def solve_goal(task: BatchTask) -> Solution:
    """Solve one goal (module-level, so worker processes can import it)."""
    p = task.problem.value
    row = plan(p.robot, task.goal.position, p.scene, seed=task.seed, settings=p.settings).row()
    q = [row[f"q{i}"] for i in range(p.robot.nq)]
    return Solution(task.goal.id, task.goal.position, (*(row[k] for k in _BEFORE_Q), *q, *(row[k] for k in _AFTER_Q)))


def completed_goals(path: str | os.PathLike, columns: Sequence[str]) -> dict[str, bool]:
    """Goal id -> success for every complete row of a solutions CSV, repairing the file first.

    A final line without its newline was cut off mid-write: it is removed from the file (the
    file is truncated to its last complete line), so appending continues on a clean line. A
    header-only or empty file gives ``{}``; an empty file gets no header here (the writer adds it).

    Raises:
        InvalidInputError: the header is not ``columns`` (another robot or another tool wrote it),
            or a complete line does not have one value per column.
    """
    path = Path(path)
    data = path.read_bytes()
    keep = data.rfind(b"\n") + 1  # end of the last complete line
    if keep < len(data):
        with path.open("r+b") as fh:
            fh.truncate(keep)
        data = data[:keep]
    if not data:
        return {}
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    if rows[0] != list(columns):
        raise InvalidInputError(f"{path} does not have the columns this batch writes (its header is "
                                f"{','.join(rows[0])}; expected {','.join(columns)}): was it written for another "
                                "robot? Use another output file, or overwrite it")
    done: dict[str, bool] = {}
    success = list(columns).index("success")
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise InvalidInputError(f"{path} line {line} has {len(row)} values for {len(columns)} columns; "
                                    "repair or remove that line to resume")
        done[row[0]] = row[success] == "True"
    return done


@dataclass(frozen=True)
class BatchResult:
    """What a batch did. ``solved + failed`` covers every goal now in the output file.

    Attributes:
        out: the solutions CSV. goals: goals asked for. done_before: goals found already solved
            in ``out`` (resume). ran: goals solved in this call. solved / failed: goals with
            ``success`` True / False in ``out``. backend: where it ran. elapsed_s: wall time [s].
    """

    out: Path
    goals: int
    done_before: int
    ran: int
    solved: int
    failed: int
    backend: str
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        return {"out": str(self.out), "goals": self.goals, "done_before": self.done_before, "ran": self.ran,
                "solved": self.solved, "failed": self.failed, "backend": self.backend, "elapsed_s": self.elapsed_s}

    def summary(self) -> str:
        """One readable line."""
        rate = f", {self.ran / self.elapsed_s:.1f} goals/s" if self.ran and self.elapsed_s > 0 else ""
        resumed = f" ({self.done_before} already in the file)" if self.done_before else ""
        return (f"{self.solved} of {self.goals} goals solved, {self.failed} failed{resumed}; {self.ran} solved now on "
                f"{self.backend} in {self.elapsed_s:.1f} s{rate}; written to {self.out}")


def run_batch(
    robot: Robot,
    goals: Sequence[BatchGoal],
    out: str | os.PathLike,
    *,
    scene: ObstacleLike = (),
    seed: int = 0,
    resume: bool = False,
    overwrite: bool = False,
    executor: Executor | None = None,
    settings: PlanSettings | None = None,
    **options: Any,
) -> BatchResult:
    """Solve every goal with ``plan()`` and stream one row per goal to ``out`` (module docstring).

    Args:
        robot, scene: the arm and its obstacles.
        goals: from :func:`read_goals`, or ``BatchGoal(id, (x, y, z))`` built by hand; unique ids.
        out: the solutions CSV.
        seed: the batch seed (>= 0); goal ``id`` is solved with ``task_seed(seed, id)``.
        settings, **options: how each goal is planned, as for :func:`armswarm.plan` (``method``, ``tol``,
            ``penalty``, ``pop_size``, ``max_iter``, ...); ``path`` (plan and certify the path from the
            start configuration, slower) defaults to False here, and ``time_budget_s`` to None (a
            goal's row depends on the seed, never on the machine's speed; the iteration budgets bound
            the search).
        resume: keep the rows already in ``out`` and solve only the missing goals.
        overwrite: replace an existing ``out``. Without ``resume`` or ``overwrite`` an existing,
            non-empty ``out`` is an error, so a finished batch is never lost by accident.
        executor: where to run (default: this process); rows do not depend on it.

    Raises:
        InvalidInputError: bad arguments, an existing ``out`` (see ``overwrite``), or an ``out``
            written with other columns. KeyboardInterrupt propagates after the file is closed:
            every row written so far stays, ready for ``resume``.
    """
    robot = as_robot(robot)
    seed = checks.count(seed, "seed", 0)
    # no wall-time bound by default: a goal's row must not depend on the machine (resume, backends)
    base = PlanSettings(path=False, time_budget_s=None) if settings is None else settings
    settings = PlanSettings.from_options(base, **options)
    if resume and overwrite:
        raise InvalidInputError("resume and overwrite exclude each other: resume keeps the rows in the output, "
                                "overwrite discards them")
    goals = list(goals)
    if not goals or not all(isinstance(g, BatchGoal) for g in goals):
        raise InvalidInputError("goals must be a non-empty sequence of BatchGoal (see read_goals)")
    ids = [g.id for g in goals]
    if len(set(ids)) != len(ids):
        raise InvalidInputError("goal ids must be unique")
    problem = Shared(BatchProblem(robot, as_scene(scene), settings))

    out = Path(out)
    columns = solution_columns(robot.nq)
    existing = out.is_file() and out.stat().st_size > 0
    if existing and not (resume or overwrite):
        raise InvalidInputError(f"{out} already exists; resume it (resume=True, --resume) or replace it "
                                "(overwrite=True, --overwrite)")
    done = completed_goals(out, columns) if existing and resume else {}
    wanted = set(ids)
    done = {k: v for k, v in done.items() if k in wanted}
    tasks = [BatchTask(problem, g, task_seed(seed, g.id)) for g in goals if g.id not in done]

    out.parent.mkdir(parents=True, exist_ok=True)
    append = resume and out.is_file() and out.stat().st_size > 0
    solved = sum(done.values())
    failed = len(done) - solved
    own = executor is None
    ex = Executor(workers=1) if own else executor
    start = time.perf_counter()
    try:
        with out.open("a" if append else "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            if not append:
                writer.writerow(columns)
                fh.flush()
            written: set[str] = set()
            for task, solution in ex.map_unordered(solve_goal, tasks, desc="batch", unit="goal"):
                if task.goal.id in written:  # each task is yielded once; never write a row twice
                    continue
                writer.writerow(["" if v is None else v for v in solution.cells()])
                fh.flush()
                written.add(task.goal.id)
                solved += solution.success
                failed += not solution.success
    finally:
        if own:
            ex.close()
    return BatchResult(out, len(goals), len(done), len(tasks), solved, failed, ex.describe(),
                       time.perf_counter() - start)

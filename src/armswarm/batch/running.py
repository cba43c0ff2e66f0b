"""Running a batch: every goal's task on an executor, one row streamed to the output as each finishes
(:func:`run_batch`), and what the run did (:class:`BatchResult`)."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import checks
from ..errors import InvalidInputError
from ..executor import Executor, Shared, borrowed, task_seed
from ..many import BatchGoal, BatchProblem, BatchTask, batch_settings, check_goal_id, solve_goal, warn_ignored
from ..problem import parse_start
from ..robot import Robot, as_robot
from ..scene import ObstacleLike, as_scene
from ..settings import PlanSettings
from .columns import csv_line, solution_cells, solution_columns
from .output import FileOutput, StreamOutput, stream_name
from .record import run_record
from .resume import start_output

__all__ = ["BatchResult", "run_batch"]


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
    joint_names: tuple[str, ...] = ()
    tip_frame: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"out": str(self.out), "goals": self.goals, "done_before": self.done_before, "ran": self.ran,
                "solved": self.solved, "failed": self.failed, "backend": self.backend, "elapsed_s": self.elapsed_s,
                "joint_names": list(self.joint_names), "tip_frame": self.tip_frame}

    def summary(self) -> str:
        """One readable line."""
        rate = f", {self.ran / self.elapsed_s:.1f} goals/s" if self.ran and self.elapsed_s > 0 else ""
        resumed = f" ({self.done_before} already in the file)" if self.done_before else ""
        where = "the standard output" if str(self.out) == checks.STDOUT else self.out
        return (f"{self.solved} of {self.goals} goals solved, {self.failed} failed{resumed}; {self.ran} "
                f"{'goal' if self.ran == 1 else 'goals'} attempted in this run on {self.backend} in "
                f"{self.elapsed_s:.1f} s{rate}; written to {where}")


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
    start: Any = None,
    **options: Any,
) -> BatchResult:
    """Solve every goal with ``plan()`` and stream one row per goal to ``out`` (:mod:`armswarm.batch`).

    Args:
        robot, scene: the arm and its obstacles.
        goals: from :func:`~armswarm.batch.read_goals`, or ``BatchGoal(id, (x, y, z))`` built by hand; unique ids.
        out: the solutions CSV; ``"-"`` (or ``/dev/stdout``) streams it to the standard output, and a device
            or named pipe (``/dev/null``) is written as it is: no record beside it, no lock, no ``resume``.
        seed: the batch seed (>= 0); goal ``id`` is solved with ``task_seed(seed, id)``.
        settings, **options: how each goal is planned, as for :func:`armswarm.plan` (``method``, ``tol``,
            ``penalty``, ``pop_size``, ``max_iter``, ...); ``path`` (plan and certify the path from the
            start configuration, slower) defaults to False here; ``time_budget_s`` is ``plan()``'s
            (1 s per goal; None: the iteration budgets alone bound the search, and a goal's row
            depends on the seed only, never on the machine's speed).
        resume: keep the rows already in ``out`` and solve only the missing goals.
        overwrite: replace an existing ``out``. Without ``resume`` or ``overwrite`` an existing,
            non-empty ``out`` is an error, so a finished batch is never lost by accident.
        executor: where to run (default: this process); rows do not depend on it (unless a goal
            runs out of its time budget; ``time_budget_s=None`` for none).
        start: the start configuration of every goal, as for :func:`armswarm.plan` (values or a
            named state); default zeros clipped to the limits. Kept in the run's record.

    Raises:
        InvalidInputError: bad arguments, an existing ``out`` (see ``overwrite``), an ``out`` that
            cannot be written or that another batch is writing, or (``resume``) an ``out`` that is not
            this batch's: other columns, another problem, rows for other goals (:mod:`armswarm.batch`).
        OutputError: the disk refused a row; the rows written so far stay, ready for ``resume``.
            KeyboardInterrupt propagates after the file is closed, likewise.
    """
    robot = as_robot(robot)
    seed = checks.count(seed, "seed", 0)
    settings = batch_settings(settings, **options)
    if resume and overwrite:
        raise InvalidInputError("resume and overwrite exclude each other: resume keeps the rows in the output, "
                                "overwrite discards them")
    goals = _checked_goals(goals)
    q_start = None if start is None else parse_start(robot, start)
    warn_ignored(settings, goals)
    problem = Shared(BatchProblem(robot, as_scene(scene), settings, q_start))

    out = Path(out)
    columns = solution_columns(robot.joint_names, pose=any(g.orientation is not None for g in goals))
    record = run_record(robot, problem.value.scene, settings, seed, q_start)
    output = _open_output(out, resume)  # a file is locked until the run ends
    try:
        done = start_output(output, columns, record, goals, resume=resume, overwrite=overwrite)
    except BaseException:
        output.close(failed=True)
        raise
    tasks = [BatchTask(problem, g, task_seed(seed, g.id)) for g in goals if g.id not in done]
    solved = sum(done.values())
    failed = len(done) - solved
    with borrowed(executor) as ex:
        began = time.perf_counter()
        try:
            written: set[str] = set()
            for task, solution in ex.map_unordered(solve_goal, tasks, desc="batch", unit="goal"):
                if task.goal.id in written:  # each task is yielded once; never write a row twice
                    continue
                output.write(csv_line(solution_cells(solution, columns, robot.joint_names), output.newline))
                written.add(task.goal.id)
                solved += solution.success
                failed += not solution.success
        finally:
            output.close()
    return BatchResult(out, len(goals), len(done), len(tasks), solved, failed, ex.describe(),
                       time.perf_counter() - began, tuple(robot.joint_names), robot.tip)


def _checked_goals(goals: Sequence[BatchGoal]) -> list[BatchGoal]:
    """``goals`` as a list, refused unless a non-empty sequence of :class:`BatchGoal` with unique, valid ids."""
    goals = list(goals)
    if not goals or not all(isinstance(g, BatchGoal) for g in goals):
        raise InvalidInputError("goals must be a non-empty sequence of BatchGoal (see read_goals)")
    ids = [g.id for g in goals]
    if len(set(ids)) != len(ids):
        raise InvalidInputError("goal ids must be unique")
    for g in goals:
        check_goal_id(g.id, f"goal {g.id!r}:")
    return goals


def _open_output(out: Path, resume: bool) -> FileOutput | StreamOutput:
    """The output to write: a file (:class:`FileOutput`, locked until closed) or a stream, which cannot be resumed."""
    kind = checks.stream_kind(out)
    if kind is not None and resume:
        raise InvalidInputError(f"resume (--resume) reads the output back, and {stream_name(out, kind)} cannot be "
                                "read back; resume a batch that writes to a file")
    return FileOutput(out) if kind is None else StreamOutput(out, kind)

"""Solve many goals for one robot and scene into arrays, in memory: :func:`solve_many`.

Each goal is one task (:class:`BatchTask`: the goal and its seed, ``task_seed(seed, id)``) solved by
``plan()`` on an :class:`~armswarm.executor.Executor`, so the answers are the same in this process, on
local worker processes and on Dask. :mod:`armswarm.batch` runs the same tasks from a goals file into a
resumable solutions CSV; this module reads and writes no file.
"""

from __future__ import annotations

import math
import unicodedata
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks
from .errors import InvalidInputError, OptionIgnoredWarning
from .executor import Executor, Shared, borrowed, task_seed
from .goal import Goal, matrix_quaternion, pose_matrix
from .planner import plan
from .problem import parse_start
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings

__all__ = ["BatchGoal", "BatchProblem", "BatchTask", "CLEARANCE_RESOLUTION_PER_REACH", "ManySolutions", "Solution",
           "batch_settings", "check_goal_id", "round_clearance", "solve_goal", "solve_many", "warn_ignored"]


@dataclass(frozen=True)
class BatchGoal:
    """One goal: its id (a string), tip position (x, y, z) in the robot's length unit and, for a pose
    goal, the orientation as a unit quaternion (w, x, y, z) in the world frame (None: a position goal)."""

    id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] | None = None

    @property
    def goal(self) -> Any:
        """What :func:`armswarm.plan` takes: the position, or a 4x4 pose."""
        if self.orientation is None:
            return self.position
        return pose_matrix(self.position, quat=self.orientation)


def check_goal_id(goal_id: Any, where: str) -> None:
    """A goal id is a non-empty string of printable characters: no line break, tab, NUL or other control
    character (a row is one line, and a NUL in a row means a damaged file: see
    :func:`armswarm.batch.completed_goals`); else InvalidInputError, its message starting with ``where``."""
    if not isinstance(goal_id, str) or not goal_id or any(unicodedata.category(c) == "Cc" for c in goal_id):
        raise InvalidInputError(f"{where} the id {checks.short_repr(goal_id)} must be a non-empty single-line string "
                                "without control characters (line breaks, tabs, NUL)")


@dataclass(frozen=True)
class BatchProblem:
    """What every goal of a batch shares (sent once per worker process)."""

    robot: Robot
    scene: Scene
    settings: PlanSettings
    start: np.ndarray | None = None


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
    """One solved (or honestly failed) goal: its :class:`BatchGoal` and the plan's flat row
    (:meth:`armswarm.Plan.row`, ``q0..q{nq-1}`` for the configuration)."""

    goal: BatchGoal
    row: dict[str, Any]

    @property
    def id(self) -> str:
        return self.goal.id

    @property
    def success(self) -> bool:
        return bool(self.row["success"])


#: The clearance column is rounded to about this fraction of the robot's reach. Robot.clearance of one
#: configuration differs by ~1e-9 of its value between processes (measured: it depends on which collision
#: worlds the process built and queried before, with the same geometry, placements and requests; not on
#: coal's GJK tolerance or warm start), so unrounded rows would differ between backends. At 1e-5 of the
#: reach (1e-4 units for the paper's arm, 10 um for a Panda) two processes still round to different
#: values now and then: about once in 10^5 rows (a 1e-9 difference against a 1e-4 step).
CLEARANCE_RESOLUTION_PER_REACH = 1e-5


def round_clearance(value: float, reach: float) -> float:
    """``value`` rounded to the decimal place of ``CLEARANCE_RESOLUTION_PER_REACH * reach`` (inf stays inf)."""
    if not (math.isfinite(value) and reach > 0):
        return value
    decimals = math.ceil(-math.log10(CLEARANCE_RESOLUTION_PER_REACH * reach))
    return round(value, decimals) + 0.0  # + 0.0: no "-0.0"


def solve_goal(task: BatchTask) -> Solution:
    """Solve one goal (module-level, so worker processes can import it)."""
    p = task.problem.value
    with warnings.catch_warnings():  # the run warned once already (warn_ignored), not once per goal
        warnings.simplefilter("ignore", OptionIgnoredWarning)
        row = plan(p.robot, task.goal.goal, p.scene, start=p.start, seed=task.seed, settings=p.settings).row()
    row["clearance"] = round_clearance(row["clearance"], p.robot.reach)
    return Solution(task.goal, row)


def batch_settings(settings: PlanSettings | None = None, **options: Any) -> PlanSettings:
    """The settings of a batch: ``settings`` and ``options`` as for :func:`armswarm.plan` (the same
    time budget, 1 s per goal by default: ``time_budget_s=None`` for rows that never depend on the
    machine's speed), but by default no path."""
    base = PlanSettings(path=False) if settings is None else settings
    return PlanSettings.from_options(base, **options)


def warn_ignored(settings: PlanSettings, goals: Sequence[BatchGoal]) -> None:
    """Warn once for the whole run (its tasks do not) about the options without effect
    (:meth:`PlanSettings.ignored_options`; ``rot_tol`` when no goal is a pose)."""
    extra = []
    if settings.rot_tol is not None and all(g.orientation is None for g in goals):
        extra.append(("rot_tol", f"rot_tol={settings.rot_tol:g} has no effect: every goal is a position; it applies "
                                 "to pose goals (qw, qx, qy, qz or roll, pitch, yaw columns)"))
    settings.warn_ignored(stacklevel=3, extra=extra)


@dataclass(frozen=True)
class ManySolutions:
    """What :func:`solve_many` found, one entry per goal in the order given.

    Attributes:
        q: (N, nq) goal configurations (the best try for a failed goal), columns in ``joint_names`` order.
        success: (N,) bool, verified as for :func:`armswarm.plan`.
        error: (N,) tip position errors; rotation_error: (N,) orientation errors (rad), NaN for
            position goals; clearance: (N,) minimum signed distances, rounded as the batch CSV's column
            (:func:`round_clearance`), so they equal its values exactly; ``plan().clearance`` is the unrounded
            distance, which can differ in its last bits between processes and threads.
        status: (N,) the plans' statuses (``"converged"``, ``"unreachable"``, ...); message: (N,) their sentences.
        seed: (N,) each goal's seed (``task_seed(seed, str(i))``); time_s: (N,) wall time per goal [s].
        joint_names, tip_frame: the robot's joints and tip frame.
    """

    q: np.ndarray
    success: np.ndarray
    error: np.ndarray
    rotation_error: np.ndarray
    clearance: np.ndarray
    status: np.ndarray
    message: np.ndarray
    seed: np.ndarray
    time_s: np.ndarray
    joint_names: tuple[str, ...]
    tip_frame: str

    def __len__(self) -> int:
        return len(self.success)

    def __repr__(self) -> str:
        return (f"ManySolutions({int(self.success.sum())} of {len(self)} goals solved, nq={self.q.shape[1]}, "
                f"tip_frame={self.tip_frame!r})")


def _as_batch_goals(goals: Any) -> list[BatchGoal]:
    """Goals for :func:`solve_many` as :class:`BatchGoal`s with ids ``"0"``, ``"1"``, ... (a pose keeps its
    orientation as a unit quaternion)."""
    if isinstance(goals, np.ndarray) and goals.ndim in (2, 3):
        goals = list(goals)
    try:
        items = list(goals)
    except TypeError:
        raise InvalidInputError(f"goals must be a sequence of goals, an (N, 3) / (N, 2) array of positions or an "
                                f"(N, 4, 4) array of poses, got {type(goals).__name__}") from None
    if not items:
        raise InvalidInputError("goals is empty: give at least one goal")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, BatchGoal):
            out.append(BatchGoal(str(i), item.position, item.orientation))
            continue
        try:
            parsed = Goal.parse(item, reach=1.0)
        except InvalidInputError as exc:
            raise InvalidInputError(f"goals[{i}]: {exc}") from None
        position = tuple(float(v) for v in parsed.position)
        orientation = None if parsed.rotation is None else matrix_quaternion(parsed.rotation)
        out.append(BatchGoal(str(i), position, orientation))
    return out


def solve_many(robot: Robot, goals: Any, scene: ObstacleLike = (), *, seed: int = 0,
               executor: Executor | None = None, settings: PlanSettings | None = None, start: Any = None,
               **options: Any) -> ManySolutions:
    """Solve many goals for one robot and scene into arrays (no file): the Python form of ``armswarm batch``.

    Args:
        robot, scene: the arm and its obstacles.
        goals: an (N, 3) or (N, 2) array of positions, an (N, 4, 4) array of poses, or a sequence of
            anything :func:`armswarm.plan` takes as a goal (positions, 4x4 matrices, ``pin.SE3``) or
            :class:`BatchGoal`s. Goal ``i`` gets the id ``str(i)`` and the seed ``task_seed(seed, str(i))``,
            so its answer is the row :func:`armswarm.batch.run_batch` writes for a goals CSV without an ``id`` column.
        seed: the run's seed (>= 0); the same seed gives the same arrays on every executor.
        executor: where to run (:class:`~armswarm.executor.Executor`; default: this process).
        settings, **options: as for :func:`armswarm.batch.run_batch` (no path by default; ``plan()``'s time budget).
        start: the start configuration of every goal, as for :func:`armswarm.plan`.

    ``rotation_error`` is NaN for position goals, as :attr:`Plan.rotation_error <armswarm.Plan.rotation_error>`.
    """
    robot = as_robot(robot)
    seed = checks.count(seed, "seed", 0)
    settings = batch_settings(settings, **options)
    batch_goals = _as_batch_goals(goals)
    q_start = None if start is None else parse_start(robot, start)
    warn_ignored(settings, batch_goals)
    problem = Shared(BatchProblem(robot, as_scene(scene), settings, q_start))
    tasks = [BatchTask(problem, g, task_seed(seed, g.id)) for g in batch_goals]
    with borrowed(executor) as ex:
        solutions = ex.map(solve_goal, tasks, desc="solve_many", unit="goal")
    rows = [s.row for s in solutions]

    def column(key: str, dtype: Any = float) -> np.ndarray:
        return np.array([np.nan if r[key] is None and dtype is float else r[key] for r in rows], dtype=dtype)

    q = np.array([[r[f"q{i}"] for i in range(robot.nq)] for r in rows], dtype=float).reshape(len(rows), robot.nq)
    return ManySolutions(q=q, success=column("success", bool), error=column("error"),
                         rotation_error=column("rotation_error"), clearance=column("clearance"),
                         status=column("status", object).astype(str), message=column("message", object),
                         seed=np.array([t.seed for t in tasks], dtype=np.int64), time_s=column("time_s"),
                         joint_names=tuple(robot.joint_names), tip_frame=robot.tip)

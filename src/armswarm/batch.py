"""Solve many goals for one robot and scene: goals from a CSV, solutions streamed to a CSV, resumable.

Goals CSV: a header naming ``x`` and ``y`` and optionally ``z`` (default 0) and ``id`` (any order,
any case; other columns are ignored), then one goal position per row in the robot's length unit.
Without an ``id`` column a goal's id is its 0-based row number among the data rows. Ids must be
unique. Pose goals add an orientation: the columns ``qw, qx, qy, qz`` (a unit quaternion, scalar
first) or ``roll, pitch, yaw`` (rad, about the fixed x, y, z axes, as in URDF); a row whose
orientation cells are all empty is a position goal.

Solutions CSV (one row per goal, in the order the goals finish; sort by ``id`` if needed):

    id, x, y, z, [qw, qx, qy, qz,] success, status, error, [rotation_error,] clearance, swarm_error,
    iterations, evaluations, time_s, seed, q0 ... q{nq-1}, <joint names>, path_waypoints, duration_s,
    message

The bracketed columns are there when some goal is a pose (the goal's orientation as a quaternion,
scalar first, w >= 0; empty for position goals). ``q0..q{nq-1}`` is the goal configuration (rad,
or the length unit for prismatic joints), also for a failed goal (its best try), in the order of
``robot.joint_names``; the same values follow under the joints' own names (``panda_joint1``, ...),
so a reader can pick a joint by name or by position (``q_<name>`` for every joint when some joint's
name is also one of these columns). ``error`` is the tip's distance to the goal
after the polish, ``rotation_error`` the orientation error (rad), ``clearance`` the configuration's
minimum signed distance to obstacles and itself (``inf`` with no obstacle); ``time_s`` the plan's
wall time [s]; ``seed`` the plan's seed. With ``path=True`` (``--path``) ``success`` also requires a
certified collision-free path from the start configuration, and ``path_waypoints`` / ``duration_s``
describe it; the default is no path (``path=False``: goal configurations only, several times
faster), and those columns are empty. Floats are written with Python's ``repr``, so they read back
exactly. :func:`solve_many` solves the same goals into arrays, without a file.

A goals file ending in ``.json`` is a list of goals instead: ``{"position": [x, y, z]}``, optionally with
``"quat": [w, x, y, z]`` or ``"rpy": [roll, pitch, yaw]``, or ``{"pose": [[...], [...], [...], [0, 0, 0, 1]]}``
(a 4x4 homogeneous matrix), each with an optional ``"id"``.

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
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import checks
from .errors import InvalidInputError, OutputExistsError
from .executor import Executor, Shared, task_seed
from .goal import Goal, matrix_quaternion, pose_matrix, quaternion_matrix, rpy_matrix
from .planner import plan
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings

__all__ = ["BatchGoal", "BatchResult", "GoalsFileNotFoundError", "ManySolutions", "Solution", "batch_settings",
           "completed_goals", "read_goals", "run_batch", "solution_columns", "solve_many"]


class GoalsFileNotFoundError(InvalidInputError, FileNotFoundError):
    """The goals CSV does not exist."""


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


_QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
_RPY_COLUMNS = ("roll", "pitch", "yaw")


def _orientation_columns(header: list[str], path: Path) -> tuple[str, ...]:
    """The orientation columns of a goals header: the quaternion's, roll-pitch-yaw's, or none."""
    found = []
    for names in (_QUATERNION_COLUMNS, _RPY_COLUMNS):
        present = [c for c in names if c in header]
        if present and len(present) < len(names):
            missing = [c for c in names if c not in header]
            raise InvalidInputError(f"{path} has {', '.join(present)} but not {', '.join(missing)}: an orientation "
                                    f"needs all of {', '.join(names)}")
        if present:
            found.append(names)
    if len(found) > 1:
        raise InvalidInputError(f"{path} has both quaternion (qw, qx, qy, qz) and roll, pitch, yaw columns; keep one")
    return found[0] if found else ()


def _row_orientation(row: list[str], col: dict[str, int], names: tuple[str, ...], where: str
                     ) -> tuple[float, float, float, float] | None:
    cells = [row[col[c]].strip() for c in names]
    if not any(cells):
        return None  # a position goal in a file of poses
    values = [checks.number_text(cell, f"{where} {c} =") for cell, c in zip(cells, names)]
    try:
        rotation = quaternion_matrix(*values) if names == _QUATERNION_COLUMNS else rpy_matrix(*values)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where} {exc}") from None
    return matrix_quaternion(rotation)


def read_goals(path: str | os.PathLike) -> list[BatchGoal]:
    """The goals of a goals CSV (see the module docstring), in file order.

    Raises:
        GoalsFileNotFoundError: no such file.
        InvalidInputError: no x or y column, a value that is not a finite number, an empty or
            repeated id, an incomplete or non-unit orientation, or no goal at all.
    """
    path = Path(path)
    if not path.is_file():
        raise GoalsFileNotFoundError(f"goals file not found: {path}")
    if path.suffix.lower() == ".json":
        return _read_json_goals(path)
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise InvalidInputError(f"{path} is empty; it needs a header with x, y (and optionally z, id)")
    header = [h.strip().lower() for h in rows[0]]
    missing = [c for c in ("x", "y") if c not in header]
    if missing:
        raise InvalidInputError(f"{path} has no {' or '.join(missing)} column; its header is {rows[0]}, "
                                "expected x, y and optionally z and id")
    orientation = _orientation_columns(header, path)
    col = {name: header.index(name) for name in ("id", "x", "y", "z", *orientation) if name in header}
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
        quat = _row_orientation(row, col, orientation, f"{path} line {line}:") if orientation else None
        goals.append(BatchGoal(goal_id, xyz, quat))
    if not goals:
        raise InvalidInputError(f"{path} has a header but no goal")
    return goals


_JSON_GOAL_KEYS = ("id", "position", "quat", "rpy", "pose")


def _read_json_goals(path: Path) -> list[BatchGoal]:
    """A goals JSON file: a list of objects, each ``{"position": [x, y, z]}`` (or [x, y]), optionally with
    ``"quat": [w, x, y, z]`` or ``"rpy": [roll, pitch, yaw]``, or ``{"pose": 4x4 nested lists}``; and an
    optional ``"id"`` (default: the index)."""
    try:
        items = json.loads(path.read_text(encoding="utf-8-sig"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(items, list) or not items:
        raise InvalidInputError(f"{path} must hold a non-empty JSON list of goals")
    goals: list[BatchGoal] = []
    seen: set[str] = set()
    for i, item in enumerate(items):
        where = f"{path} goal {i}:"
        if not isinstance(item, dict) or ("pose" in item) == ("position" in item):
            raise InvalidInputError(f"{where} each goal is an object with either \"position\" or \"pose\"")
        unknown = sorted(set(item) - set(_JSON_GOAL_KEYS))
        if unknown:
            raise InvalidInputError(f"{where} unknown keys {unknown}; allowed: {', '.join(_JSON_GOAL_KEYS)}")
        goal_id = str(item.get("id", i))
        if goal_id in seen:
            raise InvalidInputError(f"{where} id {goal_id!r} already used; ids must be unique")
        seen.add(goal_id)
        try:
            if "pose" in item:
                if "quat" in item or "rpy" in item:
                    raise InvalidInputError("a \"pose\" already has its orientation: drop \"quat\" / \"rpy\"")
                goal = item["pose"]
            elif "quat" in item or "rpy" in item:
                goal = pose_matrix(item["position"], quat=item.get("quat"), rpy=item.get("rpy"))
            else:
                goal = item["position"]
            parsed = Goal.parse(goal, reach=1.0)
        except (InvalidInputError, TypeError, ValueError) as exc:
            raise InvalidInputError(f"{where} {exc}") from None
        orientation = None if parsed.rotation is None else matrix_quaternion(parsed.rotation)
        goals.append(BatchGoal(goal_id, tuple(float(v) for v in parsed.position), orientation))
    return goals


# The columns picked from Plan.row() around the goal configuration q0..q{nq-1}.
_BEFORE_Q = ("success", "status", "error", "clearance", "swarm_error", "iterations", "evaluations", "time_s", "seed")
_AFTER_Q = ("path_waypoints", "duration_s", "message")


def joint_columns(joints: int | Sequence[str]) -> list[str]:
    """The joint-named columns of the solutions CSV: the joint names themselves, or ``q_<name>`` for
    every joint when some name would clash with another column (a joint called ``x``); none for an int."""
    if isinstance(joints, int):
        return []
    names = [str(n) for n in joints]
    own = {"id", "x", "y", "z", *_QUATERNION_COLUMNS, *_BEFORE_Q, "rotation_error", *_AFTER_Q,
           *(f"q{i}" for i in range(len(names)))}
    return names if not set(names) & own else [f"q_{n}" for n in names]


def solution_columns(joints: int | Sequence[str], *, pose: bool = False) -> list[str]:
    """The solutions CSV header for a robot: ``joints`` is its ``joint_names`` (an int ``nq`` gives the
    positional ``q0..q{nq-1}`` columns alone, the header of files written before joint names).
    ``pose``: some goal has an orientation (its quaternion and ``rotation_error`` columns)."""
    names = joint_columns(joints)
    nq = joints if isinstance(joints, int) else len(names)
    before = list(_BEFORE_Q)
    if pose:
        before.insert(before.index("error") + 1, "rotation_error")
    return ["id", "x", "y", "z", *(_QUATERNION_COLUMNS if pose else ()), *before, *(f"q{i}" for i in range(nq)),
            *names, *_AFTER_Q]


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

    def cells(self, columns: Sequence[str], joint_names: Sequence[str] = ()) -> list[Any]:
        """The row's values in ``columns`` order (:func:`solution_columns`; None for an empty cell)."""
        values = {"id": self.goal.id, **dict(zip("xyz", self.goal.position)),
                  **dict(zip(_QUATERNION_COLUMNS, self.goal.orientation or ())), **self.row,
                  **{name: self.row[f"q{i}"] for i, name in enumerate(joint_columns(joint_names))}}
        return [values.get(c) for c in columns]


def solve_goal(task: BatchTask) -> Solution:
    """Solve one goal (module-level, so worker processes can import it)."""
    p = task.problem.value
    return Solution(task.goal, plan(p.robot, task.goal.goal, p.scene, seed=task.seed, settings=p.settings).row())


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
        return (f"{self.solved} of {self.goals} goals solved, {self.failed} failed{resumed}; {self.ran} "
                f"{'goal' if self.ran == 1 else 'goals'} attempted in this run on {self.backend} in "
                f"{self.elapsed_s:.1f} s{rate}; written to {self.out}")


def batch_settings(settings: PlanSettings | None = None, **options: Any) -> PlanSettings:
    """The settings of a batch: ``settings`` and ``options`` as for :func:`armswarm.plan`, but by
    default no path and no wall-time bound (a goal's answer must not depend on the machine's speed:
    resume, backends; the iteration budgets bound the search)."""
    base = PlanSettings(path=False, time_budget_s=None) if settings is None else settings
    return PlanSettings.from_options(base, **options)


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
    settings = batch_settings(settings, **options)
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
    columns = solution_columns(robot.joint_names, pose=any(g.orientation is not None for g in goals))
    existing = out.is_file() and out.stat().st_size > 0
    if existing and not (resume or overwrite):
        raise OutputExistsError(out, f"{out} already exists; resume it (resume=True) or replace it (overwrite=True)")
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
                writer.writerow(["" if v is None else v for v in solution.cells(columns, robot.joint_names)])
                fh.flush()
                written.add(task.goal.id)
                solved += solution.success
                failed += not solution.success
    finally:
        if own:
            ex.close()
    return BatchResult(out, len(goals), len(done), len(tasks), solved, failed, ex.describe(),
                       time.perf_counter() - start, tuple(robot.joint_names), robot.tip)


@dataclass(frozen=True)
class ManySolutions:
    """What :func:`solve_many` found, one entry per goal in the order given.

    Attributes:
        q: (N, nq) goal configurations (the best try for a failed goal), columns in ``joint_names`` order.
        success: (N,) bool, verified as for :func:`armswarm.plan`.
        error: (N,) tip position errors; rotation_error: (N,) orientation errors (rad), NaN for
            position goals; clearance: (N,) minimum signed distances.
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
               executor: Executor | None = None, settings: PlanSettings | None = None,
               **options: Any) -> ManySolutions:
    """Solve many goals for one robot and scene into arrays (no file): the Python form of ``armswarm batch``.

    Args:
        robot, scene: the arm and its obstacles.
        goals: an (N, 3) or (N, 2) array of positions, an (N, 4, 4) array of poses, or a sequence of
            anything :func:`armswarm.plan` takes as a goal (positions, 4x4 matrices, ``pin.SE3``) or
            :class:`BatchGoal`s. Goal ``i`` gets the id ``str(i)`` and the seed ``task_seed(seed, str(i))``,
            so its answer is the row :func:`run_batch` writes for a goals CSV without an ``id`` column.
        seed: the run's seed (>= 0); the same seed gives the same arrays on every executor.
        executor: where to run (:class:`~armswarm.executor.Executor`; default: this process).
        settings, **options: as for :func:`run_batch` (no path and no wall-time bound by default).
    """
    robot = as_robot(robot)
    seed = checks.count(seed, "seed", 0)
    settings = batch_settings(settings, **options)
    batch_goals = _as_batch_goals(goals)
    problem = Shared(BatchProblem(robot, as_scene(scene), settings))
    tasks = [BatchTask(problem, g, task_seed(seed, g.id)) for g in batch_goals]
    own = executor is None
    ex = Executor(workers=1) if own else executor
    try:
        solutions = ex.map(solve_goal, tasks, desc="solve_many", unit="goal")
    finally:
        if own:
            ex.close()
    rows = [s.row for s in solutions]

    def column(key: str, dtype: Any = float) -> np.ndarray:
        return np.array([np.nan if r[key] is None and dtype is float else r[key] for r in rows], dtype=dtype)

    q = np.array([[r[f"q{i}"] for i in range(robot.nq)] for r in rows], dtype=float).reshape(len(rows), robot.nq)
    return ManySolutions(q=q, success=column("success", bool), error=column("error"),
                         rotation_error=column("rotation_error"), clearance=column("clearance"),
                         status=column("status", object).astype(str), message=column("message", object),
                         seed=np.array([t.seed for t in tasks], dtype=np.int64), time_s=column("time_s"),
                         joint_names=tuple(robot.joint_names), tip_frame=robot.tip)

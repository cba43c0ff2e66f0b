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
name is also one of these columns). ``error`` is the tip's distance to the goal after the polish,
``rotation_error`` the orientation error (rad), ``clearance`` the configuration's minimum signed
distance to obstacles and itself (``inf`` with no obstacle), rounded to 1e-5 of the reach
(:func:`round_clearance`: the same on every backend); ``time_s`` the plan's wall time [s]; ``seed``
the plan's seed. With ``path=True`` (``--path``) ``success`` also requires a certified collision-free
path from the start configuration, and ``path_waypoints`` / ``duration_s`` describe it; the default
is no path (``path=False``: goal configurations only, several times faster), and those columns are
empty. Each goal's search has ``plan()``'s time budget (``time_budget_s``, default 1 s); a goal that
needs longer fails with ``time_budget``, and with the budget ``None`` (``--time-budget none``) every
row depends only on the seed, never on the machine's speed. ``start`` (``--start``) is the start
configuration of every goal (the path's start, and where the local solves begin). Floats are
written with Python's ``repr``, so they read back exactly. :func:`solve_many` solves the same goals
into arrays, without a file.

A goals file ending in ``.json`` is a list of goals instead: ``{"position": [x, y, z]}``, optionally with
``"quat": [w, x, y, z]`` or ``"rpy": [roll, pitch, yaw]``, or ``{"pose": [[...], [...], [...], [0, 0, 0, 1]]}``
(a 4x4 homogeneous matrix), each with an optional ``"id"``.

Streaming and resume: each row is written as soon as its goal is solved, so an interrupted run
keeps every finished goal. Beside ``out`` the batch keeps ``<out>.meta.json``, the record of the
problem its rows answer (:func:`run_record`: robot, scene, seed, every plan setting). ``resume=True``
checks before touching anything: the file must be a solutions CSV with this robot's columns, its
record must match this run (else the error names what differs: "seed: 0 in the file, 3 now"), and
every kept row must be for the position its id now asks for (a goals file without an ``id``
column numbers its rows, so inserting a goal shifts the ids after it: that is refused, not
misread). Only then a final line cut off mid-write is dropped and the missing goals are solved;
rows already written, successful or not, are kept (a goal's seed depends only on the batch seed
and its id, so solving it again would give the same row). A file that fails a check is left as
it is. The output is locked (``fcntl.flock``) while a batch writes it: a second batch on the same
file is refused at once. If the disk refuses a row (full, say), the run stops with
:class:`~armswarm.errors.OutputError`; the rows written stay and ``resume`` finishes the run.

Streams: ``out="-"`` (or a path to the standard output, ``/dev/stdout``) writes the CSV to
``sys.stdout``; a device or named pipe (``/dev/null``, ``mkfifo``) is written as it is. Both get the
header and the rows in order and nothing beside them (no run record, no lock); ``resume`` is refused.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import sys
import time
import unicodedata
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no output lock
    fcntl = None

from . import checks
from .errors import InvalidInputError, OptionIgnoredWarning, OutputError, OutputExistsError
from .executor import Executor, Shared, task_seed
from .goal import Goal, matrix_quaternion, pose_matrix, quaternion_matrix, rpy_matrix
from .planner import plan
from .problem import parse_start
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings

__all__ = ["BatchGoal", "BatchResult", "GoalsFileNotFoundError", "ManySolutions", "RECORD_FORMAT", "Solution",
           "batch_settings", "check_distinct_paths", "completed_goals", "read_goals", "record_differences",
           "record_path", "run_batch", "run_record", "solution_columns", "solve_many"]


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
    """The goals of a goals CSV (see the module docstring), in file order. ``"-"`` reads the standard
    input, and a pipe (``/dev/stdin``, bash's ``<(...)``) is read as a file; a pipe that starts with ``[``
    is a goals JSON list.

    Raises:
        GoalsFileNotFoundError: no such file.
        InvalidInputError: no x or y column, a value that is not a finite number, an empty or
            repeated id, an incomplete or non-unit orientation, or no goal at all.
    """
    path = Path(path)
    if str(path) == "-":  # the standard input
        stdin = getattr(sys.stdin, "buffer", None)
        data = stdin.read() if stdin is not None else sys.stdin.read().encode("utf-8")
    elif path.is_file():
        data = path.read_bytes()
    elif path.exists() and not path.is_dir():  # a pipe: /dev/stdin, bash's <(...), a named pipe
        data = path.read_bytes()
    else:
        raise GoalsFileNotFoundError(f"goals file not found: {path}")
    if path.suffix.lower() == ".json" or (not path.is_file() and data.lstrip()[:1] == b"["):
        return _read_json_goals(path, data)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{path} is not valid UTF-8 text (byte {exc.start})") from None
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:  # e.g. a field over csv.field_size_limit() (128 KB)
        raise InvalidInputError(f"{path} cannot be read as a goals CSV: {exc}") from None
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
        _check_goal_id(goal_id, f"{path} line {line}:")
        if goal_id in seen:
            raise InvalidInputError(f"{path} line {line}: id {goal_id!r} already used on line {seen[goal_id]}; "
                                    "ids must be unique")
        seen[goal_id] = line
        quat = _row_orientation(row, col, orientation, f"{path} line {line}:") if orientation else None
        goals.append(BatchGoal(goal_id, xyz, quat))
    if not goals:
        raise InvalidInputError(f"{path} has a header but no goal")
    return goals


def _check_goal_id(goal_id: Any, where: str) -> None:
    """A goal id is a non-empty string of printable characters: no line break, tab, NUL or other control
    character (a row is one line, and a NUL in a row means a damaged file: see :func:`completed_goals`)."""
    if not isinstance(goal_id, str) or not goal_id or any(unicodedata.category(c) == "Cc" for c in goal_id):
        raise InvalidInputError(f"{where} the id {checks.short_repr(goal_id)} must be a non-empty single-line string "
                                "without control characters (line breaks, tabs, NUL)")


_JSON_GOAL_KEYS = ("id", "position", "quat", "rpy", "pose")


def _read_json_goals(path: Path, data: bytes) -> list[BatchGoal]:
    """A goals JSON file (``data``, read from ``path``): a list of objects, each ``{"position": [x, y, z]}`` (or
    [x, y]), optionally with ``"quat": [w, x, y, z]`` or ``"rpy": [roll, pitch, yaw]``, or ``{"pose": 4x4 nested
    lists}``; and an optional ``"id"`` (default: the index)."""
    try:
        items = json.loads(data.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{path} is not valid UTF-8 text (byte {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path} is not valid JSON: {exc}") from None
    except RecursionError:
        raise InvalidInputError(f"{path} is not a goals file: it is nested too deeply") from None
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
        raw_id = item.get("id", i)
        if isinstance(raw_id, bool) or not isinstance(raw_id, (str, int)):
            raise InvalidInputError(f"{where} an id is a string or a whole number, got {checks.short_repr(raw_id)}")
        goal_id = str(raw_id)
        _check_goal_id(goal_id, where)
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

    def cells(self, columns: Sequence[str], joint_names: Sequence[str] = ()) -> list[Any]:
        """The row's values in ``columns`` order (:func:`solution_columns`; None for an empty cell)."""
        values = {"id": self.goal.id, **dict(zip("xyz", self.goal.position)),
                  **dict(zip(_QUATERNION_COLUMNS, self.goal.orientation or ())), **self.row,
                  **{name: self.row[f"q{i}"] for i, name in enumerate(joint_columns(joint_names))}}
        return [values.get(c) for c in columns]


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
    with warnings.catch_warnings():  # the run warned once already (_warn_ignored), not once per goal
        warnings.simplefilter("ignore", OptionIgnoredWarning)
        row = plan(p.robot, task.goal.goal, p.scene, start=p.start, seed=task.seed, settings=p.settings).row()
    row["clearance"] = round_clearance(row["clearance"], p.robot.reach)
    return Solution(task.goal, row)


#: The format tag of a batch's record of what its rows answer (``<out>.meta.json``).
RECORD_FORMAT = "armswarm-batch/1"


def record_path(out: str | os.PathLike) -> Path:
    """Where a batch keeps the record of the problem ``out``'s rows answer: ``<out>.meta.json``."""
    out = Path(out)
    return out.with_name(out.name + ".meta.json")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def run_record(robot: Robot, scene: Scene, settings: PlanSettings, seed: int,
               start: np.ndarray | None = None) -> dict[str, Any]:
    """What every row of a batch depends on besides its goal, as plain JSON values (as read back).

    The robot (name, tip, joints, a digest of its URDF and of its self-collision pairs), the scene (name
    and a digest of its obstacles), the batch seed, the start configuration (only when one was given)
    and every plan setting.
    """
    obstacles = json.dumps([ob.to_dict() for ob in scene.obstacles], sort_keys=True, default=str)
    record = {
        "format": RECORD_FORMAT,
        "robot": {"name": robot.name, "tip": robot.tip, "nq": robot.nq, "urdf_sha256": _sha256(robot.urdf_text),
                  "self_pairs_sha256": _sha256(json.dumps(robot.self_collision_pairs))},
        "scene": {"name": scene.name, "obstacles": len(scene.obstacles), "obstacles_sha256": _sha256(obstacles)},
        "seed": seed,
        "settings": settings.to_dict(),
    }
    if start is not None:  # only when given: the records of batches run before --start existed still match
        record["start"] = [float(v) for v in start]
    return json.loads(json.dumps(record, default=str))


def _describe(part: str, value: Any) -> str:
    if not isinstance(value, dict):
        return repr(value)
    if part == "robot":
        return f"{value.get('name')!r} (tip {value.get('tip')!r}, {value.get('nq')} joints)"
    return f"{value.get('name')!r} ({value.get('obstacles')} obstacles)"


def record_differences(stored: Any, now: dict[str, Any]) -> list[str]:
    """What differs between a stored run record and this run's, one phrase each ("seed: 0 in the file, 3 now")."""
    if not isinstance(stored, dict) or stored.get("format") != RECORD_FORMAT:
        return ["the record's format"]
    out = []
    for part in ("robot", "scene"):
        old, new = stored.get(part), now[part]
        if old != new:
            was, isnow = _describe(part, old), _describe(part, new)
            detail = f"{was} in the file, {isnow} now" if was != isnow else f"{isnow}, but its content changed"
            out.append(f"{part}: {detail}")
    if stored.get("seed") != now["seed"]:
        out.append(f"seed: {stored.get('seed')!r} in the file, {now['seed']!r} now")
    if stored.get("start") != now.get("start"):
        out.append(f"start: {stored.get('start', 'the default')!r} in the file, {now.get('start', 'the default')!r} "
                   "now")
    old_settings = stored.get("settings") if isinstance(stored.get("settings"), dict) else {}
    for name, value in now["settings"].items():
        old = old_settings.get(name, "(not set)")
        if old != value:
            out.append(f"{name}: {old!r} in the file, {value!r} now")
    return out


class _Output:
    """The solutions CSV of one batch run, locked for the run (``fcntl.flock``, exclusive).

    Opening never truncates or creates more than an empty file; :meth:`check` reads what is there
    and refuses (touching nothing) a file this batch did not write or whose rows answer another
    problem; only then :meth:`prepare` repairs a cut last line, or starts the file.
    """

    newline = b"\n"

    def __init__(self, out: Path):
        self.path = out
        if out.is_dir():
            raise InvalidInputError(f"the output {out} is a directory; give a file name such as "
                                    f"{out / 'solutions.csv'}")
        self.created = not out.exists()
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            self.fd = os.open(out, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise InvalidInputError(f"cannot write the output {out}: {exc.strerror or exc}") from None
        if fcntl is not None:
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(self.fd)
                raise InvalidInputError(f"{out} is being written by another armswarm batch right now (it holds "
                                        "the file's lock); wait until it has finished, or use another output "
                                        "file") from None

    def close(self, *, failed: bool = False) -> None:
        if failed and self.created and os.fstat(self.fd).st_size == 0:
            self.path.unlink(missing_ok=True)  # refused before anything was written: leave no trace
        os.close(self.fd)

    def read(self) -> bytes:
        size = os.fstat(self.fd).st_size
        return os.pread(self.fd, size, 0) if size else b""

    def write(self, data: bytes) -> None:
        """Append ``data``; OutputError (saying that resume finishes the run) when the disk refuses it."""
        try:
            _write_all(self.fd, data)
        except OSError as exc:
            raise OutputError(f"cannot write to {self.path} ({exc.strerror or exc}); every row written before is "
                              "kept: make room, then run the same batch again with resume (--resume) to finish "
                              "it") from None


def _stream_name(out: Path, kind: str) -> str:
    if str(out) == checks.STDOUT:
        return "the standard output (-)"
    return f"{out} ({'the standard output' if kind == 'stdout' else 'a device or pipe, not a file'})"


class _StreamOutput:
    """The solutions CSV on the standard output (``-``, ``/dev/stdout``) or another stream (``/dev/null``,
    a named pipe): the header and the rows in order, nothing read back, nothing written beside it (no
    run record, no lock), never resumed (:func:`armswarm.checks.stream_kind`)."""

    newline = b"\n"

    def __init__(self, out: Path, kind: str):
        self.path = out
        self.kind = kind
        self.fd: int | None = None
        if kind != "stdout":
            try:
                self.fd = os.open(out, os.O_WRONLY | os.O_NOCTTY)
            except OSError as exc:
                raise InvalidInputError(f"cannot write the output {out}: {exc.strerror or exc}") from None

    def close(self, *, failed: bool = False) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def write(self, data: bytes) -> None:
        """Append ``data``; OutputError when the stream refuses it (BrokenPipeError when its reader left)."""
        try:
            if self.fd is None:
                checks.write_stdout(data)
            else:
                _write_all(self.fd, data)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OutputError(f"cannot write to {_stream_name(self.path, self.kind)}: {exc.strerror or exc}") from None


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until all of ``data`` is written (the one place a batch writes its rows)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _csv_line(cells: Sequence[Any], newline: bytes = b"\n") -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator=newline.decode()).writerow(["" if v is None else v for v in cells])
    return buf.getvalue().encode("utf-8", "surrogatepass")


def _newline(data: bytes, columns: Sequence[str]) -> bytes:
    """The line ending of a solutions CSV: ``\\r\\n`` when its header ends so (a Windows tool saved it;
    resume appends alike), else ``\\n``."""
    return b"\r\n" if data.startswith(",".join(columns).encode() + b"\r") else b"\n"


def _printable(text: str) -> str:
    """``text`` with its control characters escaped (``\\r``, ``\\x00``), for a one-line message."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _not_ours(path: Path, why: str) -> InvalidInputError:
    return InvalidInputError(f"{path} {why}; it was left as it is: use another output file, or overwrite it "
                             "(overwrite=True, --overwrite) if it may be replaced")


def completed_goals(path: str | os.PathLike, columns: Sequence[str],
                    goals: Sequence[BatchGoal] | None = None) -> dict[str, bool]:
    """Goal id -> success for every complete row of a solutions CSV (read only; nothing is changed).

    A final line without its newline (cut off mid-write) is not a row. A header-only, empty or cut-header
    file gives ``{}``. With ``goals``, each row whose id is one of theirs must be for the same position.

    Raises:
        InvalidInputError: the file is not a solutions CSV with ``columns`` (another robot or another tool
            wrote it), a complete line does not have one value per column, or a row's position is not
            its goal's.
    """
    return _completed(Path(path), Path(path).read_bytes(), columns, goals)[0]


def _completed(path: Path, data: bytes, columns: Sequence[str],
               goals: Sequence[BatchGoal] | None) -> tuple[dict[str, bool], int]:
    """:func:`completed_goals` of ``data`` (the file's bytes), and the length of its complete lines."""
    header = ",".join(columns).encode() + _newline(data, columns)  # CRLF too: a file saved by a Windows tool
    keep = data.rfind(b"\n") + 1  # end of the last complete line
    if keep == 0:  # nothing complete: empty, or a header cut mid-write
        if not header.startswith(data):
            raise _not_ours(path, "is not a solutions CSV of armswarm batch (its first line is not the header "
                                  f"{header.decode().strip()})")
        return {}, 0
    if not data.startswith(header):
        first = _printable(data[:data.find(b"\n")].decode("utf-8", "replace").removesuffix("\r"))
        raise _not_ours(path, f"does not have the columns this batch writes (its header is {first[:200]}; "
                              f"expected {','.join(columns)}): was it written for another robot, or by another tool?")
    nul = data.find(b"\0", 0, keep)
    if nul >= 0:  # never written by a batch (ids cannot hold one): zeros a crash left, or an edit
        line = data.count(b"\n", 0, nul) + 1
        raise InvalidInputError(f"{path} line {line} holds a NUL byte: the file is damaged "
                                "(a crash can leave zeros in it); repair or remove that line to resume")
    try:
        text = data[:keep].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _not_ours(path, f"is not valid UTF-8 (byte {exc.start})") from None
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise _not_ours(path, f"cannot be read as CSV ({exc})") from None
    asked = {g.id: g for g in goals} if goals is not None else {}
    orientation_at = list(columns).index("qw") if "qw" in columns else None
    success = list(columns).index("success")
    done: dict[str, bool] = {}
    moved: list[str] = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise InvalidInputError(f"{path} line {line} has {len(row)} values for {len(columns)} columns; "
                                    "repair or remove that line to resume")
        goal_id = row[0]
        if goal_id in asked:
            goal = asked[goal_id]
            cells = row[1:4] + (row[orientation_at:orientation_at + 4] if orientation_at is not None else [])
            want = [*goal.position, *(goal.orientation or ([None] * 4 if orientation_at is not None else []))]
            try:
                at = [float(v) if v != "" else None for v in cells]
            except ValueError:
                at = None
            if at != want:
                moved.append(f"id {goal_id!r} on line {line}: ({', '.join(cells)}) in the file, "
                             f"({', '.join('' if v is None else repr(v) for v in want)}) asked for")
        done.setdefault(goal_id, row[success] == "True")
    if moved:
        more = f" and {len(moved) - 1} more" if len(moved) > 1 else ""
        raise _not_ours(path, f"holds rows for other goals under the same ids ({moved[0]}{more}): the goals changed "
                              "since it was written (a goals file without an id column numbers its rows, so adding a "
                              "goal shifts every id after it; give it an id column)")
    return done, keep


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


def batch_settings(settings: PlanSettings | None = None, **options: Any) -> PlanSettings:
    """The settings of a batch: ``settings`` and ``options`` as for :func:`armswarm.plan` (the same
    time budget, 1 s per goal by default: ``time_budget_s=None`` for rows that never depend on the
    machine's speed), but by default no path."""
    base = PlanSettings(path=False) if settings is None else settings
    return PlanSettings.from_options(base, **options)


def _warn_ignored(settings: PlanSettings, goals: Sequence[BatchGoal]) -> None:
    """Warn once for the whole run (its tasks do not) about the options without effect
    (:meth:`PlanSettings.ignored_options`; ``rot_tol`` when no goal is a pose)."""
    extra = []
    if settings.rot_tol is not None and all(g.orientation is None for g in goals):
        extra.append(("rot_tol", f"rot_tol={settings.rot_tol:g} has no effect: every goal is a position; it applies "
                                 "to pose goals (qw, qx, qy, qz or roll, pitch, yaw columns)"))
    settings.warn_ignored(stacklevel=3, extra=extra)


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
    """Solve every goal with ``plan()`` and stream one row per goal to ``out`` (module docstring).

    Args:
        robot, scene: the arm and its obstacles.
        goals: from :func:`read_goals`, or ``BatchGoal(id, (x, y, z))`` built by hand; unique ids.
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
            this batch's: other columns, another problem, rows for other goals (module docstring).
        OutputError: the disk refused a row; the rows written so far stay, ready for ``resume``.
            KeyboardInterrupt propagates after the file is closed, likewise.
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
    for g in goals:
        _check_goal_id(g.id, f"goal {g.id!r}:")
    q_start = None if start is None else parse_start(robot, start)
    _warn_ignored(settings, goals)
    problem = Shared(BatchProblem(robot, as_scene(scene), settings, q_start))

    out = Path(out)
    columns = solution_columns(robot.joint_names, pose=any(g.orientation is not None for g in goals))
    record = run_record(robot, problem.value.scene, settings, seed, q_start)
    kind = checks.stream_kind(out)
    if kind is not None and resume:
        raise InvalidInputError(f"resume (--resume) reads the output back, and {_stream_name(out, kind)} cannot be "
                                "read back; resume a batch that writes to a file")
    output = _Output(out) if kind is None else _StreamOutput(out, kind)  # a file is locked until the run ends
    ok = False
    try:
        done, tasks = _start_output(output, columns, record, goals, seed, problem, resume=resume,
                                    overwrite=overwrite)
        ok = True
    finally:
        if not ok:
            output.close(failed=True)
    solved = sum(done.values())
    failed = len(done) - solved
    own = executor is None
    ex = Executor(workers=1) if own else executor
    start = time.perf_counter()
    try:
        written: set[str] = set()
        for task, solution in ex.map_unordered(solve_goal, tasks, desc="batch", unit="goal"):
            if task.goal.id in written:  # each task is yielded once; never write a row twice
                continue
            output.write(_csv_line(solution.cells(columns, robot.joint_names), output.newline))
            written.add(task.goal.id)
            solved += solution.success
            failed += not solution.success
    finally:
        output.close()
        if own:
            ex.close()
    return BatchResult(out, len(goals), len(done), len(tasks), solved, failed, ex.describe(),
                       time.perf_counter() - start, tuple(robot.joint_names), robot.tip)


def _start_output(output: _Output | _StreamOutput, columns: list[str], record: dict[str, Any], goals: list[BatchGoal],
                  seed: int, problem: Shared[BatchProblem], *, resume: bool, overwrite: bool
                  ) -> tuple[dict[str, bool], list]:
    """Check the locked output, then make it ready to append to; the goals already done and the tasks left."""
    if isinstance(output, _StreamOutput):  # rows in order; nothing read back, no record beside a stream
        output.write(_csv_line(columns))
        return {}, [BatchTask(problem, g, task_seed(seed, g.id)) for g in goals]
    out, meta = output.path, record_path(output.path)
    data = output.read()
    if data and not (resume or overwrite):
        raise OutputExistsError(out, f"{out} already exists; resume it (resume=True) or replace it (overwrite=True)")
    done: dict[str, bool] = {}
    keep = 0
    if data and resume:
        done, keep = _completed(out, data, columns, goals)
        if keep:  # rows to keep: they must answer this problem
            try:
                stored = json.loads(meta.read_text(encoding="utf-8"))
            except FileNotFoundError:
                raise _not_ours(out, f"has no record {meta.name} of the problem its rows answer (an older armswarm "
                                     "wrote it, or the record was removed), so resuming cannot check them") from None
            except (OSError, ValueError) as exc:
                raise _not_ours(out, f"has an unreadable record {meta.name} ({exc})") from None
            differences = record_differences(stored, record)
            if differences:
                raise _not_ours(out, "was solved for another problem (" + "; ".join(differences) + "); resume with "
                                     "the same robot, scene, seed and settings")
    elif not overwrite and meta.exists():
        try:
            ours = json.loads(meta.read_text(encoding="utf-8")).get("format") == RECORD_FORMAT
        except (OSError, ValueError, AttributeError):
            ours = False
        if not ours:
            raise _not_ours(meta, "is in the way of this batch's record and was not written by armswarm batch")
    wanted = {g.id for g in goals}
    done = {k: v for k, v in done.items() if k in wanted}
    if keep:
        output.newline = _newline(data, columns)  # rows appended keep the file's line ending
        os.ftruncate(output.fd, keep)  # drop a line cut mid-write, so appending starts on a clean line
    else:
        os.ftruncate(output.fd, 0)
        _write_record(meta, record)
        output.write(_csv_line(columns))
    os.lseek(output.fd, 0, os.SEEK_END)
    tasks = [BatchTask(problem, g, task_seed(seed, g.id)) for g in goals if g.id not in done]
    return done, tasks


def _write_record(meta: Path, record: dict[str, Any]) -> None:
    """Write the run record (atomically: a reader sees the old one or the new one)."""
    part = meta.with_name(meta.name + ".part")
    try:
        part.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        os.replace(part, meta)
    except OSError as exc:
        part.unlink(missing_ok=True)
        raise OutputError(f"cannot write the batch record {meta} ({exc.strerror or exc})") from None


def check_distinct_paths(out: str | os.PathLike, goals_path: str | os.PathLike) -> None:
    """Refuse an output that is the goals file itself (the same path, or the same file by another name)."""
    if checks.stream_kind(out) is not None:  # the standard output, a device or a pipe: it destroys no file
        return
    out, goals_path = Path(out), Path(goals_path)
    same = out.resolve() == goals_path.resolve()
    if not same and out.exists() and goals_path.exists():
        same = os.path.samefile(out, goals_path)
    if same:
        raise InvalidInputError(f"the output {out} is the goals file {goals_path}: writing solutions would destroy "
                                "the goals; give another output file")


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
            so its answer is the row :func:`run_batch` writes for a goals CSV without an ``id`` column.
        seed: the run's seed (>= 0); the same seed gives the same arrays on every executor.
        executor: where to run (:class:`~armswarm.executor.Executor`; default: this process).
        settings, **options: as for :func:`run_batch` (no path by default; ``plan()``'s time budget).
        start: the start configuration of every goal, as for :func:`armswarm.plan`.

    ``rotation_error`` is NaN for position goals, as :attr:`Plan.rotation_error <armswarm.Plan.rotation_error>`.
    """
    robot = as_robot(robot)
    seed = checks.count(seed, "seed", 0)
    settings = batch_settings(settings, **options)
    batch_goals = _as_batch_goals(goals)
    q_start = None if start is None else parse_start(robot, start)
    _warn_ignored(settings, batch_goals)
    problem = Shared(BatchProblem(robot, as_scene(scene), settings, q_start))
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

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
no obstacle), rounded to a millionth of the reach (:func:`round_clearance`: the same on every backend);
``time_s`` the plan's wall time [s]; ``seed`` the plan's seed. With ``path=True`` (``--path``)
``success`` also requires a certified collision-free path from the start configuration, and
``path_waypoints`` / ``duration_s`` describe it; the default is no path (``path=False``: goal
configurations only, several times faster), and those columns are empty.
Floats are written with Python's ``repr``, so they read back exactly.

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
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no output lock
    fcntl = None

from . import checks
from .errors import InvalidInputError, OutputError
from .executor import Executor, Shared, task_seed
from .planner import plan
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PlanSettings

__all__ = ["BatchGoal", "BatchResult", "GoalsFileNotFoundError", "RECORD_FORMAT", "Solution", "check_distinct_paths",
           "completed_goals", "read_goals", "record_differences", "record_path", "run_batch", "run_record",
           "solution_columns"]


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
    try:
        text = path.read_bytes().decode("utf-8-sig")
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


#: The clearance column is rounded to about this fraction of the robot's reach. Robot.clearance of one
#: configuration differs by ~1e-9 of its value between processes (we measured it depending on which
#: collision worlds the process built before, with the same geometry, placements and requests), so
#: unrounded rows would differ between backends; at a millionth of the reach (1e-5 units for the paper's
#: arm, 1 um for a Panda) two processes round to different values about once in 10^5 rows.
CLEARANCE_RESOLUTION_PER_REACH = 1e-6


def round_clearance(value: float, reach: float) -> float:
    """``value`` rounded to the decimal place of ``CLEARANCE_RESOLUTION_PER_REACH * reach`` (inf stays inf)."""
    if not (math.isfinite(value) and reach > 0):
        return value
    decimals = math.ceil(-math.log10(CLEARANCE_RESOLUTION_PER_REACH * reach))
    return round(value, decimals) + 0.0  # + 0.0: no "-0.0"


def solve_goal(task: BatchTask) -> Solution:
    """Solve one goal (module-level, so worker processes can import it)."""
    p = task.problem.value
    row = plan(p.robot, task.goal.position, p.scene, seed=task.seed, settings=p.settings).row()
    q = [row[f"q{i}"] for i in range(p.robot.nq)]
    row["clearance"] = round_clearance(row["clearance"], p.robot.reach)
    return Solution(task.goal.id, task.goal.position, (*(row[k] for k in _BEFORE_Q), *q, *(row[k] for k in _AFTER_Q)))


#: The format tag of a batch's record of what its rows answer (``<out>.meta.json``).
RECORD_FORMAT = "armswarm-batch/1"


def record_path(out: str | os.PathLike) -> Path:
    """Where a batch keeps the record of the problem ``out``'s rows answer: ``<out>.meta.json``."""
    out = Path(out)
    return out.with_name(out.name + ".meta.json")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def run_record(robot: Robot, scene: Scene, settings: PlanSettings, seed: int) -> dict[str, Any]:
    """What every row of a batch depends on besides its goal, as plain JSON values (as read back).

    The robot (name, tip, joints, a digest of its URDF and of its self-collision pairs), the scene (name
    and a digest of its obstacles), the batch seed and every plan setting.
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


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until all of ``data`` is written (the one place a batch writes its rows)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _csv_line(cells: Sequence[Any]) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(["" if v is None else v for v in cells])
    return buf.getvalue().encode("utf-8", "surrogatepass")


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
    header = ",".join(columns).encode() + b"\n"
    keep = data.rfind(b"\n") + 1  # end of the last complete line
    if keep == 0:  # nothing complete: empty, or a header cut mid-write
        if not header.startswith(data):
            raise _not_ours(path, "is not a solutions CSV of armswarm batch (its first line is not the header "
                                  f"{header.decode().strip()})")
        return {}, 0
    if not data.startswith(header):
        first = data[:data.find(b"\n")].decode("utf-8", "replace")
        raise _not_ours(path, f"does not have the columns this batch writes (its header is {first[:200]}; "
                              f"expected {','.join(columns)}): was it written for another robot, or by another tool?")
    try:
        text = data[:keep].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _not_ours(path, f"is not valid UTF-8 (byte {exc.start})") from None
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise _not_ours(path, f"cannot be read as CSV ({exc})") from None
    position = {g.id: g.position for g in goals} if goals is not None else {}
    success = list(columns).index("success")
    done: dict[str, bool] = {}
    moved: list[str] = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise InvalidInputError(f"{path} line {line} has {len(row)} values for {len(columns)} columns; "
                                    "repair or remove that line to resume")
        goal_id = row[0]
        if goal_id in position:
            try:
                at = tuple(float(v) for v in row[1:4])
            except ValueError:
                at = None
            if at != position[goal_id]:
                moved.append(f"id {goal_id!r} on line {line}: ({', '.join(row[1:4])}) in the file, "
                             f"({', '.join(map(repr, position[goal_id]))}) asked for")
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
        InvalidInputError: bad arguments, an existing ``out`` (see ``overwrite``), an ``out`` that
            cannot be written or that another batch is writing, or (``resume``) an ``out`` that is not
            this batch's: other columns, another problem, rows for other goals (module docstring).
        OutputError: the disk refused a row; the rows written so far stay, ready for ``resume``.
            KeyboardInterrupt propagates after the file is closed, likewise.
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
    record = run_record(robot, problem.value.scene, settings, seed)
    output = _Output(out)  # locked from here until the run ends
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
            output.write(_csv_line(solution.cells()))
            written.add(task.goal.id)
            solved += solution.success
            failed += not solution.success
    finally:
        output.close()
        if own:
            ex.close()
    return BatchResult(out, len(goals), len(done), len(tasks), solved, failed, ex.describe(),
                       time.perf_counter() - start)


def _start_output(output: _Output, columns: list[str], record: dict[str, Any], goals: list[BatchGoal], seed: int,
                  problem: Shared[BatchProblem], *, resume: bool, overwrite: bool) -> tuple[dict[str, bool], list]:
    """Check the locked output, then make it ready to append to; the goals already done and the tasks left."""
    out, meta = output.path, record_path(output.path)
    data = output.read()
    if data and not (resume or overwrite):
        raise InvalidInputError(f"{out} already exists; resume it (resume=True, --resume) or replace it "
                                "(overwrite=True, --overwrite)")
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
    out, goals_path = Path(out), Path(goals_path)
    same = out.resolve() == goals_path.resolve()
    if not same and out.exists() and goals_path.exists():
        same = os.path.samefile(out, goals_path)
    if same:
        raise InvalidInputError(f"the output {out} is the goals file {goals_path}: writing solutions would destroy "
                                "the goals; give another output file")

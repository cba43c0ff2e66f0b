"""Goals in: a goals CSV or JSON file read into :class:`~armswarm.many.BatchGoal` rows (:func:`read_goals`).

The formats are described in :mod:`armswarm.batch`.
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from pathlib import Path

from .. import checks
from ..errors import InvalidInputError
from ..goal import Goal, matrix_quaternion, pose_matrix, quaternion_matrix, rpy_matrix
from ..many import BatchGoal, check_goal_id
from .columns import QUATERNION_COLUMNS

__all__ = ["GoalsFileNotFoundError", "read_goals"]


class GoalsFileNotFoundError(InvalidInputError, FileNotFoundError):
    """The goals CSV does not exist."""


_RPY_COLUMNS = ("roll", "pitch", "yaw")


def _orientation_columns(header: list[str], path: Path) -> tuple[str, ...]:
    """The orientation columns of a goals header: the quaternion's, roll-pitch-yaw's, or none."""
    found = []
    for names in (QUATERNION_COLUMNS, _RPY_COLUMNS):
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
        rotation = quaternion_matrix(*values) if names == QUATERNION_COLUMNS else rpy_matrix(*values)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where} {exc}") from None
    return matrix_quaternion(rotation)


def read_goals(path: str | os.PathLike) -> list[BatchGoal]:
    """The goals of a goals CSV (see :mod:`armswarm.batch`), in file order. ``"-"`` reads the standard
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
        check_goal_id(goal_id, f"{path} line {line}:")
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
        check_goal_id(goal_id, where)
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


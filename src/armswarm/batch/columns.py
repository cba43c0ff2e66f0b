"""The solutions CSV's columns and lines: its header for a robot (:func:`solution_columns`), a row's bytes."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

from ..result import row_columns

__all__ = ["QUATERNION_COLUMNS", "csv_line", "joint_columns", "line_ending", "solution_columns"]

#: A pose goal's orientation: a unit quaternion, scalar first (goals CSV and solutions CSV alike).
QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
# The columns picked from Plan.row() around the goal configuration q0..q{nq-1}.
_BEFORE_Q = row_columns("success", "status", "error", "clearance", "swarm_error", "iterations", "evaluations",
                        "time_s", "seed")
_AFTER_Q = row_columns("path_waypoints", "duration_s", "message")


def joint_columns(joints: int | Sequence[str]) -> list[str]:
    """The joint-named columns of the solutions CSV: the joint names themselves, or ``q_<name>`` for
    every joint when some name would clash with another column (a joint called ``x``); none for an int."""
    if isinstance(joints, int):
        return []
    names = [str(n) for n in joints]
    own = {"id", "x", "y", "z", *QUATERNION_COLUMNS, *_BEFORE_Q, "rotation_error", *_AFTER_Q,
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
    return ["id", "x", "y", "z", *(QUATERNION_COLUMNS if pose else ()), *before, *(f"q{i}" for i in range(nq)),
            *names, *_AFTER_Q]


def solution_cells(solution: Any, columns: Sequence[str], joint_names: Sequence[str] = ()) -> list[Any]:
    """A :class:`~armswarm.many.Solution`'s values in ``columns`` order (:func:`solution_columns`; None for an
    empty cell)."""
    goal, row = solution.goal, solution.row
    values = {"id": goal.id, **dict(zip("xyz", goal.position)), **dict(zip(QUATERNION_COLUMNS, goal.orientation or ())),
              **row, **{name: row[f"q{i}"] for i, name in enumerate(joint_columns(joint_names))}}
    return [values.get(c) for c in columns]


def csv_line(cells: Sequence[Any], newline: bytes = b"\n") -> bytes:
    """One CSV line of ``cells`` (None: an empty cell), ending in ``newline``, as UTF-8 bytes."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator=newline.decode()).writerow(["" if v is None else v for v in cells])
    return buf.getvalue().encode("utf-8", "surrogatepass")


def line_ending(data: bytes, columns: Sequence[str]) -> bytes:
    """The line ending of a solutions CSV: ``\\r\\n`` when its header ends so (a Windows tool saved it;
    resume appends alike), else ``\\n``."""
    return b"\r\n" if data.startswith(",".join(columns).encode() + b"\r") else b"\n"


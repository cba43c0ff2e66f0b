"""Resume: what a solutions CSV already holds (:func:`completed_goals`), checked against this run before
anything is touched, and the output made ready to append the missing goals to (:func:`start_output`)."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import InvalidInputError, OutputExistsError
from ..many import BatchGoal
from .columns import csv_line, line_ending
from .output import FileOutput, StreamOutput
from .record import RECORD_FORMAT, record_differences, record_path, write_record

__all__ = ["completed_goals", "start_output"]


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
    header = ",".join(columns).encode() + line_ending(data, columns)  # CRLF too: a file saved by a Windows tool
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


def start_output(output: FileOutput | StreamOutput, columns: list[str], record: dict[str, Any],
                 goals: list[BatchGoal], *, resume: bool, overwrite: bool) -> dict[str, bool]:
    """Check the locked output, then make it ready to append to; the goals already done (id -> success).

    A stream gets the header (nothing read back, no record beside it). A file: refused if it holds rows
    and neither ``resume`` nor ``overwrite`` is given, or (``resume``) if its rows are not this run's
    (:func:`completed_goals`, the run record); else it is started afresh (header and record), or cut
    after its last complete row.
    """
    if isinstance(output, StreamOutput):  # rows in order; nothing read back, no record beside a stream
        output.write(csv_line(columns))
        return {}
    out, meta = output.path, record_path(output.path)
    data = output.read()
    if data and not (resume or overwrite):
        raise OutputExistsError(out, f"{out} already exists; resume it (resume=True) or replace it (overwrite=True)")
    done: dict[str, bool] = {}
    keep = 0
    if data and resume:
        done, keep = _completed(out, data, columns, goals)
        if keep:  # rows to keep: they must answer this problem
            _check_record(out, meta, record)
    elif not overwrite and meta.exists():
        _check_record_is_ours(meta)
    wanted = {g.id for g in goals}
    done = {k: v for k, v in done.items() if k in wanted}
    if keep:
        output.newline = line_ending(data, columns)  # rows appended keep the file's line ending
        os.ftruncate(output.fd, keep)  # drop a line cut mid-write, so appending starts on a clean line
    else:
        os.ftruncate(output.fd, 0)
        write_record(meta, record)
        output.write(csv_line(columns))
    os.lseek(output.fd, 0, os.SEEK_END)
    return done


def _check_record(out: Path, meta: Path, record: dict[str, Any]) -> None:
    """Refuse to resume ``out`` unless its record ``meta`` is this run's ``record``."""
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


def _check_record_is_ours(meta: Path) -> None:
    """Refuse to replace a file at the record's place that no batch wrote."""
    try:
        ours = json.loads(meta.read_text(encoding="utf-8")).get("format") == RECORD_FORMAT
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        raise _not_ours(meta, "is in the way of this batch's record and was not written by armswarm batch")

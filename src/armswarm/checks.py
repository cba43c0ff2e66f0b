"""The shared input checks: each raises :class:`~armswarm.InvalidInputError` (or
:class:`~armswarm.UnknownChoiceError`) with a message that names the value and what is allowed.

Every public entry point (``plan``, settings, sweep, batch, the CLI) checks its options with these,
so one kind of mistake gets one wording everywhere.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterable
from numbers import Integral, Real
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidInputError, UnknownChoiceError

#: Scene files (TOML, JSON, MoveIt's) larger than this are refused (a 10 MB file already holds ~130,000 boxes).
MAX_SCENE_FILE_BYTES = 50_000_000


def _is_bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_))


def is_real(value: Any) -> bool:
    """True for an int or float (numpy's included), never for a bool."""
    return not _is_bool(value) and isinstance(value, (Real, np.floating, np.integer))


def count(value: Any, what: str, minimum: int = 1, *, none_ok: bool = False, maximum: int | None = None,
          why: str = "") -> int | None:
    """``value`` as an int when it is a whole number >= ``minimum`` (and <= ``maximum``; ``why`` says why
    there is one), not a bool; None passes with ``none_ok``."""
    if value is None and none_ok:
        return None
    if _is_bool(value) or not isinstance(value, (Integral, np.integer)) or value < minimum:
        extra = " or None" if none_ok else ""
        raise InvalidInputError(f"{what} must be an integer >= {minimum}{extra}, got {value!r}")
    if maximum is not None and value > maximum:
        raise InvalidInputError(f"{what} must be at most {maximum:,}{why}, got {value:,}")
    return int(value)


def short_repr(value: Any, limit: int = 200) -> str:
    """``repr(value)``, cut to about ``limit`` characters for a message (a 128 KB field stays readable)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 40]}... ({len(text):,} characters)"


def _holds_bool(value: list | tuple) -> bool:
    return any(_is_bool(v) or (isinstance(v, (list, tuple)) and _holds_bool(v)) for v in value)


def real_array(value: Any, what: str, expected: str, *, finite: bool = True,
               error: type[InvalidInputError] = InvalidInputError) -> np.ndarray:
    """``value`` (numbers, or nested lists of them) as a float array; else ``error`` saying that ``what``
    must be ``expected``. Strings, None, dicts, bools, ragged lists and numbers beyond float range are
    refused, never converted (``np.asarray`` would turn None into NaN and "1" into 1.0)."""
    def refuse() -> InvalidInputError:
        return error(f"{what} must be {expected}, got {short_repr(value)}")

    if isinstance(value, (list, tuple)) and _holds_bool(value):  # numpy would read True as 1.0
        raise refuse()
    try:
        raw = np.asarray(value)
    except (ValueError, TypeError):  # ragged
        raise refuse() from None
    if raw.dtype.kind == "O":
        if not all(is_real(v) for v in raw.flat):
            raise refuse()
    elif raw.dtype.kind not in "iuf":
        raise refuse()
    try:
        arr = raw.astype(float)
    except (OverflowError, ValueError, TypeError):
        raise refuse() from None
    if finite and not np.all(np.isfinite(arr)):
        raise refuse()
    return arr


def positive(value: Any, what: str, unit: str = "number", *, none_ok: bool = False) -> float | None:
    """``value`` as a float when it is a finite real number > 0 (not a bool); None passes with ``none_ok``."""
    if value is None and none_ok:
        return None
    if not is_real(value) or not (math.isfinite(value) and value > 0):
        raise InvalidInputError(f"{what} must be a finite {unit} > 0, got {value!r}")
    return float(value)


def non_negative(value: Any, what: str, unit: str = "number") -> float:
    """``value`` as a float when it is a finite real number >= 0 (not a bool)."""
    if not is_real(value) or not (math.isfinite(value) and value >= 0):
        raise InvalidInputError(f"{what} must be a finite {unit} >= 0, got {value!r}")
    return float(value)


def flag(value: Any, what: str) -> bool:
    """``value`` when it is a bool (numpy's included)."""
    if not _is_bool(value):
        raise InvalidInputError(f"{what} must be True or False, got {value!r}")
    return bool(value)


def choice(value: Any, what: str, choices: Iterable[str]) -> str:
    """``value`` when it is one of ``choices``, else :class:`UnknownChoiceError` listing them."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise UnknownChoiceError(what, value, choices)
    return value


def number_text(text: str, what: str) -> float:
    """``text`` (from a CSV cell or the command line) as a finite float; else an InvalidInputError that
    starts with ``what`` (e.g. "c1:")."""
    try:
        value = float(text)
    except ValueError:
        raise InvalidInputError(f"{what} {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise InvalidInputError(f"{what} {text.strip()!r} is not finite")
    return value


def writable_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path once it is known that a file can be written there, before any work is done:
    not a directory, its folder exists (created if needed) and accepts a file (an existing file is opened
    for appending, which changes nothing; otherwise a probe file is created and removed)."""
    path = Path(path)
    if path.is_dir():
        raise InvalidInputError(f"{what} {path} is a directory; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists():
            with path.open("ab"):
                pass
        else:
            fd, probe = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".probe")
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise InvalidInputError(f"cannot write {what} {path}: {exc.strerror or exc}") from None
    return path
def is_number_text(text: str) -> bool:
    """True when ``text`` reads as a float (finite or not)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def html_path(path: Any, what: str = "the page") -> Path:
    """``path`` as the name of an HTML file: ``.html`` appended when it has no suffix, ``.html`` / ``.htm``
    kept; any other suffix (``plan.png``) is an InvalidInputError, so a page never lands in a file
    named like something else."""
    out = Path(path)
    if out.suffix == "":
        return out.with_name(out.name + ".html")
    if out.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"{what} is an HTML file: {out} ends in {out.suffix!r}; use a name ending in .html")
    return out

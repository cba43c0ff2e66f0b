"""The shared input checks: each raises :class:`~armswarm.InvalidInputError` (or
:class:`~armswarm.UnknownChoiceError`) with a message that names the value and what is allowed.

Every public entry point (``plan``, settings, sweep, batch, the CLI) checks its options with these,
so one kind of mistake gets one wording everywhere.
"""

from __future__ import annotations

import io
import math
import os
import stat
import sys
import tempfile
from collections.abc import Iterable
from numbers import Integral, Real
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidInputError, SceneError, SceneFileNotFoundError, UnknownChoiceError

#: Scene files (TOML, JSON, MoveIt's) larger than this are refused (a 10 MB file already holds ~130,000 boxes).
MAX_SCENE_FILE_BYTES = 50_000_000


def scene_file_text(path: Path, what: str = "scene file") -> str:
    """The UTF-8 text of the scene file at ``path`` (``what`` names it in errors).

    Raises:
        SceneFileNotFoundError: no file there.
        SceneError: larger than :data:`MAX_SCENE_FILE_BYTES`, or not UTF-8 text.
    """
    if not path.is_file():
        raise SceneFileNotFoundError(f"{what} not found: {path}")
    size = path.stat().st_size
    if size > MAX_SCENE_FILE_BYTES:
        raise SceneError(f"{what} {path} is {size / 1e6:.0f} MB; the limit is {MAX_SCENE_FILE_BYTES / 1e6:.0f} MB")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{what} {path} is not valid UTF-8 text (byte {exc.start})") from None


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


PLAIN_NUMBERS = (float, int)  # exact types: bool (an int subclass) is not among them


def _plain(value: Any) -> bool:
    """True for a list or tuple of plain Python numbers, or of such lists (one level deep)."""
    if type(value) not in (tuple, list):
        return False
    return all(type(v) in PLAIN_NUMBERS or (type(v) in (tuple, list) and all(type(w) in PLAIN_NUMBERS for w in v))
               for v in value)


def plain_floats(value: Any, n: int, bound: float = math.inf) -> tuple[float, ...] | None:
    """``value`` as ``n`` floats when it is a list or tuple of ``n`` plain Python numbers (int or float, not
    bool), each finite and within +-``bound``: a scene's or a message's common case, read without numpy's
    per-call cost (a few microseconds, for three numbers most of the work); else None, and the caller's
    checked path decides and words the error."""
    if type(value) not in (list, tuple) or len(value) != n:
        return None
    try:
        out = tuple([float(v) for v in value if type(v) in PLAIN_NUMBERS])
    except OverflowError:  # an int beyond float range
        return None
    if len(out) != n:
        return None
    for v in out:
        if not abs(v) <= bound:  # NaN and inf fail the comparison
            return None
    return out


def _holds_bool(value: list | tuple) -> bool:
    return any(_is_bool(v) or (isinstance(v, (list, tuple)) and _holds_bool(v)) for v in value)


def real_array(value: Any, what: str, expected: str, *, finite: bool = True,
               error: type[InvalidInputError] = InvalidInputError) -> np.ndarray:
    """``value`` (numbers, or nested lists of them) as a float array; else ``error`` saying that ``what``
    must be ``expected``. Strings, None, dicts, bools, ragged lists and numbers beyond float range are
    refused, never converted (``np.asarray`` would turn None into NaN and "1" into 1.0)."""
    def refuse() -> InvalidInputError:
        return error(f"{what} must be {expected}, got {short_repr(value)}")

    if _plain(value):  # the common case (a scene's coordinates, a rotation's rows): no bool, no string
        try:
            arr = np.array(value, dtype=float)
        except (ValueError, OverflowError):
            pass  # ragged, or beyond float range: refused below
        else:
            if finite and not np.isfinite(arr).all():
                raise refuse()
            return arr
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


#: A rotation matrix whose R R^T differs from the identity by at most this (largest entry) is
#: re-orthonormalised (to the nearest rotation); beyond it, it is refused.
ROTATION_ORTHONORMAL_TOL = 1e-4
#: A quaternion whose norm differs from 1 by at most this is normalised; beyond it, it is refused.
QUATERNION_NORM_TOL = 1e-3


def rotation_matrix(value: np.ndarray, what: str, *, error: type[InvalidInputError] = InvalidInputError) -> np.ndarray:
    """A finite (3, 3) ``value`` as a proper rotation: within :data:`ROTATION_ORTHONORMAL_TOL` of
    orthonormal (largest entry of ``R R^T - I``) with det > 0, it is re-orthonormalised to the nearest
    rotation (``U V^T`` of its SVD: rotations copied with 4 or 5 digits, a ``pin.SE3`` from a quaternion
    not quite of norm 1); beyond that, ``error`` says how far it is, the tolerance and the fix."""
    R = np.asarray(value, dtype=float)
    off = float(np.abs(R @ R.T - np.eye(3)).max())
    det = float(np.linalg.det(R))
    if off <= ROTATION_ORTHONORMAL_TOL and det > 0:
        if off <= 1e-9:  # orthonormal to rounding: kept bit for bit
            return R
        U, _, Vt = np.linalg.svd(R)
        return U @ Vt
    if off > ROTATION_ORTHONORMAL_TOL:
        why = (f"R R^T differs from the identity by {off:.2g} (tolerance {ROTATION_ORTHONORMAL_TOL:g}, within which "
               "it is re-orthonormalised)")
    else:
        why = f"det {det:.3g}: a reflection, not a rotation"
    raise error(f"{what} is not a rotation matrix: {why}; give an orthonormal matrix with det +1 (from a unit "
                f"quaternion, or the nearest rotation U V^T of its SVD U S V^T), got {short_repr(R.tolist())}")


def unit_quaternion(value: Any, what: str = "a quaternion (w, x, y, z)") -> tuple[np.ndarray, float]:
    """(the unit quaternion, its given norm) of 4 finite numbers whose norm is within
    :data:`QUATERNION_NORM_TOL` of 1 (normalised: values copied with 4 digits, such as 0.7071, have norm
    0.99999); beyond that, an :class:`InvalidInputError` stating the norm, the tolerance and the fix."""
    quat = np.asarray(value, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(quat)) if quat.shape == (4,) and np.all(np.isfinite(quat)) else math.nan
    if not abs(norm - 1.0) <= QUATERNION_NORM_TOL:
        raise InvalidInputError(f"{what} must be 4 finite numbers of norm 1 (within {QUATERNION_NORM_TOL:g}, which is "
                                f"normalised), got {quat.tolist()} (norm {norm:.6g}); divide it by its norm")
    return (quat if abs(norm - 1.0) <= 1e-12 else quat / norm), norm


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


#: The output name of the standard output, as in Unix tools (``--out -``).
STDOUT = "-"


def stream_kind(path: str | os.PathLike) -> str | None:
    """What an output path names when it is not a file to create, replace or append to.

    ``"stdout"``: ``-``, or a path to this process's standard output (``/dev/stdout``, also when the
    shell redirected it to a file, or that file's own name): write through ``sys.stdout`` and print
    nothing else there. ``"stream"``: another existing path that is neither a regular file nor a
    directory (``/dev/null``, ``/dev/full``, a named pipe, a terminal): write it in order, as it is,
    with nothing beside it (no temporary file, no run record, no lock). None: a regular file, or
    nothing there yet.
    """
    text = os.fspath(path)
    if text == STDOUT:
        return "stdout"
    try:
        found = os.stat(text)
    except (OSError, ValueError):  # nothing there yet (or nothing to look at: the writer says why)
        return None
    try:
        out = os.fstat(sys.stdout.fileno())
        if (out.st_dev, out.st_ino) == (found.st_dev, found.st_ino):
            return "stdout"
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):  # no real stdout (captured, closed)
        pass
    if stat.S_ISREG(found.st_mode) or stat.S_ISDIR(found.st_mode):
        return None
    return "stream"


def write_stdout(data: bytes) -> None:
    """Write ``data`` to the standard output now, after whatever was printed before (``sys.stdout.buffer``;
    text to a ``sys.stdout`` that has none). A closed pipe raises BrokenPipeError, as for any print."""
    sys.stdout.flush()
    buffer = getattr(sys.stdout, "buffer", None)
    if buffer is None:
        sys.stdout.write(data.decode("utf-8", "replace"))
        sys.stdout.flush()
    else:
        buffer.write(data)
        buffer.flush()


def writable_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path once it is known that a file can be written there, before any work is done:
    not a directory, its folder exists (created if needed) and accepts a file (an existing file is opened
    for appending, which changes nothing; otherwise a probe file is created and removed). The standard
    output and streams (:func:`stream_kind`: ``-``, ``/dev/null``, a pipe) pass as they are; a stream
    must be writable by this user."""
    path = Path(path)
    kind = stream_kind(path)
    if kind == "stdout":
        return path
    if kind == "stream":
        if not os.access(path, os.W_OK):
            raise InvalidInputError(f"cannot write {what} {path}: permission denied")
        return path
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
    named like something else. A folder (existing, or a name ending in ``/``) and ``-`` are refused;
    an existing stream (``/dev/null``, a named pipe: :func:`stream_kind`) is kept as it is, never
    ``/dev/null.html``."""
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else str(path)
    out = Path(text)
    if text == STDOUT:
        raise InvalidInputError(f"{what} -: a page is not written to the standard output; give a file name such as "
                                "plan.html")
    if out.is_dir() or text.endswith(("/", os.sep)):
        raise InvalidInputError(f"{what} {text} is a folder; give a file name such as {out / 'plan.html'}")
    if stream_kind(out) is not None:  # /dev/null, a named pipe: written as named, never beside it
        return out
    if out.suffix == "":
        return out.with_name(out.name + ".html")
    if out.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"{what} is an HTML file: {out} ends in {out.suffix!r}; use a name ending in .html")
    return out

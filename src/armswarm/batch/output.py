"""Where a batch writes its rows: a file, locked for the run (:class:`FileOutput`), or a stream
(:class:`StreamOutput`: the standard output, a device, a named pipe)."""

from __future__ import annotations

import os
from pathlib import Path

from .. import checks
from ..errors import InvalidInputError, OutputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no output lock
    fcntl = None

__all__ = ["FileOutput", "StreamOutput", "check_distinct_paths", "stream_name"]


class FileOutput:
    """The solutions CSV of one batch run, locked for the run (``fcntl.flock``, exclusive).

    Opening never truncates or creates more than an empty file; :func:`armswarm.batch.resume.start_output`
    reads what is there and refuses (touching nothing) a file this batch did not write or whose rows
    answer another problem; only then it repairs a cut last line, or starts the file.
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


def stream_name(out: Path, kind: str) -> str:
    """How messages name the stream ``out`` (of :func:`armswarm.checks.stream_kind` ``kind``)."""
    if str(out) == checks.STDOUT:
        return "the standard output (-)"
    return f"{out} ({'the standard output' if kind == 'stdout' else 'a device or pipe, not a file'})"


class StreamOutput:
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
            raise OutputError(f"cannot write to {stream_name(self.path, self.kind)}: {exc.strerror or exc}") from None


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until all of ``data`` is written (the one place a batch writes its rows)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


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


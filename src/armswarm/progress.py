"""Progress of long runs on stderr: a bar in a terminal, periodic plain lines when stderr is piped.

:func:`progress_bar` returns an object with ``update(n)`` and ``close()`` (also a context manager)
for ``progress``: ``True`` a tqdm bar, ``"lines"`` a :class:`ProgressLines` (one line every
``LINE_INTERVAL_S`` seconds and one at the end, for logs and CI), ``False`` nothing.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

#: Seconds between two progress lines when stderr is not a terminal.
LINE_INTERVAL_S = 10.0


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class ProgressLines:
    """Plain progress lines, ``desc: done/total units (pct), rate, elapsed, ETA``, at most one per
    ``interval_s`` seconds and one when closed (if anything was done)."""

    def __init__(self, total: int, desc: str, unit: str, *, interval_s: float | None = None,
                 file: TextIO | None = None):
        self.total, self.desc, self.unit = int(total), desc, unit
        self.interval_s = LINE_INTERVAL_S if interval_s is None else float(interval_s)
        self.file = file
        self.n = 0
        self._start = self._last = time.monotonic()
        self._closed = False

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        now = time.monotonic()
        if now - self._last >= self.interval_s and self.n < self.total:
            self._last = now
            self._print(now)

    def line(self, now: float | None = None) -> str:
        """The progress line as of ``now`` (``time.monotonic()``)."""
        now = time.monotonic() if now is None else now
        elapsed = now - self._start
        units = self.unit if self.n == 1 else f"{self.unit}s"
        text = f"{self.desc}: {self.n}/{self.total} {units}"
        if self.total:
            text += f" ({100 * self.n / self.total:.0f}%)"
        text += f", {_duration(elapsed)}"
        if self.n and elapsed > 0:
            text += f", {self.n / elapsed:.3g} {self.unit}s/s"
            if self.n < self.total:
                text += f", about {_duration((self.total - self.n) * elapsed / self.n)} left"
        return text

    def _print(self, now: float) -> None:
        print(self.line(now), file=self.file or sys.stderr, flush=True)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            if self.n:
                self._print(time.monotonic())

    def __enter__(self) -> ProgressLines:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_progress(progress: Any) -> bool | str:
    """``progress`` as True, False or ``"lines"`` (None: a bar when stderr is a terminal, else nothing)."""
    if progress is None:
        return sys.stderr.isatty()
    if isinstance(progress, str):
        if progress != "lines":
            from .errors import InvalidInputError

            raise InvalidInputError(f"progress is True, False, None or 'lines', got {progress!r}")
        return "lines"
    return bool(progress)


def progress_bar(total: int, desc: str, unit: str, progress: Any) -> Any:
    """A tqdm bar (``progress=True``), :class:`ProgressLines` (``"lines"``) or a disabled bar."""
    progress = check_progress(progress)
    if progress == "lines":
        return ProgressLines(total, desc, unit)
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, disable=not progress, file=sys.stderr, leave=False,
                dynamic_ncols=True)

"""The library's exceptions: one root, and input errors that are also ``ValueError``.

Bad input raises a subclass of :class:`ArmswarmError` that is also a :class:`ValueError`
(a missing file is also a :class:`FileNotFoundError`). The message names what was wrong and
what is allowed. An unreachable or infeasible goal is *not* an error: ``plan()`` returns a
failed :class:`~armswarm.Plan` with a ``status`` instead.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class ArmswarmError(Exception):
    """Root of every exception armswarm raises on purpose."""


class InvalidInputError(ArmswarmError, ValueError):
    """An argument breaks the documented contract (shape, range, finiteness, choice)."""


class UnknownChoiceError(InvalidInputError):
    """A name that is not one of the valid choices; ``choices`` lists those, and ``suggestion`` is the
    closest of them to a misspelt name (``methd``: ``method``), or None."""

    def __init__(self, what: str, value: object, choices: Iterable[str]):
        self.what = what
        self.value = value
        self.choices = tuple(choices)
        self.suggestion = closest(value, self.choices)
        hint = f"did you mean {self.suggestion!r}? " if self.suggestion is not None else ""
        super().__init__(f"unknown {what} {value!r}; {hint}valid choices: {', '.join(self.choices)}")


def closest(value: object, choices: Iterable[str]) -> str | None:
    """The choice nearest to a misspelt ``value`` (difflib's ratio at least 0.6), or None."""
    if not isinstance(value, str):
        return None
    match = difflib.get_close_matches(value, [c for c in choices if isinstance(c, str)], n=1, cutoff=0.6)
    return match[0] if match else None


class FrameNotFoundError(UnknownChoiceError):
    """A frame (link) name that the robot model does not have."""

    def __init__(self, name: str, frames: Iterable[str]):
        super().__init__("frame", name, frames)


class RobotModelError(InvalidInputError):
    """A robot description that cannot be used (malformed XML, no movable joint, ...)."""


class RobotFileNotFoundError(RobotModelError, FileNotFoundError):
    """A robot or scene file that does not exist."""


class OutputExistsError(InvalidInputError, FileExistsError):
    """An output file that exists already and would be lost; ``path`` is the file. The message names
    the Python keywords; the command line says its own options instead."""

    def __init__(self, path: object, message: str):
        self.path = path
        super().__init__(message)


class SceneError(InvalidInputError):
    """An obstacle or scene description that cannot be used."""


class SceneFileNotFoundError(SceneError, FileNotFoundError):
    """A scene or mesh file that does not exist."""


class OutputError(ArmswarmError):
    """An output file could not be written while the work ran (the disk full, say); what was written stays."""


class ArmswarmWarning(UserWarning):
    """Root of the warnings armswarm gives (the work goes on, but something may not be what was meant)."""


class OptionIgnoredWarning(ArmswarmWarning):
    """An option that has no effect in the pipeline that runs (``penalty`` when local solves go first,
    ``path_max_iter`` with OMPL, ...). The message names the option and says when it would apply."""

"""The library's exceptions: one root, and input errors that are also ``ValueError``.

Bad input raises a subclass of :class:`ArmswarmError` that is also a :class:`ValueError`
(a missing file is also a :class:`FileNotFoundError`). The message names what was wrong and
what is allowed. An unreachable or infeasible goal is *not* an error: ``plan()`` returns a
failed :class:`~armswarm.Plan` with a ``status`` instead.
"""

from __future__ import annotations

from collections.abc import Iterable


class ArmswarmError(Exception):
    """Root of every exception armswarm raises on purpose."""


class InvalidInputError(ArmswarmError, ValueError):
    """An argument breaks the documented contract (shape, range, finiteness, choice)."""


class UnknownChoiceError(InvalidInputError):
    """A name that is not one of the valid choices; ``choices`` lists those."""

    def __init__(self, what: str, value: object, choices: Iterable[str]):
        self.what = what
        self.value = value
        self.choices = tuple(choices)
        super().__init__(f"unknown {what} {value!r}; valid choices: {', '.join(self.choices)}")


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

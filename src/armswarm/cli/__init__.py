"""The ``armswarm`` command: ``plan``, ``bench paper``, ``bench ik``, ``bench mbm``, ``sweep``, ``batch``, ``robots``.

Exit codes: 0 success, 1 an honest failed plan, 2 bad input, 130 interrupted, 141 the reader of
stdout went away (a closed pipe, as ``| head`` does). The command only
parses and prints: each sub-command module turns its arguments into library calls.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from collections.abc import Sequence

from ..errors import ArmswarmError, ArmswarmWarning, closest
from . import bench, robots, scale
from . import plan as plan_command
from .common import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main"]


class _UsageError(Exception):
    """An argparse error, raised instead of printed so that :func:`main` reports it in one line."""

    def __init__(self, prog: str, message: str):
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors reach :func:`main` (sub-command parsers are of this class too)."""

    def error(self, message: str):  # type: ignore[override]
        raise _UsageError(self.prog, message)


def _report(message: str, *, as_json: bool, kind: str) -> None:
    """One line on stderr; with ``--json`` also one JSON object on stdout, for programs reading it."""
    print(f"armswarm: error: {message}" if not message.startswith("armswarm") else message, file=sys.stderr)
    if as_json:
        print(json.dumps({"error": message, "kind": kind, "exit_code": EXIT_BAD_INPUT}))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="armswarm", description="Collision-free IK and path planning for robot "
                     "arms with DE and PSO swarms: plan, bench paper, bench ik, bench mbm, sweep, batch, robots.")
    sub = parser.add_subparsers(dest="command", required=True)
    plan_command.add_parser(sub)
    bench.add_parser(sub)
    scale.add_sweep_parser(sub)
    scale.add_batch_parser(sub)
    robots.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command of ``argv`` (default: ``sys.argv[1:]``); returns the exit code.

    Bad input is one line on stderr (with ``--json`` also ``{"error": ..., "kind": ..., "exit_code": 2}``
    on stdout): an argument argparse refuses raises ``SystemExit(2)`` after it, as argparse does; an
    :class:`~armswarm.ArmswarmError` from the work returns 2.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    as_json = "--json" in argv
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        prog, hint = _suggestion(parser, argv, exc)
        _report(f"{prog}: error: {exc}{hint} (see {prog} --help)", as_json=as_json, kind="UsageError")
        raise SystemExit(EXIT_BAD_INPUT) from None
    try:
        with warnings.catch_warnings():  # restores the hook afterwards (main() also runs inside tests)
            warnings.showwarning = _show_warning
            return args.func(args)
    except ArmswarmError as exc:
        _report(str(exc), as_json=getattr(args, "json", False), kind=type(exc).__name__)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return _reader_went_away()
    except KeyboardInterrupt:  # Ctrl-C: a line, not a traceback (batch says how to resume)
        print("\narmswarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # the system refused an output or input while the work ran (a full disk, /dev/full)
        where = f"{exc.filename}: " if exc.filename else ""
        _report(f"{where}{exc.strerror or exc}", as_json=getattr(args, "json", False), kind=type(exc).__name__)
        return EXIT_BAD_INPUT


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    """armswarm's warnings as one line on stderr (``armswarm: warning: ...``), others as Python shows them."""
    if issubclass(category, ArmswarmWarning):
        print(f"armswarm: warning: {message}", file=sys.stderr)
    else:
        _PYTHON_SHOW_WARNING(message, category, filename, lineno, file, line)


_PYTHON_SHOW_WARNING = warnings.showwarning


def _suggestion(parser: argparse.ArgumentParser, argv: Sequence[str], exc: _UsageError) -> tuple[str, str]:
    """(the prog of the sub-command the arguments name, " (did you mean --seed?)" for an unrecognised
    option close to one of its options, else "")."""
    here = parser
    for token in argv:  # down the sub-commands named (plan, bench ik, ...)
        subs = [a for a in here._actions if isinstance(a, argparse._SubParsersAction)]
        if subs and token in subs[0].choices:
            here = subs[0].choices[token]
    prog = here.prog if here is not parser else exc.prog
    text = str(exc)
    if not text.startswith("unrecognized arguments:"):
        return prog, ""
    options = [o for a in here._actions for o in a.option_strings if o.startswith("--")]
    hints = []
    for token in text.split(":", 1)[1].split():
        name = token.split("=", 1)[0]
        match = closest(name, options) if name.startswith("-") else None
        if match is not None:
            hints.append(f"{name}: did you mean {match}?")
    return prog, f" ({'; '.join(hints)})" if hints else ""


def _reader_went_away() -> int:
    """stdout's reader closed the pipe (``armswarm plan ... | head -2``): stop quietly, as Unix tools do.

    stdout is pointed at /dev/null so that Python's final flush does not raise again.
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no real file descriptor (stdout replaced by the caller)
        pass
    return EXIT_BROKEN_PIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

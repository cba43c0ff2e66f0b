"""The ``armswarm`` command: ``plan``, ``bench paper``, ``bench ik``, ``sweep``, ``batch``, ``robots``.

Exit codes: 0 success, 1 an honest failed plan, 2 bad input, 130 interrupted, 141 the reader of
stdout went away (a closed pipe, as ``| head`` does). The command only
parses and prints: each sub-command module turns its arguments into library calls.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from ..errors import ArmswarmError
from . import bench, robots, scale
from . import plan as plan_command
from .common import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="armswarm", description="Collision-free IK and path planning for robot "
                                     "arms with DE and PSO swarms: plan, bench paper, bench ik, sweep, batch, robots.")
    sub = parser.add_subparsers(dest="command", required=True)
    plan_command.add_parser(sub)
    bench.add_parser(sub)
    scale.add_sweep_parser(sub)
    scale.add_batch_parser(sub)
    robots.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ArmswarmError as exc:
        print(f"armswarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return _reader_went_away()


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

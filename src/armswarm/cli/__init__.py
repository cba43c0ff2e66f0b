"""The ``armswarm`` command: ``plan``, ``bench paper``, ``bench ik``, ``sweep``, ``batch``, ``robots``.

Exit codes: 0 success, 1 an honest failed plan, 2 bad input, 130 interrupted. The command only
parses and prints: each sub-command module turns its arguments into library calls.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..errors import ArmswarmError
from . import bench, robots, scale
from . import plan as plan_command
from .common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="armswarm", description=__doc__.splitlines()[0])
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

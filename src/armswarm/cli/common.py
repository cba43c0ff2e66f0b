"""What the sub-commands share: exit codes, the one argument set of a planning problem (plan, sweep,
batch), the executor arguments, and turning parsed arguments into a robot, a scene and settings."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from .. import checks
from ..choices import PENALTIES, PREFERENCES, STRATEGIES
from ..errors import InvalidInputError
from ..executor import DEFAULT_CONNECT_TIMEOUT_S, Executor
from ..goal import pose_matrix
from ..library import load_robot, robot_names
from ..optim import METHODS
from ..robot import Robot
from ..scenarios import scene_names
from ..settings import PlanSettings

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader closed the pipe


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    try:
        return checks.count(int(text), "the value")
    except (ValueError, InvalidInputError):
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None


def seed_int(text: str) -> int:
    """An argparse type: a seed, a whole number >= 0."""
    try:
        return checks.count(int(text), "the seed", 0)
    except (ValueError, InvalidInputError):
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {checks.short_repr(text)}") from None


def finite_float(text: str) -> float:
    """An argparse type: a finite number (a 400-digit number is not taken as infinity)."""
    try:
        return checks.number_text(text, "")
    except InvalidInputError:
        raise argparse.ArgumentTypeError(f"expected a finite number, got {checks.short_repr(text)}") from None


def _positive_number(text: str, expected: str) -> float:
    """``text`` as a finite number > 0, else an argparse error saying what was ``expected``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def swarm_tol_arg(text: str) -> float | str:
    """``--swarm-tol``: ``auto``, ``tol`` or a number > 0 (see ``swarm_tol`` in :func:`armswarm.plan`)."""
    return text if text in ("auto", "tol") else _positive_number(text, "auto, tol or a number > 0")


def time_budget_arg(text: str) -> float | None:
    """``--time-budget``: seconds > 0, or ``none`` (no wall-time bound)."""
    if text.strip().lower() == "none":
        return None
    return _positive_number(text, "a number of seconds > 0 or none")


def add_problem_args(p: argparse.ArgumentParser, *, seed_default: int | None, swarm_tol_default: str,
                     swarm_tol_help: str, time_budget_default: float | None, method_default: str | None = None) -> None:
    """The arguments of a planning problem and its settings, shared by ``plan``, ``sweep`` and ``batch``.
    ``method_default`` None: without ``--method`` the default pipeline runs (local solves first)."""
    p.add_argument("--robot", default="planar5", help=f"named robot ({', '.join(robot_names())}) or a URDF path")
    p.add_argument("--tip", help="tip frame (default: the last link of the chain)")
    p.add_argument("--package-dir", action="append", default=[], help="folder for package:// mesh paths (repeatable)")
    p.add_argument("--srdf", default=None, metavar="FILE",
                   help="SRDF of the robot: its disabled collision pairs and named states (group_state)")
    p.add_argument("--scene", default="free", help=f"named scene ({', '.join(scene_names())}) or a .toml/.json file")
    if method_default is None:
        method_help = ("the optimiser whose swarm searches first (the paper's pipeline; the summary's iterations are "
                       "its loop count); default: local solves first, a PSO-C swarm on the goal's self-motion "
                       "manifold when they fail")
    else:
        method_help = f"the optimiser (default {method_default})"
    p.add_argument("--method", default=method_default, choices=METHODS, help=method_help)
    seed_help = ("the run's seed (>= 0); each task's seed is derived from it and the task's identity"
                 if seed_default is not None else "seed (default: fresh randomness)")
    p.add_argument("--seed", type=seed_int, default=seed_default, help=seed_help)
    p.add_argument("--tol", type=float, default=None, help="goal tolerance (default: reach / 500)")
    p.add_argument("--rot-tol", type=float, default=None, help="orientation tolerance of a pose goal (rad)")
    p.add_argument("--penalty", default="paper", choices=PENALTIES)
    p.add_argument("--no-polish", action="store_true", help="report the swarm's answer without local polish")
    p.add_argument("--swarm-tol", type=swarm_tol_arg, default=swarm_tol_default, metavar="auto|tol|COST",
                   help=swarm_tol_help)
    p.add_argument("--strategy", default=None, choices=STRATEGIES,
                   help="auto (the default without --method): local solves from the start and from seeds first, the "
                        "swarm when they fail; swarm (the default with --method): the swarm first, then the polish "
                        "(the paper's pipeline)")
    p.add_argument("--prefer", default="start", choices=PREFERENCES,
                   help="which goal configuration to keep: the nearest the start (default) or the most clearance")
    budget = "none" if time_budget_default is None else f"{time_budget_default:g}"
    p.add_argument("--time-budget", type=time_budget_arg, default=time_budget_default, metavar="SECONDS",
                   help=f"wall time the goal-configuration search may take, or none (default {budget})")
    p.add_argument("--pop-size", type=positive_int, default=None)
    p.add_argument("--max-iter", type=positive_int, default=None)


def add_executor_args(p: argparse.ArgumentParser) -> None:
    """Where tasks run, and the output options of the commands that run many."""
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1: in this process); with --scheduler local, "
                        "the local Dask cluster's workers")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on Dask: 'local' (start a LocalCluster) or a scheduler address such as "
                        "tcp://host:8786 (needs pip install 'armswarm[dask]')")
    p.add_argument("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S, metavar="SECONDS",
                   help="how long to wait for the Dask scheduler (default %(default)s s)")
    p.add_argument("--chunk-size", type=positive_int, default=1, metavar="N",
                   help="tasks sent to a worker at once (default 1; 10-50 for tasks of a few ms, e.g. with a small "
                        "--max-iter, especially on Dask)")
    add_output_args(p)


def add_output_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true",
                   help="no progress (default: a bar in a terminal, else a line every 10 s on stderr)")
    p.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")


def show_progress(args: argparse.Namespace) -> bool | str:
    """A bar in a terminal (or with ``--progress``), periodic lines when stderr is piped, nothing with
    ``--quiet``."""
    if args.progress:
        return True
    if args.quiet:
        return False
    return True if sys.stderr.isatty() else "lines"


def output_path(path: str, what: str) -> Path:
    """An output file named on the command line, checked before the work: not a folder, in a folder
    that exists and can be written; not the standard output (``-``, ``/dev/stdout``: the summary goes
    there); a stream such as ``/dev/null`` or a named pipe is written as it is."""
    if checks.stream_kind(path) == "stdout":
        raise InvalidInputError(f"{what} {path} is the standard output, where the summary goes; give a file name")
    out = Path(path)
    if out.is_dir():
        raise InvalidInputError(f"{what} {out} is a folder; give a file name")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise InvalidInputError(f"{what} {out}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise InvalidInputError(f"{what} {out} cannot be written (permission denied)")
    return checks.writable_file(out, what)  # and really try: root passes os.access, a read-only place does not


def robot_from_args(args: argparse.Namespace) -> Robot:
    """``--robot`` (a name or a URDF path) with ``--tip``, ``--package-dir`` and ``--srdf``."""
    return load_robot(args.robot, tip=args.tip, package_dirs=args.package_dir or None,
                      srdf=getattr(args, "srdf", None))


def add_orientation_args(p: argparse.ArgumentParser) -> None:
    """``--quat W X Y Z`` or ``--rpy R P Y``: the orientation of a pose goal (with ``--goal X Y Z``)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--quat", type=float, nargs=4, default=None, metavar=("W", "X", "Y", "Z"),
                       help="goal orientation as a unit quaternion, scalar first (w x y z), world frame; a norm "
                            "within 1e-3 of 1 (0.7071 0 0.7071 0) is normalised, with a note")
    group.add_argument("--rpy", type=float, nargs=3, default=None, metavar=("R", "P", "Y"),
                       help="goal orientation as roll pitch yaw in rad, about the fixed x, y, z axes in that order "
                            "(as in URDF: R = Rz(yaw) Ry(pitch) Rx(roll))")


def goal_from_args(args: argparse.Namespace) -> Any:
    """``--goal`` as a position, or with ``--quat`` / ``--rpy`` a 4x4 pose (:func:`armswarm.goal.pose_matrix`)."""
    if args.quat is None and args.rpy is None:
        return args.goal
    if len(args.goal) != 3:
        raise InvalidInputError(f"a pose goal (--quat or --rpy) needs --goal X Y Z, got {len(args.goal)} values")
    if args.quat is not None:
        unit, norm = checks.unit_quaternion(args.quat, "--quat W X Y Z")
        if abs(norm - 1.0) > 1e-12:
            print(f"armswarm: note: --quat {' '.join(f'{v:g}' for v in args.quat)} has norm {norm:.6g}; normalised "
                  f"to {' '.join(f'{v:.6g}' for v in unit)}", file=sys.stderr)
    return pose_matrix(args.goal, quat=args.quat, rpy=args.rpy)


def start_from_args(values: list[str] | None) -> str | list[float] | None:
    """``--start``: one name (a named state of the robot) or joint values."""
    if values is None:
        return None
    if len(values) == 1 and not checks.is_number_text(values[0]):
        return values[0]
    return [checks.number_text(v, "--start:") for v in values]


def settings_from_args(args: argparse.Namespace, **overrides: Any) -> PlanSettings:
    """The :class:`~armswarm.settings.PlanSettings` the problem arguments ask for (unset ones keep
    their defaults), with ``overrides`` on top."""
    options: dict[str, Any] = {"tol": args.tol, "rot_tol": args.rot_tol,
                               "penalty": args.penalty, "polish": not args.no_polish, "swarm_tol": args.swarm_tol,
                               "prefer": args.prefer, "time_budget_s": args.time_budget}
    named = (("method", args.method), ("strategy", args.strategy), ("pop_size", args.pop_size),
             ("max_iter", args.max_iter))  # a --method alone selects the swarm's pipeline (PlanSettings.replace)
    options.update({k: v for k, v in named if v is not None})
    options.update(overrides)
    return PlanSettings.from_options(**options)


def executor_from_args(args: argparse.Namespace) -> Executor:
    return Executor(workers=args.workers, scheduler=args.scheduler, progress=show_progress(args),
                    connect_timeout_s=args.connect_timeout, chunk_size=args.chunk_size)


def json_ready(data: dict[str, Any], reasons: dict[str, str] | None = None) -> dict[str, Any]:
    """``data`` with every non-finite float (JSON has no Infinity or NaN) replaced by None, and a
    ``"null_because"`` entry saying why for each such top-level key (``reasons`` by key, else the value)."""
    why: dict[str, str] = {}

    def clean(value: Any, key: str) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            why.setdefault(key, (reasons or {}).get(key, f"{value} (JSON has no infinity or NaN)"))
            return None
        if isinstance(value, dict):
            return {k: clean(v, key) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v, key) for v in value]
        return value

    out = {key: clean(value, key) for key, value in data.items()}
    if why:
        out["null_because"] = why
    return out

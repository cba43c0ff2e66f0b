"""The ``armswarm sweep`` and ``armswarm batch`` sub-commands (hooked into :mod:`armswarm.cli`).

Both run their tasks on local processes (``--workers N``, default all cores; ``--workers 1`` in
this process) or on Dask (``--scheduler local`` or ``--scheduler tcp://host:8786``), with a
progress bar on stderr. Exit codes: 0 success, 1 an honest failure (``batch``: some goal not
solved), 2 bad input, 130 interrupted (``batch`` keeps every finished row: run again with
``--resume``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .errors import InvalidInputError
from .executor import DEFAULT_CONNECT_TIMEOUT_S, Executor
from .optim import METHODS
from .scenarios import scene_names

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

__all__ = ["add_batch_parser", "add_sweep_parser"]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def swarm_tol_arg(text: str) -> float | str:
    """``--swarm-tol``: ``auto``, ``tol`` or a number > 0 (see ``swarm_tol`` in :func:`armswarm.plan`)."""
    if text in ("auto", "tol"):
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected auto, tol or a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected auto, tol or a number > 0, got {text!r}")
    return value


def _add_problem_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="planar5", help="named robot (see `armswarm robots`) or a URDF path")
    p.add_argument("--tip", help="tip frame (default: the last link of the chain)")
    p.add_argument("--package-dir", action="append", default=[], help="folder for package:// mesh paths (repeatable)")
    p.add_argument("--scene", default="free", help=f"named scene ({', '.join(scene_names())}) or a .toml/.json file")
    p.add_argument("--method", default="pso-c", choices=METHODS)
    p.add_argument("--seed", type=int, default=0, help="the run's seed (>= 0); each task's seed is derived from it "
                                                       "and the task's identity")
    p.add_argument("--tol", type=float, default=None, help="goal tolerance (default: reach / 500)")
    p.add_argument("--penalty", default="paper", choices=("paper", "clearance"))
    p.add_argument("--pop-size", type=_positive_int, default=None)
    p.add_argument("--max-iter", type=_positive_int, default=None)


def _add_executor_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="worker processes (default: all cores; 1: in this process); with --scheduler local, "
                        "the local Dask cluster's workers")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on Dask: 'local' (start a LocalCluster) or a scheduler address such as "
                        "tcp://host:8786 (needs pip install 'armswarm[dask]')")
    p.add_argument("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S, metavar="SECONDS",
                   help="how long to wait for the Dask scheduler (default %(default)s s)")
    p.add_argument("--chunk-size", type=_positive_int, default=1, metavar="N",
                   help="tasks sent to a worker at once (default 1; 10-50 for tasks of a few ms, e.g. with a small "
                        "--max-iter, especially on Dask)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")


def _executor(args: argparse.Namespace) -> Executor:
    return Executor(workers=args.workers, scheduler=args.scheduler,
                    progress=(not args.quiet and sys.stderr.isatty()) or args.progress,
                    connect_timeout_s=args.connect_timeout, chunk_size=args.chunk_size)


def _robot(args: argparse.Namespace):
    from .cli import _robot as robot_from_spec  # lazily: cli imports this module

    return robot_from_spec(args.robot, args.tip, args.package_dir)


# --------------------------------------------------------------------------- sweep
def _cmd_sweep(args: argparse.Namespace) -> int:
    from .scenarios import load_scene
    from .sweep import parse_param, run_sweep, valid_points

    grid: dict[str, tuple[float, ...]] = {}
    for text in args.param:
        name, values = parse_param(text)
        if name in grid:
            raise InvalidInputError(f"--param {name} is given twice; list all its values in one --param "
                                    f"{name}=V1,V2,...")
        grid[name] = values
    valid_points(args.method, grid, skip_invalid=args.skip_invalid)  # before loading robots or starting workers
    robot = _robot(args)
    scene = load_scene(args.scene)
    out = Path(args.out)
    png = None if args.no_plot else Path(args.plot) if args.plot else out.with_suffix(".png")
    if png is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("armswarm: note: no plot, matplotlib is not installed (pip install 'armswarm[plot]')",
                  file=sys.stderr)
            png = None
    with _executor(args) as ex:
        result = run_sweep(robot, scene, args.method, grid, runs=args.runs, seed=args.seed, goal=args.goal,
                           tol=args.tol, penalty=args.penalty, pop_size=args.pop_size, max_iter=args.max_iter,
                           swarm_tol=args.swarm_tol, skip_invalid=args.skip_invalid, executor=ex)
    written = [result.write_csv(out)]
    if png is not None:
        written.append(result.plot(png))
    if args.json:
        print(json.dumps({**result.to_dict(), "csv": str(written[0]), "png": None if png is None else str(png)}))
        return EXIT_OK
    n_points = len({r.point for r in result.rows})
    rate = len(result.rows) / result.elapsed_s if result.elapsed_s > 0 else float("inf")
    goal = ", ".join(f"{v:g}" for v in args.goal)
    print(f"sweep {args.method} on {scene.name or args.scene}, goal ({goal}), seed {args.seed}: {n_points} grid points "
          f"x {args.runs} runs = {len(result.rows)} runs on {result.backend} in {result.elapsed_s:.1f} s "
          f"({rate:.1f} runs/s)")
    print(result.table())
    print("\nwritten: " + ", ".join(str(p) for p in written))
    return EXIT_OK


def add_sweep_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``sweep`` to an ``add_subparsers()`` object; returns its parser."""
    p = subparsers.add_parser(
        "sweep", help="parameter sweep: grid of a method's parameters x seeded runs",
        description="Run RUNS seeded plans (goal configuration only) for every point of the Cartesian grid of "
                    "--param values; write one CSV row per run, a PNG (heatmap over two swept parameters, a bar "
                    "plot over one) and print a summary per grid point. Results do not depend on --workers or "
                    "--scheduler.")
    _add_problem_args(p)
    p.add_argument("--goal", type=float, nargs="+", default=[22.0, 22.0], metavar="X",
                   help="goal position X Y [Z] (default: the paper's 22 22)")
    p.add_argument("--swarm-tol", type=swarm_tol_arg, default="tol", metavar="auto|tol|COST",
                   help="goal cost at which the swarm hands over to the polish (default tol: the swarm alone "
                        "must meet the tolerance, as in the paper, so its success and loop count measure "
                        "the parameters)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUES",
                   help="a parameter of the method's preset and its values: c1=2.0,2.4,2.8 or c1=2:4:0.5 "
                        "(inclusive range); repeat for a grid (de: mf, cf; pso-w: c1, c2, w_start, w_end, w_iters; "
                        "pso-c: c1, c2; qpso-*: also qa_share)")
    p.add_argument("--runs", type=_positive_int, default=10, help="seeded runs per grid point")
    p.add_argument("--skip-invalid", action="store_true",
                   help="leave out grid points the method refuses (e.g. PSO-C with c1 + c2 <= 4) instead of failing")
    p.add_argument("--out", default="sweep.csv", help="CSV of every run (default %(default)s)")
    p.add_argument("--plot", default=None, metavar="PNG", help="plot file (default: the CSV's name with .png)")
    p.add_argument("--no-plot", action="store_true", help="write no plot")
    _add_executor_args(p)
    p.set_defaults(func=_cmd_sweep)
    return p


# --------------------------------------------------------------------------- batch
def _cmd_batch(args: argparse.Namespace) -> int:
    from .batch import read_goals, run_batch
    from .scenarios import load_scene

    goals = read_goals(args.goals)
    robot = _robot(args)
    scene = load_scene(args.scene)
    try:
        with _executor(args) as ex:
            result = run_batch(robot, goals, args.out, scene=scene, method=args.method, seed=args.seed, tol=args.tol,
                               penalty=args.penalty, path=args.path, pop_size=args.pop_size,
                               max_iter=args.max_iter, resume=args.resume, overwrite=args.overwrite, executor=ex)
    except KeyboardInterrupt:
        print(f"\narmswarm: interrupted; the goals finished so far are in {args.out}: run the same command with "
              "--resume to solve the rest", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(result.summary())
    return EXIT_OK if result.failed == 0 else EXIT_FAILED


def add_batch_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``batch`` to an ``add_subparsers()`` object; returns its parser."""
    p = subparsers.add_parser(
        "batch", help="solve many goals from a CSV, streaming solutions to a CSV (resumable)",
        description="Solve every goal of GOALS (CSV with columns x, y[, z][, id]) and append one row per goal to "
                    "OUT as it finishes (id, x, y, z, success, status, error, clearance, swarm_error, iterations, "
                    "evaluations, time_s, seed, q0..q{nq-1}, path_waypoints, duration_s, message). --resume "
                    "solves only the goals not yet in OUT. Exit 0 if every goal was solved, 1 if some were not.")
    _add_problem_args(p)
    p.add_argument("--goals", required=True, help="goals CSV: header with x, y and optionally z, id")
    p.add_argument("--out", required=True, help="solutions CSV")
    p.add_argument("--path", action=argparse.BooleanOptionalAction, default=False,
                   help="also plan a certified collision-free path from the start configuration (success then "
                        "needs it; several times slower); default --no-path: goal configurations only")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="keep the rows already in OUT, solve the missing goals")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing OUT")
    _add_executor_args(p)
    p.set_defaults(func=_cmd_batch)
    return p


# --------------------------------------------------------------------------- standalone

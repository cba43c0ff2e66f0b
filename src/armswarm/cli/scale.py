"""``armswarm sweep`` and ``armswarm batch``: many seeded plans on an executor.

Both run their tasks on local processes (``--workers N``, default all cores; ``--workers 1`` in
this process) or on Dask (``--scheduler local`` or ``--scheduler tcp://host:8786``), with a
progress bar on stderr. Exit codes: 0 success, 1 an honest failure (``batch``: some goal not
solved), 2 bad input, 130 interrupted (``batch`` keeps every finished row: run again with
``--resume``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TextIO

from .. import checks
from ..errors import InvalidInputError, OutputError, OutputExistsError
from ..scenarios import load_scene
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_executor_args,
    add_problem_args,
    executor_from_args,
    finite_float,
    positive_int,
    robot_from_args,
    settings_from_args,
    start_from_args,
)

__all__ = ["add_batch_parser", "add_sweep_parser"]


# --------------------------------------------------------------------------- sweep
def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..sweep import parse_param, run_sweep, valid_points

    grid: dict[str, tuple[float, ...]] = {}
    for text in args.param:
        name, values = parse_param(text)
        if name in grid:
            raise InvalidInputError(f"--param {name} is given twice; list all its values in one --param "
                                    f"{name}=V1,V2,...")
        grid[name] = values
    valid_points(args.method, grid, skip_invalid=args.skip_invalid)  # before loading robots or starting workers
    settings = settings_from_args(args, path=False)
    robot = robot_from_args(args)
    scene = load_scene(args.scene)
    out, png, report = _sweep_outputs(args)  # before the work, not after it
    with executor_from_args(args) as ex:
        result = run_sweep(robot, scene, args.method, grid, runs=args.runs, seed=args.seed, goal=args.goal,
                           settings=settings, skip_invalid=args.skip_invalid, executor=ex)
    try:
        target = out
        written = [result.write_csv(out)]
        if png is not None:
            target = png
            written.append(result.plot(png))
    except BrokenPipeError:
        raise
    except OSError as exc:  # the disk filled up while the sweep ran
        raise OutputError(f"cannot write the sweep's results to {exc.filename or target} ({exc.strerror or exc}); "
                          "make room and run the sweep again") from None
    if args.json:
        print(json.dumps({**result.to_dict(), "csv": str(written[0]), "png": None if png is None else str(png)}),
              file=report)
        return EXIT_OK
    n_points = len({r.point for r in result.rows})
    rate = len(result.rows) / result.elapsed_s if result.elapsed_s > 0 else float("inf")
    goal = ", ".join(f"{v:g}" for v in args.goal)
    print(f"sweep {args.method} on {scene.name or args.scene}, goal ({goal}), seed {args.seed}: {n_points} grid points "
          f"x {args.runs} runs = {len(result.rows)} runs on {result.backend} in {result.elapsed_s:.1f} s "
          f"({rate:.1f} runs/s)", file=report)
    print(result.table(), file=report)
    print("\nwritten: " + ", ".join("the standard output" if str(p) == checks.STDOUT else str(p) for p in written),
          file=report)
    return EXIT_OK


def _sweep_outputs(args: argparse.Namespace) -> tuple[Path, Path | None, TextIO]:
    """The sweep's CSV and plot (None: no plot), both checked writable, and where the report goes."""
    out = checks.writable_file(args.out, "the sweep CSV")
    # the default plot lies beside a CSV file only (never /dev/null.png or -.png)
    beside = out.with_suffix(".png") if checks.stream_kind(out) is None else None
    png = None if args.no_plot else Path(args.plot) if args.plot else beside
    if png is not None:
        checks.writable_file(png, "the plot")
    on_stdout = [name for name, path in (("--out", out), ("--plot", png))
                 if path is not None and checks.stream_kind(path) == "stdout"]
    if len(on_stdout) > 1:
        raise InvalidInputError(f"--out {args.out} and --plot {args.plot} are both the standard output; give one "
                                "of them a file name")
    report = sys.stderr if on_stdout else sys.stdout  # the standard output holds the CSV (or PNG) alone
    if png is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("armswarm: note: no plot, matplotlib is not installed (pip install 'armswarm[plot]')",
                  file=sys.stderr)
            png = None
    return out, png, report


def add_sweep_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``sweep`` to an ``add_subparsers()`` object; returns its parser."""
    p = subparsers.add_parser(
        "sweep", help="parameter sweep: grid of a method's parameters x seeded runs",
        description="Run RUNS seeded plans (goal configuration only) for every point of the Cartesian grid of "
                    "--param values; write one CSV row per run, a PNG (heatmap over two swept parameters, a bar "
                    "plot over one) and print a summary per grid point. Results do not depend on --workers or "
                    "--scheduler.")
    add_problem_args(p, seed_default=0, swarm_tol_default="tol", time_budget_default=None, method_default="pso-c",
                     swarm_tol_help="goal cost at which the swarm hands over to the polish (default tol: the swarm "
                                    "alone must meet the tolerance, as in the paper, so its success and loop count "
                                    "measure the parameters)")
    p.add_argument("--goal", type=finite_float, nargs="+", default=[22.0, 22.0], metavar="X",
                   help="goal position X Y [Z] (default: the paper's 22 22)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUES",
                   help="a parameter of the method's preset and its values: c1=2.0,2.4,2.8 or c1=2:4:0.5 "
                        "(inclusive range); repeat for a grid (de: mf, cf; pso-w: c1, c2, w_start, w_end, w_iters; "
                        "pso-c: c1, c2; qpso-*: also qa_share)")
    p.add_argument("--runs", type=positive_int, default=10, help="seeded runs per grid point")
    p.add_argument("--skip-invalid", action="store_true",
                   help="leave out grid points the method refuses (e.g. PSO-C with c1 + c2 <= 4) instead of failing")
    p.add_argument("--out", default="sweep.csv",
                   help="CSV of every run (default %(default)s; - for the standard output, the summary then on stderr)")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="plot file (default: the CSV's name with .png, none when --out is - or a device; - for the "
                        "standard output)")
    p.add_argument("--no-plot", action="store_true", help="write no plot")
    add_executor_args(p)
    p.set_defaults(func=_cmd_sweep)
    return p


# --------------------------------------------------------------------------- batch
def _cmd_batch(args: argparse.Namespace) -> int:
    from ..batch import check_distinct_paths, read_goals, run_batch

    stream = checks.stream_kind(args.out)  # "stdout": the CSV goes there, the summary to stderr
    if stream is not None and args.resume:
        raise InvalidInputError(f"--resume reads the output back; --out {args.out} is "
                                f"{'the standard output' if stream == 'stdout' else 'a device or pipe'}, which "
                                "cannot be: resume a batch written to a file")
    check_distinct_paths(args.out, args.goals)
    settings = settings_from_args(args, path=args.path)
    goals = read_goals(args.goals)
    robot = robot_from_args(args)
    scene = load_scene(args.scene)
    try:
        with executor_from_args(args) as ex:
            result = run_batch(robot, goals, args.out, scene=scene, seed=args.seed, settings=settings,
                               start=start_from_args(args.start),
                               resume=args.resume, overwrite=args.overwrite, executor=ex)
    except OutputExistsError as exc:
        raise InvalidInputError(f"{exc.path} already exists; add --resume to solve only the goals not in it yet, or "
                                "--overwrite to replace it") from None
    except KeyboardInterrupt:
        where = "were written" if stream is not None else f"are in {args.out}: run the same command with --resume " \
                "to solve the rest"
        print(f"\narmswarm: interrupted; the goals finished so far {where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    report = sys.stderr if stream == "stdout" else sys.stdout  # stdout holds the CSV alone
    if args.json:
        print(json.dumps(result.to_dict()), file=report)
    else:
        print(result.summary(), file=report)
    return EXIT_OK if result.failed == 0 else EXIT_FAILED


def add_batch_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``batch`` to an ``add_subparsers()`` object; returns its parser."""
    p = subparsers.add_parser(
        "batch", help="solve many goals from a CSV, streaming solutions to a CSV (resumable)",
        description="Solve every goal of GOALS (CSV with columns x, y[, z][, id], and for pose goals qw, qx, qy, qz "
                    "(unit quaternion, scalar first) or roll, pitch, yaw (rad, fixed x-y-z axes as in URDF)) and "
                    "append one row per goal to OUT as it finishes (id, x, y, z, [qw..qz,] success, status, error, "
                    "[rotation_error,] clearance, swarm_error, iterations, evaluations, time_s, seed, q0..q{nq-1}, "
                    "the same under the joint names, path_waypoints, duration_s, message). --resume "
                    "solves only the goals not yet in OUT. Exit 0 if every goal was solved, 1 if some were not.")
    add_problem_args(p, seed_default=0, swarm_tol_default="auto", time_budget_default=1.0,
                     swarm_tol_help="goal cost at which the swarm hands over to the polish: auto (default, reach / "
                                    "10), tol (the swarm alone meets the tolerance, as in the paper) or a number")
    p.add_argument("--goals", required=True,
                   help="goals CSV: header with x, y and optionally z, id, qw qx qy qz or roll pitch yaw (or a .json "
                        "list); - for the standard input")
    p.add_argument("--out", required=True,
                   help="solutions CSV; - for the standard output (the summary then goes to stderr; no --resume)")
    p.add_argument("--start", nargs="+", default=None, metavar="Q",
                   help="start configuration of every goal: joint values (rad), or the name of one of the robot's "
                        "named states (an SRDF group_state, e.g. default for the Panda)")
    p.add_argument("--path", action=argparse.BooleanOptionalAction, default=False,
                   help="also plan a certified collision-free path from the start configuration (success then "
                        "needs it; several times slower); default --no-path: goal configurations only")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="keep the rows already in OUT, solve the missing goals")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing OUT")
    add_executor_args(p)
    p.set_defaults(func=_cmd_batch)
    return p

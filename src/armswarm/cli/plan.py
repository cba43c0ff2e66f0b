"""``armswarm plan``: one goal, a summary or one JSON object, optionally an HTML animation."""

from __future__ import annotations

import argparse
import json
import warnings

from ..cartesian import plan_cartesian
from ..checks import html_path
from ..choices import TIMINGS, planner_help
from ..errors import InvalidInputError, OptionIgnoredWarning
from ..goal import JointGoal, pose_matrix
from ..path.timing import write_trajectory_csv
from ..planner import plan
from ..scenarios import load_scene
from .common import (
    EXIT_FAILED,
    EXIT_OK,
    add_orientation_args,
    add_problem_args,
    finite_float,
    goal_from_args,
    json_ready,
    non_negative_float,
    output_path,
    robot_from_args,
    settings_from_args,
    start_from_args,
)

# Why a number of a plan can be infinite (printed as null with --json, since JSON has no infinity).
_NULL_REASONS = {"clearance": "infinite: there is no obstacle and no self-collision pair to measure against",
                 "fixed_clearance": "infinite: no link is fixed to the world, or there is no obstacle",
                 "swarm_error": "infinite: the swarm did not run (a local solve found the goal first) or found nothing"}


def run(args: argparse.Namespace) -> int:
    if args.html:
        args.html = output_path(html_path(args.html, "--html"), "--html")  # before the work, not after it
    if args.trajectory_csv:
        if args.no_path:
            raise InvalidInputError("--trajectory-csv writes the timed path, and --no-path plans none; drop one of "
                                    "them")
        args.trajectory_csv = output_path(args.trajectory_csv, "--trajectory-csv")
    robot = robot_from_args(args)
    scene = load_scene(args.scene)
    if args.cartesian:
        return _run_cartesian(args, robot, scene)
    goal = JointGoal(start_from_args(args.joint_goal)) if args.joint_goal else goal_from_args(args)
    settings = settings_from_args(args, padding=args.padding, timing=args.timing, velocity_scale=args.velocity_scale,
                                  acceleration_scale=args.acceleration_scale, path_planner=args.path_planner,
                                  path=not args.no_path)
    result = plan(robot, goal, scene, start=start_from_args(args.start), seed=args.seed, settings=settings)
    if args.trajectory_csv and result.trajectory is not None:
        write_trajectory_csv(result.trajectory, list(robot.joint_names), args.trajectory_csv)
    html = result.save_html(args.html, swarm=not args.no_swarm) if args.html else None
    if args.json:
        data = {**result.to_dict(), "html": None if html is None else str(html)}
        data.update(clearance=float(result.clearance), fixed_clearance=float(result.fixed_clearance),
                    swarm_error=float(result.swarm_error))  # reasons below
        print(json.dumps(json_ready(data, _NULL_REASONS), allow_nan=False))
    else:
        print(result.summary())
        if html is not None:
            print(f"  animation written to {html} ({html.stat().st_size / 1e6:.1f} MB, open it in any browser)")
    return EXIT_OK if result.success else EXIT_FAILED


# Options of plan that a straight-line motion (--cartesian) does not read: it searches no goal configuration.
_SEARCH_ONLY = ("method", "strategy", "pop_size", "max_iter", "no_polish", "seed")


def cartesian_poses(args: argparse.Namespace) -> list:
    """``--cartesian X Y Z [X Y Z ...]`` as positions, or with ``--quat`` / ``--rpy`` as 4x4 poses of that
    orientation."""
    values = args.cartesian
    if len(values) % 3:
        raise InvalidInputError(f"--cartesian takes positions X Y Z, three values each, got {len(values)} values")
    points = [values[i:i + 3] for i in range(0, len(values), 3)]
    if args.quat is None and args.rpy is None:
        return points
    return [pose_matrix(p, quat=args.quat, rpy=args.rpy) for p in points]


def _run_cartesian(args: argparse.Namespace, robot, scene) -> int:
    """``plan --cartesian``: the tool along straight segments through the positions (exit 0 when the whole
    line is followed, 1 for a partial motion)."""
    for name in _SEARCH_ONLY:
        value = getattr(args, name)
        if value not in (None, False):
            warnings.warn(f"--{name.replace('_', '-')} has no effect with --cartesian (no goal configuration is "
                          "searched)", OptionIgnoredWarning, stacklevel=2)
    if args.no_path or args.path_planner != "armswarm":
        raise InvalidInputError("--cartesian plans its own straight-line path: drop --no-path and --path-planner")
    result = plan_cartesian(robot, cartesian_poses(args), scene, start=start_from_args(args.start),
                            max_deviation=args.tol, max_rotation_deviation=args.rot_tol, padding=args.padding,
                            timing=args.timing, velocity_scale=args.velocity_scale,
                            acceleration_scale=args.acceleration_scale)
    if args.trajectory_csv and result.trajectory is not None:
        write_trajectory_csv(result.trajectory, list(robot.joint_names), args.trajectory_csv)
    html = result.save_html(args.html) if args.html else None
    if args.json:
        print(json.dumps(json_ready({**result.to_dict(), "html": None if html is None else str(html)}),
                         allow_nan=False))
    else:
        print(result.summary())
        if html is not None:
            print(f"  animation written to {html} ({html.stat().st_size / 1e6:.1f} MB, open it in any browser)")
    return EXIT_OK if result.success else EXIT_FAILED


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="find a collision-free goal configuration",
                       description="Find a collision-free configuration that puts the tip on GOAL.")
    add_problem_args(p, seed_default=None, swarm_tol_default="auto", time_budget_default=1.0,
                     swarm_tol_help="goal cost at which the swarm hands over to the polish: auto (default, reach / "
                                    "10), tol (the swarm alone meets the tolerance, as in the paper) or a number")
    goal = p.add_mutually_exclusive_group(required=True)
    goal.add_argument("--goal", type=finite_float, nargs="+", metavar="X",
                      help="goal position of the tip: X Y [Z] (world frame, the robot's length unit)")
    goal.add_argument("--joint-goal", nargs="+", metavar="Q",
                      help="a goal configuration instead of a tip goal: joint values (rad) or a named state; the "
                           "path goes to exactly it")
    goal.add_argument("--cartesian", type=finite_float, nargs="+", metavar="X",
                      help="move the tool in straight lines from the start through positions X Y Z [X Y Z ...], "
                           "holding the start's orientation (with --quat/--rpy: turning to that one); --tol and "
                           "--rot-tol are then the deviation allowed (default 1 mm for an arm in metres, 0.01 rad)")
    add_orientation_args(p)
    p.add_argument("--start", nargs="+", default=None, metavar="Q",
                   help="start configuration: joint values (rad), or the name of one of the robot's named states "
                        "(an SRDF group_state, e.g. default for the Panda)")
    p.add_argument("--html", default=None, metavar="FILE", help="write a self-contained HTML animation")
    p.add_argument("--no-swarm", action="store_true", help="leave the swarm's ghost arms out of the HTML")
    p.add_argument("--json", action="store_true", help="print one JSON object (the trajectory included)")
    p.add_argument("--padding", type=non_negative_float, default=0.0, metavar="DIST",
                   help="minimum clearance of every moving link from the obstacles (length unit; default 0)")
    p.add_argument("--no-path", action="store_true", help="the goal configuration only, no path")
    p.add_argument("--path-planner", default="armswarm", metavar="NAME",
                   help=planner_help())
    p.add_argument("--timing", default="auto", choices=TIMINGS,
                   help="auto (time-optimal with toppra when installed), toppra, or stop (at rest at each waypoint)")
    p.add_argument("--velocity-scale", type=float, default=1.0, metavar="F",
                   help="fraction in (0, 1] of the joint velocity limits")
    p.add_argument("--acceleration-scale", type=float, default=1.0, metavar="F",
                   help="fraction in (0, 1] of the joint acceleration limits")
    p.add_argument("--trajectory-csv", default=None, metavar="FILE",
                   help="write the timed trajectory: t, then positions, velocities, accelerations per joint")
    p.set_defaults(func=run)

"""``armswarm plan``: one goal, a summary or one JSON object, optionally an HTML animation."""

from __future__ import annotations

import argparse
import json

from .. import checks
from ..checks import html_path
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
    robot_from_args,
    settings_from_args,
    start_from_args,
)

# Why a number of a plan can be infinite (printed as null with --json, since JSON has no infinity).
_NULL_REASONS = {"clearance": "infinite: there is no obstacle and no self-collision pair to measure against",
                 "swarm_error": "infinite: the swarm did not run (a local solve found the goal first) or found nothing"}


def run(args: argparse.Namespace) -> int:
    if args.html:
        args.html = html_path(args.html, "--html")
        checks.writable_file(args.html, "the HTML file")  # before the work, not after it
    robot = robot_from_args(args)
    scene = load_scene(args.scene)
    result = plan(robot, goal_from_args(args), scene, start=start_from_args(args.start), seed=args.seed,
                  settings=settings_from_args(args))
    html = result.save_html(args.html, swarm=not args.no_swarm) if args.html else None
    if args.json:
        data = {**result.to_dict(), "html": None if html is None else str(html)}
        data.update(clearance=float(result.clearance), swarm_error=float(result.swarm_error))  # reasons below
        print(json.dumps(json_ready(data, _NULL_REASONS), allow_nan=False))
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
    p.add_argument("--goal", type=finite_float, nargs="+", required=True, metavar="X",
                   help="goal position of the tip: X Y [Z] (world frame, the robot's length unit)")
    add_orientation_args(p)
    p.add_argument("--start", nargs="+", default=None, metavar="Q",
                   help="start configuration: joint values (rad), or the name of one of the robot's named states "
                        "(an SRDF group_state, e.g. default for the Panda)")
    p.add_argument("--html", default=None, metavar="FILE", help="write a self-contained HTML animation")
    p.add_argument("--no-swarm", action="store_true", help="leave the swarm's ghost arms out of the HTML")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)

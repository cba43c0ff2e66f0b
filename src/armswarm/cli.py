"""The ``armswarm`` command: ``plan``, ``bench paper``, ``bench ik``, ``sweep``, ``batch``, ``robots``.

Exit codes: 0 success, 1 an honest failed plan, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .cli_scale import add_batch_parser, add_sweep_parser, swarm_tol_arg
from .errors import ArmswarmError, UnknownChoiceError
from .library import load_robot, robot_catalogue, robot_names
from .optim import METHODS
from .robot import Robot
from .scenarios import load_scene, scene_names

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _robot(spec: str, tip: str | None, package_dirs: Sequence[str]) -> Robot:
    """A named robot (bundled or from example-robot-data), or a URDF file."""
    if spec in robot_names():
        return load_robot(spec, **({"tip": tip} if tip else {}))
    if Path(spec).suffix.lower() != ".urdf":
        raise UnknownChoiceError("robot", spec, [*robot_names(), "<file>.urdf"])
    return Robot.from_urdf(spec, tip=tip, package_dirs=package_dirs or None)


def _cmd_plan(args: argparse.Namespace) -> int:
    from .planner import plan

    robot = _robot(args.robot, args.tip, args.package_dir)
    scene = load_scene(args.scene)
    options = {k: v for k, v in (("pop_size", args.pop_size), ("max_iter", args.max_iter)) if v is not None}
    result = plan(robot, args.goal, scene, method=args.method, start=args.start, tol=args.tol, rot_tol=args.rot_tol,
                  seed=args.seed, penalty=args.penalty, polish=not args.no_polish, swarm_tol=args.swarm_tol,
                  **options)
    html = result.save_html(args.html, swarm=not args.no_swarm) if args.html else None
    if args.json:
        print(json.dumps({**result.to_dict(), "html": None if html is None else str(html)}))
    else:
        print(result.summary())
        if html is not None:
            print(f"  animation written to {html} ({html.stat().st_size / 1e6:.1f} MB, open it in any browser)")
    return EXIT_OK if result.success else EXIT_FAILED


def _cmd_bench_paper(args: argparse.Namespace) -> int:
    from .bench import paper

    progress = not args.quiet and sys.stderr.isatty() or args.progress
    rows = paper.run(runs=args.runs, seed=args.seed, methods=args.methods, peer=not args.no_peer, progress=progress)
    paths = paper.write_outputs(rows, args.out)
    speed_rows = paper.speed(runs=args.runs, seed=args.seed, methods=args.methods, progress=progress) \
        if args.speed else None
    if speed_rows is not None:
        paths.update({f"speed_{k}": v for k, v in paper.write_speed(speed_rows, args.out).items()})
    if args.json:
        print(paths["json"].read_text())
    else:
        print(paper.report(rows))
        if speed_rows is not None:
            print("\nplan() with its defaults, two-obstacle scene:\n\n" + paper.speed_markdown(speed_rows))
        print("\nwritten: " + ", ".join(str(p) for p in paths.values()))
    return EXIT_OK


def _cmd_bench_ik(args: argparse.Namespace) -> int:
    from .bench import ik

    rows = ik.run(args.robot, args.scene, args.targets, tol=args.tol, swarm_tol=args.swarm_tol, seed=args.seed,
                  methods=args.methods, progress=not args.quiet and sys.stderr.isatty() or args.progress)
    paths = ik.write_outputs(rows, args.out)
    summary = ik.summarise(rows)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.targets} targets, {args.robot} in {args.scene}, tol {args.tol} (position)\n")
        print(ik.markdown(summary))
        print("\nwritten: " + ", ".join(str(p) for p in paths.values()))
    return EXIT_OK


def _cmd_robots(args: argparse.Namespace) -> int:
    rows = robot_catalogue()
    for row in rows:
        if row["available"]:
            robot = load_robot(row["name"])
            row.update(nq=robot.nq, tip=robot.tip, reach=robot.reach,
                       dropped_self_pairs=[list(p) for p in robot.dropped_self_pairs])
    if args.json:
        print(json.dumps(rows))
        return EXIT_OK
    for row in rows:
        if row["available"]:
            extra = (f"; {len(row['dropped_self_pairs'])} self-collision pairs dropped (in contact at neutral, no SRDF)"
                     if row["dropped_self_pairs"] else "")
            print(f"{row['name']:11s} nq={row['nq']} tip={row['tip']} reach={row['reach']:.3g}  {row['note']}{extra}")
        else:
            print(f"{row['name']:11s} unavailable: {row['source']}  ({row['note']})")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="armswarm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="find a collision-free goal configuration",
                       description="Find a collision-free configuration that puts the tip on GOAL.")
    p.add_argument("--robot", default="planar5", help=f"named robot ({', '.join(robot_names())}) or a URDF path")
    p.add_argument("--tip", help="tip frame (default: the last link of the chain)")
    p.add_argument("--package-dir", action="append", default=[], help="folder for package:// mesh paths (repeatable)")
    p.add_argument("--scene", default="free", help=f"named scene ({', '.join(scene_names())}) or a .toml/.json file")
    p.add_argument("--goal", type=float, nargs="+", required=True, metavar="X", help="goal position: X Y [Z]")
    p.add_argument("--method", default="pso-c", choices=METHODS)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--tol", type=float, default=None, help="goal tolerance (default: reach / 500)")
    p.add_argument("--start", type=float, nargs="+", default=None, metavar="Q", help="start configuration (rad)")
    p.add_argument("--penalty", default="paper", choices=("paper", "clearance"))
    p.add_argument("--no-polish", action="store_true", help="report the swarm's answer without local polish")
    p.add_argument("--swarm-tol", type=swarm_tol_arg, default="auto", metavar="auto|tol|COST",
                   help="goal cost at which the swarm hands over to the polish: auto (default, reach / 10), tol "
                        "(the swarm alone meets the tolerance, as in the paper) or a number")
    p.add_argument("--pop-size", type=int, default=None)
    p.add_argument("--max-iter", type=int, default=None)
    p.add_argument("--rot-tol", type=float, default=None, help="orientation tolerance of a pose goal (rad)")
    p.add_argument("--html", default=None, metavar="FILE", help="write a self-contained HTML animation")
    p.add_argument("--no-swarm", action="store_true", help="leave the swarm's ghost arms out of the HTML")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_plan)

    b = sub.add_parser("bench", help="benchmarks").add_subparsers(dest="bench", required=True)
    bp = b.add_parser("paper", help="regenerate the seed paper's Tables 3-5",
                      description="Five methods x three scenes x RUNS seeded runs, with the paper's numbers beside "
                                  "ours and scipy's vectorised DE as a peer.")
    bp.add_argument("--runs", type=int, default=10)
    bp.add_argument("--seed", type=int, default=0)
    bp.add_argument("--methods", nargs="+", default=[*METHODS, "de-best"], choices=[*METHODS, "de-best"],
                    help="methods to run (de-best: DE with the best member as I_r1, not in the paper)")
    bp.add_argument("--no-peer", action="store_true", help="skip the scipy DE peer")
    bp.add_argument("--speed", action="store_true",
                    help="also time plan() with its defaults in the two-obstacle scene against scipy DE (RUNS "
                         "runs per method): the speed table of BENCHMARKS.md")
    bp.add_argument("--out", default="bench-out", help="folder for CSV, JSON, Markdown and PNG")
    bp.add_argument("--json", action="store_true")
    bp.add_argument("--quiet", action="store_true", help="no progress bar")
    bp.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")
    bp.set_defaults(func=_cmd_bench_paper)

    bi = b.add_parser("ik", help="collision-free IK on a real arm against peers",
                      description="Targets are tips of random collision-free configurations; each method and "
                                  "peer solves every target; successes are re-checked on exact meshes.")
    bi.add_argument("--robot", default="panda", help="named robot (see `armswarm robots`)")
    bi.add_argument("--scene", default="shelf", help="named scene or a .toml/.json file")
    bi.add_argument("--targets", type=int, default=1000)
    bi.add_argument("--tol", type=float, default=1e-3, help="position tolerance (m)")
    bi.add_argument("--swarm-tol", type=swarm_tol_arg, default="auto", metavar="auto|tol|COST",
                    help="goal cost at which the swarm hands over to the polish (default auto: reach / 10)")
    bi.add_argument("--seed", type=int, default=0)
    bi.add_argument("--methods", nargs="+", default=["pso-c", "qpso-c", "de-best", "dls-restarts", "scipy-de"],
                    choices=[*METHODS, "de-best", "dls-restarts", "scipy-de"])
    bi.add_argument("--out", default="bench-out", help="folder for CSV, JSON and PNG")
    bi.add_argument("--json", action="store_true")
    bi.add_argument("--quiet", action="store_true")
    bi.add_argument("--progress", action="store_true")
    bi.set_defaults(func=_cmd_bench_ik)

    add_sweep_parser(sub)
    add_batch_parser(sub)

    r = sub.add_parser("robots", help="list the robots armswarm can load")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=_cmd_robots)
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

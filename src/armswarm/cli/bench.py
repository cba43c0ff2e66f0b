"""``armswarm bench paper`` (the seed paper's Tables 3-5) and ``armswarm bench ik`` (IK against peers)."""

from __future__ import annotations

import argparse
import json

from ..optim import METHODS
from .common import EXIT_OK, add_output_args, show_progress, swarm_tol_arg


def run_paper(args: argparse.Namespace) -> int:
    from ..bench import paper

    progress = show_progress(args)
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


def run_ik(args: argparse.Namespace) -> int:
    from ..bench import ik

    rows = ik.run(args.robot, args.scene, args.targets, tol=args.tol, swarm_tol=args.swarm_tol, seed=args.seed,
                  methods=args.methods, progress=show_progress(args))
    paths = ik.write_outputs(rows, args.out)
    summary = ik.summarise(rows)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.targets} targets, {args.robot} in {args.scene}, tol {args.tol} (position)\n")
        print(ik.markdown(summary))
        print("\nwritten: " + ", ".join(str(p) for p in paths.values()))
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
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
    add_output_args(bp)
    bp.set_defaults(func=run_paper)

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
    add_output_args(bi)
    bi.set_defaults(func=run_ik)

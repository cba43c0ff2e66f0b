"""``armswarm bench paper`` (the seed paper's Tables 3-5) and ``armswarm bench ik`` (IK against peers)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..bench.ik import ALL_SYSTEMS, SYSTEMS
from ..clutter import FAMILIES
from ..optim import METHODS
from .common import EXIT_OK, add_output_args, positive_int, seed_int, show_progress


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

    systems = ik.available_systems(args.systems)
    rows = ik.run(args.robot, args.families, args.targets, args.mode, args.tol, args.rot_tol, systems, args.seed,
                  variants=args.variants, cache_dir=Path(args.out) / "targets", progress=show_progress(args))
    stem = f"ik_{Path(args.robot).stem}_{args.mode}"
    title = (f"{args.robot}, {args.mode} goals, {args.targets} targets per family, tol {args.tol:g}"
             + (f", rot_tol {args.rot_tol:g}" if args.mode == "pose" else ""))
    paths = ik.write_outputs(rows, args.out, stem, title)
    if args.json:
        print(json.dumps({"summary": ik.summarise(rows), **{k: str(v) for k, v in paths.items()}}))
    else:
        print(paths["md"].read_text())
        print("written: " + ", ".join(str(p) for p in paths.values()))
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
    b = sub.add_parser("bench", help="benchmarks").add_subparsers(dest="bench", required=True)
    bp = b.add_parser("paper", help="regenerate the seed paper's Tables 3-5",
                      description="Five methods x three scenes x RUNS seeded runs, with the paper's numbers beside "
                                  "ours and scipy's vectorised DE as a peer.")
    bp.add_argument("--runs", type=positive_int, default=10, help="seeded runs per method and scene (>= 1)")
    bp.add_argument("--seed", type=seed_int, default=0)
    bp.add_argument("--methods", nargs="+", default=[*METHODS, "de-best"], choices=[*METHODS, "de-best"],
                    help="methods to run (de-best: DE with the best member as I_r1, not in the paper)")
    bp.add_argument("--no-peer", action="store_true", help="skip the scipy DE peer")
    bp.add_argument("--speed", action="store_true",
                    help="also time plan() with its defaults in the two-obstacle scene against scipy DE (RUNS "
                         "runs per method): the speed table of BENCHMARKS.md")
    bp.add_argument("--out", default="bench-out", help="folder for CSV, JSON, Markdown and PNG")
    add_output_args(bp)
    bp.set_defaults(func=run_paper)

    bi = b.add_parser("ik", help="collision-free IK in cluttered scenes against peers",
                      description="Targets are tips (position mode) or poses (pose mode) of random configurations "
                                  "free on the exact geometry with the tip in each clutter family's target region; "
                                  "armswarm and its peers solve every target, interleaved; every claimed success is "
                                  "re-checked by an independent exact-geometry model.")
    bi.add_argument("--robot", default="panda", help="named robot (see: armswarm robots) or a URDF path")
    bi.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    bi.add_argument("--mode", default="position", choices=("position", "pose"))
    bi.add_argument("--targets", type=positive_int, default=50, help="targets per family")
    bi.add_argument("--variants", type=int, default=5, help="seeded scene variants per family (0: canonical)")
    bi.add_argument("--tol", type=float, default=1e-3, help="position tolerance (m)")
    bi.add_argument("--rot-tol", type=float, default=0.01, help="orientation tolerance in pose mode (rad)")
    bi.add_argument("--seed", type=seed_int, default=0)
    bi.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=ALL_SYSTEMS,
                    help="armswarm (defaults), armswarm-swarm (strategy=swarm) and peers; peers that are not "
                         "installed are left out")
    bi.add_argument("--out", default="bench-out", help="folder for CSV, Markdown and PNG")
    add_output_args(bi)
    bi.set_defaults(func=run_ik)

"""``armswarm bench paper`` (the seed paper's Tables 3-5), ``armswarm bench ik`` (IK against peers) and
``armswarm bench mbm`` (MotionBenchMaker paths against peers)."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from ..bench.ik import ALL_SYSTEMS, SYSTEMS
from ..bench.mbm import ALIASES as MBM_ALIASES
from ..bench.mbm import SCENARIOS as MBM_SCENARIOS
from ..bench.mbm import SYSTEMS as MBM_SYSTEMS
from ..clutter import FAMILIES
from ..errors import InvalidInputError
from ..optim import METHODS
from .common import EXIT_OK, add_output_args, json_ready, positive_int, seed_int, show_progress


def output_folder(path: str) -> Path:
    """``--out`` of a benchmark: a folder, made now and checked writable, before the work (never ``-``, a
    file or a device such as /dev/null)."""
    if path == "-":
        raise InvalidInputError("--out -: a benchmark writes several files (CSV, Markdown, PNG); give a folder")
    out_dir = Path(path)
    if out_dir.exists() and not out_dir.is_dir():
        raise InvalidInputError(f"--out {out_dir} is {'a file' if out_dir.is_file() else 'not a folder'}; a "
                                "benchmark writes several files there: give a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError(f"--out {out_dir} cannot be created: {exc.strerror or exc}") from None
    if not os.access(out_dir, os.W_OK):
        raise InvalidInputError(f"--out {out_dir} cannot be written (permission denied)")
    return out_dir


def run_paper(args: argparse.Namespace) -> int:
    from ..bench import paper

    output_folder(args.out)  # before the work: a folder that cannot be made fails now, not after the run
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

    output_folder(args.out)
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


def comma_list(choices: tuple[str, ...], what: str, aliases: dict[str, str] | None = None):
    """An argparse type: a comma-separated list of ``choices`` (``aliases`` map other names onto them)."""
    aliases = aliases or {}

    def parse(text: str) -> list[str]:
        items = [s.strip() for s in text.split(",") if s.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of {what}, got {text!r}")
        for item in items:
            if item not in choices and item not in aliases:
                raise argparse.ArgumentTypeError(f"unknown {what} {item!r}; choose from {', '.join(choices)}")
        return list(dict.fromkeys(aliases.get(item, item) for item in items))

    return parse


def run_mbm(args: argparse.Namespace) -> int:
    from ..bench import mbm

    out_dir = output_folder(args.out)
    problems = mbm.load_problems(args.problems, args.scenarios, args.per_scenario)
    left_out: dict[str, str] = {}
    rows = mbm.run(problems, args.systems, seed=args.seed, progress=show_progress(args), left_out=left_out)
    title = f"MotionBenchMaker, {len(problems)} problems ({', '.join(args.scenarios)}), seed {args.seed}"
    paths = mbm.write_outputs(rows, out_dir, left_out, title=title)
    if args.json:
        print(json.dumps(json_ready({"summary": mbm.summarise(rows), "left_out": left_out,
                                     **{k: str(v) for k, v in paths.items()}})))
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

    bm = b.add_parser("mbm", help="MotionBenchMaker path problems (Panda) against OMPL, roboplan and VAMP",
                      description="MotionBenchMaker problems (robowflex Panda, joint-space goals): armswarm's plan() "
                                  "with its defaults, the same on the goal's hand pose, with OMPL's RRTConnect, "
                                  "roboplan and VAMP, interleaved problem by problem; every returned path re-checked "
                                  "by an independent exact-mesh model (0.5 degree per joint between samples). Peers "
                                  "that are not installed are left out, said on stderr.")
    bm.add_argument("--problems", default=None, metavar="PATH",
                    help="problems.tar.bz2 or a folder of <scenario>_panda/ folders (default: $ARMSWARM_MBM, else "
                         "../shared/mbm beside the repository)")
    bm.add_argument("--scenarios", type=comma_list(MBM_SCENARIOS, "scenario"), default=list(MBM_SCENARIOS),
                    help=f"comma-separated (default: {','.join(MBM_SCENARIOS)})")
    bm.add_argument("--per-scenario", type=positive_int, default=None, metavar="N",
                    help="problems 1..N of each scenario (default: all)")
    bm.add_argument("--systems", type=comma_list(MBM_SYSTEMS, "system", MBM_ALIASES), default=list(MBM_SYSTEMS),
                    help=f"comma-separated (default: {','.join(MBM_SYSTEMS)}; 'ompl' = armswarm-ompl)")
    bm.add_argument("--seed", type=seed_int, default=0)
    bm.add_argument("--out", default="bench-out", help="folder for mbm.csv, mbm.md and mbm_times.png")
    add_output_args(bm)
    bm.set_defaults(func=run_mbm)

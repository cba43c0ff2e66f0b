"""``armswarm robots``: what can be loaded here, and why not."""

from __future__ import annotations

import argparse
import json

from ..library import load_robot, robot_catalogue
from ..wording import plural
from .common import EXIT_OK


def run(args: argparse.Namespace) -> int:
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
            extra = (f"; {plural(len(row['dropped_self_pairs']), 'self-collision pair')} dropped (in contact at "
                     "neutral, no SRDF)"
                     if row["dropped_self_pairs"] else "")
            print(f"{row['name']:11s} nq={row['nq']} tip={row['tip']} reach={row['reach']:.3g}  {row['note']}{extra}")
        else:
            print(f"{row['name']:11s} unavailable: {row['source']}  ({row['note']})")
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("robots", help="list the robots armswarm can load")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=run)

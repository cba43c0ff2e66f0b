"""A Panda reaches into the lower compartment of a shelf; writes an HTML animation of the plan.

    python examples/panda_shelf.py [--out out/panda_shelf.html] [--seed 0]

Needs the ``robots`` extra (example-robot-data). The swarm searches on convex hulls of the Panda's
meshes; the answer is verified on the exact meshes, and the start -> goal path is certified.
"""

from __future__ import annotations

import argparse

import numpy as np

import armswarm as aw
from armswarm.checks import html_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/panda_shelf.html", help="the page (.html is added to a name without it)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    robot = aw.load_robot("panda")
    scene = aw.load_scene("shelf")
    goal = np.array([0.6, 0.1, 0.25])  # inside the lower compartment, below the board at z = 0.4
    out = html_path(args.out, "--out")  # checked before the work
    plan = aw.plan(robot, goal, scene, start="default", tol=1e-3, seed=args.seed)  # the SRDF's "default" state
    print(plan.summary())
    print("wrote", plan.save_html(out))


if __name__ == "__main__":
    main()

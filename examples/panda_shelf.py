"""A Panda reaches into the lower compartment of a shelf; writes an HTML animation of the plan.

    python examples/panda_shelf.py [--out out/panda_shelf.html] [--seed 0]

Needs the ``robots`` extra (example-robot-data). The swarm searches on convex hulls of the Panda's
meshes; the answer is verified on the exact meshes, and the start -> goal path is certified.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import armswarm as aw


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/panda_shelf.html")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    robot = aw.load_robot("panda")
    scene = aw.load_scene("shelf")
    goal = np.array([0.6, 0.1, 0.25])  # inside the lower compartment, below the board at z = 0.4
    start = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])  # Franka's "ready" pose
    plan = aw.plan(robot, goal, scene, start=start, tol=1e-3, seed=args.seed)
    print(plan.summary())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    print("wrote", plan.save_html(args.out))


if __name__ == "__main__":
    main()

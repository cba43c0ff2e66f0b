"""Draw the clutter families (canonical and one seeded variant each) with their target regions and three
target configurations of the Panda (joint origins as a polyline): docs/clutter/families.png.

    python examples/clutter_families_plot.py docs/clutter/families.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import armswarm as aw  # noqa: E402
from armswarm.bench.clutter_targets import sample_targets  # noqa: E402
from armswarm.clutter import FAMILIES, clutter_scene  # noqa: E402


def faces(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
    return [v[f] for f in ([0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 3, 7, 4])]


def main(out: str = "families.png") -> None:
    robot = aw.load_robot("panda")
    fig = plt.figure(figsize=(20, 8))
    cases = [(f, None) for f in FAMILIES] + [(f, 3) for f in FAMILIES]
    for k, (family, seed) in enumerate(cases):
        scene = clutter_scene(family, seed)
        ax = fig.add_subplot(2, 5, k + 1, projection="3d")
        for ob in scene.obstacles[1:]:  # the table is left out
            ax.add_collection3d(Poly3DCollection(faces(*ob.bounds()), alpha=0.25, facecolor="tab:blue",
                                                 edgecolor="k", linewidths=0.3))
        ax.add_collection3d(Poly3DCollection(faces(scene.region.lo, scene.region.hi), alpha=0.15,
                                             facecolor="tab:red", edgecolor="r"))
        for q in sample_targets(robot, scene, 3, 0).Q:
            p = robot.link_positions(q)
            ax.plot(p[:, 0], p[:, 1], p[:, 2], "g-o", ms=2)
        ax.set_xlim(-0.1, 0.9)
        ax.set_ylim(-0.5, 0.5)
        ax.set_zlim(0, 1.0)
        ax.set_title(scene.name)
        ax.view_init(20, -60)
    fig.tight_layout()
    fig.savefig(out, dpi=70)


if __name__ == "__main__":
    main(*sys.argv[1:])

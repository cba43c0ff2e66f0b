"""How often the convex hulls (the default search geometry of mesh robots) call a configuration colliding
that the exact meshes leave free, for BENCHMARKS.md (issue #24): every bundled robot, with its SRDF's
self-collision pairs and without them (all non-adjacent pairs kept, those in contact at the reference
configuration dropped), on uniform configurations in the joint limits, no obstacles.

A plan no longer refuses such a configuration: a start or joint goal that collides in the hulls only
switches the search to the exact geometry (``Plan.message`` says so); this table says how often that
happens to a random configuration.
"""

from __future__ import annotations

import time

import numpy as np

from ..library import CATALOGUE, example_robot_data_dir, load_robot
from ..robot import Robot

SAMPLES = 2000


def _without_srdf(name: str) -> Robot | None:
    """The named robot loaded from its URDF alone (no SRDF), or None when it has no SRDF or is not installed."""
    entry = CATALOGUE[name]
    if entry.srdf is None:
        return None
    if entry.external:
        share = example_robot_data_dir()
        if share is None:
            return None
        return Robot.from_urdf(share / "robots" / entry.urdf, tip=entry.tip, package_dirs=[share.parent],
                               locked_joints=entry.locked or None)
    from ..library import robot_path

    return Robot.from_urdf(robot_path(name), tip=entry.tip, locked_joints=entry.locked or None)


def run(samples: int = SAMPLES, seed: int = 0) -> list[dict]:
    """One row per (robot, SRDF or not) with meshes: the fractions of ``samples`` uniform configurations that
    collide exactly, in the hulls, and in the hulls only."""
    rows = []
    for name, entry in CATALOGUE.items():
        if entry.external and example_robot_data_dir() is None:
            continue
        for with_srdf in (True, False):
            robot = load_robot(name) if with_srdf else _without_srdf(name)
            if robot is None or not robot.has_meshes or (with_srdf and entry.srdf is None):
                continue
            Q = np.random.default_rng(seed).uniform(robot.lower, robot.upper, (samples, robot.nq))
            started = time.perf_counter()
            exact = np.asarray(robot.in_collision(Q))
            hulls = np.asarray(robot.convex_hulls.in_collision(Q))
            rows.append({"robot": name, "srdf": with_srdf, "samples": samples, "exact": float(exact.mean()),
                         "hulls": float(hulls.mean()), "hulls_only": float((hulls & ~exact).mean()),
                         "meshes_only": float((exact & ~hulls).mean()), "time_s": time.perf_counter() - started})
    return rows


def markdown(rows: list[dict]) -> str:
    """The table for BENCHMARKS.md."""
    lines = ["| robot | self-collision pairs | colliding (meshes) | colliding (hulls) | hulls only | meshes only |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        pairs = "SRDF's" if r["srdf"] else "no SRDF (non-adjacent, minus those touching at rest)"
        lines.append(f"| {r['robot']} | {pairs} | {100 * r['exact']:.1f}% | {100 * r['hulls']:.1f}% | "
                     f"{100 * r['hulls_only']:.1f}% | {100 * r['meshes_only']:.1f}% |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown(run()))

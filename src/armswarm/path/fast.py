"""Paths on the fast model: the compiled RRT-Connect of :mod:`armswarm.fast.planning`, proven as it plans.

:func:`fast_path` is the first thing the default path planner tries: when the robot has a fast model
(``robot.fast_arm``) and the start and goal configuration are free in it, it returns a path whose
every segment the fast model proved collision-free on the exact geometry (its bodies contain the
robot's). It returns None where the fast model cannot help (no fast model, a start or goal closer to
an obstacle than the model's convex hulls allow, no path within the iterations), and the sampled
planner (:func:`~armswarm.path.rrt.plan_path` on coal) takes over.
"""

from __future__ import annotations

import numpy as np

from ..wording import plural
from .motion import MotionChecker
from .rrt import PathResult, path_length

# The compiled planner's iterations per iteration of the sampled planner's budget (``path_max_iter``):
# its iterations are about a thousand times cheaper.
FAST_ITERATIONS_PER_ITERATION = 10


def fast_path(motion: MotionChecker, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
              max_iter: int) -> PathResult | None:
    """A proven path start -> goal (nq,) on the fast model of ``motion``'s world, or None (module docstring)."""
    fast = motion.world.fast
    if fast is None:
        return None
    seed = int(rng.integers(1, 2**63))
    found = fast.plan(start, goal, seed, max_iter=FAST_ITERATIONS_PER_ITERATION * max(1, max_iter))
    if not found.found:
        return None
    path = found.path
    if len(path) == 2 and found.iterations == 0:
        return PathResult(path, "straight", path_length(path), path_length(path), 0, found.time_s,
                          "the straight joint-space segment is proven collision-free", certified=True, fast=True)
    return PathResult(path, "rrt-connect", found.raw_length, path_length(path), found.iterations, found.time_s,
                      f"RRT-Connect on the fast model after {plural(found.iterations, 'iteration')}, "
                      f"{len(path)} waypoints after shortcutting, every segment proven", certified=True, fast=True)

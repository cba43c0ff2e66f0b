"""Motion validity: is the straight joint-space segment between two configurations collision-free?

A joint step ``dq`` moves any point of the arm by at most ``sum_j |dq_j| * r_j`` (the robot's
:attr:`~armswarm.Robot.motion_radii`), whatever the configuration. :class:`MotionChecker` binds a
collision world and a workspace resolution once and uses this bound twice:

* :meth:`MotionChecker.segment_free` (the planner's fast check) samples a straight segment so that
  consecutive samples are at most ``resolution`` apart in the workspace and tests them with one
  batched ``any_in_collision`` call in the same world with a security margin of ``resolution / 2``
  (a point that enters an obstacle between two samples was within half a step of it at one of
  them, so nothing slips through; near-contacts closer than the margin count as collisions). The
  samples go in bisection order and the batch stops at the first collision, so a blocked segment
  costs a few samples, not all of them;
* :meth:`MotionChecker.certify` (the final check, before ``success``) is exact up to the geometry
  models: a segment from ``a`` to ``b`` is free when ``clearance(a) + clearance(b) > 2 * bound(a, b)``
  (every point moves at most ``bound``, and two links at most ``2 * bound`` relative to each other);
  otherwise it is split in two until that holds, a sample collides, or it gets finer than ``1e-9``
  of the reach (then it is reported as not free).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..collision import CollisionWorld

# Workspace distance between samples of the fast segment check, as a fraction of the reach.
RESOLUTION_PER_REACH = 0.005


def motion_bound(radii: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest workspace displacement of any arm point between configurations ``a`` and ``b`` (rows)."""
    return np.abs(np.asarray(b) - np.asarray(a)) @ radii


@functools.lru_cache(maxsize=256)
def _bisection_order(n: int) -> np.ndarray:
    """0..n as floats, the end points first, then the midpoints of ever finer halvings: inner
    indices sorted by their lowest set bit, largest first (each index once; read-only, cached)."""
    inner = np.arange(1, n, dtype=np.int64)
    order = np.concatenate([[n, 0], inner[np.lexsort((inner, -(inner & -inner)))]]).astype(float)
    order.setflags(write=False)
    return order


class MotionChecker:
    """Straight-segment checks in one collision world (module docstring).

    Args:
        world: the robot (its search geometry) bound to the scene.
        resolution: workspace distance between samples of :meth:`segment_free` (length unit);
            default :data:`RESOLUTION_PER_REACH` x the reach.

    Attributes:
        radii: the robot's motion radii; fast_world: ``world`` with the margin ``resolution / 2``.
    """

    def __init__(self, world: CollisionWorld, resolution: float | None = None):
        self.world = world
        self.robot = world.robot
        self.radii = self.robot.motion_radii
        self.resolution = RESOLUTION_PER_REACH * self.robot.reach if resolution is None else float(resolution)
        self.fast_world = world.with_margin(0.5 * self.resolution)

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Fast check of the straight segment a -> b (samples at most ``resolution`` apart)."""
        n = max(1, math.ceil(float(motion_bound(self.radii, a, b)) / self.resolution))
        s = _bisection_order(n)[:, None] / n
        return not self.fast_world.any_in_collision(a + s * (b - a))

    def certify(self, path: np.ndarray, *, max_samples: int = 200_000) -> tuple[bool, int]:
        """Certify every straight segment of ``path`` collision-free by clearance (module docstring).

        Returns (free, number of clearance samples used). ``free`` is False when a sample collides,
        when a gap cannot be closed above ``1e-9 * reach``, or when ``max_samples`` is exceeded.
        """
        world, radii = self.world, self.radii
        tiny = 1e-9 * self.robot.reach
        points = np.asarray(path, dtype=float)
        clear = world.clearance(points)
        used = len(points)
        if np.any(clear <= 0):
            return False, used
        # Work list of intervals (a, b, clearance a, clearance b), refined level by level in batches.
        A, B, cA, cB = points[:-1], points[1:], clear[:-1], clear[1:]
        while len(A):
            bound = motion_bound(radii, A, B)
            open_ = cA + cB <= 2.0 * bound
            if not open_.any():
                return True, used
            A, B, cA, cB, bound = A[open_], B[open_], cA[open_], cB[open_], bound[open_]
            if np.any(bound < tiny) or used + len(A) > max_samples:
                return False, used
            M = 0.5 * (A + B)
            cM = world.clearance(M)
            used += len(M)
            if np.any(cM <= 0):
                return False, used
            A, B = np.concatenate([A, M]), np.concatenate([M, B])
            cA, cB = np.concatenate([cA, cM]), np.concatenate([cM, cB])
        return True, used

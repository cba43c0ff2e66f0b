"""Motion validity: is the straight joint-space segment between two configurations collision-free?

A joint step ``dq`` moves any point of the arm by at most ``sum_j |dq_j| * r_j`` (the robot's
:attr:`~armswarm.Robot.motion_radii`), whatever the configuration. :class:`MotionChecker` binds a
collision world once and answers two questions:

* :meth:`MotionChecker.segment_free`, the planner's check, is *sampled*: points at most
  :data:`STEP_RAD` apart on every joint (the tree's short edges, :meth:`MotionChecker.free_prefix`)
  and, for long segments (straight lines and shortcuts, which tend to graze obstacles),
  :data:`SAMPLE_BOUND_PER_REACH` x the reach apart in motion bound, tested in bisection order (end
  points, midpoint, quarter points...) in one batched call that stops at the first collision, in
  the world with a small security margin (``resolution / 2``), so that planned paths keep a little
  clearance. A segment
  that ends at a configuration already closer than the margin to something (a goal deep in a
  shelf, a start against a wall) is tested without the margin. This is what sampling-based
  planners do (OMPL, MoveIt): cheap, and a collision between samples is possible;
* :meth:`MotionChecker.certify`, the final check before ``success``, is a *proof*. A configuration
  free in the world with security margin ``m`` keeps every link farther than ``m`` from every
  obstacle (``2 m`` from every other link), so no motion of bound below ``m`` from it can collide.
  Each point gets the largest rung of a ladder of margins at which it is free (the coarsest
  :data:`COARSE_MARGIN_PER_REACH` x the reach, halving down to ``resolution / 2``: one batched
  collision call per rung, for the points still unplaced; below the last rung, half its exact
  clearance). A piece of segment whose end points' rungs add up to more than its motion bound
  cannot collide; otherwise it is cut and the parts are judged the same way, a level at a time in
  one batch, until every piece is proven, a point collides, or a piece gets shorter than ``1e-9``
  of the reach (then the segment is reported as not proven). Links fixed to the world (a base on
  a table) get no margin against obstacles: they never move.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..collision import CollisionWorld

# Twice the planning margin and the finest rung of the proof, as a fraction of the reach.
RESOLUTION_PER_REACH = 0.005
# Coarsest rung of the proof's ladder, as a fraction of the reach.
COARSE_MARGIN_PER_REACH = 1.0 / 16
# Largest joint step between the samples of the planner's segment check (rad, or length unit for
# prismatic joints), and largest motion bound between them, as a fraction of the reach.
STEP_RAD = 0.05
SAMPLE_BOUND_PER_REACH = 1.0 / 50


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
        resolution: twice the planning margin and the proof's finest rung (length unit); default
            :data:`RESOLUTION_PER_REACH` x the reach.
        step_rad: largest joint step between samples of :meth:`segment_free`; default :data:`STEP_RAD`.

    Attributes:
        radii: the robot's motion radii; margins: the proof's ladder of margins, coarsest first.
    """

    def __init__(self, world: CollisionWorld, resolution: float | None = None, step_rad: float | None = None):
        self.world = world
        self.robot = world.robot
        self.radii = self.robot.motion_radii
        reach = self.robot.reach
        self.resolution = RESOLUTION_PER_REACH * reach if resolution is None else float(resolution)
        self.step_rad = STEP_RAD if step_rad is None else float(step_rad)
        self.sample_bound = SAMPLE_BOUND_PER_REACH * reach * self.step_rad / STEP_RAD
        finest = 0.5 * self.resolution
        margins = [finest]
        while margins[-1] * 2 < COARSE_MARGIN_PER_REACH * reach:
            margins.append(margins[-1] * 2)
        self.margins = np.array(margins[::-1])
        self._rung_worlds: dict[int, CollisionWorld] = {}
        model = self.robot.model
        self._to_pinocchio = self.robot.to_pinocchio if model.nq != model.nv else np.asarray
        self._tiny = 1e-9 * reach

    def _rung(self, k: int) -> CollisionWorld:
        """The world with the margin of rung k (the robot's cached world, looked up on first use)."""
        world = self._rung_worlds.get(k)
        if world is None:
            world = self._rung_worlds[k] = self.world.with_margin(self.world.margin + float(self.margins[k]))
        return world

    @property
    def planning_world(self) -> CollisionWorld:
        """The world with the planning margin (the finest rung)."""
        return self._rung(len(self.margins) - 1)

    # ----------------------------------------------------------------- sampled (planning)
    def samples_between(self, a: np.ndarray, b: np.ndarray, fine: bool = False) -> int:
        """How many steps the sampled check cuts the segment a -> b into (>= 1): at most ``step_rad``
        on every joint, and with ``fine`` at most ``sample_bound`` of motion bound."""
        d = np.abs(b - a)
        n = max(1, math.ceil(float(d.max()) / self.step_rad))
        return max(n, math.ceil(float(d @ self.radii) / self.sample_bound)) if fine else n

    def in_margin(self, q: np.ndarray) -> bool:
        """True when ``q`` is closer than the planning margin to an obstacle (or another link)."""
        return bool(self.planning_world.collide(self._to_pinocchio(np.asarray(q, dtype=float)[None]))[0])

    def segment_free(self, a: np.ndarray, b: np.ndarray, *, margin: bool | None = None, fine: bool = True) -> bool:
        """Sampled check of the straight segment a -> b (module docstring). ``margin``: test in the
        margin world (True), without (False), or decide from the end points (None); ``fine``: also
        bound the motion between samples (long segments, shortcuts), else only the joint step."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = self.samples_between(a, b, fine)
        s = _bisection_order(n)[:, None] / n
        if margin is None:
            margin = not (self.in_margin(a) or self.in_margin(b))
        world = self.planning_world if margin else self.world
        return not world.collide_any(self._to_pinocchio(a + s * (b - a)))

    def free_prefix(self, a: np.ndarray, b: np.ndarray, *, margin: bool = True) -> np.ndarray:
        """The samples of the segment a -> b (a excluded, at most ``step_rad`` apart, in order) up to
        the first that collides: the part of the way that is free, (k, nq), k = 0 when the first
        step is blocked. ``margin`` as in :meth:`segment_free` (True: the margin world)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = self.samples_between(a, b)
        samples = a + (np.arange(1, n + 1) / n)[:, None] * (b - a)
        world = self.planning_world if margin else self.world
        hit = world.collide(self._to_pinocchio(samples))
        return samples[: int(np.argmax(hit)) if hit.any() else n]

    # ----------------------------------------------------------------- proven (certification)
    def rung_of(self, Q: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
        """Each configuration's rung: no motion of smaller bound from it collides. The largest margin
        of the ladder at which it is free; below the finest, half its exact clearance (link-link
        pairs move relative to each other at twice the bound); -1 where it collides. ``Q``: (S, nq),
        finite and inside the limits (unchecked). ``hint``: (S,) a guess of each rung (its
        neighbours' on a segment): the ladder is climbed from there, up while free, down while not,
        which takes two collision checks when the guess is right instead of one per rung above it."""
        Qp = self._to_pinocchio(np.asarray(Q, dtype=float))
        margins, rungs = self.margins, len(self.margins)
        start = np.zeros(len(Qp), dtype=np.intp) if hint is None else \
            np.clip(np.searchsorted(-margins, -np.asarray(hint, dtype=float)), 0, rungs - 1)
        best = np.full(len(Qp), rungs, dtype=np.intp)  # the free rung found so far (rungs = none yet)
        lowest_hit = np.full(len(Qp), -1, dtype=np.intp)  # the coarsest rung found to collide so far
        at = start.copy()
        todo = np.arange(len(Qp))
        while len(todo):
            hit = np.empty(len(todo), dtype=bool)
            for k in np.unique(at[todo]):
                sel = at[todo] == k
                hit[sel] = self._rung(k).collide(Qp[todo[sel]])
            idx = todo
            free = ~hit
            best[idx[free]] = np.minimum(best[idx[free]], at[idx[free]])
            lowest_hit[idx[hit]] = np.maximum(lowest_hit[idx[hit]], at[idx[hit]])
            # free: climb (a coarser rung) unless the one above is known to collide or this is the top
            up = free & (at[idx] > 0) & (lowest_hit[idx] < at[idx] - 1)
            down = hit & (at[idx] < rungs - 1) & (best[idx] == rungs)  # colliding and nothing free yet
            at[idx[up]] -= 1
            at[idx[down]] += 1
            todo = idx[up | down]
        out = np.where(best < rungs, margins[np.minimum(best, rungs - 1)], 0.0)
        below = np.flatnonzero(best == rungs)  # collides at the finest rung: exact clearance decides
        if len(below):
            clearance = self.world.distance(Qp[below])
            out[below] = np.where(clearance > 0, 0.5 * clearance, -1.0)
        return out

    def prove(self, A: np.ndarray, B: np.ndarray, *, max_points: int = 200_000) -> tuple[np.ndarray, int]:
        """Prove straight segments A[i] -> B[i] collision-free (module docstring): ((K,) bool, points
        tested). A segment is not proven when a point collides, a piece gets shorter than ``1e-9``
        of the reach, or more than ``max_points`` points were needed."""
        A, B = np.atleast_2d(np.asarray(A, dtype=float)), np.atleast_2d(np.asarray(B, dtype=float))
        K = len(A)
        ends = self.rung_of(np.concatenate([A, B]))
        used = 2 * K
        proven = (ends[:K] >= 0) & (ends[K:] >= 0)
        owner = np.arange(K)  # the segment each piece belongs to
        lo, hi, r_lo, r_hi = A, B, ends[:K], ends[K:]
        while len(owner):
            bound = motion_bound(self.radii, lo, hi)
            keep = (r_lo + r_hi <= bound) & proven[owner]  # the pieces still open
            lo, hi, r_lo, r_hi, bound, owner = lo[keep], hi[keep], r_lo[keep], r_hi[keep], bound[keep], owner[keep]
            proven[owner[bound < self._tiny]] = False  # a gap too narrow to resolve
            if used > max_points:
                proven[owner] = False
            keep = proven[owner]
            lo, hi, r_lo, r_hi, bound, owner = lo[keep], hi[keep], r_lo[keep], r_hi[keep], bound[keep], owner[keep]
            if not len(owner):
                break
            # a piece longer than the coarsest rung spans is cut evenly in one go, a shorter one halved
            parts = np.maximum(2, np.ceil(bound / (2 * self.margins[0]))).astype(np.intp)
            piece = np.repeat(np.arange(len(owner)), parts)  # new piece -> old piece
            j = np.arange(len(piece)) - np.repeat(np.cumsum(parts) - parts, parts)  # index within the old piece
            last = j == parts[piece] - 1
            new_lo = lo[piece] + (j / parts[piece])[:, None] * (hi[piece] - lo[piece])
            # the new points: the upper ends of all but the last part of each old piece
            upper = new_lo[1:][~last[:-1]]
            r_upper = self.rung_of(upper, hint=np.minimum(r_lo, r_hi)[piece[:-1][~last[:-1]]])
            used += len(upper)
            new_hi = np.empty_like(new_lo)
            new_hi[~last], new_hi[last] = upper, hi
            r_new_lo, r_new_hi = np.empty(len(piece)), np.empty(len(piece))
            r_new_lo[j == 0], r_new_lo[j > 0] = r_lo, r_upper
            r_new_hi[~last], r_new_hi[last] = r_upper, r_hi
            owner = owner[piece]
            proven[owner[r_new_hi < 0]] = False
            lo, hi, r_lo, r_hi = new_lo, new_hi, r_new_lo, r_new_hi
        return proven, used

    def certify(self, path: np.ndarray, *, max_points: int = 200_000) -> tuple[bool, int]:
        """Prove every straight segment of ``path`` collision-free: (all proven, points tested)."""
        points = np.asarray(path, dtype=float)
        if len(points) == 1:
            return bool(self.rung_of(points)[0] >= 0), 1
        proven, used = self.prove(points[:-1], points[1:], max_points=max_points)
        return bool(proven.all()), used

    def first_unproven(self, path: np.ndarray) -> int | None:
        """Index of the first segment of ``path`` that :meth:`prove` cannot prove, or None."""
        points = np.asarray(path, dtype=float)
        proven, _ = self.prove(points[:-1], points[1:])
        bad = np.flatnonzero(~proven)
        return int(bad[0]) if len(bad) else None

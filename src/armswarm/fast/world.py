"""The fast model bound to one scene: :class:`FastWorld`, the compiled twin of a collision world.

A :class:`FastWorld` is made from a :class:`~armswarm.collision.CollisionWorld` (``world.fast``): the
same robot, the same obstacle pieces (those the world kept within reach), the same ``padding`` and
self-collision setting, as arrays for :mod:`armswarm.fast.kernels`. It is *conservative*: every
clearance it reports is a lower bound on the exact geometry's (the robot's meshes and the obstacles),
so a configuration or a segment it calls free is free on the exact geometry; it may call colliding
what the exact geometry leaves free (its bodies are convex hulls, and a mesh obstacle is its hull),
and callers fall back to the exact world then.

Bodies fixed to the world (a base on a table) never move, so they are checked against the obstacles
once, on the exact geometry, when the fast world is made: ``blocked`` is True when they touch one
(then every configuration collides, as in the exact world).
"""

from __future__ import annotations

import functools
from typing import Any

import coal
import numpy as np

from ..obstacles import world_box
from . import kernels
from .geometry import ObstacleShape, UnsupportedGeometry, obstacle_of
from .model import FastArm

#: Clearances are reported up to this many times the reach (larger values are capped).
CAP_PER_REACH = 0.1
#: :meth:`FastWorld.free` computes clearances only up to this many times the reach (any positive will do).
FREE_CAP_PER_REACH = 1e-6
#: GJK on a body's hull refines its spheres' bound when that is below this many times the reach.
FINE_PER_REACH = 0.01
#: A proof gives up on a piece whose motion bound is below this many times the reach.
MIN_BOUND_PER_REACH = 1e-4
#: A proof of one segment evaluates at most this many points.
MAX_EVALS = 1024
#: Random shortcuts tried after the farthest-visible pass (each costs a proof; 8 make paths about 6%
#: shorter than none on MotionBenchMaker, 64 another 5% for five times the simplification's time).
SHORTCUT_ATTEMPTS = 8
#: The tip's step of the retreat chains (:mod:`armswarm.fast.planning`), as a fraction of the reach.
RETREAT_STEP_PER_REACH = 0.01
#: RRT-Connect's extension length, as a fraction of the joint box's diagonal.
STEP_PER_DIAGONAL = 0.1


def _obstacle_arrays(shapes: list[ObstacleShape]) -> tuple:
    """The kernels' obstacle arrays (:mod:`armswarm.fast.kernels`: rows, polytope vertices and faces)."""
    rows = np.zeros((len(shapes), kernels.OBS_WIDTH))
    if shapes:  # column by column: a few numpy calls for the whole scene
        rows[:, kernels.OBS_KIND] = [s.kind for s in shapes]
        rows[:, kernels.OBS_POS:kernels.OBS_POS + 3] = [s.translation for s in shapes]
        rows[:, kernels.OBS_ROT:kernels.OBS_ROT + 9] = np.reshape([s.rotation for s in shapes], (-1, 9))
        rows[:, kernels.OBS_SIZE:kernels.OBS_SIZE + 3] = [s.size[:3] for s in shapes]
        rows[:, kernels.OBS_ROUNDING] = [s.rounding for s in shapes]
        rows[:, kernels.OBS_BALL:kernels.OBS_BALL + 3] = [s.center for s in shapes]
        rows[:, kernels.OBS_BALL + 3] = [s.radius for s in shapes]
    polytopes = [s for s in shapes if len(s.vertices)]
    verts = np.concatenate([s.vertices for s in polytopes]).reshape(-1, 3) if polytopes else np.zeros((0, 3))
    vstart = np.zeros(len(shapes) + 1, dtype=np.int64)
    np.cumsum([len(s.vertices) for s in shapes], out=vstart[1:])
    faced = [s for s in shapes if len(s.offsets)]
    faces = np.concatenate([np.column_stack([s.normals.reshape(-1, 3), s.offsets]) for s in faced]).reshape(-1, 4) \
        if faced else np.zeros((0, 4))
    fstart = np.zeros(len(shapes) + 1, dtype=np.int64)
    np.cumsum([len(s.offsets) for s in shapes], out=fstart[1:])
    return rows, verts, vstart, faces, fstart


class FastWorld:
    """Conservative compiled collision queries for one robot in one scene (module docstring).

    Args:
        arm: the robot's :class:`FastArm`.
        world: the exact collision world (its obstacle pieces, padding and self-collision setting).

    Attributes:
        obs: the obstacle arrays the kernels take; cap, fine, min_bound: the kernels' lengths (module
        constants x the reach); blocked: a body fixed to the world touches an obstacle.
    """

    def __init__(self, arm: FastArm, world: Any):
        self.fast_arm = arm
        self.world = world
        shapes = [obstacle_of(shape, placement.rotation, placement.translation)
                  for _, _, shape, placement in world.pieces]
        self.obs = _obstacle_arrays(shapes)
        self.padding = float(world.padding)
        reach = arm.reach
        self.cap = CAP_PER_REACH * reach
        self.fine = FINE_PER_REACH * reach
        self.min_bound = MIN_BOUND_PER_REACH * reach
        self.max_evals = MAX_EVALS
        self.self_collision = bool(world.self_collision)
        self._arm = arm.arm if self.self_collision else _without_pairs(arm.arm)
        self.n_components = len(self._arm[6]) + len(self._arm[7])
        self.blocked = self._fixed_bodies_touch(world)

    @property
    def arm(self) -> tuple:
        """The arm tuple the kernels take (without the self pairs when self-collision is off)."""
        return self._arm

    def _fixed_bodies_touch(self, world: Any) -> bool:
        """True when a robot geometry fixed to the world collides with an obstacle: proven apart on the fast
        model (its hulls) where it can, else coal decides (once)."""
        if not len(self.fast_arm.fixed) or self.fixed_clearance > 0:
            return False
        request = coal.CollisionRequest()
        return any(coal.collide(shape, here, piece, there, request, coal.CollisionResult())
                   for _, shape, here, piece, there in self._fixed_pairs(0.0))

    def _fixed_pairs(self, gap: float) -> list[tuple[float, Any, Any, Any, Any]]:
        """(box distance, shape, transform, piece, transform) of each (fixed robot geometry, piece) pair whose
        world boxes come within ``gap``, nearest first."""
        world = self.world
        out = []
        for obj in world.robot.collision_model.geometryObjects:
            if obj.parentJoint != 0 or not len(world.pieces):
                continue
            lo, hi = world_box(obj.geometry, obj.placement.rotation, obj.placement.translation)
            boxes = world.piece_boxes
            apart = np.linalg.norm(np.maximum(np.maximum(boxes[:, 0] - hi, lo - boxes[:, 1]), 0.0), axis=1)
            here = coal.Transform3s(obj.placement.rotation, obj.placement.translation)
            for b in np.flatnonzero(apart <= gap):
                _, _, piece, placement = world.pieces[b]
                out.append((float(apart[b]), obj.geometry, here, piece,
                            coal.Transform3s(placement.rotation, placement.translation)))
        out.sort(key=lambda item: item[0])
        return out

    @functools.cached_property
    def fixed_clearance(self) -> float:
        """A lower bound on the distance of the robot's geometry fixed to the world (a base) to the obstacles
        (its hull's distance, within GJK's tolerance): constant, so the kernels leave it out; the clearances
        of whole configurations include it."""
        fixed = self.fast_arm.fixed
        if not len(fixed) or not len(self.obs[0]):
            return np.inf
        return float(kernels.fixed_clearance(self.fast_arm.arm, self.obs, fixed, np.inf))

    # ----------------------------------------------------------------- queries
    def clearances(self, Q: np.ndarray, cap: float | None = None) -> np.ndarray:
        """(S, nq) -> (S, n_components) lower bounds on each component's exact clearance, capped at
        ``cap`` (default: the world's)."""
        Q = np.ascontiguousarray(np.atleast_2d(np.asarray(Q, dtype=float)))
        cap = self.cap if cap is None else cap
        if self.blocked:
            return np.full((len(Q), self.n_components), -np.inf)
        if self.n_components == 0:
            return np.full((len(Q), 0), cap)
        return kernels.clearances(Q, self._arm, self.obs, cap, self.padding, self.fine)

    def clearance(self, Q: np.ndarray) -> np.ndarray:
        """(S, nq) -> (S,) a lower bound on the exact clearance of the moving geometry (capped at ``cap``;
        the padding subtracted; the geometry fixed to the world is checked once: ``blocked``)."""
        C = self.clearances(Q)
        return C.min(axis=1) if C.shape[1] else np.full(len(C), self.cap)

    def hull_clearance(self, Q: np.ndarray) -> np.ndarray:
        """(S, nq) -> (S,) the clearance of the robot's convex hulls (GJK run to convergence, no cap, on
        the pairs that can set it: :func:`~armswarm.fast.clearance.min_clearances`): a lower bound on the
        exact clearance, equal to the hulls' own within GJK's tolerance."""
        Q = np.ascontiguousarray(np.atleast_2d(np.asarray(Q, dtype=float)))
        if self.blocked:
            return np.full(len(Q), -np.inf)
        return np.minimum(self.moving_clearance(Q), self.fixed_clearance)

    def moving_clearance(self, Q: np.ndarray) -> np.ndarray:
        """(S, nq) -> (S,) :meth:`hull_clearance` of the links that move only (to the obstacles, less the
        padding, and to each other); inf for a robot with nothing that moves and can touch."""
        Q = np.ascontiguousarray(np.atleast_2d(np.asarray(Q, dtype=float)))
        if self.n_components == 0:
            return np.full(len(Q), np.inf)
        return kernels.min_clearances(Q, self._arm, self.obs, self.padding)

    def free(self, Q: np.ndarray) -> np.ndarray:
        """(S, nq) -> (S,) True where the fast model proves the configuration collision-free (each
        component computed only as far as positive: the cheapest question)."""
        C = self.clearances(Q, cap=FREE_CAP_PER_REACH * self.fast_arm.reach)
        return (C > 0).all(axis=1)

    def free_one(self, q: np.ndarray, cap: float) -> bool:
        """One configuration (nq,), unchecked: True when proven free (clearances computed up to ``cap``)."""
        if self.blocked:
            return False
        if self.n_components == 0:
            return True
        return bool(kernels.clearances(q.reshape(1, -1), self._arm, self.obs, cap, self.padding, self.fine).min() > 0)

    def prove(self, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, int]:
        """Prove straight segments A[i] -> B[i]: ((K,) bool, points evaluated)."""
        A = np.ascontiguousarray(np.atleast_2d(np.asarray(A, dtype=float)))
        B = np.ascontiguousarray(np.atleast_2d(np.asarray(B, dtype=float)))
        if self.blocked:
            return np.zeros(len(A), dtype=bool), 0
        if self.n_components == 0:
            return np.ones(len(A), dtype=bool), 0
        return kernels.prove_segments(A, B, self._arm, self.obs, self.cap, self.padding, self.fine,
                                      self.min_bound, self.max_evals)

    def plan(self, start: np.ndarray, goals: np.ndarray, seed: int, *, step: float | None = None,
             max_iter: int = 20_000, max_nodes: int = 50_000, shortcut_attempts: int = SHORTCUT_ATTEMPTS) -> FastPath:
        """A proven path from ``start`` to any of ``goals`` (G, nq): compiled RRT-Connect, then
        simplification (:mod:`armswarm.fast.planning`). ``step``: the extension length in joint
        space, default :data:`STEP_PER_DIAGONAL` x the joint box's diagonal."""
        import time

        from . import planning

        t0 = time.perf_counter()
        start = np.ascontiguousarray(start, dtype=float)
        goals = np.ascontiguousarray(np.atleast_2d(goals), dtype=float)
        robot = self.world.robot
        lower, upper = np.ascontiguousarray(robot.lower, dtype=float), np.ascontiguousarray(robot.upper, dtype=float)
        if step is None:
            step = STEP_PER_DIAGONAL * float(np.linalg.norm(upper - lower))
        if self.blocked:
            return FastPath(planning.START_BLOCKED, None, np.nan, 0, 0, time.perf_counter() - t0)
        state = np.array([_mixed_seed(seed)], dtype=np.uint64)
        args = (self._arm, self.obs, self.cap, self.padding, self.fine, self.min_bound, self.max_evals)
        status, found, clearances, raw_length, iterations, evals = planning.rrt_connect(
            start, goals, lower, upper, float(step), int(max_iter), int(max_nodes), state, self.fast_arm.planar,
            RETREAT_STEP_PER_REACH * self.fast_arm.reach, *args)
        if status != planning.FOUND:
            return FastPath(int(status), None, np.nan, int(iterations), int(evals), time.perf_counter() - t0)
        path, more = planning.simplify(found, clearances, int(shortcut_attempts), state, *args) if len(found) > 2 \
            else (found, 0)
        return FastPath(int(status), path, float(raw_length), int(iterations), int(evals + more),
                        time.perf_counter() - t0)

    def prove_arcs(self, arcs: np.ndarray) -> tuple[np.ndarray, int]:
        """Prove constant-acceleration arcs (K, 3, nq): (start, velocity, acceleration) per unit of a
        parameter t in [0, 1] (:func:`~armswarm.fast.kernels.prove_arc`): ((K,) bool, points evaluated)."""
        arcs = np.asarray(arcs, dtype=float).reshape(-1, 3, self.fast_arm.nq)
        if self.blocked:
            return np.zeros(len(arcs), dtype=bool), 0
        if self.n_components == 0:
            return np.ones(len(arcs), dtype=bool), 0
        Q0, V, ACC = (np.ascontiguousarray(arcs[:, k]) for k in range(3))
        return kernels.prove_arcs(Q0, V, ACC, self._arm, self.obs, self.cap, self.padding, self.fine,
                                  self.min_bound, self.max_evals)

    def certify(self, path: np.ndarray) -> bool:
        """True when every straight segment of ``path`` (K, nq) is proven collision-free."""
        points = np.atleast_2d(np.asarray(path, dtype=float))
        if len(points) == 1:
            return bool(self.free(points)[0])
        proven, _ = self.prove(points[:-1], points[1:])
        return bool(proven.all())


def _mixed_seed(seed: int) -> np.uint64:
    """A non-zero xorshift state from any integer seed (splitmix64's mix: nearby seeds, unrelated states)."""
    x = (int(seed) + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    x ^= x >> 31
    return np.uint64(x or 1)


class FastPath:
    """What :meth:`FastWorld.plan` found: a proven path (K, nq) or None, why not, and its cost."""

    def __init__(self, status: int, path: np.ndarray | None, raw_length: float, iterations: int, evaluations: int,
                 time_s: float):
        self.status, self.path, self.raw_length = status, path, raw_length
        self.iterations, self.evaluations, self.time_s = iterations, evaluations, time_s

    @property
    def found(self) -> bool:
        return self.path is not None


def _without_pairs(arm: tuple) -> tuple:
    """The arm tuple with no self-collision pairs (self_collision=False)."""
    moving = arm[6]
    return (*arm[:7], np.zeros((0, 2), dtype=np.int64), np.ascontiguousarray(arm[8][: len(moving)]), *arm[9:])


def fast_world_of(world: Any) -> FastWorld | None:
    """The :class:`FastWorld` of a collision world, or None when its robot has no fast model."""
    arm = world.robot.fast_arm
    if arm is None:
        return None
    try:
        return FastWorld(arm, world)
    except UnsupportedGeometry:
        return None

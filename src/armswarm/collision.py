"""A robot bound to one scene: the collision world that every collision question of a plan is asked of.

:class:`CollisionWorld` holds the robot's collision geometries and the scene's obstacles as one
Pinocchio ``GeometryModel`` with its collision pairs: every robot geometry against every obstacle,
plus the robot's self-collision pairs (see :func:`self_collision_pairs`) when ``self_collision`` is
on. It is built once per (robot, scene, self_collision, margin) and cached by the robot
(:meth:`Robot.collision_world <armswarm.Robot.collision_world>`); the objective, the polish and the
path code take it instead of the robot, the scene and the flags one by one.

Its queries come in two kinds: checked and batched (``in_collision``, ``any_in_collision``,
``clearance``, ``colliding_pairs``: joint coordinates of shape (S, nq) or (nq,), validated), and one
unchecked single-configuration call for inner loops (``collides``: a finite (nq,) float array inside
the limits, a few microseconds instead of ten). ``with_margin`` gives the same robot and scene with a
security margin, for conservative motion checks; ``with_padding`` one where a link must keep a
minimum clearance from every obstacle (self-collision pairs unchanged).

Batched collision checks run on a broad phase (coal's dynamic AABB tree, through Pinocchio's
``BroadPhaseManagerPool``) when every geometry's box has a volume: only pairs whose boxes overlap
reach the narrow phase, 4-6x quicker for a Panda among boxes (BENCHMARKS.md), with the same
answers (tests compare it with the exhaustive pair loop, with and without a margin: Pinocchio
inflates each box by half the largest security margin of its pairs). Pinocchio leaves geometry
whose box has no volume (a capsule of radius 0, a flat box) out of the tree, so such worlds, the
paper's segment arm among them, check every pair on a ``GeometryPool``.
"""

from __future__ import annotations

import os
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from .errors import InvalidInputError, SceneError
from .scene import Scene

# The most obstacle pieces (coal geometries) within the arm's reach a world is built with. Pinocchio's
# GeometryModel resizes an N x N table with every geometry added, so building N pieces costs O(N^3)
# time and O(N^2) memory: measured (planar5, 2 shared cores) 0.09 s for 500, 0.4 s for 1,000, 7 s for
# 2,000. Pieces beyond twice the arm's reach are left out first, in time linear in the scene's size.
MAX_OBSTACLE_PIECES = 2000
# Below this many configurations a second thread costs more to start than it saves (BENCHMARKS.md).
PARALLEL_MIN_BATCH = 16
# The free-configuration sample of a world (local solvers' seeds): this many uniform configurations
# are drawn, from a generator of this fixed seed, so that it is the same in every process.
FREE_SAMPLE_SIZE = 1024
FREE_SAMPLE_SEED = 0


def _boxes_have_volume(geometry: pin.GeometryModel) -> bool:
    """True when every geometry's local bounding box has a positive extent along each axis
    (computing the boxes, which coal's broad phase needs and does not always have)."""
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        shape.computeLocalAABB()
        box = shape.aabb_local
        if not np.all(np.asarray(box.max_) - np.asarray(box.min_) > 0):
            return False
    return True


def _distance_from_origin(shape: Any, placement: pin.SE3) -> float:
    """A lower bound on how far a coal shape at ``placement`` is from the world origin (its world box)."""
    shape.computeLocalAABB()
    box = shape.aabb_local
    lo, hi = np.asarray(box.min_), np.asarray(box.max_)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    world = corners @ np.asarray(placement.rotation).T + np.asarray(placement.translation)
    gap = np.maximum(0.0, np.maximum(world.min(axis=0), -world.max(axis=0)))
    return float(np.linalg.norm(gap))


def default_threads() -> int:
    """Threads for batched collision checks: ``ARMSWARM_COLLISION_THREADS`` if set, else 1.

    One thread is the default on purpose: OpenMP threads spin-wait for each other, and on a
    machine whose other cores are busy (parallel workers, other jobs) a two-thread check was
    measured 20-26x slower than one thread, while on an idle 2-core machine two threads gain
    only about 30% on the check (BENCHMARKS.md). Set the variable to the number of idle cores to
    take that gain.
    """
    value = os.environ.get("ARMSWARM_COLLISION_THREADS", "").strip()
    if not value:
        return 1
    try:
        threads = int(value)
    except ValueError:
        raise InvalidInputError(f"ARMSWARM_COLLISION_THREADS must be a whole number >= 1, got {value!r}") from None
    if threads < 1:
        raise InvalidInputError(f"ARMSWARM_COLLISION_THREADS must be a whole number >= 1, got {value!r}")
    return threads


def adjacent_joints(model: pin.Model, joint_a: int, joint_b: int) -> bool:
    """True when two joints carry geometry that touches by construction (same or parent/child)."""
    return joint_a == joint_b or model.parents[joint_a] == joint_b or model.parents[joint_b] == joint_a


def self_collision_pairs(
    model: pin.Model, geometry: pin.GeometryModel, reference: np.ndarray, srdf_path: str | None = None
) -> tuple[list[tuple[int, int]], list[tuple[str, str]]]:
    """Self-collision pairs: geometries on non-adjacent joints, minus SRDF-disabled pairs.

    Without an SRDF, pairs already in contact at ``reference`` (a Pinocchio configuration) are
    dropped as well (they would make every configuration collide) and returned as the second
    list, so the caller can say so.
    """
    candidate = pin.GeometryModel()
    for obj in geometry.geometryObjects:
        candidate.addGeometryObject(obj)
    n = geometry.ngeoms
    for a in range(n):
        for b in range(a + 1, n):
            ja, jb = geometry.geometryObjects[a].parentJoint, geometry.geometryObjects[b].parentJoint
            if not adjacent_joints(model, ja, jb):
                candidate.addCollisionPair(pin.CollisionPair(a, b))
    pairs = [(p.first, p.second) for p in candidate.collisionPairs]
    if srdf_path is not None:
        pin.removeCollisionPairs(model, candidate, srdf_path)
        return [(p.first, p.second) for p in candidate.collisionPairs], []
    return drop_touching_pairs(model, geometry, pairs, reference)


def drop_touching_pairs(
    model: pin.Model, geometry: pin.GeometryModel, pairs: list[tuple[int, int]], reference: np.ndarray
) -> tuple[list[tuple[int, int]], list[tuple[str, str]]]:
    """Split ``pairs`` into those apart at ``reference`` (kept) and the names of those in contact."""
    if not pairs:
        return [], []
    probe = pin.GeometryModel()
    for obj in geometry.geometryObjects:
        probe.addGeometryObject(obj)
    for a, b in pairs:
        probe.addCollisionPair(pin.CollisionPair(a, b))
    data, gdata = model.createData(), pin.GeometryData(probe)
    pin.computeCollisions(model, data, probe, gdata, reference, False)
    kept, dropped = [], []
    for k, (a, b) in enumerate(pairs):
        if gdata.collisionResults[k].isCollision():
            dropped.append((geometry.geometryObjects[a].name, geometry.geometryObjects[b].name))
        else:
            kept.append((a, b))
    return kept, dropped


class ArmModel(Protocol):
    """What a collision world needs of its robot (:class:`armswarm.Robot` provides it)."""

    workspace_radius: float
    model: pin.Model
    collision_model: pin.GeometryModel
    self_pair_indices: list[tuple[int, int]]
    lower: np.ndarray
    upper: np.ndarray

    def fk_pose(self, Q: Any) -> np.ndarray: ...

    def as_batch(self, Q: Any, what: str = "Q") -> tuple[np.ndarray, bool]: ...

    def to_pinocchio(self, Q: np.ndarray) -> np.ndarray: ...

    def collision_world(self, obstacles: Any = None, *, self_collision: bool = True,
                        margin: float = 0.0) -> CollisionWorld: ...


class CollisionWorld:
    """A robot's collision geometries plus a scene's obstacles, with batched and single queries.

    Args:
        robot: the arm (its model, collision geometry and self-collision pairs are read, never modified).
        scene: the obstacles, fixed in the world frame.
        self_collision: also check the robot's self-collision pairs.
        margin: report a link-obstacle pair as colliding when closer than this (length unit), and
            a link-link pair when closer than twice this (both links move); 0 = touching only.
            Links fixed to the world get no margin against obstacles (they never move).
        padding: a minimum clearance between every moving link and every obstacle (length unit),
            added to the margin of those link-obstacle pairs only: a configuration is free when every
            moving link keeps this far from the obstacles (links fixed to the world, such as a base
            standing on a table, only must not touch them: they never move); :meth:`clearance` is
            then the clearance above the padding.
        threads: threads for batched collision checks (``computeCollisionsInParallel``); default
            :func:`default_threads`.
    """

    def __init__(self, robot: ArmModel, scene: Scene, *, self_collision: bool = True, margin: float = 0.0,
                 padding: float = 0.0, threads: int | None = None):
        if not (np.isfinite(margin) and margin >= 0):
            raise InvalidInputError(f"margin must be a finite distance >= 0, got {margin!r}")
        if not (np.isfinite(padding) and padding >= 0):
            raise InvalidInputError(f"padding must be a finite distance >= 0 (length unit), got {padding!r}")
        self.padding = float(padding)
        self.robot = robot
        self.scene = scene
        self.self_collision = bool(self_collision)
        self.margin = float(margin)
        self.threads = threads or default_threads()
        model, robot_geometry = robot.model, robot.collision_model
        self.model = model
        geometry = pin.GeometryModel()
        for obj in robot_geometry.geometryObjects:
            geometry.addGeometryObject(obj)
        self.n_robot_geoms = robot_geometry.ngeoms
        self.obstacle_of_geom: dict[int, int] = {}
        # pieces farther from the world origin than twice the arm's workspace radius (plus the margins)
        # are left out: they can never collide, are farther than the workspace radius from every point
        # of the arm (so clearances below it stay exact), and at most MAX_OBSTACLE_PIECES pieces fit
        horizon = 2.0 * robot.workspace_radius + 2.0 * self.margin + self.padding
        names = scene.obstacle_names()
        kept = [(index, k, shape, placement) for index, obstacle in enumerate(scene.obstacles)
                for k, (shape, placement) in enumerate(obstacle.pieces())
                if _distance_from_origin(shape, placement) <= horizon]
        self.n_left_out = sum(len(obstacle.pieces()) for obstacle in scene.obstacles) - len(kept)
        if len(kept) > MAX_OBSTACLE_PIECES:
            raise SceneError(f"the scene has {len(kept):,} obstacle pieces (boxes, spheres, capsules, convex parts of "
                             f"prisms, meshes) within {horizon:.4g} of the world origin (twice the arm's reach); a "
                             f"collision world holds at most {MAX_OBSTACLE_PIECES:,}: merge small obstacles into "
                             "larger ones")
        for index, k, shape, placement in kept:
            gid = geometry.addGeometryObject(pin.GeometryObject(f"obstacle:{names[index]}:{k}", 0, 0, placement, shape))
            self.obstacle_of_geom[gid] = index
        for a, b in robot.self_pair_indices if self.self_collision else ():
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        for a in range(self.n_robot_geoms):
            for gid in self.obstacle_of_geom:
                geometry.addCollisionPair(pin.CollisionPair(a, gid))
        self.geometry = geometry
        self.n_pairs = len(geometry.collisionPairs)
        self._data = model.createData()
        self._gdata = pin.GeometryData(geometry)
        fixed = {k for k, obj in enumerate(robot_geometry.geometryObjects) if obj.parentJoint == 0}
        # per pair, what clearance() subtracts from its distance: the padding, for moving link-obstacle pairs
        self._is_self_pair = np.array([pair.second < self.n_robot_geoms for pair in geometry.collisionPairs],
                                      dtype=bool)
        self._pair_padding = np.array([0.0 if is_self or pair.first in fixed else self.padding
                                       for pair, is_self in zip(geometry.collisionPairs, self._is_self_pair)])
        for k, pair in enumerate(geometry.collisionPairs):
            request = self._gdata.collisionRequests[k]
            # with contacts, coal runs EPA on a penetration; without, coal 3.0.3 misses some deep
            # capsule-box penetrations (a search that tries thousands of configurations finds them)
            request.enable_contact = True
            if self._is_self_pair[k]:
                request.security_margin = 2.0 * self.margin
            elif pair.first not in fixed:  # a link fixed to the world never moves: no margin needed
                request.security_margin = self.margin + self._pair_padding[k]
        self._pool: pin.GeometryPool | pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager | None = None
        self.broadphase = _boxes_have_volume(geometry)
        self._convert = robot.to_pinocchio if model.nq != model.nv else None  # continuous joints: (cos, sin)
        self._free_samples: tuple[np.ndarray, np.ndarray] | None = None

    def __repr__(self) -> str:
        return (f"CollisionWorld({self.scene.name or f'{len(self.scene)} obstacles'!r}, pairs={self.n_pairs}, "
                f"self_collision={self.self_collision}, margin={self.margin:g}, padding={self.padding:g})")

    def free_samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(configurations (M, nq), their tip poses (M, 4, 4)): the collision-free ones among
        :data:`FREE_SAMPLE_SIZE` uniform configurations in the joint limits, drawn once (on first use)
        from a fixed seed, so the same in every process and for every plan.

        Local IK solvers start from the samples whose tips are nearest a goal: a free configuration
        near the goal tends to stay free on the short way there, where a random one rarely does.
        """
        if self._free_samples is None:
            robot = self.robot
            Q = np.random.default_rng(FREE_SAMPLE_SEED).uniform(robot.lower, robot.upper,
                                                                 size=(FREE_SAMPLE_SIZE, len(robot.lower)))
            Q = Q[~self.in_collision(Q)]
            Q.flags.writeable = False
            poses = robot.fk_pose(Q) if len(Q) else np.empty((0, 4, 4))
            poses.flags.writeable = False
            self._free_samples = (Q, poses)
        return self._free_samples

    def with_margin(self, margin: float) -> CollisionWorld:
        """The same robot and scene with another security ``margin`` (the robot's cached world)."""
        return self.robot.collision_world(self.scene, self_collision=self.self_collision, margin=margin,
                                          padding=self.padding)

    def with_padding(self, padding: float) -> CollisionWorld:
        """The same robot and scene with another ``padding`` (the robot's cached world)."""
        return self.robot.collision_world(self.scene, self_collision=self.self_collision, margin=self.margin,
                                          padding=padding)

    # ----------------------------------------------------------------- checked, batched
    def in_collision(self, Q: Any) -> np.ndarray | bool:
        """True where a link touches an obstacle or (with self-collision) a non-adjacent link:
        (S, nq) -> (S,) bool; (nq,) -> bool. With a margin, closer than the margin counts."""
        arr, single = self.robot.as_batch(Q)
        hit = self.collide(self.robot.to_pinocchio(arr))
        return bool(hit[0]) if single else hit

    def any_in_collision(self, Q: Any) -> bool:
        """``in_collision(Q).any()``, stopping at the first colliding configuration (in order)."""
        arr, _ = self.robot.as_batch(Q)
        return self.collide_any(self.robot.to_pinocchio(arr))

    def clearance(self, Q: Any) -> np.ndarray | float:
        """Minimum signed distance over the world's pairs (negative = penetration), link-obstacle
        distances less the padding: (S, nq) -> (S,); (nq,) -> float. ``inf`` when there is nothing
        to collide with. Exact below ``robot.workspace_radius``: obstacles beyond twice that far from
        the world origin are not in the world (a clearance above it may ignore them)."""
        arr, single = self.robot.as_batch(Q)
        dist = self.distance(self.robot.to_pinocchio(arr))
        return float(dist[0]) if single else dist

    def colliding_pairs(self, q: Any) -> list[tuple[str, str]]:
        """Names of the (link, obstacle-or-link) pairs in contact at one configuration."""
        arr, _ = self.robot.as_batch(q, "q")
        q_pin = self.robot.to_pinocchio(arr)[0]
        pin.computeCollisions(self.model, self._data, self.geometry, self._gdata, q_pin, False)
        out = []
        for k, pair in enumerate(self.geometry.collisionPairs):
            if self._gdata.collisionResults[k].isCollision():
                out.append((self.geometry.geometryObjects[pair.first].name,
                            self.geometry.geometryObjects[pair.second].name))
        return out

    # ----------------------------------------------------------------- unchecked, one configuration
    def collides(self, q: np.ndarray) -> bool:
        """One configuration, unchecked: ``q`` must be a finite (nq,) float array inside the limits."""
        return self.collide_one(q if self._convert is None else self._convert(q[None, :])[0])

    # ----------------------------------------------------------------- Pinocchio configurations
    def _get_pool(self) -> pin.GeometryPool | pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager:
        if self._pool is None:
            if self.broadphase:
                try:
                    pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(
                        self.model, self.geometry, self.threads)
                except (RuntimeError, ValueError):  # coal refused a bounding volume: check every pair
                    self.broadphase = False
                else:  # the pool's own datas get the requests (margins, contacts); the tree reads them
                    margins = [r.security_margin for r in self._gdata.collisionRequests]
                    for gdata in pool.getGeometryDatas():
                        for request, margin in zip(gdata.collisionRequests, margins):
                            request.security_margin = margin
                            request.enable_contact = True
                    self._pool = pool
            if self._pool is None:
                self._pool = pin.GeometryPool(self.model, self.geometry, self.threads)
                self._pool.update(self._gdata)  # the pool's datas carry the same requests (margins, contacts)
        return self._pool

    def collide(self, q_pin: np.ndarray) -> np.ndarray:
        """(S, model.nq) Pinocchio configurations -> (S,) bool, True where any pair collides."""
        if self.n_pairs == 0:
            return np.zeros(len(q_pin), dtype=bool)
        threads = self.threads if len(q_pin) >= PARALLEL_MIN_BATCH else 1
        # One C++ call for the whole batch: FK, placements and narrow phase per configuration.
        result = pin.computeCollisionsInParallel(threads, self._get_pool(), q_pin.T, True)
        return np.asarray(result, dtype=bool)

    def collide_any(self, q_pin: np.ndarray) -> bool:
        """(S, model.nq) -> True when any configuration collides; the batch stops at the first one."""
        if self.n_pairs == 0 or len(q_pin) == 0:
            return False
        threads = self.threads if len(q_pin) >= PARALLEL_MIN_BATCH else 1
        return bool(np.any(pin.computeCollisionsInParallel(threads, self._get_pool(), q_pin.T, True, True)))

    def collide_one(self, q_pin: np.ndarray) -> bool:
        """One (model.nq,) Pinocchio configuration -> True when any pair collides (the broad phase
        when the world has one, else plain ``computeCollisions``: the quickest for few pairs)."""
        if self.n_pairs == 0:
            return False
        if self.broadphase:
            return bool(pin.computeCollisionsInParallel(1, self._get_pool(), q_pin[:, None], True)[0])
        return bool(pin.computeCollisions(self.model, self._data, self.geometry, self._gdata, q_pin, True))

    def distance(self, q_pin: np.ndarray) -> np.ndarray:
        """(S, model.nq) -> (S,) minimum signed distance over all pairs (negative = penetration),
        link-obstacle pairs less the padding."""
        out = np.full(len(q_pin), np.inf)
        if self.n_pairs == 0:
            return out
        if self.padding > 0:
            return (self.pair_distances(q_pin) - self._pair_padding).min(axis=1)
        model, data, geometry, gdata = self.model, self._data, self.geometry, self._gdata
        results = gdata.distanceResults
        for s, q in enumerate(q_pin):
            k = pin.computeDistances(model, data, geometry, gdata, q)
            out[s] = results[k].min_distance
        return out

    def pair_distances(self, q_pin: np.ndarray) -> np.ndarray:
        """(S, model.nq) -> (S, n_pairs) signed distance of every pair (padding not subtracted)."""
        model, data, geometry, gdata = self.model, self._data, self.geometry, self._gdata
        out = np.empty((len(q_pin), self.n_pairs))
        for s, q in enumerate(q_pin):
            pin.computeDistances(model, data, geometry, gdata, q)
            out[s] = [r.min_distance for r in gdata.distanceResults]
        return out

"""A robot bound to one scene: the collision world that every collision question of a plan is asked of.

:class:`CollisionWorld` holds the robot's collision geometries and the scene's obstacles as one
Pinocchio ``GeometryModel`` with its collision pairs: every robot geometry against every obstacle,
plus the robot's self-collision pairs (see :func:`~armswarm.robot_loaders.self_collision_pairs`) when
``self_collision`` is on. It is built once per (robot, scene, self_collision, margin, padding, allowed contacts)
and cached by the robot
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

import functools
import os
from collections.abc import Iterable
from typing import Any, Protocol

import coal
import numpy as np
import pinocchio as pin

from .attached import allowed_mask, contact_pairs
from .errors import InvalidInputError, SceneError
from .robot_loaders import adjacent_joints as adjacent_joints  # re-exported, as the two below
from .robot_loaders import drop_touching_pairs as drop_touching_pairs
from .robot_loaders import self_collision_pairs as self_collision_pairs
from .scene import Scene

# The most obstacle pieces (coal geometries) within the arm's reach a world is built with. Pinocchio's
# GeometryModel resizes an N x N table with every geometry added, so building N pieces costs O(N^3)
# time and O(N^2) memory: measured (planar5, 2 shared cores) 0.09 s for 500, 0.4 s for 1,000, 7 s for
# 2,000. Pieces beyond twice the arm's workspace radius are left out first, in time linear in the scene's size.
MAX_OBSTACLE_PIECES = 2000
# At most this many configurations are checked pair by pair with coal when the world's Pinocchio model
# is not built yet (a plan checks its start and goal; building the model costs about a millisecond).
LIGHT_MAX_BATCH = 4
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


class _LazyTransforms:
    """The coal transforms of Pinocchio placements, each made on first use (a light check needs a few)."""

    def __init__(self, placements: Any):
        self._placements = placements
        self._made: dict[int, coal.Transform3s] = {}

    def __getitem__(self, k: int) -> coal.Transform3s:
        made = self._made.get(k)
        if made is None:
            placement = self._placements[k]
            made = self._made[k] = coal.Transform3s(placement.rotation, placement.translation)
        return made


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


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


class ArmModel(Protocol):
    """What a collision world (and its fast twin, :mod:`armswarm.fast.world`) reads of its robot, no more
    (:class:`armswarm.Robot` provides it). A hull robot (``Robot.convex_hulls``) also holds the robot it
    was made from as ``_exact_robot``, which :attr:`CollisionWorld.fast` looks for in its ``__dict__``."""

    model: pin.Model
    collision_model: pin.GeometryModel
    self_pair_indices: list[tuple[int, int]]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def workspace_radius(self) -> float: ...

    @property
    def has_meshes(self) -> bool: ...

    @property
    def convex_hulls(self) -> ArmModel: ...

    @property
    def self_check_model(self) -> tuple: ...

    @property
    def placement_model(self) -> tuple: ...

    @property
    def uniform_samples(self) -> tuple[np.ndarray, np.ndarray]: ...

    @property
    def fast_arm(self) -> Any: ...

    def as_batch(self, Q: Any, what: str = "Q") -> tuple[np.ndarray, bool]: ...

    def to_pinocchio(self, Q: np.ndarray) -> np.ndarray: ...

    def collision_world(self, obstacles: Any = None, *, self_collision: bool = True, margin: float = 0.0,
                        padding: float = 0.0, allowed_contacts: Any = ()) -> CollisionWorld: ...


def describe_pairs(pairs: Iterable[tuple[str, str]], limit: int | None = None, *, ellipsis: bool = True) -> str:
    """Colliding pairs as collision messages name them: ``"link4 with box0, link5 with link2"`` ("" for none).

    With ``limit``, only the first ``limit`` pairs, followed by ``", ..."`` when some were left out (unless
    ``ellipsis`` is False).
    """
    pairs = list(pairs)
    shown = pairs if limit is None else pairs[:limit]
    text = ", ".join(f"{a} with {b}" for a, b in shown)
    return text + (", ..." if ellipsis and len(shown) < len(pairs) else "")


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
        allowed_contacts: pairs (robot link or attached object name, obstacle name) that may touch: their
            (geometry, piece) pairs are left out of every query (``allowed``: (G, P) bool), and the world
            has no fast model (:mod:`armswarm.attached`).
    """

    def __init__(self, robot: ArmModel, scene: Scene, *, self_collision: bool = True, margin: float = 0.0,
                 padding: float = 0.0, threads: int | None = None, allowed_contacts: Any = ()):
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
        self.n_robot_geoms = robot_geometry.ngeoms
        # pieces farther from the world origin than twice the arm's workspace radius (plus the margins)
        # are left out: they can never collide, are farther than the workspace radius from every point
        # of the arm (so clearances below it stay exact), and at most MAX_OBSTACLE_PIECES pieces fit
        horizon = 2.0 * robot.workspace_radius + 2.0 * self.margin + self.padding
        kept, boxes, self.n_left_out = scene.pieces_near_origin(horizon)
        #: (P, 2, 3) the kept pieces' world boxes
        self.piece_boxes = boxes
        if len(kept) > MAX_OBSTACLE_PIECES:
            raise SceneError(f"the scene has {len(kept):,} obstacle pieces (boxes, spheres, capsules, convex parts of "
                             f"prisms, meshes) within {horizon:.4g} of the world origin (twice the arm's workspace "
                             f"radius {robot.workspace_radius:.4g}, plus margins); a "
                             f"collision world holds at most {MAX_OBSTACLE_PIECES:,}: merge small obstacles into "
                             "larger ones")
        #: the obstacle pieces in the world: (obstacle index in the scene, piece index, coal shape, placement)
        self.pieces = kept
        self.obstacle_of_geom = {self.n_robot_geoms + i: index for i, (index, _, _, _) in enumerate(kept)}
        self.allowed_contacts = contact_pairs(allowed_contacts)
        self.allowed = allowed_mask(robot, scene.obstacle_names(), [index for index, _, _, _ in kept],
                                    self.allowed_contacts)
        self._self_pairs = list(robot.self_pair_indices) if self.self_collision else []
        self.n_pairs = len(self._self_pairs) + int((~self.allowed).sum())
        self._pool: pin.GeometryPool | pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager | None = None
        self._broadphase: bool | None = None
        self._convert = robot.to_pinocchio if model.nq != model.nv else None  # continuous joints: (cos, sin)
        self._free_samples: tuple[np.ndarray, np.ndarray] | None = None

    @functools.cached_property
    def _self_pair_array(self) -> tuple[np.ndarray, np.ndarray]:
        """The self pairs' first and second robot geometries, as index arrays."""
        pairs = np.array(self._self_pairs, dtype=np.int64).reshape(-1, 2)
        return pairs[:, 0].copy(), pairs[:, 1].copy()

    @functools.cached_property
    def _fixed(self) -> set[int]:
        """The robot geometries fixed to the world (their parent joint is the universe)."""
        return {k for k, obj in enumerate(self.robot.collision_model.geometryObjects) if obj.parentJoint == 0}

    @functools.cached_property
    def geometry(self) -> pin.GeometryModel:
        """The robot's geometries, then the obstacle pieces, with every collision pair: built on first use
        (Pinocchio's model of a world costs about a millisecond; a plan whose checks the fast model
        answers never needs it)."""
        robot = self.robot
        geometry = pin.GeometryModel()
        for obj in robot.collision_model.geometryObjects:
            geometry.addGeometryObject(obj)
        names = self.scene.obstacle_names()
        for index, k, shape, placement in self.pieces:
            geometry.addGeometryObject(pin.GeometryObject(f"obstacle:{names[index]}:{k}", 0, 0, placement, shape))
        for a, b in self._self_pairs:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        for a in range(self.n_robot_geoms):
            for gid in self.obstacle_of_geom:
                if not self.allowed[a, gid - self.n_robot_geoms]:
                    geometry.addCollisionPair(pin.CollisionPair(a, gid))
        self._data = self.model.createData()
        self._gdata = pin.GeometryData(geometry)
        # per pair, what clearance() subtracts from its distance: the padding, for moving link-obstacle pairs
        self._is_self_pair = np.array([pair.second < self.n_robot_geoms for pair in geometry.collisionPairs],
                                      dtype=bool)
        self._pair_padding = np.array([0.0 if is_self or pair.first in self._fixed else self.padding
                                       for pair, is_self in zip(geometry.collisionPairs, self._is_self_pair)])
        for k, pair in enumerate(geometry.collisionPairs):
            request = self._gdata.collisionRequests[k]
            # with contacts, coal runs EPA on a penetration; without, coal 3.0.3 misses some deep
            # capsule-box penetrations (a search that tries thousands of configurations finds them)
            request.enable_contact = True
            if self._is_self_pair[k]:
                request.security_margin = 2.0 * self.margin
            elif pair.first not in self._fixed:  # a link fixed to the world never moves: no margin needed
                request.security_margin = self.margin + self._pair_padding[k]
        return geometry

    # ----------------------------------------------------------------- light checks (no world model)
    def _light(self, q_pin: np.ndarray) -> bool:
        """True when a few configurations are better checked pair by pair with coal than by building
        the world's Pinocchio model (not built yet, no security margin, at most LIGHT_MAX_BATCH)."""
        return len(q_pin) <= LIGHT_MAX_BATCH and self.margin == 0 and "geometry" not in self.__dict__

    def _light_parts(self) -> tuple:
        """(robot-alone model and datas, piece ball centres (P, 3) and radii (P,), piece transforms,
        each robot geometry's convex hull shape or None)."""
        parts = self.__dict__.get("_light_cache")
        if parts is None:
            robot = self.robot
            alone = robot.self_check_model if self.self_collision else robot.placement_model
            boxes = self.piece_boxes
            centers, radii = 0.5 * (boxes[:, 0] + boxes[:, 1]), 0.5 * np.linalg.norm(boxes[:, 1] - boxes[:, 0], axis=1)
            transforms = [coal.Transform3s(p.rotation, p.translation) for _, _, _, p in self.pieces]
            hulls = robot.convex_hulls.collision_model.geometryObjects if robot.has_meshes else None
            first = [None if hulls is None or hulls[a].geometry is obj.geometry else hulls[a].geometry
                     for a, obj in enumerate(robot.collision_model.geometryObjects)]
            parts = (alone, centers, radii, transforms, first)
            self._light_cache = parts
        return parts

    def _light_pairs(self, gdata: pin.GeometryData, gap: float) -> tuple[list[tuple[float, int, int]], _LazyTransforms]:
        """(pairs, robot transforms): (lower bound on the distance, robot geometry, piece or -1 - other robot
        geometry) of the pairs that may come within ``gap`` at the placements in ``gdata``, nearest first
        (link-obstacle pairs by the link's ball against the piece's box, self pairs by their balls), and
        the robot geometries' coal transforms (each made on first use)."""
        (_, _, _, (local, radius)), _, _, _, _ = self._light_parts()
        placements = gdata.oMg[: self.n_robot_geoms]
        H = np.array([m.homogeneous for m in placements])
        world = (H[:, :3, :3] @ local[:, :, None])[:, :, 0] + H[:, :3, 3]
        out = []
        if len(self.pieces):
            boxes = self.piece_boxes
            outside = np.maximum(np.maximum(boxes[None, :, 0] - world[:, None], world[:, None] - boxes[None, :, 1]),
                                 0.0)
            apart = np.sqrt(np.einsum("gpi,gpi->gp", outside, outside)) - radius[:, None]
            apart[self.allowed] = np.inf  # allowed contacts are no pairs
            a, b = np.nonzero(apart < gap)
            out += zip(apart[a, b].tolist(), a.tolist(), b.tolist())
        if self._self_pairs:
            a, b = self._self_pair_array
            step = world[a] - world[b]
            apart = np.sqrt(np.einsum("ki,ki->k", step, step)) - radius[a] - radius[b]
            near = np.flatnonzero(apart < gap)
            out += zip(apart[near].tolist(), a[near].tolist(), (-1 - b[near]).tolist())
        out.sort()
        return out, _LazyTransforms(placements)

    def _light_shapes(self, transforms: _LazyTransforms, a: int, b: int, hull: bool = False) -> tuple:
        """(shape, transform, shape, transform) of robot geometry ``a`` and piece ``b`` (or robot geometry
        -1 - b); with ``hull``, the robot geometries' convex hulls where they have one."""
        (geometry, _, _, _), _, _, pieces, hulls = self._light_parts()
        objects = geometry.geometryObjects

        def shape(k: int) -> Any:
            return hulls[k] if hull and hulls[k] is not None else objects[k].geometry

        if b >= 0:
            return shape(a), transforms[a], self.pieces[b][2], pieces[b]
        return shape(a), transforms[a], shape(-1 - b), transforms[-1 - b]

    def _light_collides(self, q: np.ndarray) -> bool:
        """One Pinocchio configuration checked with coal pair by pair, exactly: the pairs that may come
        within the padding (link-obstacle; the self pairs within 0), each on the convex hulls first (a hull
        contains its mesh, so hulls apart means meshes apart), on the meshes where the hulls touch."""
        (geometry, data, gdata, _), _, _, _, hulls = self._light_parts()
        pin.updateGeometryPlacements(self.model, data, geometry, gdata, q)
        request = coal.CollisionRequest()
        request.enable_contact = True  # as in the world's own requests (coal misses deep capsule-box hits otherwise)
        padded = coal.CollisionRequest()
        padded.enable_contact = True
        padded.security_margin = self.padding
        pairs, transforms = self._light_pairs(gdata, self.padding + 1e-9)
        for _, a, b in pairs:
            req = padded if b >= 0 and a not in self._fixed else request
            has_hull = hulls[a] is not None or (b < 0 and hulls[-1 - b] is not None)
            if has_hull and not coal.collide(*self._light_shapes(transforms, a, b, hull=True), req,
                                             coal.CollisionResult()):
                continue
            if coal.collide(*self._light_shapes(transforms, a, b), req, coal.CollisionResult()):
                return True
        return False

    def _light_distance(self, q: np.ndarray) -> float:
        """One configuration's clearance with coal pair by pair, nearest balls first, while their balls
        are nearer than the best distance so far; a mesh pair is measured on its convex hulls first and
        skipped when they are already farther apart than the best (a hull contains its mesh, so the
        meshes are at least as far apart): microseconds per hull pair against milliseconds per mesh pair."""
        (geometry, data, gdata, _), _, _, _, hulls = self._light_parts()
        pin.updateGeometryPlacements(self.model, data, geometry, gdata, q)
        best = np.inf
        request = coal.DistanceRequest()
        pairs, transforms = self._light_pairs(gdata, np.inf)
        for apart, a, b in pairs:
            padding = 0.0 if b < 0 or a in self._fixed else self.padding
            if apart - padding >= best:
                break
            if hulls[a] is not None or (b < 0 and hulls[-1 - b] is not None):
                hull = coal.distance(*self._light_shapes(transforms, a, b, hull=True), request, coal.DistanceResult())
                if float(hull) - padding >= best:
                    continue
            d = coal.distance(*self._light_shapes(transforms, a, b), request, coal.DistanceResult())
            best = min(best, float(d) - padding)
        return best

    def _built(self) -> tuple[pin.GeometryModel, pin.Data, pin.GeometryData]:
        """(geometry model, data, geometry data), building them on first use."""
        geometry = self.geometry
        return geometry, self._data, self._gdata

    @property
    def broadphase(self) -> bool:
        """True when batched checks run on coal's AABB tree (every geometry's box has a volume)."""
        if self._broadphase is None:
            self._broadphase = _boxes_have_volume(self.geometry)
        return self._broadphase

    @broadphase.setter
    def broadphase(self, value: bool) -> None:
        self._broadphase = bool(value)

    def __repr__(self) -> str:
        return (f"CollisionWorld({self.scene.name or f'{len(self.scene)} obstacles'!r}, pairs={self.n_pairs}, "
                f"self_collision={self.self_collision}, margin={self.margin:g}, padding={self.padding:g})")

    @functools.cached_property
    def fast(self) -> Any:
        """The compiled conservative twin of this world (:class:`armswarm.fast.world.FastWorld`), built
        once on first use and shared by the worlds of the same robot, scene, self-collision and padding
        (the convex-hull robot's included: it has the same fast model); None when the robot has no fast
        model (``robot.fast_arm``), the world has a security margin (the fast model has none) or allowed
        contacts (its kernels check every body against every obstacle)."""
        if self.margin > 0 or self.allowed_contacts:
            return None
        robot = self.robot.__dict__.get("_exact_robot", self.robot)
        if robot is not self.robot:
            return robot.collision_world(self.scene, self_collision=self.self_collision, padding=self.padding).fast
        from .fast.world import fast_world_of

        return fast_world_of(self)

    def free_samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(configurations (M, nq), their tip poses (M, 4, 4)): the collision-free ones among
        :data:`FREE_SAMPLE_SIZE` uniform configurations in the joint limits, drawn once (on first use)
        from a fixed seed, so the same in every process and for every plan.

        Local IK solvers start from the samples whose tips are nearest a goal: a free configuration
        near the goal tends to stay free on the short way there, where a random one rarely does.
        """
        if self._free_samples is None:
            Q, poses = self.robot.uniform_samples
            free = ~self.in_collision(Q)
            self._free_samples = (_read_only(Q[free]), _read_only(poses[free]))
        return self._free_samples

    def proven_free(self, Q: np.ndarray) -> np.ndarray:
        """(S,) True where the fast model proves a configuration (S, nq) free (False everywhere without
        one): a subset of the free ones, for choosing seeds, never for refusing a configuration."""
        fast = self.fast
        if fast is None:
            return np.zeros(len(Q), dtype=bool)
        return fast.free(Q)

    def samples_proven_free(self, indices: np.ndarray) -> np.ndarray:
        """(len(indices),) True where the fast model proves ``robot.uniform_samples[indices]`` free
        (:meth:`proven_free`); each sample is checked once per world and its answer kept (the samples and the
        world never change), so plan after plan in one scene checks only the samples it has not met yet."""
        known = self.__dict__.get("_sample_verdicts")
        if known is None:  # -1: not checked yet, 0: not proven free, 1: proven free
            known = np.full(len(self.robot.uniform_samples[0]), -1, dtype=np.int8)
            self._sample_verdicts = known
        todo = indices[known[indices] < 0]
        if len(todo):
            known[todo] = self.proven_free(self.robot.uniform_samples[0][todo])
        return known[indices] == 1

    def with_margin(self, margin: float) -> CollisionWorld:
        """The same robot and scene with another security ``margin`` (the robot's cached world)."""
        return self.robot.collision_world(self.scene, self_collision=self.self_collision, margin=margin,
                                          padding=self.padding, allowed_contacts=self.allowed_contacts)

    def with_padding(self, padding: float) -> CollisionWorld:
        """The same robot and scene with another ``padding`` (the robot's cached world)."""
        return self.robot.collision_world(self.scene, self_collision=self.self_collision, margin=self.margin,
                                          padding=padding, allowed_contacts=self.allowed_contacts)

    # ----------------------------------------------------------------- checked, batched
    def in_collision(self, Q: Any) -> np.ndarray | bool:
        """True where a link touches an obstacle or (with self-collision) a non-adjacent link:
        (S, nq) -> (S,) bool; (nq,) -> bool. With a margin, closer than the margin counts."""
        arr, single = self.robot.as_batch(Q)
        hit = self.collide(self.robot.to_pinocchio(arr))
        return bool(hit[0]) if single else hit

    def in_collision_fast_first(self, Q: np.ndarray) -> np.ndarray:
        """``in_collision(Q)`` for (S, nq) configurations, the fast model first: coal checks only those
        it cannot prove free (the same answers: its bodies contain the robot's geometry)."""
        fast = self.fast
        if fast is None or not len(Q):
            return self.in_collision(Q)
        out = ~fast.free(Q)
        if out.any():
            out[out] = self.in_collision(Q[out])
        return out

    def collides_exactly(self, q: Any) -> bool:
        """``in_collision(q)`` for one configuration, the fast model first: where it proves ``q`` free
        (its bodies contain the robot's geometry) no coal call is made; elsewhere coal decides."""
        arr, _ = self.robot.as_batch(q, "q")
        return bool(self.in_collision_fast_first(arr)[0])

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
        geometry, data, gdata = self._built()
        pin.computeCollisions(self.model, data, geometry, gdata, q_pin, False)
        out = []
        for k, pair in enumerate(geometry.collisionPairs):
            if gdata.collisionResults[k].isCollision():
                out.append((geometry.geometryObjects[pair.first].name, geometry.geometryObjects[pair.second].name))
        return out

    # ----------------------------------------------------------------- unchecked, one configuration
    def collides(self, q: np.ndarray) -> bool:
        """One configuration, unchecked: ``q`` must be a finite (nq,) float array inside the limits. The
        fast model first (no coal call where it proves ``q`` free), coal where it cannot."""
        fast = self.fast
        if fast is not None and fast.free(q[None, :])[0]:
            return False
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
        if self._light(q_pin):
            return np.array([self._light_collides(q) for q in q_pin], dtype=bool)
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
        geometry, data, gdata = self._built()
        return bool(pin.computeCollisions(self.model, data, geometry, gdata, q_pin, True))

    def distance(self, q_pin: np.ndarray) -> np.ndarray:
        """(S, model.nq) -> (S,) minimum signed distance over all pairs (negative = penetration),
        link-obstacle pairs less the padding."""
        out = np.full(len(q_pin), np.inf)
        if self.n_pairs == 0:
            return out
        if self._light(q_pin) or self.robot.has_meshes:  # meshes: pair by pair, hulls first (_light_distance)
            return np.array([self._light_distance(q) for q in q_pin])
        geometry, data, gdata = self._built()
        if self.padding > 0:
            return (self.pair_distances(q_pin) - self._pair_padding).min(axis=1)
        model = self.model
        results = gdata.distanceResults
        for s, q in enumerate(q_pin):
            k = pin.computeDistances(model, data, geometry, gdata, q)
            out[s] = results[k].min_distance
        return out

    def pair_distances(self, q_pin: np.ndarray) -> np.ndarray:
        """(S, model.nq) -> (S, n_pairs) signed distance of every pair (padding not subtracted)."""
        geometry, data, gdata = self._built()
        model = self.model
        out = np.empty((len(q_pin), self.n_pairs))
        for s, q in enumerate(q_pin):
            pin.computeDistances(model, data, geometry, gdata, q)
            out[s] = [r.min_distance for r in gdata.distanceResults]
        return out

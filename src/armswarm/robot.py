"""`Robot`: one class for any serial arm described by a URDF, on Pinocchio (kinematics) and coal (collision).

Configurations are joint coordinates in rad (revolute) or the URDF's length unit (prismatic), one
per movable joint, in the model's joint order: a population is an array ``Q`` of shape (S, nq), and
every batched query also accepts one configuration of shape (nq,). Positions are in the world
(URDF root) frame, in the URDF's length unit.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from . import checks
from .attached import contact_pairs, robot_with
from .collision import CollisionWorld
from .errors import FrameNotFoundError, InvalidInputError, RobotModelError
from .kinematics import KinematicChain, chain_to, forward, is_prismatic
from .robot_loaders import MAX_FINGER_JOINTS as MAX_FINGER_JOINTS  # re-exported, as gripper_fingers
from .robot_loaders import (
    RobotParts,
    drop_touching_pairs,
    parts_from_pinocchio,
    parts_from_urdf,
    pinocchio_parts,
    read_named_states,
    read_urdf_file,
    self_collision_pairs,
)
from .robot_loaders import gripper_fingers as gripper_fingers
from .scene import ObstacleLike, as_scene

_MAX_CACHED_WORLDS = 64
_HUGE_LIMIT = 1e10  # URDF parsers write +-DBL_MAX for "no limit"
# The range of a joint that turns without limit: two turns, so that from anywhere in [-pi, pi] the short way
# to any placement of the joint stays inside it.
FREE_TURNS_RAD = 2 * math.pi


class Robot:
    """A serial arm: Pinocchio model, coal collision geometry, joint limits and batched queries.

    Build one with :meth:`from_urdf`, :meth:`from_urdf_string`, :meth:`planar`,
    :func:`armswarm.load_robot`, or from Pinocchio models with :meth:`from_pinocchio`
    (``Robot(robot_wrapper)`` is the same).

    Attributes:
        name: the URDF's robot name (a Pinocchio model's ``name``).
        urdf_text: the URDF (None for a robot made by :meth:`from_pinocchio`).
        model: the ``pin.Model`` (after locking any ``locked_joints``).
        collision_model: the robot's own ``pin.GeometryModel`` (no obstacles).
        tip: name of the tip frame; ``tip_frame_id`` its Pinocchio frame id.
        nq: number of joint coordinates (one per movable joint).
        lower, upper: joint limits, shape (nq,); continuous joints (and revolute ones without finite
            limits) get [-2 pi, 2 pi]: two turns, so that a motion crosses +-pi the short way
            (``continuous`` marks the continuous ones; values a whole turn apart are the same placement).
        joint_names: the movable joints, in coordinate order.
        velocity_limits: (nq,) the URDF's velocity limits (NaN where it gives none).
        chain: the tip's :class:`~armswarm.kinematics.KinematicChain`; ``base_position`` (3,) and
            ``reach`` come from it.
        self_collision_pairs: names of the link geometry pairs checked for self-collision
            (``self_pair_indices``: the same as indices into ``collision_model``).
        dropped_self_pairs: pairs left out because they touch in the neutral configuration
            (only when no SRDF was given).
        named_states: the SRDF's ``group_state``s, name -> (nq,) configuration (read-only), e.g.
            the Panda's ``"default"``; ``plan(..., start="default")`` starts there. A state sets the
            joints it names (joints of this robot only: locked ones are ignored); the others stay
            at the reference configuration (zeros clipped to the limits). Empty without an SRDF.
        srdf_path: the SRDF file, or None.
        locked_joints: the joints locked (name -> value), as given, or as chosen for a model whose
            chain ends in a gripper when neither ``tip`` nor ``locked_joints`` is given
            (:func:`gripper_fingers`: the Panda's fingers, locked at 0 with the tip on
            ``panda_hand_tcp``, as ``load_robot("panda")`` has them); ``locked_joints={}`` keeps them.
        visual_model: the ``pin.GeometryModel`` drawn for robots made by :meth:`from_pinocchio`
            with one (URDF robots read their ``<visual>`` elements when drawn), else None.
        attached: the :class:`~armswarm.Attached` objects it carries (their pieces are the last
            collision geometries; :func:`armswarm.robot_with`), () for a bare robot.
    """

    def __init__(
        self,
        urdf_text: str,
        *,
        tip: str | None = None,
        package_dirs: Sequence[str | os.PathLike] | None = None,
        srdf: str | os.PathLike | None = None,
        locked_joints: Mapping[str, float] | None = None,
        source: str = "<string>",
        urdf_path: str | os.PathLike | None = None,
    ):
        if not isinstance(urdf_text, str):
            if pinocchio_parts(urdf_text) is not None:  # aw.Robot(RobotWrapper): the same as from_pinocchio
                self._build(parts_from_pinocchio(urdf_text, None, None, tip=tip, srdf=srdf,
                                                 locked_joints=locked_joints))
                return
            raise InvalidInputError(
                "Robot() takes URDF text (or a pin.RobotWrapper / (model, collision_model)); use "
                "aw.Robot.from_urdf(path), aw.load_robot(name) or aw.Robot.from_pinocchio(...), "
                f"got {type(urdf_text).__name__}")
        self._build(parts_from_urdf(urdf_text, tip=tip, package_dirs=package_dirs, srdf=srdf,
                                    locked_joints=locked_joints, source=source, urdf_path=urdf_path))

    def _build(self, parts: RobotParts, *, hulls_of: Robot | None = None, exact_mesh_links: Sequence[str] = (),
               self_pairs: tuple[list, list] | None = None) -> None:
        """Set every attribute from what a loader read, with empty caches: the one path that builds a robot
        (``__init__``, :meth:`from_pinocchio`, :attr:`convex_hulls` and :func:`armswarm.attached.robot_with`).

        The self-collision pairs are the non-adjacent pairs minus the SRDF's disabled ones (without an
        SRDF: minus those touching in the reference configuration, listed in ``dropped_self_pairs``),
        or ``self_pairs`` (pairs, dropped pairs) when given (a robot carrying objects).
        ``hulls_of``: the robot whose hull robot this is (``parts`` hold the hulls); its self-collision
        pairs, dropped pairs and named states are kept, not computed again.
        """
        self._parts = parts  # what a hull robot is built from, its geometry replaced
        self.name, self.source, self.urdf_text = parts.name, parts.source, parts.urdf_text
        self.urdf_path, self.package_dirs = parts.urdf_path, parts.package_dirs
        self.visual_model: pin.GeometryModel | None = parts.visual_model
        self._pinocchio_models: tuple | None = parts.pinocchio_models
        self._init_args: dict[str, Any] = parts.init_args
        self.locked_joints: dict[str, float] = parts.locked_joints
        self.srdf_path = parts.srdf_path
        self.model: pin.Model = parts.model
        self.collision_model: pin.GeometryModel = parts.collision_model
        self._data = self.model.createData()
        self._read_joints(self.source)
        self.tip, self.tip_frame_id = self._pick_tip(parts.tip)
        self.chain = KinematicChain(self.model, self.tip_frame_id, self.lower, self.upper, self.neutral_pin)
        self.base_position, self.reach = self.chain.base_position, self.chain.reach
        self.attached: tuple = parts.attached
        if hulls_of is not None:
            self_pairs = (hulls_of.self_pair_indices, hulls_of.dropped_self_pairs)
        if self_pairs is None:
            srdf = None if self.srdf_path is None else str(self.srdf_path)
            self_pairs = self_collision_pairs(self.model, self.collision_model, self.reference_pin, srdf)
        self.self_pair_indices, self.dropped_self_pairs = list(self_pairs[0]), list(self_pairs[1])
        names = [g.name for g in self.collision_model.geometryObjects]
        self.self_collision_pairs = [(names[a], names[b]) for a, b in self.self_pair_indices]
        self._worlds: OrderedDict[tuple, CollisionWorld] = OrderedDict()
        if hulls_of is None:
            reference = np.clip(np.zeros(self.nq), self.lower, self.upper)
            self.named_states = read_named_states(self.srdf_path, self.joint_names, reference)
        else:
            self.named_states = hulls_of.named_states
            self.exact_mesh_links = list(exact_mesh_links)
            self._exact_robot = hulls_of

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        tip: str | None = None,
        package_dirs: Sequence[str | os.PathLike] | None = None,
        *,
        srdf: str | os.PathLike | None = None,
        locked_joints: Mapping[str, float] | None = None,
    ) -> Robot:
        """Load a robot from a URDF file.

        Args:
            path: the URDF file.
            tip: frame (link) whose origin is the tip; None picks the last link of the chain.
            package_dirs: folders that hold the ``package://`` packages of mesh paths; the URDF's
                own folder is always searched as well.
            srdf: optional SRDF whose ``disable_collisions`` entries remove self-collision pairs.
            locked_joints: joints to fix, name -> value (rad or length unit), e.g. gripper fingers.
        """
        text, path = read_urdf_file(path)
        return cls(text, tip=tip, package_dirs=package_dirs, srdf=srdf,
                   locked_joints=locked_joints, source=str(path), urdf_path=path)

    @classmethod
    def from_pinocchio(
        cls,
        model_or_wrapper: Any,
        collision_model: pin.GeometryModel | None = None,
        visual_model: pin.GeometryModel | None = None,
        *,
        tip: str | None = None,
        srdf: str | os.PathLike | None = None,
        locked_joints: Mapping[str, float] | None = None,
    ) -> Robot:
        """A robot from Pinocchio models you already hold (``robot_descriptions``' or Pinocchio's loaders).

        Args:
            model_or_wrapper: a ``pin.RobotWrapper`` (its ``model``, ``collision_model`` and
                ``visual_model`` are used), a ``pin.Model``, or a tuple ``(model, collision_model)`` /
                ``(model, collision_model, visual_model)`` as ``pin.buildModelsFromUrdf`` returns.
            collision_model, visual_model: ``pin.GeometryModel``s that replace the wrapper's (a bare
                ``pin.Model`` needs ``collision_model``); the visual one is only drawn.
            tip, srdf, locked_joints: as for :meth:`from_urdf`. Self-collision pairs follow the same
                rules as for a URDF (non-adjacent links minus the SRDF's disabled pairs); the
                geometry model's own ``collisionPairs`` are not read.

        The models are copied, so changing them afterwards does not change the robot. Such a robot
        pickles (for worker processes) through Pinocchio's own serialisation.
        """
        return cls._from_parts(parts_from_pinocchio(model_or_wrapper, collision_model, visual_model, tip=tip,
                                                    srdf=srdf, locked_joints=locked_joints))

    @classmethod
    def _from_parts(cls, parts: RobotParts, **build: Any) -> Robot:
        """A robot built by :meth:`_build` from parts already read (Pinocchio models, a hull robot's), not URDF text."""
        robot = cls.__new__(cls)
        robot._build(parts, **build)
        return robot

    @classmethod
    def from_urdf_string(cls, urdf_text: str, tip: str | None = None,
                         package_dirs: Sequence[str | os.PathLike] | None = None, **kwargs: Any) -> Robot:
        """Build a robot from URDF text (same arguments as :meth:`from_urdf`)."""
        return cls(urdf_text, tip=tip, package_dirs=package_dirs, **kwargs)

    @classmethod
    def planar(cls, link_lengths: Sequence[float], limits: float | Sequence[float] = math.pi / 2,
               *, link_radius: float = 0.0, name: str = "planar") -> Robot:
        """A planar arm of revolute z joints (the seed paper's kind); see :func:`armswarm.urdf.planar_urdf`."""
        from .urdf import planar_urdf

        return cls(planar_urdf(link_lengths, limits, link_radius=link_radius, name=name), source=f"<planar {name}>")

    @functools.cached_property
    def is_planar(self) -> bool:
        """True when every joint is revolute about one common axis (a planar arm, as in the seed paper)."""
        axes = self.tip_jacobian(np.clip(np.zeros(self.nq), self.lower, self.upper))[3:].T
        norms = np.linalg.norm(axes, axis=1)
        if np.any(norms < 1e-9):
            return False  # a prismatic joint, or one that does not move the tip
        unit = axes / norms[:, None]
        return bool(np.all(np.abs(unit @ unit[0]) > 1 - 1e-9))

    @functools.cached_property
    def has_meshes(self) -> bool:
        """True when some collision geometry is a triangle mesh (slow; see :attr:`convex_hulls`)."""
        return any(isinstance(o.geometry, coal.BVHModelBase) for o in self.collision_model.geometryObjects)

    @functools.cached_property
    def motion_radii(self) -> np.ndarray:
        """(nq,) how far a unit motion of each joint can move any point of the arm
        (:meth:`KinematicChain.motion_radii <armswarm.kinematics.KinematicChain.motion_radii>`); read-only."""
        radii = self.chain.motion_radii(self.collision_model)
        radii.flags.writeable = False
        return radii

    @functools.cached_property
    def workspace_radius(self) -> float:
        """No point of the arm's collision geometry (or its tip) is ever farther than this from the world
        origin (:meth:`KinematicChain.workspace_radius <armswarm.kinematics.KinematicChain.workspace_radius>`)."""
        return self.chain.workspace_radius(self.collision_model)

    @functools.cached_property
    def uniform_samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(configurations (M, nq), their tip poses (M, 4, 4)), read-only: ``FREE_SAMPLE_SIZE`` uniform
        configurations in the joint limits from a fixed seed (the same in every process), drawn once
        per robot; collision worlds pick their free ones (local solvers' seeds near a goal)."""
        from .collision import FREE_SAMPLE_SEED, FREE_SAMPLE_SIZE

        Q = np.random.default_rng(FREE_SAMPLE_SEED).uniform(self.lower, self.upper, size=(FREE_SAMPLE_SIZE, self.nq))
        if self.fast_arm is not None:
            from .fast.tip import tip_poses

            poses = tip_poses(Q, self.fast_arm.arm[0], self.fast_arm.arm[9])
        else:
            poses = self.fk_pose(Q)
        Q.flags.writeable = False
        poses.flags.writeable = False
        return Q, poses

    @functools.cached_property
    def tip_inside_body(self) -> bool:
        """True when the tip point lies in (or on) a collision geometry of its own rigid link (a flange on the
        last link): wherever the tip goes, that geometry holds it, so a tip goal inside an obstacle cannot
        be reached. False for a tool point in free space (between a gripper's open fingers)."""
        frame = self.model.frames[self.tip_frame_id]
        probe = coal.Sphere(1e-12)
        request = coal.DistanceRequest()
        for obj in self.collision_model.geometryObjects:
            if obj.parentJoint != frame.parentJoint:
                continue
            tip_in_geometry = obj.placement.actInv(frame.placement.translation)
            here = coal.Transform3s(np.eye(3), np.asarray(tip_in_geometry, dtype=float))
            if coal.distance(probe, here, obj.geometry, coal.Transform3s(), request, coal.DistanceResult()) <= 1e-9:
                return True
        return False

    @functools.cached_property
    def self_check_model(self) -> tuple:
        """(geometry model with the self-collision pairs, data, geometry data, (local ball centres (G, 3),
        radii (G,))) of the robot alone: light checks of a few configurations (collision worlds)."""
        return self._alone_model(self.self_pair_indices)

    @functools.cached_property
    def placement_model(self) -> tuple:
        """:attr:`self_check_model` without the pairs (placements only: self-collision off)."""
        return self._alone_model([])

    def _alone_model(self, pairs: list[tuple[int, int]]) -> tuple:
        geometry = self.collision_model.copy()
        geometry.removeAllCollisionPairs()
        for a, b in pairs:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        gdata = pin.GeometryData(geometry)
        for request in gdata.collisionRequests:
            request.enable_contact = True
        centers, radii = [], []
        for obj in geometry.geometryObjects:
            obj.geometry.computeLocalAABB()
            centers.append(np.asarray(obj.geometry.aabb_center, dtype=float))
            radii.append(float(obj.geometry.aabb_radius))
        return geometry, self.model.createData(), gdata, (np.array(centers).reshape(-1, 3), np.array(radii))

    @functools.cached_property
    def fast_arm(self) -> Any:
        """The robot's fast conservative model (:class:`armswarm.fast.model.FastArm`: its kinematics and
        convex bodies with sphere covers, which contain the collision geometry), built once; None when
        a joint or a collision shape has no conservative form (``fast_arm_unavailable`` says why), and
        the exact geometry is used alone. A hull robot shares its robot's."""
        exact = self.__dict__.get("_exact_robot")
        if exact is not None:
            return exact.fast_arm
        from .fast.geometry import UnsupportedGeometry
        from .fast.model import FastArm

        try:
            return FastArm(self)
        except UnsupportedGeometry as exc:
            self.fast_arm_unavailable = str(exc)
            return None

    @functools.cached_property
    def convex_hulls(self) -> Robot:
        """This robot with each mesh collision geometry replaced by its convex hull (coal + qhull); built once.

        A hull contains its mesh, so a configuration or motion that is free with hulls is free
        with the meshes: the planner searches with hulls (several times faster) and verifies the
        answer on the exact meshes. It checks the same self-collision pairs; a link whose hull
        would touch another in the reference configuration keeps its exact mesh (listed in
        ``exact_mesh_links``). A robot without meshes is its own hull robot.
        """
        if not self.has_meshes:
            return self
        exact = list(self.collision_model.geometryObjects)
        keep_mesh: set[int] = set()
        while True:
            hulls = pin.GeometryModel()
            for i, obj in enumerate(exact):
                shape = obj.geometry
                if isinstance(shape, coal.BVHModelBase) and i not in keep_mesh:
                    shape.buildConvexHull(True, "Qt")  # qhull; triangles give the support search its neighbours
                    obj = pin.GeometryObject(obj.name, obj.parentJoint, obj.parentFrame, obj.placement, shape.convex)
                hulls.addGeometryObject(obj)
            kept, _ = drop_touching_pairs(self.model, hulls, self.self_pair_indices, self.reference_pin)
            touching = {i for pair in set(self.self_pair_indices) - set(kept) for i in pair} - keep_mesh
            if not touching:
                break
            keep_mesh |= touching
        parts = dataclasses.replace(self._parts, collision_model=hulls, tip=self.tip,
                                    init_args={**self._init_args, "convex_hulls": True})
        return Robot._from_parts(parts, hulls_of=self, exact_mesh_links=sorted(exact[i].name for i in keep_mesh))

    def with_convex_hulls(self) -> Robot:
        """:attr:`convex_hulls` (kept for callers of the method form)."""
        return self.convex_hulls

    def __reduce__(self):  # rebuilt from the URDF text (or Pinocchio's serialisation): robots cross processes
        if self.urdf_text is None:
            return (_rebuild_pinocchio_robot, (self._pinocchio_models, self._init_args))
        return (_rebuild_robot, (self.urdf_text, self._init_args))

    def _read_joints(self, source: str) -> None:
        model = self.model
        lower, upper, names, unbounded = [], [], [], []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise RobotModelError(
                    f"{source}: joint {model.names[jid]!r} ({joint.shortname()}) has {joint.nv} degrees of "
                    "freedom; only 1-DOF joints (revolute, continuous, prismatic) are supported"
                )
            names.append(model.names[jid])
            if joint.nq == 2:  # continuous joint: Pinocchio stores (cos, sin)
                lo, hi = -FREE_TURNS_RAD, FREE_TURNS_RAD
                unbounded.append((joint.idx_q, joint.idx_v))
            else:
                lo, hi = float(model.lowerPositionLimit[joint.idx_q]), float(model.upperPositionLimit[joint.idx_q])
                if abs(lo) >= _HUGE_LIMIT or abs(hi) >= _HUGE_LIMIT:
                    if is_prismatic(joint):
                        raise RobotModelError(f"{source}: prismatic joint {model.names[jid]!r} has no finite limits")
                    lo, hi = max(lo, -FREE_TURNS_RAD), min(hi, FREE_TURNS_RAD)
                if not lo < hi:
                    raise RobotModelError(
                        f"{source}: joint {model.names[jid]!r} has lower limit {lo} >= upper limit {hi}")
            lower.append(lo)
            upper.append(hi)
        self.nq = model.nv
        self.joint_names = names
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.lower.flags.writeable = False
        self.upper.flags.writeable = False
        vel = np.array(model.velocityLimit, dtype=float)
        self.velocity_limits = np.where((vel > 0) & (vel < _HUGE_LIMIT), vel, np.nan)
        self._unbounded = unbounded
        self.continuous = np.zeros(len(names), dtype=bool)
        self.continuous[[iv for _, iv in unbounded]] = True
        self.continuous.flags.writeable = False
        self.neutral_pin = pin.neutral(model)
        # "neutral" for dropping self-collision pairs in contact: zeros clipped into the limits
        self.reference_pin = self.to_pinocchio(np.clip(np.zeros((1, self.nq)), self.lower, self.upper))[0]

    def _pick_tip(self, tip: str | None) -> tuple[str, int]:
        model = self.model
        bodies = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
        if tip is not None:
            if not model.existFrame(tip):
                raise FrameNotFoundError(tip, [model.frames[i].name for i in bodies])
            return tip, self._frame_id(tip)
        # The last link of the chain: deepest parent joint; among those, the last one the URDF lists.
        depth = {j: len(chain_to(model, j)) for j in range(model.njoints)}
        best = max(bodies, key=lambda i: (depth[model.frames[i].parentJoint], i))
        return model.frames[best].name, best

    # ----------------------------------------------------------------- configuration helpers
    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, tip={self.tip!r}, reach={self.reach:.4g})"

    def as_batch(self, Q: Any, what: str = "Q") -> tuple[np.ndarray, bool]:
        """Validate ``Q`` as (S, nq) or (nq,) finite joint coordinates; return (2-D array, was_single)."""
        if type(Q) is np.ndarray and Q.dtype == np.float64:  # the fast path of internal callers
            arr = Q
        else:  # strings, None, dicts, ragged lists: an InvalidInputError, never a raw ValueError
            arr = checks.real_array(Q, what, f"joint coordinates of shape (S, {self.nq}) or ({self.nq},)",
                                    finite=False)
        single = arr.ndim == 1
        if single:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.nq:
            raise InvalidInputError(
                f"{what} must have shape (S, {self.nq}) or ({self.nq},) for {self.name!r}, got {np.shape(Q)}")
        if not np.isfinite(arr).all():
            raise InvalidInputError(f"{what} contains NaN or infinite joint values")
        if not arr.flags.c_contiguous:
            arr = np.ascontiguousarray(arr)
        return arr, single

    def to_pinocchio(self, Q: np.ndarray) -> np.ndarray:
        """(S, nq) joint coordinates -> (S, model.nq) Pinocchio configurations ((cos, sin) for continuous)."""
        if not self._unbounded:
            return Q
        out = np.empty((len(Q), self.model.nq))
        mask = np.ones(self.model.nq, dtype=bool)
        for iq, iv in self._unbounded:
            out[:, iq], out[:, iq + 1] = np.cos(Q[:, iv]), np.sin(Q[:, iv])
            mask[[iq, iq + 1]] = False
        out[:, mask] = np.delete(Q, [iv for _, iv in self._unbounded], axis=1)
        return out

    def within_limits(self, Q: Any) -> np.ndarray:
        """(S,) bool: every coordinate inside [lower, upper]."""
        arr, single = self.as_batch(Q)
        ok = np.all((arr >= self.lower) & (arr <= self.upper), axis=1)
        return ok[0] if single else ok

    def clip(self, Q: Any) -> np.ndarray:
        """``Q`` clipped to the joint limits."""
        arr, single = self.as_batch(Q)
        out = np.clip(arr, self.lower, self.upper)
        return out[0] if single else out

    # ----------------------------------------------------------------- kinematics
    def fk_pose(self, Q: Any, frame: str | None = None) -> np.ndarray:
        """Placements of the tip (or ``frame``) as homogeneous matrices: (S, nq) -> (S, 4, 4); (nq,) -> (4, 4)."""
        return self._forward(Q, frame, pose=True)

    def fk(self, Q: Any, frame: str | None = None) -> np.ndarray:
        """Tip (or ``frame``) positions in the world frame: (S, nq) -> (S, 3); (nq,) -> (3,)."""
        return self._forward(Q, frame, pose=False)

    def _forward(self, Q: Any, frame: str | None, *, pose: bool) -> np.ndarray:
        arr, single = self.as_batch(Q)
        fid = self.tip_frame_id if frame is None else self._frame_id(frame)
        out = forward(self.model, self._data, self.to_pinocchio(arr), fid, pose=pose)
        return out[0] if single else out

    def link_positions(self, q: Any) -> np.ndarray:
        """World positions of every joint origin along the tip's chain, then the tip: (len(chain) + 1, 3)."""
        arr, _ = self.as_batch(q, "q")
        pin.forwardKinematics(self.model, self._data, self.to_pinocchio(arr)[0])
        return self.chain.joint_positions(self._data)

    def tip_jacobian(self, q: Any) -> np.ndarray:
        """(6, nq) Jacobian of the tip, linear rows first, in the world-aligned tip frame."""
        arr, _ = self.as_batch(q, "q")
        qp = self.to_pinocchio(arr)[0]
        J = pin.computeFrameJacobian(self.model, self._data, qp, self.tip_frame_id, pin.LOCAL_WORLD_ALIGNED)
        return np.array(J).reshape(6, self.model.nv)  # eigenpy gives a 6x1 matrix as shape (6,)

    def pose_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unchecked, for inner loops: the tip's (rotation (3, 3), position (3,), Jacobian (6, nq), linear
        rows first, world-aligned) from one forward pass. ``q`` must be a finite (nq,) float array."""
        model, data, fid = self.model, self._data, self.tip_frame_id
        pin.computeJointJacobians(model, data, q if not self._unbounded else self.to_pinocchio(q[None, :])[0])
        placement = pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        return placement.rotation, placement.translation, J if J.ndim == 2 else J[:, None]  # nq = 1: (6,)

    def _frame_id(self, frame: str) -> int:
        """Frame id by name; a link (BODY frame) wins when a joint has the same name."""
        matches = [i for i, f in enumerate(self.model.frames) if f.name == frame]
        if not matches:
            raise FrameNotFoundError(frame, [f.name for f in self.model.frames])
        bodies = [i for i in matches if self.model.frames[i].type == pin.FrameType.BODY]
        return (bodies or matches)[0]

    # ----------------------------------------------------------------- collision
    def collision_world(self, obstacles: ObstacleLike = None, *, self_collision: bool = True,
                        margin: float = 0.0, padding: float = 0.0, allowed_contacts: Any = ()) -> CollisionWorld:
        """This robot bound to ``obstacles``: the :class:`~armswarm.collision.CollisionWorld` that answers
        every collision query; built once per (scene, self_collision, margin, padding, allowed_contacts)
        and cached here."""
        scene, allowed = as_scene(obstacles), contact_pairs(allowed_contacts)
        key = (scene, bool(self_collision), float(margin), float(padding), allowed)
        world = self._worlds.get(key)
        if world is None:
            world = CollisionWorld(self, scene, self_collision=self_collision, margin=margin, padding=padding,
                                   allowed_contacts=allowed)
            self._worlds[key] = world
            if len(self._worlds) > _MAX_CACHED_WORLDS:
                self._worlds.popitem(last=False)
        else:
            self._worlds.move_to_end(key)
        return world

    def in_collision(self, Q: Any, obstacles: ObstacleLike = None, *, self_collision: bool = True,
                     margin: float = 0.0) -> np.ndarray:
        """True where a link touches an obstacle or a non-adjacent link: (S, nq) -> (S,) bool; (nq,) -> bool.

        With ``margin`` > 0, a link closer than ``margin`` to an obstacle (``2 * margin`` to another
        link) counts as colliding: a conservative check for motions between samples.
        """
        return self.collision_world(obstacles, self_collision=self_collision, margin=margin).in_collision(Q)

    def any_in_collision(self, Q: Any, obstacles: ObstacleLike = None, *, self_collision: bool = True,
                         margin: float = 0.0) -> bool:
        """``in_collision(Q, ...).any()``, stopping at the first colliding configuration (in order)."""
        return self.collision_world(obstacles, self_collision=self_collision, margin=margin).any_in_collision(Q)

    def clearance(self, Q: Any, obstacles: ObstacleLike = None, *, self_collision: bool = True) -> np.ndarray:
        """Minimum signed distance over links vs obstacles and self pairs (negative = penetration).

        (S, nq) -> (S,); (nq,) -> float. ``inf`` when there is nothing to collide with.
        """
        return self.collision_world(obstacles, self_collision=self_collision).clearance(Q)

    def colliding_pairs(self, q: Any, obstacles: ObstacleLike = None) -> list[tuple[str, str]]:
        """Names of the (link, obstacle-or-link) pairs in contact at one configuration."""
        return self.collision_world(obstacles).colliding_pairs(q)


def _rebuild_pinocchio_robot(models: tuple, init_args: dict[str, Any]) -> Robot:
    args = dict(init_args)
    hulls, attached = args.pop("convex_hulls", False), args.pop("attached", ())
    return _rebuilt(Robot.from_pinocchio(models, **args), attached, hulls)


def _rebuild_robot(urdf_text: str, init_args: dict[str, Any]) -> Robot:
    args = dict(init_args)
    hulls, attached = args.pop("convex_hulls", False), args.pop("attached", ())
    if args.get("urdf_path") and not Path(args["urdf_path"]).is_file():
        args["urdf_path"] = None  # another machine: rebuild from the text alone
    return _rebuilt(Robot(urdf_text, **args), attached, hulls)


def _rebuilt(robot: Robot, attached: tuple, hulls: bool) -> Robot:
    """``robot`` carrying ``attached`` (its hull robot with ``hulls``): the robot a pickle held."""
    robot = robot_with(robot, attached)
    return robot.convex_hulls if hulls else robot


def as_robot(value: Any, what: str = "robot") -> Robot:
    """``value`` when it is a :class:`Robot`, else :class:`~armswarm.InvalidInputError` saying how to make one."""
    if isinstance(value, Robot):
        return value
    if pinocchio_parts(value) is not None:  # converted once by the caller, so its collision caches last
        raise InvalidInputError(
            f"{what} must be an armswarm.Robot, got a Pinocchio {type(value).__name__}: convert it once with "
            "robot = aw.Robot.from_pinocchio(model_or_wrapper, tip=..., locked_joints=...) and pass that")
    raise InvalidInputError(f"{what} must be an armswarm.Robot (aw.load_robot(name) or aw.Robot.from_urdf(path)), "
                            f"got {type(value).__name__}")

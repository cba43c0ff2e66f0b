"""The fast model of one robot: its kinematics and conservative collision bodies as flat arrays.

:class:`FastArm` is made automatically from any :class:`~armswarm.Robot` (``robot.fast_arm``, built once
and cached on the robot) that has only revolute and prismatic joints and collision shapes of the kinds
:mod:`armswarm.fast.geometry` knows (meshes, convex, boxes, cylinders, capsules, spheres): the joint
tree as Pinocchio has it (placements, axes), and per collision geometry a :class:`Body` (its hull and a
sphere cover, which contain it) in its joint's frame. Its *components* are what the kernels report a
clearance for: each moving body against the obstacles, then each self-collision pair of the robot
(``robot.self_pair_indices``). ``motion_radii[k]`` bounds, per joint, how far a unit motion of that
joint moves any point of component k's body (relative to its partner, for a pair: joints above both
move them together and count 0).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..kinematics import is_prismatic
from . import layout
from .geometry import MAX_SPHERES_PER_BODY, Body, UnsupportedGeometry, body_of
from .tip import TIP_JOINT, TIP_PLACEMENT, TIP_WIDTH


def _joint_axis(model: pin.Model, jid: int) -> tuple[int, np.ndarray]:
    """(0 revolute / 1 prismatic, unit axis in the joint frame) of a 1-DOF joint, from its motion subspace."""
    joint = model.joints[jid]
    name = joint.shortname()
    data = joint.createData()
    joint.calc(data, pin.neutral(model))
    motion = np.asarray(data.S, dtype=float).reshape(6)
    if is_prismatic(joint):
        kind, axis = 1, motion[:3]
    elif name.startswith("JointModelR"):  # RX/RY/RZ, unaligned, unbounded (continuous)
        kind, axis = 0, motion[3:]
    else:
        raise UnsupportedGeometry(f"joint {model.names[jid]!r} ({name}) is neither revolute nor prismatic")
    norm = float(np.linalg.norm(axis))
    if not norm > 0:
        raise UnsupportedGeometry(f"joint {model.names[jid]!r} has no axis")
    return kind, axis / norm


class FastArm:
    """Kinematics and conservative bodies of a robot as arrays for the compiled kernels (module docstring).

    Attributes:
        arm: the tuple the kernels take.
        bodies: one :class:`Body` per collision geometry (joint frame).
        names: the collision geometries' names; ``moving``: indices of those on a moving joint;
            ``pairs``: (P, 2) the self-collision pairs; ``n_components`` = len(moving) + len(pairs).
        component_names: a name per component (a body's, or ``"a/b"`` for a pair).
        fixed: indices of bodies fixed to the world (they enter only the self pairs).
    """

    def __init__(self, robot: Any, max_spheres: int = MAX_SPHERES_PER_BODY):
        model, geometry = robot.model, robot.collision_model
        joints = _joint_rows(model)
        bodies, gjoint, names = _collision_bodies(geometry, max_spheres)
        self.bodies: list[Body] = bodies
        self.names = names
        balls = [b.bounding_sphere() for b in bodies]
        self.moving = np.flatnonzero(gjoint >= 0).astype(np.int64)
        self.fixed = np.flatnonzero(gjoint < 0).astype(np.int64)
        self.pairs = np.array(robot.self_pair_indices, dtype=np.int64).reshape(-1, 2)
        self.n_components = len(self.moving) + len(self.pairs)
        self.component_names = [names[g] for g in self.moving] + [f"{names[a]}/{names[b]}" for a, b in self.pairs]
        mrad = _motion_radii(robot, balls, gjoint, self.moving, self.pairs)
        self.motion_radii = mrad
        self.nq = model.nv
        self.reach = float(robot.reach)
        rows, sph, hv, hstart = _body_rows(bodies, balls, gjoint)
        adj_start, adj = _adjacency(bodies, hstart)
        tip = _tip_row(model.frames[robot.tip_frame_id])
        self.planar = bool(robot.is_planar)
        self.arm = (joints, rows, sph, hv, adj_start, adj, self.moving, self.pairs, mrad, tip)
        # (writeable on purpose: numba types read-only arrays apart, which would compile every kernel twice)

    def __repr__(self) -> str:
        return (f"FastArm({len(self.bodies)} bodies, {len(self.arm[2])} spheres, {len(self.arm[3])} hull vertices, "
                f"{self.n_components} components)")


def _joint_rows(model: pin.Model) -> np.ndarray:
    """The joints' rows (layout ``ARM_*``): parent, kind, index in q, axis, placement in the parent's frame."""
    nj = model.njoints - 1
    jparent = np.array([model.parents[j] - 1 for j in range(1, nj + 1)], dtype=np.int64)
    jplace = np.array([model.jointPlacements[j].homogeneous[:3] for j in range(1, nj + 1)], dtype=float)
    kinds, axes = zip(*(_joint_axis(model, j) for j in range(1, nj + 1)))
    jq = np.array([model.joints[j].idx_v for j in range(1, nj + 1)], dtype=np.int64)
    joints = np.zeros((nj, layout.ARM_WIDTH))
    joints[:, layout.ARM_PARENT] = jparent
    joints[:, layout.ARM_KIND] = kinds
    joints[:, layout.ARM_Q] = jq
    joints[:, layout.ARM_AXIS:layout.ARM_AXIS + 3] = axes
    joints[:, layout.ARM_PLACEMENT:layout.ARM_PLACEMENT + 12] = jplace.reshape(nj, 12)
    return joints


def _collision_bodies(geometry: pin.GeometryModel, max_spheres: int) -> tuple[list[Body], np.ndarray, list[str]]:
    """(a :class:`Body` per collision geometry, its joint's index (-1: the world), its name)."""
    bodies, gjoint, names = [], [], []
    for obj in geometry.geometryObjects:
        placement = obj.placement
        try:
            body = body_of(obj.geometry, placement.rotation, placement.translation, max_spheres)
        except UnsupportedGeometry as exc:
            raise UnsupportedGeometry(f"collision geometry {obj.name!r}: {exc}") from None
        bodies.append(body)
        gjoint.append(obj.parentJoint - 1)
        names.append(obj.name)
    return bodies, np.array(gjoint, dtype=np.int64), names


def _motion_radii(robot: Any, balls: list[tuple[np.ndarray, float]], gjoint: np.ndarray, moving: np.ndarray,
                  pairs: np.ndarray) -> np.ndarray:
    """(components, nv): per component, how far a unit motion of each joint moves any point of its body's
    ball (of both balls for a self pair, the joints above both counting 0)."""
    model, chain = robot.model, robot.chain
    body_radii = np.zeros((len(balls), model.nv))
    for g, (center, radius) in enumerate(balls):
        if gjoint[g] >= 0:
            body_radii[g] = chain.point_radii(int(gjoint[g]) + 1, float(np.linalg.norm(center)) + radius)
    radii = [body_radii[g] for g in moving]
    for a, b in pairs:
        common = set(_ancestors(model, int(gjoint[a]) + 1)) & set(_ancestors(model, int(gjoint[b]) + 1))
        both = body_radii[a] + body_radii[b]
        for jid in common:
            both[model.joints[jid].idx_v] = 0.0
        radii.append(both)
    return np.array(radii, dtype=float).reshape(len(moving) + len(pairs), model.nv)


def _body_rows(bodies: list[Body], balls: list[tuple[np.ndarray, float]], gjoint: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(the bodies' rows (layout ``BODY_*``), every sphere (S, 4), every hull vertex (V, 3), each body's
    first vertex row and the end (B + 1,))."""
    gball = np.array([[*c, r] for c, r in balls], dtype=float).reshape(-1, 4)
    sph = np.concatenate([b.spheres for b in bodies]) if bodies else np.zeros((0, 4))
    sstart = np.concatenate([[0], np.cumsum([len(b.spheres) for b in bodies])]).astype(np.int64)
    hv = np.concatenate([b.vertices for b in bodies]) if bodies else np.zeros((0, 3))
    hstart = np.concatenate([[0], np.cumsum([len(b.vertices) for b in bodies])]).astype(np.int64)
    hround = np.array([b.rounding for b in bodies], dtype=float)
    rows = np.zeros((len(bodies), layout.BODY_WIDTH))
    rows[:, layout.BODY_JOINT] = gjoint
    rows[:, layout.BODY_BALL:layout.BODY_BALL + 4] = gball
    rows[:, layout.BODY_ROUNDING] = hround
    rows[:, layout.BODY_S0], rows[:, layout.BODY_S1] = sstart[:-1], sstart[1:]
    rows[:, layout.BODY_H0], rows[:, layout.BODY_H1] = hstart[:-1], hstart[1:]
    return rows, sph, hv, hstart


def _tip_row(frame: pin.Frame) -> np.ndarray:
    """The tip frame's row (layout ``TIP_*``): its joint, its placement in that joint's frame."""
    tip = np.zeros(TIP_WIDTH)
    tip[TIP_JOINT] = frame.parentJoint - 1
    tip[TIP_PLACEMENT:TIP_PLACEMENT + 12] = frame.placement.homogeneous[:3].reshape(12)
    return tip


def _ancestors(model: pin.Model, jid: int) -> list[int]:
    """Joint ids from ``jid`` up to the root (``jid`` included; [] for the universe)."""
    out = []
    while jid:
        out.append(jid)
        jid = model.parents[jid]
    return out


def _adjacency(bodies: list[Body], hstart: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The hulls' vertex graphs in CSR form over the global vertex index (for hill-climbing supports)."""
    neighbours: list[list[int]] = []
    for body, offset in zip(bodies, hstart[:-1]):
        local: list[list[int]] = [[] for _ in range(len(body.vertices))]
        if len(body.normals):
            for a, b in body.edges:
                local[a].append(int(b) + int(offset))
                local[b].append(int(a) + int(offset))
        neighbours.extend(local)
    start = np.concatenate([[0], np.cumsum([len(n) for n in neighbours])]).astype(np.int64)
    flat = np.array([k for n in neighbours for k in n], dtype=np.int64)
    return start, flat

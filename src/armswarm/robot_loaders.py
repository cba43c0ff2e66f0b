"""Reading a robot's description: a URDF (text or file) or Pinocchio models, its SRDF, the joints to lock.

Each loader checks what it is given and returns a :class:`RobotParts`: the (locked) Pinocchio model
and collision geometry with everything else a :class:`~armswarm.Robot` is built from
(``Robot._build``, the one constructor path). The SRDF's named states are read once the robot
knows its joints and limits (:func:`read_named_states`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InvalidInputError, RobotFileNotFoundError, RobotModelError, UnknownChoiceError
from .kinematics import chain_to

# A gripper's fingers: each branch of joints off the hand is at most this many joints long.
MAX_FINGER_JOINTS = 2


@dataclass(frozen=True)
class RobotParts:
    """Everything a robot is built from, as a loader read it (the attributes of the same names on
    :class:`~armswarm.Robot`; ``pinocchio_models`` and ``init_args`` are what it pickles by)."""

    name: str
    source: str
    model: pin.Model  # after locking the joints
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel | None
    tip: str | None  # as given, or as chosen for a chain that ends in a gripper
    locked_joints: dict[str, float]
    srdf_path: Path | None
    init_args: dict[str, Any]
    urdf_text: str | None = None
    urdf_path: Path | None = None
    package_dirs: tuple[str, ...] = ()
    pinocchio_models: tuple | None = None
    attached: tuple = ()  # armswarm.attached.Attached objects, their pieces last in collision_model


def read_urdf_file(path: str | os.PathLike) -> tuple[str, Path]:
    """(the URDF's text, its path): refused when the file is missing or not UTF-8 text."""
    path = Path(path)
    if not path.is_file():
        raise RobotFileNotFoundError(f"URDF file not found: {path}")
    try:
        return path.read_bytes().decode("utf-8"), path
    except UnicodeDecodeError as exc:
        raise RobotModelError(f"URDF file {path} is not valid UTF-8 text (byte {exc.start})") from None


def parse_urdf_xml(text: str, source: str) -> ET.Element:
    """The URDF's root ``<robot>`` element; a :class:`RobotModelError` for malformed XML or another root."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotModelError(f"malformed URDF XML in {source}: {exc}") from None
    if root.tag != "robot":
        raise RobotModelError(f"{source} is not a URDF: the root element is <{root.tag}>, expected <robot>")
    return root


def parts_from_urdf(
    urdf_text: str,
    *,
    tip: str | None,
    package_dirs: Sequence[str | os.PathLike] | None,
    srdf: str | os.PathLike | None,
    locked_joints: Mapping[str, float] | None,
    source: str,
    urdf_path: str | os.PathLike | None,
) -> RobotParts:
    """A robot's parts from URDF text (read from ``urdf_path`` when given, so relative mesh paths resolve)."""
    root = parse_urdf_xml(urdf_text, source)
    path = None if urdf_path is None else Path(urdf_path).resolve()
    dirs = [str(Path(d).resolve()) for d in (package_dirs or [])]
    if path is not None:
        dirs.append(str(path.parent))
    init_args: dict[str, Any] = dict(
        tip=tip, package_dirs=dirs, srdf=None if srdf is None else str(srdf),
        locked_joints=None if locked_joints is None else dict(locked_joints), source=source,
        urdf_path=None if path is None else str(path),
    )
    try:
        if path is not None:
            model = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=list(dirs))
        else:
            model = pin.buildModelFromXML(urdf_text)
            geometry = pin.buildGeomFromUrdfString(model, urdf_text, pin.COLLISION, package_dirs=list(dirs))
    except (ValueError, RuntimeError) as exc:
        raise RobotModelError(f"cannot build a robot from {source}: {exc}") from None
    return _finish(root.get("name", "robot"), source, model, geometry, None, tip, srdf, locked_joints, init_args,
                   urdf_text=urdf_text, urdf_path=path, package_dirs=tuple(dirs))


def parts_from_pinocchio(
    model_or_wrapper: Any,
    collision_model: pin.GeometryModel | None,
    visual_model: pin.GeometryModel | None,
    *,
    tip: str | None,
    srdf: str | os.PathLike | None,
    locked_joints: Mapping[str, float] | None,
) -> RobotParts:
    """A robot's parts from Pinocchio models (see :meth:`Robot.from_pinocchio <armswarm.Robot.from_pinocchio>`),
    on private copies: the caller may go on changing theirs."""
    parts = pinocchio_parts(model_or_wrapper)
    if parts is None:
        raise InvalidInputError(
            "from_pinocchio needs a pin.RobotWrapper, a pin.Model (with collision_model=...) or a tuple "
            f"(model, collision_model[, visual_model]), got {type(model_or_wrapper).__name__}")
    model, own_collision, own_visual = parts
    collision_model = own_collision if collision_model is None else collision_model
    visual_model = own_visual if visual_model is None else visual_model
    if not isinstance(collision_model, pin.GeometryModel):
        raise InvalidInputError(
            "from_pinocchio needs the robot's collision geometry: pass collision_model= a pin.GeometryModel "
            "(e.g. pin.buildGeomFromUrdf(model, urdf_path, pin.COLLISION)), "
            f"got {type(collision_model).__name__}")
    if visual_model is not None and not isinstance(visual_model, pin.GeometryModel):
        raise InvalidInputError(
            f"visual_model must be a pin.GeometryModel or None, got {type(visual_model).__name__}")
    model, collision_model = pin.Model(model), collision_model.copy()
    visual_model = None if visual_model is None else visual_model.copy()
    name = model.name or "robot"
    originals = (pin.Model(model), collision_model.copy(), None if visual_model is None else visual_model.copy())
    init_args = dict(tip=tip, srdf=None if srdf is None else str(srdf),
                     locked_joints=None if locked_joints is None else dict(locked_joints))
    return _finish(name, f"<pinocchio model {name}>", model, collision_model, visual_model, tip, srdf,
                   locked_joints, init_args, pinocchio_models=originals)


def _finish(name: str, source: str, model: pin.Model, geometry: pin.GeometryModel,
            visual: pin.GeometryModel | None, tip: str | None, srdf: str | os.PathLike | None,
            locked_joints: Mapping[str, float] | None, init_args: dict[str, Any], **rest: Any) -> RobotParts:
    """Lock the joints (a gripper's fingers when neither ``tip`` nor ``locked_joints`` is given), check
    that something moves and that the SRDF exists: the steps URDF and Pinocchio robots share."""
    if tip is None and locked_joints is None:  # a chain that ends in a gripper: lock its fingers
        gripper = gripper_fingers(model)
        if gripper is not None:
            locked_joints, tip = gripper
    locked = dict(locked_joints or {})
    if locked_joints:
        model, (geometry, *visuals) = lock_joints(model, [geometry] + ([visual] if visual is not None else []),
                                                  locked_joints, source)
        if visuals:
            visual = visuals[0]
    if model.nv == 0:
        raise RobotModelError(f"{source} has no movable joint: nothing to plan for")
    if srdf is not None and not Path(srdf).is_file():
        raise RobotFileNotFoundError(f"SRDF file not found: {srdf}")
    return RobotParts(name=name, source=source, model=model, collision_model=geometry, visual_model=visual, tip=tip,
                      locked_joints=locked, srdf_path=None if srdf is None else Path(srdf).resolve(),
                      init_args=init_args, **rest)


def lock_joints(model: pin.Model, geometries: list[pin.GeometryModel], locked: Mapping[str, float], source: str
                ) -> tuple[pin.Model, list[pin.GeometryModel]]:
    """``model`` and ``geometries`` with the ``locked`` joints (name -> value) fixed: Pinocchio's reduced models."""
    q_ref = pin.neutral(model)
    ids = []
    movable = [n for n in model.names[1:]]
    for name, value in locked.items():
        if not model.existJointName(name):
            raise UnknownChoiceError(f"joint to lock in {source}", name, movable)
        jid = model.getJointId(name)
        if model.joints[jid].nq != 1:
            raise RobotModelError(f"can only lock 1-coordinate joints; {name!r} has {model.joints[jid].nq}")
        q_ref[model.joints[jid].idx_q] = float(value)
        ids.append(jid)
    reduced, reduced_geometries = pin.buildReducedModel(model, list(geometries), ids, q_ref)
    return reduced, list(reduced_geometries)


def gripper_fingers(model: pin.Model) -> tuple[dict[str, float], str] | None:
    """(joints to lock, tip frame) when ``model``'s chain ends in a gripper: the joints branch, below
    one joint (the hand's) of a chain of at least two, into two or more short branches (at most
    :data:`MAX_FINGER_JOINTS` joints each, one coordinate each): the fingers, locked at 0 clipped to their
    limits, and the tip on the hand's last body frame (the Panda: its two finger joints, and
    ``panda_hand_tcp``); else None."""
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)
    chains = [chain_to(model, j) for j in range(1, model.njoints) if not children[j]]
    if len(chains) < 2:
        return None
    common = 0
    while all(len(c) > common and c[common] == chains[0][common] for c in chains):
        common += 1
    if common < 2 or any(len(c) - common > MAX_FINGER_JOINTS for c in chains):
        return None
    hand = chains[0][common - 1]
    fingers = sorted({j for c in chains for j in c[common:]})
    if any(model.joints[j].nq != 1 for j in fingers):
        return None
    locked = {}
    for j in fingers:
        k = model.joints[j].idx_q
        locked[model.names[j]] = float(np.clip(0.0, model.lowerPositionLimit[k], model.upperPositionLimit[k]))
    frames = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY and f.parentJoint == hand]
    return (locked, model.frames[max(frames)].name) if frames else None


def pinocchio_parts(value: Any) -> tuple[pin.Model, Any, Any] | None:
    """(model, collision_model or None, visual_model or None) of a RobotWrapper, a pin.Model or a
    (model, collision[, visual]) tuple; None for anything else."""
    if isinstance(value, pin.Model):
        return value, None, None
    if isinstance(value, tuple) and 1 <= len(value) <= 3 and isinstance(value[0], pin.Model):
        return (*value, None, None)[:3]
    if isinstance(getattr(value, "model", None), pin.Model):  # pin.RobotWrapper (or one like it)
        return value.model, getattr(value, "collision_model", None), getattr(value, "visual_model", None)
    return None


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


def read_named_states(srdf_path: Path | None, joint_names: Sequence[str], reference: np.ndarray
                      ) -> dict[str, np.ndarray]:
    """The SRDF's ``group_state``s as read-only configurations (see :attr:`Robot.named_states
    <armswarm.Robot.named_states>`): each sets the joints it names among ``joint_names``, the others
    stay at ``reference``; {} without an SRDF."""
    if srdf_path is None:
        return {}
    try:
        root = ET.parse(srdf_path).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(f"malformed SRDF XML in {srdf_path}: {exc}") from None
    index = {name: i for i, name in enumerate(joint_names)}
    states: dict[str, np.ndarray] = {}
    for element in root.iter("group_state"):
        name = element.get("name")
        q, set_any = reference.copy(), False
        for joint in element.iter("joint"):
            i = index.get(joint.get("name", ""))
            if i is None:
                continue  # a locked joint (the fingers) or one of another chain
            try:
                q[i] = float(joint.get("value", "").split()[0])
            except (ValueError, IndexError):
                raise RobotModelError(f"{srdf_path}: group_state {name!r} gives joint "
                                      f"{joint.get('name')!r} the value {joint.get('value')!r}, not a number"
                                      ) from None
            set_any = True
        if name and set_any:
            q.flags.writeable = False
            states[name] = q
    return states

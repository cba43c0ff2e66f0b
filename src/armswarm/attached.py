"""Objects a robot carries (:class:`Attached`) and the contacts a plan allows (``allowed_contacts``).

:func:`robot_with` gives a robot that carries objects: a :class:`~armswarm.Robot` built through the one
constructor path (``Robot._build``) whose collision model holds each object's pieces as more
``pin.GeometryObject``\\ s, fixed to the joint of the link that holds it. Everything that reads the
robot's collision geometry then sees the object move with the link, with no change of its own: the
collision worlds, the fast model (built from that geometry), the convex-hull robot, the exact
re-check, the report's messages and the drawing. Self-collision pairs of an object: with every
robot geometry except those of its own link and of its ``touch_links``, and with the other objects.
Geometry rigidly fixed to the object (on the same joint) never moves relative to it: it is checked
once, when the robot is made, instead of in every query.

Allowed contacts are pairs (robot link or attached object, obstacle) whose touching is no collision
in a plan: the fingers and the box they grasp, the carried box and the table it is lifted from. A
collision world drops those (geometry, obstacle piece) pairs from every query (:func:`allowed_mask`).
The fast model checks every body against every obstacle and cannot leave pairs out, so a world with
allowed contacts has none: its checks and proofs run on coal alone (slower, as sound).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from . import checks
from .errors import InvalidInputError
from .obstacles import Obstacle

Mat4 = tuple[tuple[float, float, float, float], ...]
_IDENTITY4: Mat4 = tuple(tuple(float(x) for x in row) for row in np.eye(4))


# How many robot variants (one per set of carried objects) a robot keeps built.
CARRYING_CACHE = 8
_CACHE_LOCK = threading.RLock()

def _pose(value: Any) -> Mat4:
    """``value`` (None, a 4x4 rigid transform or a ``pin.SE3``) as a 4x4 tuple."""
    if value is None:
        return _IDENTITY4
    if isinstance(value, pin.SE3):
        value = value.homogeneous
    arr = checks.real_array(value, "Attached pose", "a 4x4 rigid transform (or a pin.SE3)")
    if arr.shape != (4, 4):
        raise InvalidInputError(f"Attached pose must be a 4x4 rigid transform (or a pin.SE3), got shape {arr.shape}")
    if not np.allclose(arr[3], [0, 0, 0, 1]):
        raise InvalidInputError(f"Attached pose must be a rigid transform with a last row 0 0 0 1, got {arr.tolist()}")
    arr = arr.copy()
    arr[:3, :3] = checks.rotation_matrix(arr[:3, :3], "Attached pose's rotation")  # as a goal's rotation is read
    return tuple(tuple(float(x) for x in row) for row in arr)


@dataclass(frozen=True, init=False)
class Attached:
    """An object that moves with a robot link: ``Attached(shape, link, pose=None, touch_links=(), name=None)``.

    Args:
        shape: an obstacle shape (:class:`~armswarm.Box`, :class:`~armswarm.Sphere`,
            :class:`~armswarm.Cylinder`, :class:`~armswarm.Capsule`, :class:`~armswarm.Mesh`, ...), its
            ``center`` and ``rotation`` read in the frame of ``link``.
        link: the URDF link that holds it (a link of the robot: checked by :func:`robot_with`).
        pose: the shape's placement in the link frame, a 4x4 rigid transform or a ``pin.SE3``, applied
            on top of its own ``center``/``rotation``; default identity.
        touch_links: robot links the object may touch (the fingers of a grasp); ``link`` may always.
        name: how messages and ``allowed_contacts`` name it; default the shape's ``name``, else
            ``"attached_<kind>"``.
    """

    shape: Obstacle
    link: str
    pose: Mat4
    touch_links: tuple[str, ...]
    name: str

    def __init__(self, shape: Obstacle, link: str, pose: Any = None, touch_links: Iterable[str] = (),
                 name: str | None = None):
        if not isinstance(shape, Obstacle):
            raise InvalidInputError("Attached shape must be an obstacle shape (aw.Box, aw.Sphere, aw.Cylinder, "
                                    f"aw.Capsule, aw.Prism, aw.Mesh), got {checks.short_repr(shape)}")
        if not isinstance(link, str):
            raise InvalidInputError(f"Attached link must be a link name (a string), got {checks.short_repr(link)}")
        touch = (touch_links,) if isinstance(touch_links, str) else tuple(touch_links)
        if not all(isinstance(t, str) for t in touch):
            raise InvalidInputError(f"Attached touch_links must be link names (strings), got {touch_links!r}")
        if name is None:
            name = shape.name or f"attached_{shape.kind}"
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"Attached name must be a non-empty string, got {checks.short_repr(name)}")
        for field, value in (("shape", shape), ("link", link), ("pose", _pose(pose)), ("touch_links", touch),
                             ("name", name)):
            object.__setattr__(self, field, value)


def as_attached(value: Any) -> tuple[Attached, ...]:
    """``value`` (None, one :class:`Attached` or several) as a tuple of them."""
    if value is None:
        return ()
    items = (value,) if isinstance(value, Attached) else tuple(value) if isinstance(value, Iterable) else None
    if items is None or not all(isinstance(a, Attached) for a in items):
        raise InvalidInputError("attached must be an aw.Attached(shape, link, ...) or a list of them, got "
                                f"{checks.short_repr(value)}")
    return items


def link_names(robot: Any) -> list[str]:
    """The robot's links (Pinocchio BODY frames), in the model's order."""
    return [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]


def attached_geometry(robot: Any) -> dict[int, str]:
    """Collision geometry index -> attached object name, for the objects ``robot`` carries ({} for none)."""
    items = getattr(robot, "attached", ())
    k = robot.collision_model.ngeoms - sum(len(a.shape.pieces()) for a in items)
    out = {}
    for item in items:
        for _ in item.shape.pieces():
            out[k] = item.name
            k += 1
    return out


def contact_names(robot: Any) -> list[str]:
    """Per collision geometry, the name an allowed contact gives it: its attached object's, else its link's."""
    objects = attached_geometry(robot)
    frames = robot.model.frames
    return [objects.get(k, frames[obj.parentFrame].name) for k, obj in enumerate(robot.collision_model.geometryObjects)]


def robot_with(robot: Any, attached: Any = ()) -> Any:
    """``robot`` carrying the ``attached`` objects (module docstring); ``robot`` itself for none.

    Built once per (robot, objects) and cached on ``robot`` (the :data:`CARRYING_CACHE` most recent), so
    that its hulls, fast model and collision worlds are built once too. A hull robot (``convex_hulls``)
    gives the hull robot of its robot's variant; a robot that already carries objects carries these as
    well.

    Raises:
        InvalidInputError: a link or touch link that is not one of the robot's (the message lists
            them), a name that is a link's or another object's, or an object that touches geometry
            fixed to it (on the same joint) that is not in its ``touch_links``.
    """
    items = as_attached(attached)
    if not items:
        return robot
    exact = robot.__dict__.get("_exact_robot")
    if exact is not None:
        return robot_with(exact, items).convex_hulls
    with _CACHE_LOCK:  # plans in several threads may share one robot
        cache = robot.__dict__.setdefault("_carrying", {})
        variant = cache.pop(items, None) or _carrying(robot, items)
        cache[items] = variant  # the most recent last: a program with ever new grasps keeps the last few only
        while len(cache) > CARRYING_CACHE:
            del cache[next(iter(cache))]
    return variant


def _carrying(robot: Any, items: tuple[Attached, ...]) -> Any:
    """A new robot: ``robot``'s parts with the objects' pieces added and their self-collision pairs."""
    model, geometry = robot.model, robot.collision_model.copy()
    links = link_names(robot)
    owners = contact_names(robot)
    taken = set(links) | set(owners) | {obj.name for obj in geometry.geometryObjects}
    pairs, carried = list(robot.self_pair_indices), set(attached_geometry(robot))
    for item in items:
        _check_names(robot, item, links, taken)
        taken.add(item.name)
        fid = model.getFrameId(item.link, pin.FrameType.BODY)
        frame = model.frames[fid]
        base = frame.placement * pin.SE3(np.array(item.pose))
        pieces = item.shape.pieces()
        first = geometry.ngeoms
        for k, (shape, placement) in enumerate(pieces):
            name = item.name if len(pieces) == 1 else f"{item.name}:{k}"
            piece = pin.GeometryObject(name, frame.parentJoint, fid, base * placement, shape.clone())
            geometry.addGeometryObject(piece)
            owners.append(item.name)
        for g in range(first, geometry.ngeoms):
            pairs += _object_pairs(geometry, owners, carried, g, first, item)
        carried |= set(range(first, geometry.ngeoms))
    parts = dataclasses.replace(robot._parts, collision_model=geometry, tip=robot.tip, attached=robot.attached + items,
                                init_args={**robot._init_args, "attached": robot.attached + items})
    return type(robot)._from_parts(parts, self_pairs=(pairs, robot.dropped_self_pairs))


def _check_names(robot: Any, item: Attached, links: list[str], taken: set[str]) -> None:
    for what, name in [("link", item.link)] + [("touch link", t) for t in item.touch_links]:
        if name not in links:
            raise InvalidInputError(f"Attached {item.name!r}: {what} {name!r} is not a link of {robot.name!r}; "
                                    f"its links: {', '.join(links)}")
    if item.name in taken:
        raise InvalidInputError(f"Attached name {item.name!r} is already taken by a link, a collision geometry or "
                                f"another object of {robot.name!r}: give the object another name= (or its shape "
                                "another name)")


def _object_pairs(geometry: pin.GeometryModel, owners: list[str], carried: set[int], g: int, first: int,
                  item: Attached) -> list[tuple[int, int]]:
    """The self-collision pairs of geometry ``g`` (a piece of ``item``, whose pieces start at ``first``)
    with the geometries before it (``carried``: those of other objects). Geometry on its joint never moves
    relative to it: a link's is checked here, once; another object's on the same joint is not checked."""
    objects = geometry.geometryObjects
    mine = objects[g]
    out = []
    for h in range(first):
        other = objects[h]
        if owners[h] == item.link or owners[h] in item.touch_links:
            continue
        if other.parentJoint != mine.parentJoint:
            out.append((h, g))
        elif h not in carried and _touch(other, mine):  # a link rigidly fixed to the object
            raise InvalidInputError(
                f"Attached {item.name!r} touches {owners[h]!r}, which is rigidly fixed to {item.link!r}: list "
                f"{owners[h]!r} in touch_links, or move the object (pose=)")
    return out


def _touch(a: pin.GeometryObject, b: pin.GeometryObject) -> bool:
    """True when two geometries on the same joint touch (their placements in that joint's frame)."""
    request = coal.CollisionRequest()
    request.enable_contact = True  # as collision.py asks: without it coal 3.0.3 misses some deep penetrations
    return coal.collide(a.geometry, coal.Transform3s(a.placement.rotation, a.placement.translation), b.geometry,
                        coal.Transform3s(b.placement.rotation, b.placement.translation), request,
                        coal.CollisionResult()) > 0


# ---------------------------------------------------------------------------------------------- contacts
def contact_pairs(value: Any) -> frozenset[tuple[str, str]]:
    """``allowed_contacts`` (None, or pairs ``(robot link or attached object, obstacle name)``) as a frozenset;
    the names are checked against a robot and a scene by :func:`allowed_mask`."""
    if value is None:
        return frozenset()
    pairs = list(value) if isinstance(value, Iterable) and not isinstance(value, str) else None
    if pairs is None or not all(isinstance(p, Sequence) and not isinstance(p, str) and len(p) == 2
                                and all(isinstance(n, str) for n in p) for p in pairs):
        raise InvalidInputError("allowed_contacts must be pairs (robot link or attached object name, obstacle name), "
                                f"e.g. [('panda_leftfinger', 'box')], got {checks.short_repr(value)}")
    return frozenset((str(a), str(b)) for a, b in pairs)


def allowed_mask(robot: Any, obstacle_names: Sequence[str], piece_obstacles: Sequence[int],
                 allowed: frozenset[tuple[str, str]]) -> np.ndarray:
    """(G, P) bool: True where robot geometry g and obstacle piece p (of obstacle ``piece_obstacles[p]``,
    named in ``obstacle_names``) form an allowed contact.

    Raises:
        InvalidInputError: a pair whose first name is not a link with collision geometry or an
            attached object of ``robot``, or whose second is not an obstacle of the scene.
    """
    if not allowed:
        return np.zeros((robot.collision_model.ngeoms, len(piece_obstacles)), dtype=bool)
    names = contact_names(robot)
    mask = np.zeros((len(names), len(piece_obstacles)), dtype=bool)
    robot_side, obstacles = list(dict.fromkeys(names)), set(obstacle_names)
    for a, b in sorted(allowed):
        if a not in robot_side:
            raise InvalidInputError(
                f"allowed contact ({a!r}, {b!r}): {a!r} is not a link with collision geometry or an attached object "
                f"of {getattr(robot, 'name', 'the robot')!r}; pairs are (robot link or attached object, obstacle), "
                f"those of the robot: {', '.join(robot_side)}")
        if b not in obstacles:
            raise InvalidInputError(f"allowed contact ({a!r}, {b!r}): {b!r} is not an obstacle of the scene; its "
                                    f"obstacles: {', '.join(obstacle_names) or 'none'}")
    for g, owner in enumerate(names):
        for p, index in enumerate(piece_obstacles):
            mask[g, p] = (owner, obstacle_names[index]) in allowed
    return mask

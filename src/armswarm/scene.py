"""Static obstacles and scenes, each obstacle a coal collision geometry in the world frame.

Units are the robot's units (the URDF's: metres for real arms, the paper's abstract units for the
planar arm). Every obstacle is an immutable, hashable value, so a :class:`Scene` can key the
collision-world cache of a :class:`~armswarm.Robot`.

Scene files (TOML or JSON) hold a ``name`` and a list of ``obstacles`` tables, each with a ``type``
(``box``, ``prism``, ``sphere``, ``capsule``, ``cylinder``, ``mesh``) and that type's fields; see
``examples/scenes/shelf.toml``. A mesh ``path`` is relative to the scene file. An optional
``[region]`` table (``center``, ``size``) names an axis-aligned box where goal tips are meant to lie
(the clutter benchmark's target region, :class:`Region`); it does not collide. The ``obstacles`` list
is required in a file, in both formats: a scene without obstacles says ``obstacles = []`` (TOML) or
``"obstacles": []`` (JSON), so an empty file, one of comments only, ``{}`` or a ``name`` alone is
refused rather than read as free space (a truncated or misspelt file must not make a plan
collision-free by accident); :meth:`Scene.to_file` writes the empty list.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Union

import coal
import numpy as np
import pinocchio as pin

from . import checks
from .errors import SceneError, SceneFileNotFoundError, UnknownChoiceError
from .moveit import WORLD_FRAMES, scene_data_from_moveit

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
_IDENTITY: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


#: The largest coordinate or length a scene may hold, in the robot's length unit: far beyond any arm's
#: reach, and small enough that coal's distances keep their precision (at 1e300 a far box "collides").
MAX_COORDINATE = 1e6


def _numbers(value: Any, what: str, expected: str) -> np.ndarray:
    """``value`` as a float array within :data:`MAX_COORDINATE`; a SceneError naming ``what`` otherwise."""
    arr = checks.real_array(value, what, expected, error=SceneError)
    if np.any(np.abs(arr) > MAX_COORDINATE):
        raise SceneError(f"{what} must be within +-{MAX_COORDINATE:g} (the robot's length unit), got {_short(value)}")
    return arr


_short = checks.short_repr


def _vec3(value: Any, what: str) -> Vec3:
    arr = _numbers(value, what, "3 finite numbers")
    if arr.shape != (3,):
        raise SceneError(f"{what} must be 3 finite numbers, got {_short(value)}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _name(value: Any) -> str:
    if not isinstance(value, str):
        raise SceneError(f"an obstacle name must be a string, got {_short(value)}")
    return value


_EYE3 = np.eye(3)
_ORTHONORMAL_TOL = 1e-6 + 1e-5 * _EYE3  # np.allclose(R R^T, I, atol=1e-6)'s bounds, without its overhead


def _rotation(value: Any) -> Mat3:
    """A rotation given as None, roll-pitch-yaw (3,) in rad, or a 3x3 matrix -> 3x3 tuple."""
    if value is None:
        return _IDENTITY
    arr = _numbers(value, "rotation", "roll-pitch-yaw (3 angles, rad) or a 3x3 matrix")
    if arr.shape == (3,):
        big = [float(a) for a in arr if abs(a) > 2 * math.pi]
        if big:  # no one writes a roll, pitch or yaw beyond a full turn in radians: these are degrees
            rad = [round(math.radians(a), 4) for a in arr.tolist()]
            raise SceneError(f"rotation {arr.tolist()} is roll, pitch, yaw in radians, and {big[0]:g} is more than a "
                             f"full turn (2 pi); if these are degrees, write rotation = {rad}")
        arr = pin.rpy.rpyToMatrix(*arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise SceneError(f"rotation must be roll-pitch-yaw (3 angles, rad) or a 3x3 matrix, got {value!r}")
    if not (np.abs(arr @ arr.T - _EYE3) <= _ORTHONORMAL_TOL).all() or np.linalg.det(arr) < 0:
        raise SceneError(f"rotation matrix is not a proper rotation (orthonormal, det +1): {arr.tolist()}")
    return tuple(tuple(float(x) for x in row) for row in arr)  # type: ignore[return-value]


def _positive(value: Any, what: str) -> float:
    arr = _numbers(value, what, "a finite number > 0")
    if arr.shape != ():
        raise SceneError(f"{what} must be a finite number > 0, got {_short(value)}")
    x = float(arr)
    if x <= 0:
        raise SceneError(f"{what} must be a finite number > 0, got {value!r}")
    return x


Piece = tuple[coal.CollisionGeometry, pin.SE3]


@dataclass(frozen=True)
class Obstacle:
    """Base of all obstacles: a rigid shape at ``center`` with ``rotation`` in the world frame."""

    kind: ClassVar[str] = ""

    def pieces(self) -> list[Piece]:
        """The obstacle as convex (or mesh) coal geometries with their world placements (built once)."""
        cached = self.__dict__.get("_pieces")
        if cached is None:
            cached = self._build_pieces()
            object.__setattr__(self, "_pieces", cached)
        return cached

    def _build_pieces(self) -> list[Piece]:
        raise NotImplementedError

    def __getstate__(self) -> dict[str, Any]:  # the cached coal geometry is rebuilt, not pickled
        return {k: v for k, v in self.__dict__.items() if k not in ("_pieces", "_piece_boxes")}

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form used by scene files; ``Obstacle.from_dict`` inverts it."""
        raise NotImplementedError

    def piece_boxes(self) -> np.ndarray:
        """(P, 2, 3): each piece's axis-aligned bounding box (lo, hi) in the world frame (built once, read-only)."""
        cached = self.__dict__.get("_piece_boxes")
        if cached is None:
            boxes = []
            for geometry, placement in self.pieces():
                geometry.computeLocalAABB()
                aabb = geometry.aabb_local
                corners = np.array(
                    [[x, y, z] for x in (aabb.min_[0], aabb.max_[0]) for y in (aabb.min_[1], aabb.max_[1])
                     for z in (aabb.min_[2], aabb.max_[2])]
                )
                world = corners @ placement.rotation.T + placement.translation
                boxes.append((world.min(axis=0), world.max(axis=0)))
            cached = np.array(boxes, dtype=float).reshape(-1, 2, 3)
            cached.flags.writeable = False
            object.__setattr__(self, "_piece_boxes", cached)
        return cached

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box (lo, hi) in the world frame."""
        boxes = self.piece_boxes()
        return boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)

    @staticmethod
    def from_dict(data: dict[str, Any], base_dir: Path | None = None) -> Obstacle:
        """Build an obstacle from its scene-file table (``type`` plus that type's fields).

        Every field must be one the type knows (a misspelt one gets a suggestion) and the required
        ones must be there: ``center`` for every type but ``prism`` (whose ``vertices`` are in the
        plane), ``size`` for a box, ``radius`` (and a capsule's ``length``), ``path`` for a mesh.
        """
        if not isinstance(data, dict):
            raise SceneError(f"each obstacle is a table with a 'type' and that type's fields, got {_short(data)}")
        data = dict(data)
        kind = data.pop("type", None)
        types = {cls.kind: cls for cls in (Box, Prism, Sphere, Capsule, Cylinder, Mesh)}
        if not isinstance(kind, str) or kind not in types:
            raise UnknownChoiceError("obstacle type", kind, types)
        cls = types[kind]
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        if kind == "prism":
            fields["vertices"] = fields.pop("vertices_xy")
        known = sorted(fields)
        for key in data:
            if key not in fields:
                close = difflib.get_close_matches(str(key), known, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise SceneError(f"a {kind} obstacle has no field {key!r}{hint} (its fields: type, "
                                 f"{', '.join(known)})")
        required = [name for name, f in fields.items()
                    if name == "center" or (f.default is dataclasses.MISSING
                                            and f.default_factory is dataclasses.MISSING)]
        missing = [name for name in required if name not in data]
        if missing:
            raise SceneError(f"a {kind} obstacle needs {' and '.join(map(repr, missing))} (got "
                             f"{', '.join(map(repr, ['type', *data]))})")
        if kind == "mesh" and base_dir is not None and isinstance(data["path"], str):
            path = Path(data["path"])
            data["path"] = str(path if path.is_absolute() else base_dir / path)
        if kind == "prism":
            data["vertices_xy"] = data.pop("vertices")
        return cls(**data)


def _placement(center: Vec3, rotation: Mat3) -> pin.SE3:
    return pin.SE3(np.array(rotation), np.array(center))


def _common_dict(obstacle: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"type": obstacle.kind, "center": list(obstacle.center)}
    if obstacle.rotation != _IDENTITY:
        out["rotation"] = [list(r) for r in obstacle.rotation]
    if obstacle.name:
        out["name"] = obstacle.name
    return out


@dataclass(frozen=True)
class Box(Obstacle):
    """A box of edge lengths ``size`` (x, y, z) centred at ``center``."""

    size: Vec3
    center: Vec3 = (0.0, 0.0, 0.0)
    rotation: Mat3 | None = None
    name: str = ""
    kind: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        size = _vec3(self.size, "Box size")
        if min(size) <= 0:
            raise SceneError(f"Box size must be > 0 along every axis, got {size}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "center", _vec3(self.center, "Box center"))
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        return [(coal.Box(np.array(self.size)), _placement(self.center, self.rotation))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "size": list(self.size)}


@dataclass(frozen=True)
class Sphere(Obstacle):
    """A ball of ``radius`` centred at ``center``."""

    radius: float
    center: Vec3 = (0.0, 0.0, 0.0)
    name: str = ""
    kind: ClassVar[str] = "sphere"
    rotation: ClassVar[Mat3] = _IDENTITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "Sphere radius"))
        object.__setattr__(self, "center", _vec3(self.center, "Sphere center"))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        return [(coal.Sphere(self.radius), _placement(self.center, _IDENTITY))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "radius": self.radius}


@dataclass(frozen=True)
class Capsule(Obstacle):
    """A capsule: the points within ``radius`` of a segment of ``length`` along its local z axis."""

    radius: float
    length: float
    center: Vec3 = (0.0, 0.0, 0.0)
    rotation: Mat3 | None = None
    name: str = ""
    kind: ClassVar[str] = "capsule"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "Capsule radius"))
        object.__setattr__(self, "length", _positive(self.length, "Capsule length"))
        object.__setattr__(self, "center", _vec3(self.center, "Capsule center"))
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        return [(coal.Capsule(self.radius, self.length), _placement(self.center, self.rotation))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "radius": self.radius, "length": self.length}


@dataclass(frozen=True)
class Cylinder(Obstacle):
    """A solid cylinder of ``radius``, ``length`` along its local z axis, centred at ``center`` (exact: coal's
    cylinder, flat ends; MoveIt's ``cylinder`` primitive is ``[height, radius]`` along z)."""

    radius: float
    length: float
    center: Vec3 = (0.0, 0.0, 0.0)
    rotation: Mat3 | None = None
    name: str = ""
    kind: ClassVar[str] = "cylinder"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "Cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "Cylinder length"))
        object.__setattr__(self, "center", _vec3(self.center, "Cylinder center"))
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        return [(coal.Cylinder(self.radius, self.length), _placement(self.center, self.rotation))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "radius": self.radius, "length": self.length}


def _polygon_area2(poly: np.ndarray) -> float:
    """Twice the signed area of a polygon (counter-clockwise positive)."""
    x, y = poly[:, 0], poly[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _drop_collinear(poly: np.ndarray, tol: float) -> np.ndarray:
    keep = [i for i in range(len(poly))
            if abs(_cross(poly[i - 1], poly[i], poly[(i + 1) % len(poly)])) > tol]
    return poly[keep]


def _segments_meet(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray, tol: float) -> bool:
    """True when the closed segments p1-p2 and q1-q2 share a point (crossing, touching or overlapping);
    ``tol`` is the tolerance of the cross products (an area)."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    def opposite(u: float, v: float) -> bool:
        return (u > tol and v < -tol) or (u < -tol and v > tol)

    if opposite(d1, d2) and opposite(d3, d4):
        return True

    def on(a: np.ndarray, b: np.ndarray, p: np.ndarray, d: float) -> bool:  # p on segment a-b
        return abs(d) <= tol and bool(np.all(p >= np.minimum(a, b) - 1e-12 * np.abs(b - a).max())
                                      & np.all(p <= np.maximum(a, b) + 1e-12 * np.abs(b - a).max()))

    return on(q1, q2, p1, d1) or on(q1, q2, p2, d2) or on(p1, p2, q1, d3) or on(p1, p2, q2, d4)


def _self_intersecting(poly: np.ndarray) -> bool:
    """True when the closed polygon is not simple: two non-adjacent edges meet (a figure 8, a vertex used
    twice), or two adjacent edges fold back onto each other (a zero-width spike)."""
    n = len(poly)
    scale = float(np.ptp(poly, axis=0).max()) if n else 0.0
    tol = 1e-12 * scale ** 2
    for i in range(n):  # adjacent edges a-b, b-c: a spike when they are collinear and point back
        a, b, c = poly[i - 1], poly[i], poly[(i + 1) % n]
        if abs(_cross(a, b, c)) <= tol and float(np.dot(a - b, c - b)) > 0:
            return True
    edges = [(poly[i], poly[(i + 1) % n]) for i in range(n)]
    return any(_segments_meet(*edges[i], *edges[j], tol)
               for i in range(n) for j in range(i + 2, n) if not (i == 0 and j == n - 1))


def _scalar(value: Any, what: str) -> float:
    arr = _numbers(value, what, "a finite number")
    if arr.shape != ():
        raise SceneError(f"{what} must be a finite number, got {_short(value)}")
    return float(arr)


def _ear_clip(poly: np.ndarray) -> list[np.ndarray]:
    """Triangulate a simple counter-clockwise polygon by ear clipping (O(n^3), fine for obstacles)."""
    idx = list(range(len(poly)))
    triangles = []
    while len(idx) > 3:
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if _cross(poly[a], poly[b], poly[c]) <= 0:
                continue  # reflex vertex: not an ear
            tri = poly[[a, b, c]]
            others = [poly[i] for i in idx if i not in (a, b, c)]
            if any(min(_cross(tri[0], tri[1], p), _cross(tri[1], tri[2], p), _cross(tri[2], tri[0], p)) >= 0
                   for p in others):
                continue  # another vertex inside: not an ear
            triangles.append(tri)
            del idx[k]
            break
        else:
            raise SceneError("Prism polygon is self-intersecting; give a simple polygon (no crossing edges)")
    triangles.append(poly[idx])
    return triangles


def _rectangle_as_box(part: np.ndarray, z_min: float, z_max: float) -> Piece | None:
    """A counter-clockwise rectangle (4 vertices, right angles) extruded in z, as a rotated coal Box."""
    if len(part) != 4:
        return None
    edges = np.roll(part, -1, axis=0) - part
    lengths = np.linalg.norm(edges, axis=1)
    if np.any(lengths <= 0) or np.any(np.abs(np.einsum("ij,ij->i", edges, np.roll(edges, -1, axis=0)))
                                      > 1e-9 * lengths * np.roll(lengths, -1)):
        return None
    angle = math.atan2(edges[0, 1], edges[0, 0])
    c, s = math.cos(angle), math.sin(angle)
    center = np.array([*part.mean(axis=0), 0.5 * (z_min + z_max)])
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return coal.Box(np.array([lengths[0], lengths[1], z_max - z_min])), pin.SE3(rotation, center)


@dataclass(frozen=True)
class Prism(Obstacle):
    """A polygon in the arm's x-y plane, extruded along z from ``z_min`` to ``z_max``.

    The default extrusion is ten times the polygon's diameter above and below z = 0, so the
    signed distance that coal returns for a penetrating planar link is the in-plane depth, not a
    shortcut through the prism's top or bottom face. A non-convex polygon is split into triangles
    (ear clipping): collision checks are exact, and the penetration depth inside it is the depth
    in the deepest piece (a lower bound on the true depth).
    """

    vertices_xy: tuple[tuple[float, float], ...]
    z_min: float | None = None
    z_max: float | None = None
    name: str = ""
    kind: ClassVar[str] = "prism"
    center: ClassVar[Vec3] = (0.0, 0.0, 0.0)
    rotation: ClassVar[Mat3] = _IDENTITY

    def __post_init__(self) -> None:
        poly = _numbers(self.vertices_xy, "Prism vertices", "a list of finite (x, y) pairs")
        if poly.ndim != 2 or poly.shape[1] != 2:
            raise SceneError(f"Prism vertices must be a list of finite (x, y) pairs, got {_short(self.vertices_xy)}")
        if len(poly) > 1 and np.allclose(poly[0], poly[-1]):
            poly = poly[:-1]  # a closed ring, as the paper writes its obstacles
        if len(poly) > 1:  # a vertex repeated at once is one vertex
            poly = poly[np.any(poly != np.roll(poly, 1, axis=0), axis=1)]
        diameter = float(np.ptp(poly, axis=0).max()) if len(poly) else 0.0
        if len(np.unique(poly, axis=0)) < 3 or abs(_polygon_area2(poly)) <= 1e-12 * max(diameter, 1.0) ** 2:
            raise SceneError(
                f"Prism needs at least 3 distinct, non-collinear vertices (a polygon with area), got {poly.tolist()}"
            )
        if _self_intersecting(poly):
            raise SceneError(f"Prism polygon is self-intersecting (edges cross, touch or fold back on themselves); "
                             f"give a simple polygon: {_short(poly.tolist())}")
        half = 10.0 * diameter
        z_min = -half if self.z_min is None else _scalar(self.z_min, "Prism z_min")
        z_max = half if self.z_max is None else _scalar(self.z_max, "Prism z_max")
        if not (math.isfinite(z_min) and math.isfinite(z_max) and z_min < z_max):
            raise SceneError(f"Prism needs finite z_min < z_max, got z_min={z_min}, z_max={z_max}")
        object.__setattr__(self, "vertices_xy", tuple((float(x), float(y)) for x, y in poly))
        object.__setattr__(self, "z_min", z_min)
        object.__setattr__(self, "z_max", z_max)
        object.__setattr__(self, "name", _name(self.name))

    @property
    def is_convex(self) -> bool:
        poly = self._ccw()
        return all(_cross(poly[i - 1], poly[i], poly[(i + 1) % len(poly)]) >= 0 for i in range(len(poly)))

    def _ccw(self) -> np.ndarray:
        poly = np.array(self.vertices_xy)
        poly = poly if _polygon_area2(poly) > 0 else poly[::-1]
        return _drop_collinear(poly, 1e-12 * float(np.ptp(poly, axis=0).max()) ** 2)

    def convex_parts(self) -> list[np.ndarray]:
        """The polygon itself when convex, else its ear-clipping triangles; each (k, 2), counter-clockwise."""
        poly = self._ccw()
        return [poly] if self.is_convex else _ear_clip(poly)

    def _build_pieces(self) -> list[Piece]:
        out = []
        for part in self.convex_parts():
            box = _rectangle_as_box(part, self.z_min, self.z_max)
            if box is not None:  # coal's box support is cheaper than a hull's (~15% per check)
                out.append(box)
                continue
            points = coal.StdVec_Vec3s()
            for z in (self.z_min, self.z_max):
                for x, y in part:
                    points.append(np.array([x, y, z]))
            out.append((coal.Convex.convexHull(points, True, "Qt"), pin.SE3.Identity()))  # triangles: neighbours
        return out

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": self.kind, "vertices": [list(v) for v in self.vertices_xy],
                               "z_min": self.z_min, "z_max": self.z_max}
        if self.name:
            out["name"] = self.name
        return out


@dataclass(frozen=True)
class Mesh(Obstacle):
    """A triangle mesh loaded from ``path`` (any format coal's assimp loader reads: STL, OBJ, DAE, ...).

    Penetration depth is not defined for a mesh: inside it, ``clearance`` reports 0 or the distance
    to the nearest surface triangle, while ``in_collision`` stays exact for the surface.
    """

    path: str
    scale: Vec3 = (1.0, 1.0, 1.0)
    center: Vec3 = (0.0, 0.0, 0.0)
    rotation: Mat3 | None = None
    name: str = ""
    kind: ClassVar[str] = "mesh"

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, Path)):
            raise SceneError(f"Mesh path must be a file name, got {_short(self.path)}")
        path = Path(self.path).expanduser()
        if not path.is_file():
            raise SceneFileNotFoundError(f"Mesh file not found: {path}")
        scale = self.scale
        if np.ndim(scale) == 0:
            scale = (float(scale),) * 3
        scale = _vec3(scale, "Mesh scale")
        if min(scale) <= 0:
            raise SceneError(f"Mesh scale must be > 0 along every axis, got {scale}")
        object.__setattr__(self, "path", str(path.resolve()))
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "center", _vec3(self.center, "Mesh center"))
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        try:
            geometry = coal.MeshLoader().load(self.path, np.array(self.scale))
        except Exception as exc:  # coal raises a bare RuntimeError/ValueError from assimp
            raise SceneError(f"cannot load mesh {self.path}: {exc}") from None
        return [(geometry, _placement(self.center, self.rotation))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "path": self.path, "scale": list(self.scale)}


ObstacleLike = Union["Scene", Obstacle, Iterable[Obstacle], None]
_SCENE_KEYS = ("name", "obstacles", "region")


@dataclass(frozen=True)
class Region:
    """An axis-aligned box of edge lengths ``size`` centred at ``center``: where a scene's goal tips lie.

    A region is metadata of a :class:`Scene` (a benchmark's target region), not an obstacle.
    """

    center: Vec3
    size: Vec3

    def __post_init__(self) -> None:
        size = _vec3(self.size, "Region size")
        if min(size) <= 0:
            raise SceneError(f"Region size must be > 0 along every axis, got {size}")
        object.__setattr__(self, "center", _vec3(self.center, "Region center"))
        object.__setattr__(self, "size", size)

    @property
    def lo(self) -> np.ndarray:
        return np.array(self.center) - 0.5 * np.array(self.size)

    @property
    def hi(self) -> np.ndarray:
        return np.array(self.center) + 0.5 * np.array(self.size)

    def contains(self, points: Any) -> np.ndarray | bool:
        """True where a point (3,) or each row of (..., 3) lies in the closed box."""
        arr = np.asarray(points, dtype=float)
        inside = np.all((arr >= self.lo) & (arr <= self.hi), axis=-1)
        return bool(inside) if arr.ndim == 1 else inside

    def to_dict(self) -> dict[str, Any]:
        return {"center": list(self.center), "size": list(self.size)}

    @staticmethod
    def from_dict(data: Any) -> Region:
        if isinstance(data, Region):
            return data
        if not isinstance(data, dict) or set(data) != {"center", "size"}:
            raise SceneError(f"a scene region is a table with 'center' and 'size' (3 numbers each), got {data!r}")
        return Region(data["center"], data["size"])


@dataclass(frozen=True)
class Scene:
    """An immutable collection of obstacles; hashable, so robots can cache its collision world.

    ``region`` (optional, a :class:`Region` or a ``{"center", "size"}`` mapping) is where goal tips are
    meant to lie; like ``name`` it is metadata and takes no part in equality or hashing.
    """

    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    name: str = field(default="", compare=False)  # equal obstacles make equal scenes, whatever the name
    region: Region | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        obstacles = tuple(self.obstacles)
        for ob in obstacles:
            if not isinstance(ob, Obstacle):
                raise SceneError(f"a Scene holds obstacles (Box, Prism, Sphere, Capsule, Cylinder, Mesh), got {ob!r}")
        object.__setattr__(self, "obstacles", obstacles)
        if not isinstance(self.name, str):
            raise SceneError(f"a scene name must be a string, got {_short(self.name)}")
        seen: dict[str, int] = {}
        for i, label in enumerate(self.obstacle_names()):
            if label in seen:  # one name, one obstacle: in messages, in the HTML page
                raise SceneError(f"obstacles {seen[label]} and {i} are both named {label!r}; give each obstacle "
                                 "its own name (an unnamed one is called <type><index>)")
            seen[label] = i
        if self.region is not None:
            object.__setattr__(self, "region", Region.from_dict(self.region))
        object.__setattr__(self, "_containing", {})  # point -> obstacles_containing(point)
        object.__setattr__(self, "_hash", hash(obstacles))  # robots look their worlds up by scene

    def __hash__(self) -> int:
        return self._hash

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def __getitem__(self, index: int) -> Obstacle:
        return self.obstacles[index]

    def obstacle_names(self) -> list[str]:
        """A distinct display name per obstacle: its own ``name`` or ``<kind><index>``."""
        return [ob.name or f"{ob.kind}{i}" for i, ob in enumerate(self.obstacles)]

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Axis-aligned bounds (lo, hi) of all obstacles, or None for an empty scene."""
        if not self.obstacles:
            return None
        boxes = [ob.bounds() for ob in self.obstacles]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def obstacles_containing(self, point: Any) -> list[str]:
        """Names of the obstacles whose interior holds ``point`` (3,) (meshes: never, no inside).

        A point on an obstacle's surface (within 1e-9) is not inside: a base standing on a table is fine.
        """
        key = tuple(float(x) for x in np.asarray(point, dtype=float).reshape(-1))
        cached = self._containing.get(key)
        if cached is not None:
            return list(cached)  # the planner asks about the same base for every plan
        probe = coal.Sphere(1e-12)
        where = coal.Transform3s(np.eye(3), np.array(key))
        request = coal.DistanceRequest()
        names = []
        for name, obstacle in zip(self.obstacle_names(), self.obstacles):
            for shape, placement in obstacle.pieces():
                here = coal.Transform3s(placement.rotation, placement.translation)
                # a fresh result each time: coal keeps the minimum over calls that share one
                if coal.distance(probe, where, shape, here, request, coal.DistanceResult()) < -1e-9:
                    names.append(name)
                    break
        if len(self._containing) < 64:
            self._containing[key] = tuple(names)
        return names

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name}
        if self.region is not None:
            out["region"] = self.region.to_dict()
        out["obstacles"] = [ob.to_dict() for ob in self.obstacles]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path | None = None) -> Scene:
        """A scene from its file form: ``name``, ``obstacles`` (a list of tables) and ``region``, nothing else."""
        if not isinstance(data, dict):
            raise SceneError(f"a scene is a table with 'name', 'obstacles' and 'region', got {_short(data)}")
        for key in data:
            if key not in _SCENE_KEYS:
                close = difflib.get_close_matches(str(key), _SCENE_KEYS, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise SceneError(f"a scene has no key {key!r}{hint} (its keys: {', '.join(_SCENE_KEYS)})")
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise SceneError(f"scene 'obstacles' must be a list of tables, got {type(obstacles).__name__}")
        name = data.get("name", "")
        if not isinstance(name, str):
            raise SceneError(f"a scene name must be a string, got {_short(name)}")
        region = data.get("region")
        built = []
        for i, ob in enumerate(obstacles):
            try:
                built.append(Obstacle.from_dict(ob, base_dir))
            except SceneError as exc:
                raise type(exc)(f"obstacle {i}: {exc}") from None
        return cls(tuple(built), name=name, region=None if region is None else Region.from_dict(region))

    @classmethod
    def from_file(cls, path: str | Path) -> Scene:
        """Load a scene from a ``.toml`` or ``.json`` file (format in the module docstring)."""
        path = Path(path)
        suffix = path.suffix.lower()
        if path.is_file() and suffix not in (".toml", ".json"):
            raise SceneError(f"scene file {path} must end in .toml or .json, not {suffix or '(none)'}")
        text = checks.scene_file_text(path)
        try:  # an empty JSON file reads as an empty TOML one does: a table without obstacles, refused below
            data = tomllib.loads(text) if suffix == ".toml" else json.loads(text) if text.strip() else {}
        except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
            raise SceneError(f"cannot parse scene file {path}: {exc}") from None
        except RecursionError:
            raise SceneError(f"cannot parse scene file {path}: it is nested too deeply") from None
        if not isinstance(data, dict):
            raise SceneError(f"scene file {path} must hold a table with an 'obstacles' list")
        try:
            scene = cls.from_dict(data, base_dir=path.parent)
        except SceneError as exc:
            raise type(exc)(f"scene file {path}: {exc}") from None
        if "obstacles" not in data:  # after from_dict: a misspelt key ([[obstacle]]) gets its suggestion first
            why = "is empty" if not text.strip() else "has no 'obstacles' list"
            raise SceneError(f"scene file {path} {why}; a scene without obstacles says so: obstacles = [] in TOML, "
                             "\"obstacles\": [] in JSON")
        return scene if scene.name else Scene(scene.obstacles, name=path.stem, region=scene.region)

    @classmethod
    def from_moveit(cls, source: Any, *, world_frames: Iterable[str] | None = None) -> Scene:
        """A scene from MoveIt: a PlanningScene message as a ``.yaml`` file or a dict (as MotionBenchMaker
        ships its scenes), or MoveIt's ``.scene`` text format; boxes, spheres and cylinders, poses with
        ROS quaternions (x, y, z, w), in the world frame. Anything else (meshes, planes, cones, attached
        objects, objects in another frame) is refused with a clear error (:mod:`armswarm.moveit`)."""
        data = scene_data_from_moveit(source, world_frames=WORLD_FRAMES if world_frames is None else world_frames)
        return cls.from_dict(data)

    def to_file(self, path: str | Path) -> Path:
        """Write the scene as ``.toml`` or ``.json`` (by the suffix); ``from_file`` reads it back."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".json":
            path.write_text(json.dumps(self.to_dict(), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        elif suffix == ".toml":
            path.write_text(_to_toml(self.to_dict()), encoding="utf-8")
        else:
            raise SceneError(f"scene file {path} must end in .toml or .json, not {suffix or '(none)'}")
        return path


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        # a JSON string is a TOML basic string, but for its \\uD83D surrogate escapes (TOML wants the
        # characters themselves) and DEL (TOML wants it escaped)
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else str(value)


def _to_toml(data: dict[str, Any]) -> str:
    lines = [f"name = {_toml_value(data['name'])}", *([] if data["obstacles"] else ["obstacles = []"]), ""]
    if data.get("region") is not None:
        lines.append("[region]")
        lines += [f"{key} = {_toml_value(val)}" for key, val in data["region"].items()]
        lines.append("")
    for ob in data["obstacles"]:
        lines.append("[[obstacles]]")
        lines += [f"{key} = {_toml_value(val)}" for key, val in ob.items()]
        lines.append("")
    return "\n".join(lines)


def as_scene(obstacles: ObstacleLike) -> Scene:
    """Accept a Scene, one obstacle, an iterable of obstacles, or None, and return a Scene."""
    if obstacles is None:
        return Scene()
    if isinstance(obstacles, Scene):
        return obstacles
    if isinstance(obstacles, Obstacle):
        return Scene((obstacles,))
    if isinstance(obstacles, (str, Path)):
        raise SceneError(
            f"obstacles must be a Scene or obstacles; to read a file use Scene.from_file({str(obstacles)!r})")
    if isinstance(obstacles, Iterable):
        return Scene(tuple(obstacles))
    raise SceneError(f"obstacles must be a Scene, an obstacle or a list of obstacles, got {obstacles!r}")

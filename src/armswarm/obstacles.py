"""The obstacle shapes of a scene: :class:`Box`, :class:`Sphere`, :class:`Capsule`, :class:`Cylinder`,
:class:`Prism` and :class:`Mesh`, each an immutable, hashable value holding coal geometry in the world frame.

Units are the robot's units (the URDF's). Every field is checked when an obstacle is made (a
:class:`~armswarm.SceneError` names the field); :meth:`Obstacle.from_dict` reads one from its scene-file
table and ``to_dict`` writes it back. :mod:`armswarm.scene` re-exports them all.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import coal
import numpy as np
import pinocchio as pin

from . import checks
from .errors import SceneError, SceneFileNotFoundError, UnknownChoiceError
from .polygon import cross, drop_collinear, ear_clip, polygon_area2, rectangle_as_box, self_intersecting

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


def _plain_floats(value: Any, n: int) -> tuple[float, ...] | None:
    """:func:`checks.plain_floats` within :data:`MAX_COORDINATE`."""
    return checks.plain_floats(value, n, MAX_COORDINATE)


def vec3(value: Any, what: str) -> Vec3:
    """``value`` as 3 floats within :data:`MAX_COORDINATE` (a point, a size); a SceneError naming ``what`` if not."""
    plain = _plain_floats(value, 3)
    if plain is not None:
        return plain  # type: ignore[return-value]
    arr = _numbers(value, what, "3 finite numbers")
    if arr.shape != (3,):
        raise SceneError(f"{what} must be 3 finite numbers, got {_short(value)}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _name(value: Any) -> str:
    if not isinstance(value, str):
        raise SceneError(f"an obstacle name must be a string, got {_short(value)}")
    return value


_EYE3 = np.eye(3)
_ORTHONORMAL_ATOL, _ORTHONORMAL_RTOL = 1e-6, 1e-5  # np.allclose(R R^T, I, atol=1e-6)'s bounds, without its overhead
_ORTHONORMAL_TOL = _ORTHONORMAL_ATOL + _ORTHONORMAL_RTOL * _EYE3
_PLAIN_TOL = (_ORTHONORMAL_ATOL, _ORTHONORMAL_ATOL + _ORTHONORMAL_RTOL)  # the same bounds off and on the diagonal


def _plain_rotation(value: Any) -> Mat3 | None:
    """A 3x3 rotation given as plain nested lists, checked as :func:`_rotation` checks it, in plain Python
    (nine numbers: numpy's per-call cost is most of the work); None when it is not plain or not a proper
    rotation (the checked path decides and words the error)."""
    if type(value) not in (list, tuple) or len(value) != 3:
        return None
    rows = [_plain_floats(row, 3) for row in value]
    if any(row is None for row in rows):
        return None
    (a, b, c), (d, e, f), (g, h, k) = rows  # type: ignore[misc]
    on, off = _PLAIN_TOL[1], _PLAIN_TOL[0]
    if not (abs(a * a + b * b + c * c - 1.0) <= on and abs(d * d + e * e + f * f - 1.0) <= on
            and abs(g * g + h * h + k * k - 1.0) <= on and abs(a * d + b * e + c * f) <= off
            and abs(a * g + b * h + c * k) <= off and abs(d * g + e * h + f * k) <= off):
        return None
    if a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g) < 0:
        return None
    return tuple(rows)  # type: ignore[return-value]


def _rotation(value: Any) -> Mat3:
    """A rotation given as None, roll-pitch-yaw (3,) in rad, or a 3x3 matrix -> 3x3 tuple."""
    if value is None:
        return _IDENTITY
    plain = _plain_rotation(value)
    if plain is not None:
        return plain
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
    if type(value) in checks.PLAIN_NUMBERS and 0 < value <= MAX_COORDINATE:  # the common case, without numpy
        return float(value)
    arr = _numbers(value, what, "a finite number > 0")
    if arr.shape != ():
        raise SceneError(f"{what} must be a finite number > 0, got {_short(value)}")
    x = float(arr)
    if x <= 0:
        raise SceneError(f"{what} must be a finite number > 0, got {value!r}")
    return x


def _scalar(value: Any, what: str) -> float:
    arr = _numbers(value, what, "a finite number")
    if arr.shape != ():
        raise SceneError(f"{what} must be a finite number, got {_short(value)}")
    return float(arr)


#: One convex (or mesh) part of an obstacle: its coal geometry and world placement.
Piece = tuple[coal.CollisionGeometry, pin.SE3]


def world_box(shape: coal.CollisionGeometry, rotation: np.ndarray, translation: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi): the world-frame axis-aligned box of a coal shape placed by (rotation, translation),
    from its local box (computed here): the centre moved, the half sides through |R|."""
    shape.computeLocalAABB()
    aabb = shape.aabb_local
    lo, hi = np.asarray(aabb.min_, dtype=float), np.asarray(aabb.max_, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    center = rotation @ (0.5 * (lo + hi)) + np.asarray(translation, dtype=float)
    half = np.abs(rotation) @ (0.5 * (hi - lo))
    return center - half, center + half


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
            boxes = [world_box(geometry, placement.rotation, placement.translation)
                     for geometry, placement in self.pieces()]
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
        types = _obstacle_types()
        if not isinstance(kind, str) or kind not in types:
            raise UnknownChoiceError("obstacle type", kind, types)
        cls = types[kind]
        known, required = _file_fields(cls)
        for key in data:
            if key not in known:
                close = difflib.get_close_matches(str(key), known, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise SceneError(f"a {kind} obstacle has no field {key!r}{hint} (its fields: type, "
                                 f"{', '.join(known)})")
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


@functools.cache
def _obstacle_types() -> dict[str, type[Obstacle]]:
    """Each obstacle type by its scene-file ``type`` name."""
    return {cls.kind: cls for cls in (Box, Prism, Sphere, Capsule, Cylinder, Mesh)}


@functools.cache
def _file_fields(cls: type[Obstacle]) -> tuple[list[str], list[str]]:
    """(every field, sorted; the required ones) of an obstacle type's scene-file table: ``center`` is
    required of every type, and a prism's ``vertices_xy`` is written ``vertices``."""
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    if cls.kind == "prism":
        fields["vertices"] = fields.pop("vertices_xy")
    required = [name for name, f in fields.items()
                if name == "center" or (f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)]
    return sorted(fields), required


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
        size = vec3(self.size, "Box size")
        if min(size) <= 0:
            raise SceneError(f"Box size must be > 0 along every axis, got {size}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "center", vec3(self.center, "Box center"))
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
        object.__setattr__(self, "center", vec3(self.center, "Sphere center"))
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
        object.__setattr__(self, "center", vec3(self.center, "Capsule center"))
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
        object.__setattr__(self, "center", vec3(self.center, "Cylinder center"))
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "name", _name(self.name))

    def _build_pieces(self) -> list[Piece]:
        return [(coal.Cylinder(self.radius, self.length), _placement(self.center, self.rotation))]

    def to_dict(self) -> dict[str, Any]:
        return {**_common_dict(self), "radius": self.radius, "length": self.length}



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
        if len(np.unique(poly, axis=0)) < 3 or abs(polygon_area2(poly)) <= 1e-12 * max(diameter, 1.0) ** 2:
            raise SceneError(
                f"Prism needs at least 3 distinct, non-collinear vertices (a polygon with area), got {poly.tolist()}"
            )
        if self_intersecting(poly):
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
        return all(cross(poly[i - 1], poly[i], poly[(i + 1) % len(poly)]) >= 0 for i in range(len(poly)))

    def _ccw(self) -> np.ndarray:
        poly = np.array(self.vertices_xy)
        poly = poly if polygon_area2(poly) > 0 else poly[::-1]
        return drop_collinear(poly, 1e-12 * float(np.ptp(poly, axis=0).max()) ** 2)

    def convex_parts(self) -> list[np.ndarray]:
        """The polygon itself when convex, else its ear-clipping triangles; each (k, 2), counter-clockwise."""
        poly = self._ccw()
        return [poly] if self.is_convex else ear_clip(poly)

    def _build_pieces(self) -> list[Piece]:
        out = []
        for part in self.convex_parts():
            box = rectangle_as_box(part, self.z_min, self.z_max)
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
        scale = vec3(scale, "Mesh scale")
        if min(scale) <= 0:
            raise SceneError(f"Mesh scale must be > 0 along every axis, got {scale}")
        object.__setattr__(self, "path", str(path.resolve()))
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "center", vec3(self.center, "Mesh center"))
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

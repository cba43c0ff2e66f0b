"""Triangle meshes and meshcat geometries for what the page draws: coal shapes, prisms, tubes, mesh files.

Every function returns geometry in its own local frame, in the robot's length unit (metres for a
Panda, the paper's units for its planar arm). Meshes are ``(vertices (N, 3) float32, faces (M, 3)
uint32)`` pairs, ready for ``meshcat.geometry.TriangularMeshGeometry``.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import coal
import meshcat.geometry as mg
import numpy as np

from ..errors import InvalidInputError
from ..scene import Prism

TriMesh = tuple[np.ndarray, np.ndarray]


def color_int(color: Any) -> int:
    """A colour as meshcat's 0xRRGGBB int: from an int, ``"#rrggbb"`` or an (r, g, b[, a]) in [0, 1]."""
    if isinstance(color, (int, np.integer)) and not isinstance(color, bool):
        if not 0 <= int(color) <= 0xFFFFFF:
            raise InvalidInputError(f"a colour int is 0xRRGGBB, got {color!r}")
        return int(color)
    if isinstance(color, str):
        text = color.lstrip("#")
        if len(text) != 6:
            raise InvalidInputError(f"a colour string is '#rrggbb', got {color!r}")
        try:
            return int(text, 16)
        except ValueError:
            raise InvalidInputError(f"a colour string is '#rrggbb', got {color!r}") from None
    arr = np.asarray(color, dtype=float).reshape(-1)
    if arr.shape not in ((3,), (4,)) or not np.all(np.isfinite(arr)) or arr.min() < 0 or arr.max() > 1:
        raise InvalidInputError(f"a colour is 0xRRGGBB, '#rrggbb' or (r, g, b[, a]) in [0, 1], got {color!r}")
    r, g, b = (int(round(255 * x)) for x in arr[:3])
    return (r << 16) | (g << 8) | b


def css_color(color: Any) -> str:
    """The colour as CSS ``#rrggbb``."""
    return f"#{color_int(color):06x}"


def phong(color: Any, opacity: float = 1.0, **properties: Any) -> mg.MeshPhongMaterial:
    """A Phong material of ``color``; ``opacity`` < 1 makes it transparent."""
    if not (math.isfinite(opacity) and 0 < opacity <= 1):
        raise InvalidInputError(f"opacity must be in (0, 1], got {opacity!r}")
    return mg.MeshPhongMaterial(color=color_int(color), opacity=float(opacity), **properties)


def as_trimesh_geometry(mesh: TriMesh, colors: np.ndarray | None = None) -> mg.TriangularMeshGeometry:
    vertices, faces = mesh
    return mg.TriangularMeshGeometry(np.asarray(vertices, np.float32), np.asarray(faces, np.uint32), colors)


def merge(meshes: Iterable[TriMesh]) -> TriMesh:
    """One mesh holding all of ``meshes`` (faces re-indexed)."""
    vs, fs, offset = [], [], 0
    for v, f in meshes:
        vs.append(np.asarray(v, np.float32))
        fs.append(np.asarray(f, np.int64) + offset)
        offset += len(v)
    if not vs:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    return np.concatenate(vs), np.concatenate(fs).astype(np.uint32)


def weld(mesh: TriMesh, tol: float | None = None) -> TriMesh:
    """The mesh with vertices closer than ``tol`` merged (default 1e-6 of its size) and empty faces dropped.

    Mesh files often repeat a vertex for every face that uses it (a DAE does, per normal and
    texture coordinate); sharing them makes the page several times smaller and lets the viewer
    shade smoothly.
    """
    v, f = np.asarray(mesh[0], dtype=float), np.asarray(mesh[1], dtype=np.int64)
    if len(v) == 0:
        return mesh
    size = float(np.ptp(v, axis=0).max()) or 1.0
    step = 1e-6 * size if tol is None else float(tol)
    _, first, inverse = np.unique(np.round(v / step).astype(np.int64), axis=0, return_index=True,
                                  return_inverse=True)
    faces = inverse.reshape(-1)[f]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return v[first].astype(np.float32), faces[keep].astype(np.uint32)


def transform(mesh: TriMesh, matrix: np.ndarray) -> TriMesh:
    """The mesh with its vertices moved by the 4x4 ``matrix``."""
    v, f = mesh
    m = np.asarray(matrix, dtype=float)
    return (np.asarray(v, float) @ m[:3, :3].T + m[:3, 3]).astype(np.float32), f


def _revolve(profile: np.ndarray, segments: int) -> TriMesh:
    """Surface of revolution about z of a profile of (r, z) points (r = 0 at a pole)."""
    angles = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    rings = [np.column_stack([r * np.cos(angles), r * np.sin(angles), np.full(segments, z)]) for r, z in profile]
    vertices = np.concatenate(rings)
    faces = []
    for i in range(len(profile) - 1):
        a0, b0 = i * segments, (i + 1) * segments
        for k in range(segments):
            k1 = (k + 1) % segments
            faces.append((a0 + k, a0 + k1, b0 + k1))
            faces.append((a0 + k, b0 + k1, b0 + k))
    return vertices.astype(np.float32), np.asarray(faces, np.uint32)


def capsule_mesh(radius: float, length: float, segments: int = 16, rings: int = 4) -> TriMesh:
    """A capsule around the z axis: a cylinder of ``length`` plus two half-spheres, centred at the origin."""
    half = length / 2
    cap = np.linspace(0.0, math.pi / 2, rings + 1)
    bottom = [(radius * math.sin(a), -half - radius * math.cos(a)) for a in cap]
    top = [(radius * math.cos(a), half + radius * math.sin(a)) for a in cap]
    return _revolve(np.array(bottom + top), segments)


def cylinder_mesh(radius: float, length: float, segments: int = 24) -> TriMesh:
    """A closed cylinder around the z axis, centred at the origin."""
    half = length / 2
    return _revolve(np.array([(0.0, -half), (radius, -half), (radius, -half), (radius, half),
                              (radius, half), (0.0, half)]), segments)


def cone_mesh(radius: float, length: float, segments: int = 24) -> TriMesh:
    """A cone around the z axis (apex at +length/2), centred at the origin like coal's."""
    half = length / 2
    return _revolve(np.array([(0.0, -half), (radius, -half), (0.0, half)]), segments)


def flat(vertices: np.ndarray, faces: np.ndarray) -> TriMesh:
    """The same surface with vertices not shared between faces, so each face is shaded flat."""
    v = np.asarray(vertices, np.float32)[np.asarray(faces).reshape(-1)]
    return v, np.arange(len(v), dtype=np.uint32).reshape(-1, 3)


def tube_mesh(points: np.ndarray, radius: float, sides: int = 8) -> TriMesh:
    """A tube of ``radius`` along a polyline of (K, 3) points (rings carried by parallel transport)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) > 1:
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9 * max(radius, 1e-300)])
        pts = pts[keep]
    if len(pts) < 2 or radius <= 0:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    seg = np.diff(pts, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    tangents = np.vstack([seg[:1], seg[:-1] + seg[1:], seg[-1:]])
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-300)
    helper = np.eye(3)[int(np.argmin(np.abs(tangents[0])))]
    normal = np.cross(tangents[0], helper)
    normal /= np.linalg.norm(normal)
    angles = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    rings = []
    for i, t in enumerate(tangents):
        if i:
            normal = normal - t * np.dot(normal, t)
            n = np.linalg.norm(normal)
            if n < 1e-9:  # the line turned back on itself: pick a fresh normal
                normal = np.cross(t, np.eye(3)[int(np.argmin(np.abs(t)))])
                n = np.linalg.norm(normal)
            normal /= n
        binormal = np.cross(t, normal)
        rings.append(pts[i] + radius * (np.outer(np.cos(angles), normal) + np.outer(np.sin(angles), binormal)))
    vertices = np.concatenate(rings)
    k = np.arange(sides)
    k1 = (k + 1) % sides
    faces = []
    for i in range(len(pts) - 1):
        a, b = i * sides, (i + 1) * sides
        faces.append(np.column_stack([a + k, a + k1, b + k1]))
        faces.append(np.column_stack([a + k, b + k1, b + k]))
    return vertices.astype(np.float32), np.concatenate(faces).astype(np.uint32)


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return poly if area2 > 0 else poly[::-1]


def prism_mesh(prism: Prism, z_min: float, z_max: float) -> TriMesh:
    """The prism's polygon extruded from ``z_min`` to ``z_max`` (flat-shaded; non-convex ones too)."""
    outer = _ccw(np.asarray(prism.vertices_xy, dtype=float))
    vertices, faces = [], []

    def add(points: Sequence[Sequence[float]]) -> None:
        base = len(vertices)
        vertices.extend(points)
        faces.append((base, base + 1, base + 2))

    for part in prism.convex_parts():  # caps, fan-triangulated piece by piece (each part is convex, ccw)
        for i in range(1, len(part) - 1):
            a, b, c = part[0], part[i], part[i + 1]
            add([(*a, z_max), (*b, z_max), (*c, z_max)])
            add([(*a, z_min), (*c, z_min), (*b, z_min)])
    for i in range(len(outer)):  # side walls
        p, q = outer[i], outer[(i + 1) % len(outer)]
        add([(*p, z_min), (*q, z_min), (*q, z_max)])
        add([(*p, z_min), (*q, z_max), (*p, z_max)])
    return np.asarray(vertices, np.float32), np.asarray(faces, np.uint32)


def prism_outline(prism: Prism, z_min: float, z_max: float) -> np.ndarray:
    """Edges of the extruded polygon as (2E, 3) segment end points (for ``LineSegments``)."""
    poly = np.asarray(prism.vertices_xy, dtype=float)
    segments = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        for z in (z_min, z_max):
            segments += [(*p, z), (*q, z)]
        segments += [(*p, z_min), (*p, z_max)]
    return np.asarray(segments, np.float32)


def box_outline(size: Sequence[float]) -> np.ndarray:
    """The 12 edges of a box of ``size`` centred at the origin, as (24, 3) segment end points."""
    h = np.asarray(size, dtype=float) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return np.asarray([corners[i] for edge in edges for i in edge], np.float32)


def line_segments(points: np.ndarray, color: Any, opacity: float = 1.0) -> mg.LineSegments:
    """A meshcat ``LineSegments`` object through (2E, 3) end points, all of one colour."""
    pts = np.asarray(points, np.float32)
    return mg.LineSegments(mg.PointsGeometry(pts.T),
                           mg.LineBasicMaterial(color=color_int(color), opacity=float(opacity)))


def coal_mesh(shape: coal.CollisionGeometry, min_radius: float = 0.0) -> TriMesh | None:
    """A triangle mesh of a coal shape in its local frame, or None when the type is not drawable.

    Capsules and cylinders thinner than ``min_radius`` are drawn ``min_radius`` thick (the paper's
    links are segments of radius 0, which would be invisible).
    """
    if isinstance(shape, coal.Capsule):
        return capsule_mesh(max(shape.radius, min_radius), 2 * shape.halfLength)
    if isinstance(shape, coal.Cylinder):
        return cylinder_mesh(max(shape.radius, min_radius), 2 * shape.halfLength)
    if isinstance(shape, coal.Cone):
        return cone_mesh(shape.radius, 2 * shape.halfLength)
    if isinstance(shape, coal.Box):
        size = 2 * np.asarray(shape.halfSide, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size / 2
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        faces = [tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))]
        return flat(corners, np.asarray(faces))
    if isinstance(shape, coal.Sphere):
        return sphere_mesh(shape.radius)
    if isinstance(shape, coal.Ellipsoid):
        v, f = sphere_mesh(1.0)
        return (v * np.asarray(shape.radii, dtype=np.float32)).astype(np.float32), f
    if isinstance(shape, coal.ConvexBase):
        return _convex_mesh(shape)
    if isinstance(shape, coal.BVHModelBase):
        vertices = np.asarray(shape.vertices(), dtype=float)
        faces = []
        for k in range(shape.num_tris):
            tri = shape.tri_indices(k)
            faces.append((tri[0], tri[1], tri[2]))
        return vertices.astype(np.float32), np.asarray(faces, np.uint32).reshape(-1, 3)
    return None


def _convex_mesh(shape: coal.ConvexBase) -> TriMesh | None:
    points = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
    if hasattr(shape, "polygons"):  # coal.Convex knows its faces
        faces = []
        for k in range(shape.num_polygons):
            poly = shape.polygons(k)
            idx = [int(poly[i]) for i in range(poly.size())]
            faces += [(idx[0], idx[i], idx[i + 1]) for i in range(1, len(idx) - 1)]
        return flat(points, np.asarray(faces, np.int64))
    try:  # a bare ConvexBase only has its points: hull them
        from scipy.spatial import ConvexHull

        return flat(points, ConvexHull(points).simplices)
    except Exception:  # scipy missing, or a degenerate point set
        warnings.warn("cannot draw a convex shape given only by its points (needs scipy)", stacklevel=3)
        return None


def sphere_mesh(radius: float, segments: int = 20, rings: int = 12) -> TriMesh:
    """A UV sphere centred at the origin."""
    polar = np.linspace(0.0, math.pi, rings + 1)
    return _revolve(np.column_stack([radius * np.sin(polar), -radius * np.cos(polar)]), segments)


def load_mesh_file(path: str | Path, scale: Sequence[float] = (1.0, 1.0, 1.0)) -> list[tuple[TriMesh, int | None]]:
    """Triangle meshes of a mesh file (STL, OBJ, DAE, ... via trimesh), grouped by colour.

    Returns a list of (mesh, 0xRRGGBB or None when the file gives no colour), vertices scaled by
    ``scale`` and placed by the file's own scene graph, read-only. An unreadable file warns and
    returns []. A file is read once per process while it stays unchanged (a Panda's visual meshes take
    about 2 s to parse: every page drawn of it would pay that again).
    """
    file = Path(path)
    try:
        stamp = os.stat(file).st_mtime_ns
    except OSError:
        stamp = None
    try:
        return list(_load_mesh_file(str(file), tuple(float(v) for v in np.asarray(scale, dtype=float).reshape(3)),
                                    stamp))
    except _UnreadableMesh as exc:  # not cached: a file fixed later is read then
        warnings.warn(f"cannot read mesh file {path}: {exc.__cause__}", stacklevel=2)
        return []


class _UnreadableMesh(Exception):
    """trimesh could not read a mesh file (the cause is trimesh's exception)."""


@functools.lru_cache(maxsize=256)
def _load_mesh_file(path: str, scale: tuple[float, float, float], stamp: int | None
                    ) -> tuple[tuple[TriMesh, int | None], ...]:
    """:func:`load_mesh_file` of a file as it was at ``stamp`` (its modification time)."""
    import trimesh

    try:
        loaded = trimesh.load(str(path), process=False)
    except Exception as exc:  # trimesh raises many kinds (ValueError, KeyError, collada errors ...)
        raise _UnreadableMesh() from exc
    items: list[tuple[Any, np.ndarray]] = []
    if isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            matrix, name = loaded.graph[node]
            items.append((loaded.geometry[name], np.asarray(matrix, dtype=float)))
    else:
        items.append((loaded, np.eye(4)))
    groups: dict[int | None, list[TriMesh]] = {}
    s = np.asarray(scale, dtype=float).reshape(3)
    for geometry, matrix in items:
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        mesh = transform((np.asarray(geometry.vertices), np.asarray(geometry.faces)), matrix)
        groups.setdefault(_trimesh_color(geometry), []).append(((mesh[0] * s).astype(np.float32), mesh[1]))
    out = []
    for color, meshes in groups.items():
        vertices, faces = weld(merge(meshes))
        vertices.flags.writeable = False
        faces.flags.writeable = False
        out.append(((vertices, faces), color))
    return tuple(out)


def _trimesh_color(geometry: Any) -> int | None:
    """The main colour of a trimesh geometry (material or face colours), or None."""
    visual = getattr(geometry, "visual", None)
    try:
        material = getattr(visual, "material", None)
        if material is not None:
            main = getattr(material, "main_color", None)
            if main is not None:
                return color_int(np.asarray(main[:3], dtype=float) / 255.0)
        if getattr(visual, "kind", None) in ("face", "vertex"):
            colors = np.asarray(visual.face_colors if visual.kind == "face" else visual.vertex_colors)
            if len(colors):
                return color_int(np.median(colors[:, :3], axis=0) / 255.0)
    except (AttributeError, ValueError, IndexError):
        return None
    return None

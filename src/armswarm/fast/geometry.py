"""Conservative convex bodies and sphere covers of collision geometry, for the fast model.

Every robot collision geometry becomes a :class:`Body`: a *rounded polytope* (the points within
``rounding`` of the convex hull of ``vertices``) that contains the geometry, plus a cover by a few
spheres whose union contains that body. Both contain the exact geometry, so a distance that either
gives is a lower bound on the exact one:

* a triangle mesh (or a coal convex): its convex hull (coal's qhull), rounding 0;
* a box: its 8 corners; a cylinder: a circumscribed 16-sided prism (its faces touch the cylinder);
* a sphere: its centre, rounding = radius; a capsule: its segment, rounding = radius.

Sphere covers (:func:`sphere_cover`) are exact containments, not fits: the body is cut into cells of a
grid in its principal axes, each cell's part of the hull is a convex polytope whose vertices are
found exactly (hull vertices in the cell, hull edges clipped to the cell, cell edges clipped to the
hull), and each sphere is a ball that holds all those vertices (hence, by convexity, the part).
Obstacles become :class:`ObstacleShape` values (exact primitives, or a polytope for convex pieces and
the hull of a mesh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np

#: A cylinder link or obstacle piece is held in a regular prism with this many sides (its faces touch it).
CYLINDER_SIDES = 16
#: Largest number of spheres in one body's cover.
MAX_SPHERES_PER_BODY = 12


class UnsupportedGeometry(Exception):
    """A collision shape the fast model has no conservative form for (the exact model is used instead)."""


@dataclass(frozen=True)
class Body:
    """A convex body that contains one collision geometry, in some frame (see module docstring).

    Attributes:
        vertices: (V, 3) the polytope's vertices.
        rounding: every point within this distance of the polytope belongs to the body.
        normals, offsets: (F, 3), (F,) the polytope's faces ``n . x <= offset`` (empty for V < 4).
        spheres: (S, 4) centre (3) and radius of each sphere of the cover.
        edges: (E, 2) vertex pairs that hold every edge of the polytope (and perhaps diagonals of its
            faces: harmless, they lie in it).
    """

    vertices: np.ndarray
    rounding: float
    normals: np.ndarray
    offsets: np.ndarray
    spheres: np.ndarray
    edges: np.ndarray

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> Body:
        """The same body moved by the rigid transform x -> rotation @ x + translation."""
        R, p = np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float)
        spheres = self.spheres.copy()
        spheres[:, :3] = spheres[:, :3] @ R.T + p
        normals = self.normals @ R.T
        return Body(self.vertices @ R.T + p, self.rounding, normals, self.offsets + normals @ p, spheres, self.edges)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """(centre, radius) of a ball that contains the body."""
        center, radius = enclosing_ball(self.vertices)
        return center, radius + self.rounding


# ------------------------------------------------------------------------------------------ balls
def enclosing_ball(points: np.ndarray, iterations: int = 64) -> tuple[np.ndarray, float]:
    """(centre, radius) of a ball holding every point: the centre near the smallest such ball
    (Badoiu-Clarkson steps from the box centre), the radius exactly the farthest point's distance."""
    points = np.asarray(points, dtype=float)
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    for k in range(1, iterations + 1):
        far = points[int(np.argmax(np.einsum("ij,ij->i", points - center, points - center)))]
        center = center + (far - center) / (k + 1)
    radius = float(np.sqrt(np.max(np.einsum("ij,ij->i", points - center, points - center))))
    # a relative allowance for the rounding of the distances computed later in another order
    return center, radius * (1 + 1e-12) + 1e-15


# ------------------------------------------------------------------------------------------ clipping
def _clip_segments_to_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """End points of the parts of segments a[i] -> b[i] inside the box [lo, hi] (Liang-Barsky), (M, 3)."""
    d = b - a
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis in range(3):
            da = d[:, axis]
            flat = np.abs(da) < 1e-300
            outside = flat & ((a[:, axis] < lo[axis]) | (a[:, axis] > hi[axis]))
            t0[outside], t1[outside] = 1.0, 0.0
            u = (lo[axis] - a[:, axis]) / da
            v = (hi[axis] - a[:, axis]) / da
            near, far = np.minimum(u, v), np.maximum(u, v)
            near[flat], far[flat] = -np.inf, np.inf
            t0, t1 = np.maximum(t0, near), np.minimum(t1, far)
    keep = t0 <= t1
    a, d, t0, t1 = a[keep], d[keep], t0[keep], t1[keep]
    return np.concatenate([a + t0[:, None] * d, a + t1[:, None] * d])


def _clip_segments_to_polytope(a: np.ndarray, b: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """End points of the parts of segments a[i] -> b[i] inside {x: normals @ x <= offsets} (Cyrus-Beck)."""
    d = b - a
    na, nd = a @ normals.T, d @ normals.T  # (M, F)
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offsets - na) / nd
        entering = nd < 0
        leaving = nd > 0
        t0 = np.maximum(t0, np.where(entering, t, -np.inf).max(axis=1))
        t1 = np.minimum(t1, np.where(leaving, t, np.inf).min(axis=1))
    parallel_out = np.any((np.abs(nd) <= 1e-300) & (na > offsets), axis=1)
    keep = (t0 <= t1) & ~parallel_out
    a, d, t0, t1 = a[keep], d[keep], t0[keep], t1[keep]
    return np.concatenate([a + t0[:, None] * d, a + t1[:, None] * d])


_BOX_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def _cell_polytope_points(vertices: np.ndarray, edges: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
                          lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Points whose convex hull is (hull ∩ box [lo, hi]): every vertex of that intersection is a hull
    vertex in the box, a hull edge's clipped end, or a box edge's end clipped to the hull."""
    inside = vertices[np.all((vertices >= lo) & (vertices <= hi), axis=1)]
    from_edges = _clip_segments_to_box(vertices[edges[:, 0]], vertices[edges[:, 1]], lo, hi)
    corners = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                        for i in range(8)])
    pairs = np.array(_BOX_EDGES)
    from_box = _clip_segments_to_polytope(corners[pairs[:, 0]], corners[pairs[:, 1]], normals, offsets)
    return np.concatenate([inside, from_edges, from_box])


def hull_edges(vertices: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(E, 2) vertex pairs that hold every edge of a small polytope: pairs of vertices sharing two faces
    whose planes they lie on (and more pairs is harmless: their segments lie in the polytope). Costs
    V^2 F: for hulls of meshes, the edges of coal's hull triangles are used instead."""
    on = np.abs(vertices @ normals.T - offsets) <= 1e-9 * max(1.0, float(np.abs(vertices).max()))  # (V, F)
    shared = on.astype(np.int32) @ on.T.astype(np.int32)  # faces two vertices share
    i, j = np.nonzero(np.triu(shared >= 2, k=1))
    return np.column_stack([i, j])


def sphere_cover(vertices: np.ndarray, normals: np.ndarray, offsets: np.ndarray, rounding: float = 0.0,
                 max_spheres: int = MAX_SPHERES_PER_BODY, edges: np.ndarray | None = None) -> np.ndarray:
    """(S, 4) spheres whose union contains the rounded polytope (module docstring): a grid of at most
    ``max_spheres`` cells over the principal axes, one ball per non-empty cell, radii grown by ``rounding``."""
    vertices = np.asarray(vertices, dtype=float)
    if len(vertices) < 4 or len(normals) == 0:  # a point or a segment: balls along it
        return _segment_cover(vertices, rounding, max_spheres)
    mean = vertices.mean(axis=0)
    _, _, axes = np.linalg.svd(vertices - mean, full_matrices=False)
    if np.linalg.det(axes) < 0:
        axes[2] = -axes[2]
    local = (vertices - mean) @ axes.T  # principal frame: rows of axes are the frame's axes
    local_normals = normals @ axes.T
    local_offsets = offsets - normals @ mean
    lo, hi = local.min(axis=0), local.max(axis=0)
    extent = np.maximum(hi - lo, 1e-12)
    edges = hull_edges(local, local_normals, local_offsets) if edges is None else edges
    best = None
    for size in sorted({float(e) / k for e in extent for k in range(1, max_spheres + 1)}, reverse=True):
        counts = np.maximum(1, np.ceil(extent / size - 1e-9)).astype(int)
        if counts.prod() > max_spheres:
            break
        best = counts
    assert best is not None
    spheres = []
    steps = extent / best
    for index in np.ndindex(*best):
        cell_lo = lo + np.array(index) * steps
        cell_hi = cell_lo + steps
        pad = 1e-9 * extent  # cells overlap by a hair, so that nothing falls between two
        points = _cell_polytope_points(local, edges, local_normals, local_offsets, cell_lo - pad, cell_hi + pad)
        if len(points) == 0:
            continue
        center, radius = enclosing_ball(points)
        spheres.append([*(center @ axes + mean), radius + rounding])
    return np.array(spheres)


def _segment_cover(vertices: np.ndarray, rounding: float, max_spheres: int) -> np.ndarray:
    """Balls covering a point or the segment through ``vertices`` (1 or 2 rows, or collinear), grown by ``rounding``."""
    if len(vertices) == 1 or np.ptp(vertices, axis=0).max() == 0:
        return np.array([[*vertices[0], rounding + 1e-15]])
    a, b = vertices[0], vertices[-1]
    if len(vertices) > 2:  # collinear points: their extreme pair
        direction = vertices[-1] - vertices[0]
        t = vertices @ direction
        a, b = vertices[int(np.argmin(t))], vertices[int(np.argmax(t))]
    k = max_spheres if rounding == 0 else max(1, min(max_spheres, math.ceil(np.linalg.norm(b - a) / rounding)))
    half = 0.5 * float(np.linalg.norm(b - a)) / k
    centers = a + ((np.arange(k) + 0.5) / k)[:, None] * (b - a)
    return np.column_stack([centers, np.full(k, (half + rounding) * (1 + 1e-12) + 1e-15)])


# ------------------------------------------------------------------------------------------ coal shapes
def _box_polytope(half: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float) * half
    normals = np.vstack([np.eye(3), -np.eye(3)])
    return corners, normals, np.concatenate([half, half])


def _prism_polytope(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A regular prism around the z axis whose side faces are tangent to the cylinder of ``radius``."""
    angles = (np.arange(CYLINDER_SIDES) + 0.5) * (2 * math.pi / CYLINDER_SIDES)
    corner = radius / math.cos(math.pi / CYLINDER_SIDES) * (1 + 1e-12)
    ring = np.column_stack([corner * np.cos(angles), corner * np.sin(angles)])
    vertices = np.vstack([np.column_stack([ring, np.full(len(ring), z)]) for z in (-half_length, half_length)])
    # face k lies between ring corners k and k + 1: its normal points at their midpoint
    mid = 0.5 * (ring + np.roll(ring, -1, axis=0))
    normals = np.column_stack([mid / np.linalg.norm(mid, axis=1)[:, None], np.zeros(CYLINDER_SIDES)])
    offsets = np.full(CYLINDER_SIDES, radius * (1 + 1e-12))
    normals = np.vstack([normals, [[0, 0, 1], [0, 0, -1]]])
    return vertices, normals, np.concatenate([offsets, [half_length, half_length]])


def _convex_parts(convex: coal.Convex) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, normals, offsets ``n . x <= offset``, edges) of a coal convex (its triangles' edges)."""
    points = np.array(convex.points(), dtype=float).reshape(-1, 3)
    normals = np.array(convex.normals(), dtype=float).reshape(-1, 3)
    offsets = -np.array(convex.offsets(), dtype=float).reshape(-1)  # coal: n . x + offset <= 0 inside
    slack = 1e-12 * max(1.0, float(np.abs(points).max()))
    triangles = np.array([[int(t[k]) for k in range(3)] for t in map(convex.polygons, range(convex.num_polygons))],
                         dtype=np.int64).reshape(-1, 3)
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    return points, normals, offsets + slack, np.unique(edges, axis=0)


def polytope_of(shape: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """(vertices, normals, offsets, edges, rounding) of a rounded polytope containing a coal shape, in its
    own frame (:class:`Body`)."""
    swept = float(shape.getSweptSphereRadius()) if hasattr(shape, "getSweptSphereRadius") else 0.0
    empty = np.zeros((0, 3)), np.zeros(0)
    no_edges = np.zeros((0, 2), dtype=np.int64)
    if isinstance(shape, coal.Box):
        v, n, o = _box_polytope(np.asarray(shape.halfSide, dtype=float))
        return v, n, o, hull_edges(v, n, o), swept
    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), *empty, no_edges, float(shape.radius) + swept
    if isinstance(shape, coal.Capsule):
        h = float(shape.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), *empty, np.array([[0, 1]]), float(shape.radius) + swept
    if isinstance(shape, coal.Cylinder):
        v, n, o = _prism_polytope(float(shape.radius), float(shape.halfLength))
        return v, n, o, hull_edges(v, n, o), swept
    if isinstance(shape, coal.Convex):
        return (*_convex_parts(shape), swept)
    if isinstance(shape, coal.BVHModelBase):
        mesh = shape.clone()
        if mesh.num_vertices < 4:
            raise UnsupportedGeometry(f"a mesh of {mesh.num_vertices} vertices has no volume")
        try:
            mesh.buildConvexHull(True, "Qt")
        except Exception as exc:  # qhull refuses flat or degenerate meshes
            raise UnsupportedGeometry(f"no convex hull for a mesh ({exc})") from None
        return (*_convex_parts(mesh.convex), swept)
    raise UnsupportedGeometry(f"no conservative form for a coal {type(shape).__name__}")


def body_of(shape: coal.CollisionGeometry, rotation: np.ndarray, translation: np.ndarray,
            max_spheres: int = MAX_SPHERES_PER_BODY) -> Body:
    """The :class:`Body` of a coal shape placed by (rotation, translation) (module docstring)."""
    vertices, normals, offsets, edges, rounding = polytope_of(shape)
    if isinstance(shape, (coal.Sphere,)):
        spheres = np.array([[0.0, 0.0, 0.0, rounding * (1 + 1e-12)]])
    else:
        spheres = sphere_cover(vertices, normals, offsets, rounding, max_spheres, edges if len(normals) else None)
    return Body(vertices, rounding, normals, offsets, spheres, edges).transformed(rotation, translation)


# ------------------------------------------------------------------------------------------ obstacles
#: Obstacle kinds of the fast model's scene arrays.
BOX, SPHERE, CYLINDER, CAPSULE, POLYTOPE = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class ObstacleShape:
    """One obstacle piece in the world frame, for the compiled kernels.

    ``kind`` is one of BOX, SPHERE, CYLINDER, CAPSULE (exact primitives with ``size``: half sides;
    radius; radius and half length; radius and half length) or POLYTOPE (``vertices`` and faces
    ``normals . x <= offsets``: a convex piece, or the hull of a mesh, which contains it). ``rounding``
    grows the shape (coal's swept-sphere radius). ``center``/``radius``: a ball holding it.
    """

    kind: int
    rotation: np.ndarray
    translation: np.ndarray
    size: np.ndarray
    rounding: float
    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    center: np.ndarray
    radius: float


def obstacle_of(shape: coal.CollisionGeometry, rotation: np.ndarray, translation: np.ndarray) -> ObstacleShape:
    """The :class:`ObstacleShape` of a coal shape at a world placement (module docstring)."""
    R, p = np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float)
    swept = float(shape.getSweptSphereRadius()) if hasattr(shape, "getSweptSphereRadius") else 0.0
    if isinstance(shape, coal.Box):
        hx, hy, hz = np.asarray(shape.halfSide, dtype=float).tolist()
        kind, size, radius = BOX, np.array([hx, hy, hz, 0.0]), math.sqrt(hx * hx + hy * hy + hz * hz)
    elif isinstance(shape, coal.Sphere):
        kind, size, radius = SPHERE, np.array([float(shape.radius), 0, 0, 0]), float(shape.radius)
    elif isinstance(shape, coal.Cylinder):
        r, h = float(shape.radius), float(shape.halfLength)
        kind, size, radius = CYLINDER, np.array([r, h, 0, 0]), math.hypot(r, h)
    elif isinstance(shape, coal.Capsule):
        r, h = float(shape.radius), float(shape.halfLength)
        kind, size, radius = CAPSULE, np.array([r, h, 0, 0]), r + h
    else:
        vertices, normals, offsets, edges, rounding = polytope_of(shape)
        body = Body(vertices, rounding, normals, offsets, np.zeros((0, 4)), edges).transformed(R, p)
        center, radius = body.bounding_sphere()
        return ObstacleShape(POLYTOPE, np.eye(3), np.zeros(3), np.zeros(4), body.rounding, body.vertices,
                             body.normals, body.offsets, center, radius)
    return ObstacleShape(kind, R, p, size, swept, _NO_POINTS, _NO_POINTS, _NO_OFFSETS, p.copy(),
                         radius * (1 + 1e-12) + swept)


# a primitive's (empty) vertices, normals and offsets: shared, read-only
_NO_POINTS, _NO_OFFSETS = np.zeros((0, 3)), np.zeros(0)
_NO_POINTS.flags.writeable = False
_NO_OFFSETS.flags.writeable = False

"""Plane polygon geometry for :class:`~armswarm.obstacles.Prism`: area, simplicity, ear clipping, rectangles.

Polygons are (n, 2) float arrays of (x, y) vertices, closed implicitly (the last vertex joins the first).
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from .errors import SceneError


def polygon_area2(poly: np.ndarray) -> float:
    """Twice the signed area of a polygon (counter-clockwise positive)."""
    x, y = poly[:, 0], poly[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def drop_collinear(poly: np.ndarray, tol: float) -> np.ndarray:
    keep = [i for i in range(len(poly))
            if abs(cross(poly[i - 1], poly[i], poly[(i + 1) % len(poly)])) > tol]
    return poly[keep]


def _segments_meet(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray, tol: float) -> bool:
    """True when the closed segments p1-p2 and q1-q2 share a point (crossing, touching or overlapping);
    ``tol`` is the tolerance of the cross products (an area)."""
    d1, d2 = cross(q1, q2, p1), cross(q1, q2, p2)
    d3, d4 = cross(p1, p2, q1), cross(p1, p2, q2)
    def opposite(u: float, v: float) -> bool:
        return (u > tol and v < -tol) or (u < -tol and v > tol)

    if opposite(d1, d2) and opposite(d3, d4):
        return True

    def on(a: np.ndarray, b: np.ndarray, p: np.ndarray, d: float) -> bool:  # p on segment a-b
        return abs(d) <= tol and bool(np.all(p >= np.minimum(a, b) - 1e-12 * np.abs(b - a).max())
                                      & np.all(p <= np.maximum(a, b) + 1e-12 * np.abs(b - a).max()))

    return on(q1, q2, p1, d1) or on(q1, q2, p2, d2) or on(p1, p2, q1, d3) or on(p1, p2, q2, d4)


def self_intersecting(poly: np.ndarray) -> bool:
    """True when the closed polygon is not simple: two non-adjacent edges meet (a figure 8, a vertex used
    twice), or two adjacent edges fold back onto each other (a zero-width spike)."""
    n = len(poly)
    scale = float(np.ptp(poly, axis=0).max()) if n else 0.0
    tol = 1e-12 * scale ** 2
    for i in range(n):  # adjacent edges a-b, b-c: a spike when they are collinear and point back
        a, b, c = poly[i - 1], poly[i], poly[(i + 1) % n]
        if abs(cross(a, b, c)) <= tol and float(np.dot(a - b, c - b)) > 0:
            return True
    edges = [(poly[i], poly[(i + 1) % n]) for i in range(n)]
    return any(_segments_meet(*edges[i], *edges[j], tol)
               for i in range(n) for j in range(i + 2, n) if not (i == 0 and j == n - 1))



def ear_clip(poly: np.ndarray) -> list[np.ndarray]:
    """Triangulate a simple counter-clockwise polygon by ear clipping (O(n^3), fine for obstacles)."""
    idx = list(range(len(poly)))
    triangles = []
    while len(idx) > 3:
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if cross(poly[a], poly[b], poly[c]) <= 0:
                continue  # reflex vertex: not an ear
            tri = poly[[a, b, c]]
            others = [poly[i] for i in idx if i not in (a, b, c)]
            if any(min(cross(tri[0], tri[1], p), cross(tri[1], tri[2], p), cross(tri[2], tri[0], p)) >= 0
                   for p in others):
                continue  # another vertex inside: not an ear
            triangles.append(tri)
            del idx[k]
            break
        else:
            raise SceneError("Prism polygon is self-intersecting; give a simple polygon (no crossing edges)")
    triangles.append(poly[idx])
    return triangles


def rectangle_as_box(part: np.ndarray, z_min: float, z_max: float) -> tuple[coal.Box, pin.SE3] | None:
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

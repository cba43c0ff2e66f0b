"""Compiled distance bounds of the fast model: a point to an obstacle, and GJK between convex shapes.

* :func:`point_distance`: the signed distance from a point to an obstacle (exact for the primitives, a
  lower bound for polytopes);
* :func:`gjk`: a lower bound on the distance between a body's rounded hull and an obstacle or another
  body: the separation ``-(h_A(-u) + h_B(u))`` along a direction ``u``, valid at every GJK iteration,
  starting from the direction that separated the pair last time. A body's support point comes from hill
  climbing over its hull's edges (a scan for small hulls).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import transform_point
from .layout import (
    BODY_H0,
    BODY_H1,
    BODY_JOINT,
    BODY_ROUNDING,
    BOX,
    CYLINDER,
    OBS_KIND,
    OBS_ROUNDING,
    OBS_SIZE,
    POLYTOPE,
    SPHERE,
)

_INF = np.inf
# GJK: iterations at most, and the relative gap between its upper and lower bound at which it stops.
GJK_ITERATIONS = 24
GJK_REL_TOL = 1e-7
# A lower bound of a touching or intersecting pair (any value <= 0 means "may collide").
_COLLIDES = -1.0e9
# Hulls of at most this many vertices are scanned; larger ones are hill-climbed.
_SCAN_VERTICES = 16


@njit(cache=True)
def _polytope_distance(x: float, y: float, z: float, PN: np.ndarray, f0: int, f1: int) -> float:
    """The largest face distance of a point to a polytope (faces PN[f0:f1]: normal, offset): exact
    outside a face, a lower bound near its edges, the depth inside."""
    best = -_INF
    for f in range(f0, f1):
        v = PN[f, 0] * x + PN[f, 1] * y + PN[f, 2] * z - PN[f, 3]
        if v > best:
            best = v
    return best


@njit(cache=True, inline="always")
def point_distance(x: float, y: float, z: float, O: np.ndarray, o: int, PN: np.ndarray, PNI: np.ndarray) -> float:
    """Signed distance (a lower bound for polytopes) from a point to obstacle ``o``."""
    k = O[o, OBS_KIND]
    if k == POLYTOPE:
        return _polytope_distance(x, y, z, PN, PNI[o], PNI[o + 1]) - O[o, OBS_ROUNDING]
    dx, dy, dz = x - O[o, 1], y - O[o, 2], z - O[o, 3]
    if k == SPHERE:
        return math.sqrt(dx * dx + dy * dy + dz * dz) - O[o, OBS_SIZE] - O[o, OBS_ROUNDING]
    # the point in the obstacle's frame: R^T d (R row-major at OBS_ROT)
    lx = O[o, 4] * dx + O[o, 7] * dy + O[o, 10] * dz
    ly = O[o, 5] * dx + O[o, 8] * dy + O[o, 11] * dz
    lz = O[o, 6] * dx + O[o, 9] * dy + O[o, 12] * dz
    if k == BOX:
        qx, qy, qz = abs(lx) - O[o, 13], abs(ly) - O[o, 14], abs(lz) - O[o, 15]
        ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
        return math.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0) - O[o, OBS_ROUNDING]
    if k == CYLINDER:  # along local z
        radial = math.sqrt(lx * lx + ly * ly) - O[o, 13]
        axial = abs(lz) - O[o, 14]
        orad, oax = max(radial, 0.0), max(axial, 0.0)
        return math.sqrt(orad * orad + oax * oax) + min(max(radial, axial), 0.0) - O[o, OBS_ROUNDING]
    cz = min(max(lz, -O[o, 14]), O[o, 14])  # capsule along local z
    return math.sqrt(lx * lx + ly * ly + (lz - cz) * (lz - cz)) - O[o, 13] - O[o, OBS_ROUNDING]


@njit(cache=True, inline="always")
def _obstacle_support(O: np.ndarray, o: int, PV: np.ndarray, PVI: np.ndarray, dx: float, dy: float,
                      dz: float) -> tuple:
    """Support point of obstacle ``o`` in world direction d."""
    k = O[o, OBS_KIND]
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    ux, uy, uz = (dx / n, dy / n, dz / n) if n > 0.0 else (0.0, 0.0, 0.0)
    r = O[o, OBS_ROUNDING]
    if k == POLYTOPE:
        best, bi = -_INF, PVI[o]
        for v in range(PVI[o], PVI[o + 1]):
            d = PV[v, 0] * dx + PV[v, 1] * dy + PV[v, 2] * dz
            if d > best:
                best, bi = d, v
        return PV[bi, 0] + r * ux, PV[bi, 1] + r * uy, PV[bi, 2] + r * uz
    if k == SPHERE:
        r += O[o, OBS_SIZE]
        return O[o, 1] + r * ux, O[o, 2] + r * uy, O[o, 3] + r * uz
    lx = O[o, 4] * dx + O[o, 7] * dy + O[o, 10] * dz
    ly = O[o, 5] * dx + O[o, 8] * dy + O[o, 11] * dz
    lz = O[o, 6] * dx + O[o, 9] * dy + O[o, 12] * dz
    if k == BOX:
        sx = O[o, 13] if lx >= 0 else -O[o, 13]
        sy = O[o, 14] if ly >= 0 else -O[o, 14]
        sz = O[o, 15] if lz >= 0 else -O[o, 15]
    elif k == CYLINDER:
        rho = math.sqrt(lx * lx + ly * ly)
        sx, sy = (O[o, 13] * lx / rho, O[o, 13] * ly / rho) if rho > 0.0 else (0.0, 0.0)
        sz = O[o, 14] if lz >= 0 else -O[o, 14]
    else:  # capsule
        sx, sy = 0.0, 0.0
        sz = O[o, 14] if lz >= 0 else -O[o, 14]
        r += O[o, 13]
    wx = O[o, 4] * sx + O[o, 5] * sy + O[o, 6] * sz + O[o, 1]
    wy = O[o, 7] * sx + O[o, 8] * sy + O[o, 9] * sz + O[o, 2]
    wz = O[o, 10] * sx + O[o, 11] * sy + O[o, 12] * sz + O[o, 3]
    return wx + r * ux, wy + r * uy, wz + r * uz


@njit(cache=True, inline="always")
def _body_support(T: np.ndarray, B: np.ndarray, g: int, HV: np.ndarray, ADJS: np.ndarray, ADJ: np.ndarray,
                  warm: np.ndarray, slot: int, side: int, dx: float, dy: float, dz: float) -> tuple:
    """Support point of body g's rounded hull (vertices in its joint's frame) in world direction d: the
    vertex of largest dot product, by hill climbing over the hull's edges from the one this pair found
    last (``warm[slot, side]``: a pair's direction changes little from one query to the next; a local
    maximum of a linear function on a convex polytope is global), or by a scan for small hulls."""
    j = int(B[g, BODY_JOINT])
    if j < 0:
        lx, ly, lz = dx, dy, dz
    else:
        lx = T[j, 0, 0] * dx + T[j, 1, 0] * dy + T[j, 2, 0] * dz
        ly = T[j, 0, 1] * dx + T[j, 1, 1] * dy + T[j, 2, 1] * dz
        lz = T[j, 0, 2] * dx + T[j, 1, 2] * dy + T[j, 2, 2] * dz
    s0, s1 = int(B[g, BODY_H0]), int(B[g, BODY_H1])
    if s1 - s0 <= _SCAN_VERTICES:
        best, bi = -_INF, s0
        for k in range(s0, s1):
            v = HV[k, 0] * lx + HV[k, 1] * ly + HV[k, 2] * lz
            if v > best:
                best, bi = v, k
    else:
        bi = warm[slot, side]
        best = HV[bi, 0] * lx + HV[bi, 1] * ly + HV[bi, 2] * lz
        moved = True
        while moved:
            moved = False
            for e in range(ADJS[bi], ADJS[bi + 1]):
                k = ADJ[e]
                v = HV[k, 0] * lx + HV[k, 1] * ly + HV[k, 2] * lz
                if v > best:
                    best, bi, moved = v, k, True
        warm[slot, side] = bi
    x, y, z = transform_point(T, j, HV[bi, 0], HV[bi, 1], HV[bi, 2])
    rounding = B[g, BODY_ROUNDING]
    if rounding > 0.0:
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        if n > 0.0:
            x, y, z = x + rounding * dx / n, y + rounding * dy / n, z + rounding * dz / n
    return x, y, z


@njit(cache=True)
def _closest_on_triangle(S: np.ndarray, ia: int, ib: int, ic: int, vr: int, fr: int) -> int:
    """Closest point of triangle S[ia], S[ib], S[ic] to the origin (Ericson, Real-Time Collision
    Detection 5.1.5) into S[vr]; the face holding it is written to S[fr:fr + m]; returns m."""
    ax, ay, az = S[ia, 0], S[ia, 1], S[ia, 2]
    bx, by, bz = S[ib, 0], S[ib, 1], S[ib, 2]
    cx, cy, cz = S[ic, 0], S[ic, 1], S[ic, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    d1 = -(abx * ax + aby * ay + abz * az)
    d2 = -(acx * ax + acy * ay + acz * az)
    if d1 <= 0.0 and d2 <= 0.0:
        S[vr, 0], S[vr, 1], S[vr, 2] = ax, ay, az
        S[fr, 0], S[fr, 1], S[fr, 2] = ax, ay, az
        return 1
    d3 = -(abx * bx + aby * by + abz * bz)
    d4 = -(acx * bx + acy * by + acz * bz)
    if d3 >= 0.0 and d4 <= d3:
        S[vr, 0], S[vr, 1], S[vr, 2] = bx, by, bz
        S[fr, 0], S[fr, 1], S[fr, 2] = bx, by, bz
        return 1
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0 and d1 - d3 > 0.0:  # (d1 - d3 = |ab|^2: 0 for a repeated vertex)
        t = d1 / (d1 - d3)
        S[vr, 0], S[vr, 1], S[vr, 2] = ax + t * abx, ay + t * aby, az + t * abz
        S[fr, 0], S[fr, 1], S[fr, 2] = ax, ay, az
        S[fr + 1, 0], S[fr + 1, 1], S[fr + 1, 2] = bx, by, bz
        return 2
    d5 = -(abx * cx + aby * cy + abz * cz)
    d6 = -(acx * cx + acy * cy + acz * cz)
    if d6 >= 0.0 and d5 <= d6:
        S[vr, 0], S[vr, 1], S[vr, 2] = cx, cy, cz
        S[fr, 0], S[fr, 1], S[fr, 2] = cx, cy, cz
        return 1
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0 and d2 - d6 > 0.0:
        t = d2 / (d2 - d6)
        S[vr, 0], S[vr, 1], S[vr, 2] = ax + t * acx, ay + t * acy, az + t * acz
        S[fr, 0], S[fr, 1], S[fr, 2] = ax, ay, az
        S[fr + 1, 0], S[fr + 1, 1], S[fr + 1, 2] = cx, cy, cz
        return 2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0 and (d4 - d3) + (d5 - d6) > 0.0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        S[vr, 0], S[vr, 1], S[vr, 2] = bx + t * (cx - bx), by + t * (cy - by), bz + t * (cz - bz)
        S[fr, 0], S[fr, 1], S[fr, 2] = bx, by, bz
        S[fr + 1, 0], S[fr + 1, 1], S[fr + 1, 2] = cx, cy, cz
        return 2
    denom = va + vb + vc
    if denom == 0.0:  # a degenerate triangle: its first vertex
        S[vr, 0], S[vr, 1], S[vr, 2] = ax, ay, az
        S[fr, 0], S[fr, 1], S[fr, 2] = ax, ay, az
        return 1
    v, w = vb / denom, vc / denom
    S[vr, 0], S[vr, 1], S[vr, 2] = ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w
    S[fr, 0], S[fr, 1], S[fr, 2] = ax, ay, az
    S[fr + 1, 0], S[fr + 1, 1], S[fr + 1, 2] = bx, by, bz
    S[fr + 2, 0], S[fr + 2, 1], S[fr + 2, 2] = cx, cy, cz
    return 3


@njit(cache=True)
def _closest_on_simplex(G: np.ndarray, n: int) -> int:
    """The point of the simplex G[:n] nearest the origin into G[4]; the simplex is reduced in place to
    the smallest face that holds it; returns the new size, or 4 when the origin is inside a
    tetrahedron. G: (12, 3) scratch (rows 5-11 hold a tetrahedron's faces)."""
    if n == 1:
        G[4] = G[0]
        return 1
    if n == 2:
        ax, ay, az = G[0, 0], G[0, 1], G[0, 2]
        ex, ey, ez = G[1, 0] - ax, G[1, 1] - ay, G[1, 2] - az
        ee = ex * ex + ey * ey + ez * ez
        t = -(ax * ex + ay * ey + az * ez) / ee if ee > 0 else 0.0
        if t <= 0.0:
            G[4] = G[0]
            return 1
        if t >= 1.0:
            G[0] = G[1]
            G[4] = G[0]
            return 1
        G[4, 0], G[4, 1], G[4, 2] = ax + t * ex, ay + t * ey, az + t * ez
        return 2
    if n == 3:
        return _closest_on_triangle(G, 0, 1, 2, 4, 0)
    # a tetrahedron: the origin is inside unless it lies beyond some face (away from the fourth vertex)
    best = _INF
    kept = -1
    for f in range(4):
        a, b, c, d = (0, 1, 2, 3) if f == 0 else (0, 1, 3, 2) if f == 1 else (0, 2, 3, 1) if f == 2 else (1, 2, 3, 0)
        ux, uy, uz = G[b, 0] - G[a, 0], G[b, 1] - G[a, 1], G[b, 2] - G[a, 2]
        wx, wy, wz = G[c, 0] - G[a, 0], G[c, 1] - G[a, 1], G[c, 2] - G[a, 2]
        nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        side_origin = -(nx * G[a, 0] + ny * G[a, 1] + nz * G[a, 2])
        side_d = nx * (G[d, 0] - G[a, 0]) + ny * (G[d, 1] - G[a, 1]) + nz * (G[d, 2] - G[a, 2])
        if side_origin * side_d > 0.0:  # the origin is on the fourth vertex's side of this face
            continue
        G[5], G[6], G[7] = G[a], G[b], G[c]
        m = _closest_on_triangle(G, 5, 6, 7, 8, 5)
        dist = G[8, 0] * G[8, 0] + G[8, 1] * G[8, 1] + G[8, 2] * G[8, 2]
        if dist < best:
            best, kept = dist, m
            G[4] = G[8]
            G[9], G[10], G[11] = G[5], G[6], G[7]
    if kept < 0:
        G[4] = 0.0
        return 4
    for r in range(kept):
        G[r] = G[9 + r]
    return kept


@njit(cache=True)
def gjk(T: np.ndarray, G: np.ndarray, warm: np.ndarray, last: np.ndarray, slot: int, B: np.ndarray,
        HV: np.ndarray, ADJS: np.ndarray, ADJ: np.ndarray, g: int, h: int, O: np.ndarray, PV: np.ndarray,
        PVI: np.ndarray, o: int, stop_at: float) -> float:
    """A lower bound on the distance between body ``g`` and body ``h`` (h >= 0) or obstacle ``o``, at the
    placements T: the separation ``-(h_A(-u) + h_B(u))`` along a direction ``u``, the best over GJK's
    iterations (each is valid on its own). The first direction is the one this pair ended with last
    time (``last[slot]``). Stops as soon as the bound reaches ``stop_at`` or GJK converges; <= 0 when
    they may touch."""
    best = _COLLIDES
    vx, vy, vz = last[slot, 0], last[slot, 1], last[slot, 2]
    if vx == 0.0 and vy == 0.0 and vz == 0.0:
        vx = 1.0
    n = 0
    for _ in range(GJK_ITERATIONS):
        vv = vx * vx + vy * vy + vz * vz
        if vv <= 0.0:
            return best if best < 0.0 else 0.0
        # w = s_A(-v) - s_B(v), a point of the difference A - B
        sx, sy, sz = _body_support(T, B, g, HV, ADJS, ADJ, warm, slot, 0, -vx, -vy, -vz)
        if h >= 0:
            tx, ty, tz = _body_support(T, B, h, HV, ADJS, ADJ, warm, slot, 1, vx, vy, vz)
        else:
            tx, ty, tz = _obstacle_support(O, o, PV, PVI, vx, vy, vz)
        wx, wy, wz = sx - tx, sy - ty, sz - tz
        vw = vx * wx + vy * wy + vz * wz
        bound = vw / math.sqrt(vv)
        if bound > best:
            best = bound
            last[slot, 0], last[slot, 1], last[slot, 2] = vx, vy, vz
        if best >= stop_at or (n > 0 and vv - vw <= GJK_REL_TOL * vv):
            return best
        G[n, 0], G[n, 1], G[n, 2] = wx, wy, wz
        n = _closest_on_simplex(G, n + 1)
        if n == 4:
            return best if best < 0.0 else 0.0
        vx, vy, vz = G[4, 0], G[4, 1], G[4, 2]
    return best

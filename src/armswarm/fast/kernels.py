"""Compiled kernels of the fast model (numba, ``cache=True``: compiled once per machine, then loaded).

Everything here works on a few flat arrays, packed by :mod:`armswarm.fast.model` (the arm: the tuple
``arm``) and :mod:`armswarm.fast.world` (the obstacles: the tuple ``obs``); the row layouts are the
``ARM_*``, ``BODY_*`` and ``OBS_*`` constants below. (Few arrays, passed one by one to the helpers:
numba pays for every array a call passes, so a helper that took the tuples would cost more than the
distance it computes.)

* :func:`fk`: the joint placements of one configuration (Pinocchio's recursion: parent placement x
  joint placement x joint motion);
* :func:`clearances_at`: per *component* (each moving collision body against every obstacle, then each
  self-collision pair) a lower bound on the exact geometry's distance, computed only as far as the
  caller needs it. Three levels, each a valid lower bound on its own: the body's bounding ball, its
  sphere cover, and, when those come within ``fine``, GJK on the body's convex hull (the separation
  ``-(h_A(-u) + h_B(u))`` along a direction ``u``, valid at every GJK iteration, starting from the
  direction that separated the pair last time);
* :func:`prove_segment`: a straight joint-space segment is collision-free when, for each component,
  the clearances at its two ends add up to more than how far any point of that body (relative to its
  partner, for a self pair) can move along it (``motion_radii @ |b - a|``); otherwise the midpoint is
  evaluated and the halves are judged, breadth first (a collision is met early), each only for the
  components still open and each midpoint only as far as its halves need.

The planners over these proofs are in :mod:`armswarm.fast.planning`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_INF = np.inf
# GJK: iterations at most, and the relative gap between its upper and lower bound at which it stops.
GJK_ITERATIONS = 24
GJK_REL_TOL = 1e-7
# A lower bound of a touching or intersecting pair (any value <= 0 means "may collide").
_COLLIDES = -1.0e9
# Subtracted from every clearance (length unit): coal, the exact reference, counts two shapes nearer than
# its GJK tolerance (1e-6 by default, absolute) as touching, so nearer than that is never called free here.
_SLACK = 2e-6
# Hulls of at most this many vertices are scanned; larger ones are hill-climbed.
_SCAN_VERTICES = 16

# Row layouts. A joint (arm[0]): parent joint (-1: the world), kind (0 revolute, 1 prismatic), index
# in q, axis (3, joint frame), placement in the parent's frame (3 x 4, row-major).
ARM_PARENT, ARM_KIND, ARM_Q, ARM_AXIS, ARM_PLACEMENT, ARM_WIDTH = 0, 1, 2, 3, 6, 18
# A body (arm[1]): its joint (-1: fixed to the world), bounding ball (centre 3, radius; joint frame),
# hull rounding, first and end rows of its spheres (arm[2]) and hull vertices (arm[3]).
BODY_JOINT, BODY_BALL, BODY_ROUNDING, BODY_S0, BODY_S1, BODY_H0, BODY_H1, BODY_WIDTH = 0, 1, 5, 6, 7, 8, 9, 10
# An obstacle (obs[0]): kind, position (3), rotation (3 x 3 row-major), size (3: box half sides;
# sphere radius; cylinder or capsule radius and half length), rounding, bounding ball (centre, radius).
OBS_KIND, OBS_POS, OBS_ROT, OBS_SIZE, OBS_ROUNDING, OBS_BALL, OBS_WIDTH = 0, 1, 4, 13, 16, 17, 21
BOX, SPHERE, CYLINDER, CAPSULE, POLYTOPE = 0, 1, 2, 3, 4


# ------------------------------------------------------------------------------------------ random
@njit(cache=True)
def rng_next(state: np.ndarray) -> float:
    """A uniform float in [0, 1) from xorshift64* (``state``: one uint64, updated in place)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


# ------------------------------------------------------------------------------------------ kinematics
@njit(cache=True)
def fk(q: np.ndarray, J: np.ndarray, T: np.ndarray) -> None:
    """World placements of the joints at ``q`` (joint coordinates) into ``T`` (nj + 1, 3, 4): T[j] for
    joint j (rows of ``J``, parents first), T[nj] scratch."""
    nj = len(J)
    L = T[nj]
    for j in range(nj):
        x = q[int(J[j, ARM_Q])]
        ax, ay, az = J[j, ARM_AXIS], J[j, ARM_AXIS + 1], J[j, ARM_AXIS + 2]
        P = ARM_PLACEMENT
        if J[j, ARM_KIND] == 0.0:  # revolute: placement rotation x Rodrigues(axis, x)
            c, s = math.cos(x), math.sin(x)
            t = 1.0 - c
            m00, m01, m02 = c + ax * ax * t, ax * ay * t - az * s, ax * az * t + ay * s
            m10, m11, m12 = ay * ax * t + az * s, c + ay * ay * t, ay * az * t - ax * s
            m20, m21, m22 = az * ax * t - ay * s, az * ay * t + ax * s, c + az * az * t
            for r in range(3):
                p0, p1, p2 = J[j, P + 4 * r], J[j, P + 4 * r + 1], J[j, P + 4 * r + 2]
                L[r, 0] = p0 * m00 + p1 * m10 + p2 * m20
                L[r, 1] = p0 * m01 + p1 * m11 + p2 * m21
                L[r, 2] = p0 * m02 + p1 * m12 + p2 * m22
                L[r, 3] = J[j, P + 4 * r + 3]
        else:  # prismatic: placement translation + rotation @ (axis * x)
            for r in range(3):
                p0, p1, p2 = J[j, P + 4 * r], J[j, P + 4 * r + 1], J[j, P + 4 * r + 2]
                L[r, 0], L[r, 1], L[r, 2] = p0, p1, p2
                L[r, 3] = J[j, P + 4 * r + 3] + x * (p0 * ax + p1 * ay + p2 * az)
        p = int(J[j, ARM_PARENT])
        if p < 0:
            T[j] = L
        else:
            for r in range(3):
                for k in range(4):
                    v = T[p, r, 0] * L[0, k] + T[p, r, 1] * L[1, k] + T[p, r, 2] * L[2, k]
                    T[j, r, k] = v + (T[p, r, 3] if k == 3 else 0.0)


@njit(cache=True, inline="always")
def _apply(T: np.ndarray, j: int, x: float, y: float, z: float) -> tuple:
    """T[j] (the identity for j < 0) applied to the point (x, y, z)."""
    if j < 0:
        return x, y, z
    return (T[j, 0, 0] * x + T[j, 0, 1] * y + T[j, 0, 2] * z + T[j, 0, 3],
            T[j, 1, 0] * x + T[j, 1, 1] * y + T[j, 1, 2] * z + T[j, 1, 3],
            T[j, 2, 0] * x + T[j, 2, 1] * y + T[j, 2, 2] * z + T[j, 2, 3])


# ------------------------------------------------------------------------------------------ distances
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
                  warm: np.ndarray, dx: float, dy: float, dz: float) -> tuple:
    """Support point of body g's rounded hull (vertices in its joint's frame) in world direction d: the
    vertex of largest dot product, by hill climbing over the hull's edges from the last one found
    (``warm[g]``; a local maximum of a linear function on a convex polytope is global), or by a scan
    for small hulls."""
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
        bi = warm[g]
        best = HV[bi, 0] * lx + HV[bi, 1] * ly + HV[bi, 2] * lz
        moved = True
        while moved:
            moved = False
            for e in range(ADJS[bi], ADJS[bi + 1]):
                k = ADJ[e]
                v = HV[k, 0] * lx + HV[k, 1] * ly + HV[k, 2] * lz
                if v > best:
                    best, bi, moved = v, k, True
        warm[g] = bi
    x, y, z = _apply(T, j, HV[bi, 0], HV[bi, 1], HV[bi, 2])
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
        sx, sy, sz = _body_support(T, B, g, HV, ADJS, ADJ, warm, -vx, -vy, -vz)
        if h >= 0:
            tx, ty, tz = _body_support(T, B, h, HV, ADJS, ADJ, warm, vx, vy, vz)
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


# ------------------------------------------------------------------------------------------ clearances
@njit(cache=True, inline="always")
def _world_spheres(T: np.ndarray, W: np.ndarray, stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray,
                   g: int) -> None:
    """World centres of body g's spheres into W, computed once per configuration (``stamp[g] == now``)."""
    if stamp[g] != now:
        j = int(B[g, BODY_JOINT])
        for s in range(int(B[g, BODY_S0]), int(B[g, BODY_S1])):
            W[s, 0], W[s, 1], W[s, 2] = _apply(T, j, SPH[s, 0], SPH[s, 1], SPH[s, 2])
        stamp[g] = now


@njit(cache=True)
def _body_obstacle(T: np.ndarray, G: np.ndarray, warm: np.ndarray, last: np.ndarray, W: np.ndarray,
                   stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray, HV: np.ndarray, ADJS: np.ndarray,
                   ADJ: np.ndarray, O: np.ndarray, PV: np.ndarray, PVI: np.ndarray, PN: np.ndarray,
                   PNI: np.ndarray, g: int, o: int, d: float, best: float, fine: float) -> float:
    """min(best, lower bound on the distance of body g to obstacle o), its ball ``d`` from it: the
    sphere cover, GJK on the hull when those come within ``fine`` (module docstring)."""
    _world_spheres(T, W, stamp, now, B, SPH, g)
    m = _INF
    for s in range(int(B[g, BODY_S0]), int(B[g, BODY_S1])):
        ds = point_distance(W[s, 0], W[s, 1], W[s, 2], O, o, PN, PNI) - SPH[s, 3]
        if ds < m:
            m = ds
    if d > m:
        m = d
    if m < best and m < fine:
        lb = gjk(T, G, warm, last, g * len(O) + o, B, HV, ADJS, ADJ, g, -1, O, PV, PVI, o, min(best, fine))
        if lb > m:
            m = lb
    return min(best, m)


@njit(cache=True)
def _body_body(T: np.ndarray, G: np.ndarray, warm: np.ndarray, last: np.ndarray, W: np.ndarray,
               stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray, HV: np.ndarray, ADJS: np.ndarray,
               ADJ: np.ndarray, O: np.ndarray, PV: np.ndarray, PVI: np.ndarray, slot: int, g: int, h: int,
               d: float, bx: float, by: float, bz: float, best: float, fine: float) -> float:
    """min(best, lower bound on the distance between bodies g and h), their balls ``d`` apart (h's
    centred at b): per sphere of g, its distance to h's ball or to h's nearest sphere; then GJK."""
    _world_spheres(T, W, stamp, now, B, SPH, g)
    _world_spheres(T, W, stamp, now, B, SPH, h)
    rh = B[h, BODY_BALL + 3]
    h0, h1 = int(B[h, BODY_S0]), int(B[h, BODY_S1])
    m = _INF
    for s in range(int(B[g, BODY_S0]), int(B[g, BODY_S1])):
        x, y, z = W[s, 0], W[s, 1], W[s, 2]
        to_ball = math.sqrt((x - bx) ** 2 + (y - by) ** 2 + (z - bz) ** 2) - SPH[s, 3] - rh
        if to_ball >= best:
            m = min(m, to_ball)
            continue
        for t in range(h0, h1):
            ds = math.sqrt((x - W[t, 0]) ** 2 + (y - W[t, 1]) ** 2 + (z - W[t, 2]) ** 2) - SPH[s, 3] - SPH[t, 3]
            if ds < m:
                m = ds
    if d > m:
        m = d
    if m < best and m < fine:
        lb = gjk(T, G, warm, last, slot, B, HV, ADJS, ADJ, g, h, O, PV, PVI, -1, min(best, fine))
        if lb > m:
            m = lb
    return min(best, m)


@njit(cache=True)
def context(arm: tuple, obs: tuple) -> tuple:
    """Scratch for :func:`clearances_at`: (joint placements (nj + 1, 3, 4), GJK's simplex rows (12, 3),
    each body's last support vertex (hill climbing), world sphere centres (S, 3), the configuration
    number each body's centres are for, the current configuration's number (1,), each pair's last
    separating direction (bodies x obstacles, then self pairs: GJK's first guess))."""
    B = arm[1]
    nb = len(B)
    warm = np.empty(nb, dtype=np.int64)
    for g in range(nb):
        warm[g] = int(B[g, BODY_H0])
    return (np.empty((len(arm[0]) + 1, 3, 4)), np.empty((12, 3)), warm, np.empty((len(arm[2]), 3)),
            np.full(nb, -1, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros((nb * len(obs[0]) + len(arm[7]), 3)))


@njit(cache=True)
def clearances_at(ctx: tuple, arm: tuple, obs: tuple, need: np.ndarray, padding: float, fine: float,
                  out: np.ndarray) -> bool:
    """Components' clearance lower bounds at the placements ``ctx[0]`` (:func:`fk`) into ``out``:
    moving bodies first (less ``padding``), then self pairs, each less a slack of 2e-6 (coal's tolerance).
    Component k is computed only as far as ``need[k]``: its value is min(lower bound, need[k]) (each
    level stops as soon as it reaches that), and it is skipped where ``need[k] <= 0``. Returns True
    when every one computed is > 0. ``ctx``: :func:`context`."""
    T, G, warm, W, stamp, counter, last = ctx
    B, SPH, HV, ADJS, ADJ, moving, pairs = arm[1], arm[2], arm[3], arm[4], arm[5], arm[6], arm[7]
    O, PV, PVI, PN, PNI = obs
    counter[0] += 1  # a new configuration: the cached sphere centres are stale
    now = counter[0]
    nm, no, nb = len(moving), len(O), len(B)
    free = True
    for i in range(nm):
        if need[i] <= 0.0:
            continue
        g = moving[i]
        cx, cy, cz = _apply(T, int(B[g, BODY_JOINT]), B[g, 1], B[g, 2], B[g, 3])
        rg = B[g, BODY_BALL + 3]
        best = need[i] + padding + _SLACK
        for o in range(no):  # the balls first: most obstacles are far from most bodies
            ex, ey, ez = cx - O[o, OBS_BALL], cy - O[o, OBS_BALL + 1], cz - O[o, OBS_BALL + 2]
            reach = best + rg + O[o, OBS_BALL + 3]
            if ex * ex + ey * ey + ez * ez < reach * reach:
                d = point_distance(cx, cy, cz, O, o, PN, PNI) - rg
                if d < best:
                    best = _body_obstacle(T, G, warm, last, W, stamp, now, B, SPH, HV, ADJS, ADJ, O, PV, PVI, PN, PNI,
                                          g, o, d, best, fine + padding)
        out[i] = best - padding - _SLACK
        if out[i] <= 0.0:
            free = False
    for k in range(len(pairs)):
        if need[nm + k] <= 0.0:
            continue
        g, h = pairs[k, 0], pairs[k, 1]
        ax, ay, az = _apply(T, int(B[g, BODY_JOINT]), B[g, 1], B[g, 2], B[g, 3])
        bx, by, bz = _apply(T, int(B[h, BODY_JOINT]), B[h, 1], B[h, 2], B[h, 3])
        d = math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) - B[g, BODY_BALL + 3] - B[h, BODY_BALL + 3]
        best = need[nm + k] + _SLACK
        if d < best:
            best = _body_body(T, G, warm, last, W, stamp, now, B, SPH, HV, ADJS, ADJ, O, PV, PVI, nb * no + k, g, h,
                              d, bx, by, bz, best, fine)
        out[nm + k] = best - _SLACK
        if out[nm + k] <= 0.0:
            free = False
    return free


@njit(cache=True)
def fixed_clearance(arm: tuple, obs: tuple, fixed: np.ndarray, cap: float) -> float:
    """A lower bound on the distance of the bodies fixed to the world (``fixed``: their indices) to the
    obstacles, up to ``cap`` (GJK run to convergence; less the slack): constant, so the components leave
    them out."""
    T, G, warm, W, stamp, counter, last = context(arm, obs)
    B, SPH, HV, ADJS, ADJ = arm[1], arm[2], arm[3], arm[4], arm[5]
    O, PV, PVI, PN, PNI = obs
    best = cap + _SLACK
    for g in fixed:
        cx, cy, cz, rg = B[g, 1], B[g, 2], B[g, 3], B[g, BODY_BALL + 3]
        for o in range(len(O)):
            d = point_distance(cx, cy, cz, O, o, PN, PNI) - rg
            if d < best:
                best = _body_obstacle(T, G, warm, last, W, stamp, 0, B, SPH, HV, ADJS, ADJ, O, PV, PVI, PN, PNI,
                                      g, o, d, best, _INF)
    return best - _SLACK


@njit(cache=True)
def clearances(Q: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float, fine: float) -> np.ndarray:
    """(S, nq) configurations -> (S, components) clearance lower bounds, each up to ``cap``
    (:func:`clearances_at`)."""
    ncomp = len(arm[6]) + len(arm[7])
    out = np.empty((len(Q), ncomp))
    ctx = context(arm, obs)
    need = np.full(ncomp, cap)
    for s in range(len(Q)):
        fk(Q[s], arm[0], ctx[0])
        clearances_at(ctx, arm, obs, need, padding, fine, out[s])
    return out


@njit(cache=True)
def joint_placements(Q: np.ndarray, arm: tuple) -> np.ndarray:
    """(S, nj, 3, 4) joint placements of each configuration (for tests against Pinocchio)."""
    out = np.empty((len(Q), len(arm[0]), 3, 4))
    T = np.empty((len(arm[0]) + 1, 3, 4))
    for s in range(len(Q)):
        fk(Q[s], arm[0], T)
        out[s] = T[:-1]
    return out


# ------------------------------------------------------------------------------------------ proofs
@njit(cache=True)
def proof_work(arm: tuple, obs: tuple, max_evals: int) -> tuple:
    """Scratch for :func:`prove_segment` (made once per kernel call, reused for every segment):
    (:func:`context`, clearance rows, pieces, open components per piece, need per component, a
    configuration, motion bounds per component)."""
    ncomp, nq = arm[8].shape
    n = max_evals + 4
    return (context(arm, obs), np.empty((n, ncomp)), np.empty((n, 4)), np.zeros((n, ncomp), dtype=np.bool_),
            np.zeros(ncomp), np.empty(nq), np.empty(ncomp))


@njit(cache=True)
def prove_arc(q0: np.ndarray, v: np.ndarray, acc: np.ndarray, ca: np.ndarray, cb: np.ndarray, arm: tuple,
              obs: tuple, cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
              work: tuple) -> tuple:
    """Prove the arc q(t) = q0 + v t + acc t^2 / 2, t in [0, 1], collision-free from its ends'
    clearances ``ca``, ``cb`` (module docstring; a straight segment a -> b is q0 = a, v = b - a, acc = 0).
    Joint j moves at most ``max(|v_j|, |v_j + acc_j|)`` per unit of t, so a piece of length L of t moves
    component k's body at most L x that @ motion_radii[k]. Returns (proven, points evaluated); not
    proven when a point may collide, a piece below ``min_bound`` (motion bound) stays open, or
    ``max_evals`` points were not enough. ``work``: :func:`proof_work`."""
    ctx, C, pieces, opened, need, mid, bound = work
    mrad = arm[8]
    ncomp, nq = mrad.shape
    any_open = False
    for k in range(ncomp):
        total = 0.0
        for j in range(nq):
            total += max(abs(v[j]), abs(v[j] + acc[j])) * mrad[k, j]
        bound[k] = total
        opened[0, k] = ca[k] + cb[k] <= total
        any_open = any_open or opened[0, k]
    if not any_open:
        return True, 0
    C[0] = ca
    C[1] = cb
    rows = 2
    # a piece: t0, t1, the rows of its ends' clearances; its open components in ``opened``
    pieces[0, 0], pieces[0, 1], pieces[0, 2], pieces[0, 3] = 0.0, 1.0, 0.0, 1.0
    head, tail = 0, 1
    evals = 0
    capacity = len(pieces)
    while head < tail:
        i = head % capacity
        head += 1
        t0, t1 = pieces[i, 0], pieces[i, 1]
        r0, r1 = int(pieces[i, 2]), int(pieces[i, 3])
        half = 0.5 * (t1 - t0)
        widest = 0.0
        for k in range(ncomp):
            if opened[i, k]:
                widest = max(widest, 2.0 * half * bound[k])
                # enough at the midpoint to close both halves for k (any free value when the ends suffice)
                need[k] = min(cap, max((half * bound[k] - min(C[r0, k], C[r1, k])) * (1.0 + 1e-9) + 1e-12, 1e-12))
            else:
                need[k] = 0.0
        if widest < min_bound or evals >= max_evals or rows >= len(C) or tail - head + 2 > capacity:
            return False, evals
        tm = t0 + half
        for j in range(nq):
            mid[j] = q0[j] + tm * (v[j] + 0.5 * tm * acc[j])
        fk(mid, arm[0], ctx[0])
        r = rows
        rows += 1
        evals += 1
        if not clearances_at(ctx, arm, obs, need, padding, fine, C[r]):
            return False, evals
        for side in range(2):
            lo_row, hi_row = (r0, r) if side == 0 else (r, r1)
            still = False
            slot = tail % capacity
            for k in range(ncomp):
                o = opened[i, k] and C[lo_row, k] + C[hi_row, k] <= half * bound[k]
                opened[slot, k] = o
                still = still or o
            if still:
                pieces[slot, 0] = t0 if side == 0 else tm
                pieces[slot, 1] = tm if side == 0 else t1
                pieces[slot, 2], pieces[slot, 3] = float(lo_row), float(hi_row)
                tail += 1
    return True, evals


@njit(cache=True)
def prove_segment(a: np.ndarray, b: np.ndarray, ca: np.ndarray, cb: np.ndarray, arm: tuple, obs: tuple,
                  cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
                  work: tuple) -> tuple:
    """:func:`prove_arc` of the straight segment a -> b."""
    return prove_arc(a, b - a, np.zeros(len(a)), ca, cb, arm, obs, cap, padding, fine, min_bound, max_evals, work)


@njit(cache=True)
def prove_arcs(Q0: np.ndarray, V: np.ndarray, ACC: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float,
               fine: float, min_bound: float, max_evals: int) -> tuple:
    """Prove each arc Q0[i] + V[i] t + ACC[i] t^2 / 2, t in [0, 1] (:func:`prove_arc`): ((K,) bool, points)."""
    work = proof_work(arm, obs, max_evals)
    ends = Q0 + V + 0.5 * ACC
    ca, cb = clearances(Q0, arm, obs, cap, padding, fine), clearances(ends, arm, obs, cap, padding, fine)
    out = np.zeros(len(Q0), dtype=np.bool_)
    total = 2 * len(Q0)
    for i in range(len(Q0)):
        if ca[i].min() <= 0.0 or cb[i].min() <= 0.0:
            continue
        ok, evals = prove_arc(Q0[i], V[i], ACC[i], ca[i], cb[i], arm, obs, cap, padding, fine, min_bound, max_evals,
                              work)
        out[i] = ok
        total += evals
    return out, total


@njit(cache=True)
def prove_segments(A: np.ndarray, B: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float,
                   fine: float, min_bound: float, max_evals: int) -> tuple:
    """Prove each segment A[i] -> B[i]: ((K,) bool, points evaluated)."""
    work = proof_work(arm, obs, max_evals)
    ca, cb = clearances(A, arm, obs, cap, padding, fine), clearances(B, arm, obs, cap, padding, fine)
    out = np.zeros(len(A), dtype=np.bool_)
    total = 2 * len(A)
    for i in range(len(A)):
        if ca[i].min() <= 0.0 or cb[i].min() <= 0.0:
            continue
        ok, evals = prove_segment(A[i], B[i], ca[i], cb[i], arm, obs, cap, padding, fine, min_bound,
                                  max_evals, work)
        out[i] = ok
        total += evals
    return out, total

"""Compiled clearance queries of the fast model: per component, a lower bound on its exact distance.

A *component* is each moving collision body against every obstacle, then each self-collision pair. Its
clearance is computed only as far as the caller needs it, in three levels, each a valid lower bound on
its own: the body's bounding ball, its sphere cover, and, when those come within ``fine``, GJK on the
body's convex hull (:func:`~armswarm.fast.distance.gjk`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .distance import gjk, point_distance
from .kinematics import fk, transform_point
from .layout import BODY_BALL, BODY_H0, BODY_JOINT, BODY_S0, BODY_S1, OBS_BALL

_INF = np.inf
# Subtracted from every clearance (length unit): coal, the exact reference, counts two shapes nearer than
# its GJK tolerance (1e-6 by default, absolute) as touching, so nearer than that is never called free here.
_SLACK = 2e-6


@njit(cache=True, inline="always")
def _world_spheres(T: np.ndarray, W: np.ndarray, stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray,
                   g: int) -> None:
    """World centres of body g's spheres into W, computed once per configuration (``stamp[g] == now``)."""
    if stamp[g] != now:
        j = int(B[g, BODY_JOINT])
        for s in range(int(B[g, BODY_S0]), int(B[g, BODY_S1])):
            W[s, 0], W[s, 1], W[s, 2] = transform_point(T, j, SPH[s, 0], SPH[s, 1], SPH[s, 2])
        stamp[g] = now


@njit(cache=True)
def _body_obstacle(T: np.ndarray, G: np.ndarray, warm: np.ndarray, last: np.ndarray, W: np.ndarray,
                   stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray, HV: np.ndarray, ADJS: np.ndarray,
                   ADJ: np.ndarray, O: np.ndarray, PV: np.ndarray, PVI: np.ndarray, PN: np.ndarray,
                   PNI: np.ndarray, g: int, o: int, d: float, best: float, fine: float) -> float:
    """A lower bound on the distance of body g to obstacle o, its ball ``d`` from it: the sphere cover,
    GJK on the hull when that is below ``best`` and ``fine`` (module docstring)."""
    _world_spheres(T, W, stamp, now, B, SPH, g)
    m = _INF if B[g, BODY_S1] > B[g, BODY_S0] else d  # (a body without spheres: its ball alone)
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
    return m


@njit(cache=True)
def _body_body(T: np.ndarray, G: np.ndarray, warm: np.ndarray, last: np.ndarray, W: np.ndarray,
               stamp: np.ndarray, now: int, B: np.ndarray, SPH: np.ndarray, HV: np.ndarray, ADJS: np.ndarray,
               ADJ: np.ndarray, O: np.ndarray, PV: np.ndarray, PVI: np.ndarray, slot: int, g: int, h: int,
               d: float, bx: float, by: float, bz: float, best: float, fine: float) -> float:
    """A lower bound on the distance between bodies g and h, their balls ``d`` apart (h's centred at b):
    per sphere of g, its distance to h's ball or to h's nearest sphere; then GJK, when that is below
    ``best`` and ``fine``."""
    _world_spheres(T, W, stamp, now, B, SPH, g)
    _world_spheres(T, W, stamp, now, B, SPH, h)
    rh = B[h, BODY_BALL + 3]
    h0, h1 = int(B[h, BODY_S0]), int(B[h, BODY_S1])
    m = _INF if B[g, BODY_S1] > B[g, BODY_S0] and h1 > h0 else d  # (a body without spheres: the balls alone)
    for s in range(int(B[g, BODY_S0]), int(B[g, BODY_S1])):
        x, y, z = W[s, 0], W[s, 1], W[s, 2]
        to_ball = math.sqrt((x - bx) ** 2 + (y - by) ** 2 + (z - bz) ** 2) - SPH[s, 3] - rh
        if to_ball >= min(m, best):  # h (inside its ball) is at least that far from s: no need to look closer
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
    return m


@njit(cache=True)
def context(arm: tuple, obs: tuple) -> tuple:
    """Scratch for :func:`clearances_at`: (joint placements (nj + 1, 3, 4), GJK's simplex rows (12, 3),
    each pair's last support vertices (hill climbing's starts: the body's, then the other body's), world
    sphere centres (S, 3), the configuration number each body's centres are for, the current
    configuration's number (1,), each pair's last separating direction (GJK's first guess)); a pair's
    rows: bodies x obstacles, then the self pairs."""
    B, pairs = arm[1], arm[7]
    nb, no = len(B), len(obs[0])
    warm = np.empty((nb * no + len(pairs), 2), dtype=np.int64)
    for g in range(nb):
        warm[g * no:(g + 1) * no, 0] = int(B[g, BODY_H0])
    for k in range(len(pairs)):
        warm[nb * no + k, 0], warm[nb * no + k, 1] = int(B[pairs[k, 0], BODY_H0]), int(B[pairs[k, 1], BODY_H0])
    return (np.empty((len(arm[0]) + 1, 3, 4)), np.empty((12, 3)), warm, np.empty((len(arm[2]), 3)),
            np.full(nb, -1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((nb * no + len(pairs), 3)))


@njit(cache=True)
def clearances_at(ctx: tuple, arm: tuple, obs: tuple, need: np.ndarray, padding: float, fine: float,
                  out: np.ndarray, stop: bool = True) -> bool:
    """Components' clearance lower bounds at the placements ``ctx[0]`` (:func:`fk`) into ``out``: moving
    bodies (less ``padding``), then self pairs, each less a slack of 2e-6 (coal's tolerance). Component k
    is computed only as far as ``need[k]`` (skipped where <= 0): at least min(its bound, need[k]), more
    where the level that reached need[k] says so for free (balls farther apart: their distance), which a
    tree node's clearances keep for later motions. Returns True when every one computed is > 0; with
    ``stop``, False at the first that is not, the rest left as they were. ``ctx``: :func:`context`."""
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
        cx, cy, cz = transform_point(T, int(B[g, BODY_JOINT]), B[g, 1], B[g, 2], B[g, 3])
        rg = B[g, BODY_BALL + 3]
        best, low = need[i] + padding + _SLACK, _INF  # how far to compute; the smallest bound met (>= best: none near)
        for o in range(no):  # the balls first: most obstacles are far from most bodies
            ex, ey, ez = cx - O[o, OBS_BALL], cy - O[o, OBS_BALL + 1], cz - O[o, OBS_BALL + 2]
            ro = rg + O[o, OBS_BALL + 3]
            far = low + ro
            dd = ex * ex + ey * ey + ez * ez
            if far > 0.0 and dd >= far * far:  # its ball cannot lower ``low``
                continue
            reach = best + ro
            if reach > 0.0 and dd >= reach * reach:
                low = math.sqrt(dd) - ro
                continue
            d = point_distance(cx, cy, cz, O, o, PN, PNI) - rg
            if d < best:
                d = _body_obstacle(T, G, warm, last, W, stamp, now, B, SPH, HV, ADJS, ADJ, O, PV, PVI, PN, PNI,
                                   g, o, d, best, fine + padding)
                best = min(best, d)
            low = min(low, d)
        out[i] = low - padding - _SLACK
        if out[i] <= 0.0:
            free = False
            if stop:
                return False
    for k in range(len(pairs)):
        if need[nm + k] <= 0.0:
            continue
        g, h = pairs[k, 0], pairs[k, 1]
        ax, ay, az = transform_point(T, int(B[g, BODY_JOINT]), B[g, 1], B[g, 2], B[g, 3])
        bx, by, bz = transform_point(T, int(B[h, BODY_JOINT]), B[h, 1], B[h, 2], B[h, 3])
        d = math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) - B[g, BODY_BALL + 3] - B[h, BODY_BALL + 3]
        if d < need[nm + k] + _SLACK:
            d = _body_body(T, G, warm, last, W, stamp, now, B, SPH, HV, ADJS, ADJ, O, PV, PVI, nb * no + k, g, h,
                           d, bx, by, bz, need[nm + k] + _SLACK, fine)
        out[nm + k] = d - _SLACK
        if out[nm + k] <= 0.0:
            free = False
            if stop:
                return False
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
                best = min(best, _body_obstacle(T, G, warm, last, W, stamp, 0, B, SPH, HV, ADJS, ADJ, O, PV, PVI, PN,
                                                PNI, g, o, d, best, _INF))
    return best - _SLACK


@njit(cache=True)
def clearances(Q: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float, fine: float) -> np.ndarray:
    """(S, nq) configurations -> (S, components) clearance lower bounds, each up to ``cap`` (larger ones
    are ``cap``; :func:`clearances_at`)."""
    ncomp = len(arm[6]) + len(arm[7])
    out = np.empty((len(Q), ncomp))
    ctx = context(arm, obs)
    need = np.full(ncomp, cap)
    for s in range(len(Q)):
        fk(Q[s], arm[0], ctx[0])
        clearances_at(ctx, arm, obs, need, padding, fine, out[s], False)
        for k in range(ncomp):
            out[s, k] = min(out[s, k], cap)
    return out


@njit(cache=True)
def min_clearances(Q: np.ndarray, arm: tuple, obs: tuple, padding: float) -> np.ndarray:
    """(S, nq) configurations -> (S,) the smallest component clearance of each, GJK run to convergence on
    the hulls: :func:`clearances` uncapped, then its minimum, without computing the components that
    cannot be it. The sphere covers bound every component first (no GJK); then, lowest bound first,
    each component is computed only as far as the smallest found so far (in full once that is a contact),
    until the next bound is no lower (a component at least that far away cannot set the minimum)."""
    ncomp = len(arm[6]) + len(arm[7])
    out = np.full(len(Q), _INF)
    ctx = context(arm, obs)
    need, bounds, exact = np.empty(ncomp), np.empty(ncomp), np.empty(ncomp)
    for s in range(len(Q)):
        fk(Q[s], arm[0], ctx[0])
        need[:] = _INF
        clearances_at(ctx, arm, obs, need, padding, -_INF, bounds, False)  # spheres only (a GJK below -inf: never)
        best = _INF
        need[:] = 0.0
        for k in np.argsort(bounds):
            if bounds[k] >= best:
                break
            need[k] = best if best > 0.0 else _INF  # a contact's depth: computed in full, as clearances() does
            clearances_at(ctx, arm, obs, need, padding, _INF, exact, False)
            need[k] = 0.0
            best = min(best, exact[k])
        out[s] = best
    return out

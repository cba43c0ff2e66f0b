"""Compiled motion proofs of the fast model: straight joint-space segments and constant-acceleration arcs.

A motion is collision-free when, for each component, the clearances at its two ends add up to more than
how far any point of that body (relative to its partner, for a self pair) can move along it
(``motion_radii @ |b - a|`` for a segment); otherwise a point inside is evaluated and the two parts are
judged, breadth first (a collision is met early), each only for the components still open and each point
only as far as its parts need. The point is the middle of the stretch the ends' clearances leave
uncovered (the midpoint when they are equal): it needs less than the midpoint would.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .clearance import clearances, clearances_at, context
from .kinematics import fk


@njit(cache=True)
def proof_work(arm: tuple, obs: tuple, max_evals: int) -> tuple:
    """Scratch for :func:`prove_segment` (made once per kernel call, reused for every segment):
    (:func:`context`, clearance rows, pieces, open components per piece, need per component, a
    configuration, motion bounds per component, and per component the motion bounds of a piece and of
    its parts (a curved arc's))."""
    ncomp, nq = arm[8].shape
    n = max_evals + 4
    return (context(arm, obs), np.empty((n, ncomp)), np.empty((n, 4)), np.zeros((n, ncomp), dtype=np.bool_),
            np.zeros(ncomp), np.empty(nq), np.empty(ncomp), np.empty(ncomp), np.empty(ncomp))


@njit(cache=True, inline="always")
def _arc_bounds(v: np.ndarray, acc: np.ndarray, mrad: np.ndarray, ca: np.ndarray, cb: np.ndarray, bound: np.ndarray,
                opened: np.ndarray) -> bool:
    """Per component k, how far the arc moves its body at most into ``bound[k]``, and whether its ends'
    clearances leave it open into ``opened[0, k]``; True when any is open."""
    ncomp, nq = mrad.shape
    any_open = False
    for k in range(ncomp):
        total = 0.0
        for j in range(nq):
            total += max(abs(v[j]), abs(v[j] + acc[j])) * mrad[k, j]
        bound[k] = total
        opened[0, k] = ca[k] + cb[k] <= total
        any_open = any_open or opened[0, k]
    return any_open


@njit(cache=True, inline="always")
def _piece_rates(v: np.ndarray, acc: np.ndarray, mrad: np.ndarray, t0: float, t1: float, rate: np.ndarray) -> None:
    """Per component into ``rate``, how far a unit of t moves its body at most on the piece [t0, t1] of
    the arc: joint j's speed |v_j + acc_j t| is linear in t, so its largest on the piece is at an end."""
    ncomp, nq = mrad.shape
    rate[:] = 0.0
    for j in range(nq):
        speed = max(abs(v[j] + acc[j] * t0), abs(v[j] + acc[j] * t1))
        if speed > 0.0:
            for k in range(ncomp):
                rate[k] += speed * mrad[k, j]


@njit(cache=True, inline="always")
def _split(opened: np.ndarray, i: int, C: np.ndarray, r0: int, r1: int, t0: float, t1: float, bound: np.ndarray,
           cap: float, need: np.ndarray) -> tuple:
    """Where to cut piece i (from t0 to t1, its ends' clearances in rows r0, r1 of C) and what the point
    there needs, into ``need``: per open component, enough to close both parts (any free value when the
    ends suffice), 0 for the closed ones. The cut is the middle of the widest open component's stretch
    that its ends' clearances leave uncovered (the piece's midpoint when they are equal), kept within the
    piece's middle half. Returns (t of the cut, the widest open component's motion bound over the piece)."""
    length = t1 - t0
    widest, gap, tm = 0.0, 0.0, t0 + 0.5 * length
    for k in range(len(need)):
        if opened[i, k]:
            widest = max(widest, length * bound[k])
            uncovered = length * bound[k] - C[r0, k] - C[r1, k]
            if uncovered > gap and bound[k] > 0.0:
                gap = uncovered
                tm = t0 + (C[r0, k] + 0.5 * uncovered) / bound[k]
    tm = min(max(tm, t0 + 0.25 * length), t1 - 0.25 * length)
    for k in range(len(need)):
        if opened[i, k]:
            short = max((tm - t0) * bound[k] - C[r0, k], (t1 - tm) * bound[k] - C[r1, k])
            need[k] = min(cap, max(short * (1.0 + 1e-9) + 1e-12, 1e-12))
        else:
            need[k] = 0.0
    return tm, widest


@njit(cache=True, inline="always")
def _queue_parts(pieces: np.ndarray, opened: np.ndarray, C: np.ndarray, i: int, r: int, tm: float,
                 bound: np.ndarray, tail: int, v: np.ndarray, acc: np.ndarray, mrad: np.ndarray, curved: bool,
                 rate: np.ndarray) -> int:
    """Put the parts of piece i (cut at t = ``tm``, its clearances in row r of C) that still have open
    components at the queue's tail (``bound``: the motion bounds per unit of t, or on a ``curved`` arc
    each part's own, into ``rate``); returns the new tail."""
    capacity = len(pieces)
    t0, t1 = pieces[i, 0], pieces[i, 1]
    r0, r1 = int(pieces[i, 2]), int(pieces[i, 3])
    for side in range(2):
        lo_row, hi_row = (r0, r) if side == 0 else (r, r1)
        length = tm - t0 if side == 0 else t1 - tm
        still = False
        slot = tail % capacity
        rates = bound
        if curved:
            _piece_rates(v, acc, mrad, t0 if side == 0 else tm, tm if side == 0 else t1, rate)
            rates = rate
        for k in range(len(bound)):
            o = opened[i, k] and C[lo_row, k] + C[hi_row, k] <= length * rates[k]
            opened[slot, k] = o
            still = still or o
        if still:
            pieces[slot, 0] = t0 if side == 0 else tm
            pieces[slot, 1] = tm if side == 0 else t1
            pieces[slot, 2], pieces[slot, 3] = float(lo_row), float(hi_row)
            tail += 1
    return tail


# what a proof found (:func:`arc_status`)
PROVEN, MAY_COLLIDE, UNDECIDED = 0, 1, 2


@njit(cache=True)
def prove_arc(q0: np.ndarray, v: np.ndarray, acc: np.ndarray, ca: np.ndarray, cb: np.ndarray, arm: tuple,
              obs: tuple, cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
              work: tuple) -> tuple:
    """(proven, points evaluated): :func:`arc_status` is PROVEN."""
    status, evals = arc_status(q0, v, acc, ca, cb, arm, obs, cap, padding, fine, min_bound, max_evals, work)
    return status == PROVEN, evals


@njit(cache=True)
def arc_status(q0: np.ndarray, v: np.ndarray, acc: np.ndarray, ca: np.ndarray, cb: np.ndarray, arm: tuple,
               obs: tuple, cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
               work: tuple) -> tuple:
    """Prove the arc q(t) = q0 + v t + acc t^2 / 2, t in [0, 1], collision-free from its ends'
    clearances ``ca``, ``cb`` (module docstring; a straight segment a -> b is q0 = a, v = b - a, acc = 0).
    Joint j moves at most ``max(|v_j + acc_j t0|, |v_j + acc_j t1|)`` per unit of t on a piece [t0, t1]
    (its speed is linear in t), so that piece moves component k's body at most (t1 - t0) x that @
    motion_radii[k]. Returns (PROVEN, MAY_COLLIDE where a point may collide, or UNDECIDED where a piece
    below ``min_bound`` (motion bound) stays open or ``max_evals`` points were not enough; points
    evaluated). ``work``: :func:`proof_work`."""
    ctx, C, pieces, opened, need, mid, bound, rate, part_rate = work
    nq = len(q0)
    if not _arc_bounds(v, acc, arm[8], ca, cb, bound, opened):
        return PROVEN, 0
    curved = False
    for j in range(nq):
        curved = curved or acc[j] != 0.0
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
        rates = bound
        if curved and head > 1:  # (the first piece is the whole arc: ``bound`` itself)
            _piece_rates(v, acc, arm[8], t0, t1, rate)
            rates = rate
        tm, widest = _split(opened, i, C, int(pieces[i, 2]), int(pieces[i, 3]), t0, t1, rates, cap, need)
        if widest < min_bound or evals >= max_evals or rows >= len(C) or tail - head + 2 > capacity:
            return UNDECIDED, evals
        for j in range(nq):
            mid[j] = q0[j] + tm * (v[j] + 0.5 * tm * acc[j])
        fk(mid, arm[0], ctx[0])
        r = rows
        rows += 1
        evals += 1
        if not clearances_at(ctx, arm, obs, need, padding, fine, C[r]):
            return MAY_COLLIDE, evals
        tail = _queue_parts(pieces, opened, C, i, r, tm, rates, tail, v, acc, arm[8], curved, part_rate)
    return PROVEN, evals


@njit(cache=True)
def prove_segment(a: np.ndarray, b: np.ndarray, ca: np.ndarray, cb: np.ndarray, arm: tuple, obs: tuple,
                  cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
                  work: tuple) -> tuple:
    """:func:`prove_arc` of the straight segment a -> b."""
    return prove_arc(a, b - a, np.zeros(len(a)), ca, cb, arm, obs, cap, padding, fine, min_bound, max_evals, work)


@njit(cache=True)
def _prove_each(Q0: np.ndarray, V: np.ndarray, ACC: np.ndarray, ends: np.ndarray, arm: tuple, obs: tuple, cap: float,
                padding: float, fine: float, min_bound: float, max_evals: int) -> tuple:
    """Prove each arc Q0[i] + V[i] t + ACC[i] t^2 / 2, t in [0, 1], ending at ``ends[i]`` (:func:`prove_arc`;
    an arc whose end collides is not proven): ((K,) bool, points evaluated)."""
    work = proof_work(arm, obs, max_evals)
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
def prove_arcs(Q0: np.ndarray, V: np.ndarray, ACC: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float,
               fine: float, min_bound: float, max_evals: int) -> tuple:
    """Prove each arc Q0[i] + V[i] t + ACC[i] t^2 / 2, t in [0, 1] (:func:`prove_arc`): ((K,) bool, points)."""
    return _prove_each(Q0, V, ACC, Q0 + V + 0.5 * ACC, arm, obs, cap, padding, fine, min_bound, max_evals)


@njit(cache=True)
def prove_segments(A: np.ndarray, B: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float,
                   fine: float, min_bound: float, max_evals: int) -> tuple:
    """Prove each segment A[i] -> B[i] (:func:`prove_segment`: the arc A + (B - A) t, its end B itself):
    ((K,) bool, points evaluated)."""
    return _prove_each(A, B - A, np.zeros_like(A), B, arm, obs, cap, padding, fine, min_bound, max_evals)

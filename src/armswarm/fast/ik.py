"""Compiled local IK: Levenberg-Marquardt on the fast model's tip kinematics, for many seeds at once.

:func:`solve_batch` is :func:`armswarm.refine.solve_batch` in one numba call: every seed takes one
damped least squares step per pass (the residual of :meth:`Goal.residual_at <armswarm.goal.Goal.residual_at>`:
the position error, then ``rotation_weight`` x log(R* R^T) for a pose goal; a step that does not lower
the cost is refused and the damping raised ten times, an accepted one lowers it to 0.3 x; joints a
step would push past a limit leave that step). With ``check`` on, the seeds that reach the target in a
pass are checked on the fast model, and the first pass with one proven collision-free ends the solve
(the caller picks among them); seeds that arrive but are not proven free are reported apart, for the
exact model to decide.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .clearance import clearances_at, context
from .kinematics import fk
from .tip import dls_step, rotation_error, tip_jacobian, tip_pose

# status of each seed after solve_batch
RUNNING, ARRIVED_FREE, ARRIVED, STUCK = 0, 1, 2, 3


@njit(cache=True)
def _measure(q: np.ndarray, J: np.ndarray, tip: np.ndarray, T: np.ndarray, goal_p: np.ndarray, goal_R: np.ndarray,
             weight: float, rows: int, jac: np.ndarray, res: np.ndarray) -> float:
    """The goal residual (rows) and its Jacobian at q into res, jac; returns the cost (residual's norm)."""
    R, p = np.empty((3, 3)), np.empty(3)
    full = np.empty((6, len(q)))
    fk(q, J, T)
    tip_pose(T, tip, R, p)
    tip_jacobian(T, J, tip, p, full)
    for r in range(3):
        res[r] = goal_p[r] - p[r]
        jac[r] = full[r]
    if rows == 6:
        wx, wy, wz = rotation_error(goal_R, R)
        res[3], res[4], res[5] = weight * wx, weight * wy, weight * wz
        for r in range(3, 6):
            jac[r] = weight * full[r]
    total = 0.0
    for r in range(rows):
        total += res[r] * res[r]
    return math.sqrt(total)


@njit(cache=True, inline="always")
def _arrivals(Q: np.ndarray, cost: np.ndarray, status: np.ndarray, target: float, check: bool, arm: tuple,
              obs: tuple, ctx: tuple, need: np.ndarray, padding: float, fine: float, out: np.ndarray) -> bool:
    """Mark the running seeds at the target ARRIVED, or with ``check`` ARRIVED_FREE where the fast model
    proves them free; True when one is."""
    arrived_free = False
    for k in range(len(Q)):
        if status[k] == RUNNING and cost[k] <= target:
            status[k] = ARRIVED
            if check:
                fk(Q[k], arm[0], ctx[0])
                if clearances_at(ctx, arm, obs, need, padding, fine, out):
                    status[k] = ARRIVED_FREE
                    arrived_free = True
    return arrived_free


@njit(cache=True, inline="always")
def _limited_step(q: np.ndarray, jac: np.ndarray, res: np.ndarray, damping: float, lower: np.ndarray,
                  upper: np.ndarray, step: np.ndarray, q_try: np.ndarray, masked: np.ndarray,
                  q_new: np.ndarray) -> None:
    """The damped least squares step from q into q_new, within the limits: joints a step would push past
    a limit leave it (the step is solved again without them)."""
    rows, n = jac.shape
    dls_step(jac, rows, res, damping, step)
    blocked = False
    for j in range(n):
        q_try[j] = q[j] + step[j]
        q_new[j] = min(max(q_try[j], lower[j]), upper[j])
        blocked = blocked or q_new[j] != q_try[j]
    if blocked:
        for r in range(rows):
            for j in range(n):
                masked[r, j] = 0.0 if q_new[j] != q_try[j] else jac[r, j]
        dls_step(masked, rows, res, damping, step)
        for j in range(n):
            q_new[j] = min(max(q[j] + step[j], lower[j]), upper[j])


@njit(cache=True)
def solve_batch(Q0: np.ndarray, lower: np.ndarray, upper: np.ndarray, goal_p: np.ndarray, goal_R: np.ndarray,
                weight: float, pose: bool, target: float, max_steps: int, damping0: float, min_damping: float,
                max_damping: float, check: bool, arm: tuple, obs: tuple, padding: float, fine: float) -> tuple:
    """Levenberg-Marquardt from each seed (rows of Q0) in lockstep passes (module docstring).
    Returns (Q (K, nq) each seed's best, cost (K,), status (K,): RUNNING, ARRIVED_FREE, ARRIVED or STUCK,
    steps taken)."""
    K, n = Q0.shape
    J, tip = arm[0], arm[9]
    rows = 6 if pose else 3
    ctx = context(arm, obs)
    T = ctx[0]
    ncomp = len(arm[6]) + len(arm[7])
    need = np.full(ncomp, 1e-9)
    out = np.empty(ncomp)
    Q = np.empty((K, n))
    for k in range(K):
        for j in range(n):
            Q[k, j] = min(max(Q0[k, j], lower[j]), upper[j])
    jac, res = np.empty((K, rows, n)), np.empty((K, rows))
    jac_new, res_new = np.empty((rows, n)), np.empty(rows)
    cost = np.empty(K)
    damping = np.full(K, damping0)
    status = np.zeros(K, dtype=np.int64)
    for k in range(K):
        cost[k] = _measure(Q[k], J, tip, T, goal_p, goal_R, weight, rows, jac[k], res[k])
    step, q_try, q_new = np.empty(n), np.empty(n), np.empty(n)
    masked = np.empty((rows, n))
    steps = 0
    for pass_ in range(max_steps + 1):
        # seeds at the target: checked on the fast model
        if _arrivals(Q, cost, status, target, check, arm, obs, ctx, need, padding, fine, out) or pass_ == max_steps:
            break
        live = False
        for k in range(K):
            if status[k] != RUNNING:
                continue
            if damping[k] > max_damping:
                status[k] = STUCK
                continue
            live = True
            _limited_step(Q[k], jac[k], res[k], damping[k], lower, upper, step, q_try, masked, q_new)
            c_new = _measure(q_new, J, tip, T, goal_p, goal_R, weight, rows, jac_new, res_new)
            if c_new < cost[k]:
                Q[k] = q_new
                jac[k] = jac_new
                res[k] = res_new
                cost[k] = c_new
                damping[k] = max(damping[k] * 0.3, min_damping)
            else:
                damping[k] *= 10.0
        steps += 1
        if not live:
            break
    return Q, cost, status, steps

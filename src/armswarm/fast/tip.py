"""Compiled tip kinematics of the fast model: the tip's pose and Jacobian, damped least squares steps.

The tip row (``arm[9]``, layout ``TIP_*``) holds the tip frame's joint and its fixed placement in that
joint's frame. :func:`tip_pose` reads joint placements computed by :func:`~armswarm.fast.kinematics.fk`;
:func:`tip_jacobian` builds the world-aligned Jacobian (linear rows first) column by column: a revolute
joint j moves the tip by ``w_j x (p - o_j)`` and turns it about ``w_j`` (its world axis), a prismatic one
moves it along ``w_j``; joints off the tip's chain have zero columns. :func:`dls_step` solves the damped
least squares step ``J^T (J J^T + d^2 I)^-1 e`` by Cholesky (no LAPACK needed).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import fk
from .layout import ARM_AXIS, ARM_KIND, ARM_PARENT, ARM_Q

# The tip row: its joint (-1: the world), its placement in that joint's frame (3 x 4, row-major).
TIP_JOINT, TIP_PLACEMENT, TIP_WIDTH = 0, 1, 13


@njit(cache=True)
def tip_pose(T: np.ndarray, tip: np.ndarray, R: np.ndarray, p: np.ndarray) -> None:
    """The tip's world rotation into R (3, 3) and position into p (3,), from the joint placements T."""
    j = int(tip[TIP_JOINT])
    for r in range(3):
        for c in range(3):
            local = tip[TIP_PLACEMENT + 4 * r + c]
            R[r, c] = local if j < 0 else 0.0
        p[r] = tip[TIP_PLACEMENT + 4 * r + 3] if j < 0 else 0.0
    if j < 0:
        return
    for r in range(3):
        for c in range(3):
            acc = 0.0
            for m in range(3):
                acc += T[j, r, m] * tip[TIP_PLACEMENT + 4 * m + c]
            R[r, c] = acc
        acc = T[j, r, 3]
        for m in range(3):
            acc += T[j, r, m] * tip[TIP_PLACEMENT + 4 * m + 3]
        p[r] = acc


@njit(cache=True)
def tip_jacobian(T: np.ndarray, J: np.ndarray, tip: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """The tip's (6, nq) world-aligned Jacobian (linear rows first) into ``out``, at tip position ``p``."""
    out[:] = 0.0
    j = int(tip[TIP_JOINT])
    while j >= 0:
        ax, ay, az = J[j, ARM_AXIS], J[j, ARM_AXIS + 1], J[j, ARM_AXIS + 2]
        wx = T[j, 0, 0] * ax + T[j, 0, 1] * ay + T[j, 0, 2] * az
        wy = T[j, 1, 0] * ax + T[j, 1, 1] * ay + T[j, 1, 2] * az
        wz = T[j, 2, 0] * ax + T[j, 2, 1] * ay + T[j, 2, 2] * az
        col = int(J[j, ARM_Q])
        if J[j, ARM_KIND] == 0.0:
            rx, ry, rz = p[0] - T[j, 0, 3], p[1] - T[j, 1, 3], p[2] - T[j, 2, 3]
            out[0, col], out[1, col], out[2, col] = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
            out[3, col], out[4, col], out[5, col] = wx, wy, wz
        else:
            out[0, col], out[1, col], out[2, col] = wx, wy, wz
        j = int(J[j, ARM_PARENT])


@njit(cache=True)
def rotation_error(R0: np.ndarray, R: np.ndarray) -> tuple:
    """log(R0 R^T), the rotation vector (world frame) that takes R to R0, exact near pi as well."""
    e = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            e[r, c] = R0[r, 0] * R[c, 0] + R0[r, 1] * R[c, 1] + R0[r, 2] * R[c, 2]
    vx, vy, vz = 0.5 * (e[2, 1] - e[1, 2]), 0.5 * (e[0, 2] - e[2, 0]), 0.5 * (e[1, 0] - e[0, 1])
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = min(max(0.5 * (e[0, 0] + e[1, 1] + e[2, 2] - 1.0), -1.0), 1.0)
    angle = math.atan2(s, c)
    if c > -0.99:
        k = angle / s if s > 1e-12 else 1.0 + angle * angle / 6.0
        return vx * k, vy * k, vz * k
    # near pi the skew part vanishes: the axis a from the symmetric part, (E + E^T) / 2 - cos I =
    # (1 - cos) a a^T, whose column of largest diagonal is the best conditioned
    best, col = -1.0, 0
    for k in range(3):
        if e[k, k] - c > best:
            best, col = e[k, k] - c, k
    ax = 0.5 * (e[0, col] + e[col, 0]) - (c if col == 0 else 0.0)
    ay = 0.5 * (e[1, col] + e[col, 1]) - (c if col == 1 else 0.0)
    az = 0.5 * (e[2, col] + e[col, 2]) - (c if col == 2 else 0.0)
    n = math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax / n, ay / n, az / n
    if ax * vx + ay * vy + az * vz < 0.0:  # the skew part's sign picks the axis' direction
        ax, ay, az = -ax, -ay, -az
    return ax * angle, ay * angle, az * angle


@njit(cache=True)
def dls_step(Jac: np.ndarray, rows: int, e: np.ndarray, damping: float, out: np.ndarray) -> None:
    """``out`` = J^T (J J^T + damping^2 I)^-1 e over the first ``rows`` rows of ``Jac`` (Cholesky)."""
    n = Jac.shape[1]
    A = np.empty((rows, rows))
    for a in range(rows):
        for b in range(a + 1):
            acc = 0.0
            for k in range(n):
                acc += Jac[a, k] * Jac[b, k]
            A[a, b] = acc
            A[b, a] = acc
        A[a, a] += damping * damping
    L = np.zeros((rows, rows))
    for a in range(rows):
        for b in range(a + 1):
            acc = A[a, b]
            for k in range(b):
                acc -= L[a, k] * L[b, k]
            if a == b:
                L[a, a] = math.sqrt(max(acc, 1e-300))
            else:
                L[a, b] = acc / L[b, b]
    y = np.empty(rows)
    for a in range(rows):  # L y = e
        acc = e[a]
        for k in range(a):
            acc -= L[a, k] * y[k]
        y[a] = acc / L[a, a]
    for a in range(rows - 1, -1, -1):  # L^T x = y
        acc = y[a]
        for k in range(a + 1, rows):
            acc -= L[k, a] * y[k]
        y[a] = acc / L[a, a]
    for k in range(n):
        acc = 0.0
        for a in range(rows):
            acc += Jac[a, k] * y[a]
        out[k] = acc


@njit(cache=True)
def tip_poses(Q: np.ndarray, J: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """(S, 4, 4) tip poses of configurations (S, nq)."""
    out = np.zeros((len(Q), 4, 4))
    T = np.empty((len(J) + 1, 3, 4))
    R, p = np.empty((3, 3)), np.empty(3)
    for s in range(len(Q)):
        fk(Q[s], J, T)
        tip_pose(T, tip, R, p)
        out[s, :3, :3] = R
        out[s, :3, 3] = p
        out[s, 3, 3] = 1.0
    return out

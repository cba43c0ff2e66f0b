"""Compiled forward kinematics of the fast model: joint placements from a configuration (Pinocchio's
recursion: parent placement x joint placement x joint motion), and a placement applied to a point."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import ARM_AXIS, ARM_KIND, ARM_PARENT, ARM_PLACEMENT, ARM_Q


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
def transform_point(T: np.ndarray, j: int, x: float, y: float, z: float) -> tuple:
    """T[j] (the identity for j < 0) applied to the point (x, y, z)."""
    if j < 0:
        return x, y, z
    return (T[j, 0, 0] * x + T[j, 0, 1] * y + T[j, 0, 2] * z + T[j, 0, 3],
            T[j, 1, 0] * x + T[j, 1, 1] * y + T[j, 1, 2] * z + T[j, 1, 3],
            T[j, 2, 0] * x + T[j, 2, 1] * y + T[j, 2, 2] * z + T[j, 2, 3])


@njit(cache=True)
def joint_placements(Q: np.ndarray, arm: tuple) -> np.ndarray:
    """(S, nj, 3, 4) joint placements of each configuration (for tests against Pinocchio)."""
    out = np.empty((len(Q), len(arm[0]), 3, 4))
    T = np.empty((len(arm[0]) + 1, 3, 4))
    for s in range(len(Q)):
        fk(Q[s], arm[0], T)
        out[s] = T[:-1]
    return out

"""Local refinement of goal configurations: damped least squares on the tip Jacobian, in free space.

:func:`polish` takes a collision-free configuration near the goal and drives the goal residual
(position, or weighted pose) towards zero. A step is kept only when it lowers the goal cost and the
new configuration is still collision-free in the world; otherwise the damping grows
(Levenberg-Marquardt style). So the result is never worse than the start and never colliding when
the start was free. A joint stopped by its limit leaves the step (clipping alone would turn the
quadratic convergence into a slow linear one along the limit).
"""

from __future__ import annotations

import math
from typing import Any

import eigenpy
import numpy as np

from .collision import CollisionWorld
from .goal import Goal

# The polish aims this far below the reach (1e-9 of the arm's reach).
POLISH_TOL_PER_REACH = 1e-9
# Two configurations closer than this (rad, joint-space norm) count as one answer.
DISTINCT_RAD = 1e-3


def goal_errors(robot: Any, goal: Goal, q: np.ndarray) -> tuple[float, float]:
    """(position error, rotation error) of one configuration, by forward kinematics (checked input)."""
    return goal.errors(robot.fk_pose(q))


def polish(world: CollisionWorld, goal: Goal, q: np.ndarray, *, target: float | None = None,
           max_steps: int = 60) -> tuple[np.ndarray, float]:
    """Damped least squares from ``q`` towards ``goal``, inside the limits and free space of ``world``.

    Stops below ``target`` (goal-cost units: the residual's norm), by default 1e-9 of the reach.
    Returns (q, cost).
    """
    robot = world.robot
    target = POLISH_TOL_PER_REACH * robot.reach if target is None else target
    q = robot.clip(q)  # validated once; the loop below uses the unchecked single-configuration calls
    lower, upper = robot.lower, robot.upper
    rotation, position, tip_jacobian = robot.pose_jacobian(q)
    residual = goal.residual_at(rotation, position)
    cost = math.sqrt(float(residual @ residual))
    damping = 1e-3 * robot.reach
    min_damping, max_damping = 1e-9 * robot.reach, 1e3 * robot.reach
    for _ in range(max_steps):
        if cost <= target:
            break
        J = goal.jacobian_rows(tip_jacobian)
        q_try = q + dls_step(J, residual, damping)
        q_new = np.minimum(np.maximum(q_try, lower), upper)
        blocked = q_new != q_try
        if blocked.any():
            J = J.copy()
            J[:, blocked] = 0.0
            q_new = np.minimum(np.maximum(q + dls_step(J, residual, damping), lower), upper)
        rotation, position, jacobian_new = robot.pose_jacobian(q_new)
        new_residual = goal.residual_at(rotation, position)
        new_cost = math.sqrt(float(new_residual @ new_residual))
        if new_cost < cost and not world.collides(q_new):
            q, residual, cost, tip_jacobian = q_new, new_residual, new_cost, jacobian_new
            damping = max(damping * 0.3, min_damping)
        else:
            damping *= 10.0
            if damping > max_damping:
                break
    return q, cost


def dls_step(J: np.ndarray, residual: np.ndarray, damping: float) -> np.ndarray:
    """The damped least-squares step J^T (J J^T + damping^2 I)^-1 residual."""
    A = J @ J.T
    A.flat[::len(A) + 1] += damping * damping
    return J.T @ eigenpy.LDLT(A).solve(residual)  # LDLT of the small SPD matrix: 4x quicker than numpy's solve


def distinct_members(q_best: np.ndarray, population: np.ndarray, cost: np.ndarray,
                     threshold: float) -> list[np.ndarray]:
    """Other answers in a population: members whose cost is within ``threshold``, more than
    :data:`DISTINCT_RAD` from ``q_best`` and from each other, cheapest first."""
    distinct: list[np.ndarray] = [q_best]
    for q, c in sorted(zip(population, cost), key=lambda qc: qc[1]):
        if c <= threshold and all(np.linalg.norm(q - d) > DISTINCT_RAD for d in distinct):
            distinct.append(q)
    return distinct[1:]


def polish_runners_up(world: CollisionWorld, goal: Goal, q_best: np.ndarray, population: np.ndarray,
                      population_cost: np.ndarray, collision_weight: float, count: int = 4) -> np.ndarray | None:
    """Polish the ``count`` best distinct free members after ``q_best``; the first that meets the goal."""
    order = np.argsort(population_cost)
    tried: list[np.ndarray] = [np.asarray(q_best)]
    for i in order:
        if len(tried) > count or population_cost[i] >= collision_weight:
            break
        q = population[i]
        if any(np.linalg.norm(q - t) <= DISTINCT_RAD for t in tried):
            continue
        tried.append(q)
        q_pol, _ = polish(world, goal, q)
        if goal.met(*goal_errors(world.robot, goal, q_pol)):
            return q_pol
    return None

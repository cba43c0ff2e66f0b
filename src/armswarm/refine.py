"""Local refinement of configurations towards a goal: damped least squares on the tip Jacobian.

* :func:`solve_local`: Levenberg-Marquardt from any seed towards the goal, inside the joint limits,
  ignoring collision (a local IK solve);
* :func:`polish`: the same from a collision-free configuration, keeping only steps that stay
  collision-free in the world, so the result is never worse than the start and never colliding
  when the start was free;
* :func:`solve_batch`: :func:`solve_local` for many seeds at once (compiled on a robot's fast model).

A step is kept only when it lowers the goal cost (Levenberg-Marquardt style damping otherwise). A
joint stopped by its limit leaves the step (clipping alone would turn the quadratic convergence into
a slow linear one along the limit).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import eigenpy
import numpy as np
import pinocchio as pin

from .collision import CollisionWorld
from .goal import Goal
from .kinematics import is_prismatic

# The polish aims this far below the reach (1e-9 of the arm's reach).
POLISH_TOL_PER_REACH = 1e-9
# Two configurations closer than this (rad, joint-space norm) count as one answer.
DISTINCT_RAD = 1e-3
# Levenberg-Marquardt's first damping, per unit of reach (measured: from random seeds on a Panda,
# 1e-2 converges in 6 steps (median) and most often).
INITIAL_DAMPING_PER_REACH = 1e-2
# The batched solver's smallest damping: it only needs to reach the tolerances (the polish finishes),
# and a damping this size keeps J J^T + damping^2 I well conditioned at a joint limit or a singularity.
BATCH_MIN_DAMPING_PER_REACH = 1e-6

try:  # numpy's batched solve without its Python wrapper (half the cost for small batches)
    from numpy.linalg._umath_linalg import solve1 as _solve
except ImportError:  # pragma: no cover - another numpy layout
    def _solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.linalg.solve(A, b[..., None])[..., 0]


def goal_errors(robot: Any, goal: Goal, q: np.ndarray) -> tuple[float, float]:
    """(position error, rotation error) of one configuration, by forward kinematics (checked input)."""
    return goal.errors(robot.fk_pose(q))


def _levenberg_marquardt(robot: Any, goal: Goal, q: np.ndarray, target: float, max_steps: int,
                         collides: Callable[[np.ndarray], bool] | None, damping: float
                         ) -> tuple[np.ndarray, float, int]:
    """The damped-least-squares loop of :func:`solve_local` and :func:`polish`: (q, cost, steps)."""
    q = robot.clip(q)  # validated once; the loop below uses the unchecked single-configuration calls
    lower, upper = robot.lower, robot.upper
    rotation, position, tip_jacobian = robot.pose_jacobian(q)
    residual = goal.residual_at(rotation, position)
    cost = math.sqrt(float(residual @ residual))
    min_damping, max_damping = 1e-9 * robot.reach, 1e3 * robot.reach
    steps = 0
    while steps < max_steps and cost > target:
        steps += 1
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
        if new_cost < cost and (collides is None or not collides(q_new)):
            q, residual, cost, tip_jacobian = q_new, new_residual, new_cost, jacobian_new
            damping = max(damping * 0.3, min_damping)
        else:
            damping *= 10.0
            if damping > max_damping:
                break
    return q, cost, steps


def solve_local(robot: Any, goal: Goal, q: np.ndarray, *, target: float | None = None,
                max_steps: int = 40) -> tuple[np.ndarray, float, int]:
    """Levenberg-Marquardt from ``q`` towards ``goal`` inside the joint limits, ignoring collision.

    Stops below ``target`` (goal-cost units: the residual's norm; default 1e-9 of the reach), after
    ``max_steps``, or when no step lowers the cost. Returns (q, cost, steps taken).
    """
    target = POLISH_TOL_PER_REACH * robot.reach if target is None else target
    if getattr(robot, "fast_arm", None) is not None:
        Q, cost, _, steps = _compiled_lm(robot, goal, robot.clip(q)[None], target, max_steps,
                                         POLISH_TOL_PER_REACH * robot.reach, None)
        return Q[0], float(cost[0]), int(steps)
    return _levenberg_marquardt(robot, goal, q, target, max_steps, None, INITIAL_DAMPING_PER_REACH * robot.reach)


def log3_batch(R: np.ndarray) -> np.ndarray:
    """(S, 3) rotation vectors (the SO(3) log) of rotations (S, 3, 3), as ``pin.log3`` row by row."""
    cos = np.clip(0.5 * (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1.0), -1.0, 1.0)
    v = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    sin = np.linalg.norm(v, axis=1)
    angle = np.arctan2(sin, cos)
    # theta / sin(theta) -> 1 near 0 (series), so small rotations keep full precision
    scale = np.where(sin > 1e-12, angle / np.maximum(sin, 1e-300), 1.0 + angle * angle / 6.0)
    out = v * scale[:, None]
    near_pi = cos < -0.99  # the skew part vanishes: the axis comes from the symmetric part
    if near_pi.any():
        for s in np.flatnonzero(near_pi):
            out[s] = pin.log3(R[s])
    return out


def solve_batch(robot: Any, goal: Goal, Q: np.ndarray, *, target: float | None = None, max_steps: int = 20,
                accept: Callable[[np.ndarray], int | None] | None = None, world: CollisionWorld | None = None
                ) -> tuple[np.ndarray, np.ndarray, int | None]:
    """:func:`solve_local` for many seeds at once (rows of ``Q``): one Levenberg-Marquardt step for
    every seed per pass, the linear algebra batched over the seeds.

    ``accept(X)`` (optional) is shown the configurations that reached ``target`` in a pass (rows of
    ``X``, in seed order) and returns the index of one to stop at, or None to go on. Returns (Q,
    costs, the accepted row of ``Q`` or None); each row of ``Q`` is its seed's best configuration.
    A robot with a fast model runs the same steps compiled (:func:`_solve_batch_compiled`), where
    ``world`` (the one ``accept`` checks in) lets the fast model screen the arrivals.
    """
    target = POLISH_TOL_PER_REACH * robot.reach if target is None else target
    if getattr(robot, "fast_arm", None) is not None:
        return _solve_batch_compiled(robot, goal, Q, target, max_steps, accept, world)
    lower, upper = robot.lower, robot.upper
    Q = np.minimum(np.maximum(np.array(Q, dtype=float), lower), upper)
    K, n = Q.shape
    rows = 6 if goal.is_pose else 3
    J, residual = np.empty((K, rows, n)), np.empty((K, rows))
    J_new, r_new = np.empty_like(J), np.empty_like(residual)
    rotations = np.empty((K, 3, 3)) if goal.is_pose else None
    cost = _measure_batch(robot, goal, Q, np.arange(K), J, residual, rotations)
    damping = np.full(K, INITIAL_DAMPING_PER_REACH * robot.reach)
    min_damping, max_damping = BATCH_MIN_DAMPING_PER_REACH * robot.reach, 1e3 * robot.reach
    eye = np.eye(rows)
    done = cost <= target
    if accept is not None and done.any():
        pick = _accepted(accept, Q, done)
        if pick is not None:
            return Q, cost, pick
    for _ in range(max_steps):
        live = ~done & (damping <= max_damping)
        which = np.flatnonzero(live)
        if not len(which):
            break
        Q_new = _limited_steps(Q, J, residual, damping, live, lower, upper, eye)
        c_new = _measure_batch(robot, goal, Q_new, which, J_new, r_new, rotations)
        better = live & (c_new < cost)
        np.copyto(Q, Q_new, where=better[:, None])
        np.copyto(J, J_new, where=better[:, None, None])
        np.copyto(residual, r_new, where=better[:, None])
        np.copyto(cost, c_new, where=better)
        damping = np.where(better, np.maximum(damping * 0.3, min_damping), np.where(live, damping * 10.0, damping))
        arrived = better & (cost <= target)
        if arrived.any():
            done |= arrived
            if accept is not None:
                pick = _accepted(accept, Q, arrived)
                if pick is not None:
                    return Q, cost, pick
    return Q, cost, None


def _measure_batch(robot: Any, goal: Goal, X: np.ndarray, which: np.ndarray, J_out: np.ndarray, r_out: np.ndarray,
                   rotations: np.ndarray | None) -> np.ndarray:
    """Fill rows ``which`` of J_out (the goal's Jacobian rows), r_out (its residual) for the configurations
    X; return every row's cost (stale outside ``which``). ``rotations``: (K, 3, 3) scratch for a pose goal."""
    pose, rows = goal.is_pose, J_out.shape[1]
    pose_jacobian = robot.pose_jacobian
    for i in which:
        rotation, position, tip_jacobian = pose_jacobian(X[i])
        J_out[i] = tip_jacobian[:rows]
        r_out[i, :3] = position
        if pose:
            rotations[i] = goal.rotation @ rotation.T
    r_out[which, :3] = goal.position - r_out[which, :3]
    if pose:
        weight = goal.rotation_weight
        J_out[which, 3:] *= weight
        r_out[which, 3:] = weight * log3_batch(rotations[which])
    return np.sqrt(np.einsum("ij,ij->i", r_out, r_out))


def _limited_steps(Q: np.ndarray, J: np.ndarray, residual: np.ndarray, damping: np.ndarray, live: np.ndarray,
                   lower: np.ndarray, upper: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Every seed's damped least squares step from Q, within the limits: in a ``live`` seed's step, the
    joints a limit stopped leave it (the step is solved again without them)."""
    Q_try = Q + _dls_batch(J, residual, damping, eye)
    Q_new = np.minimum(np.maximum(Q_try, lower), upper)
    blocked = Q_new != Q_try
    redo = np.flatnonzero(blocked.any(axis=1) & live)
    if len(redo):
        Jb = J[redo] * ~blocked[redo][:, None, :]
        Q_new[redo] = np.minimum(np.maximum(Q[redo] + _dls_batch(Jb, residual[redo], damping[redo], eye),
                                            lower), upper)
    return Q_new


def _accepted(accept: Callable[[np.ndarray], int | None], Q: np.ndarray, arrived: np.ndarray) -> int | None:
    """The row of Q that ``accept`` picks among those that ``arrived`` (a mask), or None."""
    pick = accept(Q[arrived])
    return None if pick is None else int(np.flatnonzero(arrived)[pick])


def _compiled_lm(robot: Any, goal: Goal, Q: np.ndarray, target: float, max_steps: int, min_damping: float,
                 world: CollisionWorld | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The Levenberg-Marquardt loop compiled on the robot's fast model (:func:`armswarm.fast.ik.solve_batch`);
    ``world``: screen the seeds that arrive on its fast model (None: no screening)."""
    from .fast import ik

    fast = world.fast if world is not None else None
    check = fast is not None and not fast.blocked
    reach = robot.reach
    rotation = goal.rotation if goal.is_pose else np.eye(3)
    return ik.solve_batch(
        np.ascontiguousarray(Q, dtype=float), np.ascontiguousarray(robot.lower, dtype=float),
        np.ascontiguousarray(robot.upper, dtype=float), np.asarray(goal.position, dtype=float),
        np.ascontiguousarray(rotation, dtype=float), float(goal.rotation_weight), goal.is_pose, float(target),
        int(max_steps), INITIAL_DAMPING_PER_REACH * reach, min_damping, 1e3 * reach, check,
        fast.arm if check else robot.fast_arm.arm, fast.obs if check else _no_obstacles(),
        fast.padding if check else 0.0, fast.fine if check else 0.0)


def _solve_batch_compiled(robot: Any, goal: Goal, Q: np.ndarray, target: float, max_steps: int,
                          accept: Callable[[np.ndarray], int | None] | None, world: CollisionWorld | None
                          ) -> tuple[np.ndarray, np.ndarray, int | None]:
    """:func:`solve_batch` on the robot's fast model (the same steps compiled): with ``accept``, the
    solve stops at the first pass where a seed reaches the target and the fast model proves it free;
    ``accept`` sees those (and, when none came, the seeds that arrived unproven, for the exact check)."""
    from .fast import ik

    Q, cost, status, _ = _compiled_lm(robot, goal, Q, target, max_steps, BATCH_MIN_DAMPING_PER_REACH * robot.reach,
                                      world if accept is not None else None)
    if accept is None:
        return Q, cost, None
    for wanted in (ik.ARRIVED_FREE, ik.ARRIVED):
        rows = np.flatnonzero(status == wanted)
        if len(rows):
            pick = accept(Q[rows])
            if pick is not None:
                return Q, cost, int(rows[pick])
    return Q, cost, None


@functools.lru_cache(maxsize=1)
def _no_obstacles() -> tuple:
    """The fast model's obstacle arrays of an empty scene."""
    from .fast import kernels

    return (np.zeros((0, kernels.OBS_WIDTH)), np.zeros((0, 3)), np.zeros(1, dtype=np.int64), np.zeros((0, 4)),
            np.zeros(1, dtype=np.int64))


def _dls_batch(J: np.ndarray, residual: np.ndarray, damping: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Rows of J^T (J J^T + damping^2 I)^-1 residual for a batch of (J, residual, damping)."""
    A = J @ J.transpose(0, 2, 1)
    A += (damping * damping)[:, None, None] * eye
    return np.einsum("kri,kr->ki", J, _solve(A, residual))


def polish(world: CollisionWorld, goal: Goal, q: np.ndarray, *, target: float | None = None,
           max_steps: int = 60) -> tuple[np.ndarray, float]:
    """Damped least squares from ``q`` towards ``goal``, inside the limits and free space of ``world``.

    Stops below ``target`` (goal-cost units: the residual's norm), by default 1e-9 of the reach.
    Returns (q, cost).
    """
    robot = world.robot
    target = POLISH_TOL_PER_REACH * robot.reach if target is None else target
    # near the goal already: a small first damping keeps the quadratic convergence
    q, cost, _ = _levenberg_marquardt(robot, goal, q, target, max_steps, world.collides, 1e-3 * robot.reach)
    return q, cost


def dls_step(J: np.ndarray, residual: np.ndarray, damping: float) -> np.ndarray:
    """The damped least-squares step J^T (J J^T + damping^2 I)^-1 residual."""
    A = J @ J.T
    A.flat[::len(A) + 1] += damping * damping
    if len(A) == 1:  # eigenpy returns a (1, 1) matrix for a 1-vector
        return J[0] * (residual[0] / A[0, 0])
    return J.T @ eigenpy.LDLT(A).solve(residual)  # LDLT of the small SPD matrix: 4x quicker than numpy's solve


def full_turn_joints(robot: Any) -> np.ndarray:
    """(nq,) bool: the revolute joints whose range spans at least a full turn (2 pi), so that one
    placement of the arm has several equivalent values of the joint within its limits (a UR5's +-2 pi;
    a continuous joint's [-pi, pi] has its two ends)."""
    model = robot.model
    revolute = np.array([not is_prismatic(model.joints[j]) for j in range(1, model.njoints)], dtype=bool)
    return revolute & (np.asarray(robot.upper) - np.asarray(robot.lower) >= 2 * math.pi - 1e-9)


def nearest_turns(robot: Any, Q: np.ndarray, reference: np.ndarray, joints: np.ndarray | None = None) -> np.ndarray:
    """``Q`` (nq,) or (S, nq) with each full-turn joint (:func:`full_turn_joints`, or the (nq,) bool mask
    ``joints``) moved by whole turns to the equivalent value nearest ``reference`` (nq,) that lies within
    the limits: the same placement of every link, so the same tip pose and the same collisions. Other
    joints are left as they are."""
    turn = full_turn_joints(robot) if joints is None else np.asarray(joints, dtype=bool) & full_turn_joints(robot)
    Q = np.array(Q, dtype=float)
    if not turn.any():
        return Q
    lower, upper = np.asarray(robot.lower)[turn], np.asarray(robot.upper)[turn]
    x, ref = Q[..., turn], np.asarray(reference, dtype=float)[turn]
    tau = 2 * math.pi
    # |x + tau m - ref| is convex in m: the nearest whole turn, clipped to the turns that stay within limits
    m = np.clip(np.round((ref - x) / tau), np.ceil((lower - x) / tau - 1e-12), np.floor((upper - x) / tau + 1e-12))
    Q[..., turn] = np.clip(x + tau * m, lower, upper)
    return Q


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

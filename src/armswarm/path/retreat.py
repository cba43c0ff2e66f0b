"""Retreat chains: leave a tight spot the way a hand would, by backing the tip out in a straight line.

A goal configuration deep in clutter (a hand reaching through a fence of poles, into a slot) sits
at the end of a narrow passage of the configuration space that random sampling rarely finds. The
workspace knows the way out: back the tip along a straight line (towards the other end's tip, along
the tool's approach axis, straight up, towards the base), holding its orientation, in small steps
solved by damped least squares from the previous configuration, each step checked collision-free.
:func:`retreat_chains` returns the chains of configurations that got out some way; the planner adds
them to its trees (:func:`~armswarm.path.rrt.rrt_connect`), so that the trees start at the mouth
of the passage. Manipulation planners do the same with approach and retreat motions (MoveIt's pick
and place).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..refine import dls_step
from .motion import MotionChecker

# Tip step of a retreat, as a fraction of the reach, and the number of steps (0.3 x the reach in all).
RETREAT_STEP_PER_REACH = 0.01
RETREAT_STEPS = 30
# Damped least squares: iterations per step and damping.
RETREAT_ITERATIONS = 2
RETREAT_DAMPING = 0.05


def retreat_directions(robot, q: np.ndarray, toward: np.ndarray) -> list[np.ndarray]:
    """Unit tip directions to back out along: to the other end's tip, the tool's -z, up, to the base."""
    pose = robot.fk_pose(q)
    tip, other = pose[:3, 3], robot.fk(toward)
    candidates = [other - tip, -pose[:3, 2], np.array([0.0, 0.0, 1.0]), -tip]
    if robot.is_planar:
        candidates = [np.array([c[0], c[1], 0.0]) for c in candidates[:1] + candidates[3:]]
    out: list[np.ndarray] = []
    for c in candidates:
        n = float(np.linalg.norm(c))
        if n > 1e-9 and all(abs(float(c @ d)) / n < 0.99 for d in out):
            out.append(c / n)
    return out


def retreat(motion: MotionChecker, q: np.ndarray, direction: np.ndarray) -> list[np.ndarray]:
    """The chain of configurations backing the tip out of ``q`` along ``direction`` (orientation held
    for a spatial arm), up to the first step that is blocked, leaves the limits or loses the line."""
    robot = motion.robot
    step = RETREAT_STEP_PER_REACH * robot.reach
    rotation0, position0, _ = robot.pose_jacobian(np.asarray(q, dtype=float))
    rotation0, position0 = np.array(rotation0), np.array(position0)
    rows = slice(0, 3) if robot.is_planar else slice(0, 6)
    chain: list[np.ndarray] = []
    prev = np.asarray(q, dtype=float)
    for k in range(1, RETREAT_STEPS + 1):
        target = position0 + k * step * direction
        cur = prev.copy()
        for _ in range(RETREAT_ITERATIONS):
            rotation, position, J = robot.pose_jacobian(cur)
            residual = np.concatenate([target - position, pin.log3(rotation0 @ np.asarray(rotation).T)])[rows]
            cur = np.clip(cur + dls_step(np.asarray(J)[rows], residual, RETREAT_DAMPING), robot.lower, robot.upper)
        if np.linalg.norm(robot.fk(cur) - target) > 0.5 * step or not motion.segment_free(prev, cur):
            break
        chain.append(cur)
        prev = cur
    return chain


def retreat_chains(motion: MotionChecker, q: np.ndarray, toward: np.ndarray) -> list[list[np.ndarray]]:
    """Every non-empty :func:`retreat` chain from ``q`` (:func:`retreat_directions`)."""
    chains = (retreat(motion, q, d) for d in retreat_directions(motion.robot, q, toward))
    return [c for c in chains if c]

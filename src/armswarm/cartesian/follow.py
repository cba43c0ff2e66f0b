"""The joint path of a tool line: successive local IK along it, each point from the one before.

:func:`follow_line` walks each segment of a :class:`~armswarm.cartesian.line.ToolLine` in steps of at
most :data:`STEP_PER_REACH` x the reach and :data:`STEP_RAD` of turning. Each step's end is solved by
Levenberg-Marquardt from the previous waypoint inside the joint limits
(:func:`armswarm.refine.solve_local`; full-turn joints then at the value nearest the previous one,
:func:`armswarm.refine.nearest_turns`) to within :data:`IK_SHARE` of the allowed deviation, and the
joint segment to it is kept only when

* no joint moves more than :data:`JOINT_STEP_RAD` (a larger change means the solve jumped to another
  branch of the inverse kinematics: the motion would not be continuous), and
* the tool stays within the deviation all along the interpolated joint segment, by the bound of
  :func:`~armswarm.cartesian.deviation.segment_bound` (dense samples plus the most the tip can move
  between them).

A step that fails is halved (so waypoints get denser where the joint interpolation strays), down to
:data:`MIN_STEP_PER_REACH` x the reach; below that the line stops there, with the reason: the line
leaves the workspace (no configuration near the last one reaches it), a joint limit, or a branch
switch (or a singularity: joints that must jump for a vanishing tool step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..goal import Goal
from ..problem import joints_at_limits
from ..refine import nearest_turns, solve_local
from .deviation import segment_bound
from .line import ToolLine

# A step along a segment moves the tool at most this share of the reach, and turns it at most this (rad).
STEP_PER_REACH = 0.01
STEP_RAD = 0.05
# The shortest step tried (share of the reach, rotation weighted as in ToolLine.lengths) before stopping.
MIN_STEP_PER_REACH = 1e-6
# The largest change of any joint (rad, or length unit) between neighbouring waypoints.
JOINT_STEP_RAD = 0.1
# Each waypoint's tool pose is within this share of the allowed deviations of the line.
IK_SHARE = 0.1
# Local solver steps per waypoint.
IK_STEPS = 30
# The most waypoints a line may take.
MAX_WAYPOINTS = 20_000


@dataclass(frozen=True)
class Followed:
    """The joint path along a line, as far as the kinematics allow.

    Attributes:
        path: (K, nq) waypoints, the start first; s: (K,) the line parameter each reaches.
        position_bounds, rotation_bounds: (K - 1,) each joint segment's deviation bounds.
        status: ``"followed"`` (the whole line), ``"out_of_reach"``, ``"joint_limit"``, ``"branch_switch"``
            or ``"too_long"``; reason: one sentence ("" when followed).
        solves: local IK solves run.
    """

    path: np.ndarray
    s: np.ndarray
    position_bounds: np.ndarray
    rotation_bounds: np.ndarray
    status: str
    reason: str
    solves: int


def where(line: ToolLine, s: float) -> str:
    """Where on the line parameter ``s`` lies, in words: ``"43% of the way from pose 0 to pose 1"``."""
    k = min(int(math.floor(s)), line.n - 1)
    origin = "the start" if k == 0 else f"pose {k - 1}"
    return f"{100 * (s - k):.0f}% of the way from {origin} to pose {k}"


def _solve(robot, line: ToolLine, q_prev: np.ndarray, sa: float, sb: float, tol: float, rot_tol: float):
    """One step: (q, None, bounds) when kept, else (closest q, why it failed, detail)."""
    position, rotation = line.pose_at(sb)
    goal = Goal(position, rotation, tol, rot_tol, line.rotation_weight)
    target = IK_SHARE * min(tol, line.rotation_weight * rot_tol)
    q, _, _ = solve_local(robot, goal, q_prev, target=target, max_steps=IK_STEPS)
    q = nearest_turns(robot, q, q_prev)
    error, angle = goal.errors(robot.fk_pose(q))
    if error > IK_SHARE * tol or angle > IK_SHARE * rot_tol:
        return q, "ik", (error, angle)
    jump = np.abs(q - q_prev)
    if jump.max() > JOINT_STEP_RAD:
        return q, "jump", (int(np.argmax(jump)), float(jump.max()))
    bounds = segment_bound(robot, line, q_prev, q, sa, sb, tol, rot_tol)
    if bounds[0] > tol or bounds[1] > rot_tol:
        return q, "deviation", bounds
    return q, None, bounds


def _stop_reason(robot, line: ToolLine, s: float, q: np.ndarray, why: str, detail: tuple, step: float,
                 tol: float, rot_tol: float) -> tuple[str, str]:
    """(status, reason) of a line that stops at parameter ``s`` (the next step failed for ``why``)."""
    at = where(line, s)
    if why == "ik":
        error, angle = detail
        within = (f"within {IK_SHARE * tol:.3g} and {IK_SHARE * rot_tol:.3g} rad of it (a tenth of the allowed "
                  f"deviation; the closest is {error:.3g} and {angle:.3g} rad away)")
        limits = joints_at_limits(robot, q)
        if limits:
            return "joint_limit", (f"a joint limit stops the tool at {at}: {', '.join(limits)}; no configuration near "
                                   f"the last one puts the tool {within}")
        target = line.positions_at([s])[0]
        beyond = " (beyond the arm's reach)" if np.linalg.norm(target - robot.base_position) > robot.reach else ""
        return "out_of_reach", (f"the line leaves the arm's workspace at {at}{beyond}: no configuration near the last "
                                f"one puts the tool {within}")
    if why == "jump":
        joint, size = detail
        return "branch_switch", (f"the arm would switch branch at {at}: {robot.joint_names[joint]} jumps {size:.3g} "
                                 f"for a tool step of {step:.2g} (a singularity, or the end of this branch of the "
                                 "inverse kinematics)")
    return "deviation", (f"the joint motion cannot keep the tool within {tol:g} and {rot_tol:g} rad of the line at "
                         f"{at} (by {detail[0]:.3g} and {detail[1]:.3g} rad at the shortest step)")


def follow_line(robot, line: ToolLine, start: np.ndarray, tol: float, rot_tol: float) -> Followed:
    """The joint path along ``line`` from ``start`` (nq,), within ``tol`` (length unit) and ``rot_tol``
    (rad) of it (module docstring)."""
    path, s_values, pos_b, rot_b = [np.asarray(start, dtype=float)], [0.0], [], []
    solves = 0
    min_step = MIN_STEP_PER_REACH * robot.reach
    lengths = line.lengths
    for k in range(line.n):
        steps = max(1, math.ceil(line.distances[k] / (STEP_PER_REACH * robot.reach)),
                    math.ceil(line.angles[k] / STEP_RAD))
        full = ds = 1.0 / steps
        f = 0.0
        while f < 1.0:
            ds = min(ds, 1.0 - f)
            end = k + 1.0 if f + ds >= 1.0 - 1e-12 else k + f + ds
            q, why, detail = _solve(robot, line, path[-1], k + f, end, tol, rot_tol)
            solves += 1
            if why is None:
                path.append(q)
                s_values.append(end)
                pos_b.append(detail[0])
                rot_b.append(detail[1])
                f = end - k
                ds = min(2 * ds, full)
                if len(path) > MAX_WAYPOINTS:
                    return _followed(path, s_values, pos_b, rot_b, "too_long",
                                     f"the line needs more than {MAX_WAYPOINTS} waypoints; it stops at "
                                     f"{where(line, end)}", solves)
                continue
            ds /= 2
            if ds * lengths[k] < min_step:
                status, reason = _stop_reason(robot, line, k + f, q, why, detail, 2 * ds * lengths[k], tol, rot_tol)
                return _followed(path, s_values, pos_b, rot_b, status, reason, solves)
    return _followed(path, s_values, pos_b, rot_b, "followed", "", solves)


def _followed(path: list, s: list, pos_b: list, rot_b: list, status: str, reason: str, solves: int) -> Followed:
    return Followed(np.array(path), np.array(s), np.array(pos_b, dtype=float), np.array(rot_b, dtype=float),
                    status, reason, solves)

"""How far the tool strays from its line along a joint-space motion: a bound, not a sample.

A joint motion ``dq`` moves the tip by at most ``|dq| @ r`` (``r``: :func:`tip_rates`, from the link
lengths, as :attr:`~armswarm.Robot.motion_radii` for the whole arm) and turns it by at most the sum of
``|dq_j|`` over the revolute joints that carry it. So along a curve sampled at points whose neighbours
are at most ``D`` apart in tip motion, every point lies within ``D / 2`` of a sample, and its distance
to the line (a 1-Lipschitz function of the position) is at most the larger of the two samples'
distances plus ``D / 2``; the same holds for the angle to the commanded orientation (the rotation
angle is a metric), where the commanded orientation moves too (by :meth:`ToolLine.rotation_travel
<armswarm.cartesian.line.ToolLine.rotation_travel>` between the samples' line parameters).
:func:`segment_bound` samples a straight joint segment finely enough that ``D / 2`` is a quarter of
the allowed deviation, so a segment passes when its samples stay within three quarters of it.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from ..goal import rotation_angle
from ..kinematics import is_prismatic
from .line import ToolLine

# Samples of one segment are at most this share of the allowed deviation apart (tip motion bound).
SAMPLE_SHARE = 0.5
# A segment needing more samples than this is too long to judge: the caller shortens the step.
MAX_SAMPLES = 4000


@functools.lru_cache(maxsize=8)  # a function of the robot alone, asked for at every IK step of a line
def tip_rates(robot: Any) -> tuple[np.ndarray, np.ndarray]:
    """(position (nq,), rotation (nq,)): a unit motion of joint j moves the tip by at most ``position[j]``
    (length unit) and turns it by at most ``rotation[j]`` (rad): 1 for a revolute joint between the base
    and the tip, else 0 (module docstring)."""
    model = robot.model
    frame = model.frames[robot.tip_frame_id]
    position = robot.chain.point_radii(frame.parentJoint, float(np.linalg.norm(frame.placement.translation)))
    revolute = np.array([not is_prismatic(model.joints[j]) for j in range(1, model.njoints)], dtype=bool)
    turning = np.where(revolute & (position > 0), 1.0, 0.0)
    return position, turning


def tip_poses(robot: Any, Q: np.ndarray) -> np.ndarray:
    """(S, 4, 4) tip poses of configurations (S, nq): the fast model's compiled kinematics when the robot
    has one, else Pinocchio's."""
    if robot.fast_arm is not None:
        from ..fast.tip import tip_poses as compiled

        arm = robot.fast_arm.arm
        return compiled(np.ascontiguousarray(Q, dtype=float), arm[0], arm[9])
    return robot.fk_pose(np.ascontiguousarray(Q, dtype=float))


def samples_bound(robot: Any, line: ToolLine, Q: np.ndarray, s: np.ndarray, steps: np.ndarray,
                  segments: Any) -> tuple[float, float]:
    """(position, rotation) bounds of the deviation along a curve through samples ``Q`` (m, nq) at line
    parameters ``s`` (m,), whose consecutive samples are at most ``steps`` (m - 1, nq) apart per joint,
    the position measured to the straight ``segments`` of ``line`` (module docstring)."""
    poses = tip_poses(robot, Q)
    position = line.distance_to_segments(poses[:, :3, 3], segments)
    rotation = rotation_angle(line.rotations_at(s), poses[:, :3, :3])
    radii, turning = tip_rates(robot)
    if len(Q) == 1:
        return float(position[0]), float(rotation[0])
    move = steps @ radii
    turn = steps @ turning + line.rotation_travel(s[:-1], s[1:])
    worst_p = np.maximum(position[:-1], position[1:]) + 0.5 * move
    worst_r = np.maximum(rotation[:-1], rotation[1:]) + 0.5 * turn
    return float(worst_p.max()), float(worst_r.max())


def _samples_needed(robot: Any, line: ToolLine, joint_travel: np.ndarray, sa: float, sb: float, tol: float,
                    rot_tol: float) -> int:
    """How many samples keep the spacing's share of the bounds within ``SAMPLE_SHARE`` of ``tol`` and ``rot_tol``,
    for a motion of at most ``joint_travel`` (nq,) per joint whose ends command line parameters sa, sb."""
    radii, turning = tip_rates(robot)
    turn = float(joint_travel @ turning + line.rotation_travel(np.array([sa]), np.array([sb]))[0])
    return max(1, math.ceil(float(joint_travel @ radii) / (SAMPLE_SHARE * tol)),
               math.ceil(turn / (SAMPLE_SHARE * rot_tol)))


def segment_bound(robot: Any, line: ToolLine, qa: np.ndarray, qb: np.ndarray, sa: float, sb: float,
                  tol: float, rot_tol: float) -> tuple[float, float]:
    """(position, rotation) bounds of the tool's deviation on the straight joint segment qa -> qb, whose ends
    command the line parameters sa, sb (one segment of the line), sampled so that the samples' spacing adds at
    most ``SAMPLE_SHARE / 2`` of ``tol`` and ``rot_tol``; (inf, inf) when that takes over :data:`MAX_SAMPLES`."""
    dq = np.abs(qb - qa)
    n = _samples_needed(robot, line, dq, sa, sb, tol, rot_tol)
    if n > MAX_SAMPLES:
        return math.inf, math.inf
    f = np.linspace(0.0, 1.0, n + 1)
    Q = qa + f[:, None] * (qb - qa)
    segment = min(int(math.floor(min(sa, sb))), line.n - 1)
    return samples_bound(robot, line, Q, sa + f * (sb - sa), np.tile(dq / n, (n, 1)), [segment])


def arc_bound(robot: Any, line: ToolLine, arc: np.ndarray, sa: float, sb: float, tol: float, rot_tol: float
              ) -> tuple[float, float]:
    """(position, rotation) bounds of the deviation along a constant-acceleration arc ``arc`` (3, nq):
    ``q(x) = a0 + a1 x + a2 x^2 / 2`` for x in [0, 1] (a blend's corner, :class:`~armswarm.path.Trajectory`),
    whose ends command the line parameters sa, sb (the commanded parameter taken linear in x between them);
    the position measured to the segments of both ends. Joint j moves at most ``|a1_j| + |a2_j|`` per unit
    of x. (inf, inf) when the arc needs more than :data:`MAX_SAMPLES` samples."""
    a0, a1, a2 = arc
    rate = np.abs(a1) + np.abs(a2)
    n = _samples_needed(robot, line, rate, sa, sb, tol, rot_tol)
    if n > MAX_SAMPLES:
        return math.inf, math.inf
    x = np.linspace(0.0, 1.0, n + 1)
    Q = a0 + x[:, None] * a1 + 0.5 * (x * x)[:, None] * a2
    segments = {min(int(math.floor(v)), line.n - 1) for v in (sa, sb)}
    if sb > sa and float(sb).is_integer():  # an arc ending at a segment's start lies along the segment before
        segments.add(int(sb) - 1)
    return samples_bound(robot, line, Q, sa + x * (sb - sa), np.tile(rate / n, (n, 1)), sorted(segments))

"""``plan_cartesian()``: the tool along straight segments through poses, certified, timed, or as far as it goes.

It reads as its stages:

1. the problem: the start, the line (:func:`~armswarm.cartesian.line.parse_line`) and the collision
   worlds of :func:`armswarm.build_problem` (the search geometry: convex hulls for mesh robots);
2. the joint path: successive local IK along the line (:func:`~armswarm.cartesian.follow.follow_line`),
   within the deviation on every interpolated joint segment;
3. the proof: every joint segment proven collision-free, on the fast model where it can, else by
   :meth:`MotionChecker.prove <armswarm.path.MotionChecker.prove>` (the proof of ``plan()``'s paths); the
   path ends before the first segment that is not proven, and the reason names what it would hit;
4. the timing (:func:`timed_along_line`): linear segments with parabolic blends, whose corner arcs are
   proven collision-free and checked within the deviation like the segments (a corner that fails
   either is passed at rest), or ``timing="stop"``: at rest at every waypoint, exactly the polyline.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .. import checks
from ..collision import describe_pairs
from ..errors import InvalidInputError, UnknownChoiceError
from ..path import MotionChecker, Trajectory, joint_limits_for_timing, prove_timed
from ..path.timing import REPEAT_TOL
from ..problem import Problem, build_problem, check_start_free, exact_where_hulls_block, parse_start
from ..robot import Robot, as_robot
from ..scene import ObstacleLike
from ..settings import PlanSettings
from .deviation import arc_bound
from .follow import Followed, follow_line, where
from .line import ToolLine, parse_line
from .result import CartesianPlan

__all__ = ["CARTESIAN_OPTIONS", "CartesianPlan", "default_deviation", "plan_cartesian", "timed_along_line"]

# The options of plan() that plan_cartesian() reads (the others are about the goal search).
CARTESIAN_OPTIONS = ("padding", "self_collision", "search_geometry", "timing", "velocity_scale", "acceleration_scale")
CARTESIAN_TIMINGS = ("auto", "blend", "stop")
# Default deviation: 1 mm for an arm in metres (URDF's unit); an arm whose reach is more than
# METRE_ARM_MAX_REACH length units is taken to be in another unit (the paper's 50-unit arm), and
# gets reach / 1000 instead.
DEFAULT_DEVIATION_M = 1e-3
METRE_ARM_MAX_REACH = 10.0
DEFAULT_DEVIATION_PER_REACH = 1e-3
DEFAULT_ROTATION_DEVIATION = 0.01
# Rounds of stopping at the corners whose blend fails, before every waypoint is a stop.
CORNER_ROUNDS = 3


def default_deviation(reach: float) -> float:
    """The default ``max_deviation`` of an arm of this reach: 1e-3 (1 mm for an arm in metres, any real arm,
    whose reach is at most :data:`METRE_ARM_MAX_REACH`), else ``reach / 1000`` (0.05 for the paper's arm)."""
    return DEFAULT_DEVIATION_M if reach <= METRE_ARM_MAX_REACH else DEFAULT_DEVIATION_PER_REACH * float(reach)


def plan_cartesian(robot: Robot, poses: Any, obstacles: ObstacleLike = (), *, start: Any = None,
                   max_deviation: float | None = None, max_rotation_deviation: float | None = None,
                   attached: Any = (), allowed_contacts: Any = (), **options: Any) -> CartesianPlan:
    """Move the tool (``robot.tip``) along straight segments from its pose at ``start`` through ``poses``.

    The position moves linearly and the orientation turns by slerp along each segment. Every joint
    segment of the returned path keeps the tool within ``max_deviation`` of the line and within
    ``max_rotation_deviation`` of the slerp at the same point of the segment. This is checked densely,
    with the most the tip can move between samples added. Every joint segment is proven collision-free,
    and the motion is timed (module docstring). Nothing is random: the same call gives the same path.

    Args:
        robot: the arm.
        poses: the poses to pass through, in the world frame and the robot's length unit: each a
            position (x, y, z), which holds the orientation of the pose before, a 4x4 matrix or a
            ``pin.SE3``; or one (N, 3) or (N, 4, 4) array.
        obstacles: a :class:`~armswarm.Scene`, one obstacle or a list.
        start: (nq,) configuration or a named state, collision-free (default as in :func:`armswarm.plan`).
        max_deviation: how far the tool may leave the line (length unit). The default is 1e-3: 1 mm for
            an arm in metres. An arm whose reach exceeds 10 units is taken to be in another unit and
            gets ``reach / 1000`` (:func:`default_deviation`).
        max_rotation_deviation: how far the orientation may leave the slerp (rad, default 0.01).
        attached, allowed_contacts: objects the robot carries and pairs that may touch, as in
            :func:`armswarm.plan` (:mod:`armswarm.attached`): the carried objects move with their links in
            every check, and ``plan.robot`` carries them.
        **options: ``padding``, ``self_collision``, ``search_geometry``, ``velocity_scale``,
            ``acceleration_scale`` as in :func:`armswarm.plan`, and ``timing``: ``"auto"`` / ``"blend"``
            (blended corners, each checked) or ``"stop"`` (at rest at every waypoint). toppra's spline
            would leave the checked segments, so it is not offered.

    Returns:
        A :class:`CartesianPlan`. A line that leaves the workspace, reaches a joint limit, would make
        the arm switch branch or hits something gives ``success=False``. Its path is the certified
        part, with ``fraction``, ``segment`` and ``reason``.

    Raises:
        InvalidInputError: bad input (no pose, a pose not finite or of the wrong shape, a deviation that is
            not > 0, an option plan_cartesian does not take, a start outside the limits or in collision).
    """
    started = time.perf_counter()
    arm = as_robot(robot)
    settings = _settings(options)
    tol = default_deviation(arm.reach) if max_deviation is None else \
        checks.positive(max_deviation, "max_deviation", "distance (length unit)")
    rot_tol = DEFAULT_ROTATION_DEVIATION if max_rotation_deviation is None else \
        checks.positive(max_rotation_deviation, "max_rotation_deviation", "angle (rad)")
    q0 = parse_start(arm, start)
    line = parse_line(poses, arm.fk_pose(q0), arm.reach, arm.reach / (2 * math.pi))
    problem = build_problem(arm, line.poses[-1], obstacles, start=q0, settings=settings, attached=attached,
                            allowed_contacts=allowed_contacts)
    check_start_free(problem)
    problem = exact_where_hulls_block(problem, {"start": problem.start})
    followed = follow_line(arm, line, problem.start, tol, rot_tol)
    motion = MotionChecker(problem.search)
    keep, status, reason = _certified_prefix(problem, motion, followed, line)
    path, s = followed.path[:keep], followed.s[:keep]
    deviation = float(followed.position_bounds[: keep - 1].max(initial=0.0))
    rotation_deviation = float(followed.rotation_bounds[: keep - 1].max(initial=0.0))
    trajectory = None
    if keep >= 2:
        trajectory, (corner, corner_rotation) = timed_along_line(problem, motion, line, path, s, tol, rot_tol)
        deviation, rotation_deviation = max(deviation, corner), max(rotation_deviation, corner_rotation)
    fraction = line.fraction(float(s[-1]))
    success = status == "followed" and trajectory is not None and deviation <= tol and rotation_deviation <= rot_tol
    if success:
        message = (f"followed the whole line ({line.n} segment{'s' if line.n > 1 else ''}) within {tol:g} and "
                   f"{rot_tol:g} rad: {len(path)} waypoints, every joint segment proven collision-free")
    else:
        message = f"followed {100 * fraction:.1f}% of the line: {reason}"
    for note in (problem.geometry_note, problem.contact_note):
        message += f"; {note}" if note else ""
    return CartesianPlan(
        success=success, status=status, message=message, reason="" if success else reason, fraction=fraction,
        segment=min(int(math.floor(s[-1])), line.n - 1), line_parameter=float(s[-1]), path=path, path_s=s,
        trajectory=trajectory, deviation=deviation, rotation_deviation=rotation_deviation, max_deviation=tol,
        max_rotation_deviation=rot_tol, poses=line.poses, start=problem.start,
        clearance=float(np.min(problem.search.clearance(path))), time_s=time.perf_counter() - started,
        robot=problem.robot, scene=problem.scene, allowed_contacts=problem.exact.allowed_contacts)


def _settings(options: dict[str, Any]) -> PlanSettings:
    """The :class:`PlanSettings` of ``options`` (only :data:`CARTESIAN_OPTIONS`; timing one of
    :data:`CARTESIAN_TIMINGS`)."""
    for name in options:
        if name not in CARTESIAN_OPTIONS:
            raise UnknownChoiceError("option of plan_cartesian", name, (*CARTESIAN_OPTIONS, "start", "max_deviation",
                                                                         "max_rotation_deviation"))
    timing = options.get("timing", "auto")
    if timing not in CARTESIAN_TIMINGS:
        raise InvalidInputError(f"timing of plan_cartesian must be one of {', '.join(CARTESIAN_TIMINGS)}, got "
                                f"{timing!r} (toppra's spline would leave the checked straight segments)")
    return PlanSettings.from_options(**options)


def _proven_segments(motion: MotionChecker, path: np.ndarray) -> np.ndarray:
    """(K - 1,) bool: each joint segment of ``path`` proven collision-free, on the fast model where it can,
    else by the sampled world's proof."""
    A, B = path[:-1], path[1:]
    proven = np.zeros(len(A), dtype=bool)
    fast = motion.world.fast
    if fast is not None:
        proven = np.asarray(fast.prove(A, B)[0], dtype=bool).copy()
    rest = np.flatnonzero(~proven)
    if len(rest):
        proven[rest] = motion.prove(A[rest], B[rest])[0]
    return proven


def _certified_prefix(problem: Problem, motion: MotionChecker, followed: Followed, line: ToolLine
                      ) -> tuple[int, str, str]:
    """(waypoints kept, status, reason): the path up to the first joint segment not proven collision-free
    (the reason names what it would hit), else the whole path and how the following ended."""
    path = followed.path
    if len(path) < 2:
        return len(path), followed.status, followed.reason
    bad = np.flatnonzero(~_proven_segments(motion, path))
    if not len(bad):
        return len(path), followed.status, followed.reason
    j = int(bad[0])
    a, b, sa, sb = path[j], path[j + 1], followed.s[j], followed.s[j + 1]
    n = max(8, motion.samples_between(a, b, fine=True) * 4)
    f = np.linspace(0.0, 1.0, n + 1)
    Q = a + f[:, None] * (b - a)
    world = problem.search
    hits = np.flatnonzero(world.in_collision(Q))
    if len(hits):
        q = Q[hits[0]]
        at = where(line, float(sa + f[hits[0]] * (sb - sa)))
        pairs = describe_pairs(world.colliding_pairs(q))
        hulls = "" if world is problem.exact or problem.exact.collides_exactly(q) else \
            " (with the convex hulls of its links; the meshes may pass closer)"
        padding = f" (closer than padding={problem.settings.padding:g})" if problem.settings.padding > 0 else ""
        return j + 1, "collision", f"the arm would hit something at {at}: {pairs}{padding}{hulls}"
    clearance = float(np.min(world.clearance(Q)))
    return j + 1, "unproven", (f"the motion at {where(line, float(sa))} could not be proven collision-free (it passes "
                               f"within {clearance:.3g} of an obstacle or another link)")


def timed_along_line(problem: Problem, motion: MotionChecker, line: ToolLine, path: np.ndarray, s: np.ndarray,
                     tol: float, rot_tol: float) -> tuple[Trajectory, tuple[float, float]]:
    """``path`` (K, nq) at line parameters ``s`` (K,) timed within the joint limits, and the deviation
    bounds of its blended corners ((0, 0) when it stops at every waypoint).

    ``timing="stop"`` rests at every waypoint: exactly the checked polyline. Otherwise the corners are
    blended (:class:`~armswarm.path.Trajectory`'s ``"blend"``), and each corner arc is proven
    collision-free (the fast model's arc proof, else :func:`~armswarm.path.prove_timed`) and checked
    within the deviation (:func:`~armswarm.cartesian.deviation.arc_bound`). A corner that fails either
    is passed at rest; after :data:`CORNER_ROUNDS` rounds, every waypoint is.
    """
    settings = problem.settings
    velocity, acceleration = joint_limits_for_timing(problem.robot, velocity_scale=settings.velocity_scale,
                                                     acceleration_scale=settings.acceleration_scale)
    moved = np.concatenate([[True], np.abs(np.diff(path, axis=0)).max(axis=1) > REPEAT_TOL])
    path, s = path[moved], s[moved]  # as Trajectory keeps them, so that waypoint indices agree
    if settings.timing != "stop":
        stops: set[int] = set()
        for _ in range(CORNER_ROUNDS):
            trajectory = Trajectory(path, velocity, acceleration, timing="blend", stops=tuple(sorted(stops)))
            bad, bounds = _failing_corners(problem.robot, motion, line, trajectory, path, s, tol, rot_tol)
            if not bad:
                return trajectory, bounds
            stops |= bad
    return Trajectory.stopping_at_waypoints(path, velocity, acceleration), (0.0, 0.0)


def _failing_corners(robot: Robot, motion: MotionChecker, line: ToolLine, trajectory: Trajectory, path: np.ndarray,
                     s: np.ndarray, tol: float, rot_tol: float) -> tuple[set[int], tuple[float, float]]:
    """(waypoint indices whose corner arc strays or is not proven, the largest deviation bounds of the others)."""
    arcs = trajectory.corner_arcs
    if not len(arcs):
        return set(), (0.0, 0.0)
    # each arc cuts the corner at waypoint a0 + a1 / 2 (Trajectory's blends)
    corners = [int(np.clip(np.argmin(np.abs(path - (arc[0] + 0.5 * arc[1])).sum(axis=1)), 1, len(path) - 2))
               for arc in arcs]
    fast = motion.world.fast
    if fast is not None:
        proven = np.asarray(fast.prove_arcs(arcs)[0], dtype=bool)
    else:
        proven = np.full(len(arcs), prove_timed(motion, trajectory))
    bad, worst = set(), (0.0, 0.0)
    for arc, i, ok in zip(arcs, corners, proven):
        sa = s[i - 1] + _along(path[i - 1], path[i], arc[0]) * (s[i] - s[i - 1])
        sb = s[i] + _along(path[i], path[i + 1], arc[0] + arc[1] + 0.5 * arc[2]) * (s[i + 1] - s[i])
        position, rotation = arc_bound(robot, line, arc, float(sa), float(sb), tol, rot_tol)
        if not ok or position > tol or rotation > rot_tol:
            bad.add(i)
        else:
            worst = (max(worst[0], position), max(worst[1], rotation))
    return bad, worst


def _along(a: np.ndarray, b: np.ndarray, q: np.ndarray) -> float:
    """The fraction (0..1) of the joint segment a -> b at which ``q`` (a point on it) lies."""
    d = b - a
    return float(np.clip((q - a) @ d / (d @ d), 0.0, 1.0))

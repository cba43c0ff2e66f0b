"""From start to goal: collision-free joint-space paths and their time parameterisation.

* :mod:`~armswarm.path.motion`: :class:`MotionChecker`, the sampled straight-segment check and the
  collision proof, bound to one collision world;
* :mod:`~armswarm.path.rrt`: :func:`plan_path` (the straight segment, else RRT-Connect and random
  shortcutting), :class:`PathResult`;
* :mod:`~armswarm.path.retreat`: retreat chains, the tip backed out of a tight spot in straight lines;
* :mod:`~armswarm.path.ompl_backend`: OMPL's planners on the same checks and proof (optional);
* :mod:`~armswarm.path.goals`: which of several goal configurations to go to;
* :mod:`~armswarm.path.timing`: :class:`Trajectory`, time-optimal (toppra) or stop-at-waypoint timing.

:data:`PLANNERS` names every path planner ``plan(..., path_planner=NAME)`` can run, each a function
with one signature (:mod:`armswarm.choices`, where a new one is registered).
"""

from ..choices import PLANNERS, PathPlanner, register_planner
from . import ompl_backend  # noqa: F401 - armswarm.path.ompl_backend, as before its registration
from .goals import RRT_GOAL_ATTEMPTS, path_to_some_goal
from .motion import RESOLUTION_PER_REACH, MotionChecker, motion_bound
from .rrt import PathResult, path_length, plan_path, rrt_connect, shortcut, straight_path
from .timing import (
                     ACCEL_PER_VELOCITY,
                     DEFAULT_VELOCITY,
                     TIMINGS,
                     Trajectory,
                     joint_limits_for_timing,
                     prove_timed,
                     timed_and_proven,
                     toppra_available,
                     write_trajectory_csv,
)

__all__ = [
    "PLANNERS", "PathPlanner", "register_planner",
    "ACCEL_PER_VELOCITY", "DEFAULT_VELOCITY", "RESOLUTION_PER_REACH", "RRT_GOAL_ATTEMPTS", "TIMINGS", "MotionChecker",
    "PathResult", "Trajectory", "joint_limits_for_timing", "motion_bound", "path_length", "path_to_some_goal",
    "plan_path", "prove_timed", "rrt_connect", "timed_and_proven", "shortcut", "straight_path", "toppra_available",
    "write_trajectory_csv",
]

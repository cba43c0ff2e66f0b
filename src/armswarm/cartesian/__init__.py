"""Straight-line tool motion: :func:`plan_cartesian` and its result :class:`CartesianPlan`.

* :mod:`~armswarm.cartesian.line`: the commanded line (poses, lerp and slerp, distances to it);
* :mod:`~armswarm.cartesian.deviation`: bounds on the tool's deviation along joint motions;
* :mod:`~armswarm.cartesian.follow`: the joint path by successive local IK along the line;
* :mod:`~armswarm.cartesian.planner`: :func:`plan_cartesian` (follow, prove, time, report);
* :mod:`~armswarm.cartesian.result`: :class:`CartesianPlan`.
"""

from .planner import CARTESIAN_OPTIONS, default_deviation, plan_cartesian
from .result import CartesianPlan

__all__ = ["CARTESIAN_OPTIONS", "CartesianPlan", "default_deviation", "plan_cartesian"]

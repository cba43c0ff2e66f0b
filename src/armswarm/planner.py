"""`plan()`: a collision-free goal configuration for a robot among obstacles, verified, with its reason.

``plan()`` reads as its stages, each a function with one job in its own module:

1. :func:`~armswarm.problem.build_problem`: settings, goal, start and the collision worlds, checked;
2. :func:`~armswarm.problem.infeasible_reason`: failures decided before any search;
3. :func:`~armswarm.search.search_goal_configuration`: the swarm, then the polish (coarse to fine);
4. :func:`~armswarm.path.path_to_some_goal`: a certified path from the start to some goal
   configuration, timed (``path=True``);
5. :func:`~armswarm.report.report`: the independent re-check, status and message, the :class:`Plan`.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from .choices import PLANNERS
from .collision import describe_pairs
from .errors import OptionIgnoredWarning
from .goal import JointGoal, default_tol  # noqa: F401 - default_tol is part of this module's API
from .optim import SolverOptions
from .optim.base import as_generator
from .path import MotionChecker, PathResult, Trajectory, joint_limits_for_timing, path_to_some_goal, timed_and_proven
from .problem import (
    Problem,
    build_problem,
    check_start_free,
    exact_where_hulls_block,
    ignored_options,
    infeasible_reason,
    parse_goal_configuration,
)
from .refine import nearest_turns
from .report import report, report_infeasible, verify
from .result import Plan
from .robot import Robot
from .scene import ObstacleLike
from .search import SearchResult, search_goal_configuration
from .settings import PlanSettings

__all__ = ["Plan", "plan"]


def plan(robot: Robot, goal: Any, obstacles: ObstacleLike = (), *, start: Any = None,
         seed: int | np.random.Generator | None = None, settings: PlanSettings | None = None,
         attached: Any = (), allowed_contacts: Any = (), **options: Any) -> Plan:
    """Find a collision-free configuration that puts the robot's tip on ``goal`` (and a path to it).

    Args:
        robot: the arm.
        goal: tip position (x, y) (z = 0) or (x, y, z), or a pose (4x4 matrix or ``pin.SE3``), in
            the world frame and the robot's units (:mod:`armswarm.goal`); or a
            :class:`~armswarm.JointGoal` (a configuration: checked, not searched, and the path goes
            to exactly it; a continuous joint to its value a whole turn nearer the start where that
            is nearer, the same placement).
        obstacles: a :class:`Scene`, one obstacle, or a list of obstacles.
        start: (nq,) start configuration, inside the limits and collision-free; default zeros
            clipped to the limits. The path starts here.
        seed: int or ``np.random.Generator``; the same seed gives the same plan.
        settings: a :class:`~armswarm.settings.PlanSettings` to start from (``options`` change it).
        attached: :class:`~armswarm.Attached` objects the robot carries: they move with their links in
            every check (search, path, proof, report) and are drawn; ``plan.robot`` carries them.
        allowed_contacts: pairs (robot link or attached object name, obstacle name) that may touch
            (fingers and the box they grasp); a plan with any runs on coal alone (no fast model) and
            its message says so.
        **options: any option of :class:`~armswarm.settings.PlanSettings` (an unknown name raises
            :class:`~armswarm.UnknownChoiceError` listing the valid ones, before anything runs):

            * ``method``: ``"de"``, ``"pso-w"``, ``"pso-c"``, ``"qpso-w"`` or ``"qpso-c"``: naming one runs
              that optimiser's swarm first (``strategy="swarm"``, the paper's pipeline: ``iterations``
              is its loop count, ``callback`` sees each iteration) unless ``strategy`` is given too.
              Without it the default pipeline runs (``strategy="auto"``: local solves first, then a
              PSO-C swarm on the goal's self-motion manifold), and ``plan.method`` says which stage
              found the answer (``"auto: local solve"``, ``"auto: seeds"``, ``"auto: swarm (pso-c)"``);
            * ``tol``: position tolerance, default ``reach / 500`` (0.1 for the paper's arm);
              ``rot_tol``: orientation tolerance of a pose goal (rad, default 0.01);
            * ``penalty``: ``"paper"`` (Eq. 2: error + collision weight) or ``"clearance"`` (smooth);
            * ``polish``: refine the swarm's answer by damped least squares (never worse, never colliding);
            * ``singularity_band_deg``: re-randomise joints within this many degrees of 0 after each
              move (the paper's 2.5 deg); None = the paper's band for planar arms, off otherwise; 0 = off;
            * ``self_collision``: also check non-adjacent links against each other;
            * ``search_geometry``: ``"auto"`` (convex hulls of mesh links for the search), ``"exact"``
              or ``"convex"``; the answer is always verified on the exact geometry;
            * ``swarm_tol``: goal cost at which the swarm hands over to the polish: ``"auto"``
              (default) ``reach / 10``, or the tolerances when ``polish=False``; ``"tol"`` (or None)
              the tolerances themselves (the paper's setting: the swarm alone meets the goal); or
              a number. When the polish cannot finish from the swarm's best, the next-best distinct
              free members are polished, then the swarm goes on towards half its best cost;
            * ``path``: also plan a certified collision-free path start -> goal configuration and
              time it (:mod:`armswarm.path`); ``success`` then requires the path;
            * ``path_max_iter``, ``path_time_budget_s``: RRT-Connect's budget: iterations (seeded, so
              repeatable) and a wall-time safety net that only cuts in on a very slow machine;
            * ``padding``: minimum clearance (length unit) between every moving link and every
              obstacle, for the goal configuration, the path and the certification;
            * ``timing`` (``"auto"``, ``"toppra"``, ``"stop"``), ``velocity_scale``,
              ``acceleration_scale``: how the path is timed (:mod:`armswarm.path.timing`);
            * ``path_planner``: ``"armswarm"`` (default) or ``"ompl:RRTConnect"``, ``"ompl:BITstar"``...
              (:mod:`armswarm.path.ompl_backend`, needs ``ompl``);
            * the swarm's options (:class:`~armswarm.optim.SolverOptions`, defaults the paper's):
              ``pop_size``, ``max_iter``, ``restart_after``, ``n_elites``, ``params``, ``init``,
              ``x0`` (configurations placed in the initial population), ``bounds_mode``,
              ``velocity_clamp``, ``restart_tol``, ``callback`` (``callback(state)`` after every
              iteration; a truthy return stops the swarm).

    Returns:
        A :class:`Plan`. An unreachable or infeasible goal is a failed plan with its ``status``,
        not an exception; bad input raises :class:`~armswarm.InvalidInputError`.

    Warns:
        OptionIgnoredWarning: for each option that has no effect in the pipeline that runs
            (:meth:`PlanSettings.ignored_options <armswarm.settings.PlanSettings.ignored_options>`:
            ``penalty`` or a numeric ``swarm_tol`` when local solves go first, ``prefer`` when the
            swarm goes first, path options with ``path=False``, ``rot_tol`` on a position goal,
            search options for a :class:`~armswarm.JointGoal`, ...), and when a ``callback`` was
            never called because no swarm iteration ran.
    """
    started = time.perf_counter()
    options = dict(options, attached=attached, allowed_contacts=allowed_contacts)
    if isinstance(goal, JointGoal):
        return _plan_to_configuration(robot, goal, obstacles, start, seed, settings, options, started)
    problem = build_problem(robot, goal, obstacles, start=start, settings=settings, **options)
    for _, why in ignored_options(problem):
        warnings.warn(why, OptionIgnoredWarning, stacklevel=2)
    reason = infeasible_reason(problem)
    if reason is not None:
        return report_infeasible(problem, reason, seed, started)
    check_start_free(problem)
    problem = exact_where_hulls_block(problem, {"start": problem.start})
    found = search_goal_configuration(problem, seed)
    if problem.settings.swarm.callback is not None and found.swarm is None and problem.settings.local_first:
        warnings.warn("callback was not called: the default pipeline (strategy='auto') found its answer "
                      f"({found.found_by or 'none'}) before any swarm iteration; the callback sees every swarm "
                      "iteration: name a method (method='pso-c') or set strategy='swarm' to run the swarm",
                      OptionIgnoredWarning, stacklevel=2)
    q, path_info, trajectory = found.q, None, None
    verdict = verify(problem, q)
    if problem.settings.path and verdict.ok(problem):
        q, path_info, trajectory = _path_stage(problem, found, as_generator(seed).spawn(1)[0])
        if q is not found.q:  # the path went to another goal configuration: check that one
            verdict = verify(problem, q)
    return report(problem, found, q, verdict, path_info, trajectory, seed, started)


def _plan_to_configuration(robot: Any, goal: JointGoal, obstacles: ObstacleLike, start: Any, seed: Any,
                           settings: PlanSettings | None, options: dict[str, Any], started: float) -> Plan:
    """``plan()`` to a joint-space goal: the configuration is checked, not searched; the tip goal of
    the report is its tip pose (so the error is 0), and the path goes to exactly that configuration."""
    from .robot import as_robot

    arm = as_robot(robot)
    q_goal = parse_goal_configuration(arm, goal)
    problem = build_problem(arm, arm.fk_pose(q_goal), obstacles, start=start, settings=settings, **options)
    for name in sorted(set(options) & _SEARCH_OPTIONS):
        warnings.warn(f"{name} has no effect with a JointGoal (the goal configuration is given, not searched); it "
                      "applies to a tip goal (a position or a pose)", OptionIgnoredWarning, stacklevel=3)
    for name, why in problem.settings.ignored_options():
        if name not in _SEARCH_OPTIONS:
            warnings.warn(why, OptionIgnoredWarning, stacklevel=3)
    check_start_free(problem)
    if problem.exact.collides_exactly(q_goal):  # the exact geometry decides; the hulls may only be too large
        pairs = describe_pairs(problem.exact.colliding_pairs(q_goal))
        padding = f" (closer than padding={problem.settings.padding:g})" if problem.settings.padding > 0 else ""
        return report_infeasible(problem, f"the joint goal collides{padding}: {pairs}", seed, started)
    # a continuous joint has no end: its goal value a whole turn nearer the start is the same placement, and
    # the motion there crosses +-pi the short way (a revolute joint's value is kept: cables may care)
    q_goal = nearest_turns(arm, q_goal, problem.start, joints=arm.continuous)
    problem = exact_where_hulls_block(problem, {"start": problem.start, "joint goal": q_goal})
    found = SearchResult(q=q_goal, found_by="given", found_free=True, polished=False, collision_weight=0.0)
    verdict = verify(problem, q_goal)
    path_info, trajectory = None, None
    if problem.settings.path and verdict.ok(problem):
        _, path_info, trajectory = _path_stage(problem, found, as_generator(seed).spawn(1)[0])
    return report(problem, found, q_goal, verdict, path_info, trajectory, seed, started)


# The options only the goal-configuration search reads (a JointGoal has none).
_SEARCH_OPTIONS = frozenset({*SolverOptions.names(), "strategy", "time_budget_s", "prefer", "tol", "rot_tol", "penalty",
                             "singularity_band_deg", "swarm_tol"})


def _path_stage(problem: Problem, found: SearchResult, rng: np.random.Generator
                ) -> tuple[np.ndarray, PathResult, Trajectory | None]:
    """A path from the start to the search's goal configuration or another of its answers, proven on
    the search geometry (hulls contain the meshes, so this covers them too), then timed; a smooth
    timing is proven again as executed, else the motion stops at each waypoint."""
    settings = problem.settings
    motion = MotionChecker(problem.search)
    q, path_info = path_to_some_goal(motion, problem.goal, problem.start, found.q, found.others,
                                     lambda: found.more_configurations(problem), rng,
                                     refine=settings.polish, max_iter=settings.path_max_iter,
                                     budget_s=settings.path_time_budget_s,
                                     planner=PLANNERS[settings.path_planner])
    if not path_info.certified:
        return q, path_info, None
    limits = joint_limits_for_timing(problem.robot, velocity_scale=settings.velocity_scale,
                                     acceleration_scale=settings.acceleration_scale)
    trajectory = timed_and_proven(motion, path_info.path, *limits, settings.timing, fast_only=path_info.fast)
    return q, path_info, trajectory

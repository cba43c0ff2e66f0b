"""OMPL's geometric planners as an optional path backend: ``plan(..., path_planner="ompl:RRTConnect")``.

Needs the ``ompl`` package (OMPL 2.x's Python bindings; ``pip install 'armswarm[ompl]'``). The joint box
is OMPL's ``RealVectorStateSpace``; a state is valid when it is collision-free in armswarm's search
world (the same :class:`~armswarm.collision.CollisionWorld` our planner uses), and OMPL's discrete
motion validator checks a motion at the joint resolution of our sampled check
(:data:`~armswarm.path.motion.STEP_RAD`). OMPL's path simplifier shortens the path; then the path
gets the same collision proof as ours: on the fast model where the robot has one (which also answers
the validity checks it can prove, coal the others), else the margin ladder and its repairs
(:func:`~armswarm.path.rrt.plan_path`), so a returned path is proven whichever planner found it.

OMPL seeds its random generators once per process (``ompl::RNG::setSeed`` before any planner
exists): the first plan in a process with a given seed is repeatable; later ones draw on from there.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

# the names of OMPL's planners offered (registered as "ompl:NAME" in armswarm.choices; this module's
# PLANNERS since before the registry, which is armswarm.path.PLANNERS)
from ..choices import OMPL_PLANNERS as PLANNERS  # noqa: F401
from ..errors import InvalidInputError
from ..wording import plural
from .motion import MotionChecker
from .rrt import PathResult, path_length, prove_and_repair

_seeded: list[int] = []


def ompl_available() -> bool:
    try:
        import ompl  # noqa: F401
    except ImportError:
        return False
    return True


def plan_path_ompl(motion: MotionChecker, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator,
                   planner: str, *, max_iter: int = 0, time_budget_s: float = 20.0) -> PathResult:
    """A proven collision-free path start -> goal found by OMPL's ``planner`` (module docstring);
    ``goal``: (nq,) or (G, nq) goal configurations of which any will do (OMPL's ``GoalStates``). The
    registry's signature (:data:`armswarm.path.PLANNERS`): OMPL plans until ``time_budget_s``, so
    ``max_iter`` is not read."""
    if not ompl_available():
        raise InvalidInputError("path_planner='ompl:...' needs OMPL's Python bindings: pip install 'armswarm[ompl]'")
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    if not _seeded:  # OMPL takes one seed per process, before its first generator
        ou.RNG.setSeed(int(rng.integers(1, 2**31)))
        _seeded.append(1)
    t0 = time.perf_counter()
    n = motion.robot.nq
    setup, _uses = _setup(motion, start, goal)
    setup.setPlanner(getattr(og, planner)(setup.getSpaceInformation()))
    solved = setup.solve(float(time_budget_s))
    exact = bool(solved) and setup.haveExactSolutionPath()
    if not exact:
        return PathResult(None, "none", math.nan, math.nan, 0, time.perf_counter() - t0,
                          f"OMPL {planner} found no collision-free path in {time.perf_counter() - t0:.2f} s")
    states = setup.getSolutionPath().getStates()
    raw = np.array([[s[j] for j in range(n)] for s in states])
    setup.simplifySolution(max(0.0, time_budget_s - (time.perf_counter() - t0)))
    states = setup.getSolutionPath().getStates()
    smooth = np.array([[s[j] for j in range(n)] for s in states])
    ends = np.atleast_2d(goal)
    smooth[0], smooth[-1] = start, ends[np.argmin(np.linalg.norm(ends - smooth[-1], axis=1))]  # bit for bit
    fast = motion.world.fast
    if fast is not None and fast.certify(smooth):  # proven on the fast model: no coal proof needed
        repaired = 0
    else:
        smooth, repaired, _ = prove_and_repair(motion, smooth, rng, max_iter=10_000, deadline=t0 + time_budget_s)
    elapsed = time.perf_counter() - t0
    if smooth is None:
        return PathResult(None, "none", path_length(raw), math.nan, 0, elapsed,
                          f"OMPL {planner} found a path, but a segment of it failed the collision proof after "
                          "re-planning")
    note = f", {plural(repaired, 'segment')} re-planned for the proof" if repaired else ""
    return PathResult(smooth, f"ompl:{planner}", path_length(raw), path_length(smooth), 0, elapsed,
                      f"OMPL {planner} path, {len(raw)} -> {len(smooth)} waypoints after simplification{note}",
                      certified=True)


def _setup(motion: MotionChecker, start: np.ndarray, goal: np.ndarray) -> tuple[Any, tuple[Any, ...]]:
    """OMPL's ``SimpleSetup`` of the problem: the joint box, our validity check (the fast model first,
    coal where it cannot prove a state free) at our joint resolution, the start and the goal states;
    and the objects it uses, for the caller to hold while it plans."""
    from ompl import base as ob
    from ompl import geometric as og

    robot, world = motion.robot, motion.world
    n = robot.nq
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j in range(n):
        bounds.setLow(j, float(robot.lower[j]))
        bounds.setHigh(j, float(robot.upper[j]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    to_pin = robot.to_pinocchio if robot.model.nq != robot.model.nv else None
    buffer = np.empty(n)
    fast = world.fast
    free_cap = 1e-6 * robot.reach

    def valid(state) -> bool:
        for j in range(n):
            buffer[j] = state[j]
        if fast is not None and fast.free_one(buffer, free_cap):
            return True
        return not world.collide_one(buffer if to_pin is None else to_pin(buffer[None])[0])

    setup.setStateValidityChecker(valid)
    information = setup.getSpaceInformation()
    information.setStateValidityCheckingResolution(min(1.0, motion.step_rad / space.getMaximumExtent()))
    a = space.allocState()
    for j in range(n):
        a[j] = float(start[j])
    setup.setStartState(a)
    goals = ob.GoalStates(information)
    for g in np.atleast_2d(goal):
        b = space.allocState()
        for j in range(n):
            b[j] = float(g[j])
        goals.addState(b)
    setup.setGoal(goals)
    return setup, (space, bounds, valid)

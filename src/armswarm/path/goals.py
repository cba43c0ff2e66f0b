"""Which goal configuration to go to: the nearest that a straight segment reaches, else RRT-Connect to
the nearest, then to the next ones when it finds no path (the goal may sit in a pocket).

The candidates are the swarm's best answer and its other distinct answers (nearest to the start
first); each is polished only when it is chosen and kept only if it still meets the goal. When
RRT-Connect finds no path to the first candidates, spares (free members farther from the goal,
polished) are tried too, up to :data:`RRT_GOAL_ATTEMPTS` in all, within one time budget.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator

import numpy as np

from ..goal import Goal
from ..refine import DISTINCT_RAD, goal_errors, polish
from .motion import MotionChecker
from .ompl_backend import plan_path_ompl
from .rrt import PathResult, plan_path, straight_if_free, straight_path

# RRT-Connect tries at most this many goal configurations, nearest first.
RRT_GOAL_ATTEMPTS = 3


def path_to_some_goal(motion: MotionChecker, goal: Goal, start: np.ndarray, q_best: np.ndarray,
                      others: list[np.ndarray], spares: Callable[[], list[np.ndarray]], rng: np.random.Generator, *,
                      refine: bool = True, max_iter: int = 3000, budget_s: float = 20.0,
                      planner: str | None = None) -> tuple[np.ndarray, PathResult]:
    """(goal configuration, path result) from ``start`` (module docstring).

    ``q_best`` is a verified goal configuration, ``others`` the swarm's other distinct answers
    (unpolished), ``spares()`` more free candidates (built only when RRT-Connect fails); ``refine``
    polishes a candidate before it is used; ``planner`` is an OMPL planner's name
    (:mod:`armswarm.path.ompl_backend`) or None for RRT-Connect. With no path, the answer stays ``q_best``.
    """
    t0 = time.perf_counter()
    world = motion.world

    def distance(q: np.ndarray) -> float:
        return float(np.linalg.norm(q - start))

    by_distance = sorted([q_best, *others], key=distance)

    def finished(q: np.ndarray) -> np.ndarray | None:
        """The candidate as a goal configuration: the best as it is, others polished and re-checked."""
        if q is q_best:
            return q
        if refine:
            q, _ = polish(world, goal, q)
        return q if goal.met(*goal_errors(world.robot, goal, q)) else None

    for q in by_distance:
        if motion.segment_free(start, q):
            q = finished(q)
            if q is not None and straight_if_free(motion, start, q):
                return q, straight_path(start, q, time.perf_counter() - t0)

    def goal_configurations() -> Iterator[np.ndarray]:
        tried: list[np.ndarray] = []

        def candidates() -> Iterator[np.ndarray]:
            yield from by_distance
            yield from sorted(spares(), key=distance)

        for q in map(finished, candidates()):
            # polishing two members may reach the same configuration (the swarm's own best, say)
            if q is not None and all(np.linalg.norm(q - t) > DISTINCT_RAD for t in tried):
                tried.append(q)
                yield q

    def search(target: np.ndarray, left_s: float) -> PathResult:
        if planner is None:
            return plan_path(motion, start, target, rng, max_iter=max_iter, time_budget_s=left_s, straight_first=False)
        return plan_path_ompl(motion, start, target, rng, planner, time_budget_s=left_s)

    goals = goal_configurations()
    first = target = next(goals)
    found = search(target, max(budget_s - (time.perf_counter() - t0), 0.0))
    attempts, iterations = 1, found.iterations
    while found.path is None and attempts < RRT_GOAL_ATTEMPTS:
        nxt = next(goals, None)
        left_s = budget_s - (time.perf_counter() - t0)
        if nxt is None or left_s <= 0:
            break
        target = nxt
        found = search(target, left_s)
        attempts, iterations = attempts + 1, iterations + found.iterations
    if attempts > 1:
        note = (f"the {_ordinal(attempts)} goal configuration tried" if found.path is not None
                else f"also tried {attempts - 1} other goal configuration{'s' if attempts > 2 else ''}")
        found = dataclasses.replace(found, iterations=iterations, time_s=time.perf_counter() - t0,
                                    message=f"{found.message} ({note})")
    return (target if found.path is not None else first), found


def _ordinal(n: int) -> str:
    return {1: "first", 2: "second", 3: "third"}.get(n, f"{n}th")

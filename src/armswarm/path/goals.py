"""Which goal configuration to go to: the nearest that a straight segment reaches, else the registered
planner (:data:`~armswarm.path.PLANNERS`; RRT-Connect by default) to any of the nearest ones at once (a
goal may sit in a pocket that another avoids).

The candidates are the search's best answer and its other distinct answers (nearest to the start
first); each is polished only when it is used and kept only if it still meets the goal. The planner
gets up to :data:`RRT_GOAL_ATTEMPTS` of them at once (the roots of RRT-Connect's goal tree); when it
finds no path, spares (free members farther from the goal, polished) get one more search, within the
same time budget.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from ..choices import PLANNERS, PathPlanner, path_planner
from ..goal import Goal
from ..refine import DISTINCT_RAD, goal_errors, polish
from .fast import fast_path
from .motion import MotionChecker
from .rrt import PathResult, straight_path

# The goal tree of RRT-Connect grows from at most this many goal configurations, nearest first.
RRT_GOAL_ATTEMPTS = 3


def path_to_some_goal(motion: MotionChecker, goal: Goal, start: np.ndarray, q_best: np.ndarray,
                      others: list[np.ndarray], spares: Callable[[], list[np.ndarray]], rng: np.random.Generator, *,
                      refine: bool = True, max_iter: int = 3000, budget_s: float = 20.0,
                      planner: PathPlanner | str | None = None) -> tuple[np.ndarray, PathResult]:
    """(goal configuration, path result) from ``start`` (module docstring).

    ``q_best`` is a verified goal configuration, ``others`` the swarm's other distinct answers
    (unpolished), ``spares()`` more free candidates (built only when the planner finds no path); ``refine``
    polishes a candidate before it is used; ``planner`` is the one of :data:`~armswarm.path.PLANNERS`
    (or its name; None: ``"armswarm"``; an OMPL planner's bare name, as before the registry, is
    ``"ompl:NAME"``) that searches where no straight segment reaches a goal configuration. With no
    path, the answer stays ``q_best``.
    """
    planner = _registered(planner)
    t0 = time.perf_counter()
    if planner.fast_model_first:  # the compiled planner on the fast model; the sampled one where it fails
        fast = fast_path(motion, start, q_best, rng, max_iter=max_iter)
        if fast is not None:
            return q_best, dataclasses.replace(fast, time_s=time.perf_counter() - t0)
    candidates = _Candidates(motion, goal, start, q_best, refine)
    by_distance = sorted([q_best, *others], key=candidates.distance)
    for candidate in by_distance:
        if not motion.segment_free(start, candidate):
            continue
        q = candidates.finished(candidate)
        # a candidate the polish left as it was keeps its sampled check; every one gets the proof
        if q is not None and (q is candidate or motion.segment_free(start, q)) \
                and motion.certify(np.array([start, q]))[0]:
            return q, straight_path(start, q, time.perf_counter() - t0)

    def search(targets: list[np.ndarray], left_s: float) -> PathResult:
        return planner(motion, start, np.array(targets), rng, max_iter=max_iter, time_budget_s=left_s)

    roots = candidates.distinct(by_distance, [], RRT_GOAL_ATTEMPTS)
    if not roots:
        return q_best, PathResult(None, "none", float("nan"), float("nan"), 0, time.perf_counter() - t0,
                                  "no goal configuration survived the polish")
    found = search(roots, max(budget_s - (time.perf_counter() - t0), 0.0))
    attempts = 1
    left_s = budget_s - (time.perf_counter() - t0)
    if found.path is None and left_s > 0:
        spare_roots = candidates.distinct(sorted(spares(), key=candidates.distance), roots, RRT_GOAL_ATTEMPTS)
        if spare_roots:
            iterations = found.iterations
            found = search(spare_roots, left_s)
            found = dataclasses.replace(found, iterations=iterations + found.iterations)
            attempts, roots = 2, spare_roots
    if found.path is None:
        if attempts > 1:
            found = dataclasses.replace(found, time_s=time.perf_counter() - t0, message=(
                f"{found.message} (to any of {len(roots)} spare goal configurations, after the search's own)"))
        return q_best, found
    reached = found.path[-1]
    return reached, dataclasses.replace(found, time_s=time.perf_counter() - t0)


def _registered(planner: PathPlanner | str | None) -> PathPlanner:
    """The :class:`PathPlanner` a ``planner`` argument names."""
    if isinstance(planner, PathPlanner):
        return planner
    if planner is None:
        return PLANNERS["armswarm"]
    return path_planner(planner if planner in PLANNERS or not isinstance(planner, str) else f"ompl:{planner}")


@dataclass(frozen=True)
class _Candidates:
    """Goal configurations as a path may use them: the search's best as it is, others polished and re-checked."""

    motion: MotionChecker
    goal: Goal
    start: np.ndarray
    q_best: np.ndarray
    refine: bool

    def distance(self, q: np.ndarray) -> float:
        return float(np.linalg.norm(q - self.start))

    def finished(self, q: np.ndarray) -> np.ndarray | None:
        """The candidate as a goal configuration: the best as it is, others polished and re-checked."""
        if q is self.q_best:
            return q
        world = self.motion.world
        if self.refine:
            q, _ = polish(world, self.goal, q)
        return q if self.goal.met(*goal_errors(world.robot, self.goal, q)) else None

    def distinct(self, candidates: Iterable[np.ndarray], tried: list[np.ndarray], count: int) -> list[np.ndarray]:
        """Up to ``count`` finished candidates, none within DISTINCT_RAD of another or of ``tried``
        (polishing two members may reach the same configuration: the swarm's own best, say)."""
        out: list[np.ndarray] = []
        for q in map(self.finished, candidates):
            if q is not None and all(np.linalg.norm(q - t) > DISTINCT_RAD for t in [*tried, *out]):
                out.append(q)
                if len(out) == count:
                    break
        return out

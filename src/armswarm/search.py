"""The search stage of ``plan()``: the swarm minimises the goal objective, then the polish finishes.

Coarse to fine: the swarm (:class:`~armswarm.optim.Solver`) runs until its best cost is at most the
problem's hand-over cost; the damped-least-squares polish (:mod:`armswarm.polish`) then drives the
error far below the tolerance. When the polish cannot finish from the swarm's best (an obstacle in
the way), the next-best distinct free members are polished; when none finishes either, the swarm
goes on towards half its best cost, until its iteration budget.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .objective import GoalObjective
from .optim import OptimizeResult, Solver
from .optim.base import IterState
from .polish import goal_errors, polish, polish_runners_up
from .problem import Problem

Repair = Callable[[np.ndarray, np.random.Generator], np.ndarray]


def singularity_repair(lower: np.ndarray, upper: np.ndarray, band_rad: float) -> Repair:
    """The paper's repair: any joint within ``band_rad`` of 0 gets a new value, uniform in its
    limits outside the band. Joints whose range does not strictly contain the band are left alone."""
    active = (lower < -band_rad) & (upper > band_rad)
    width = np.where(active, upper - lower - 2 * band_rad, 0.0)

    def repair(X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        bad = (np.abs(X) < band_rad) & active
        if not bad.any():
            return X
        cols = np.nonzero(bad)[1]
        u = lower[cols] + rng.random(len(cols)) * width[cols]
        u = np.where(u > -band_rad, u + 2 * band_rad, u)  # skip over the band
        out = X.copy()
        out[bad] = u
        return out

    return repair


@dataclass
class SearchResult:
    """What the search found.

    Attributes:
        swarm: the swarm's result where it last stopped (after any resumed runs).
        q_swarm: the swarm's own answer (before the polish).
        q: the goal configuration after the polish (``q_swarm`` without one).
        polished: whether the polish changed the answer.
        found_free: whether the swarm found any collision-free configuration.
        collision_weight: the objective's collision weight (costs at or above it collide).
        best_per_iteration: the swarm's best configuration after each iteration, 0 first.
    """

    swarm: OptimizeResult
    q_swarm: np.ndarray
    q: np.ndarray
    polished: bool
    found_free: bool
    collision_weight: float
    best_per_iteration: list[np.ndarray] = field(default_factory=list)


def search_goal_configuration(problem: Problem, seed: Any) -> SearchResult:
    """Run the swarm and the polish on ``problem`` (module docstring), seeded by ``seed``."""
    settings, goal, world = problem.settings, problem.goal, problem.search
    objective = GoalObjective(world, goal, penalty=settings.penalty)
    band = problem.singularity_band_rad
    repair = singularity_repair(problem.robot.lower, problem.robot.upper, band) if band else None
    best_per_iteration: list[np.ndarray] = []
    user_callback = settings.swarm.callback
    last_seen = [-1]

    def callback(state: IterState) -> bool:
        if state.iteration == last_seen[0]:
            return False  # a resumed run starts by showing the state its predecessor ended on
        last_seen[0] = state.iteration
        best_per_iteration.append(np.array(state.x_best))
        return bool(user_callback(state)) if user_callback is not None else False

    solver = Solver(objective, problem.bounds, seed=seed, repair=repair, options=settings.swarm)
    result = solver.run(target=problem.handover, callback=callback)
    q_best = np.asarray(result.x, dtype=float)
    found_free = result.fun < objective.collision_weight
    q, polished = q_best, False
    while settings.polish and found_free:
        q, _ = polish(world, goal, q_best)
        polished = not np.array_equal(q, q_best)
        if not problem.hands_over or goal.met(*goal_errors(world.robot, goal, q)):
            break
        q_alt = polish_runners_up(world, goal, result.x, result.population, result.population_fun,
                                  objective.collision_weight)
        if q_alt is not None:
            q, polished = q_alt, True
            break
        if solver.iteration >= settings.swarm.max_iter:
            break
        result = solver.run(target=0.5 * result.fun, callback=callback)
        if np.array_equal(result.x, q_best):
            break
        q_best = np.asarray(result.x, dtype=float)
    return SearchResult(result, q_best, q, polished, bool(found_free), float(objective.collision_weight),
                        best_per_iteration)

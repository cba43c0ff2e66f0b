"""The search stage of ``plan()``: a goal configuration, under one time budget.

``strategy="auto"`` (the default) searches cheapest first:

1. a local solve (Levenberg-Marquardt on the tip Jacobian, :func:`~armswarm.refine.solve_local`)
   from the start: on easy goals this is the answer, and the one nearest the start;
2. batches of local solves from seeds, each batch advanced together
   (:func:`~armswarm.refine.solve_batch`): the start with the user's ``x0`` and the search world's
   free samples whose tips are nearest the goal (:meth:`CollisionWorld.free_samples
   <armswarm.collision.CollisionWorld.free_samples>`), then perturbations of the start and uniform
   seeds (:data:`LOCAL_SEEDS` in all). The first pass that brings some onto the goal collision-free
   wins, the preferred of them (``prefer``: nearest the start, or the most clearance);
3. rounds of the swarm on the goal's self-motion manifold (``method``'s update rule, a swarm of
   :data:`MANIFOLD_POP_SIZE`): every member is brought onto the goal by :data:`PROJECTION_STEPS`
   batched Levenberg-Marquardt steps before it is evaluated, and its cost is the penetration below a
   small clearance (:class:`~armswarm.objective.ManifoldObjective`), so colliding members still lead
   the swarm towards the free part of the manifold, where random restarts rarely land. Rounds of
   :data:`ROUND_ITERATIONS` swarm iterations alternate with :data:`ROUND_SEEDS` more uniform seeds,
   until an answer, the deadline, or the swarm's ``max_iter`` and :data:`LATE_SEEDS` are spent.

Every answer is finished by the polish (:func:`~armswarm.refine.polish`: damped least squares that
stays collision-free). A joint whose range spans a full turn (a UR5's +-2 pi) is then moved by whole
turns to the equivalent value nearest the start within its limits (:func:`~armswarm.refine.nearest_turns`:
the same placement of the arm, so the same pose and clearance), for every answer and candidate the
path may go to; the preferred answer is chosen on those values. A goal beyond the reach gets one
local solve, the closest configuration, and no search. Without an answer, the closest collision-free
configuration seen is returned.

``strategy="swarm"`` (and ``swarm_tol="tol"``, the paper's setting) runs the swarm first, coarse to
fine: the swarm runs until its best cost is at most the problem's hand-over cost; the polish then
drives the error far below the tolerance. When the polish cannot finish from the swarm's best (an
obstacle in the way), the next-best distinct free members are polished; when none finishes either,
the swarm goes on towards half its best cost, until its iteration budget.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .goal import rotation_angle
from .objective import GoalObjective, ManifoldObjective, default_collision_weight, goal_cost
from .optim import OptimizeResult, Solver
from .optim.base import IterState, as_generator
from .problem import Problem
from .refine import (
    DISTINCT_RAD,
    distinct_members,
    goal_errors,
    nearest_turns,
    polish,
    polish_runners_up,
    solve_batch,
    solve_local,
)
from .settings import MANIFOLD_POP_SIZE

Repair = Callable[[np.ndarray, np.random.Generator], np.ndarray]

# Local solves from the world's free samples nearest the goal, first.
NEAR_SEEDS = 16
# With a fast model, at most this many times NEAR_SEEDS samples are checked for the nearest free ones.
NEAR_SEED_CHECKS = 8
# Then seeds in batches of these sizes (the last one repeated), up to LOCAL_SEEDS in all, before the swarm;
# when the swarm ends without an answer, up to LATE_SEEDS more uniform seeds.
LOCAL_BATCHES = (32, 64)
LOCAL_SEEDS = 48
LATE_SEEDS = 1024
# One round of the last stage: this many swarm iterations, then this many uniform seeds.
ROUND_ITERATIONS = 100
ROUND_SEEDS = 256
# The swarm on the goal's self-motion manifold: members (MANIFOLD_POP_SIZE, from armswarm.settings), and
# the Levenberg-Marquardt steps that bring each member onto the goal before it is evaluated.
PROJECTION_STEPS = 4
# Its members' cost counts the shortfall of clearance below this, per unit of reach (2 mm on a Panda).
MANIFOLD_CLEARANCE_PER_REACH = 2e-3
# Seeds of the extra local solves a path asks for when it cannot reach the first goal configurations.
SPARE_SEEDS = 64
# A local solve has converged when its goal cost is below this fraction of the goal's tolerance cost.
CONVERGED_PER_TOL = 0.1
# Levenberg-Marquardt steps of a local solve from the start, and from any other seed.
START_STEPS, SEED_STEPS = 10, 15
# Standard deviation (rad, or length unit for prismatic joints: times the joint range) of the
# perturbations of the start among the first seeds.
START_SPREAD = 0.3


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


@dataclass(frozen=True)
class SeedSpares:
    """More goal configurations from another batch of local solves (uniform seeds drawn from ``rng``,
    converged below the goal cost ``converged``), the preferred first."""

    rng: np.random.Generator
    converged: float

    def configurations(self, problem: Problem) -> list[np.ndarray]:
        return _more_goal_configurations(problem, self.rng, self.converged)


@dataclass(frozen=True)
class MemberSpares:
    """More goal configurations from the swarm's last population: its free members farther from the goal
    (distinct from ``answer`` and ``others``, the answers already offered), at their nearest turns."""

    answer: np.ndarray
    population: np.ndarray
    population_cost: np.ndarray
    collision_weight: float
    others: list[np.ndarray]

    def configurations(self, problem: Problem) -> list[np.ndarray]:
        free = np.nextafter(self.collision_weight, 0)
        return [_nearest_turns(problem, m) for m in distinct_members(self.answer, self.population,
                                                                     self.population_cost, free)
                if all(np.linalg.norm(m - o) > DISTINCT_RAD for o in self.others)]


@dataclass(frozen=True)
class SearchResult:
    """What the search found.

    Attributes:
        q: the goal configuration (after the polish); when nothing met the goal, the closest
            collision-free configuration found, else the closest configuration.
        found_by: ``"start"`` (the local solve from the start), ``"seeds"`` (a local solve from
            another seed), ``"swarm"``, or ``""`` (nothing met the goal collision-free).
        found_free: whether any collision-free configuration was found.
        polished: whether the polish changed the answer.
        collision_weight: the swarm objective's collision weight (costs at or above it collide).
        swarm: the swarm's result where it last stopped, when the swarm ran.
        q_swarm: the swarm's own answer (before the polish), when the swarm ran.
        local_solves: local solves run (from the start and from seeds).
        iterations: swarm iterations run (over every round of the swarm; 0 without one).
        evaluations: configurations evaluated: local-solver steps, collision checks and the swarm's.
        stopped_by_budget: the time budget ended the search.
        best_per_iteration: the swarm's best configuration after each iteration, 0 first.
        others: other goal configurations the search found (unpolished), for the path to choose from.
        spares: where more candidates (collision-free, farther from the goal) come from when a path needs
            them (:meth:`more_configurations`), or None.
    """

    q: np.ndarray
    found_by: str
    found_free: bool
    polished: bool
    collision_weight: float
    swarm: OptimizeResult | None = None
    q_swarm: np.ndarray | None = None
    local_solves: int = 0
    iterations: int = 0
    evaluations: int = 0
    stopped_by_budget: bool = False
    best_per_iteration: list[np.ndarray] = field(default_factory=list)
    others: list[np.ndarray] = field(default_factory=list)
    spares: SeedSpares | MemberSpares | None = field(default=None, repr=False)

    def more_configurations(self, problem: Problem) -> list[np.ndarray]:
        """More free goal configurations for a path that cannot reach the first ones (built now: only a
        path that needs them pays for them); none without :attr:`spares`."""
        return [] if self.spares is None else self.spares.configurations(problem)


def search_goal_configuration(problem: Problem, seed: Any) -> SearchResult:
    """Run the search of ``problem`` (module docstring), seeded by ``seed``. The time budget starts
    once the compiled kernels are loaded (:func:`load_kernels`)."""
    budget = problem.settings.time_budget_s
    if budget is not None:
        load_kernels(problem)
    deadline = math.inf if budget is None else time.perf_counter() + budget
    if problem.settings.local_first:
        return _local_first(problem, as_generator(seed), deadline)
    return _swarm_first(problem, seed, deadline)


_WARM: set[tuple[bool, bool]] = set()


def load_kernels(problem: Problem) -> None:
    """Call, once per process (and kind of world and goal), each compiled kernel the search calls, on
    the start alone: numba loads a kernel from its cache on its first call in a process (about half a
    second for all of them), which would otherwise be taken from the first plan's time budget (a first
    plan in a fresh process or worker would run out of time where the second does not). Nothing it
    computes is kept."""
    world, goal = problem.search, problem.goal
    key = (world.fast is not None, goal.is_pose)
    if key in _WARM:
        return
    q = problem.start[None]
    solve_local(world.robot, goal, problem.start, max_steps=1)
    solve_batch(world.robot, goal, q, max_steps=1, accept=lambda X: None, world=world)
    world.in_collision_fast_first(q)
    world.collides(problem.start)
    if world.fast is not None:
        world.proven_free(q)
        ManifoldObjective(world, goal, MANIFOLD_CLEARANCE_PER_REACH * world.robot.reach)(q)
    _WARM.add(key)


def _collision_weight(problem: Problem) -> float:
    return default_collision_weight(problem.search, problem.goal)


@dataclass
class _Tally:
    """What the local stage has done so far."""

    solves: int = 0
    evaluations: int = 0
    iterations: int = 0  # swarm iterations, over every round
    closest: tuple[np.ndarray, float] | None = None  # the configuration nearest the goal (maybe colliding)
    closest_free: tuple[np.ndarray, float] | None = None  # the collision-free one nearest the goal

    def saw(self, X: np.ndarray, costs: np.ndarray, steps: int) -> None:
        self.solves += len(X)
        self.evaluations += len(X) * steps
        best = int(np.argmin(costs))
        if self.closest is None or costs[best] < self.closest[1]:
            self.closest = (np.array(X[best]), float(costs[best]))


def _local_first(problem: Problem, rng: np.random.Generator, deadline: float) -> SearchResult:
    """Local solves from the start, then from batches of seeds, then the swarm (module docstring)."""
    goal, world = problem.goal, problem.search
    robot = world.robot
    converged = CONVERGED_PER_TOL * goal.swarm_target
    tally = _Tally()
    q, cost, steps = solve_local(robot, goal, problem.start, target=converged, max_steps=START_STEPS)
    tally.saw(q[None], np.array([cost]), steps)
    tally.evaluations += 1
    if cost <= converged and not world.collides(q):
        return _finish(problem, q, "start", tally, rng, converged)
    if problem.beyond_reach:  # no configuration can do better than the stretched arm a local solve finds
        q = nearest_turns(robot, q, problem.start)
        return SearchResult(q, "", not world.collides(q), False, _collision_weight(problem), local_solves=1,
                            evaluations=tally.evaluations)
    nearest = _nearest_free_samples(problem, NEAR_SEEDS)  # the local solves' first seeds and the swarm's
    if len(nearest):
        tally.closest_free = (nearest[0], float(goal_cost(world, goal, nearest[:1])[0]))
    for seeds in _seed_batches(problem, rng, nearest):
        if time.perf_counter() > deadline:
            break
        found = _solve_seeds(problem, seeds, converged, tally, rng)
        if found is not None:
            return found
    # rounds of the swarm on the manifold and of more uniform seeds, until an answer, the deadline,
    # or both budgets (the swarm's max_iter in all, LATE_SEEDS) are spent
    iterations_left, batches_left = problem.settings.swarm.max_iter, LATE_SEEDS // LOCAL_BATCHES[-1]
    found = None
    while time.perf_counter() <= deadline and (iterations_left > 0 or batches_left > 0):
        if iterations_left > 0:
            found = _swarm_on_manifold(problem, rng, deadline, converged, tally, min(ROUND_ITERATIONS, iterations_left),
                                       nearest)
            if found.found_by:
                return found
            iterations_left -= max(found.swarm.n_iter, 1)
        for _ in range(min(batches_left, ROUND_SEEDS // LOCAL_BATCHES[-1])):
            if time.perf_counter() > deadline:
                break
            batches_left -= 1
            seeds = rng.uniform(robot.lower, robot.upper, size=(LOCAL_BATCHES[-1], robot.nq))
            late = _solve_seeds(problem, seeds, converged, tally, rng)
            if late is not None:
                swarm = {} if found is None else {"swarm": found.swarm, "best_per_iteration": found.best_per_iteration}
                return dataclasses.replace(late, iterations=tally.iterations, **swarm)
    if found is None:  # out of time before the swarm ran: the closest configurations seen
        found = _unfinished(problem, tally, None, [], out_of_time=True)
    return dataclasses.replace(found, stopped_by_budget=found.stopped_by_budget or time.perf_counter() > deadline,
                               local_solves=tally.solves, evaluations=tally.evaluations, iterations=tally.iterations)


def _seed_batches(problem: Problem, rng: np.random.Generator, nearest: np.ndarray):
    """The local solves' seeds, batch by batch: the user's ``x0`` and ``nearest`` (the world's free
    samples whose tips are nearest the goal); perturbations of the start and uniform seeds; then
    uniform seeds, up to :data:`LOCAL_SEEDS` in all."""
    robot = problem.search.robot
    user = np.empty((0, robot.nq)) if problem.settings.swarm.x0 is None else np.atleast_2d(problem.settings.swarm.x0)
    yield np.concatenate([user, nearest])
    span = np.minimum(robot.upper - robot.lower, 1.0)
    size = LOCAL_BATCHES[0]
    near_start = problem.start + rng.normal(size=(size // 4, robot.nq)) * START_SPREAD * span
    yield np.concatenate([near_start, rng.uniform(robot.lower, robot.upper, size=(size - len(near_start), robot.nq))])
    tried = size
    for k in itertools.count(1):
        size = LOCAL_BATCHES[min(k, len(LOCAL_BATCHES) - 1)]
        if tried + size > LOCAL_SEEDS:
            return
        tried += size
        yield rng.uniform(robot.lower, robot.upper, size=(size, robot.nq))


def _nearest_free_samples(problem: Problem, count: int) -> np.ndarray:
    """The ``count`` free samples of the search world (``robot.uniform_samples``) whose tips are nearest
    the goal (goal cost). With a fast model, the samples are checked nearest first on it, a few batches
    at most, each sample once per world (``world.samples_proven_free``; a sample it cannot prove free is
    skipped: seeds need not be complete); else all of them on the exact geometry, once per world
    (``world.free_samples``)."""
    goal, world = problem.goal, problem.search
    fast = world.fast
    samples, poses = world.robot.uniform_samples if fast is not None else world.free_samples()
    if not len(samples):
        return np.empty((0, problem.robot.nq))
    distance = goal.position_errors(poses[:, :3, 3])
    if goal.is_pose:
        distance = goal.cost(distance, rotation_angle(goal.rotation, poses[:, :3, :3]))
    order = np.lexsort((np.arange(len(distance)), distance))  # ties by index: the same on every machine
    if fast is None:
        return samples[order[:count]]
    found: list[np.ndarray] = []
    for start in range(0, min(len(order), NEAR_SEED_CHECKS * count), 2 * count):
        batch = order[start:start + 2 * count]
        found.extend(samples[batch[world.samples_proven_free(batch)]])
        if len(found) >= count:
            break
    return np.array(found[:count]).reshape(-1, problem.robot.nq)


def _solve_seeds(problem: Problem, seeds: np.ndarray, converged: float, tally: _Tally,
                 rng: np.random.Generator) -> SearchResult | None:
    """Local solves from ``seeds``; the first pass that brings some to the goal collision-free wins
    (the preferred of them), finished by the polish."""
    if not len(seeds):
        return None
    world = problem.search
    free_found: list[np.ndarray] = []
    checked = [0]

    def accept(X: np.ndarray) -> int | None:
        checked[0] += len(X)
        free = np.flatnonzero(~world.in_collision_fast_first(X))
        if not len(free):
            return None
        order = _preferred_order(problem, X[free])
        free_found.extend(X[free[order[1:]]])
        return int(free[order[0]])

    X, costs, pick = solve_batch(world.robot, problem.goal, seeds, target=converged, max_steps=SEED_STEPS,
                                 accept=accept, world=world)
    tally.saw(X, costs, SEED_STEPS)
    tally.evaluations += checked[0]
    if pick is None:
        return None
    return _finish(problem, X[pick], "seeds", tally, rng, converged,
                   others=[_nearest_turns(problem, q) for q in free_found])


def _swarm_on_manifold(problem: Problem, rng: np.random.Generator, deadline: float, converged: float,
                       tally: _Tally, max_iter: int, nearest: np.ndarray) -> SearchResult:
    """The swarm (``method``) over the goal's self-motion manifold (module docstring): every member
    it is about to evaluate is first brought onto the goal by :data:`PROJECTION_STEPS` batched
    Levenberg-Marquardt steps (and kept there), and its cost is the penetration below a small
    clearance (:class:`~armswarm.objective.ManifoldObjective`), so colliding members still lead the
    swarm towards the free part. The first member on the goal and collision-free wins. Stops at
    ``deadline`` or after the swarm's ``max_iter``."""
    settings, goal, world = problem.settings, problem.goal, problem.search
    robot = world.robot
    objective = ManifoldObjective(world, goal, MANIFOLD_CLEARANCE_PER_REACH * robot.reach)
    band = problem.singularity_band_rad
    paper_repair = singularity_repair(robot.lower, robot.upper, band) if band else None

    def onto_goal(X: np.ndarray, gen: np.random.Generator) -> np.ndarray:
        if paper_repair is not None:
            X = paper_repair(X, gen)
        return solve_batch(robot, goal, X, target=converged, max_steps=PROJECTION_STEPS)[0]

    best_per_iteration: list[np.ndarray] = []
    winner: list[np.ndarray] = []
    out_of_time = [False]
    user_callback = settings.swarm.callback

    def callback(state: IterState) -> bool:
        best_per_iteration.append(np.array(state.x_best))
        on_goal = np.flatnonzero(goal_cost(world, goal, state.X) <= converged)
        if len(on_goal):
            free = on_goal[~world.in_collision_fast_first(state.X[on_goal])]
            if len(free):
                winner.append(np.array(state.X[free[_preferred_order(problem, state.X[free])[0]]]))
                return True
        if time.perf_counter() > deadline:
            out_of_time[0] = True
            return True
        return bool(user_callback(state)) if user_callback is not None else False

    size = min(settings.swarm.pop_size, MANIFOLD_POP_SIZE)
    x0 = nearest[: size // 2]  # free and near the goal: a good start for the swarm
    options = settings.swarm.replace(pop_size=size, n_elites=min(settings.swarm.n_elites, (size - 1) // 2),
                                     x0=x0 if len(x0) else None)
    solver = Solver(objective, problem.bounds, seed=rng, repair=onto_goal, options=options)
    result = solver.run(max_iter, target=-math.inf, callback=callback)
    tally.evaluations += int(result.n_evals) * (PROJECTION_STEPS + 1)
    tally.solves += int(result.n_evals)
    tally.iterations += result.n_iter
    if winner:
        return _finish(problem, winner[0], "swarm", tally, rng, converged, swarm=result, q_swarm=winner[0],
                       best_per_iteration=best_per_iteration, iterations=tally.iterations)
    return _unfinished(problem, tally, result, best_per_iteration, out_of_time[0])


def _unfinished(problem: Problem, tally: _Tally, result: OptimizeResult | None, best_per_iteration: list[np.ndarray],
                out_of_time: bool) -> SearchResult:
    """No free configuration on the goal: the closest collision-free configuration seen (polished as
    near as it gets), else the configuration nearest the goal."""
    world, goal = problem.search, problem.goal
    if tally.closest_free is not None:
        q = tally.closest_free[0]
        q = _nearest_turns(problem, polish(world, goal, q)[0] if problem.settings.polish else q)
    else:
        q = tally.closest[0] if tally.closest is not None else problem.start
        q = nearest_turns(world.robot, q, problem.start)
    return SearchResult(q, "", tally.closest_free is not None, False, _collision_weight(problem), swarm=result,
                        q_swarm=None if result is None else np.asarray(result.x), local_solves=tally.solves,
                        iterations=tally.iterations, evaluations=tally.evaluations, stopped_by_budget=out_of_time,
                        best_per_iteration=best_per_iteration)


def _more_goal_configurations(problem: Problem, rng: np.random.Generator, converged: float) -> list[np.ndarray]:
    """Collision-free goal configurations from another batch of local solves (uniform seeds), the
    preferred first: candidates for a path when the first goal configurations cannot be reached."""
    robot, world = problem.search.robot, problem.search
    X, costs, _ = solve_batch(robot, problem.goal, rng.uniform(robot.lower, robot.upper, size=(SPARE_SEEDS, robot.nq)),
                              target=converged, max_steps=SEED_STEPS)
    on_goal = X[costs <= converged]
    free = on_goal[~world.in_collision_fast_first(on_goal)] if len(on_goal) else on_goal
    return [_nearest_turns(problem, q) for q in free[_preferred_order(problem, free)]] if len(free) else []


def _preferred_order(problem: Problem, free: np.ndarray) -> np.ndarray:
    """Indices of collision-free goal configurations, the preferred first: nearest the start (each at the
    equivalent of its full-turn joints nearest the start, :func:`~armswarm.refine.nearest_turns`), or the
    most clearance (``prefer``)."""
    if len(free) == 1:
        return np.zeros(1, dtype=np.intp)
    if problem.settings.prefer == "clearance":
        return np.argsort(-problem.search.clearance(free), kind="stable")
    near = nearest_turns(problem.search.robot, free, problem.start)
    return np.argsort(np.linalg.norm(near - problem.start, axis=1), kind="stable")


def _nearest_turns(problem: Problem, q: np.ndarray) -> np.ndarray:
    """``q`` with its full-turn joints at the equivalent values nearest the start within the limits
    (:func:`~armswarm.refine.nearest_turns`), kept only when it is free there too (the same placement:
    it is, unless rounding moves a contact)."""
    near = nearest_turns(problem.search.robot, q, problem.start)
    if np.array_equal(near, q) or problem.search.collides(near):
        return q
    return near


def _finish(problem: Problem, q: np.ndarray, found_by: str, tally: _Tally, rng: np.random.Generator,
            converged: float, **more: Any) -> SearchResult:
    """A collision-free configuration on the goal, polished (it stays free); should a path find no way
    to it, more goal configurations come from another batch of local solves (``spares``). ``more``:
    other fields of the :class:`SearchResult`."""
    q_fine = polish(problem.search, problem.goal, q)[0] if problem.settings.polish else q
    polished = not np.array_equal(q_fine, q)
    return SearchResult(_nearest_turns(problem, q_fine), found_by, True, polished, _collision_weight(problem),
                        **{"local_solves": tally.solves, "evaluations": tally.evaluations, **more},
                        spares=SeedSpares(rng, converged))


def _swarm_first(problem: Problem, seed: Any, deadline: float) -> SearchResult:
    """The swarm, then the polish, coarse to fine (module docstring), until ``deadline``."""
    settings, goal, world = problem.settings, problem.goal, problem.search
    objective = GoalObjective(world, goal, penalty=settings.penalty)
    band = problem.singularity_band_rad
    repair = singularity_repair(problem.robot.lower, problem.robot.upper, band) if band else None
    best_per_iteration: list[np.ndarray] = []
    user_callback = settings.swarm.callback
    last_seen = [-1]
    out_of_time = [False]

    def callback(state: IterState) -> bool:
        if state.iteration == last_seen[0]:
            return False  # a resumed run starts by showing the state its predecessor ended on
        last_seen[0] = state.iteration
        best_per_iteration.append(np.array(state.x_best))
        if time.perf_counter() > deadline:
            out_of_time[0] = True
            return True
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
        if solver.iteration >= settings.swarm.max_iter or out_of_time[0]:
            break
        result = solver.run(target=0.5 * result.fun, callback=callback)
        if np.array_equal(result.x, q_best):
            break
        q_best = np.asarray(result.x, dtype=float)
    met = found_free and goal.met(*goal_errors(world.robot, goal, q))
    goal_cost = max(problem.handover, goal.swarm_target)
    others = distinct_members(q, result.population, result.population_fun, goal_cost)
    spares = MemberSpares(q, result.population, result.population_fun, float(objective.collision_weight), others)
    if found_free:
        q, others = _nearest_turns(problem, q), [_nearest_turns(problem, o) for o in others]
    else:
        q = nearest_turns(world.robot, q, problem.start)

    return SearchResult(q, "swarm" if met else "", bool(found_free), polished, float(objective.collision_weight),
                        swarm=result, q_swarm=q_best, iterations=int(result.n_iter), evaluations=int(result.n_evals),
                        stopped_by_budget=out_of_time[0],
                        best_per_iteration=best_per_iteration, others=others, spares=spares)

"""`plan()`: a collision-free goal configuration for a robot among obstacles, verified, with its reason.

The swarm minimises the goal objective (:mod:`armswarm.objective`); an optional damped-least-squares
polish then drives the tip error far below the tolerance without leaving free space; finally the
answer is re-checked independently (tip error recomputed by forward kinematics, collision by
``Robot.in_collision``, joint limits) before ``success`` is reported.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from typing import Any

import eigenpy
import numpy as np

from .errors import InvalidInputError, UnknownChoiceError
from .goal import Goal, default_tol  # noqa: F401 - default_tol is part of this module's API
from .objective import GoalObjective
from .optim import METHODS, Solver
from .optim.base import as_generator
from .path import (
    RESOLUTION_PER_REACH,
    PathResult,
    Trajectory,
    certify_path,
    joint_limits_for_timing,
    plan_path,
    segment_free,
    straight_path,
    sweep_radii,
)
from .robot import Robot
from .scene import ObstacleLike, Scene, as_scene

# The seed paper's singularity band (sect. 3): a joint inside (-2.5 deg, 2.5 deg) is re-randomised.
PAPER_SINGULARITY_BAND_DEG = 2.5
# The polish aims this far below the reach (the 1e-6 of the arm's reach).
POLISH_TOL_PER_REACH = 1e-9
# swarm_tol="auto": the swarm hands over to the polish at this goal cost per unit of reach
# (5 for the paper's arm, 0.11 m for a Panda), never below the tolerances themselves.
HANDOVER_PER_REACH = 0.1
SWARM_TOL_MODES = ("auto", "tol")
# RRT-Connect tries at most this many of the swarm's distinct goal configurations, nearest first.
RRT_GOAL_ATTEMPTS = 3

STATUSES = ("converged", "max_iter", "unreachable", "infeasible", "no_path")


@dataclass
class Plan:
    """The outcome of :func:`plan`; ``success`` only after an independent re-check.

    Attributes:
        success: error <= tol, the goal configuration is collision-free and within limits, and (with
            ``path=True``) the whole path to it is certified collision-free.
        status: ``"converged"``, ``"max_iter"``, ``"unreachable"``, ``"infeasible"`` or ``"no_path"``.
        message: one human sentence saying what happened.
        q: (nq,) the goal configuration (the best found, also when not successful).
        error: tip distance to the goal at ``q`` (the robot's length unit).
        rotation_error, goal_rotation, rot_tol: for pose goals, the orientation error at ``q``
            (rad), the goal orientation (3, 3) and its tolerance (0 / None for position goals).
        clearance: minimum signed distance of ``q`` to obstacles and itself (negative = penetration),
            on the search geometry: for mesh robots searched on convex hulls, a lower bound of the
            exact distance (``robot.clearance(plan.q, plan.scene)`` gives the exact one).
        iterations: the swarm's loop count: iterations until its best cost met ``swarm_tol`` (with
            ``swarm_tol="tol"`` the paper's: until the tolerance was met).
        evaluations: objective evaluations by the swarm (configurations).
        time_s: wall time of the whole plan (swarm, polish, checks) in seconds.
        history: (iterations + 1,) best cost per iteration.
        swarm_error, swarm_time_s: error and time when the swarm stopped, before the polish
            (with ``swarm_tol="tol"`` the paper's "average error" and "converging time").
        swarm_q: the swarm's own answer, before the polish; swarm_success: whether it alone met
            the tolerance collision-free (the paper's success).
        polished: whether the polish changed ``q``.
        path: (K, nq) waypoints from ``start`` to ``q``, every straight segment certified
            collision-free (None when no goal configuration or no path was found, or path=False).
        trajectory: the path timed within the joint velocity/acceleration limits (``.t``, ``.q``,
            ``.qd``, ``.sample(dt)``); path_info: how the path was found, its lengths and time.
        swarm_best: the swarm's best configuration after each iteration, 0 first (the HTML ghosts).
    """

    success: bool
    status: str
    message: str
    q: np.ndarray
    error: float
    clearance: float
    iterations: int
    evaluations: int
    time_s: float
    history: np.ndarray
    method: str
    goal: np.ndarray
    tol: float
    start: np.ndarray
    swarm_error: float
    swarm_time_s: float
    polished: bool
    swarm_q: np.ndarray | None = None
    swarm_success: bool = False
    rotation_error: float = 0.0
    goal_rotation: np.ndarray | None = None
    rot_tol: float | None = None
    seed: Any = None
    robot: Robot | None = field(default=None, repr=False)
    scene: Scene | None = field(default=None, repr=False)
    swarm_population: np.ndarray | None = field(default=None, repr=False)
    swarm_population_cost: np.ndarray | None = field(default=None, repr=False)
    path: np.ndarray | None = field(default=None, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    path_info: PathResult | None = field(default=None, repr=False)
    swarm_best: list[np.ndarray] | None = field(default=None, repr=False)

    def save_html(self, path: str | Path, *, swarm: bool = True) -> Path:
        """Write one self-contained HTML animation of this plan (:func:`armswarm.viz.save_plan_html`).

        ``swarm=True`` adds faint ghost arms of the swarm's best configuration per iteration.
        """
        from .viz import save_plan_html

        return save_plan_html(self, path, swarm=swarm)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (lists and plain numbers)."""
        return {
            "success": self.success, "status": self.status, "message": self.message,
            "q": self.q.tolist(), "error": self.error, "clearance": _finite_or_none(self.clearance),
            "iterations": self.iterations, "evaluations": self.evaluations, "time_s": self.time_s,
            "swarm_error": self.swarm_error, "swarm_time_s": self.swarm_time_s, "polished": self.polished,
            "swarm_success": self.swarm_success, "rotation_error": self.rotation_error,
            "goal_rotation": None if self.goal_rotation is None else self.goal_rotation.tolist(),
            "method": self.method, "goal": self.goal.tolist(), "tol": self.tol, "start": self.start.tolist(),
            "seed": self.seed if isinstance(self.seed, (int, type(None))) else str(self.seed),
            "path": None if self.path is None else self.path.tolist(),
            "path_method": None if self.path_info is None else self.path_info.method,
            "duration_s": None if self.trajectory is None else self.trajectory.duration,
            "robot": None if self.robot is None else self.robot.name,
            "scene": None if self.scene is None else self.scene.name,
        }

    def summary(self) -> str:
        """A few readable lines for a terminal."""
        deg = np.degrees(self.q)
        robot = self.robot.name if self.robot is not None else "robot"
        scene = (self.scene.name or f"{len(self.scene)} obstacles") if self.scene is not None else ""
        lines = [
            f"{'SUCCESS' if self.success else 'FAILED'} [{self.status}] {self.message}",
            f"  robot {robot}, scene {scene}, method {self.method}, seed {self.seed}",
            f"  goal {np.array2string(self.goal, precision=4)}   tol {self.tol:.4g}",
            f"  error {self.error:.3e} (swarm {self.swarm_error:.4g}, "
            f"then {'polished' if self.polished else 'no polish'})"
            f"   clearance {self.clearance:.4g}",
            f"  iterations {self.iterations}   evaluations {self.evaluations}"
            f"   time {self.time_s * 1e3:.2f} ms (swarm {self.swarm_time_s * 1e3:.2f} ms)",
            f"  q [deg] {np.array2string(deg, precision=2, suppress_small=True)}",
        ]
        if self.path_info is not None:
            info = self.path_info
            timed = f", {self.trajectory.duration:.2f} s at the joint limits" if self.trajectory is not None else ""
            lines.append(f"  path {info.method}: {info.message}{timed}")
        return "\n".join(lines)


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def parse_start(robot: Robot, start: Any) -> np.ndarray:
    """``start`` as (nq,) inside the limits; None is the zero configuration clipped to the limits."""
    if start is None:
        return np.clip(np.zeros(robot.nq), robot.lower, robot.upper)
    arr = np.asarray(start, dtype=float)
    if arr.shape != (robot.nq,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"start must be {robot.nq} finite joint values for {robot.name!r}, got {start!r}")
    outside = np.flatnonzero((arr < robot.lower) | (arr > robot.upper))
    if len(outside):
        details = ", ".join(f"{robot.joint_names[i]}={arr[i]:.4g} not in [{robot.lower[i]:.4g}, {robot.upper[i]:.4g}]"
                            for i in outside)
        raise InvalidInputError(f"start is outside the joint limits: {details}")
    return arr


def singularity_repair(robot: Robot, band_rad: float):
    """The paper's repair: any joint within ``band_rad`` of 0 gets a new value, uniform in its
    limits outside the band. Joints whose range does not strictly contain the band are left alone."""
    lo, hi = robot.lower, robot.upper
    active = (lo < -band_rad) & (hi > band_rad)
    width = np.where(active, hi - lo - 2 * band_rad, 0.0)

    def repair(X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        bad = (np.abs(X) < band_rad) & active
        if not bad.any():
            return X
        cols = np.nonzero(bad)[1]
        u = lo[cols] + rng.random(len(cols)) * width[cols]
        u = np.where(u > -band_rad, u + 2 * band_rad, u)  # skip over the band
        out = X.copy()
        out[bad] = u
        return out

    return repair


def polish_configuration(robot: Robot, q: np.ndarray, goal: Goal | np.ndarray, scene: Scene, *,
                         target: float | None = None, max_steps: int = 60,
                         self_collision: bool = True) -> tuple[np.ndarray, float]:
    """Damped least squares on the tip Jacobian (position, or weighted pose), inside limits and free space.

    A step is taken only when it lowers the goal cost and the new configuration is collision-free
    (otherwise the damping grows, Levenberg-Marquardt style), so the result is never worse and
    never colliding when ``q`` was free. ``goal`` is a :class:`~armswarm.goal.Goal` or a (3,)
    position; it stops below ``target`` (cost units), by default 1e-9 of the reach.
    Returns (q, cost).
    """
    if not isinstance(goal, Goal):
        goal = Goal(np.asarray(goal, dtype=float), None, POLISH_TOL_PER_REACH * robot.reach, 1.0, 1.0)
    target = POLISH_TOL_PER_REACH * robot.reach if target is None else target
    q = robot.clip(q)  # validated once; the loop below uses the unchecked single-configuration calls
    lower, upper = robot.lower, robot.upper
    query = robot.point_query(scene, self_collision=self_collision)
    rotation, position, tip_jacobian = query.pose_jacobian(q)
    residual = goal.residual_at(rotation, position)
    cost = math.sqrt(float(residual @ residual))
    damping = 1e-3 * robot.reach
    min_damping, max_damping = 1e-9 * robot.reach, 1e3 * robot.reach
    for _ in range(max_steps):
        if cost <= target:
            break
        J = goal.jacobian_rows(tip_jacobian)
        q_try = q + _dls_step(J, residual, damping)
        q_new = np.minimum(np.maximum(q_try, lower), upper)
        blocked = q_new != q_try
        if blocked.any():
            # a joint limit stops part of the step: redo it without those joints (clipping alone
            # turns the quadratic convergence into a slow linear one along the limit)
            J = J.copy()
            J[:, blocked] = 0.0
            q_new = np.minimum(np.maximum(q + _dls_step(J, residual, damping), lower), upper)
        rotation, position, jacobian_new = query.pose_jacobian(q_new)
        new_residual = goal.residual_at(rotation, position)
        new_cost = math.sqrt(float(new_residual @ new_residual))
        if new_cost < cost and not query.collides(q_new):
            q, residual, cost, tip_jacobian = q_new, new_residual, new_cost, jacobian_new
            damping = max(damping * 0.3, min_damping)
        else:
            damping *= 10.0
            if damping > max_damping:
                break
    return q, cost


def _dls_step(J: np.ndarray, residual: np.ndarray, damping: float) -> np.ndarray:
    """The damped least-squares step J^T (J J^T + damping^2 I)^-1 residual."""
    A = J @ J.T
    A.flat[::len(A) + 1] += damping * damping
    return J.T @ eigenpy.LDLT(A).solve(residual)  # LDLT of the small SPD matrix: 4x quicker than numpy's solve


def _infeasible_up_front(robot: Robot, scene: Scene, goal: Goal, q: np.ndarray, method: str,
                         seed: Any, started: float, message: str) -> Plan:
    """A failed plan decided before any search (the start configuration is returned as q)."""
    error, rotation_error = goal.errors(robot, q)
    return Plan(success=False, status="infeasible", message=message, q=q.copy(), error=error,
                clearance=float(robot.clearance(q, scene)), iterations=0, evaluations=0,
                time_s=time.perf_counter() - started, history=np.empty(0), method=method, goal=goal.position,
                tol=goal.tol, start=q, swarm_error=error, swarm_time_s=0.0, polished=False,
                rotation_error=rotation_error, goal_rotation=goal.rotation, rot_tol=goal.rot_tol,
                seed=seed, robot=robot, scene=scene)


SEARCH_GEOMETRIES = ("auto", "exact", "convex")


def search_robot(robot: Robot, search_geometry: str) -> Robot:
    """The robot the swarm and the path planner check against: the exact one, or its convex hulls.

    ``"auto"`` takes hulls when the collision geometry has meshes. Hulls contain the meshes, so
    every free answer with hulls is free with the meshes too; the final check uses the exact robot.
    """
    if search_geometry not in SEARCH_GEOMETRIES:
        raise UnknownChoiceError("search_geometry", search_geometry, SEARCH_GEOMETRIES)
    if search_geometry == "exact" or (search_geometry == "auto" and not robot.has_meshes):
        return robot
    cached = getattr(robot, "_hull_robot", None)
    if cached is None:
        cached = robot.with_convex_hulls()
        robot._hull_robot = cached  # built once per robot: qhull on every mesh is not free
    return cached


def plan(
    robot: Robot,
    goal: Any,
    obstacles: ObstacleLike = (),
    *,
    method: str = "pso-c",
    start: Any = None,
    tol: float | None = None,
    rot_tol: float | None = None,
    seed: int | np.random.Generator | None = None,
    penalty: str = "paper",
    polish: bool = True,
    singularity_band_deg: float | None = None,
    self_collision: bool = True,
    search_geometry: str = "auto",
    swarm_tol: float | str | None = "auto",
    path: bool = True,
    path_max_iter: int = 3000,
    path_time_budget_s: float = 20.0,
    **optimizer_options: Any,
) -> Plan:
    """Find a collision-free configuration that puts the robot's tip on ``goal``.

    Args:
        robot: the arm.
        goal: tip position (x, y) (z = 0) or (x, y, z), or a pose (4x4 matrix or ``pin.SE3``), in
            the world frame and the robot's units (:mod:`armswarm.goal`).
        obstacles: a :class:`Scene`, one obstacle, or a list of obstacles.
        method: ``"de"``, ``"pso-w"``, ``"pso-c"``, ``"qpso-w"`` or ``"qpso-c"``.
        start: (nq,) start configuration, inside the limits and collision-free; default zeros
            clipped to the limits. The path starts here.
        tol: position tolerance; default ``reach / 500`` (0.1 for the paper's arm).
        rot_tol: orientation tolerance of a pose goal (rad, default 0.01).
        seed: int or ``np.random.Generator``; the same seed gives the same plan.
        penalty: ``"paper"`` (Eq. 2: error + collision weight) or ``"clearance"`` (smooth).
        polish: refine the swarm's answer by damped least squares (never worse, never colliding).
        singularity_band_deg: re-randomise joints within this many degrees of 0 after each move
            (the paper's 2.5 deg); None = the paper's band for planar arms, off otherwise; 0 = off.
        self_collision: also check non-adjacent links against each other.
        search_geometry: ``"auto"`` (convex hulls of mesh links for the search, the default),
            ``"exact"`` or ``"convex"``; the answer is always verified on the exact geometry.
        swarm_tol: goal cost at which the swarm hands over to the polish (coarse-to-fine):
            ``"auto"`` (default) ``reach / 10`` (:data:`HANDOVER_PER_REACH`), or the tolerances
            when ``polish=False``; ``"tol"`` (or None) the tolerances themselves (the paper's
            setting: the swarm alone meets the goal); or a number. When the polish cannot finish
            from the swarm's best, the next-best distinct free members are polished, then the swarm
            goes on towards half its best cost, until ``max_iter``.
        path: also plan a certified collision-free path start -> goal configuration and time it
            (:mod:`armswarm.path`); ``success`` then requires the path. False: goal configuration only.
        path_max_iter, path_time_budget_s: RRT-Connect's budget when no straight segment is free:
            iterations (seeded, so repeatable) and a wall-time safety net that only cuts in on
            a very slow machine (then the result depends on timing).
        **optimizer_options: passed to :func:`armswarm.optim.minimize` (pop_size, max_iter,
            restart_after, n_elites, params, init, ...); defaults are the paper's.

    Returns:
        A :class:`Plan`. An unreachable or infeasible goal is a failed plan with its ``status``,
        not an exception; bad input raises :class:`~armswarm.InvalidInputError`.
    """
    started = time.perf_counter()
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"robot must be an armswarm.Robot, got {type(robot).__name__}")
    if method not in METHODS:
        raise UnknownChoiceError("method", method, METHODS)
    target = Goal.parse(robot, goal, tol, rot_tol)
    scene = as_scene(obstacles)
    q_start = parse_start(robot, start)
    searcher = search_robot(robot, search_geometry)
    for what, point in (("base", robot.base_position), ("goal", target.position)):
        inside = scene.obstacles_containing(point)
        if inside:
            return _infeasible_up_front(robot, scene, target, q_start, method, seed, started,
                                        f"the {what} lies inside {', '.join(inside)}, so no collision-free "
                                        "configuration can reach the goal")
    if robot.in_collision(q_start, scene, self_collision=self_collision):
        pairs = ", ".join(f"{a} with {b}" for a, b in robot.colliding_pairs(q_start, scene))
        raise InvalidInputError(f"start configuration is in collision: {pairs}")
    band = PAPER_SINGULARITY_BAND_DEG if singularity_band_deg is None and robot.is_planar else singularity_band_deg
    repair = singularity_repair(robot, math.radians(band)) if band else None
    if "repair" in optimizer_options:
        raise InvalidInputError("repair is set by plan() (singularity_band_deg); pass singularity_band_deg instead")
    swarm_stop = handover_cost(robot, target, swarm_tol, polish)
    coarse = swarm_stop > target.swarm_target

    objective = GoalObjective(searcher, target.position, scene, penalty=penalty, self_collision=self_collision,
                              goal_rotation=target.rotation, rotation_weight=target.rotation_weight)
    distance_to_goal = float(np.linalg.norm(target.position - robot.base_position))
    unreachable = distance_to_goal > robot.reach

    options = dict(optimizer_options)
    max_iter, user_callback = options.pop("max_iter", 500), options.pop("callback", None)
    swarm_best: list[np.ndarray] = []
    last_seen = [-1]

    def callback(state) -> bool:
        if state.iteration == last_seen[0]:
            return False  # a resumed run starts by showing the state its predecessor ended on
        last_seen[0] = state.iteration
        swarm_best.append(np.array(state.x_best))
        return bool(user_callback(state)) if user_callback is not None else False

    solver = Solver(objective, np.column_stack([robot.lower, robot.upper]), method, seed=seed, repair=repair,
                    **options)
    result = solver.run(max_iter, target=swarm_stop, callback=callback)
    q_best = np.asarray(result.x, dtype=float)
    found_free = result.fun < objective.collision_weight

    q_final, polished = q_best, False
    while polish and found_free:
        q_final, _ = polish_configuration(searcher, q_best, target, scene, self_collision=self_collision)
        polished = not np.array_equal(q_final, q_best)
        if not coarse or target.met(*target.errors(searcher, q_final)):
            break
        # Coarse-to-fine: the polish could not finish from the best; try the next-best distinct
        # free members, then ask the swarm for a better start.
        q_alt = _polish_runners_up(searcher, scene, result, target, objective.collision_weight, self_collision)
        if q_alt is not None:
            q_final, polished = q_alt, True
            break
        if solver.iteration >= max_iter:
            break
        result = solver.run(max_iter, target=0.5 * result.fun, callback=callback)
        if np.array_equal(result.x, q_best):
            break
        q_best = np.asarray(result.x, dtype=float)
    # the swarm's own answer where it last stopped (after any resumed runs)
    swarm_error, swarm_rotation_error = target.errors(robot, q_best)
    swarm_success = bool(target.met(swarm_error, swarm_rotation_error)
                         and not robot.in_collision(q_best, scene, self_collision=self_collision))

    # Independent re-check of the answer on the exact geometry, whatever the objective said.
    (error, rotation_error), collides, inside = _verify(robot, scene, q_final, target, self_collision)
    goal_ok = target.met(error, rotation_error) and not collides and inside

    path_info, trajectory, certified = None, None, False
    if goal_ok and path:
        others = _distinct_free_members(q_final, result.population, result.population_fun,
                                        max(swarm_stop, target.swarm_target))

        def spares() -> list[np.ndarray]:  # only needed when RRT-Connect fails: built then
            return [q for q in _distinct_free_members(q_final, result.population, result.population_fun,
                                                      np.nextafter(objective.collision_weight, 0))
                    if all(np.linalg.norm(q - o) > 1e-3 for o in others)]

        q_final, path_info = _path_to_some_goal(searcher, scene, q_start, q_final, others, spares, target, polish,
                                                as_generator(seed).spawn(1)[0], path_max_iter, path_time_budget_s,
                                                self_collision)
        (error, rotation_error), collides, inside = _verify(robot, scene, q_final, target, self_collision)
        if path_info.path is not None:
            # certified on the search geometry: hulls contain the meshes, so this covers them too
            certified, _ = certify_path(searcher, scene, path_info.path, self_collision=self_collision)
            if certified:
                trajectory = Trajectory(path_info.path, *joint_limits_for_timing(robot))
    # exact mesh distances cost milliseconds; the hulls' distance is a lower bound of it
    clearance = float(searcher.clearance(q_final, scene, self_collision=self_collision))
    goal_ok = target.met(error, rotation_error) and not collides and inside
    success = goal_ok and (certified or not path)
    tolerances = f"tol {target.tol:.3g}" + (f", rot_tol {target.rot_tol:.3g} rad" if target.is_pose else "")

    if success:
        how = "" if not path else f"; {path_info.method} path of {len(path_info.path)} waypoints"
        reached = f"{error:.2e}" + (f" and {rotation_error:.2e} rad" if target.is_pose else "")
        status, message = "converged", (f"reached the goal within {reached} ({tolerances}) "
                                        f"collision-free after {result.n_iter} iterations{how}")
    elif goal_ok:
        reason = path_info.message if path_info.path is None else \
            "the path found failed the final clearance certification"
        status, message = "no_path", f"a collision-free goal configuration was found but no path to it: {reason}"
    elif unreachable:
        status, message = "unreachable", (f"the goal is {distance_to_goal:.4g} from the base, farther than the "
                                          f"reach {robot.reach:.4g}; the closest configuration found is returned")
    elif not found_free:
        status, message = "infeasible", (f"every one of the {result.n_evals} configurations tried collides; "
                                         "the scene leaves the arm no free configuration near the goal")
    else:
        errors = f"error {error:.4g}" + (f" / {rotation_error:.3g} rad" if target.is_pose else "")
        status, message = "max_iter", (f"stopped after {result.n_iter} iterations with {errors} "
                                       f"({tolerances})" + ("" if not collides else " and in collision"))

    return Plan(
        success=success, status=status, message=message, q=q_final, error=error, clearance=clearance,
        iterations=result.n_iter, evaluations=result.n_evals, time_s=time.perf_counter() - started,
        history=result.history, method=method, goal=target.position, tol=target.tol, start=q_start,
        swarm_error=swarm_error, swarm_time_s=result.time_s, polished=polished,
        rotation_error=rotation_error, goal_rotation=target.rotation, rot_tol=target.rot_tol,
        swarm_q=q_best, swarm_success=swarm_success, seed=seed, robot=robot, scene=scene,
        swarm_population=result.population, swarm_population_cost=result.population_fun,
        path=None if path_info is None else path_info.path, trajectory=trajectory, path_info=path_info,
        swarm_best=swarm_best,
    )


def handover_cost(robot: Robot, goal: Goal, swarm_tol: float | str | None, polish: bool = True) -> float:
    """The goal cost at which the swarm stops (see ``swarm_tol`` in :func:`plan`; None is "tol")."""
    if swarm_tol is None:
        swarm_tol = "tol"
    if isinstance(swarm_tol, str):
        if swarm_tol not in SWARM_TOL_MODES:
            raise UnknownChoiceError("swarm_tol", swarm_tol, [*SWARM_TOL_MODES, "a number > 0"])
        if swarm_tol == "tol" or not polish:
            return goal.swarm_target
        return max(goal.swarm_target, HANDOVER_PER_REACH * robot.reach)
    if isinstance(swarm_tol, bool) or not isinstance(swarm_tol, Real) or not (
            math.isfinite(swarm_tol) and swarm_tol > 0):
        raise InvalidInputError(f"swarm_tol must be 'auto', 'tol' or a finite number > 0, got {swarm_tol!r}")
    return float(swarm_tol)


def _verify(robot: Robot, scene: Scene, q: np.ndarray, goal: Goal, self_collision: bool):
    """((position error, rotation error), collides, within limits) of one configuration, computed afresh."""
    return (goal.errors(robot, q), bool(robot.in_collision(q, scene, self_collision=self_collision)),
            bool(robot.within_limits(q)))


def _polish_runners_up(robot: Robot, scene: Scene, result, goal: Goal, collision_weight: float,
                       self_collision: bool, count: int = 4) -> np.ndarray | None:
    """Polish the ``count`` best distinct free members after the best; the first that meets the goal."""
    order = np.argsort(result.population_fun)
    tried: list[np.ndarray] = [np.asarray(result.x)]
    for i in order:
        if len(tried) > count or result.population_fun[i] >= collision_weight:
            break
        q = result.population[i]
        if any(np.linalg.norm(q - t) <= 1e-3 for t in tried):
            continue
        tried.append(q)
        q_pol, _ = polish_configuration(robot, q, goal, scene, self_collision=self_collision)
        if goal.met(*goal.errors(robot, q_pol)):
            return q_pol
    return None


def _distinct_free_members(q_best: np.ndarray, population: np.ndarray, cost: np.ndarray,
                           threshold: float) -> list[np.ndarray]:
    """Other goal configurations the swarm found: members whose cost is within ``threshold`` (the
    hand-over cost, below the collision weight: so free), more than 1e-3 rad from the best and
    from each other. They are polished only when a path chooses them."""
    distinct: list[np.ndarray] = [q_best]
    for q, c in sorted(zip(population, cost), key=lambda qc: qc[1]):
        if c <= threshold and all(np.linalg.norm(q - d) > 1e-3 for d in distinct):
            distinct.append(q)
    return distinct[1:]


def _path_to_some_goal(robot: Robot, scene: Scene, start: np.ndarray, q_best: np.ndarray, others: list[np.ndarray],
                       spares: Callable[[], list[np.ndarray]], goal: Goal, polish: bool,
                       rng: np.random.Generator, max_iter: int, budget_s: float,
                       self_collision: bool) -> tuple[np.ndarray, PathResult]:
    """The goal configuration nearest to ``start`` that a straight segment reaches, among the swarm's
    best and its other distinct answers (each polished only when chosen, and kept only if it still
    meets the goal); when none does, RRT-Connect to the nearest of them, then to the next ones and
    to the polished ``spares()`` (free members farther from the goal) when it finds no path."""
    t0 = time.perf_counter()
    radii = sweep_radii(robot)
    resolution = RESOLUTION_PER_REACH * robot.reach
    by_distance = sorted([q_best, *others], key=lambda q: float(np.linalg.norm(q - start)))

    def finished(q: np.ndarray) -> np.ndarray | None:
        """The candidate as a goal configuration: the best as it is, others polished and re-checked."""
        if q is q_best:
            return q
        if polish:
            q, _ = polish_configuration(robot, q, goal, scene, self_collision=self_collision)
        return q if goal.met(*goal.errors(robot, q)) else None

    def free(q: np.ndarray) -> bool:
        return segment_free(robot, scene, start, q, radii=radii, resolution=resolution, self_collision=self_collision)

    for q in by_distance:
        if free(q):
            q = finished(q)
            if q is not None and free(q):
                return q, straight_path(start, q, time.perf_counter() - t0)
    # No straight segment: RRT-Connect to the nearest candidate that is a goal configuration; if
    # it finds no path (the goal may sit in a pocket), to the next ones, up to RRT_GOAL_ATTEMPTS.
    tried: list[np.ndarray] = []

    def goal_configurations():
        def candidates():
            yield from by_distance
            yield from sorted(spares(), key=lambda q: float(np.linalg.norm(q - start)))

        for q in map(finished, candidates()):
            # polishing two members may reach the same configuration (the swarm's own best, say)
            if q is not None and all(np.linalg.norm(q - t) > 1e-3 for t in tried):
                tried.append(q)
                yield q

    goals = goal_configurations()
    first = target = next(goals)
    found = plan_path(robot, scene, start, target, rng, max_iter=max_iter,
                      time_budget_s=max(budget_s - (time.perf_counter() - t0), 0.0),
                      straight_first=False, self_collision=self_collision)
    attempts, iterations = 1, found.iterations
    while found.path is None and attempts < RRT_GOAL_ATTEMPTS:
        nxt = next(goals, None)
        left_s = budget_s - (time.perf_counter() - t0)
        if nxt is None or left_s <= 0:
            break
        target = nxt
        found = plan_path(robot, scene, start, target, rng, max_iter=max_iter, time_budget_s=left_s,
                          straight_first=False, self_collision=self_collision)
        attempts, iterations = attempts + 1, iterations + found.iterations
    if attempts > 1:
        note = (f"the {_ordinal(attempts)} goal configuration tried" if found.path is not None
                else f"also tried {attempts - 1} other goal configuration{'s' if attempts > 2 else ''}")
        found = dataclasses.replace(found, iterations=iterations, time_s=time.perf_counter() - t0,
                                    message=f"{found.message} ({note})")
    # with no path, the answer stays the best goal configuration (the first tried)
    return (target if found.path is not None else first), found


def _ordinal(n: int) -> str:
    return {1: "first", 2: "second", 3: "third"}.get(n, f"{n}th")

"""The last stage of ``plan()``: an independent re-check of the answer, its status and message, the Plan.

Whatever the objective, the polish or the path planner said, the goal configuration is checked
afresh before ``success``: its tip error by forward kinematics on the robot as given, collision on
the robot's exact geometry (:attr:`Problem.exact <armswarm.problem.Problem.exact>`), and the joint
limits; with a path, success also needs the path's clearance certificate.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from .collision import CollisionWorld, describe_pairs
from .path import PathResult, Trajectory
from .problem import Problem, joints_at_limits
from .refine import goal_errors
from .result import Plan, SearchReport
from .search import SearchResult
from .wording import plural


@dataclass(frozen=True)
class Verdict:
    """The independent check of one goal configuration."""

    error: float
    rotation_error: float
    collides: bool
    within_limits: bool
    clearance: float

    def ok(self, problem: Problem) -> bool:
        return problem.goal.met(self.error, self.rotation_error) and not self.collides and self.within_limits


def verify(problem: Problem, q: np.ndarray) -> Verdict:
    """Tip errors, collision and limits of ``q``, computed afresh.

    Collision-free needs two opinions: the collision check on the exact geometry (coal), and a
    positive signed distance on the search geometry (which contains the exact one: ``clearance``;
    the fast model's GJK on the convex hulls when the robot has one, coal's where that is not
    positive), so that a contact one routine misses does not pass.
    """
    error, rotation_error = goal_errors(problem.robot, problem.goal, q)
    fast = problem.search.fast
    clearance = float(fast.hull_clearance(q)[0]) if fast is not None else -np.inf
    if not clearance > 0:
        clearance = float(problem.search.clearance(q))
    collides = bool(problem.exact.in_collision(q)) or not clearance > 0
    return Verdict(error, rotation_error, collides, bool(problem.robot.within_limits(q)), clearance)


# A clearance within this fraction of the reach of the fixed links' is taken to be theirs.
FIXED_SLACK_PER_REACH = 1e-5


def link_clearances(world: CollisionWorld, q: np.ndarray, clearance: float) -> tuple[float, float]:
    """(moving, fixed): the clearance of the links that move (to the obstacles, less the padding, and to
    each other) and of the links fixed to the world (a base on a table: the same in every configuration;
    inf without any), given ``clearance``, the minimum of both at ``q`` in ``world`` (:func:`verify`).

    On the fast model's hulls (the geometry :func:`verify` measured, microseconds) when the world has one
    and ``clearance`` is positive; else with coal on ``world``'s geometry (milliseconds).
    """
    fast = world.fast
    if fast is not None and not fast.blocked and clearance > 0:
        fixed = fast.fixed_clearance
        if clearance < fixed - FIXED_SLACK_PER_REACH * world.robot.reach:
            return clearance, fixed  # the moving links set it
        return float(fast.moving_clearance(q)[0]), fixed
    return _coal_link_clearances(world, q, clearance)


def _coal_link_clearances(world: CollisionWorld, q: np.ndarray, clearance: float) -> tuple[float, float]:
    """:func:`link_clearances` measured with coal; the moving links only when the fixed ones set the minimum."""
    robot = world.robot
    objects = robot.collision_model.geometryObjects
    fixed_ids = [k for k, obj in enumerate(objects) if obj.parentJoint == 0]
    request = coal.DistanceRequest()

    def distance(a: Any, pa: pin.SE3, b: Any, pb: pin.SE3) -> float:
        return float(coal.distance(a, coal.Transform3s(pa.rotation, pa.translation), b,
                                   coal.Transform3s(pb.rotation, pb.translation), request, coal.DistanceResult()))

    fixed = math.inf
    for k in fixed_ids:
        for j, (_, _, shape, placement) in enumerate(world.pieces):
            if not world.allowed[k, j]:
                fixed = min(fixed, distance(objects[k].geometry, objects[k].placement, shape, placement))
    # the moving links set it (or it is NaN): nothing more to measure
    if not clearance >= fixed - FIXED_SLACK_PER_REACH * robot.reach:
        return clearance, fixed
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata,
                                 robot.to_pinocchio(np.asarray(q, dtype=float)[None])[0])
    moving = math.inf
    for k, obj in enumerate(objects):
        if obj.parentJoint == 0:
            continue
        for j, (_, _, shape, placement) in enumerate(world.pieces):
            if not world.allowed[k, j]:
                moving = min(moving, distance(obj.geometry, gdata.oMg[k], shape, placement) - world.padding)
    if world.self_collision:
        for a, b in robot.self_pair_indices:
            moving = min(moving, distance(objects[a].geometry, gdata.oMg[a], objects[b].geometry, gdata.oMg[b]))
    return moving, fixed


def pipeline_name(problem: Problem, found: SearchResult) -> str:
    """What searched, as :attr:`Plan.method <armswarm.Plan.method>` reports it: the method's name when its
    swarm went first (a named method, ``strategy="swarm"``, ``swarm_tol="tol"``); for the default
    pipeline ``"auto: local solve"``, ``"auto: seeds"``, ``"auto: swarm (pso-c)"`` or ``"auto: seeds
    after swarm (pso-c)"``: the stage that found the answer, else the last that ran."""
    settings = problem.settings
    if found.found_by == "given":
        return "joint goal (no search)"
    if not settings.local_first:
        return settings.method
    swarm = f"swarm ({settings.method})"
    if found.found_by == "start":
        stage = "local solve"
    elif found.found_by == "seeds":
        stage = "seeds" if found.swarm is None else f"seeds after {swarm}"
    elif found.found_by == "swarm" or found.swarm is not None:
        stage = swarm
    else:
        stage = "seeds" if found.local_solves > 1 else "local solve"
    return f"auto: {stage}"


def _tolerances(problem: Problem) -> str:
    goal = problem.goal
    return f"tol {goal.tol:.3g}" + (f", rot_tol {goal.rot_tol:.3g} rad" if goal.is_pose else "")


def _tried(problem: Problem, found: SearchResult) -> str:
    """What the search did, in words."""
    parts = []
    if found.local_solves:
        parts.append(f"{found.local_solves} local solve{'s' if found.local_solves > 1 else ''}")
    if found.swarm is not None:
        parts.append(f"{plural(found.iterations, 'iteration')} of {problem.settings.method}")
    return " and ".join(parts) or "no search"


def _tight_start(problem: Problem) -> str:
    """A note on a start that leaves little room (within 1% of the reach of something, or joints at
    their limits), which is often why no path leaves it; empty otherwise."""
    clearance = float(problem.exact.clearance(problem.start))
    limits = joints_at_limits(problem.robot, problem.start)
    notes = []
    if clearance < 0.01 * problem.robot.reach:
        notes.append(f"the start's clearance is only {clearance:.3g}")
    if limits:
        notes.append(f"the start has joints at their limits ({', '.join(limits)})")
    if not notes:
        return ""
    states = [name for name, q in problem.robot.named_states.items() if not problem.exact.in_collision(q)]
    hint = f"; try start={states[0]!r} or another start with more room" if states else "; try a start with more room"
    return "; " + " and ".join(notes) + hint


def _found_how(problem: Problem, found: SearchResult) -> str:
    if found.found_by == "given":
        return "at the given joint goal"
    if found.found_by == "start":
        return "by a local solve from the start"
    if found.found_by == "seeds":
        return f"by local solves from seeds ({found.local_solves} solves)"
    swarm = f"after {plural(found.iterations, 'iteration')} of the {problem.settings.method.upper()} swarm"
    return swarm + ("" if not found.local_solves else f" ({found.local_solves} local solves first)")


def report(problem: Problem, found: SearchResult, q: np.ndarray, verdict: Verdict, path_info: PathResult | None,
           trajectory: Trajectory | None, seed: Any, started: float) -> Plan:
    """The :class:`Plan` of a search (and its path, if one was planned), with status and message;
    ``verdict`` is :func:`verify` of ``q``."""
    goal = problem.goal
    goal_ok = verdict.ok(problem)
    success = goal_ok and (trajectory is not None or not problem.settings.path)
    error, rotation_error = verdict.error, verdict.rotation_error
    errors = f"error {error:.4g}" + (f" / {rotation_error:.3g} rad" if goal.is_pose else "")
    if success:
        how = "" if path_info is None else f"; {path_info.method} path of {len(path_info.path)} waypoints"
        reached = f"{error:.2e}" + (f" and {rotation_error:.2e} rad" if goal.is_pose else "")
        status, message = "converged", (f"reached the goal within {reached} ({_tolerances(problem)}) "
                                        f"collision-free {_found_how(problem, found)}{how}")
    elif goal_ok:
        reason = "no path was planned" if path_info is None else path_info.message
        status, message = "no_path", (f"a collision-free goal configuration was found but no path to it: {reason}"
                                      f"{_tight_start(problem)}")
    elif problem.beyond_reach:
        status, message = "unreachable", (f"the goal is {problem.goal_distance:.4g} from the base, farther than the "
                                          f"reach {problem.robot.reach:.4g}; the closest configuration of a local "
                                          f"solve is returned ({errors}){_collides_note(problem, q, verdict)}")
    elif not found.found_free:
        status, message = "infeasible", (f"every one of the {found.evaluations} configurations tried collides "
                                         f"({_tried(problem, found)}); the scene leaves the arm no free "
                                         "configuration near the goal")
    elif found.stopped_by_budget:
        status, message = "time_budget", (
            f"no collision-free goal configuration within the time budget of {problem.settings.time_budget_s:g} s "
            f"({_tried(problem, found)}); the closest one found has {errors} ({_tolerances(problem)})"
            + (" and collides" if verdict.collides else "")
            + "; try a larger time_budget_s, a looser tol, or a start nearer the goal")
    else:
        status, message = "max_iter", (f"stopped after {_tried(problem, found)} with {errors} "
                                       f"({_tolerances(problem)})" + (" and in collision" if verdict.collides else "")
                                       + "; try a larger max_iter or time_budget_s, or another method")
    # exact mesh distances cost milliseconds; the search geometry's distance is a lower bound of it
    moving, fixed = link_clearances(problem.search, q, verdict.clearance)
    for note in (problem.geometry_note, problem.contact_note):
        message += f"; {note}" if note else ""
    search = _search_report(problem, found, np.array([goal.cost(error, rotation_error)]))
    return Plan(
        success=success, status=status, message=message, q=q, error=error, clearance=moving, fixed_clearance=fixed,
        time_s=time.perf_counter() - started, method=pipeline_name(problem, found), goal=goal.position,
        tol=goal.tol, start=problem.start, search=search, rotation_error=rotation_error if goal.is_pose else math.nan,
        goal_rotation=goal.rotation, rot_tol=goal.rot_tol, seed=seed, robot=problem.robot, scene=problem.scene,
        path_info=path_info, trajectory=trajectory, allowed_contacts=problem.exact.allowed_contacts)


def _search_report(problem: Problem, found: SearchResult, answer_cost: np.ndarray) -> SearchReport:
    """What the search did, as the plan reports it; ``answer_cost`` (1,) is the history without a swarm."""
    result, goal = found.swarm, problem.goal
    if found.q_swarm is not None:
        swarm_error, swarm_rotation_error = goal_errors(problem.robot, goal, found.q_swarm)
        swarm_success = goal.met(swarm_error, swarm_rotation_error) and not problem.exact.in_collision(found.q_swarm)
    else:
        swarm_error, swarm_success = math.nan, False
    return SearchReport(
        iterations=found.iterations, evaluations=found.evaluations,
        history=answer_cost if result is None else result.history, found_by=found.found_by,
        local_solves=found.local_solves, polished=found.polished, swarm_q=found.q_swarm,
        swarm_success=bool(swarm_success), swarm_error=swarm_error,
        swarm_time_s=0.0 if result is None else result.time_s,
        from_swarm=found.q_swarm is not None and (found.found_by == "swarm" or not problem.settings.local_first),
        swarm_population=None if result is None else result.population,
        swarm_population_cost=None if result is None else result.population_fun,
        swarm_best=found.best_per_iteration)


def _collides_note(problem: Problem, q: np.ndarray, verdict: Verdict) -> str:
    """``"; it collides (pairs) ..."`` for a returned configuration that is in collision, else ``"; it is
    collision-free"``: a configuration returned without success must say whether it can be used."""
    if not verdict.collides:
        return "; it is collision-free"
    pairs = problem.exact.colliding_pairs(q) or problem.search.colliding_pairs(q)
    named = describe_pairs(pairs, 3)
    return (f"; it is in collision ({named or 'closer than the padding'}), so it is no configuration to move to")


def report_infeasible(problem: Problem, reason: str, seed: Any, started: float) -> Plan:
    """A failed plan decided before any search (the start configuration is returned as ``q``)."""
    q = problem.start
    error, rotation_error = goal_errors(problem.robot, problem.goal, q)
    clearance = float(problem.exact.clearance(q))
    moving, fixed = link_clearances(problem.exact, q, clearance)
    return Plan(success=False, status="infeasible", message=reason, q=q.copy(), error=error,
                clearance=moving, fixed_clearance=fixed, time_s=time.perf_counter() - started, method="no search",
                goal=problem.goal.position, tol=problem.goal.tol, start=q, search=SearchReport(swarm_error=error),
                rotation_error=rotation_error if problem.goal.is_pose else math.nan,
                goal_rotation=problem.goal.rotation, rot_tol=problem.goal.rot_tol, seed=seed, robot=problem.robot,
                scene=problem.scene, allowed_contacts=problem.exact.allowed_contacts)

"""One planning problem, built once: :class:`Problem` and :func:`build_problem`.

A problem binds what ``plan()`` was asked (robot, goal, obstacles, start) to how it plans
(:class:`~armswarm.settings.PlanSettings`): the parsed :class:`~armswarm.goal.Goal`, the start
configuration, the collision world the search runs in (the robot's convex hulls for mesh robots,
``search_geometry``), the exact world the answer is verified in, and the swarm's hand-over cost.
It is an immutable value, so it can be built, inspected and handed to the stages of ``plan()``:

    problem = aw.build_problem(robot, goal, scene, start=q0, tol=1e-3)
    problem.search, problem.handover, problem.goal.tol
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks
from .attached import contact_pairs, robot_with
from .collision import CollisionWorld, describe_pairs
from .errors import InvalidInputError, UnknownChoiceError
from .goal import Goal
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene
from .settings import PAPER_SINGULARITY_BAND_DEG, PlanSettings, check_against_goal

# swarm_tol="auto": the swarm hands over to the polish at this goal cost per unit of reach
# (5 for the paper's arm, 0.11 m for a Panda), never below the tolerances themselves.
HANDOVER_PER_REACH = 0.1


@dataclass(frozen=True)
class Problem:
    """Everything one ``plan()`` call works on (module docstring).

    Attributes:
        robot: the arm as given, carrying the ``attached`` objects (:func:`~armswarm.attached.robot_with`;
            its exact geometry verifies the answer).
        scene: the obstacles.
        goal: the tip goal with its tolerances.
        start: (nq,) the start configuration (inside the limits).
        settings: how to plan.
        search: the collision world the swarm, the polish and the path check (hulls or exact).
        exact: the robot's own geometry in the scene: the independent re-check.
        handover: the goal cost at which the swarm hands over to the polish.
        singularity_band_rad: the paper's repair band (0: off).
        geometry_note: why ``search`` is the exact world although the settings chose the hulls
            (:func:`exact_where_hulls_block`), else empty.
    """

    robot: Robot
    scene: Scene
    goal: Goal
    start: np.ndarray
    settings: PlanSettings
    search: CollisionWorld
    exact: CollisionWorld
    handover: float
    singularity_band_rad: float
    geometry_note: str = ""

    @property
    def contact_note(self) -> str:
        """What the allowed contacts change, for the plan's message ("" without any)."""
        allowed = self.exact.allowed_contacts
        if not allowed:
            return ""
        return (f"allowed contacts {describe_pairs(sorted(allowed))}: checked on coal alone, without the fast model "
                "(it cannot leave pairs out), every other pair as always")

    @property
    def hands_over(self) -> bool:
        """True when the swarm stops short of the tolerances and the polish finishes (coarse to fine)."""
        return self.handover > self.goal.swarm_target

    @property
    def bounds(self) -> np.ndarray:
        """(nq, 2) the joint box the swarm searches."""
        return np.column_stack([self.robot.lower, self.robot.upper])

    @property
    def goal_distance(self) -> float:
        """Distance from the arm's base to the goal position."""
        return float(np.linalg.norm(self.goal.position - self.robot.base_position))

    @property
    def beyond_reach(self) -> bool:
        return self.goal_distance > self.robot.reach


def parse_start(robot: Robot, start: Any) -> np.ndarray:
    """``start`` as (nq,) inside the limits; None is the zero configuration clipped to the limits, a
    string one of ``robot.named_states`` (the SRDF's ``group_state``s)."""
    if start is None:
        return np.clip(np.zeros(robot.nq), robot.lower, robot.upper)
    return parse_configuration(robot, start, "start")


def parse_configuration(robot: Robot, value: Any, what: str) -> np.ndarray:
    """A configuration given by a user (``what`` names it in errors) as (nq,) finite, inside the limits;
    a string is one of ``robot.named_states``."""
    if isinstance(value, str):
        value = named_state(robot, value, what)
    expected = f"{robot.nq} finite joint values for {robot.name!r}"
    arr = checks.real_array(value, what, expected)
    if arr.shape != (robot.nq,):
        raise InvalidInputError(f"{what} must be {expected}, got {checks.short_repr(value)}")
    outside = np.flatnonzero((arr < robot.lower) | (arr > robot.upper))
    if len(outside):
        details = ", ".join(f"{robot.joint_names[i]}={arr[i]:.4g} not in [{robot.lower[i]:.4g}, {robot.upper[i]:.4g}]"
                            for i in outside)
        raise InvalidInputError(f"{what} is outside the joint limits: {details}")
    return arr


def named_state(robot: Robot, name: str, what: str = "start") -> np.ndarray:
    """The configuration of the named state ``name`` (``robot.named_states``), or
    :class:`~armswarm.UnknownChoiceError` listing the known names."""
    states = robot.named_states
    if name not in states:
        if not states:
            raise InvalidInputError(
                f"{what} {name!r} is not a named state: {robot.name!r} has none (named states come from an SRDF's "
                f"group_state entries: pass srdf= when loading the robot), so give the {what} as "
                f"{robot.nq} joint values")
        raise UnknownChoiceError(f"named state of {robot.name!r}", name, states)
    return np.array(states[name])


def handover_cost(goal: Goal, reach: float, settings: PlanSettings) -> float:
    """The goal cost at which the swarm hands over to the polish (``swarm_tol`` in :func:`armswarm.plan`)."""
    mode = settings.swarm_tol
    if not isinstance(mode, str):
        return float(mode)
    if mode == "tol" or not settings.polish:
        return goal.swarm_target
    return max(goal.swarm_target, HANDOVER_PER_REACH * reach)


def search_robot(robot: Robot, search_geometry: str) -> Robot:
    """The robot the search checks: the exact one, or its convex hulls (``"auto"``: hulls when the
    collision geometry has meshes). Hulls contain the meshes, so every free answer with hulls is free
    with the meshes too."""
    if search_geometry == "exact" or (search_geometry == "auto" and not robot.has_meshes):
        return robot
    return robot.convex_hulls


def build_problem(robot: Robot, goal: Any, obstacles: ObstacleLike = (), *, start: Any = None,
                  settings: PlanSettings | None = None, attached: Any = (), allowed_contacts: Any = (),
                  **options: Any) -> Problem:
    """The :class:`Problem` of ``plan(robot, goal, obstacles, start=..., **options)``; checks every input.

    ``attached`` (:class:`~armswarm.Attached` objects) makes the robot carry them in every check;
    ``allowed_contacts`` (pairs (link or object, obstacle)) go into both collision worlds
    (:mod:`armswarm.attached`). Any planner entry that builds its problem here gets both.

    Raises:
        InvalidInputError: bad input (robot, goal, obstacles, start, options); an unknown option
            name raises :class:`~armswarm.UnknownChoiceError` listing the valid ones.
    """
    robot = robot_with(as_robot(robot), attached)
    allowed = contact_pairs(allowed_contacts)
    settings = PlanSettings.from_options(settings, **options)
    if robot.attached and not settings.self_collision:
        names = ", ".join(item.name for item in robot.attached)
        raise InvalidInputError(f"self_collision=False with attached objects ({names}): an object is checked against "
                                "the robot's links as a self-collision pair, which self_collision=False would skip; "
                                "keep self_collision=True to carry objects")
    if not robot.reach > 0:
        raise InvalidInputError(f"robot {robot.name!r} cannot move its tip {robot.tip!r} (reach 0: no joint between "
                                "the base and the tip moves it); choose a tip further along the chain")
    target = Goal.parse(goal, reach=robot.reach, tol=settings.tol, rot_tol=settings.rot_tol)
    check_against_goal(settings, target.swarm_target, target.is_pose)
    scene = as_scene(obstacles)
    band = settings.singularity_band_deg
    if band is None:
        band = PAPER_SINGULARITY_BAND_DEG if robot.is_planar else 0.0
    searcher = search_robot(robot, settings.search_geometry)
    return Problem(
        robot=robot, scene=scene, goal=target, start=parse_start(robot, start), settings=settings,
        search=searcher.collision_world(scene, self_collision=settings.self_collision, padding=settings.padding,
                                        allowed_contacts=allowed),
        exact=robot.collision_world(scene, self_collision=settings.self_collision, padding=settings.padding,
                                    allowed_contacts=allowed),
        handover=handover_cost(target, robot.reach, settings), singularity_band_rad=math.radians(band),
    )


def ignored_options(problem: Problem) -> list[tuple[str, str]]:
    """``(option, why)`` for every option that has no effect on this problem: the settings' own
    (:meth:`PlanSettings.ignored_options <armswarm.settings.PlanSettings.ignored_options>`) and those
    that depend on the goal (``rot_tol`` on a position goal)."""
    goal = problem.goal
    return [*problem.settings.ignored_options(), *check_against_goal(problem.settings, goal.swarm_target, goal.is_pose)]


def infeasible_reason(problem: Problem) -> str | None:
    """Why no search can succeed, decided before any: the base inside an obstacle, or the goal when the
    tip lies inside its own link's geometry (``robot.tip_inside_body``: a flange; a tool point between
    open fingers may well sit inside the object to grasp); else None."""
    points = [("base", problem.robot.base_position)]
    if problem.robot.tip_inside_body:
        points.append(("goal", problem.goal.position))
    for what, point in points:
        inside = problem.scene.obstacles_containing(point)
        if inside:
            return (f"the {what} lies inside {', '.join(inside)}, so no collision-free configuration can reach "
                    "the goal")
    return None


# A joint within this fraction of its range from a limit counts as "at its limit" in messages.
AT_LIMIT_FRACTION = 1e-6


def joints_at_limits(robot: Robot, q: np.ndarray) -> list[str]:
    """``name=value (lower/upper limit)`` for each joint of ``q`` (nq,) at one of its limits."""
    slack = AT_LIMIT_FRACTION * (robot.upper - robot.lower)
    out = []
    for i, name in enumerate(robot.joint_names):
        for side, limit in (("lower", robot.lower[i]), ("upper", robot.upper[i])):
            if abs(q[i] - limit) <= slack[i]:
                out.append(f"{name}={q[i]:.4g} ({side} limit)")
    return out


def start_collision_message(problem: Problem) -> str:
    """Why the start collides: the colliding pairs, its clearance, the joints at their limits, and
    which starts to try instead (the robot's collision-free named states)."""
    robot, world, q = problem.robot, problem.exact, problem.start
    pairs = describe_pairs(world.colliding_pairs(q)) or "no pair named"
    clearance = float(world.clearance(q))
    text = f"start configuration is in collision: {pairs} (clearance {clearance:.3g}, negative = penetration)"
    limits = joints_at_limits(robot, q)
    if limits:
        text += f"; joints at their limits: {', '.join(limits)}"
    free = [name for name, state in robot.named_states.items()
            if robot.within_limits(state) and not world.in_collision(state)]
    if free:
        text += f"; try a collision-free named state: start={free[0]!r} (free: {', '.join(free)})"
    else:
        text += "; give start= a collision-free configuration"
        if robot.named_states:
            text += f" (the named states {', '.join(robot.named_states)} collide here too)"
    return text


def check_start_free(problem: Problem) -> None:
    """Raise :class:`~armswarm.InvalidInputError` when the start collides (:func:`start_collision_message`)."""
    if problem.exact.collides_exactly(problem.start):
        padding = problem.settings.padding
        if padding > 0 and not problem.exact.with_padding(0.0).in_collision(problem.start):
            pairs = describe_pairs(problem.exact.colliding_pairs(problem.start))
            raise InvalidInputError(f"start configuration is closer than padding={padding:g} to an obstacle: {pairs}; "
                                    "choose a start that keeps the padding, or a smaller padding")
        raise InvalidInputError(start_collision_message(problem))


def exact_where_hulls_block(problem: Problem, configurations: dict[str, np.ndarray]) -> Problem:
    """``problem`` searching on the exact geometry when one of ``configurations`` (what it is -> (nq,))
    collides with the search geometry (the convex hulls) but not with the exact one: the hulls contain the
    meshes, so they can refuse what the meshes allow (a UR5 without its SRDF: a third of its random
    configurations touch in the hulls only). :attr:`Problem.geometry_note` then says which and why;
    otherwise ``problem`` itself."""
    if problem.search is problem.exact:
        return problem
    blocked = [what for what, q in configurations.items()
               if problem.search.collides_exactly(q) and not problem.exact.collides_exactly(q)]
    if not blocked:
        return problem
    pairs = problem.search.colliding_pairs(configurations[blocked[0]])
    named = f" ({describe_pairs(pairs, 2, ellipsis=False)})" if pairs else ""
    verb = "collides" if len(blocked) == 1 else "collide"
    note = (f"searched on the exact geometry: the {' and the '.join(blocked)} {verb} with the convex hulls{named} "
            "but not with the meshes")
    return dataclasses.replace(problem, search=problem.exact, geometry_note=note)


def parse_goal_configuration(robot: Robot, goal: Any) -> np.ndarray:
    """A :class:`~armswarm.goal.JointGoal`'s configuration (:func:`parse_configuration`)."""
    return parse_configuration(robot, goal.q, "the joint goal")

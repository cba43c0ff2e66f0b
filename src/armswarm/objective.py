"""Goal-reaching cost over a population of configurations: the seed paper's Eq. 2 and a smooth variant.

``penalty="paper"``: cost = |tip - goal| + W * collides. W exceeds every collision-free cost
(twice the largest tip error the arm can have), so a colliding configuration never beats a free
one, as the paper intends ("an additional weight ... will result the specific joint angle
combination to be disregarded").

``penalty="clearance"``: cost = |tip - goal| + W * collides + k * max(0, margin - clearance).
Inside an obstacle the last term falls as the link moves out, so the swarm is guided towards free
space instead of seeing a flat plateau; near an obstacle it pushes gently away. ``margin``
defaults to 1% of the reach and ``k`` to 1 (same units as the error).

Pose goals replace the tip error by the weighted pose error ``|p - p*| + w_rot * theta``, with
``theta`` the rotation angle between the tip's orientation and the goal's (rad,
:func:`~armswarm.goal.rotation_angle`) and ``w_rot`` the goal's rotation weight (length per rad,
reach / (2 pi): a half turn weighs as much as half the reach).

The objective takes a :class:`~armswarm.collision.CollisionWorld`: the robot (its search geometry)
bound to the scene once, with or without self-collision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import checks
from .choices import PENALTIES
from .collision import CollisionWorld
from .goal import Goal, rotation_angle


def goal_cost(world: CollisionWorld, goal: Goal, Q: np.ndarray) -> np.ndarray:
    """(S,) the goal cost of configurations: tip error, or weighted pose error for pose goals."""
    robot = world.robot
    if not goal.is_pose:
        return goal.position_errors(robot.fk(Q))
    poses = robot.fk_pose(Q)
    return goal.cost(goal.position_errors(poses[:, :3, 3]), rotation_angle(goal.rotation, poses[:, :3, :3]))


def default_collision_weight(world: CollisionWorld, goal: Goal) -> float:
    """W: twice the largest tip error the arm can have, plus 1, so any colliding cost exceeds any free one."""
    robot = world.robot
    return 2.0 * (robot.reach + float(np.linalg.norm(goal.position - robot.base_position))) + 1.0


@dataclass
class GoalObjective:
    """Callable cost ``f(Q) -> (S,)`` for reaching ``goal`` without collision in ``world``.

    Attributes:
        world: the collision world (robot and scene) the configurations are checked in.
        goal: the tip goal (position, or pose with its rotation weight).
        penalty: ``"paper"`` or ``"clearance"`` (module docstring).
        collision_weight: W, added to every colliding configuration's cost.
        margin, gain: the clearance penalty's margin (length unit) and slope.
        n_evals: configurations evaluated so far.
    """

    world: CollisionWorld
    goal: Goal
    penalty: str = "paper"
    collision_weight: float | None = None
    margin: float | None = None
    gain: float = 1.0

    def __post_init__(self) -> None:
        checks.choice(self.penalty, "penalty", PENALTIES)
        if self.collision_weight is None:
            self.collision_weight = default_collision_weight(self.world, self.goal)
        if self.margin is None:
            self.margin = 0.01 * self.world.robot.reach
        self.n_evals = 0

    def goal_error(self, Q: np.ndarray) -> np.ndarray:
        """(S,) the goal part of the cost: tip error, or weighted pose error for pose goals."""
        return goal_cost(self.world, self.goal, Q)

    def __call__(self, Q: np.ndarray) -> np.ndarray:
        self.n_evals += len(Q)
        error = self.goal_error(Q)
        if self.penalty == "paper":
            return error + self.collision_weight * self.world.in_collision(Q)
        clearance = self.world.clearance(Q)
        return (error + self.collision_weight * (clearance <= 0)
                + self.gain * np.maximum(0.0, self.margin - clearance))


@dataclass
class ManifoldObjective:
    """Cost of configurations that a projection has brought (near) onto the goal: ``gain * goal error
    + max(0, margin - clearance)``, for the swarm that searches the goal's self-motion manifold.

    On the manifold the goal error is ~0 and the cost is the penetration (or the shortfall of
    clearance below ``margin``): a colliding member still says how deep it is in, so the swarm
    moves towards the free part of the manifold. With a fast model, its clearance lower bound (the
    sphere covers' depth inside an obstacle) stands in for coal's distance: it only guides the swarm,
    whose answers are checked exactly. ``gain`` (per length unit) keeps members off the
    goal costlier than any shallow contact. ``n_evals`` counts configurations evaluated.
    """

    world: CollisionWorld
    goal: Goal
    margin: float
    gain: float = 10.0

    def __post_init__(self) -> None:
        self.n_evals = 0

    def __call__(self, Q: np.ndarray) -> np.ndarray:
        self.n_evals += len(Q)
        fast = self.world.fast
        if fast is not None:  # its clearance lower bound: the spheres' depth where they overlap an obstacle
            clearance = fast.clearances(Q, cap=self.margin).min(axis=1, initial=self.margin)
        else:
            clearance = self.world.clearance(Q)
        return self.gain * goal_cost(self.world, self.goal, Q) + np.maximum(0.0, self.margin - clearance)

"""Goals for the tip: a position, or a full pose (position + orientation) with its own tolerance.

Accepted forms: a 2-vector (x, y; z = 0, for planar arms), a 3-vector (x, y, z), a 4x4 homogeneous
matrix, or a ``pin.SE3``, all in the world frame and the robot's length unit. Orientation error is
the angle of the rotation between the tip's orientation and the goal's, |log(R*^T R)| (rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InvalidInputError
from .robot import Robot

# Default tolerances: position reach / 500 (0.1 for the paper's arm), orientation 0.01 rad (0.57 deg).
TOL_PER_REACH = 1.0 / 500.0
DEFAULT_ROT_TOL = 0.01


def default_tol(robot: Robot) -> float:
    """The default position tolerance: reach / 500 (0.1 for the paper's arm, 2.2 mm for a 1.1 m Panda)."""
    return TOL_PER_REACH * robot.reach


@dataclass(frozen=True)
class Goal:
    """A tip goal with its tolerances.

    Attributes:
        position: (3,) world-frame target of the tip.
        rotation: (3, 3) target orientation, or None for a position goal.
        tol: position tolerance (length unit); rot_tol: orientation tolerance (rad).
        rotation_weight: length units one radian of orientation error weighs in the cost.
    """

    position: np.ndarray
    rotation: np.ndarray | None
    tol: float
    rot_tol: float
    rotation_weight: float

    @property
    def is_pose(self) -> bool:
        return self.rotation is not None

    @classmethod
    def parse(cls, robot: Robot, goal: Any, tol: float | None = None, rot_tol: float | None = None) -> Goal:
        """Read any accepted goal form (module docstring) and fill in the default tolerances."""
        rotation = None
        if isinstance(goal, pin.SE3):
            # C order, as for a matrix input: the same goal must give bit-identical sums downstream
            position, rotation = np.array(goal.translation, order="C"), np.array(goal.rotation, order="C")
        elif np.shape(goal) == (4, 4):
            m = np.asarray(goal, dtype=float)
            if not np.all(np.isfinite(m)) or not np.allclose(m[3], [0, 0, 0, 1]):
                raise InvalidInputError(f"a 4x4 goal must be a finite homogeneous transform, got {m.tolist()}")
            position, rotation = np.array(m[:3, 3], order="C"), np.array(m[:3, :3], order="C")
        else:
            arr = np.asarray(goal, dtype=float).reshape(-1) if np.ndim(goal) <= 1 else None
            if arr is None or arr.shape not in ((2,), (3,)):
                raise InvalidInputError(
                    "goal must be a position (x, y) with z = 0 or (x, y, z), a 4x4 homogeneous matrix or a pin.SE3, "
                    f"got {goal!r}")
            position = np.append(arr, 0.0) if arr.shape == (2,) else arr
        if not np.all(np.isfinite(position)):
            raise InvalidInputError(f"goal must be finite, got {position.tolist()}")
        if rotation is not None and (not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
                                     or np.linalg.det(rotation) <= 0):
            raise InvalidInputError(f"goal orientation is not a rotation matrix: {rotation.tolist()}")
        tol = default_tol(robot) if tol is None else tol
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
            raise InvalidInputError(f"tol must be a finite number > 0, got {tol!r}")
        rot_tol = DEFAULT_ROT_TOL if rot_tol is None else rot_tol
        if not (isinstance(rot_tol, (int, float)) and math.isfinite(rot_tol) and rot_tol > 0):
            raise InvalidInputError(f"rot_tol must be a finite angle > 0 (rad), got {rot_tol!r}")
        return cls(position, rotation, float(tol), float(rot_tol), robot.reach / (2 * math.pi))

    @property
    def swarm_target(self) -> float:
        """Cost at which the swarm may stop: both errors at their tolerances, weighted."""
        return self.tol + (self.rotation_weight * self.rot_tol if self.is_pose else 0.0)

    def errors(self, robot: Robot, q: np.ndarray) -> tuple[float, float]:
        """(position error, orientation error in rad; 0 for a position goal) of one configuration."""
        pose = robot.fk_pose(q)
        position = float(np.linalg.norm(pose[:3, 3] - self.position))
        if not self.is_pose:
            return position, 0.0
        return position, float(np.linalg.norm(pin.log3(self.rotation.T @ pose[:3, :3])))

    def met(self, position_error: float, rotation_error: float) -> bool:
        return position_error <= self.tol and rotation_error <= self.rot_tol

    def residual(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """World-frame residual: (3,) position, or (6,) position then weighted rotation (log3 of R* R^T)."""
        pose = robot.fk_pose(q)
        return self.residual_at(pose[:3, :3], pose[:3, 3])

    def residual_at(self, rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
        """:meth:`residual` of a tip at ``position`` (3,) with orientation ``rotation`` (3, 3)."""
        dp = self.position - position
        if not self.is_pose:
            return dp
        omega = pin.log3(self.rotation @ rotation.T)  # rotation that takes R to R*, world frame
        return np.concatenate([dp, self.rotation_weight * omega])

    def jacobian(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """Rows of the tip Jacobian matching :meth:`residual` (world-aligned, rotation rows weighted)."""
        return self.jacobian_rows(robot.tip_jacobian(q))

    def jacobian_rows(self, tip_jacobian: np.ndarray) -> np.ndarray:
        """The rows of a (6, nq) world-aligned tip Jacobian that match :meth:`residual`."""
        J = tip_jacobian
        if not self.is_pose:
            return J[:3]
        return np.vstack([J[:3], self.rotation_weight * J[3:]])

    def cost(self, position_error: float, rotation_error: float) -> float:
        return position_error + self.rotation_weight * rotation_error

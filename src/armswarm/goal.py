"""Goals for the tip: a position, or a full pose (position + orientation) with its own tolerance.

Accepted forms: a 2-vector (x, y; z = 0, for planar arms), a 3-vector (x, y, z), a 4x4 homogeneous
matrix (:func:`pose_matrix` builds one from a position and a quaternion (w, x, y, z) or URDF
roll-pitch-yaw), or a ``pin.SE3``, all in the world frame and the robot's length unit. A :class:`Goal` is plain
data: it measures tip poses handed to it (it never calls the robot). Orientation error is the angle
of the rotation between the tip's orientation and the goal's (:func:`rotation_angle`, rad).

Orientations copied from other tools are taken as meant: a quaternion whose norm is within 1e-3 of 1
(``0.7071, 0, 0.7071, 0``: norm 0.99999) is normalised, and a rotation matrix within 1e-4 of
orthonormal (largest entry of ``R R^T - I``; a ``pin.SE3`` built from such a quaternion) is replaced by
the nearest rotation. Beyond those tolerances the error states how far off the input is, the
tolerance and the fix (:func:`armswarm.checks.unit_quaternion`, :func:`armswarm.checks.rotation_matrix`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from . import checks
from .errors import InvalidInputError

# Default tolerances: position reach / 500 (0.1 for the paper's arm), orientation 0.01 rad (0.57 deg).
TOL_PER_REACH = 1.0 / 500.0
DEFAULT_ROT_TOL = 0.01


_GOAL_FORMS = "a position (x, y) with z = 0 or (x, y, z), a 4x4 homogeneous matrix or a pin.SE3"


def default_tol(reach: float) -> float:
    """The default position tolerance for an arm of this reach: reach / 500 (0.1 for the paper's arm,
    2.2 mm for a 1.1 m Panda)."""
    return TOL_PER_REACH * float(reach)


def rotation_angle(R_goal: np.ndarray, R: np.ndarray) -> np.ndarray | float:
    """Angle (rad, in [0, pi]) of the rotation ``R_goal^T R``: the norm of its SO(3) log.

    ``R`` is one (3, 3) rotation (returns a float) or a batch (S, 3, 3) (returns (S,)); ``R_goal`` one
    rotation or a batch of the same length (pair by pair). Computed as ``atan2(|sin|, cos)`` from the
    skew and symmetric parts, accurate near 0 and near pi alike.
    """
    M = np.einsum("...ji,...jk->...ik", R_goal, R)
    cos = 0.5 * (M[..., 0, 0] + M[..., 1, 1] + M[..., 2, 2] - 1.0)
    sx, sy, sz = M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]
    angle = np.arctan2(0.5 * np.sqrt(sx * sx + sy * sy + sz * sz), cos)
    return float(angle) if np.ndim(angle) == 0 else angle


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(3, 3) rotation of URDF roll-pitch-yaw angles (rad): about the fixed x, then y, then z axes,
    ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    return np.array(pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw)))


def quaternion_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion given scalar first (w, x, y, z), as in Eigen's constructor
    and ROS's ``geometry_msgs/Quaternion`` fields; a norm within 1e-3 of 1 is normalised, one further
    off is refused (:func:`armswarm.checks.unit_quaternion`)."""
    quat, _ = checks.unit_quaternion([w, x, y, z])
    return np.array(pin.Quaternion(*quat).matrix())


def matrix_quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a rotation matrix, with w >= 0."""
    q = pin.Quaternion(np.asarray(rotation, dtype=float))
    wxyz = np.array([q.w, q.x, q.y, q.z])
    wxyz = wxyz if wxyz[0] >= 0 else -wxyz
    return tuple(float(v) for v in wxyz)


def pose_matrix(position: Any, *, quat: Any = None, rpy: Any = None) -> np.ndarray:
    """A 4x4 pose goal from a position (3,) and an orientation: ``quat`` (w, x, y, z) or ``rpy`` (roll,
    pitch, yaw in rad about the fixed x, y, z axes, as in URDF); exactly one of them."""
    if (quat is None) == (rpy is None):
        raise InvalidInputError("a pose needs exactly one orientation: a quaternion (w, x, y, z) or roll, pitch, "
                                "yaw")
    p = np.asarray(position, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InvalidInputError(f"a pose goal needs a finite position (x, y, z), got {np.asarray(position).tolist()}")
    m = np.eye(4)
    if quat is not None:
        q = np.asarray(quat, dtype=float).reshape(-1)
        if q.shape != (4,):
            raise InvalidInputError(f"a quaternion has 4 values (w, x, y, z), got {len(q)}")
        m[:3, :3] = quaternion_matrix(*q)
    else:
        r = np.asarray(rpy, dtype=float).reshape(-1)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise InvalidInputError(f"roll, pitch, yaw are 3 finite angles (rad), got {r.tolist()}")
        m[:3, :3] = rpy_matrix(*r)
    m[:3, 3] = p
    return m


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
    def parse(cls, goal: Any, *, reach: float, tol: float | None = None, rot_tol: float | None = None) -> Goal:
        """Read any accepted goal form (module docstring) for an arm of this ``reach``, filling in the
        default tolerances (``reach / 500``, 0.01 rad) and the rotation weight (``reach / (2 pi)``)."""
        rotation = None
        if isinstance(goal, pin.SE3):
            # C order, as for a matrix input: the same goal must give bit-identical sums downstream
            position, rotation = np.array(goal.translation, order="C"), np.array(goal.rotation, order="C")
        else:
            given = checks.real_array(goal, "goal", _GOAL_FORMS, finite=False)
            if given.shape == (4, 4):
                if not np.all(np.isfinite(given)) or not np.allclose(given[3], [0, 0, 0, 1]):
                    raise InvalidInputError(f"a 4x4 goal must be a finite homogeneous transform, got {given.tolist()}")
                position, rotation = np.array(given[:3, 3], order="C"), np.array(given[:3, :3], order="C")
            elif given.shape in ((2,), (3,)):
                position = np.append(given, 0.0) if given.shape == (2,) else given
            else:
                raise InvalidInputError(f"goal must be {_GOAL_FORMS}, got {checks.short_repr(goal)}")
        if not np.all(np.isfinite(position)):
            raise InvalidInputError(f"goal must be finite, got {position.tolist()}")
        if rotation is not None:
            rotation = np.ascontiguousarray(checks.rotation_matrix(rotation, "goal orientation"))
        tol = default_tol(reach) if tol is None else checks.positive(tol, "tol")
        rot_tol = DEFAULT_ROT_TOL if rot_tol is None else checks.positive(rot_tol, "rot_tol", "angle (rad)")
        return cls(position, rotation, tol, rot_tol, reach / (2 * math.pi))

    @property
    def swarm_target(self) -> float:
        """Cost at which the swarm may stop: both errors at their tolerances, weighted."""
        return self.tol + (self.rotation_weight * self.rot_tol if self.is_pose else 0.0)

    # ----------------------------------------------------------------- errors of tip poses
    def errors(self, pose: np.ndarray) -> tuple[float, float]:
        """(position error, orientation error in rad; 0 for a position goal) of one tip pose (4, 4)."""
        position = float(np.linalg.norm(pose[:3, 3] - self.position))
        return position, rotation_angle(self.rotation, pose[:3, :3]) if self.is_pose else 0.0

    def position_errors(self, positions: np.ndarray) -> np.ndarray:
        """(S,) distances of tip positions (S, 3) to the goal position."""
        d = positions - self.position
        return np.sqrt(np.einsum("ij,ij->i", d, d))  # 10x cheaper than np.linalg.norm at S = 60

    def met(self, position_error: float, rotation_error: float) -> bool:
        return position_error <= self.tol and rotation_error <= self.rot_tol

    def cost(self, position_error: Any, rotation_error: Any) -> Any:
        """The goal cost: position error plus the weighted orientation error (floats or arrays)."""
        return position_error + self.rotation_weight * rotation_error if self.is_pose else position_error

    # ----------------------------------------------------------------- for local solvers
    def residual_at(self, rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
        """World-frame residual of a tip at ``position`` (3,) with orientation ``rotation`` (3, 3):
        (3,) position, or (6,) position then weighted rotation (the log of R* R^T)."""
        dp = self.position - position
        if not self.is_pose:
            return dp
        omega = pin.log3(self.rotation @ rotation.T)  # rotation that takes R to R*, world frame
        return np.concatenate([dp, self.rotation_weight * omega])

    def jacobian_rows(self, tip_jacobian: np.ndarray) -> np.ndarray:
        """The rows of a (6, nq) world-aligned tip Jacobian that match :meth:`residual_at`."""
        J = tip_jacobian
        if not self.is_pose:
            return J[:3]
        return np.vstack([J[:3], self.rotation_weight * J[3:]])


class JointGoal:
    """A goal configuration instead of a tip goal: ``plan(robot, JointGoal(q), obstacles)`` checks that
    ``q`` is inside the limits and collision-free and plans a path to exactly it (no search); a
    continuous joint goes the short way, to the value a whole turn from ``q``'s where that is nearer the
    start (the same placement: ``plan.q`` holds the value reached).

    Args:
        q: (nq,) joint values (rad, or length unit for prismatic joints), or the name of one of the
            robot's :attr:`~armswarm.Robot.named_states` (``JointGoal("default")``).
    """

    def __init__(self, q: Any):
        self.q = q

    def __repr__(self) -> str:
        return f"JointGoal({np.asarray(self.q).tolist()!r})"

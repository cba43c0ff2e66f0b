"""The commanded tool motion of :func:`~armswarm.plan_cartesian`: straight segments between poses.

A :class:`ToolLine` holds the poses (the start's tip pose first) and answers what the tool should be
doing at a *line parameter* ``s`` in ``[0, n]`` (``n`` segments; segment ``k`` is ``s`` in
``[k, k + 1]``): its position moves linearly from pose ``k`` to pose ``k + 1`` and its orientation
turns along the shortest rotation between them (slerp: ``R_k exp(f log(R_k^T R_(k+1)))`` at the
fraction ``f``). It measures tip poses against that: the distance of a tip position to a segment (the
straight line as drawn, whatever the progress along it) and the angle between a tip orientation and
the slerp at the same parameter. Plain data: it never calls the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .. import checks
from ..errors import InvalidInputError
from ..goal import Goal

_POSE_FORMS = ("a position (x, y, z) (the orientation held), a 4x4 homogeneous matrix or a pin.SE3, or an (N, 3) "
               "array of positions or an (N, 4, 4) array of poses")


@dataclass(frozen=True)
class ToolLine:
    """Straight tool segments between ``poses`` (module docstring).

    Attributes:
        poses: (n + 1, 4, 4) the start's tip pose, then each commanded pose (world frame).
        rotation_weight: length units one radian of turning counts for in :attr:`lengths`.
    """

    poses: np.ndarray
    rotation_weight: float

    @property
    def n(self) -> int:
        """The number of segments."""
        return len(self.poses) - 1

    @property
    def distances(self) -> np.ndarray:
        """(n,) each segment's straight-line length (length unit)."""
        return np.linalg.norm(np.diff(self.poses[:, :3, 3], axis=0), axis=1)

    @property
    def angles(self) -> np.ndarray:
        """(n,) each segment's rotation angle (rad)."""
        R = self.poses[:, :3, :3]
        return np.array([float(np.linalg.norm(pin.log3(a.T @ b))) for a, b in zip(R[:-1], R[1:])])

    @property
    def lengths(self) -> np.ndarray:
        """(n,) each segment's length for :meth:`fraction`: its distance plus its angle x ``rotation_weight``
        (so that a pure rotation counts too)."""
        return self.distances + self.rotation_weight * self.angles

    def fraction(self, s: float) -> float:
        """The share (0..1) of the whole line's length done at line parameter ``s``."""
        lengths = self.lengths
        k = min(int(math.floor(s)), self.n - 1)
        done = float(lengths[:k].sum() + (s - k) * lengths[k])
        return min(1.0, max(0.0, done / float(lengths.sum())))

    def _split(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.n)
        k = np.minimum(np.floor(s).astype(np.intp), self.n - 1)
        return k, s - k

    def positions_at(self, s: Any) -> np.ndarray:
        """(S, 3) commanded tool positions at line parameters ``s`` (S,)."""
        k, f = self._split(np.atleast_1d(s))
        p = self.poses[:, :3, 3]
        return p[k] + f[:, None] * (p[k + 1] - p[k])

    def rotations_at(self, s: Any) -> np.ndarray:
        """(S, 3, 3) commanded tool orientations (slerp) at line parameters ``s`` (S,)."""
        k, f = self._split(np.atleast_1d(s))
        R = self.poses[:, :3, :3]
        out = np.empty((len(k), 3, 3))
        for leg in np.unique(k):
            sel = k == leg
            omega = pin.log3(R[leg].T @ R[leg + 1])
            out[sel] = [R[leg] @ pin.exp3(x * omega) for x in f[sel]]
        return out

    def pose_at(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) commanded at one line parameter."""
        return self.positions_at([s])[0], self.rotations_at([s])[0]

    def rotation_travel(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(S,) how far (rad) the commanded orientation turns between line parameters ``a`` and ``b``
        (S,) along the line (segment by segment)."""
        cumulative = np.concatenate([[0.0], np.cumsum(self.angles)])

        def at(s: np.ndarray) -> np.ndarray:
            k, f = self._split(s)
            return cumulative[k] + f * (cumulative[k + 1] - cumulative[k])

        return np.abs(at(np.atleast_1d(b)) - at(np.atleast_1d(a)))

    def distance_to_segments(self, points: np.ndarray, segments: Any) -> np.ndarray:
        """(S,) distance of each point (S, 3) to the nearest of the straight ``segments`` (indices)."""
        p = self.poses[:, :3, 3]
        best = np.full(len(points), np.inf)
        for k in np.unique(np.asarray(segments, dtype=np.intp)):
            a, d = p[k], p[k + 1] - p[k]
            dd = float(d @ d)
            f = np.zeros(len(points)) if dd == 0 else np.clip((points - a) @ d / dd, 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(points - (a + f[:, None] * d), axis=1))
        return best


def parse_line(poses: Any, start_pose: np.ndarray, reach: float, rotation_weight: float) -> ToolLine:
    """The :class:`ToolLine` from the start's tip pose (4, 4) through ``poses``: a sequence whose items
    are each a position (2 or 3 values; the orientation held from the pose before), a 4x4 matrix or a
    ``pin.SE3``, or one (N, 3) / (N, 4, 4) array. Each item is checked as a goal of :func:`armswarm.plan`
    is (finite; a rotation within 1e-4 of orthonormal is made exact).

    Raises:
        InvalidInputError: no pose, a pose of another form, not finite, or a line that never moves the tool.
    """
    items = _items(poses)
    out = [np.asarray(start_pose, dtype=float)]
    for i, item in enumerate(items):
        try:
            goal = Goal.parse(item, reach=reach)
        except InvalidInputError as exc:
            raise InvalidInputError(f"pose {i} of the line: {exc}") from None
        pose = np.eye(4)
        pose[:3, :3] = out[-1][:3, :3] if goal.rotation is None else goal.rotation
        pose[:3, 3] = goal.position
        out.append(pose)
    line = ToolLine(np.array(out), float(rotation_weight))
    if not line.lengths.sum() > 1e-12 * reach:  # rounding leaves a held rotation ~1e-17 rad off
        raise InvalidInputError("every pose of the line is the start's tip pose: there is no motion to follow; give "
                                "at least one pose that moves or turns the tool")
    return line


def _items(poses: Any) -> list[Any]:
    """``poses`` as a list of single poses (:func:`parse_line`)."""
    if isinstance(poses, pin.SE3):
        return [poses]
    if isinstance(poses, np.ndarray) or (isinstance(poses, (list, tuple)) and poses
                                         and all(isinstance(v, (int, float, np.number)) for v in poses)):
        arr = checks.real_array(poses, "poses", _POSE_FORMS, finite=False)
        if arr.size == 0:
            raise InvalidInputError(f"poses is empty: give at least one pose to move the tool to ({_POSE_FORMS})")
        if arr.ndim == 1 or arr.shape == (4, 4):
            return [arr]
        if (arr.ndim == 2 and arr.shape[1] in (2, 3)) or (arr.ndim == 3 and arr.shape[1:] == (4, 4)):
            return list(arr)
        raise InvalidInputError(f"poses must be {_POSE_FORMS}; got an array of shape {arr.shape}")
    if not isinstance(poses, (list, tuple)):
        raise InvalidInputError(f"poses must be {_POSE_FORMS}; got {checks.short_repr(poses)}")
    if not poses:
        raise InvalidInputError(f"poses is empty: give at least one pose to move the tool to ({_POSE_FORMS})")
    return list(poses)

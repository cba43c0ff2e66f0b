"""The kinematic chain of a serial arm: the joints that move the tip, its reach, and how far a joint step
can move any point of the arm; forward kinematics over a batch of configurations.

Everything here reads a ``pin.Model`` (after any joints were locked) and the tip's frame id. Joint ids
are Pinocchio's (0 is the universe); coordinates are Pinocchio configurations (``model.nq`` entries:
continuous joints as (cos, sin)) for :func:`forward`, and joint coordinates (one per movable joint, in
rad or the URDF's length unit) for the limits. Positions are in the world (URDF root) frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def is_prismatic(joint: pin.JointModel) -> bool:
    """True for a prismatic joint (along x, y, z or an unaligned axis)."""
    name = joint.shortname()
    return name.startswith("JointModelP") and name != "JointModelPlanar"


def chain_to(model: pin.Model, joint_id: int) -> list[int]:
    """The joint ids from the root to ``joint_id`` (included), root first; [] for the universe (0)."""
    chain = []
    while joint_id:
        chain.append(joint_id)
        joint_id = model.parents[joint_id]
    return chain[::-1]


def forward(model: pin.Model, data: pin.Data, Q_pin: np.ndarray, frame_id: int, *, pose: bool) -> np.ndarray:
    """Placements of one frame for each Pinocchio configuration (rows of ``Q_pin``).

    ``pose=True``: (S, 4, 4) homogeneous matrices; ``pose=False``: (S, 3) positions.
    """
    out = np.empty((len(Q_pin), 4, 4) if pose else (len(Q_pin), 3))
    part = "homogeneous" if pose else "translation"
    for s, q in enumerate(Q_pin):
        pin.forwardKinematics(model, data, q)
        out[s] = getattr(pin.updateFramePlacement(model, data, frame_id), part)
    return out


class KinematicChain:
    """The tip's chain of a serial arm and the bounds derived from its link lengths.

    Args:
        model: the kinematic model.
        tip_frame_id: the tip's frame.
        lower, upper: (nq,) joint-coordinate limits (prismatic travel enters the bounds).
        reference: a Pinocchio configuration at which the base position is read.

    Attributes:
        joints: joint ids from the root to the tip's parent joint.
        base_position: (3,) world position of the first joint's origin (it never moves).
        reach: an upper bound on the tip's distance from ``base_position``.
    """

    def __init__(self, model: pin.Model, tip_frame_id: int, lower: np.ndarray, upper: np.ndarray,
                 reference: np.ndarray):
        self.model = model
        self.tip_frame_id = tip_frame_id
        self._travel = np.maximum(np.abs(lower), np.abs(upper))  # the farthest a prismatic joint slides
        self.joints = chain_to(model, model.frames[tip_frame_id].parentJoint)
        data = model.createData()
        pin.forwardKinematics(model, data, reference)
        self.base_position = np.array(data.oMi[self.joints[0]].translation) if self.joints else np.zeros(3)
        # the first joint's origin does not move; every later link adds at most its length
        reach = float(np.linalg.norm(model.frames[tip_frame_id].placement.translation))
        reach += sum(self._link_bound(j) for j in self.joints[1:])
        reach += sum(self._travel[model.joints[j].idx_v] for j in self.joints if is_prismatic(model.joints[j]))
        self.reach = float(reach)

    def _link_bound(self, joint_id: int) -> float:
        """Length of the link from ``joint_id``'s parent joint to ``joint_id``."""
        return float(np.linalg.norm(self.model.jointPlacements[joint_id].translation))

    def depth(self, joint_id: int) -> int:
        """Number of joints from the root to ``joint_id`` (0 for the universe)."""
        return len(chain_to(self.model, joint_id))

    def _geometry_items(self, geometry: pin.GeometryModel) -> list[tuple[int, float]]:
        """(parent joint, bound on the distance from that joint's origin) of every collision geometry
        (its bounding sphere) and of the tip."""
        items = []
        for obj in geometry.geometryObjects:
            obj.geometry.computeLocalAABB()
            radius = float(obj.geometry.aabb_radius) + float(np.linalg.norm(obj.geometry.aabb_center))
            items.append((obj.parentJoint, float(np.linalg.norm(obj.placement.translation)) + radius))
        tip = self.model.frames[self.tip_frame_id]
        items.append((tip.parentJoint, float(np.linalg.norm(tip.placement.translation))))
        return items

    def workspace_radius(self, geometry: pin.GeometryModel) -> float:
        """A bound on the distance from the world origin of any point of the arm (its collision geometry
        and tip), whatever the configuration: link lengths and prismatic travel up to the universe."""
        model, best = self.model, 0.0
        for joint, dist in self._geometry_items(geometry):
            total, k = dist, joint
            while k:
                total += self._link_bound(k)
                if is_prismatic(model.joints[k]):
                    total += float(self._travel[model.joints[k].idx_v])
                k = model.parents[k]
            best = max(best, total)
        return best

    def point_radii(self, joint_id: int, distance: float) -> np.ndarray:
        """(nv,) per joint, how far a unit motion of that joint can move a point attached to ``joint_id``
        within ``distance`` of its origin: for each revolute joint up the chain, the distance bound plus
        the link lengths (and prismatic travel) between them; 1 for a prismatic joint up the chain; 0 for
        joints that do not move the point."""
        model = self.model
        radii = np.zeros(model.nv)
        total, k = distance, joint_id
        while k:
            joint = model.joints[k]
            radii[joint.idx_v] = 1.0 if is_prismatic(joint) else total
            total += self._link_bound(k)
            if is_prismatic(joint):
                total += float(self._travel[joint.idx_v])
            k = model.parents[k]
        return radii

    def motion_radii(self, geometry: pin.GeometryModel) -> np.ndarray:
        """(nq,) per joint, how far a unit joint motion can move any point of the arm (length unit / rad).

        A joint step ``dq`` moves any point by at most ``sum_j |dq_j| * r_j``, whatever the
        configuration. For a revolute joint, ``r_j`` bounds the distance from the joint's origin to
        any collision geometry (its bounding sphere) or the tip beyond it, from the link lengths and
        prismatic travel (:meth:`point_radii`); for a prismatic joint it is 1.
        """
        radii = np.zeros(self.model.nv)
        for joint, dist in self._geometry_items(geometry):
            radii = np.maximum(radii, self.point_radii(joint, dist))
        return radii

    def joint_positions(self, data: pin.Data) -> np.ndarray:
        """World positions of the chain's joint origins, then the tip, after ``forwardKinematics`` on ``data``."""
        points = [np.array(data.oMi[j].translation) for j in self.joints]
        points.append(np.array(pin.updateFramePlacement(self.model, data, self.tip_frame_id).translation))
        return np.array(points)


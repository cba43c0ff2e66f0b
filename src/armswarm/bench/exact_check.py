"""An independent exact check of IK answers: position and rotation error, collision, joint limits.

Same idea as :class:`armswarm.bench.ik.ExactChecker`, extended to pose goals and joint limits: its
own Pinocchio model and coal ``GeometryModel`` built here from the robot's URDF (exact collision
meshes), not armswarm's :class:`~armswarm.Robot` world. From the robot it takes only the problem's
definition: the URDF path, package folders, the movable joint names (the others are locked at their
neutral value: 0 for the Panda's fingers, as ``load_robot("panda")`` locks them), the tip frame and
the self-collision pairs (the SRDF's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..scene import Scene


@dataclass(frozen=True)
class Verdict:
    error: float           # tip position error (robot units)
    rot_error: float       # angle of the rotation error (rad); nan for a position goal
    collision: bool        # any robot/obstacle or self pair in contact (exact meshes)
    within_limits: bool
    ok: bool               # error <= tol, rot_error <= rot_tol (pose), no collision, within limits


def independent_model(robot, scene: Scene) -> tuple[pin.Model, pin.GeometryModel]:
    """A Pinocchio model and collision GeometryModel of ``robot`` among ``scene``'s obstacles, built
    afresh from the URDF (not armswarm's): the joints armswarm locks locked at their neutral value,
    every link against every obstacle, and armswarm's self-collision pairs (by name)."""
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    geometry = pin.buildGeomFromUrdf(model, str(robot.urdf_path), pin.COLLISION, package_dirs=list(robot.package_dirs))
    locked = [j for j in model.names[1:] if j not in robot.joint_names]
    if locked:
        model, (geometry,) = pin.buildReducedModel(model, [geometry], [model.getJointId(j) for j in locked],
                                                   pin.neutral(model))
    n_robot = geometry.ngeoms
    for name, obstacle in zip(scene.obstacle_names(), scene.obstacles):
        for k, (shape, placement) in enumerate(obstacle.pieces()):
            gid = geometry.addGeometryObject(pin.GeometryObject(f"{name}:{k}", 0, 0, placement, shape))
            for i in range(n_robot):
                geometry.addCollisionPair(pin.CollisionPair(i, gid))
    for a, b in robot.self_collision_pairs:
        geometry.addCollisionPair(pin.CollisionPair(geometry.getGeometryId(a), geometry.getGeometryId(b)))
    return model, geometry


class ExactPoseChecker:
    """Exact-mesh verdict on one configuration against a position (3,) or pose (4, 4) goal."""

    def __init__(self, robot, scene: Scene, limit_slack: float = 1e-9):
        model, geometry = independent_model(robot, scene)
        self.model = model
        self._joints = [model.joints[model.getJointId(j)] for j in robot.joint_names]
        self.geometry = geometry
        self.data, self.gdata = model.createData(), pin.GeometryData(geometry)
        for request in self.gdata.collisionRequests:
            # with contacts coal runs EPA on a penetration; without, coal 3.0.3 misses some deep
            # capsule-box penetrations (one armswarm answer in 125 Kinova pose goals slipped through so)
            request.enable_contact = True
        self.frame = model.getFrameId(robot.tip)
        self.limit_slack = limit_slack

    def to_pinocchio(self, q: np.ndarray) -> tuple[np.ndarray, bool]:
        """The model's configuration vector for the robot's joint angles, and whether they are within limits."""
        q = np.asarray(q, dtype=float)
        qp = pin.neutral(self.model)
        within = True
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for x, joint in zip(q, self._joints):
            if joint.nq == 2:  # continuous: (cos, sin), no limits
                qp[joint.idx_q:joint.idx_q + 2] = (np.cos(x), np.sin(x))
            else:
                qp[joint.idx_q] = x
                within &= bool(lo[joint.idx_q] - self.limit_slack <= x <= hi[joint.idx_q] + self.limit_slack)
        return qp, within

    def tip_pose(self, q: np.ndarray) -> np.ndarray:
        qp, _ = self.to_pinocchio(q)
        pin.framesForwardKinematics(self.model, self.data, qp)
        return self.data.oMf[self.frame].homogeneous.copy()

    def check(self, q, goal, tol: float, rot_tol: float | None = None) -> Verdict:
        if q is None or not np.all(np.isfinite(np.asarray(q, dtype=float))):
            return Verdict(float("nan"), float("nan"), True, False, False)
        qp, within = self.to_pinocchio(q)
        pin.framesForwardKinematics(self.model, self.data, qp)
        tip = self.data.oMf[self.frame]
        goal = np.asarray(goal, dtype=float)
        if goal.shape == (4, 4):
            error = float(np.linalg.norm(tip.translation - goal[:3, 3]))
            rot_error = float(np.linalg.norm(pin.log3(goal[:3, :3].T @ tip.rotation)))
            rot_ok = rot_error <= (0.01 if rot_tol is None else rot_tol)
        else:
            error, rot_error, rot_ok = float(np.linalg.norm(tip.translation - goal)), float("nan"), True
        collision = bool(pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, qp, True))
        return Verdict(error, rot_error, collision, within, bool(error <= tol and rot_ok and within and not collision))

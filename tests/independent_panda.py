"""An independent Panda for the tests: built here from its URDF with Pinocchio and coal, objects as coal shapes
placed by its forward kinematics (no armswarm collision code)."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

import armswarm as aw


class Independent:
    """The Panda (fingers locked at ``fingers`` m) from its URDF, and objects given as (name, coal shape, link,
    4x4 pose in the link frame)."""

    def __init__(self, robot: aw.Robot, objects=(), fingers: float = 0.0):
        model = pin.buildModelFromUrdf(str(robot.urdf_path))
        geometry = pin.buildGeomFromUrdf(model, str(robot.urdf_path), pin.COLLISION,
                                         package_dirs=list(robot.package_dirs))
        locked = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
        q_locked = pin.neutral(model)
        for j in locked:
            q_locked[model.joints[j].idx_q] = fingers
        self.model, (self.geometry,) = pin.buildReducedModel(model, [geometry], locked, q_locked)
        self.data = self.model.createData()
        self.objects = list(objects)

    def placed(self, q: np.ndarray) -> list[tuple[str, object, coal.Transform3s]]:
        """(link or object name, shape, world transform) of every robot geometry and object at ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        out = []
        for obj in self.geometry.geometryObjects:
            M = self.data.oMi[obj.parentJoint] * obj.placement
            out.append((self.model.frames[obj.parentFrame].name, obj.geometry, coal.Transform3s(M.rotation, M.translation)))
        for name, shape, link, T in self.objects:
            M = self.data.oMf[self.model.getFrameId(link)] * pin.SE3(T)
            out.append((name, shape, coal.Transform3s(M.rotation, M.translation)))
        return out

    def touching(self, q: np.ndarray, obstacles: dict[str, tuple[object, coal.Transform3s]]) -> set[tuple[str, str]]:
        """(link or object, obstacle) pairs in contact at ``q``."""
        out = set()
        for name, shape, M in self.placed(q):
            for ob, (ob_shape, ob_M) in obstacles.items():
                if coal.collide(shape, M, ob_shape, ob_M, coal.CollisionRequest(), coal.CollisionResult()):
                    out.add((name, ob))
        return out

    def object_touches(self, q: np.ndarray, name: str) -> set[str]:
        """The links that object ``name`` touches at ``q``."""
        placed = self.placed(q)
        _, shape, M = next(p for p in placed if p[0] == name)
        return {link for link, s, N in placed if link != name
                and coal.collide(shape, M, s, N, coal.CollisionRequest(), coal.CollisionResult())}


def coal_obstacles(obstacles) -> dict[str, tuple[object, coal.Transform3s]]:
    out = {}
    for ob in obstacles:
        if isinstance(ob, aw.Sphere):
            out[ob.name] = (coal.Sphere(ob.radius), coal.Transform3s(np.eye(3), np.array(ob.center)))
        else:
            out[ob.name] = (coal.Box(*ob.size), coal.Transform3s(np.array(ob.rotation), np.array(ob.center)))
    return out

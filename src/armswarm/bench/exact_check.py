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


# ------------------------------------------------------------------------------------------ paths
@dataclass(frozen=True)
class PathVerdict:
    """The exact verdict on a whole path (:meth:`ExactPathChecker.check_path`)."""

    ends_ok: bool              # path[0] is the start and path[-1] the goal (configuration or tip pose)
    within_limits: bool        # every waypoint inside the URDF's joint limits
    free: bool                 # no sample in contact (robot/obstacle or an SRDF-enabled self pair)
    samples: int               # configurations checked (every segment at most ``step`` apart per joint)
    colliding_samples: int
    max_penetration: float     # deepest signed-distance penetration over the colliding samples (0: touching)
    first_collision: str       # "segment k: geomA / geomB" of the first colliding sample, "" when free
    goal_error: float          # tip position error at path[-1] (pose goals; nan for joint goals)
    goal_rot_error: float      # rotation angle error at path[-1] (pose goals; nan for joint goals)

    @property
    def valid(self) -> bool:
        return self.ends_ok and self.within_limits and self.free


class ExactPathChecker:
    """An independent exact check of whole paths, built from files alone (not armswarm's Robot or Scene).

    Its own Pinocchio model and coal ``GeometryModel`` from the URDF (exact collision meshes as
    Pinocchio loads them, the joints not in ``joint_names`` locked at their neutral value), the
    obstacles as given (coal shapes with world placements: ``coal.Box``, true ``coal.Cylinder``,
    ``coal.Sphere``), every robot geometry against every obstacle, and self-collision between every
    two robot geometries on different links minus the SRDF's ``disable_collisions`` pairs (read here
    from the SRDF's XML). Any contact counts (security margin 0, touching is colliding); the depth of
    a colliding sample is the deepest over its pairs in contact of coal's signed distance and of the
    contacts' penetration depths (coal's mesh-mesh distance stops at 0).
    """

    def __init__(self, urdf_path, joint_names, obstacles, *, srdf_path=None, package_dirs=(), tip: str | None = None,
                 limit_slack: float = 1e-6):
        import xml.etree.ElementTree as ET
        from pathlib import Path

        import coal

        urdf_path = Path(urdf_path)
        dirs = [str(d) for d in package_dirs] + [str(urdf_path.parent)]
        model = pin.buildModelFromUrdf(str(urdf_path))
        geometry = pin.buildGeomFromUrdf(model, str(urdf_path), pin.COLLISION, package_dirs=dirs)
        locked = [j for j in model.names[1:] if j not in joint_names]
        if locked:
            model, (geometry,) = pin.buildReducedModel(model, [geometry], [model.getJointId(j) for j in locked],
                                                       pin.neutral(model))
        missing = [j for j in joint_names if not model.existJointName(j)]
        if missing:
            raise ValueError(f"{urdf_path} has no joint {missing[0]!r}")
        joints = [model.joints[model.getJointId(j)] for j in joint_names]
        if any(j.nq != 1 for j in joints):
            raise ValueError("the exact path checker takes one coordinate per joint (no continuous joints)")
        self._idx = np.array([j.idx_q for j in joints])
        self.model, self.joint_names = model, list(joint_names)
        self.lower = model.lowerPositionLimit[self._idx] - limit_slack
        self.upper = model.upperPositionLimit[self._idx] + limit_slack
        n_robot = geometry.ngeoms
        links = [model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        disabled: set[frozenset[str]] = set()
        if srdf_path is not None:
            for el in ET.parse(str(srdf_path)).getroot().iter("disable_collisions"):
                disabled.add(frozenset((el.get("link1"), el.get("link2"))))
        for a in range(n_robot):
            for b in range(a + 1, n_robot):
                if links[a] != links[b] and frozenset((links[a], links[b])) not in disabled:
                    geometry.addCollisionPair(pin.CollisionPair(a, b))
        self.self_pairs = len(geometry.collisionPairs)
        for k, (name, shape, placement) in enumerate(obstacles):
            if not isinstance(shape, coal.CollisionGeometry):
                raise TypeError(f"obstacle {name!r} must be a coal shape, got {type(shape).__name__}")
            gid = geometry.addGeometryObject(pin.GeometryObject(f"obstacle:{name}:{k}", 0, 0, placement, shape))
            for i in range(n_robot):
                geometry.addCollisionPair(pin.CollisionPair(i, gid))
        self.geometry = geometry
        self.data, self.gdata = model.createData(), pin.GeometryData(geometry)
        for request in self.gdata.collisionRequests:
            request.enable_contact = True  # coal runs EPA on penetrations (see ExactPoseChecker)
            request.security_margin = 0.0
        for request in self.gdata.distanceRequests:
            request.enable_signed_distance = True
        self._q = pin.neutral(model)
        self.tip = None if tip is None else model.getFrameId(tip)

    def _config(self, q) -> np.ndarray:
        self._q[self._idx] = q
        return self._q

    def collides(self, q) -> bool:
        return bool(pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, self._config(q), True))

    def penetration(self, q) -> tuple[float, str]:
        """(deepest penetration >= 0, "geomA / geomB" of that pair) over the pairs in contact at ``q``;
        (nan, "") when nothing touches."""
        pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, self._config(q), False)
        names = [g.name for g in self.geometry.geometryObjects]
        deepest, where = -np.inf, ""
        for k, pair in enumerate(self.geometry.collisionPairs):
            result = self.gdata.collisionResults[k]
            if result.isCollision():
                # signed distance (shape pairs); between two meshes coal's distance stops at 0, so the
                # contacts' penetration depths (negative inside) count too
                depth = -pin.computeDistance(self.geometry, self.gdata, k).min_distance
                for j in range(result.numContacts()):
                    depth = max(depth, -result.getContact(j).penetration_depth)
                if depth > deepest:
                    deepest, where = depth, f"{names[pair.first]} / {names[pair.second]}"
        return (float(max(deepest, 0.0)), where) if where else (float("nan"), "")

    def tip_pose(self, q, frame: str | None = None) -> np.ndarray:
        """The placement (4, 4) of ``frame`` (default: the checker's tip) at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, self._config(q))
        return self.data.oMf[self.tip if frame is None else self.model.getFrameId(frame)].homogeneous.copy()

    def check_path(self, path, start, goal, *, step: float, ends_atol: float = 1e-5, tol: float = 1e-3,
                   rot_tol: float = 0.01, frame: str | None = None) -> PathVerdict:
        """The verdict on ``path`` (K, nq) from ``start`` to ``goal``: a configuration (nq,), or a pose
        (4, 4) of the tip (or ``frame``) met within ``tol`` / ``rot_tol``. Every segment is sampled at
        most ``step`` apart on every joint, its end points included."""
        path = np.asarray(path, dtype=float)
        goal = np.asarray(goal, dtype=float)
        if path.ndim != 2 or path.shape[1] != len(self.joint_names) or len(path) < 1 or not np.all(np.isfinite(path)):
            return PathVerdict(False, False, False, 0, 0, float("nan"), "not a path", float("nan"), float("nan"))
        ends_ok = bool(np.allclose(path[0], start, rtol=0, atol=ends_atol))
        goal_error = goal_rot_error = float("nan")
        if goal.shape == (4, 4):
            tip = self.tip_pose(path[-1], frame)
            goal_error = float(np.linalg.norm(tip[:3, 3] - goal[:3, 3]))
            goal_rot_error = float(np.linalg.norm(pin.log3(goal[:3, :3].T @ tip[:3, :3])))
            ends_ok &= goal_error <= tol and goal_rot_error <= rot_tol
        else:
            ends_ok &= bool(np.allclose(path[-1], goal, rtol=0, atol=ends_atol))
        within = bool(np.all((path >= self.lower) & (path <= self.upper)))
        samples = colliding = 0
        deepest, first = float("nan"), ""
        segments = [(path[0], path[0])] if len(path) == 1 else zip(path[:-1], path[1:])
        for k, (a, b) in enumerate(segments):
            n = max(1, int(np.ceil(float(np.abs(b - a).max()) / step)))
            for s in np.linspace(0.0, 1.0, n + 1)[(1 if k else 0):]:  # a segment's start is the previous one's end
                q = a + s * (b - a)
                samples += 1
                if self.collides(q):
                    colliding += 1
                    depth, where = self.penetration(q)
                    if not first:
                        first = f"segment {k}: {where}"
                    deepest = depth if not np.isfinite(deepest) else max(deepest, depth)
        return PathVerdict(ends_ok, within, colliding == 0, samples, colliding, deepest, first, goal_error,
                           goal_rot_error)

"""Peer IK systems for the clutter benchmark. Each ``solve(goal, seed)`` returns ``(q, claimed_success,
evaluations or None)`` with ``q`` in the robot's joint order (or None when the peer returns nothing).

Every peer is set up once per scene by ``set_scene(scene)`` (not timed) and imported lazily, so the
test suite needs none of them:

* ``klampt`` (``pip install klampt``): ``klampt.model.ik.solve_global`` with 100 random restarts from
  random starts (``startRandom=True``), 1000 iterations per solve, and a feasibility test on Klampt's
  own collision: the robot's self-collision over the same link pairs armswarm checks (the SRDF's),
  and every link against the scene's boxes as Klampt terrains. Klampt's tolerance bounds each axis of
  the residual, so it gets ``tol / sqrt(3)`` for a Euclidean position bound (and in pose mode
  ``min(tol, rot_tol) / sqrt(3)``, one tolerance for both parts). Its URDF import wants a fixed world
  root link, keeps only the first ``<collision>`` of each link and trips on ``mimic`` joints, so it
  loads a cleaned copy written to a cache folder: a ``world`` root link, the locked joints (the
  Panda's fingers) made fixed at 0 and their ``mimic`` dropped, ``package://`` meshes made absolute
  paths, and every link with several collision shapes (the Panda's fingers: 4 boxes each) or with a
  capsule (``<collision_checking><capsule>``, the bundled Kinova) given one merged triangle mesh of
  all its shapes (trimesh; round shapes as slightly circumscribing polyhedra, so conservative).
* ``pyroboplan`` (``pip install --no-deps pyroboplan`` and ``pip install plyfile``): its
  ``DifferentialIk`` with default options (200 iterations a try, damping 1e-3, step sizes 0.1-0.5)
  and 10 retries, with its own collision checking on a Pinocchio model of the robot (joints locked
  as armswarm locks them) plus the scene's obstacles as coal shapes and the same self-collision pairs.
  It solves pose goals only (an SE(3) target); for a position goal each of the 1 + 10 tries targets
  the goal position with the orientation the tip has at the try's random start (as its own retries
  do, the first start is any random state, the next ones random collision-free states) and accepts
  any orientation (``max_rotation_error = inf``).
* ``dls-restarts`` (:func:`dls_restarts`): random-restart damped-least-squares IK on Pinocchio, joint
  limits by clipping, collision checked only after convergence (what most Python toolkits do), at
  most 50 restarts; ``scipy-de`` (:func:`scipy_de`): ``scipy.optimize.differential_evolution
  (vectorized=True)`` on armswarm's goal objective. Both on the convex-hull search robot, position
  goals only.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..goal import Goal
from ..objective import GoalObjective
from ..robot import Robot
from ..scene import Box, Scene, Sphere

_CACHE = Path(tempfile.gettempdir()) / "armswarm-peers"
_KLAMPT_URDF_VERSION = "2"  # part of the cache key: bump when klampt_urdf writes something else


def _link_of(geometry_name: str) -> str:
    """Pinocchio names a link's k-th collision shape '<link>_<k>'."""
    return geometry_name.rsplit("_", 1)[0]


def _seed32(seed: int) -> int:
    return int(np.random.SeedSequence(int(seed)).generate_state(1)[0])


# ------------------------------------------------------------------------------------------ Klamp't
def _resolve_mesh(filename: str, urdf_dir: Path, package_dirs) -> str:
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        for d in package_dirs:
            candidate = Path(d) / rest
            if candidate.is_file():
                return str(candidate.resolve())
        raise FileNotFoundError(f"cannot resolve {filename} in {list(package_dirs)}")
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    path = Path(filename)
    return str((path if path.is_absolute() else urdf_dir / path).resolve())


def _origin_matrix(element) -> np.ndarray:
    import trimesh

    T = np.eye(4)
    origin = element.find("origin")
    if origin is not None:
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        T = trimesh.transformations.euler_matrix(*rpy, "sxyz")
        T[:3, 3] = xyz
    return T


def _collision_mesh(collision, capsule: bool, urdf_dir: Path, package_dirs):
    import trimesh

    geometry = collision.find("geometry")
    shape = geometry[0]
    # round shapes become slightly circumscribing polyhedra, so that Klamp't's collision with them is
    # conservative (an inscribed tessellation let a Kinova link 24 um into a wall in a trial run)
    if shape.tag == "box":
        mesh = trimesh.creation.box([float(v) for v in shape.get("size").split()])
    elif shape.tag == "sphere":
        mesh = trimesh.creation.icosphere(3, 1.01 * float(shape.get("radius")))
    elif shape.tag == "cylinder":
        r, length = float(shape.get("radius")), float(shape.get("length"))
        mesh = trimesh.creation.capsule(length, r / math.cos(math.pi / 24) ** 2, count=[24, 24]) if capsule else \
            trimesh.creation.cylinder(r / math.cos(math.pi / 32), length, sections=32)
    elif shape.tag == "mesh":
        mesh = trimesh.load(_resolve_mesh(shape.get("filename"), urdf_dir, package_dirs), force="mesh")
        if shape.get("scale"):
            mesh.apply_scale([float(v) for v in shape.get("scale").split()])
    else:
        raise ValueError(f"unsupported URDF collision geometry {shape.tag!r}")
    mesh.apply_transform(_origin_matrix(collision))
    return mesh


def klampt_urdf(robot, cache_dir: str | Path = _CACHE) -> tuple[Path, list[str]]:
    """A Klamp't-ready copy of ``robot``'s URDF (see the module docstring) and the child link of each of
    the robot's joints, in the robot's joint order."""
    import trimesh

    text = Path(robot.urdf_path).read_text()
    key = hashlib.sha1((text + repr(robot.joint_names) + _KLAMPT_URDF_VERSION).encode()).hexdigest()[:12]
    out_dir = Path(cache_dir) / f"klampt-{robot.name}-{key}"
    out = out_dir / "robot.urdf"
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    child_links = [joints[name].find("child").get("link") for name in robot.joint_names]
    if out.is_file():
        return out, child_links
    out_dir.mkdir(parents=True, exist_ok=True)
    urdf_dir = Path(robot.urdf_path).parent
    for name, joint in joints.items():
        for mimic in joint.findall("mimic"):
            joint.remove(mimic)
        if name not in robot.joint_names and joint.get("type") != "fixed":
            joint.set("type", "fixed")  # locked at 0, as load_robot locks the Panda's fingers
            for tag in ("limit", "axis", "dynamics", "safety_controller", "calibration"):
                for el in joint.findall(tag):
                    joint.remove(el)
    for link in root.findall("link"):
        collisions = link.findall("collision")
        capsules = {c.get("name") for cc in link.findall("collision_checking") for c in cc.findall("capsule")}
        for cc in link.findall("collision_checking"):
            link.remove(cc)
        if len(collisions) > 1 or capsules:
            meshes = [_collision_mesh(c, c.get("name") in capsules, urdf_dir, robot.package_dirs) for c in collisions]
            path = out_dir / f"{link.get('name')}_collision.stl"
            trimesh.util.concatenate(meshes).export(path)
            for c in collisions:
                link.remove(c)
            merged = ET.SubElement(link, "collision")
            ET.SubElement(ET.SubElement(merged, "geometry"), "mesh", filename=str(path))
        for element in link.iter("mesh"):
            if not Path(element.get("filename")).is_absolute() or element.get("filename").startswith("package:"):
                element.set("filename", _resolve_mesh(element.get("filename"), urdf_dir, robot.package_dirs))
    children = {j.find("child").get("link") for j in joints.values()}
    base = next(link.get("name") for link in root.findall("link") if link.get("name") not in children)
    if base != "world":
        root.insert(0, ET.Element("link", name="world"))
        joint = ET.SubElement(root, "joint", name="armswarm_world_joint", type="fixed")
        ET.SubElement(joint, "parent", link="world")
        ET.SubElement(joint, "child", link=base)
        ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    out.write_text(ET.tostring(root, encoding="unicode"))
    return out, child_links


class KlamptPeer:
    name = "klampt"
    supports = ("position", "pose")

    def __init__(self, robot, mode: str, tol: float, rot_tol: float = 0.01, *, restarts: int = 100,
                 iters: int = 1000, cache_dir: str | Path = _CACHE):
        import klampt  # noqa: F401  (fails early and clearly when it is missing)

        self.robot, self.mode, self.tol, self.rot_tol = robot, mode, tol, rot_tol
        self.restarts, self.iters = restarts, iters
        self.urdf, self._child_links = klampt_urdf(robot, cache_dir)
        self.world = None

    def set_scene(self, scene: Scene) -> None:
        from klampt import GeometricPrimitive, Geometry3D, WorldModel

        world = WorldModel()
        if not world.loadRobot(str(self.urdf)):
            raise RuntimeError(f"Klamp't could not load {self.urdf}")
        kr = world.robot(0)
        self.dofs = [kr.link(name).getIndex() for name in self._child_links]
        self.tip = kr.link(self.robot.tip)
        # self-collision: exactly the pairs armswarm checks (the SRDF's), by link
        index = {kr.link(i).getName(): i for i in range(kr.numLinks())}
        for i in range(kr.numLinks()):
            for j in range(i + 1, kr.numLinks()):
                kr.enableSelfCollision(i, j, False)
        for a, b in self.robot.self_collision_pairs:
            kr.enableSelfCollision(index[_link_of(a)], index[_link_of(b)], True)
        self.link_geometries = [kr.link(i).geometry() for i in range(kr.numLinks())
                                if not kr.link(i).geometry().empty()]
        self.obstacles = []
        for k, ob in enumerate(scene.obstacles):
            prim = GeometricPrimitive()
            if isinstance(ob, Box) and np.allclose(np.array(ob.rotation), np.eye(3)):
                c, s = np.array(ob.center), np.array(ob.size)
                prim.setAABB((c - s / 2).tolist(), (c + s / 2).tolist())
            elif isinstance(ob, Sphere):
                prim.setSphere(list(ob.center), ob.radius)
            else:
                raise NotImplementedError(f"the Klamp't peer converts axis-aligned boxes and spheres, not {ob!r}")
            terrain = world.makeTerrain(f"obstacle{k}")
            terrain.geometry().set(Geometry3D(prim))
            self.obstacles.append(terrain.geometry())
        self.world, self.kr = world, kr

    def feasible(self) -> bool:
        if self.kr.selfCollides():
            return False
        return not any(g.collides(o) for g in self.link_geometries for o in self.obstacles)

    def config_of(self, q) -> list[float]:
        config = self.kr.getConfig()
        for d, x in zip(self.dofs, q):
            config[d] = float(x)
        return config

    def solve(self, goal, seed: int):
        from klampt import robotsim
        from klampt.math import so3
        from klampt.model import ik

        goal = np.asarray(goal, dtype=float)
        if goal.shape == (4, 4):
            objective = ik.objective(self.tip, R=so3.from_matrix(goal[:3, :3].tolist()), t=goal[:3, 3].tolist())
            tol = min(self.tol, self.rot_tol) / math.sqrt(3)
        else:
            objective = ik.objective(self.tip, local=[0.0, 0.0, 0.0], world=goal.tolist())
            tol = self.tol / math.sqrt(3)
        robotsim.set_random_seed(_seed32(seed) % 2**31)
        ok = ik.solve_global(objective, iters=self.iters, tol=tol, activeDofs=self.dofs, numRestarts=self.restarts,
                             feasibilityCheck=self.feasible, startRandom=True)
        config = self.kr.getConfig()
        return np.array([config[d] for d in self.dofs]), bool(ok), None


# ---------------------------------------------------------------------------------------- pyroboplan
class PyroboplanPeer:
    name = "pyroboplan"
    supports = ("position", "pose")

    def __init__(self, robot, mode: str, tol: float, rot_tol: float = 0.01, *, retries: int = 10):
        import pyroboplan  # noqa: F401

        self.robot, self.mode, self.tol, self.rot_tol, self.retries = robot, mode, tol, rot_tol, retries

    def set_scene(self, scene: Scene) -> None:
        from .exact_check import independent_model

        robot = self.robot
        model, geometry = independent_model(robot, scene)
        if model.nq != robot.nq:
            raise NotImplementedError("the pyroboplan peer needs one coordinate per joint (no continuous joints)")
        self.model, self.geometry = model, geometry
        self.data = model.createData()

    def _solver(self, seed: int, retries: int, rot_tol: float):
        from pyroboplan.ik.differential_ik import DifferentialIk, DifferentialIkOptions

        options = DifferentialIkOptions(max_retries=retries, max_translation_error=self.tol,
                                        max_rotation_error=rot_tol, rng_seed=seed)
        return DifferentialIk(self.model, collision_model=self.geometry, options=options)

    def solve(self, goal, seed: int):
        import pinocchio as pin
        from pyroboplan.core.utils import get_random_collision_free_state, get_random_state

        goal = np.asarray(goal, dtype=float)
        seed = _seed32(seed)
        if goal.shape == (4, 4):
            q = self._solver(seed, self.retries, self.rot_tol).solve(self.robot.tip, pin.SE3(goal[:3, :3], goal[:3, 3]))
            return (None if q is None else np.array(q)), q is not None, None
        # position goal: orientation free (see the module docstring)
        frame = self.model.getFrameId(self.robot.tip)
        np.random.seed(seed)
        for attempt in range(self.retries + 1):
            q0 = get_random_state(self.model) if attempt == 0 else \
                get_random_collision_free_state(self.model, self.geometry)
            if q0 is None:
                q0 = get_random_state(self.model)
            pin.framesForwardKinematics(self.model, self.data, q0)
            target = pin.SE3(self.data.oMf[frame].rotation.copy(), goal)
            q = self._solver((seed + attempt + 1) % 2**32, 0, math.inf).solve(self.robot.tip, target, init_state=q0)
            if q is not None:
                return np.array(q), True, None
        return None, False, None


# ------------------------------------------------------------------------- baselines on armswarm's robot
def dls_restarts(robot: Robot, scene: Scene, goal: np.ndarray, tol: float, rng: np.random.Generator,
                 restarts: int = 50, steps: int = 100) -> tuple[np.ndarray, bool]:
    """Random-restart DLS IK, collision checked after convergence. Returns (q, success)."""
    best = None
    for _ in range(restarts):
        q = rng.uniform(robot.lower, robot.upper)
        for _ in range(steps):
            e = goal - robot.fk(q)
            if np.linalg.norm(e) <= tol:
                break
            J = robot.tip_jacobian(q)[:3]
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e), robot.lower, robot.upper)
        if np.linalg.norm(goal - robot.fk(q)) <= tol:
            best = q
            if not robot.in_collision(q, scene):
                return q, True
    return (best if best is not None else q), False


def scipy_de(robot: Robot, scene: Scene, goal: np.ndarray, tol: float, seed: int) -> tuple[np.ndarray, bool, int]:
    from scipy.optimize import differential_evolution

    objective = GoalObjective(robot.collision_world(scene), Goal.parse(goal, reach=robot.reach, tol=tol))

    def stop(intermediate_result) -> bool:  # scipy passes an OptimizeResult to a parameter of this name
        return intermediate_result.fun <= tol

    res = differential_evolution(lambda X: objective(np.ascontiguousarray(X.T)),
                                 np.column_stack([robot.lower, robot.upper]), popsize=max(1, 60 // robot.nq),
                                 maxiter=500, tol=0, atol=0, polish=False, vectorized=True, updating="deferred",
                                 seed=np.random.default_rng(seed), callback=stop)
    q = np.asarray(res.x)
    ok = float(np.linalg.norm(robot.fk(q) - goal)) <= tol and not robot.in_collision(q, scene)
    return q, ok, objective.n_evals



class DlsRestartsPeer:
    name = "dls-restarts"
    supports = ("position",)

    def __init__(self, robot, mode: str, tol: float, rot_tol: float = 0.01):
        from ..problem import search_robot

        self.searcher, self.tol = search_robot(robot, "auto"), tol

    def set_scene(self, scene: Scene) -> None:
        self.scene = scene

    def solve(self, goal, seed: int):
        q, ok = dls_restarts(self.searcher, self.scene, np.asarray(goal, dtype=float), self.tol,
                             np.random.default_rng(seed))
        return q, ok, None


class ScipyDePeer(DlsRestartsPeer):
    name = "scipy-de"

    def solve(self, goal, seed: int):
        return scipy_de(self.searcher, self.scene, np.asarray(goal, dtype=float), self.tol, seed)


PEERS = {cls.name: cls for cls in (KlamptPeer, PyroboplanPeer, DlsRestartsPeer, ScipyDePeer)}

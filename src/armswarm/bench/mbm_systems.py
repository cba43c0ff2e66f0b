"""The systems ``armswarm bench mbm`` times (``armswarm.bench.mbm``): armswarm's ``plan()`` and its peers
roboplan and VAMP, each building its own environment from the parsed scene inside its timed call."""

from __future__ import annotations

import importlib.util
import math
import time
from collections.abc import Iterable, Sequence

import numpy as np

from ..errors import InvalidInputError, UnknownChoiceError
from .mbm_problems import ROBOT, MBMProblem, joint_names, primitives

SYSTEMS = ("armswarm", "armswarm-pose", "armswarm-ompl", "roboplan", "vamp")
ALIASES = {"ompl": "armswarm-ompl"}


def check_systems(systems: Iterable[str] | str) -> list[str]:
    """``systems`` (names or aliases, or one comma-separated string) checked, duplicates dropped."""
    if isinstance(systems, str):
        systems = [s.strip() for s in systems.split(",") if s.strip()]
    out = []
    for s in systems:
        s = ALIASES.get(s, s)
        if s not in SYSTEMS:
            raise UnknownChoiceError("MBM system", s, [*SYSTEMS, *ALIASES])
        out.append(s)
    if not out:
        raise InvalidInputError("no MBM system given")
    return list(dict.fromkeys(out))


class ArmswarmSystem:
    """``plan()`` with its defaults (``options`` on top), on a joint goal or on its ``tip`` pose (``pose``)."""

    def __init__(self, name: str, pose: bool = False, tip: str | None = None, **options):
        self.name, self.pose, self.tip, self.options = name, pose, tip, options
        self.robot = self._load()

    def _load(self):
        from ..library import load_robot

        return load_robot(ROBOT, tip=self.tip)

    def warm_up(self, problems: Sequence[MBMProblem]) -> None:
        """The timed robot's own caches (hulls, fast model: a program loads its robot once) on an empty scene,
        then imports and compilation on a throwaway robot with the first problem of each scenario (so that no
        scene cache carries over into the timed run)."""
        from ..scene import Scene

        self._plan(problems[0], Scene([]), 0)
        timed, self.robot = self.robot, self._load()
        try:
            for scenario in dict.fromkeys(p.scenario for p in problems):
                self.solve(next(p for p in problems if p.scenario == scenario), 0)
        finally:
            self.robot = timed

    def goal(self, problem: MBMProblem) -> np.ndarray:
        """The problem's joint goal, or its tip pose (4 x 4) for the pose system."""
        return self.robot.fk_pose(problem.goal) if self.pose else problem.goal

    def _plan(self, problem: MBMProblem, scene, seed: int, goal=None):
        from ..goal import JointGoal
        from ..planner import plan

        goal = self.goal(problem) if goal is None else goal
        return plan(self.robot, goal if self.pose else JointGoal(goal), scene, start=problem.start, seed=seed,
                    **self.options)

    def solve(self, problem: MBMProblem, seed: int) -> dict:
        """One timed plan: the scene read from the message and ``plan()``; the answer as the run records it."""
        from ..scene import Scene

        goal = self.goal(problem)  # the problem's definition: outside the timing
        t0 = time.perf_counter()
        p = self._plan(problem, Scene.from_moveit(problem.scene), seed, goal)
        elapsed = time.perf_counter() - t0
        info = p.path_info
        return {"path": p.path if p.success else None, "time_s": elapsed, "status": p.status,
                "planner_time_s": math.nan if info is None else info.time_s, "plan_time_s": p.time_s,
                "iterations": "" if info is None else info.iterations, "method": "" if info is None else info.method,
                "message": "" if p.success else p.message, "tol": p.tol, "rot_tol": p.rot_tol or 0.01,
                "frame": self.robot.tip}


class RoboplanSystem:
    """roboplan's RRT-Connect and path shortcutting on its own scene of the URDF, SRDF and primitives."""

    name = "roboplan"

    def __init__(self, budget_s: float):
        from roboplan import core, rrt

        from ..library import robot_path

        self.core, self.rrt, self.budget_s = core, rrt, budget_s
        urdf = robot_path(ROBOT)
        srdf = urdf.with_suffix(".srdf")
        self.scene = core.Scene("mbm", core.loadUrdfSceneDescription(str(urdf), [str(urdf.parent)]))
        self.scene.importSrdf(srdf.read_text())
        self.names = joint_names()
        self.group = "armswarm_mbm_arm"
        self.scene.addGroup(self.group, self.names)
        self._added: list[str] = []

    def warm_up(self, problems: Sequence[MBMProblem]) -> None:
        self.solve(problems[0], 0)

    def solve(self, problem: MBMProblem, seed: int) -> dict:
        core, rrt = self.core, self.rrt
        for name in self._added:  # the previous problem's obstacles: cleanup, not timed
            self.scene.removeGeometry(name)
        self._added = []
        colour = np.array([0.5, 0.5, 0.5, 1.0])
        t0 = time.perf_counter()
        for k, prim in enumerate(primitives(problem.scene)):
            name = f"mbm_{k}"
            tform = np.asfortranarray(prim.pose)
            if prim.kind == "box":
                self.scene.addBoxGeometry(name, "universe", core.Box(*prim.dims), tform, colour)
            elif prim.kind == "cylinder":
                self.scene.addCylinderGeometry(name, "universe", core.Cylinder(prim.dims[1], prim.dims[0]), tform,
                                               colour)
            else:
                self.scene.addSphereGeometry(name, "universe", core.Sphere(prim.dims[0]), tform, colour)
            self._added.append(name)
        if len(self._added) > 1:  # obstacles touch each other (a box's walls): not the robot's business
            self.scene.setCollisions([(a, b) for i, a in enumerate(self._added) for b in self._added[i + 1:]], False)
        options = rrt.RRTOptions(group_name=self.group, rrt_connect=True, max_planning_time=self.budget_s,
                                 max_nodes=1_000_000)
        planner = rrt.RRT(self.scene, options)
        planner.setRngSeed(seed % 2**31)
        path, message = None, ""
        try:
            raw = planner.plan(core.JointConfiguration(self.names, problem.start),
                               core.JointConfiguration(self.names, problem.goal))
        except (RuntimeError, ValueError) as exc:  # roboplan raises on an invalid start or goal
            raw, message = None, str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if raw is not None and len(raw.positions):
            shortcutter = core.PathShortcutter(self.scene, core.PathShortcuttingOptions(group_name=self.group,
                                                                                        seed=seed % 2**31))
            path = np.array(shortcutter.shortcut(raw).positions, dtype=float)
        elif not message:
            message = "no path (time limit or node limit)"
        elapsed = time.perf_counter() - t0
        return {"path": path, "time_s": elapsed, "status": "solved" if path is not None else "no_path",
                "planner_time_s": math.nan, "iterations": "", "method": "rrt-connect+shortcut", "message": message}


class VampSystem:
    """VAMP's RRT-Connect and simplification (its sphere model of the Panda, SIMD collision checks)."""

    name = "vamp"

    def __init__(self):
        import vamp

        self.vamp = vamp
        self.vm, self.planner, self.ps, self.ss = vamp.configure_robot_and_planner_with_kwargs("panda", "rrtc")

    def warm_up(self, problems: Sequence[MBMProblem]) -> None:
        self.solve(problems[0], 0)

    def environment(self, problem: MBMProblem):
        """VAMP's environment, as its own MBM loader builds it (``vamp.problem_dict_to_vamp``)."""
        import pinocchio as pin

        vamp = self.vamp
        env = vamp.Environment()
        for prim in primitives(problem.scene):
            center = prim.pose[:3, 3].tolist()
            euler = pin.rpy.matrixToRpy(prim.pose[:3, :3]).tolist()  # R = Rz Ry Rx, scipy's as_euler("xyz")
            if prim.kind == "box":
                env.add_cuboid(vamp.Cuboid(center, euler, [d / 2 for d in prim.dims]))
            elif prim.kind == "cylinder" and problem.scenario == "box":  # VAMP's loader: a box around the can
                length, radius = prim.dims
                env.add_cuboid(vamp.Cuboid(center, euler, [radius, radius, length / 2]))
            elif prim.kind == "cylinder":
                length, radius = prim.dims
                env.add_capsule(vamp.Cylinder(center, euler, radius, length))
            else:
                env.add_sphere(vamp.Sphere(center, prim.dims[0]))
        return env

    def solve(self, problem: MBMProblem, seed: int) -> dict:
        t0 = time.perf_counter()
        env = self.environment(problem)
        res = self.planner(problem.start, problem.goal, env, self.ps, self.vm.halton())
        path, own_ns = None, res.nanoseconds
        if res.solved:
            simplified = self.vm.simplify(res.path, env, self.ss, self.vm.halton())
            path, own_ns = np.asarray(simplified.path.numpy(), dtype=float), own_ns + simplified.nanoseconds
        elapsed = time.perf_counter() - t0
        return {"path": path, "time_s": elapsed, "status": "solved" if res.solved else "no_path",
                "planner_time_s": own_ns * 1e-9, "iterations": res.iterations, "method": "rrtc+simplify",
                "message": "" if res.solved else "not solved (start or goal invalid under its sphere model, or "
                                                 "the iteration limit)"}


def unavailable(system: str) -> str | None:
    """Why ``system`` cannot run here (a missing optional package), or None."""
    if system == "armswarm-ompl":
        from ..path.ompl_backend import ompl_available

        return None if ompl_available() else "ompl is not installed (extra 'ompl': pip install 'armswarm[ompl]')"
    module = {"roboplan": "roboplan", "vamp": "vamp"}.get(system)
    if module is not None and importlib.util.find_spec(module) is None:
        return f"{module} is not installed (pip install {module})"
    return None


def make_system(name: str, budget_s: float | None = None):
    """The system called ``name`` (roboplan's time limit: ``budget_s``, else armswarm's path budget)."""
    if name == "armswarm":
        return ArmswarmSystem(name)
    if name == "armswarm-pose":
        return ArmswarmSystem(name, pose=True)
    if name == "armswarm-ompl":
        return ArmswarmSystem(name, path_planner="ompl:RRTConnect")
    if name == "roboplan":
        from ..settings import PlanSettings

        return RoboplanSystem(PlanSettings().path_time_budget_s if budget_s is None else budget_s)
    if name == "vamp":
        return VampSystem()
    raise UnknownChoiceError("MBM system", name, SYSTEMS)

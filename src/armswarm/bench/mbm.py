"""``armswarm bench mbm``: MotionBenchMaker problems for the Panda, armswarm against its peers, interleaved.

MotionBenchMaker (Chamzas et al., RA-L 2022) is the field's standard arm motion-planning benchmark, here in
the form VAMP ships it (KavrakiLab/vamp ``resources/panda``, Apache-2.0): per scenario (``table_pick``,
``box``, ``bookshelf_small``, ``cage``) 100 problems, each a MoveIt planning scene (boxes and cylinders)
and a motion-plan request (a start state and a joint-space goal), for the robowflex Panda, bundled as
``load_robot("mbm-panda")``.

Problems (:func:`load_problems`) are read from ``problems.tar.bz2`` (``problems/<scenario>_panda/
scene00NN.yaml`` + ``request00NN.yaml``) or from a folder of ``<scenario>_panda/`` folders; by default from
``$ARMSWARM_MBM``, else ``../shared/mbm`` beside the repository. ``per_scenario=N`` takes problems 1..N of
each scenario.

Systems, problem by problem (problem i with every system before problem i + 1, so that the machine's load
hits all alike); every time is the wall time of the system's whole Python call, building its environment
from the parsed scene YAML included:

* ``armswarm``: ``Scene.from_moveit(scene)`` and ``plan(robot, JointGoal(goal), scene, start=start,
  seed=...)`` with every default (the path, its proof and its timing);
* ``armswarm-pose``: the same with the goal configuration's tip pose (``robot.fk_pose(goal)``, the grasp
  target between the open fingers) as the goal: armswarm's IK picks the goal configuration, then the path;
* ``armswarm-ompl`` (``ompl`` on the command line): ``armswarm`` with ``path_planner="ompl:RRTConnect"``;
* ``roboplan``: its RRT-Connect (``RRTOptions(rrt_connect=True)``, time limit = armswarm's
  ``path_time_budget_s``) and its ``PathShortcutter``, on its own Pinocchio + coal scene of the URDF,
  the SRDF and the scene's boxes and cylinders;
* ``vamp``: VAMP's RRT-Connect and simplification on its sphere model of the same Panda
  (``configure_robot_and_planner_with_kwargs("panda", "rrtc")``), the environment built as VAMP's own
  loader does: boxes as cuboids, cylinders as capsules, except in ``box`` where it over-approximates
  cylinders by boxes (a top-down grasp of the can).

Each system solves the first problem (armswarm: of each scenario) untimed before the run (imports,
compilation; armswarm on a separate robot object, so that no scene cache carries over, after the timed
robot's own set-up on an empty scene). Every returned path of every system is
re-checked by :class:`~armswarm.bench.exact_check.ExactPathChecker`: a Pinocchio + coal model built here
from the URDF (exact meshes), the scene's primitives read from the YAML here (true cylinders), the SRDF's
self-collision exceptions; each segment sampled at most 0.5 degree apart per joint, any contact counted,
the deepest penetration reported; ``path[0]`` must be the start and ``path[-1]`` the goal (for pose goals:
the tip within the plan's tolerances). ``valid`` = a path was returned and passed all of that.

Outputs (:func:`write_outputs`): ``mbm.csv`` (one row per system and problem), ``mbm.md`` (per system and
scenario, with VAMP's published figures beside the measured ones) and ``mbm_times.png`` (wall-time
distributions, log scale; needs matplotlib, extra ``bench``).
"""

from __future__ import annotations

import csv
import gc
import importlib.util
import math
import os
import re
import sys
import tarfile
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError, UnknownChoiceError
from ..tables import markdown_table

SCENARIOS = ("table_pick", "box", "bookshelf_small", "cage")
SYSTEMS = ("armswarm", "armswarm-pose", "armswarm-ompl", "roboplan", "vamp")
ALIASES = {"ompl": "armswarm-ompl"}
ROBOT = "mbm-panda"
DENSE_STEP_RAD = math.radians(0.5)
ENDS_ATOL = 1e-5  # rad: VAMP computes in float32
_FILE = re.compile(r"(?:^|/)([A-Za-z0-9_]+)_panda/(scene|request)(\d+)\.ya?ml$")

#: VAMP's own published figures (resources/README.md of KavrakiLab/vamp), quoted in the Markdown.
VAMP_PUBLISHED = ("VAMP's published figures (KavrakiLab/vamp resources/README.md; RRT-Connect with its "
                  "simplification, the same Panda, all seven MBM scenarios, 700 problems, AMD Ryzen 9 7950X): "
                  "699 of 700 problems valid and solved; total time (planning + simplification) median 99 µs, "
                  "mean 144 µs, 95th percentile 442 µs; planning alone median 35 µs; 104 planning iterations "
                  "(median). The VAMP paper (Thomason, Kingston, Kavraki, ICRA 2024) reports this as more than "
                  "500x faster than OMPL's planners in MoveIt on the same problems. Those times are of the C++ "
                  "planning calls; the times here are of the whole Python call, building the environment included.")


# ------------------------------------------------------------------------------------------ problems
@dataclass(frozen=True, eq=False)
class MBMProblem:
    scenario: str
    index: int
    scene: dict            # the planning scene message, as parsed from its YAML
    start: np.ndarray      # (7,) panda_joint1..7
    goal: np.ndarray       # (7,)

    @property
    def name(self) -> str:
        return f"{self.scenario}/{self.index:04d}"


def joint_names() -> list[str]:
    return [f"panda_joint{i}" for i in range(1, 8)]


def default_source() -> Path:
    """``$ARMSWARM_MBM``, else ``../shared/mbm`` relative to the repository root."""
    env = os.environ.get("ARMSWARM_MBM")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3].parent / "shared" / "mbm"


def _resolve(source: str | os.PathLike | None) -> Path:
    """The tarball or the folder of ``<scenario>_panda/`` folders that ``source`` names."""
    path = default_source() if source is None else Path(source)
    how = ("(from $ARMSWARM_MBM)" if os.environ.get("ARMSWARM_MBM") else "(the default, ../shared/mbm beside the "
           "repository; set ARMSWARM_MBM or pass --problems)") if source is None else ""
    where = f"{path} {how}".strip()
    if path.is_file():
        return path
    if path.is_dir():
        if any(p.is_dir() and p.name.endswith("_panda") for p in path.iterdir()):
            return path
        for candidate in (path / "problems", path / "problems.tar.bz2"):
            if candidate.exists():
                return _resolve(candidate)
        raise InvalidInputError(f"MotionBenchMaker problems: {where} holds no <scenario>_panda/ folders, problems/ "
                                "folder or problems.tar.bz2")
    raise InvalidInputError(f"MotionBenchMaker problems not found: {where} does not exist; give problems.tar.bz2 "
                            "or a folder of <scenario>_panda/ folders")


def _load_yaml(text: str | bytes, what: str) -> Any:
    import yaml

    try:
        return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as exc:
        raise InvalidInputError(f"cannot parse {what}: {exc}") from None


def _files(path: Path, scenarios: Sequence[str]) -> dict[tuple[str, int, str], tuple[str, Any]]:
    """(scenario, index, kind) -> (where, reader) for every scene/request file of ``scenarios``."""
    out: dict[tuple[str, int, str], tuple[str, Any]] = {}
    if path.is_dir():
        for scenario in scenarios:
            for f in sorted((path / f"{scenario}_panda").glob("*.y*ml")):
                m = _FILE.search(f"{scenario}_panda/{f.name}")
                if m:
                    out[(scenario, int(m.group(3)), m.group(2))] = (str(f), f.read_bytes)
        return out
    try:
        tar = tarfile.open(path, "r:*")
    except (tarfile.TarError, OSError) as exc:
        raise InvalidInputError(f"MotionBenchMaker problems: cannot read {path} as a tar archive: {exc}") from None
    with tar:
        for member in tar.getmembers():
            m = _FILE.search(member.name)
            if m and member.isfile() and m.group(1) in scenarios:
                data = tar.extractfile(member).read()
                out[(m.group(1), int(m.group(3)), m.group(2))] = (f"{path}:{member.name}", lambda d=data: d)
    return out


def load_problems(source: str | os.PathLike | None = None, scenarios: Sequence[str] = SCENARIOS,
                  per_scenario: int | None = None) -> list[MBMProblem]:
    """The problems of ``scenarios`` (1..``per_scenario`` of each, all when None), in scenario order."""
    scenarios = check_scenarios(scenarios)
    path = _resolve(source)
    files = _files(path, scenarios)
    names = joint_names()
    problems = []
    for scenario in scenarios:
        indices = sorted({i for (s, i, kind) in files if s == scenario and (s, i, "request") in files
                          and (s, i, "scene") in files})
        if not indices:
            raise InvalidInputError(f"MotionBenchMaker problems: {path} has no {scenario}_panda/scene*.yaml with "
                                    "its request*.yaml")
        for i in indices[:per_scenario]:
            where, read = files[(scenario, i, "request")]
            request = _load_yaml(read(), where)
            try:
                start, goal = parse_request(request, names)
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where}: {exc}") from None
            where, read = files[(scenario, i, "scene")]
            scene = _load_yaml(read(), where)
            if not isinstance(scene, Mapping):
                raise InvalidInputError(f"{where}: a planning scene is a mapping, got {type(scene).__name__}")
            problems.append(MBMProblem(scenario, i, dict(scene), start, goal))
    return problems


def parse_request(request: Any, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(start, goal) of a MoveIt MotionPlanRequest (as parsed YAML) for the joints ``names``, in that order:
    ``start_state.joint_state`` (``name[]``, ``position[]``) and ``goal_constraints[0].joint_constraints[]``
    (``joint_name``, ``position``). Other joints (the Panda's fixed fingers) are ignored."""
    if not isinstance(request, Mapping):
        raise InvalidInputError(f"a motion-plan request is a mapping, got {type(request).__name__}")
    state = (request.get("start_state") or {}).get("joint_state") if isinstance(request.get("start_state"),
                                                                                Mapping) else None
    if not isinstance(state, Mapping) or not isinstance(state.get("name"), list) or \
            not isinstance(state.get("position"), list):
        raise InvalidInputError("the request has no start_state.joint_state with name[] and position[]")
    if len(state["name"]) != len(state["position"]):
        raise InvalidInputError(f"start_state.joint_state has {len(state['name'])} names but "
                                f"{len(state['position'])} positions")
    start_by_name = dict(zip(state["name"], state["position"]))
    constraints = request.get("goal_constraints")
    if not isinstance(constraints, list) or not constraints or not isinstance(constraints[0], Mapping) or \
            not isinstance(constraints[0].get("joint_constraints"), list):
        raise InvalidInputError("the request has no goal_constraints[0].joint_constraints (a joint-space goal)")
    goal_by_name = {}
    for c in constraints[0]["joint_constraints"]:
        if not isinstance(c, Mapping) or "joint_name" not in c or "position" not in c:
            raise InvalidInputError(f"a joint constraint needs joint_name and position, got {c!r}")
        goal_by_name[c["joint_name"]] = c["position"]
    out = []
    for what, by_name in (("start_state.joint_state", start_by_name), ("goal_constraints[0]", goal_by_name)):
        missing = [n for n in names if n not in by_name]
        if missing:
            raise InvalidInputError(f"{what} has no value for {missing[0]} (it names {', '.join(map(str, by_name))})")
        try:
            q = np.array([float(by_name[n]) for n in names])
        except (TypeError, ValueError):
            raise InvalidInputError(f"{what}: joint values must be numbers") from None
        if not np.all(np.isfinite(q)):
            raise InvalidInputError(f"{what}: joint values must be finite, got {q.tolist()}")
        out.append(q)
    return out[0], out[1]


def check_scenarios(scenarios: Iterable[str] | str) -> list[str]:
    """``scenarios`` (names, or one comma-separated string) checked, duplicates dropped."""
    if isinstance(scenarios, str):
        scenarios = [s.strip() for s in scenarios.split(",") if s.strip()]
    scenarios = list(scenarios)
    for s in scenarios:
        if s not in SCENARIOS:
            raise UnknownChoiceError("MBM scenario", s, SCENARIOS)
    if not scenarios:
        raise InvalidInputError("no MBM scenario given")
    return list(dict.fromkeys(scenarios))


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


# ------------------------------------------------------------------------------------------ primitives
@dataclass(frozen=True)
class Primitive:
    """One solid primitive of a scene, in the world frame (read from the message here, independently of
    :mod:`armswarm.moveit`)."""

    name: str
    kind: str                  # box | cylinder | sphere
    dims: tuple[float, ...]    # box: full sides x, y, z; cylinder: length (height), radius; sphere: radius
    pose: np.ndarray           # (4, 4)

    def coal_shape(self):
        import coal

        if self.kind == "box":
            return coal.Box(*self.dims)
        if self.kind == "cylinder":
            return coal.Cylinder(self.dims[1], self.dims[0])
        return coal.Sphere(self.dims[0])


def _transform(pose: Any) -> np.ndarray:
    T = np.eye(4)
    if not pose:
        return T
    import pinocchio as pin

    x, y, z, w = (float(v) for v in pose.get("orientation", (0, 0, 0, 1)))
    quat = pin.Quaternion(w, x, y, z)
    quat.normalize()
    T[:3, :3] = quat.toRotationMatrix()
    T[:3, 3] = [float(v) for v in pose.get("position", (0, 0, 0))]
    return T


def primitives(scene: Mapping) -> list[Primitive]:
    """The boxes, cylinders and spheres of a PlanningScene message (``world.collision_objects``), a
    primitive's pose composed with its object's ``pose`` when that is given."""
    out = []
    kinds = {1: "box", 2: "sphere", 3: "cylinder"}
    for k, obj in enumerate((scene.get("world") or {}).get("collision_objects") or []):
        outer = _transform(obj.get("pose"))
        prims = obj.get("primitives") or []
        for j, (prim, pose) in enumerate(zip(prims, obj.get("primitive_poses") or [])):
            kind = kinds.get(prim.get("type"), prim.get("type"))
            if kind not in ("box", "cylinder", "sphere"):
                raise InvalidInputError(f"collision object {obj.get('id', k)!r}: primitive type {kind!r} is not a "
                                        "box, cylinder or sphere")
            name = str(obj.get("id", f"object{k}")) + (f"/{j}" if len(prims) > 1 else "")
            out.append(Primitive(name, kind, tuple(float(v) for v in prim["dimensions"]), outer @ _transform(pose)))
    return out


# ------------------------------------------------------------------------------------------ systems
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
        return self.robot.fk_pose(problem.goal) if self.pose else problem.goal

    def _plan(self, problem: MBMProblem, scene, seed: int, goal=None):
        from ..goal import JointGoal
        from ..planner import plan

        goal = self.goal(problem) if goal is None else goal
        return plan(self.robot, goal if self.pose else JointGoal(goal), scene, start=problem.start, seed=seed,
                    **self.options)

    def solve(self, problem: MBMProblem, seed: int) -> dict:
        from ..scene import Scene

        goal = self.goal(problem)  # the problem's definition: outside the timing
        t0 = time.perf_counter()
        p = self._plan(problem, Scene.from_moveit(problem.scene), seed, goal)
        elapsed = time.perf_counter() - t0
        info = p.path_info
        return {"path": p.path if p.success else None, "time_s": elapsed, "status": p.status,
                "planner_time_s": math.nan if info is None else info.time_s,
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


# ------------------------------------------------------------------------------------------ the run
def exact_checker(problem: MBMProblem):
    """The independent exact checker of ``problem``'s scene (:class:`ExactPathChecker`)."""
    import pinocchio as pin

    from ..library import robot_path
    from .exact_check import ExactPathChecker

    urdf = robot_path(ROBOT)
    obstacles = [(p.name, p.coal_shape(), pin.SE3(p.pose)) for p in primitives(problem.scene)]
    return ExactPathChecker(urdf, joint_names(), obstacles, srdf_path=urdf.with_suffix(".srdf"),
                            tip="panda_grasptarget")


def path_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def _task_seed(seed: int, problem: MBMProblem, system: str) -> int:
    return int(np.random.SeedSequence([seed, SCENARIOS.index(problem.scenario), problem.index,
                                       SYSTEMS.index(system)]).generate_state(1)[0])


def _row(system, problem: MBMProblem, out: dict, checker, goal) -> dict:
    path = out["path"]
    path = None if path is None or len(path) == 0 else np.asarray(path, dtype=float)
    row = {"system": system.name, "scenario": problem.scenario, "problem": problem.index, "found": path is not None}
    if path is not None:
        v = checker.check_path(path, problem.start, goal, step=DENSE_STEP_RAD, ends_atol=ENDS_ATOL,
                               tol=out.get("tol", 1e-3), rot_tol=out.get("rot_tol", 0.01), frame=out.get("frame"))
        row.update(valid=v.valid, exact_free=v.free, ends_ok=v.ends_ok, within_limits=v.within_limits,
                   colliding_samples=v.colliding_samples, samples=v.samples,
                   max_penetration_mm=v.max_penetration * 1e3, first_collision=v.first_collision,
                   goal_error_mm=v.goal_error * 1e3, goal_rot_error=v.goal_rot_error)
    else:
        row.update(valid=False, exact_free="", ends_ok="", within_limits="", colliding_samples="", samples=0,
                   max_penetration_mm=math.nan, first_collision="", goal_error_mm=math.nan, goal_rot_error=math.nan)
    row.update(time_ms=out["time_s"] * 1e3, planner_time_ms=out["planner_time_s"] * 1e3,
               length_rad=path_length(path) if path is not None else math.nan,
               waypoints=0 if path is None else len(path), status=out["status"], method=out["method"],
               iterations=out["iterations"], message=out["message"])
    return row


def run(problems: Sequence[MBMProblem], systems: Sequence[str] = SYSTEMS, seed: int = 0, progress: Any = False,
        left_out: dict[str, str] | None = None) -> list[dict]:
    """One row per system and problem (module docstring). Systems whose package is missing are left out,
    said on stderr and recorded in ``left_out`` (name -> reason) when given."""
    from ..progress import progress_bar

    left_out = {} if left_out is None else left_out
    solvers = []
    for name in check_systems(systems):
        why = unavailable(name)
        if why is None:
            try:
                solvers.append(make_system(name))
            except ImportError as exc:
                why = f"cannot be imported: {exc}"
        if why is not None:
            left_out[name] = why
            print(f"bench mbm: {name} left out: {why}", file=sys.stderr)
    if not problems or not solvers:
        return []
    if progress:
        print(f"bench mbm: {len(problems)} problems x {len(solvers)} systems; warming up (untimed) ...",
              file=sys.stderr, flush=True)
    for system in solvers:
        system.warm_up(problems)
    rows = []
    with progress_bar(len(problems) * len(solvers), "bench mbm", "plan", progress) as bar:
        for i, problem in enumerate(problems):
            checker = exact_checker(problem)
            # a seeded shuffle of the order, so that no system always runs right after the same one (the
            # first call after a long OMPL run is several ms slower, whatever it is)
            order = np.random.default_rng([seed, i]).permutation(len(solvers)) if i else range(len(solvers))
            for system in (solvers[k] for k in order):
                gc.collect()  # the previous system's garbage is not collected in this one's time
                out = system.solve(problem, _task_seed(seed, problem, system.name))
                goal = system.goal(problem) if getattr(system, "pose", False) else problem.goal
                rows.append(_row(system, problem, out, checker, goal))
                bar.update(1)
    return rows


# ------------------------------------------------------------------------------------------ outputs
def summarise(rows: Sequence[dict]) -> list[dict]:
    out = []
    for scenario in [*dict.fromkeys(r["scenario"] for r in rows), "all"]:
        for system in dict.fromkeys(r["system"] for r in rows):
            sel = [r for r in rows if r["system"] == system and (scenario == "all" or r["scenario"] == scenario)]
            if not sel:
                continue
            t = np.array([r["time_ms"] for r in sel])
            valid = [r for r in sel if r["valid"]]
            own = [r["planner_time_ms"] for r in sel if math.isfinite(r["planner_time_ms"])]
            out.append({"scenario": scenario, "system": system, "problems": len(sel),
                        "found": sum(bool(r["found"]) for r in sel), "valid": len(valid),
                        "colliding": sum(r["found"] and r["exact_free"] is False for r in sel),
                        "bad_ends": sum(r["found"] and r["ends_ok"] is False for r in sel),
                        "median_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)),
                        "median_own_ms": float(np.median(own)) if own else math.nan,
                        "median_length": float(np.median([r["length_rad"] for r in valid])) if valid else math.nan})
    return out


def _ms(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.3f}" if x < 1 else f"{x:.1f}" if x < 100 else f"{x:.0f}"


def summary_table(summary: Sequence[dict]) -> str:
    header = ("scenario", "system", "problems", "path found", "exact-collision-free (valid)", "colliding paths",
              "median wall (ms)", "p95 wall (ms)", "median own timer (ms)", "median length (rad)")
    return markdown_table(header, ([s["scenario"], s["system"], s["problems"], s["found"],
                                    f"{s['valid']} ({100 * s['valid'] / s['problems']:.0f}%)", s["colliding"],
                                    _ms(s["median_ms"]), _ms(s["p95_ms"]), _ms(s["median_own_ms"]),
                                    "-" if not math.isfinite(s["median_length"]) else f"{s['median_length']:.2f}"]
                                   for s in summary), left=2)


def markdown(rows: Sequence[dict], left_out: Mapping[str, str] | None = None, title: str = "") -> str:
    """The Markdown summary: the table, the paths the exact checker refused, what was left out, VAMP's
    published figures."""
    parts = [f"### {title}" if title else "", ""] if title else []
    problems = len({(r["scenario"], r["problem"]) for r in rows})
    parts += [f"{problems} MotionBenchMaker problems (robowflex Panda, `mbm-panda`); wall time of each system's "
              "whole Python call (its environment built from the parsed scene included, after one untimed "
              "warm-up); every returned path re-checked on the exact meshes (independent Pinocchio + coal model, "
              "true cylinders, SRDF self-collision exceptions, at most 0.5 degree per joint between samples, any "
              "contact counts), start and goal checked. Own timer: what the system itself reports (armswarm: its "
              "path stage, `plan.path_info.time_s`; VAMP: planning + simplification, its nanoseconds, as in its "
              "published figures). Path length: joint-space, rad, over valid paths. The order of the systems "
              "is shuffled (seeded) from problem to problem.", ""]
    parts.append(summary_table(summarise(rows)) if rows else "(no rows)")
    bad = [r for r in rows if r["found"] and not r["valid"]]
    if bad:
        parts += ["", "Returned paths the exact checker refused:", ""]
        parts.append(markdown_table(
            ("system", "problem", "collision-free", "ends ok", "within limits", "colliding samples",
             "deepest penetration (mm)", "first contact"),
            ([r["system"], f"{r['scenario']}/{r['problem']:04d}", r["exact_free"], r["ends_ok"], r["within_limits"],
              f"{r['colliding_samples']}/{r['samples']}",
              "-" if not math.isfinite(r["max_penetration_mm"]) else f"{r['max_penetration_mm']:.2f}",
              r["first_collision"] or "-"] for r in bad), left=2))
    failed = [r for r in rows if not r["found"]]
    if failed:
        parts += ["", "No path returned: " + "; ".join(
            f"{r['system']} {r['scenario']}/{r['problem']:04d} ({r['status']}"
            + (f": {_first_clause(r['message'])}" if r["message"] else "") + ")" for r in failed[:20])
            + (f"; and {len(failed) - 20} more" if len(failed) > 20 else "") + "."]
    if left_out:
        parts += ["", "Left out here: " + "; ".join(f"{k} ({v})" for k, v in left_out.items()) + "."]
    parts += ["", VAMP_PUBLISHED, ""]
    return "\n".join(parts)


def _first_clause(message: str, limit: int = 160) -> str:
    """The start of a failure message, up to its first ';' (and at most ``limit`` characters)."""
    text = message.split("; ")[0].strip().rstrip(".")
    return text if len(text) <= limit else text[:limit - 1].rstrip() + "…"


def plot(rows: Sequence[dict], path: str | Path, title: str = "") -> bool:
    """Wall-time distributions per system (log scale), one colour per scenario; False without matplotlib."""
    try:
        import matplotlib
    except ImportError:
        return False
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    systems = list(dict.fromkeys(r["system"] for r in rows))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    colours = dict(zip(scenarios, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(systems) + 2), 5))
    data = [[r["time_ms"] for r in rows if r["system"] == s] for s in systems]
    ax.boxplot(data, whis=(5, 95), showfliers=False)
    ax.set_xticks(range(1, len(systems) + 1), systems)
    jitter = np.random.default_rng(0)
    for k, system in enumerate(systems, 1):
        sel = [r for r in rows if r["system"] == system]
        x = k + jitter.uniform(-0.2, 0.2, len(sel))
        ax.scatter(x, [r["time_ms"] for r in sel], s=14, alpha=0.8, c=[colours[r["scenario"]] for r in sel])
        bad = [j for j, r in enumerate(sel) if not r["valid"]]
        ax.scatter(x[bad], [sel[j]["time_ms"] for j in bad], s=50, marker="x", color="black", linewidths=1.2)
    for scenario in scenarios:
        ax.scatter([], [], s=14, color=colours[scenario], label=scenario)
    if any(not r["valid"] for r in rows):
        ax.scatter([], [], s=50, marker="x", color="black", label="no valid path (none, or refused by the exact check)")
    ax.set_yscale("log")
    ax.set_ylabel("wall time per problem (ms, log scale)")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or "MotionBenchMaker, Panda: wall time per problem (box: 5-95%)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def write_outputs(rows: Sequence[dict], out_dir: str | Path, left_out: Mapping[str, str] | None = None,
                  stem: str = "mbm", title: str = "") -> dict[str, Path]:
    """``<stem>.csv``, ``<stem>.md`` and (with matplotlib) ``<stem>_times.png`` in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / f"{stem}.csv", "md": out / f"{stem}.md"}
    fields = list(dict.fromkeys(k for r in rows for k in r)) or ["system", "scenario", "problem"]
    with paths["csv"].open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    paths["md"].write_text(markdown(rows, left_out, title))
    if rows and plot(rows, out / f"{stem}_times.png"):
        paths["png"] = out / f"{stem}_times.png"
    return paths

"""The MotionBenchMaker problems (``armswarm.bench.mbm``): the problem files, their requests' start and goal, and
the scenes' solid primitives, read here independently of :mod:`armswarm.moveit`.

Problems are read from ``problems.tar.bz2`` (``problems/<scenario>_panda/scene00NN.yaml`` +
``request00NN.yaml``) or from a folder of ``<scenario>_panda/`` folders; by default from ``$ARMSWARM_MBM``,
else ``../shared/mbm`` beside the repository.
"""

from __future__ import annotations

import os
import re
import tarfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError, UnknownChoiceError

SCENARIOS = ("table_pick", "box", "bookshelf_small", "cage")
ROBOT = "mbm-panda"
_FILE = re.compile(r"(?:^|/)([A-Za-z0-9_]+)_panda/(scene|request)(\d+)\.ya?ml$")


@dataclass(frozen=True, eq=False)
class MBMProblem:
    """One problem: a scenario's planning scene and its request's start and joint goal."""

    scenario: str
    index: int
    scene: dict            # the planning scene message, as parsed from its YAML
    start: np.ndarray      # (7,) panda_joint1..7
    goal: np.ndarray       # (7,)

    @property
    def name(self) -> str:
        return f"{self.scenario}/{self.index:04d}"


def joint_names() -> list[str]:
    """The Panda's arm joints, in the order of every start, goal and path here."""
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

"""MoveIt planning scenes in: PlanningScene messages as YAML (or the dict they parse to) and MoveIt's
``.scene`` text format, read into the plain data of a scene file (``{"name", "obstacles": [...]}``,
:mod:`armswarm.scene`), which ``Scene.from_moveit`` turns into a :class:`~armswarm.scene.Scene`.

What is read, from a PlanningScene message (``world.collision_objects``; a bare ``collision_objects``
list or a single CollisionObject also works):

* each collision object's optional ``pose`` and its ``primitives`` with their ``primitive_poses``
  (a primitive's pose is relative to the object's pose when that is given, as in MoveIt);
* primitives ``box`` (``dimensions`` = full side lengths x, y, z), ``sphere`` (``[radius]``) and
  ``cylinder`` (``[height, radius]``, axis along the primitive's z), by name or by the message's
  numbers (1, 2, 3);
* poses as ``position`` [x, y, z] and ``orientation`` [x, y, z, w] (ROS order, scalar last), or as
  the messages' mappings ``{x: .., y: .., z: ..}`` / ``{x: .., y: .., z: .., w: ..}``.

Everything is in the world frame, the robot's root at the origin: an object whose ``header.frame_id``
names another frame is refused (``world_frames`` names the frames that are the world). Meshes, planes,
cones, octomaps and attached objects are refused with a message that says so; so is an object that is
removed or moved (``operation`` other than ADD/APPEND: a scene *diff*, not a scene).

The ``.scene`` text format (``PlanningScene::saveGeometryToStream``): the scene name, then per object a
line ``* id``, its pose (two lines, ``x y z`` and ``qx qy qz qw``; older files omit it), the number of
shapes, and per shape its type line, its dimensions (box ``x y z``; sphere ``r``; cylinder ``radius
length``), its pose (two lines) and a colour line; then the object's subframes (new format), and a
final ``.``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .checks import plain_floats, scene_file_text
from .checks import short_repr as _short
from .errors import SceneError

#: Frame ids read as the world frame (an object's ``header.frame_id``); others are refused.
WORLD_FRAMES = ("", "world", "/world", "map", "/map")
# shape_msgs/SolidPrimitive type numbers
_PRIMITIVE_NUMBERS = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone", 5: "prism"}
_UNSUPPORTED_SHAPES = {
    "cone": "a cone (no exact cone obstacle here: replace it by a cylinder that contains it)",
    "prism": "a SolidPrimitive prism (give it as an armswarm Prism in a TOML scene)",
    "mesh": "a mesh (MoveIt scene files with meshes are not read: export the mesh to a file and use an "
            "armswarm Mesh obstacle in a TOML/JSON scene)",
    "plane": "a plane (an infinite half-space: give the floor as a large Box)",
}


# ------------------------------------------------------------------------------------------ poses
Rotation = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Pose = tuple[Rotation, tuple[float, float, float]]  # (rotation, position) in plain floats
_IDENTITY: Rotation = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ORIGIN = (0.0, 0.0, 0.0)


def _numbers(value: Any, count: int, what: str, keys: str) -> tuple[float, ...]:
    """``count`` finite numbers from a list or a mapping with ``keys`` (``"xyz"``, ``"xyzw"``)."""
    if isinstance(value, Mapping):
        missing = [k for k in keys if k not in value]
        if missing:
            raise SceneError(f"{what} needs the fields {', '.join(keys)}; missing {', '.join(missing)} in "
                             f"{_short(value)}")
        value = [value[k] for k in keys]
    out = plain_floats(value, count)  # a message's common case, without numpy's per-call cost
    if out is None:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise SceneError(f"{what} must be {count} numbers ({', '.join(keys)}), got {_short(value)}") from None
        out = tuple(float(v) for v in arr.reshape(-1)) if arr.shape == (count,) else ()
    if len(out) != count or not all(math.isfinite(v) for v in out):
        raise SceneError(f"{what} must be {count} finite numbers ({', '.join(keys)}), got {_short(value)}")
    return out


def quaternion_matrix(xyzw: Sequence[float], what: str = "orientation") -> Rotation:
    """The rotation matrix (rows) of a ROS quaternion (x, y, z, w); within 1e-3 of unit norm it is
    normalised, beyond that refused (a zero or garbled quaternion is not a rotation)."""
    x, y, z, w = (float(v) for v in xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > 1e-3:
        raise SceneError(f"{what} must be a unit quaternion (x, y, z, w), got {[x, y, z, w]} of norm {norm:.6g} "
                         "(allowed: within 1e-3 of 1, normalised)")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def _pose(value: Any, what: str) -> Pose:
    """(rotation, position) of a geometry_msgs/Pose given as a mapping; missing parts are identity."""
    if value is None:
        return _IDENTITY, _ORIGIN
    if not isinstance(value, Mapping):
        raise SceneError(f"{what} must be a mapping with 'position' and 'orientation', got {_short(value)}")
    unknown = set(value) - {"position", "orientation"}
    if unknown:
        raise SceneError(f"{what} has no field {sorted(unknown)[0]!r} (a pose has 'position' [x, y, z] and "
                         "'orientation' [x, y, z, w])")
    position = _ORIGIN if value.get("position") is None else \
        _numbers(value["position"], 3, f"{what} position", "xyz")
    rotation = _IDENTITY if value.get("orientation") is None else \
        quaternion_matrix(_numbers(value["orientation"], 4, f"{what} orientation", "xyzw"), f"{what} orientation")
    return rotation, position  # type: ignore[return-value]


def _compose(outer: Pose, inner: Pose) -> Pose:
    """outer * inner for (rotation, position) pairs: ``inner`` is given in ``outer``'s frame."""
    (R1, p1), (R2, p2) = outer, inner
    if R1 is _IDENTITY and p1 is _ORIGIN:  # an object without a pose: its primitives' poses as they are
        return inner
    (b0, b1, b2) = R2
    rotation = tuple((r[0] * b0[0] + r[1] * b1[0] + r[2] * b2[0], r[0] * b0[1] + r[1] * b1[1] + r[2] * b2[1],
                      r[0] * b0[2] + r[1] * b1[2] + r[2] * b2[2]) for r in R1)
    position = tuple(r[0] * p2[0] + r[1] * p2[1] + r[2] * p2[2] + p for r, p in zip(R1, p1))
    return rotation, position  # type: ignore[return-value]


# ------------------------------------------------------------------------------------------ shapes
def _shape(kind: Any, dimensions: Any, pose: Pose, name: str, what: str) -> dict[str, Any]:
    """The scene-file table of a MoveIt primitive ``kind`` with its ``dimensions`` at ``pose`` (world)."""
    if isinstance(kind, bool) or not isinstance(kind, (str, int)):  # a list or a mapping is no type (nor a key)
        raise SceneError(f"{what} has type {_short(kind)}; supported: box, sphere, cylinder "
                         "(shape_msgs/SolidPrimitive 1, 2, 3)")
    if isinstance(kind, int):
        kind = _PRIMITIVE_NUMBERS.get(kind, kind)
    kind = kind.lower() if isinstance(kind, str) else kind
    if kind in _UNSUPPORTED_SHAPES:
        raise SceneError(f"{what} is {_UNSUPPORTED_SHAPES[kind]}")
    counts = {"box": 3, "sphere": 1, "cylinder": 2}
    if kind not in counts:
        raise SceneError(f"{what} has type {kind!r}; supported: box, sphere, cylinder "
                         "(shape_msgs/SolidPrimitive 1, 2, 3)")
    layout = {"box": "[x, y, z] (full side lengths)", "sphere": "[radius]", "cylinder": "[height, radius]"}
    listed = dimensions if isinstance(dimensions, (list, tuple)) else [dimensions]
    plain = plain_floats(listed, len(listed))  # the common case, without numpy's per-call cost
    if plain is not None:
        dims = list(plain)
    else:
        try:
            dims = [float(v) for v in np.asarray(listed, dtype=float).reshape(-1)]
        except (TypeError, ValueError):
            raise SceneError(f"{what} ({kind}) has dimensions {_short(dimensions)}, not numbers") from None
    if len(dims) != counts[kind]:
        raise SceneError(f"{what} ({kind}) needs dimensions {layout[kind]}, got {_short(dimensions)}")
    if not all(math.isfinite(v) and v > 0 for v in dims):
        raise SceneError(f"{what} ({kind}) needs dimensions {layout[kind]} > 0, got {_short(dimensions)}")
    rotation, center = pose
    out: dict[str, Any] = {"type": kind, "center": list(center), "name": name}
    if kind != "sphere":
        out["rotation"] = [list(row) for row in rotation]
    if kind == "box":
        out["size"] = [float(v) for v in dims]
    elif kind == "sphere":
        out["radius"] = float(dims[0])
    else:
        out["length"], out["radius"] = float(dims[0]), float(dims[1])
    return out


# ------------------------------------------------------------------------------------------ messages
def _collision_objects(data: Any) -> list[Any]:
    """The collision objects of a PlanningScene mapping (or of a bare list / single object)."""
    if isinstance(data, list):
        return data
    if not isinstance(data, Mapping):
        raise SceneError(f"a MoveIt scene is a PlanningScene mapping (with 'world: collision_objects'), got "
                         f"{_short(data)}")
    if "primitives" in data or "meshes" in data:  # one CollisionObject
        return [data]
    robot_state = data.get("robot_state")
    if isinstance(robot_state, Mapping) and robot_state.get("attached_collision_objects"):
        raise SceneError("the scene's robot_state has attached collision objects; attached objects are not "
                         "read from MoveIt scenes (give the robot its load another way)")
    world = data.get("world", data)
    if not isinstance(world, Mapping):
        raise SceneError(f"a PlanningScene's 'world' must be a mapping, got {_short(world)}")
    octomap = world.get("octomap")
    inner = octomap.get("octomap") if isinstance(octomap, Mapping) else None
    if isinstance(inner, Mapping) and inner.get("data"):
        raise SceneError("the scene holds an octomap; octomaps are not read (only boxes, spheres and cylinders)")
    objects = world.get("collision_objects", [] if "world" in data else None)
    if objects is None:
        raise SceneError("a MoveIt scene needs 'world: collision_objects' (a list of collision objects); "
                         f"its keys are {', '.join(map(str, data)) or 'none'}")
    if not isinstance(objects, list):
        raise SceneError(f"'collision_objects' must be a list, got {_short(objects)}")
    return objects


def _object_obstacles(obj: Any, index: int, world_frames: tuple[str, ...]) -> list[dict[str, Any]]:
    if not isinstance(obj, Mapping):
        raise SceneError(f"collision object {index} must be a mapping, got {_short(obj)}")
    oid = obj.get("id", "")
    if not isinstance(oid, str):
        raise SceneError(f"collision object {index}: 'id' must be a string, got {_short(oid)}")
    label = f"collision object {oid!r}" if oid else f"collision object {index}"
    operation = obj.get("operation", 0)
    if operation not in (0, 2, b"\x00", "\x00", "ADD", "APPEND", None):
        raise SceneError(f"{label} has operation {operation!r} (remove or move): a scene diff; give the scene "
                         "itself (every object added)")
    frame = (obj.get("header") or {}).get("frame_id", "") if isinstance(obj.get("header"), Mapping) else ""
    if frame not in world_frames:
        raise SceneError(f"{label} is given in frame {frame!r}; MoveIt scenes are read in the world frame (the "
                         f"robot's root at the origin): frames read as the world are {list(world_frames)} "
                         "(pass world_frames= to add one)")
    for key, shape in (("meshes", "mesh"), ("planes", "plane")):
        if obj.get(key):
            raise SceneError(f"{label} has {key}: it is {_UNSUPPORTED_SHAPES[shape]}")
    primitives = obj.get("primitives") or []
    poses = obj.get("primitive_poses") or []
    if not isinstance(primitives, list) or not isinstance(poses, list):
        raise SceneError(f"{label}: 'primitives' and 'primitive_poses' must be lists")
    if len(poses) != len(primitives):
        raise SceneError(f"{label} has {len(primitives)} primitives but {len(poses)} primitive_poses; each "
                         "primitive needs its pose")
    outer = _pose(obj.get("pose"), f"{label} pose")
    out = []
    for k, (prim, prim_pose) in enumerate(zip(primitives, poses)):
        what = f"{label} primitive {k}"
        if not isinstance(prim, Mapping):
            raise SceneError(f"{what} must be a mapping with 'type' and 'dimensions', got {_short(prim)}")
        name = (oid or f"object{index}") if len(primitives) == 1 else f"{oid or f'object{index}'}/{k}"
        pose = _compose(outer, _pose(prim_pose, f"{what} pose"))
        out.append(_shape(prim.get("type"), prim.get("dimensions"), pose, name, what))
    return out


def scene_data_from_message(data: Any, *, name: str = "", world_frames: Iterable[str] = WORLD_FRAMES
                            ) -> dict[str, Any]:
    """The scene-file data (``name``, ``obstacles``) of a PlanningScene message as plain data (module docstring)."""
    frames = tuple(world_frames)
    obstacles: list[dict[str, Any]] = []
    for i, obj in enumerate(_collision_objects(data)):
        obstacles.extend(_object_obstacles(obj, i, frames))
    if not name and isinstance(data, Mapping) and isinstance(data.get("name"), str):
        name = data["name"]
    return {"name": name, "obstacles": obstacles}


# ------------------------------------------------------------------------------------------ .scene text
class _Lines:
    """The non-empty lines of a ``.scene`` file, with their numbers for messages."""

    def __init__(self, text: str, source: str):
        self.items = [(n, line.strip()) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
        self.at = 0
        self.source = source

    def peek(self) -> str | None:
        return self.items[self.at][1] if self.at < len(self.items) else None

    def next(self, what: str) -> tuple[int, str]:
        if self.at >= len(self.items):
            raise SceneError(f"{self.source}: the file ends where {what} was expected (is the final '.' missing?)")
        self.at += 1
        return self.items[self.at - 1]

    def numbers(self, count: int, what: str) -> list[float]:
        n, line = self.next(what)
        try:
            values = [float(v) for v in line.split()]
        except ValueError:
            values = []
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise SceneError(f"{self.source} line {n}: {what} must be {count} numbers, got {line!r}")
        return values

    def pose(self, what: str) -> Pose:
        position = self.numbers(3, f"{what} position (x y z)")
        n = self.items[self.at][0] if self.at < len(self.items) else 0
        xyzw = self.numbers(4, f"{what} orientation (qx qy qz qw)")
        try:
            return quaternion_matrix(xyzw, f"{what} orientation"), tuple(position)  # type: ignore[return-value]
        except SceneError as exc:
            raise SceneError(f"{self.source} line {n}: {exc}") from None


def scene_data_from_text(text: str, *, source: str = "<.scene text>") -> dict[str, Any]:
    """The scene-file data (``name``, ``obstacles``) of MoveIt's ``.scene`` text format (module docstring)."""
    lines = _Lines(text, source)
    _, name = lines.next("the scene name")
    if name.startswith("*"):
        raise SceneError(f"{source} line 1: the first line is the scene's name, got an object line {name!r}")
    # as MoveIt decides: a new-format file has the object's pose (numbers with spaces) after its '*' line
    new_format = False
    for k, (_, line) in enumerate(lines.items[1:], 1):
        if line.startswith("*"):
            new_format = k + 1 < len(lines.items) and " " in lines.items[k + 1][1]
            break
    obstacles: list[dict[str, Any]] = []
    while True:
        n, marker = lines.next("an object ('* id') or the final '.'")
        if marker == ".":
            break
        if not marker.startswith("*"):
            raise SceneError(f"{source} line {n}: expected an object line '* id' or the final '.', got {marker!r}")
        oid = marker[1:].strip()
        label = f"{source}: object {oid!r}"
        outer = lines.pose(f"{label} pose") if new_format else (_IDENTITY, _ORIGIN)
        count = lines.numbers(1, f"{label} shape count")[0]
        if count != int(count) or count < 0:
            raise SceneError(f"{label}: the shape count must be a whole number, got {count:g}")
        for k in range(int(count)):
            what = f"{label} shape {k}"
            _, kind = lines.next(f"{what} type")
            kind = kind.lower()
            if kind in _UNSUPPORTED_SHAPES:
                raise SceneError(f"{what} is {_UNSUPPORTED_SHAPES[kind]}")
            sizes = {"box": 3, "sphere": 1, "cylinder": 2}
            if kind not in sizes:
                raise SceneError(f"{what} has type {kind!r}; supported: box, sphere, cylinder")
            dims = lines.numbers(sizes[kind], f"{what} dimensions")
            if kind == "cylinder":  # the text format writes radius, length; the message [height, radius]
                dims = dims[::-1]
            pose = _compose(outer, lines.pose(what))
            lines.numbers(4, f"{what} colour (r g b a)")
            obstacles.append(_shape(kind, dims, pose, oid if count == 1 else f"{oid}/{k}", what))
        if new_format:
            subframes = lines.numbers(1, f"{label} subframe count")[0]
            if subframes != int(subframes) or subframes < 0:
                raise SceneError(f"{label}: the subframe count must be a whole number, got {subframes:g}")
            for _ in range(int(subframes)):  # named frames on the object: not obstacles
                lines.next(f"{label} subframe name")
                lines.pose(f"{label} subframe")
    if lines.peek() is not None:
        raise SceneError(f"{source} line {lines.items[lines.at][0]}: text after the final '.'")
    return {"name": "" if name == "(noname)" else name, "obstacles": obstacles}


def scene_data_from_moveit(source: str | os.PathLike | Mapping | list, *,
                           world_frames: Iterable[str] = WORLD_FRAMES) -> dict[str, Any]:
    """The scene-file data of a MoveIt planning scene: a ``.yaml``/``.yml`` PlanningScene file, a
    ``.scene`` text file, or the message as a dict (module docstring); a file's name is its stem."""
    if isinstance(source, (Mapping, list)):
        return scene_data_from_message(source, world_frames=world_frames)
    if not isinstance(source, (str, os.PathLike)):
        raise SceneError(f"Scene.from_moveit takes a .yaml/.scene file or a PlanningScene dict, got "
                         f"{type(source).__name__}")
    path = Path(source)
    text = scene_file_text(path, "MoveIt scene file")
    suffix = path.suffix.lower()
    if suffix == ".scene":
        data = scene_data_from_text(text, source=str(path))
    elif suffix in (".yaml", ".yml"):
        import yaml

        try:
            message = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        except yaml.YAMLError as exc:
            raise SceneError(f"cannot parse MoveIt scene file {path}: {exc}") from None
        except RecursionError:
            raise SceneError(f"cannot parse MoveIt scene file {path}: it is nested too deeply") from None
        try:
            data = scene_data_from_message(message, world_frames=world_frames)
        except SceneError as exc:
            raise SceneError(f"MoveIt scene file {path}: {exc}") from None
    else:
        raise SceneError(f"MoveIt scene file {path} must end in .yaml, .yml or .scene, not {suffix or '(none)'}")
    return {**data, "name": data["name"] or path.stem}

"""Static obstacles and scenes, each obstacle a coal collision geometry in the world frame.

Units are the robot's units (the URDF's: metres for real arms, the paper's abstract units for the
planar arm). Every obstacle is an immutable, hashable value, so a :class:`Scene` can key the
collision-world cache of a :class:`~armswarm.Robot`.

Scene files (TOML or JSON) hold a ``name`` and a list of ``obstacles`` tables, each with a ``type``
(``box``, ``prism``, ``sphere``, ``capsule``, ``cylinder``, ``mesh``) and that type's fields; see
``examples/scenes/shelf.toml``. A mesh ``path`` is relative to the scene file. An optional
``[region]`` table (``center``, ``size``) names an axis-aligned box where goal tips are meant to lie
(the clutter benchmark's target region, :class:`Region`); it does not collide. The ``obstacles`` list
is required in a file, in both formats: a scene without obstacles says ``obstacles = []`` (TOML) or
``"obstacles": []`` (JSON), so an empty file, one of comments only, ``{}`` or a ``name`` alone is
refused rather than read as free space (a truncated or misspelt file must not make a plan
collision-free by accident); :meth:`Scene.to_file` writes the empty list.

The obstacle shapes are defined in :mod:`armswarm.obstacles` and the file text read and written in
:mod:`armswarm.scene_files`; every name is importable from here as well.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import coal
import numpy as np

from .checks import short_repr as _short
from .errors import SceneError
from .moveit import WORLD_FRAMES, scene_data_from_moveit
from .obstacles import (  # re-exported: armswarm.scene's names before the shapes moved out
    MAX_COORDINATE,
    Box,
    Capsule,
    Cylinder,
    Mat3,
    Mesh,
    Obstacle,
    Piece,
    Prism,
    Sphere,
    Vec3,
    vec3,
)
from .scene_files import read_scene_table, require_obstacles, write_scene_file

__all__ = [
    "MAX_COORDINATE", "Box", "Capsule", "Cylinder", "Mat3", "Mesh", "Obstacle", "ObstacleLike", "Piece", "Prism",
    "Region", "Scene", "Sphere", "Vec3", "as_scene",
]

ObstacleLike = Union["Scene", Obstacle, Iterable[Obstacle], None]
_SCENE_KEYS = ("name", "obstacles", "region")


@dataclass(frozen=True)
class Region:
    """An axis-aligned box of edge lengths ``size`` centred at ``center``: where a scene's goal tips lie.

    A region is metadata of a :class:`Scene` (a benchmark's target region), not an obstacle.
    """

    center: Vec3
    size: Vec3

    def __post_init__(self) -> None:
        size = vec3(self.size, "Region size")
        if min(size) <= 0:
            raise SceneError(f"Region size must be > 0 along every axis, got {size}")
        object.__setattr__(self, "center", vec3(self.center, "Region center"))
        object.__setattr__(self, "size", size)

    @property
    def lo(self) -> np.ndarray:
        return np.array(self.center) - 0.5 * np.array(self.size)

    @property
    def hi(self) -> np.ndarray:
        return np.array(self.center) + 0.5 * np.array(self.size)

    def contains(self, points: Any) -> np.ndarray | bool:
        """True where a point (3,) or each row of (..., 3) lies in the closed box."""
        arr = np.asarray(points, dtype=float)
        inside = np.all((arr >= self.lo) & (arr <= self.hi), axis=-1)
        return bool(inside) if arr.ndim == 1 else inside

    def to_dict(self) -> dict[str, Any]:
        return {"center": list(self.center), "size": list(self.size)}

    @staticmethod
    def from_dict(data: Any) -> Region:
        if isinstance(data, Region):
            return data
        if not isinstance(data, dict) or set(data) != {"center", "size"}:
            raise SceneError(f"a scene region is a table with 'center' and 'size' (3 numbers each), got {data!r}")
        return Region(data["center"], data["size"])


@dataclass(frozen=True)
class Scene:
    """An immutable collection of obstacles; hashable, so robots can cache its collision world.

    ``region`` (optional, a :class:`Region` or a ``{"center", "size"}`` mapping) is where goal tips are
    meant to lie; like ``name`` it is metadata and takes no part in equality or hashing.
    """

    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    name: str = field(default="", compare=False)  # equal obstacles make equal scenes, whatever the name
    region: Region | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        obstacles = tuple(self.obstacles)
        for ob in obstacles:
            if not isinstance(ob, Obstacle):
                raise SceneError(f"a Scene holds obstacles (Box, Prism, Sphere, Capsule, Cylinder, Mesh), got {ob!r}")
        object.__setattr__(self, "obstacles", obstacles)
        if not isinstance(self.name, str):
            raise SceneError(f"a scene name must be a string, got {_short(self.name)}")
        seen: dict[str, int] = {}
        for i, label in enumerate(self.obstacle_names()):
            if label in seen:  # one name, one obstacle: in messages, in the HTML page
                raise SceneError(f"obstacles {seen[label]} and {i} are both named {label!r}; give each obstacle "
                                 "its own name (an unnamed one is called <type><index>)")
            seen[label] = i
        if self.region is not None:
            object.__setattr__(self, "region", Region.from_dict(self.region))
        object.__setattr__(self, "_containing", {})  # point -> obstacles_containing(point)
        object.__setattr__(self, "_near", {})  # radius -> pieces_near_origin(radius)
        object.__setattr__(self, "_hash", hash(obstacles))  # robots look their worlds up by scene

    def __hash__(self) -> int:
        return self._hash

    def __getstate__(self) -> dict[str, Any]:  # the pieces near the origin hold coal shapes: rebuilt, not pickled
        return {k: v for k, v in self.__dict__.items() if k != "_near"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state, _near={})

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self.obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def __getitem__(self, index: int) -> Obstacle:
        return self.obstacles[index]

    def obstacle_names(self) -> list[str]:
        """A distinct display name per obstacle: its own ``name`` or ``<kind><index>``."""
        return [ob.name or f"{ob.kind}{i}" for i, ob in enumerate(self.obstacles)]

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Axis-aligned bounds (lo, hi) of all obstacles, or None for an empty scene."""
        if not self.obstacles:
            return None
        boxes = [ob.bounds() for ob in self.obstacles]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def pieces_near_origin(self, radius: float) -> tuple[list[tuple[int, int, Any, Any]], np.ndarray, int]:
        """(pieces, their world boxes (P, 2, 3), how many were left out): the obstacle pieces whose
        bounding boxes come within ``radius`` of the world origin, each as (obstacle index, piece index,
        coal shape, placement); computed once per radius (a robot's worlds of one scene share them)."""
        cached = self._near.get(radius)
        if cached is None:
            kept, boxes, total = [], [], 0
            for index, obstacle in enumerate(self.obstacles):
                piece_boxes = obstacle.piece_boxes()
                gap = np.maximum(0.0, np.maximum(piece_boxes[:, 0], -piece_boxes[:, 1]))
                near = np.einsum("pi,pi->p", gap, gap) <= radius * radius
                pieces = obstacle.pieces()
                total += len(pieces)
                for k in np.flatnonzero(near):
                    kept.append((index, int(k), *pieces[k]))
                    boxes.append(piece_boxes[k])
            cached = (kept, np.array(boxes, dtype=float).reshape(-1, 2, 3), total - len(kept))
            cached[1].flags.writeable = False
            if len(self._near) < 8:
                self._near[radius] = cached
        return list(cached[0]), cached[1], cached[2]

    def obstacles_containing(self, point: Any) -> list[str]:
        """Names of the obstacles whose interior holds ``point`` (3,) (meshes: never, no inside).

        A point on an obstacle's surface (within 1e-9) is not inside: a base standing on a table is fine.
        """
        key = tuple(float(x) for x in np.asarray(point, dtype=float).reshape(-1))
        cached = self._containing.get(key)
        if cached is not None:
            return list(cached)  # the planner asks about the same base for every plan
        probe = coal.Sphere(1e-12)
        where = coal.Transform3s(np.eye(3), np.array(key))
        request = coal.DistanceRequest()
        names = []
        for name, obstacle in zip(self.obstacle_names(), self.obstacles):
            for shape, placement in obstacle.pieces():
                here = coal.Transform3s(placement.rotation, placement.translation)
                # a fresh result each time: coal keeps the minimum over calls that share one
                if coal.distance(probe, where, shape, here, request, coal.DistanceResult()) < -1e-9:
                    names.append(name)
                    break
        if len(self._containing) < 64:
            self._containing[key] = tuple(names)
        return names

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name}
        if self.region is not None:
            out["region"] = self.region.to_dict()
        out["obstacles"] = [ob.to_dict() for ob in self.obstacles]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: Path | None = None) -> Scene:
        """A scene from its file form: ``name``, ``obstacles`` (a list of tables) and ``region``, nothing else."""
        if not isinstance(data, dict):
            raise SceneError(f"a scene is a table with 'name', 'obstacles' and 'region', got {_short(data)}")
        for key in data:
            if key not in _SCENE_KEYS:
                close = difflib.get_close_matches(str(key), _SCENE_KEYS, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise SceneError(f"a scene has no key {key!r}{hint} (its keys: {', '.join(_SCENE_KEYS)})")
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise SceneError(f"scene 'obstacles' must be a list of tables, got {type(obstacles).__name__}")
        name = data.get("name", "")
        if not isinstance(name, str):
            raise SceneError(f"a scene name must be a string, got {_short(name)}")
        region = data.get("region")
        built = []
        for i, ob in enumerate(obstacles):
            try:
                built.append(Obstacle.from_dict(ob, base_dir))
            except SceneError as exc:
                raise type(exc)(f"obstacle {i}: {exc}") from None
        return cls(tuple(built), name=name, region=None if region is None else Region.from_dict(region))

    @classmethod
    def from_file(cls, path: str | Path) -> Scene:
        """Load a scene from a ``.toml`` or ``.json`` file (format: this module's docstring)."""
        path = Path(path)
        data, text = read_scene_table(path)
        try:
            scene = cls.from_dict(data, base_dir=path.parent)
        except SceneError as exc:
            raise type(exc)(f"scene file {path}: {exc}") from None
        require_obstacles(data, text, path)  # after from_dict: a misspelt key ([[obstacle]]) gets its suggestion first
        return scene if scene.name else Scene(scene.obstacles, name=path.stem, region=scene.region)

    @classmethod
    def from_moveit(cls, source: Any, *, world_frames: Iterable[str] | None = None) -> Scene:
        """A scene from MoveIt: a PlanningScene message as a ``.yaml`` file or a dict (as MotionBenchMaker
        ships its scenes), or MoveIt's ``.scene`` text format; boxes, spheres and cylinders, poses with
        ROS quaternions (x, y, z, w), in the world frame. Anything else (meshes, planes, cones, attached
        objects, objects in another frame) is refused with a clear error (:mod:`armswarm.moveit`)."""
        data = scene_data_from_moveit(source, world_frames=WORLD_FRAMES if world_frames is None else world_frames)
        return cls.from_dict(data)

    def to_file(self, path: str | Path) -> Path:
        """Write the scene as ``.toml`` or ``.json`` (by the suffix); ``from_file`` reads it back."""
        return write_scene_file(self.to_dict(), Path(path))


def as_scene(obstacles: ObstacleLike) -> Scene:
    """Accept a Scene, one obstacle, an iterable of obstacles, or None, and return a Scene."""
    if obstacles is None:
        return Scene()
    if isinstance(obstacles, Scene):
        return obstacles
    if isinstance(obstacles, Obstacle):
        return Scene((obstacles,))
    if isinstance(obstacles, (str, Path)):
        raise SceneError(
            f"obstacles must be a Scene or obstacles; to read a file use Scene.from_file({str(obstacles)!r})")
    if isinstance(obstacles, Iterable):
        return Scene(tuple(obstacles))
    raise SceneError(f"obstacles must be a Scene, an obstacle or a list of obstacles, got {obstacles!r}")

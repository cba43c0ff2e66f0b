"""`Recorder`: build a scene (robots, obstacles, goal, configurations, keyframes) and write one HTML page.

Everything is drawn with meshcat commands into a :class:`~armswarm.viz.window.RecordingWindow`
(``recorder.vis`` is a meshcat ``Visualizer`` on it, for anything the methods here do not cover).
The page replays them in meshcat's own viewer, offline. World frame: the robot's (z up); lengths in
the robot's unit; times in seconds.

Example::

    rec = Recorder(title="my scene")
    rec.add_robot(robot, q0)
    rec.add_obstacles(scene)
    rec.add_goal((22, 22))
    rec.add_trajectory(t, Q)          # keyframes: the arm moves, the tip leaves a trace
    rec.write_html("scene.html")
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat.geometry as mg
import numpy as np

from .. import checks
from ..errors import InvalidInputError, OutputError
from ..robot import Robot, as_robot
from ..scene import Box, ObstacleLike, Prism, Scene, as_scene
from .arm import LINK_COLOR, ArmDrawing
from .camera import CameraView, camera_commands, frame_box, unobstructed_view
from .html import caption_html
from .shapes import (
    as_trimesh_geometry,
    box_outline,
    coal_mesh,
    color_int,
    css_color,
    line_segments,
    merge,
    phong,
    prism_mesh,
    prism_outline,
    transform,
    tube_mesh,
)
from .window import RecorderVisualizer, RecordingWindow

OBSTACLE_COLOR = 0xE4572E
GOAL_COLOR = 0x2CA02C
TRACE_COLOR = 0xC2188B
GHOST_COLOR = 0x3B4F7A
BACKGROUND = ((0.97, 0.975, 0.985), (0.80, 0.83, 0.88))  # top, bottom (r, g, b in [0, 1])
# Prisms are drawn this fraction of the scene's x-y size above and below the robot's z range.
PRISM_DISPLAY_PAD = 0.04
WORKSPACE_SAMPLES = 1024
VIEWS = ("auto", "planar", "3d")
# The default camera frames the arms and goals, and other things within this fraction of their size.
VIEW_PAD_PER_SIZE = 0.25
# A robot's legend swatch shows at most this many of its colours (by drawn surface area).
SWATCH_COLORS = 3


@dataclass
class _RobotLayer:
    robot: Robot
    drawing: ArmDrawing
    q: np.ndarray
    planar: bool
    workspace: tuple[np.ndarray, np.ndarray]


def legend_swatch(drawing: ArmDrawing) -> str:
    """The CSS background of a robot's legend swatch: the colours it is drawn in (a URDF's materials),
    the largest by surface area first, as hard-edged stripes; one colour is a plain ``#rrggbb``."""
    if drawing.source != "visual":  # collision shapes: the link colour (joints and tip are marked apart)
        return css_color(drawing.color)
    area: dict[int, float] = {}
    for part in drawing.parts:
        vertices, faces = (np.asarray(a) for a in part.mesh)
        if len(faces):
            tri = vertices[faces]
            a = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
        else:
            a = 0.0
        area[part.color] = area.get(part.color, 0.0) + float(a)
    colors = [c for c, _ in sorted(area.items(), key=lambda kv: -kv[1])][:SWATCH_COLORS] or [drawing.color]
    if len(colors) == 1:
        return css_color(colors[0])
    stops = []
    for k, c in enumerate(colors):
        a, b = 100 * k / len(colors), 100 * (k + 1) / len(colors)
        stops.append(f"{css_color(c)} {a:.0f}% {b:.0f}%")
    return f"linear-gradient(90deg, {', '.join(stops)})"


def _box_of(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts.min(axis=0), pts.max(axis=0)


def _nice(x: float) -> float:
    """The smallest of 1, 2 or 5 times a power of ten that is >= ``x`` > 0 (a readable grid spacing)."""
    exp = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10**exp >= x * 0.999:
            return m * 10**exp
    return 10.0 ** (exp + 1)


class Recorder:
    """A scene recorded as meshcat commands, written as one self-contained HTML file.

    Args:
        title: page title, also the caption's first line.
        fps: key rate of animations made by :meth:`add_trajectory` (frames per second).
        view: ``"auto"`` (look down z when every robot is planar), ``"planar"`` or ``"3d"``.
    """

    def __init__(self, *, title: str = "armswarm", fps: float = 30.0, view: str = "auto"):
        if view not in VIEWS:
            raise InvalidInputError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
        self.window = RecordingWindow(fps=fps)
        self.vis = RecorderVisualizer(self.window)
        self.root = self.vis["armswarm"]
        self.title = str(title)
        self.view = view
        self._robots: dict[str, _RobotLayer] = {}
        self._boxes: list[tuple[np.ndarray, np.ndarray]] = []
        # what the default camera is about: the arms, where they move, the goals (not the whole cell)
        self._focus: list[tuple[np.ndarray, np.ndarray]] = []
        self._goals: list[np.ndarray] = []
        self._scenes: list[Scene] = []
        self._names: set[str] = set()
        self._legend: dict[str, str] = {}
        self._lines: list[str] = []
        self._custom_legend: list[tuple[str, str]] | None = None
        self._camera: CameraView | None = None
        self._show_caption = True

    # ------------------------------------------------------------------ helpers
    def _claim(self, name: str) -> str:
        name = str(name).strip("/")
        if not name or "/" in name:
            raise InvalidInputError(f"a layer name is a non-empty word without '/', got {name!r}")
        if name in self._names:
            raise InvalidInputError(f"layer {name!r} exists already; pass another name")
        self._names.add(name)
        return name

    def _layer(self, robot: str | None) -> _RobotLayer:
        if not self._robots:
            raise InvalidInputError("add a robot first (Recorder.add_robot)")
        if robot is None:
            return next(iter(self._robots.values()))
        if robot not in self._robots:
            raise InvalidInputError(f"no robot layer {robot!r}; layers: {', '.join(self._robots)}")
        return self._robots[robot]

    def _scale(self) -> float:
        """A length that stands for the scene's size: the first robot's reach, else the boxes' size."""
        if self._robots:
            return next(iter(self._robots.values())).robot.reach
        lo, hi = self.bounds()
        return max(float(np.max(hi - lo)), 1e-9) / 2

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box (lo, hi) of everything of interest so far (world frame); the camera frames it."""
        if not self._boxes:
            return np.full(3, -1.0), np.full(3, 1.0)
        return np.min([b[0] for b in self._boxes], axis=0), np.max([b[1] for b in self._boxes], axis=0)

    def view_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box the default camera frames (world frame): the arms, their trajectories and the goals,
        plus the parts of other things (obstacles, ...) within ``VIEW_PAD_PER_SIZE`` of that box's size
        around it; everything (:meth:`bounds`) when nothing of the kind was drawn. A small arm in a
        large cell fills the view, and a table reaching far off is cut at the edge."""
        if not self._focus:
            return self.bounds()
        lo = np.min([b[0] for b in self._focus], axis=0)
        hi = np.max([b[1] for b in self._focus], axis=0)
        pad = VIEW_PAD_PER_SIZE * max(float(np.max(hi - lo)), 1e-9)
        near_lo, near_hi = lo - pad, hi + pad
        out_lo, out_hi = lo.copy(), hi.copy()
        for b_lo, b_hi in self._boxes:
            c_lo, c_hi = np.maximum(b_lo, near_lo), np.minimum(b_hi, near_hi)
            if np.all(c_lo <= c_hi):
                out_lo, out_hi = np.minimum(out_lo, c_lo), np.maximum(out_hi, c_hi)
        return out_lo, out_hi

    def include(self, lo: Any, hi: Any) -> None:
        """Add the box [lo, hi] (world frame) to what the camera frames (e.g. things drawn through ``vis``)."""
        lo, hi = np.asarray(lo, dtype=float).reshape(3), np.asarray(hi, dtype=float).reshape(3)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
            raise InvalidInputError(f"include needs finite lo <= hi, got {lo.tolist()}, {hi.tolist()}")
        self._boxes.append((lo, hi))

    def at_time(self, t: float) -> contextlib.AbstractContextManager[RecordingWindow]:
        """``with rec.at_time(t): ...``: transforms set inside (also through ``rec.vis``) become keys at ``t`` (s)."""
        return self.window.at_time(t)

    @property
    def planar(self) -> bool:
        """Whether the camera looks down the z axis."""
        if self.view != "auto":
            return self.view == "planar"
        return bool(self._robots) and all(layer.planar for layer in self._robots.values())

    # ------------------------------------------------------------------ layers
    def add_robot(self, robot: Robot, q: Any = None, *, name: str = "robot", visuals: bool | None = None,
                  color: Any = LINK_COLOR, opacity: float = 1.0, label: str | None = None,
                  max_faces: int | None = None) -> ArmDrawing:
        """Draw ``robot`` at configuration ``q`` (nq,) (default: zeros clipped to the limits).

        Visual meshes from the URDF when it has them (``visuals=None``), else collision shapes;
        ``max_faces``: simplified to at most that many triangles (:class:`~armswarm.viz.arm.ArmDrawing`).
        The camera frames what is drawn: this arm at ``q``, and wherever a trajectory takes it.
        """
        robot = as_robot(robot)
        name = self._claim(name)
        q = robot.clip(np.zeros(robot.nq)) if q is None else robot.as_batch(q, "q")[0][0]
        drawing = ArmDrawing(robot, visuals=visuals, color=color, max_faces=max_faces)
        drawing.draw(self.root[name], q, opacity=opacity)
        rng = np.random.default_rng(0)
        sample = robot.lower + (robot.upper - robot.lower) * rng.random((WORKSPACE_SAMPLES, robot.nq))
        tips = np.vstack([robot.fk(sample), robot.base_position[None], robot.fk(q)[None]])
        planar = bool(np.ptp(tips[:, 2]) <= 1e-6 * robot.reach)
        lo, hi = _box_of(tips)
        arm_lo, arm_hi = drawing.bounds(q)
        workspace = (np.minimum(lo, arm_lo), np.maximum(hi, arm_hi))
        self._robots[name] = _RobotLayer(robot, drawing, q, planar, workspace)
        self._boxes.append((arm_lo, arm_hi))
        self._focus.append((arm_lo, arm_hi))
        self._legend.setdefault(label or name, legend_swatch(drawing))
        return drawing

    def add_obstacles(self, obstacles: ObstacleLike, *, name: str = "obstacles", color: Any = OBSTACLE_COLOR,
                      opacity: float = 0.7, z_range: tuple[float, float] | None = None,
                      label: str | None = "obstacles") -> list[str]:
        """Draw obstacles (a Scene, one obstacle or a list) in one colour; returns their node names.

        A :class:`~armswarm.Prism` is drawn over ``z_range`` (world z, robot units); by default
        the robots' z range (add them first) padded by 4 % of the scene's x-y size, not its
        collision extrusion, which reaches ten times its size above and below.
        """
        scene = as_scene(obstacles)
        name = self._claim(name)
        self._scenes.append(scene)
        group = self.root[name]
        material = phong(color, opacity)
        edge = color_int(np.asarray([(color_int(color) >> s & 255) / 255 * 0.55 for s in (16, 8, 0)]))
        nodes = []
        for node_name, ob in zip(scene.obstacle_names(), scene):
            node = group[node_name]
            if isinstance(ob, Prism):
                z_lo, z_hi = self._prism_z(ob, z_range)
                mesh = prism_mesh(ob, z_lo, z_hi)
                node.set_object(as_trimesh_geometry(mesh), material)
                group[f"{node_name}_edges"].set_object(line_segments(prism_outline(ob, z_lo, z_hi), edge))
                self._boxes.append(_box_of(mesh[0]))
            else:
                meshes = []
                for k, (shape, placement) in enumerate(ob.pieces()):
                    mesh = coal_mesh(shape)
                    if mesh is None:
                        raise InvalidInputError(f"cannot draw obstacle {node_name!r}: {type(shape).__name__}")
                    meshes.append(transform(mesh, placement.homogeneous))
                    if isinstance(ob, Box):
                        outline = box_outline(ob.size) @ placement.rotation.T + placement.translation
                        group[f"{node_name}_edges{k or ''}"].set_object(line_segments(outline, edge))
                mesh = merge(meshes)
                node.set_object(as_trimesh_geometry(mesh), material)
                self._boxes.append(_box_of(mesh[0]))
            nodes.append(node_name)
        if nodes and label:
            self._legend.setdefault(label, css_color(color))
        return nodes

    def _prism_z(self, prism: Prism, z_range: tuple[float, float] | None) -> tuple[float, float]:
        if z_range is not None:
            lo, hi = (float(z) for z in z_range)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise InvalidInputError(f"z_range must be finite (lo, hi) with lo < hi, got {z_range!r}")
            return lo, hi
        poly = np.asarray(prism.vertices_xy, dtype=float)
        xy_lo, xy_hi = poly.min(axis=0), poly.max(axis=0)
        if self._robots:
            boxes = [layer.workspace for layer in self._robots.values()]
            z_lo = min(float(b[0][2]) for b in boxes)
            z_hi = max(float(b[1][2]) for b in boxes)
            b_lo, b_hi = self.bounds()
            xy_lo, xy_hi = np.minimum(xy_lo, b_lo[:2]), np.maximum(xy_hi, b_hi[:2])
        else:
            z_lo = z_hi = 0.0
        pad = PRISM_DISPLAY_PAD * float(np.max(xy_hi - xy_lo))
        lo, hi = max(prism.z_min, z_lo - pad), min(prism.z_max, z_hi + pad)
        return (lo, hi) if lo < hi else (prism.z_min, prism.z_max)

    def add_goal(self, position: Any, *, rotation: Any = None, radius: float | None = None, name: str = "goal",
                 color: Any = GOAL_COLOR, label: str | None = "goal") -> None:
        """A sphere at the goal ``position`` ((x, y) means z = 0); radius default 3.5 % of the reach.

        With a ``rotation`` (3, 3) (a pose goal), the goal frame's axes are drawn too (x red, y
        green, z blue), four radii long.
        """
        p = np.asarray(position, dtype=float).reshape(-1)
        if p.shape == (2,):
            p = np.append(p, 0.0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"goal position must be 2 or 3 finite numbers, got {position!r}")
        r = 0.035 * self._scale() if radius is None else float(radius)
        if not (math.isfinite(r) and r > 0):
            raise InvalidInputError(f"goal radius must be > 0, got {radius!r}")
        node = self.root[self._claim(name)]
        node.set_object(mg.Sphere(r), phong(color, 0.8))
        node.set_transform(_translation(p))
        self._boxes.append((p - r, p + r))
        self._focus.append((p - r, p + r))
        self._goals.append(p)
        if rotation is not None:
            R = np.asarray(rotation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6):
                raise InvalidInputError(f"goal rotation must be a 3x3 rotation matrix, got {rotation!r}")
            pose = _translation(p)
            pose[:3, :3] = R
            axes = self.root[f"{name}_frame"]
            axes.set_object(mg.triad(4 * r))
            axes.set_transform(pose)
            self._boxes.append((p - 4 * r, p + 4 * r))
        if label:
            self._legend.setdefault(label, css_color(color))

    def add_configuration(self, q: Any, *, robot: str | None = None, name: str | None = None,
                          color: Any = None, opacity: float = 0.35) -> str:
        """A static, translucent copy of a robot layer's arm at ``q`` (nq,); returns its layer name."""
        layer = self._layer(robot)
        arr = layer.robot.as_batch(q, "q")[0][0]
        name = self._claim(name or f"configuration{len(self._names)}")
        drawing = layer.drawing if color is None else ArmDrawing(layer.robot, color=color)
        drawing.draw(self.root[name], arr, opacity=opacity)
        self._boxes.append(drawing.bounds(arr))
        return name

    def add_ghosts(self, Q: Any, *, robot: str | None = None, name: str = "swarm", color: Any = GHOST_COLOR,
                   opacity: float = 0.45, max_count: int = 60, label: str | None = "best particle per iteration",
                   ) -> int:
        """Faint skeletons of many configurations (K, nq), e.g. the swarm's best per iteration.

        Repeated consecutive rows are dropped and at most ``max_count`` are drawn (evenly spread,
        the last always kept), as one mesh of thin tubes shaded from pale (first) to ``color``
        (last). Returns how many were drawn.
        """
        layer = self._layer(robot)
        Qa = np.asarray(Q, dtype=float)
        if Qa.ndim != 2 or Qa.shape[1] != layer.robot.nq or not np.all(np.isfinite(Qa)):
            raise InvalidInputError(f"ghost configurations must be a finite (K, {layer.robot.nq}) array, "
                                    f"got shape {Qa.shape}")
        if max_count < 1:
            raise InvalidInputError(f"max_count must be >= 1, got {max_count!r}")
        if not (math.isfinite(opacity) and 0 < opacity <= 1):
            raise InvalidInputError(f"opacity must be in (0, 1], got {opacity!r}")
        name = self._claim(name)
        if len(Qa) == 0:
            return 0
        keep = np.concatenate([[True], np.any(np.diff(Qa, axis=0) != 0, axis=1)])
        Qa = Qa[keep]
        if len(Qa) > max_count:
            Qa = Qa[np.unique(np.round(np.linspace(0, len(Qa) - 1, max_count)).astype(int))]
        radius = 0.3 * layer.drawing.min_radius
        base = np.array([(color_int(color) >> s & 255) / 255 for s in (16, 8, 0)])
        meshes, colors = [], []
        for k, q in enumerate(Qa):
            mesh = tube_mesh(layer.drawing.skeleton(q), radius, sides=6)
            w = 0.25 + 0.75 * (k + 1) / len(Qa)  # pale early, full colour late
            meshes.append(mesh)
            colors.append(np.tile(1 - w * (1 - base), (len(mesh[0]), 1)))
            if len(mesh[0]):
                self._boxes.append(_box_of(mesh[0]))
        vertices, faces = merge(meshes)
        node = self.root[name]
        node.set_object(as_trimesh_geometry((vertices, faces), np.concatenate(colors).astype(np.float32)),
                        mg.MeshBasicMaterial(color=0xFFFFFF, opacity=float(opacity), vertexColors=True,
                                             depthWrite=False))  # unlit: a faint, even tint
        if label:
            self._legend.setdefault(label, css_color(color))
        return len(Qa)

    def add_trace(self, points: Any, *, name: str = "trace", color: Any = TRACE_COLOR, radius: float | None = None,
                  label: str | None = "tip path") -> None:
        """A tube through (K, 3) world points, e.g. the tip's path; radius default 0.6 % of the reach."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.all(np.isfinite(pts)):
            raise InvalidInputError(f"a trace needs (K >= 2, 3) finite points, got shape {pts.shape}")
        r = 0.006 * self._scale() if radius is None else float(radius)
        mesh = tube_mesh(pts, r, sides=6)
        self.root[self._claim(name)].set_object(as_trimesh_geometry(mesh), phong(color))
        self._boxes.append(_box_of(pts))
        if label:
            self._legend.setdefault(label, css_color(color))

    # ------------------------------------------------------------------ animation
    def add_keyframe(self, t: float, q: Any, *, robot: str | None = None) -> None:
        """Pose a robot layer at ``q`` (nq,) at time ``t`` (s) of the page's animation."""
        layer = self._layer(robot)
        arr = layer.robot.as_batch(q, "q")[0][0]
        name = next(k for k, v in self._robots.items() if v is layer)
        with self.window.at_time(t):
            layer.drawing.pose(self.root[name], arr)

    def add_trajectory(self, t: Any, Q: Any, *, robot: str | None = None, trace: bool = True,
                       hold: tuple[float, float] = (0.5, 1.0), start: float = 0.0) -> float:
        """Animate a robot layer along a trajectory: times ``t`` (T,) s, configurations ``Q`` (T, nq).

        The arm rests ``hold[0]`` s on the first configuration, moves (resampled at ``fps``,
        linear in joint space between samples), rests ``hold[1]`` s on the last; the page loops
        this. With ``trace``, the tip's path is drawn as a tube. Returns the animation's end time (s).
        """
        layer = self._layer(robot)
        name = next(k for k, v in self._robots.items() if v is layer)
        times, Qs = _check_trajectory(t, Q, layer.robot.nq)
        h0, h1 = (float(h) for h in hold)
        if not (h0 >= 0 and h1 >= 0 and math.isfinite(h0 + h1) and math.isfinite(start) and start >= 0):
            raise InvalidInputError(f"hold times and start must be finite and >= 0, got hold={hold!r}, start={start!r}")
        fps = self.window.fps
        span = float(times[-1] - times[0])
        n = max(2, int(math.ceil(span * fps)) + 1)
        grid = np.linspace(times[0], times[-1], n) if span > 0 else times[:1].repeat(2)
        Qr = np.column_stack([np.interp(grid, times, Qs[:, j]) for j in range(Qs.shape[1])])
        key_times = start + h0 + (grid - grid[0])
        node = self.root[name]
        with self.window.at_time(start):
            layer.drawing.pose(node, Qr[0])
        for tk, q in zip(key_times, Qr):
            with self.window.at_time(float(tk)):
                layer.drawing.pose(node, q)
        end = float(key_times[-1] + h1)
        with self.window.at_time(end):
            layer.drawing.pose(node, Qr[-1])
        if trace:
            tips = layer.robot.fk(Qr)
            if np.ptp(tips, axis=0).max() > 0:
                self.add_trace(tips, name=f"{name}_trace" if len(self._robots) > 1 else "trace")
        for q in [*Qr[:: max(1, len(Qr) // 16)], Qr[-1]]:
            self._boxes.append(layer.drawing.bounds(q))
            self._focus.append(self._boxes[-1])
        return end

    # ------------------------------------------------------------------ page
    def set_caption(self, title: str | None = None, lines: list[str] | tuple[str, ...] = (),
                    legend: list[tuple[str, Any]] | None = None, *, show: bool = True) -> None:
        """The overlay's title, text lines and legend ((label, colour) pairs; default: the layers added)."""
        if title is not None:
            self.title = str(title)
        self._lines = [str(line) for line in lines]
        self._custom_legend = None if legend is None else [(str(a), css_color(c)) for a, c in legend]
        self._show_caption = bool(show)

    def set_camera(self, position: Any = None, target: Any = None, *, view: CameraView | None = None,
                   fov_deg: float = 40.0) -> CameraView:
        """Fix the camera: a :class:`CameraView`, or ``position`` and ``target`` (world frame, robot units)."""
        if view is None:
            if position is None or target is None:
                raise InvalidInputError("set_camera needs a view, or both position and target")
            p, c = np.asarray(position, float).reshape(3), np.asarray(target, float).reshape(3)
            dist = float(np.linalg.norm(p - c))
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(c)) and dist > 0):
                raise InvalidInputError(f"camera position and target must be finite and distinct, got {p}, {c}")
            size = float(np.linalg.norm(np.subtract(*self.bounds()))) or dist
            view = CameraView(p, c, float(fov_deg), near=dist * 0.01, far=dist + 4 * size)
        self._camera = view
        return view

    def camera(self) -> CameraView:
        """The camera the page opens with: the one set, else one that frames :meth:`bounds`."""
        if self._camera is not None:
            return self._camera
        lo, hi = self.view_bounds()
        if self.planar:
            return frame_box(lo, hi, planar=True)
        targets = self._goals or [(lo + hi) / 2]
        return unobstructed_view(lo, hi, targets, self._scenes, radius=0.01 * self._scale())

    def _finish(self) -> None:
        """Camera, background, grid and axes: commands that depend on the whole scene (idempotent)."""
        for command in camera_commands(self.camera()):
            self.window.send(command)
        top, bottom = BACKGROUND
        self.vis["/Background"].set_property("top_color", list(top))
        self.vis["/Background"].set_property("bottom_color", list(bottom))
        lo, hi = self.bounds()
        extent = float(np.max((hi - lo)[:2])) or 1.0
        spacing = _nice(1.5 * extent / 40)  # the viewer's grid: 40 cells over 20 units, scaled to fit
        center = np.round((lo[:2] + hi[:2]) / 2 / spacing) * spacing
        floor = float(lo[2]) - 1e-3 * extent
        grid = np.diag([2 * spacing, 2 * spacing, 2 * spacing, 1.0])
        grid[:3, 3] = [center[0], center[1], floor]
        self.vis["/Grid"].set_transform(grid)
        axes = np.diag([0.16 * self._scale()] * 3 + [1.0])  # the viewer's axes are 0.5 long
        self.vis["/Axes"].set_transform(axes)
        # The viewer's point lights sit about 2 units from the origin and fade out within 10: move
        # them above the scene and let them reach it, whatever its scale.
        mid, size = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)), 1e-9)
        for light, (sx, sy) in (("PointLightNegativeX", (0.6, 0.6)), ("PointLightPositiveX", (-0.6, -0.6))):
            node = self.vis["/Lights"][light]["<object>"]
            node.set_property("position", [float(v) for v in mid + size * np.array([sx, sy, 1.0])])
            node.set_property("distance", 0.0)

    def caption(self) -> str:
        """The overlay's inner HTML."""
        if not self._show_caption:
            return ""
        legend = self._custom_legend if self._custom_legend is not None else list(self._legend.items())
        return caption_html(self.title, self._lines, legend)

    def commands(self) -> list[bytes]:
        """The recorded meshcat commands (msgpack blobs), in replay order."""
        self._finish()
        return self.window.commands()

    def html(self) -> str:
        """The page: meshcat's viewer inline, replaying :meth:`commands` on load."""
        self._finish()
        return self.window.html(title=self.title, caption=self.caption())

    def write_html(self, path: str | Path) -> Path:
        """Write :meth:`html` to ``path`` (parent folders are created; ``.html`` is appended to a name without a
        suffix, another suffix is refused: :func:`armswarm.checks.html_path`); returns the path written."""
        if Path(path).is_dir():
            raise InvalidInputError(f"{path} is a folder; give a file name such as {Path(path) / 'scene.html'}")
        path = checks.html_path(path)
        if path.is_dir():
            raise InvalidInputError(f"{path} is a folder; give a file name such as {path / 'scene.html'}")
        page = self.html()
        try:
            if checks.stream_kind(path) == "stdout":  # /dev/stdout: through sys.stdout, at its position
                checks.write_stdout(page.encode("utf-8"))
            else:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(page, encoding="utf-8")
        except BrokenPipeError:
            raise
        except OSError as exc:  # the disk (or /dev/full) refused it
            raise OutputError(f"cannot write the page {path} ({exc.strerror or exc})") from None
        return path


def _translation(p: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = p
    return m


def _check_trajectory(t: Any, Q: Any, nq: int) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(t, dtype=float).reshape(-1)
    Qs = np.asarray(Q, dtype=float)
    if Qs.ndim != 2 or Qs.shape[1] != nq or len(Qs) != len(times) or len(times) < 1:
        raise InvalidInputError(f"a trajectory is times (T,) and configurations (T, {nq}) with T >= 1; got "
                                f"{times.shape} and {Qs.shape}")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(Qs))):
        raise InvalidInputError("trajectory times and configurations must be finite")
    if len(times) > 1 and np.any(np.diff(times) <= 0):
        raise InvalidInputError("trajectory times must increase strictly")
    return times, Qs


__all__ = ["Recorder", "OBSTACLE_COLOR", "GOAL_COLOR", "TRACE_COLOR", "GHOST_COLOR"]

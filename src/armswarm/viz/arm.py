"""How a :class:`~armswarm.Robot` looks: drawable parts fixed to its joints, posed by forward kinematics.

An :class:`ArmDrawing` holds the robot's visual meshes (the URDF's ``<visual>`` elements, read with
Pinocchio and loaded with trimesh) when it has them, else its collision shapes; capsules and
cylinders thinner than 2 % of the reach (the paper's radius-0 links) get that thickness, and each
joint of the chain gets a sphere; the objects it carries (``robot.attached``) are drawn from their
collision shapes, in their own colour, on their links. Every part is fixed to one Pinocchio joint
with a constant placement, so a pose of the whole arm is one transform per joint (world frame, robot
units) and an animation is one track per joint.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from ..attached import attached_geometry
from ..errors import InvalidInputError
from ..robot import Robot, as_robot
from .shapes import TriMesh, as_trimesh_geometry, coal_mesh, color_int, load_mesh_file, phong, sphere_mesh, weld

LINK_COLOR = 0x4C72B0
JOINT_COLOR = 0x2B2D42
TIP_COLOR = 0xF2A900
ATTACHED_COLOR = 0xDD8452
# Links thinner than this fraction of the reach are drawn this thick (radius).
MIN_LINK_RADIUS_PER_REACH = 0.02
_MESH_SUFFIXES = {".stl", ".obj", ".dae", ".ply", ".off", ".glb", ".gltf"}
# max_faces: the vertex clustering starts with cells of this fraction of the reach, growing 1.5x a step.
_FIRST_CELL_PER_REACH = 1.0 / 400


@dataclass(frozen=True)
class Part:
    """One drawable piece of the arm.

    Attributes:
        name: node name, unique within the arm.
        joint: Pinocchio joint id in ``robot.model`` it is fixed to (0: the world, never moves).
        placement: (4, 4) pose of the mesh in that joint's frame.
        mesh: triangles in the part's own frame (robot units); for a ``primitive``, a coarse
            stand-in used for bounds only.
        color: 0xRRGGBB.
        primitive: a parametric meshcat geometry (e.g. ``Sphere``) drawn instead of ``mesh``
            (a few bytes instead of thousands).
    """

    name: str
    joint: int
    placement: np.ndarray
    mesh: TriMesh
    color: int
    primitive: mg.Geometry | None = None


def _ball(name: str, joint: int, placement: np.ndarray, radius: float, color: int) -> Part:
    """A sphere part: drawn as three.js's parametric sphere, bounded by a coarse mesh."""
    return Part(name, joint, placement, sphere_mesh(radius, 8, 4), color, mg.Sphere(radius))


def _node_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text) or "part"


class ArmDrawing:
    """The parts of ``robot`` and their placements for any configuration.

    Args:
        robot: the arm.
        visuals: True: the URDF's visual meshes (error if it has none); False: collision shapes;
            None: visuals when the URDF has any, else collision shapes.
        color: colour of links drawn from collision shapes (and of visual meshes without one).
        min_radius: display radius of thin links (robot units); default 2 % of the reach.
        max_faces: at most this many triangles in all (None: the meshes as they are): meshes are
            simplified by vertex clustering (vertices within a cell merged; cells from reach / 400,
            grown until the faces fit), for a light page (a notebook's inline view). ``cell`` is
            the cell size used (0: none).
    """

    def __init__(self, robot: Robot, *, visuals: bool | None = None, color: Any = LINK_COLOR,
                 min_radius: float | None = None, max_faces: int | None = None):
        self.robot = robot = as_robot(robot)
        self.color = color_int(color)
        self.min_radius = MIN_LINK_RADIUS_PER_REACH * robot.reach if min_radius is None else float(min_radius)
        if not self.min_radius > 0:
            raise InvalidInputError(f"min_radius must be > 0, got {min_radius!r}")
        self._data = robot.model.createData()
        parts = None
        if visuals is not False:
            parts = self._visual_parts()
            if parts is None and visuals:
                raise InvalidInputError(f"robot {robot.name!r} has no drawable <visual> geometry in its URDF; "
                                        "use visuals=None or False to draw its collision shapes")
        self.source = "visual" if parts else "collision"
        self.parts: list[Part] = (parts if parts else self._collision_parts()) + self._attached_parts()
        self.cell = 0.0
        if max_faces is not None:
            self._simplify(int(max_faces))
        self.joints = sorted({p.joint for p in self.parts})

    def _simplify(self, max_faces: int) -> None:
        """Vertex clustering of the meshes (not of the primitives) until they hold at most ``max_faces``
        triangles (see the class)."""
        meshes = [i for i, p in enumerate(self.parts) if p.primitive is None]
        if sum(len(self.parts[i].mesh[1]) for i in meshes) <= max_faces:
            return
        cell = _FIRST_CELL_PER_REACH * self.robot.reach
        while True:
            simpler = {i: weld(self.parts[i].mesh, tol=cell) for i in meshes}
            if sum(len(m[1]) for m in simpler.values()) <= max_faces or cell > self.robot.reach:
                break
            cell *= 1.5
        self.cell = cell
        self.parts = [dataclasses.replace(p, mesh=simpler[i]) if i in simpler else p for i, p in enumerate(self.parts)]

    # ------------------------------------------------------------------ parts
    def _attached_parts(self) -> list[Part]:
        """The objects the robot carries (``robot.attached``), from their collision shapes, as
        ``attached_<name>`` parts on their links' joints."""
        objects = self.robot.collision_model.geometryObjects
        parts = []
        for k in attached_geometry(self.robot):
            go = objects[k]
            mesh = coal_mesh(go.geometry)
            if mesh is None:
                raise InvalidInputError(f"cannot draw attached object {go.name!r} ({type(go.geometry).__name__})")
            parts.append(Part(_node_name(f"attached_{go.name}"), int(go.parentJoint), go.placement.homogeneous, mesh,
                              ATTACHED_COLOR))
        return parts

    def _collision_parts(self) -> list[Part]:
        robot, parts = self.robot, []
        radii = []
        carried = attached_geometry(robot)
        for k, go in enumerate(robot.collision_model.geometryObjects):
            if k in carried:  # drawn by _attached_parts
                continue
            mesh = coal_mesh(go.geometry, self.min_radius)
            if mesh is None:
                warnings.warn(f"cannot draw collision geometry {go.name!r} ({type(go.geometry).__name__})",
                              stacklevel=3)
                continue
            radius = getattr(go.geometry, "radius", None)
            if radius is not None:
                radii.append(max(float(radius), self.min_radius))
            parts.append(Part(_node_name(go.name), int(go.parentJoint), go.placement.homogeneous, mesh, self.color))
        thickness = float(np.median(radii)) if radii else self.min_radius
        model = robot.model
        for jid in robot.chain.joints:
            parts.append(_ball(f"joint_{_node_name(model.names[jid])}", int(jid), np.eye(4), 1.5 * thickness,
                               JOINT_COLOR))
        tip = model.frames[robot.tip_frame_id]
        parts.append(_ball("tip", int(tip.parentJoint), tip.placement.homogeneous, 1.2 * thickness, TIP_COLOR))
        return parts

    def _visual_parts(self) -> list[Part] | None:
        """Parts from the URDF's ``<visual>`` elements, or None when there are none (or they fail to load)."""
        robot = self.robot
        own = getattr(robot, "visual_model", None)  # a Pinocchio robot's visual model, already reduced
        if own is not None:
            return self._parts_of_visual(own) if own.ngeoms else None
        if getattr(robot, "urdf_text", None) is None:
            return None
        dirs = list(robot.package_dirs)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if robot.urdf_path is not None:
                    model = pin.buildModelFromUrdf(str(robot.urdf_path))
                    visual = pin.buildGeomFromUrdf(model, str(robot.urdf_path), pin.VISUAL, package_dirs=dirs)
                else:
                    model = pin.buildModelFromXML(robot.urdf_text)
                    visual = pin.buildGeomFromUrdfString(model, robot.urdf_text, pin.VISUAL, package_dirs=dirs)
        except (ValueError, RuntimeError) as exc:
            warnings.warn(f"cannot read the visual geometry of {robot.name!r} ({exc}); drawing its collision "
                          "shapes", stacklevel=3)
            return None
        if visual.ngeoms == 0:
            return None
        locked = getattr(robot, "locked_joints", None)  # as given, or a gripper's fingers (Robot.locked_joints)
        if locked is None:
            locked = (getattr(robot, "_init_args", None) or {}).get("locked_joints") or {}
        if locked:
            q_ref = pin.neutral(model)
            ids = []
            for name, value in locked.items():
                jid = model.getJointId(name)
                q_ref[model.joints[jid].idx_q] = float(value)
                ids.append(jid)
            model, (visual,) = pin.buildReducedModel(model, [visual], ids, q_ref)
        if list(model.names) != list(robot.model.names):
            warnings.warn(f"the visual model of {robot.name!r} does not match its kinematic model; drawing its "
                          "collision shapes", stacklevel=3)
            return None
        return self._parts_of_visual(visual)

    def _parts_of_visual(self, visual: pin.GeometryModel) -> list[Part] | None:
        parts: list[Part] = []
        names: set[str] = set()
        for go in visual.geometryObjects:
            own_color = color_int(np.clip(go.meshColor[:3], 0, 1)) if go.overrideMaterial else None
            meshes: list[tuple[TriMesh, int | None]] = []
            path = Path(go.meshPath) if go.meshPath else None
            if path is not None and path.suffix.lower() in _MESH_SUFFIXES and path.is_file():
                meshes = load_mesh_file(path, np.asarray(go.meshScale, dtype=float))
            else:
                mesh = coal_mesh(go.geometry)
                if mesh is not None:
                    meshes = [(mesh, None)]
            for k, (mesh, file_color) in enumerate(meshes):
                name = _node_name(go.name if len(meshes) == 1 else f"{go.name}_{k}")
                while name in names:
                    name += "_"
                names.add(name)
                color = own_color if own_color is not None else file_color if file_color is not None else self.color
                parts.append(Part(name, int(go.parentJoint), go.placement.homogeneous, mesh, color))
        return parts or None

    # ------------------------------------------------------------------ kinematics
    def joint_placements(self, q: Any) -> dict[int, np.ndarray]:
        """World poses (4, 4) of the joints that carry parts, at configuration ``q`` (nq,)."""
        arr, _ = self.robot.as_batch(q, "q")
        qp = self.robot.to_pinocchio(arr)[0]
        pin.forwardKinematics(self.robot.model, self._data, qp)
        return {j: np.array(self._data.oMi[j].homogeneous) for j in self.joints}

    def node(self, joint: int) -> str:
        """Name of the node (under the arm's root) that carries the parts fixed to ``joint``."""
        return f"j{joint:02d}_{_node_name(self.robot.model.names[joint])}"

    # ------------------------------------------------------------------ drawing
    def draw(self, vis: meshcat.Visualizer, q: Any, *, opacity: float = 1.0) -> None:
        """Set every part's object under ``vis`` (once) and pose the arm at ``q``."""
        for part in self.parts:
            node = vis[self.node(part.joint)][part.name]
            geometry = part.primitive if part.primitive is not None else as_trimesh_geometry(part.mesh)
            node.set_object(geometry, phong(part.color, opacity))
            node.set_transform(part.placement)
        self.pose(vis, q)

    def pose(self, vis: meshcat.Visualizer, q: Any) -> None:
        """Set the joint nodes' transforms for ``q`` (inside ``at_time`` they become animation keys)."""
        for joint, matrix in self.joint_placements(q).items():
            if joint:  # joint 0 is the world: it never moves, so it needs no transform (nor keys)
                vis[self.node(joint)].set_transform(matrix)

    def skeleton(self, q: Any) -> np.ndarray:
        """(K, 3) joint origins along the tip's chain, then the tip (world frame)."""
        return self.robot.link_positions(q)

    def bounds(self, q: Any) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lo, hi) of the drawn arm at ``q`` (world frame)."""
        placements = self.joint_placements(q)
        points = []
        for part in self.parts:
            m = placements[part.joint] @ part.placement
            v = np.asarray(part.mesh[0], float)
            if len(v):
                points.append(v @ m[:3, :3].T + m[:3, 3])
        pts = np.concatenate(points) if points else self.skeleton(q)
        return pts.min(axis=0), pts.max(axis=0)

"""Where the camera goes so that a box of interest fills the view, whatever the robot's scale.

World frame: the robot's (z up), robot units. meshcat's camera lives in a y-up frame ("camera
frame" below): a world point (x, y, z) is (x, z, -y) there. :func:`frame_box` returns a
:class:`CameraView` in world coordinates; :func:`camera_commands` turns it into meshcat commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
from meshcat.commands import SetProperty
from meshcat.path import Path as MeshcatPath

from ..errors import InvalidInputError
from ..scene import Scene
from .window import CAMERA_PATH, SetCamTarget

DEFAULT_FOV_DEG = 40.0
# The view is fitted for this width / height; a wider window shows more at the sides.
DESIGN_ASPECT = 4.0 / 3.0
# A planar scene is seen from this many degrees off the z axis (straight down is degenerate for orbiting).
PLANAR_TILT_DEG = 12.0
# A 3-D scene: azimuth (from +x, counter-clockwise about z) and elevation of the camera, in degrees.
SPATIAL_AZIMUTH_DEG = -60.0
SPATIAL_ELEVATION_DEG = 30.0
# When obstacles hide a goal from the default direction, these are tried in order (degrees).
FALLBACK_AZIMUTHS_DEG = (-60.0, -30.0, -90.0, 0.0, -120.0, 30.0, -150.0, 60.0, 180.0, 90.0, 150.0, 120.0)
FALLBACK_ELEVATIONS_DEG = (30.0, 55.0, 10.0)


@dataclass(frozen=True)
class CameraView:
    """A perspective camera: ``position`` and ``target`` in the world frame (robot units), ``fov_deg``
    the vertical field of view, ``near``/``far`` the clipping distances."""

    position: np.ndarray
    target: np.ndarray
    fov_deg: float
    near: float
    far: float


def to_camera_frame(point: Any) -> list[float]:
    """A world point (z up) in meshcat's y-up camera frame."""
    x, y, z = (float(v) for v in np.asarray(point, dtype=float).reshape(3))
    return [x, z, -y]


def view_direction(planar: bool) -> np.ndarray:
    """Unit vector from the target towards the camera (world frame)."""
    if planar:
        tilt = math.radians(PLANAR_TILT_DEG)
        return np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    az, el = math.radians(SPATIAL_AZIMUTH_DEG), math.radians(SPATIAL_ELEVATION_DEG)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def spatial_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector towards a camera at this azimuth (from +x, counter-clockwise about z) and elevation."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def sight_blocked(scenes: Any, eye: Any, point: Any, radius: float) -> bool:
    """True when an obstacle of ``scenes`` touches the line of sight from ``eye`` to ``point`` (a
    capsule of ``radius`` along it, stopped ``2 * radius`` short of the point: a goal inside an
    open shelf is seen through the opening, not blocked by the shelf it sits on)."""
    eye, point = np.asarray(eye, dtype=float), np.asarray(point, dtype=float)
    seg = point - eye
    length = float(np.linalg.norm(seg)) - 2 * radius
    if length <= 0:
        return False
    axis = seg / np.linalg.norm(seg)
    center = eye + axis * length / 2
    z = np.array([0.0, 0.0, 1.0])
    # rotation taking z onto the sight line (a capsule's axis is its local z)
    v, c = np.cross(z, axis), float(z @ axis)
    if np.linalg.norm(v) < 1e-12:
        rotation = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        rotation = np.eye(3) + k + k @ k / (1 + c)
    capsule = coal.Capsule(float(radius), float(length))
    where = coal.Transform3s(rotation, center)
    request = coal.CollisionRequest()
    for scene in scenes:
        for obstacle in scene:
            for shape, placement in obstacle.pieces():
                result = coal.CollisionResult()
                if coal.collide(capsule, where, shape, coal.Transform3s(placement.rotation, placement.translation),
                                request, result):
                    return True
    return False


def unobstructed_view(lo: Any, hi: Any, targets: Any, scenes: list[Scene], *, radius: float,
                      fov_deg: float = DEFAULT_FOV_DEG) -> CameraView:
    """A camera framing the box [lo, hi] (as :func:`frame_box`) from the default direction when no
    obstacle hides ``targets`` (world points, e.g. the goal) from it, else from the first of the
    fallback directions that sees them all; the default direction when none does."""
    default = frame_box(lo, hi, fov_deg=fov_deg)
    if not any(len(scene) for scene in scenes):
        return default
    points = [np.asarray(t, dtype=float).reshape(3) for t in targets]
    for elevation in FALLBACK_ELEVATIONS_DEG:
        for azimuth in FALLBACK_AZIMUTHS_DEG:
            view = frame_box(lo, hi, direction=spatial_direction(azimuth, elevation), fov_deg=fov_deg)
            if not any(sight_blocked(scenes, view.position, p, radius) for p in points):
                return view
    return default


def frame_box(lo: Any, hi: Any, *, planar: bool = False, direction: Any = None, fov_deg: float = DEFAULT_FOV_DEG,
              aspect: float = DESIGN_ASPECT, margin: float = 1.06) -> CameraView:
    """A camera that sees the whole axis-aligned box [lo, hi] (world frame) and little else.

    Args:
        lo, hi: corners of the box (3,), robot units; a flat or point-like box is fine.
        planar: look down the z axis (tilted by ``PLANAR_TILT_DEG``), for arms moving in the x-y plane.
        direction: from the target towards the camera (3,); overrides ``planar``.
        fov_deg: vertical field of view in degrees.
        aspect: width / height the fit is computed for.
        margin: > 1 leaves that much room around the box.
    """
    lo, hi = np.asarray(lo, dtype=float).reshape(3), np.asarray(hi, dtype=float).reshape(3)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise InvalidInputError(f"camera box needs finite lo <= hi, got lo={lo.tolist()}, hi={hi.tolist()}")
    if not (0 < fov_deg < 180 and aspect > 0 and margin >= 1):
        raise InvalidInputError(f"need 0 < fov_deg < 180, aspect > 0, margin >= 1; got {fov_deg}, {aspect}, {margin}")
    d = view_direction(planar) if direction is None else np.asarray(direction, dtype=float).reshape(3)
    if not np.linalg.norm(d) > 0:
        raise InvalidInputError(f"camera direction must be a non-zero vector, got {direction!r}")
    d = d / np.linalg.norm(d)
    size = float(np.linalg.norm(hi - lo))
    if size == 0:
        size = max(1.0, float(np.abs(lo).max()))
        lo, hi = lo - size / 2, hi + size / 2
    center = (lo + hi) / 2
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(-d, up)
    if np.linalg.norm(right) < 1e-9:
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, -d)
    tan_v = math.tan(math.radians(fov_deg) / 2) / margin
    tan_h = tan_v * aspect
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - center
    # A corner p is inside the view from distance D when |p.right| <= tan_h (D - p.d) and likewise vertically.
    along = corners @ d
    distance = float(np.max(np.maximum(along + np.abs(corners @ right) / tan_h,
                                       along + np.abs(corners @ cam_up) / tan_v)))
    distance = max(distance, 1e-3 * size)
    radius = size / 2
    return CameraView(position=center + distance * d, target=center, fov_deg=float(fov_deg),
                      near=max(distance - 4 * radius, distance * 0.01), far=distance + 8 * radius)


def camera_commands(view: CameraView) -> list[Any]:
    """meshcat commands that put the default camera at ``view`` (position, target, fov, clipping)."""
    path = MeshcatPath(CAMERA_PATH)
    return [
        SetProperty("fov", float(view.fov_deg), path),
        SetProperty("near", float(view.near), path),
        SetProperty("far", float(view.far), path),
        SetProperty("position", to_camera_frame(view.position), path),
        SetCamTarget(to_camera_frame(view.target)),
    ]

"""The outcome of :func:`~armswarm.plan_cartesian`: :class:`CartesianPlan`, its summary, JSON form and page."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..goal import rotation_angle
from ..path import Trajectory
from ..robot import Robot
from ..scene import Scene

# The commanded line's colour on the page (the tip's own path keeps the recorder's trace colour).
LINE_COLOR = 0x1F77B4


@dataclass(frozen=True)
class CartesianPlan:
    """A straight-line tool motion, as far as it could be followed; ``success`` only for the whole line.

    Attributes:
        success: the whole line was followed within the deviation, every joint segment proven
            collision-free, and the motion timed.
        status: ``"followed"`` (success), ``"out_of_reach"`` (the line leaves the workspace),
            ``"joint_limit"``, ``"branch_switch"`` (a joint would jump: a singularity or the end of an IK
            branch), ``"collision"`` (the arm would hit something), ``"unproven"`` (a segment the proof
            could not clear, though no sample collides) or ``"too_long"``.
        message: one sentence: what was followed and, when it stopped, ``reason``.
        reason: why the motion stopped short, one sentence ("" on success).
        fraction: share (0..1) of the line's length the certified path achieves (a segment's length is its
            distance plus its angle x reach / (2 pi), so a pure rotation counts).
        segment: index of the segment the path ends in (segment k goes to ``poses[k + 1]``, the k-th
            pose asked for); ``line_parameter``: where exactly (k + the fraction of segment k done).
        path: (K, nq) waypoints from ``start``, every straight joint segment proven collision-free and
            within the deviation; ``path_s``: (K,) the line parameter of each.
        trajectory: the path timed within the joint limits (None when it has no motion).
        deviation, rotation_deviation: bounds on how far the tool strays from the line along the
            path and the timed motion (length unit, rad): the largest measured at dense samples plus
            the most the tip can move between them.
        max_deviation, max_rotation_deviation: the deviations allowed.
        poses: (n + 1, 4, 4) the start's tip pose, then each pose of the line.
        robot, scene, start: the problem; time_s: wall time; clearance: the smallest clearance of
            the path's waypoints (search geometry, moving links).
    """

    success: bool
    status: str
    message: str
    reason: str
    fraction: float
    segment: int
    line_parameter: float
    path: np.ndarray
    path_s: np.ndarray
    trajectory: Trajectory | None
    deviation: float
    rotation_deviation: float
    max_deviation: float
    max_rotation_deviation: float
    poses: np.ndarray
    start: np.ndarray
    clearance: float
    time_s: float
    robot: Robot | None = field(default=None, repr=False)
    scene: Scene | None = field(default=None, repr=False)
    allowed_contacts: frozenset[tuple[str, str]] = frozenset()

    # what a page of armswarm.viz.plan_html reads from a plan
    method = "cartesian"
    iterations = 0
    seed = None

    @property
    def q(self) -> np.ndarray:
        """(nq,) the configuration the path ends at."""
        return self.path[-1]

    @property
    def goal(self) -> np.ndarray:
        """(3,) the line's last position."""
        return self.poses[-1, :3, 3]

    @property
    def goal_rotation(self) -> np.ndarray:
        """(3, 3) the line's last orientation."""
        return self.poses[-1, :3, :3]

    @property
    def error(self) -> float:
        """Distance from the tool at the path's end to the line's last position."""
        return float(np.linalg.norm(self.robot.fk(self.q) - self.goal)) if self.robot is not None else math.nan

    @property
    def rotation_error(self) -> float:
        """Angle (rad) from the tool's orientation at the path's end to the line's last orientation."""
        if self.robot is None:
            return math.nan
        return float(rotation_angle(self.goal_rotation, self.robot.fk_pose(self.q)[:3, :3]))

    def summary(self) -> str:
        """A few readable lines for a terminal."""
        robot = self.robot.name if self.robot is not None else "robot"
        scene = (self.scene.name or f"{len(self.scene)} obstacles") if self.scene is not None else ""
        timed = f", {self.trajectory.duration:.2f} s ({self.trajectory.timing})" if self.trajectory is not None else ""
        return "\n".join([
            f"{'SUCCESS' if self.success else 'PARTIAL'} [{self.status}] {self.message}",
            f"  robot {robot}, scene {scene}, {len(self.poses) - 1} segments, {100 * self.fraction:.1f}% followed "
            f"(ends in segment {self.segment})",
            f"  deviation at most {self.deviation:.3g} and {self.rotation_deviation:.3g} rad "
            f"(allowed {self.max_deviation:.3g} and {self.max_rotation_deviation:.3g} rad)",
            f"  path {len(self.path)} waypoints{timed}   clearance {self.clearance:.4g}"
            f"   time {self.time_s * 1e3:.1f} ms",
        ])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: lists, plain numbers, None for what is not finite or not there; ``path`` rows and
        ``start`` in the order of ``joint_names``; ``trajectory`` a ``JointTrajectory``-shaped dict."""
        names = None if self.robot is None else list(self.robot.joint_names)
        data = {
            "success": bool(self.success), "status": self.status, "message": self.message, "reason": self.reason,
            "fraction": float(self.fraction), "segment": int(self.segment),
            "line_parameter": float(self.line_parameter), "deviation": float(self.deviation),
            "rotation_deviation": float(self.rotation_deviation), "max_deviation": float(self.max_deviation),
            "max_rotation_deviation": float(self.max_rotation_deviation), "clearance": float(self.clearance),
            "time_s": float(self.time_s), "poses": self.poses.tolist(), "start": self.start.tolist(),
            "path": self.path.tolist(), "path_s": self.path_s.tolist(), "joint_names": names,
            "tip_frame": None if self.robot is None else self.robot.tip,
            "duration_s": None if self.trajectory is None else float(self.trajectory.duration),
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(names),
            "robot": None if self.robot is None else self.robot.name,
            "scene": None if self.scene is None else self.scene.name,
        }
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in data.items()}

    def simulate(self, controller: Any = None, rate_hz: float = 1000.0, **options: Any) -> Any:
        """Execute :attr:`trajectory` under feedback control: :meth:`armswarm.Plan.simulate` (the same
        options), this line's allowed contacts left out of the clearance."""
        from ..execution import simulate_plan

        return simulate_plan(self, controller=controller, rate_hz=rate_hz, **options)

    def save_html(self, path: str | Path, *, camera: Any = None) -> Path:
        """Write one self-contained HTML animation: the arm along the path, the commanded line (a trace
        through the poses, each marked) and the obstacles (:func:`armswarm.viz.plan_html.plan_recorder`)."""
        from ..viz.plan_html import plan_recorder

        rec = plan_recorder(self, swarm=False, camera=camera)
        rec.add_trace(self.poses[:, :3, 3], name="line", color=LINE_COLOR, label="commanded line")
        for i, pose in enumerate(self.poses[1:-1]):
            rec.add_goal(pose[:3, 3], rotation=pose[:3, :3], name=f"pose{i}", label=None)
        verdict = "followed" if self.success else f"stopped ({self.status}) at {100 * self.fraction:.0f}%"
        robot = self.robot.name if self.robot is not None else "robot"
        rec.set_caption(f"straight-line tool motion · {robot}", [
            f"{verdict} · {len(self.poses) - 1} segments · deviation at most {self.deviation:.3g} "
            f"(allowed {self.max_deviation:.3g}) and {self.rotation_deviation:.3g} rad",
            self.reason or self.message])
        return rec.write_html(path)

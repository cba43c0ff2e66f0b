"""A :class:`~armswarm.Plan` as one HTML page: robot, obstacles, goal, animated trajectory, swarm ghosts.

:func:`save_plan_html` is what ``Plan.save_html`` calls. The trajectory comes from
:func:`trajectory_of`: ``plan.trajectory`` (``.t`` (T,) s, ``.q`` (T, nq)) when the plan has one,
else ``plan.path`` waypoints (K, nq) timed by joint-space distance, else a straight line in joint
space from ``plan.start`` to ``plan.q``. Ghosts: ``plan.swarm_best`` (the swarm's best
configuration per iteration, which ``plan()`` records).
"""

from __future__ import annotations

import html as html_lib
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..robot import Robot
from ..wording import plural
from .camera import CameraView, frame_box
from .execution_html import add_execution, execution_recorder
from .recorder import Recorder

# Without a trajectory, the straight joint-space line from start to goal lasts this long (s).
LINEAR_DURATION_S = 3.0
# The notebook's inline view (plan_iframe) draws the robot's meshes simplified to at most this many
# triangles: a Panda plan's inline page is then about 1.5 MB (0.85 MB of it meshcat's viewer) instead of
# 4.3 MB with the full visual meshes (135,000 triangles). save_html keeps the meshes as they are.
INLINE_MAX_FACES = 20_000


def trajectory_of(plan: Any, *, duration: float = LINEAR_DURATION_S,
                  samples: int = 91) -> tuple[np.ndarray, np.ndarray]:
    """Times (T,) in s and configurations (T, nq) to animate ``plan`` with.

    ``plan.trajectory`` (an object with ``.t`` and ``.q``) wins; then ``plan.path`` (K, nq)
    waypoints, spread over ``duration`` by joint-space distance; else ``samples`` points on the
    straight line from ``plan.start`` to ``plan.q`` over ``duration``.
    """
    q_goal = np.asarray(plan.q, dtype=float).reshape(-1)
    nq = len(q_goal)
    traj = getattr(plan, "trajectory", None)
    if traj is not None:
        t, Q = np.asarray(traj.t, dtype=float).reshape(-1), np.asarray(traj.q, dtype=float)
        if Q.ndim != 2 or Q.shape != (len(t), nq) or len(t) < 1:
            raise InvalidInputError(f"plan.trajectory must have .t (T,) and .q (T, {nq}); got {t.shape}, {Q.shape}")
        return t - t[0], Q
    path = getattr(plan, "path", None)
    if path is not None:
        P = np.asarray(path, dtype=float)
        if P.ndim == 2 and P.shape[1] == nq and len(P) >= 2:
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
            if s[-1] > 0:
                keep = np.concatenate([[True], np.diff(s) > 0])
                return duration * s[keep] / s[-1], P[keep]
    start = np.asarray(getattr(plan, "start", q_goal), dtype=float).reshape(-1)
    if start.shape != (nq,):
        raise InvalidInputError(f"plan.start must have {nq} joint values, got {start.shape}")
    u = np.linspace(0.0, 1.0, max(int(samples), 2))
    return duration * u, start + u[:, None] * (q_goal - start)


def trajectory_source(plan: Any) -> str:
    """What :func:`trajectory_of` animates for ``plan``, in a few words for the caption."""
    traj = getattr(plan, "trajectory", None)
    if traj is not None:
        return f"timed path, {float(np.asarray(traj.t)[-1] - np.asarray(traj.t)[0]):.2f} s"
    path = getattr(plan, "path", None)
    if path is not None and len(path) >= 2:
        return f"path of {len(path)} waypoints (untimed)"
    return "no path: straight joint-space line, not collision-checked"


def _fmt(x: float) -> str:
    return f"{x:.3g}" if np.isfinite(x) else str(x)


def plan_caption(plan: Any) -> tuple[str, list[str]]:
    """Title and text lines describing ``plan`` (method, robot, scene, error, clearance, iterations, time)."""
    robot = getattr(plan.robot, "name", "robot")
    scene = getattr(plan, "scene", None)
    scene_name = (scene.name or f"{len(scene)} obstacles") if scene is not None else "no obstacles"
    method = str(plan.method)
    title = f"{method.upper() if ':' not in method and ' ' not in method else method} · {robot} · {scene_name}"
    goal = ", ".join(f"{v:.4g}" for v in np.asarray(plan.goal, dtype=float))
    verdict = "success" if getattr(plan, "success", False) else f"failed ({getattr(plan, 'status', '?')})"
    rotation = ""
    if getattr(plan, "goal_rotation", None) is not None:
        rotation = f" · rotation error {_fmt(float(getattr(plan, 'rotation_error', float('nan'))))} rad"
    lines = [
        f"{verdict} · goal ({goal}) · error {_fmt(plan.error)}{rotation} · clearance {_fmt(plan.clearance)}",
        f"{plural(plan.iterations, 'iteration')} · {plan.time_s * 1e3:.1f} ms · seed {getattr(plan, 'seed', None)}"
        f" · motion: {trajectory_source(plan)}",
    ]
    return title, lines


def plan_recorder(plan: Any, *, swarm: bool = True, swarm_configs: Any = None, title: str | None = None,
                  camera: Any = None, max_faces: int | None = None, execution: Any = None) -> Recorder:
    """A :class:`Recorder` holding ``plan``'s scene, animation and caption (before writing); ``camera``
    as in :func:`save_plan_html`; ``max_faces``: the robot's meshes simplified to at most that many
    triangles (None: as they are); ``execution``: an :class:`~armswarm.Execution` drawn beside the plan
    (:func:`~armswarm.viz.execution_html.add_execution`)."""
    robot = getattr(plan, "robot", None)
    if not isinstance(robot, Robot):
        raise InvalidInputError("the plan has no robot attached (plan.robot is None); plans made by "
                                "armswarm.plan() carry theirs")
    t, Q = trajectory_of(plan)
    head, lines = plan_caption(plan)
    rec = Recorder(title=title or head)
    rec.add_robot(robot, Q[0], label="robot", max_faces=max_faces)
    if getattr(plan, "scene", None) is not None and len(plan.scene):
        rec.add_obstacles(plan.scene)
    rec.add_goal(plan.goal, rotation=getattr(plan, "goal_rotation", None))
    if swarm:
        configs = swarm_configs if swarm_configs is not None else getattr(plan, "swarm_best", None)
        if configs is not None and len(configs):
            rec.add_ghosts(np.asarray([np.asarray(c, dtype=float).reshape(-1) for c in configs]))
    rec.add_trajectory(t, Q)
    if execution is not None:
        lines = [*lines, *add_execution(rec, execution, robot=robot)]
    rec.set_caption(title or head, lines)
    set_plan_camera(rec, camera)
    return rec


def set_plan_camera(rec: Recorder, camera: Any) -> None:
    """Apply a ``camera`` choice of :func:`save_plan_html` to ``rec``."""
    if camera is None or (isinstance(camera, str) and camera == "auto"):
        return  # the recorder's default: the arm, its motion and the goal, seen past the obstacles
    if isinstance(camera, str) and camera == "scene":
        lo, hi = rec.bounds()
        rec.set_camera(view=frame_box(lo, hi, planar=rec.planar))
    elif isinstance(camera, CameraView):
        rec.set_camera(view=camera)
    elif isinstance(camera, dict) and {"position", "target"} <= set(camera) <= {"position", "target", "fov_deg"}:
        rec.set_camera(camera["position"], camera["target"], fov_deg=float(camera.get("fov_deg", 40.0)))
    elif not isinstance(camera, str) and np.shape(camera) == (2, 3):
        rec.set_camera(camera[0], camera[1])
    else:
        raise InvalidInputError(
            "camera must be 'auto' (the arm, its motion and the goal, unobstructed), 'scene' (everything drawn), "
            "a CameraView, (position, target) or {'position': ..., 'target': ...[, 'fov_deg': ...]} in the "
            f"world frame, got {camera!r}")


def save_plan_html(plan: Any, path: str | Path, *, swarm: bool = True, swarm_configs: Any = None,
                   title: str | None = None, camera: Any = None, execution: Any = None) -> Path:
    """Write ``plan`` as one self-contained HTML page and return its path.

    Args:
        plan: an :class:`armswarm.Plan` (needs ``.robot``, ``.q``, ``.goal``; uses ``.trajectory``,
            ``.path`` or ``.start``, ``.scene``, ``.swarm_best`` when present).
        path: the ``.html`` file to write (parent folders are created).
        swarm: draw faint ghosts of the swarm's best configuration per iteration.
        swarm_configs: those configurations ((K, nq) or a list of (nq,)); default ``plan.swarm_best``.
            Without either, no ghosts are drawn.
        title: the caption's title; default method, robot and scene.
        camera: where the page's camera starts (it can be orbited): ``None`` / ``"auto"`` frames the
            arm along its motion and the goal (with obstacles near them; planar arms from above),
            from the first direction in which no obstacle hides the goal; ``"scene"`` frames
            everything drawn; or a :class:`~armswarm.viz.camera.CameraView`, ``(position, target)``
            or ``{"position": ..., "target": ..., "fov_deg": ...}`` in the world frame (robot units).
        execution: an :class:`~armswarm.Execution` of the plan (``plan.simulate()``): the executed motion
            as a second, translucent arm in :data:`~armswarm.viz.execution_html.EXECUTED_COLOR`, with its
            tip path and a caption line (errors, saturation, clearance).
    """
    return plan_recorder(plan, swarm=swarm, swarm_configs=swarm_configs, title=title,
                         camera=camera, execution=execution).write_html(path)


def save_execution_html(execution: Any, path: str | Path, *, swarm: bool = True, camera: Any = None,
                        title: str | None = None) -> Path:
    """Write the planned and the executed motion of ``execution`` as one self-contained page and return
    its path: the plan's page with the executed arm (:func:`save_plan_html`) when ``execution.plan`` is
    set, else the reference and the executed arm (:func:`~armswarm.viz.execution_html.execution_recorder`);
    ``swarm``, ``camera`` and ``title`` as for :func:`save_plan_html`."""
    plan = getattr(execution, "plan", None)
    if plan is not None:
        return save_plan_html(plan, path, swarm=swarm, camera=camera, title=title, execution=execution)
    rec = execution_recorder(execution, title=title)
    set_plan_camera(rec, camera)
    return rec.write_html(path)


def plan_iframe(plan: Any, *, swarm: bool = True, camera: Any = None, height_px: int = 480,
                max_faces: int | None = INLINE_MAX_FACES) -> str:
    """``plan``'s page inline, for Jupyter: an ``<iframe srcdoc=...>`` holding the whole page, HTML-escaped
    (the page stays self-contained and offline; its scripts run in the frame, not the notebook). Each
    displayed plan is stored in the notebook, so the robot's meshes are simplified to at most
    ``max_faces`` triangles (:data:`INLINE_MAX_FACES`; None: as they are, as in ``save_html``)."""
    page = plan_recorder(plan, swarm=swarm, camera=camera, max_faces=max_faces).html()
    return (f'<div><iframe srcdoc="{html_lib.escape(page, quote=True)}" style="width: 100%; '
            f'height: {int(height_px)}px; border: 0" sandbox="allow-scripts"></iframe></div>')

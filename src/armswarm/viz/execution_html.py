"""An :class:`~armswarm.Execution` on a page: the planned arm and, translucent, the executed one, together.

:func:`add_execution` adds the executed arm (a second robot layer named ``executed``, drawn from the
collision shapes in :data:`EXECUTED_COLOR`), its tip path and a caption line to a recorder that
already animates the planned motion; :func:`execution_recorder` makes the page of an execution without
a plan (:func:`armswarm.viz.plan_html.save_execution_html` writes either). The execution is read
through its attributes (``t``, ``q``, ``robot``, ...), so this module imports nothing of the simulation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..robot import Robot
from .recorder import Recorder

EXECUTED_COLOR = 0xFF7F0E
EXECUTED_OPACITY = 0.45
EXECUTED_LAYER = "executed"


def execution_caption(execution: Any) -> list[str]:
    """Two caption lines: the controller and the errors; saturation and the executed clearance."""
    how = execution.controller.describe() if hasattr(execution.controller, "describe") else "custom controller"
    sat = f"saturated in {execution.saturated_steps} steps" if execution.saturated else "no saturation"
    touched = f", touched at {execution.first_contact_s:.3f} s" if execution.touched else ""
    return [f"executed ({how}, {execution.rate_hz:.4g} Hz): max joint error {execution.max_joint_error:.3g} rad · "
            f"tip error {execution.max_tip_error:.3g} · final {execution.final_tip_error:.3g}",
            f"{sat} · executed clearance {execution.clearance:.3g} (planned {execution.planned_clearance:.3g}) · "
            f"self {execution.self_clearance:.3g}{touched}"]


def add_execution(rec: Recorder, execution: Any, *, robot: Robot | None = None) -> list[str]:
    """Add the executed arm, animated along ``execution.q`` from the same start time as the planned arm,
    and its tip path; returns the caption lines (:func:`execution_caption`)."""
    robot = robot if robot is not None else getattr(execution, "robot", None)
    if not isinstance(robot, Robot):
        raise InvalidInputError("the execution has no robot attached (execution.robot is None)")
    t, Q = np.asarray(execution.t, dtype=float), np.asarray(execution.q, dtype=float)
    if Q.ndim != 2 or Q.shape != (len(t), robot.nq) or len(t) < 1:
        raise InvalidInputError(f"execution.q must be (T, {robot.nq}) at the times t (T,); got {Q.shape}, {t.shape}")
    rec.add_robot(robot, Q[0], name=EXECUTED_LAYER, visuals=False, color=EXECUTED_COLOR, opacity=EXECUTED_OPACITY,
                  label="executed arm")
    rec.add_trajectory(t, Q, robot=EXECUTED_LAYER, trace=False)
    tips = robot.fk(Q[:: max(1, len(Q) // 400)])
    if len(tips) >= 2 and np.ptp(tips, axis=0).max() > 0:
        rec.add_trace(tips, name=f"{EXECUTED_LAYER}_trace", color=EXECUTED_COLOR, label="executed tip path")
    return execution_caption(execution)


def execution_recorder(execution: Any, *, title: str | None = None) -> Recorder:
    """A recorder with the reference (``execution.q_ref``, in the robot's colours), the obstacles and the
    executed arm, for an execution without a plan."""
    robot = getattr(execution, "robot", None)
    if not isinstance(robot, Robot):
        raise InvalidInputError("the execution has no robot attached (execution.robot is None)")
    scene = getattr(execution, "scene", None)
    head = title or f"execution · {robot.name} · {(scene.name or f'{len(scene)} obstacles') if scene else 'free space'}"
    rec = Recorder(title=head)
    rec.add_robot(robot, np.asarray(execution.q_ref)[0], label="planned arm")
    if scene is not None and len(scene):
        rec.add_obstacles(scene)
    rec.add_trajectory(execution.t, execution.q_ref)
    rec.set_caption(head, add_execution(rec, execution, robot=robot))
    return rec

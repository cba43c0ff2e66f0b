"""A manipulation task as one HTML page: its phases played one after another, the objects it moves with them.

A task is a list of :class:`TaskPhase`: each a motion (a :class:`~armswarm.Plan` or a
:class:`~armswarm.CartesianPlan`: anything :func:`~armswarm.viz.plan_html.trajectory_of` reads) and
the :class:`~armswarm.Attached` object the hand holds during it, if any. The page draws the bare robot
along every phase in turn, the fixed obstacles, and each movable object where it stands until a phase
holds it, then with its link (``link pose x Attached.pose``), and where it was let go afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..attached import Attached
from ..errors import InvalidInputError
from ..obstacles import Obstacle
from ..robot import Robot, as_robot
from ..scene import ObstacleLike, as_scene
from .plan_html import set_plan_camera, trajectory_of
from .recorder import Recorder

# The colour of the objects a task moves (the fixed obstacles keep the recorder's).
OBJECT_COLOR = 0x2E86C1


@dataclass(frozen=True)
class TaskPhase:
    """One phase of a task: ``name`` (the caption's), ``motion`` (a plan with a trajectory or path) and the
    object the hand holds during it (None: none)."""

    name: str
    motion: Any
    holding: Attached | None = None


def _first_placement(obstacle: Obstacle) -> np.ndarray:
    """(4, 4): the world placement of an obstacle's first piece (where its drawn mesh is anchored)."""
    return np.asarray(obstacle.pieces()[0][1].homogeneous, dtype=float)


class _Objects:
    """The movable objects' nodes and where each is now: the transform of its drawing from where it was drawn."""

    def __init__(self, rec: Recorder, robot: Robot, objects: list[Obstacle]):
        self.rec, self.robot = rec, robot
        self.data = robot.model.createData()
        self.drawn = {ob.name: _first_placement(ob) for ob in objects}
        self.now = {name: np.eye(4) for name in self.drawn}
        for ob in objects:
            rec.add_obstacles([ob], name=f"object_{ob.name}", color=OBJECT_COLOR, opacity=0.9, label=ob.name)

    def hold(self, item: Attached, q: np.ndarray) -> None:
        """Move the object ``item`` names with its link at configuration ``q``."""
        model = self.robot.model
        pin.framesForwardKinematics(model, self.data, self.robot.to_pinocchio(np.asarray(q, dtype=float)[None])[0])
        link = self.data.oMf[model.getFrameId(item.link)].homogeneous
        self.now[item.name] = link @ item.pose @ _first_placement(item.shape) @ np.linalg.inv(self.drawn[item.name])

    def key(self, t: float) -> None:
        """Every object where it is now, as a key at ``t`` (s)."""
        with self.rec.at_time(t):
            for name, transform in self.now.items():
                self.rec.root[f"object_{name}"].set_transform(transform)


def task_recorder(robot: Any, obstacles: ObstacleLike, phases: list[TaskPhase], objects: ObstacleLike = (), *,
                  title: str = "armswarm task", camera: Any = None, hold_s: float = 0.4) -> Recorder:
    """A :class:`Recorder` of the task (module docstring): ``robot`` drawn bare, ``obstacles`` fixed,
    ``objects`` movable (each held object named by its :class:`~armswarm.Attached`'s ``name``), the phases
    in order with ``hold_s`` seconds at rest between them; ``camera`` as in
    :func:`~armswarm.viz.save_plan_html`."""
    arm = as_robot(robot)
    movable = list(as_scene(objects))
    phases = list(phases)
    if not phases or not all(isinstance(p, TaskPhase) for p in phases):
        raise InvalidInputError(f"phases must be a non-empty list of TaskPhase, got {phases!r}")
    names = {ob.name for ob in movable}
    for phase in phases:
        if phase.holding is not None and phase.holding.name not in names:
            raise InvalidInputError(f"phase {phase.name!r} holds {phase.holding.name!r}, which is none of the "
                                    f"task's objects ({', '.join(sorted(names)) or 'none'})")
    motions = [trajectory_of(phase.motion) for phase in phases]
    rec = Recorder(title=title)
    rec.add_robot(arm, motions[0][1][0], label="robot")
    rec.add_obstacles(obstacles)
    held = _Objects(rec, arm, movable)
    fps, t, tips = rec.window.fps, 0.0, []
    for phase, (times, Q) in zip(phases, motions):
        span = float(times[-1] - times[0])
        grid = np.linspace(times[0], times[-1], max(2, int(np.ceil(span * fps)) + 1))
        Qr = np.column_stack([np.interp(grid, times, Q[:, j]) for j in range(Q.shape[1])])
        for tk, q in zip(t + hold_s + grid - grid[0], Qr):
            rec.add_keyframe(float(tk), q)
            if phase.holding is not None:
                held.hold(phase.holding, q)
            held.key(float(tk))
        tips.append(arm.fk(Qr))
        t += hold_s + span
    rec.add_keyframe(t + hold_s, motions[-1][1][-1])
    held.key(t + hold_s)
    rec.add_trace(np.vstack(tips))
    lines = [f"{k + 1}. {p.name}" + (f" (holding {p.holding.name})" if p.holding is not None else "")
             for k, p in enumerate(phases)]
    rec.set_caption(title, lines)
    set_plan_camera(rec, camera)
    return rec


def save_task_html(path: str | Path, robot: Any, obstacles: ObstacleLike, phases: list[TaskPhase],
                   objects: ObstacleLike = (), **options: Any) -> Path:
    """Write the task (:func:`task_recorder`, which takes ``options``) as one self-contained HTML page."""
    return task_recorder(robot, obstacles, phases, objects, **options).write_html(path)

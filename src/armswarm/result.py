"""The outcome of :func:`armswarm.plan`: :class:`Plan`, with its summary, JSON form and flat row.

:meth:`Plan.row` is the one flattening of a plan into named columns (scalars, ``q0..q{nq-1}`` for the
goal configuration); the batch CSV, the sweep CSV and the paper benchmark pick their columns from it.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .path import PathResult, Trajectory
from .robot import Robot
from .scene import Scene

STATUSES = ("converged", "max_iter", "time_budget", "unreachable", "infeasible", "no_path")


@dataclass
class Plan:
    """The outcome of :func:`plan`; ``success`` only after an independent re-check.

    Attributes:
        success: error <= tol, the goal configuration is collision-free and within limits, and (with
            ``path=True``) the whole path to it is certified collision-free.
        status: ``"converged"``, ``"max_iter"``, ``"time_budget"`` (the search's time ran out),
            ``"unreachable"``, ``"infeasible"`` or ``"no_path"``.
        message: one human sentence saying what happened.
        q: (nq,) the goal configuration (the best found, also when not successful).
        error: tip distance to the goal at ``q`` (the robot's length unit).
        rotation_error, goal_rotation, rot_tol: for pose goals, the orientation error at ``q``
            (rad), the goal orientation (3, 3) and its tolerance; for position goals NaN, None and
            None (``to_dict()`` and the CSV rows write NaN as null / an empty cell; ``solve_many``
            has NaN too).
        clearance: minimum signed distance of the links that move at ``q`` to the obstacles (less the
            padding) and to each other (negative = penetration), on the search geometry: for mesh
            robots searched on convex hulls, a lower bound of the exact distance. Links fixed to the
            world (a base standing on a table) are left out: their distance is the same for every
            configuration, ``fixed_clearance``. ``robot.clearance(plan.q, plan.scene)`` is the exact
            minimum of both.
        fixed_clearance: the distance of the links fixed to the world to the obstacles (inf without
            any such link or obstacle).
        iterations: the swarm's loop count: iterations until its best cost met ``swarm_tol`` (with
            ``swarm_tol="tol"`` the paper's: until the tolerance was met); 0 when the swarm did not run.
        evaluations: configurations evaluated by the search (local-solver steps, collision checks,
            the swarm's objective).
        time_s: wall time of the whole plan (search, polish, path, checks) in seconds.
        history: the swarm's best cost per iteration, 0 first: (iterations + 1,) with
            ``strategy="swarm"``; with ``"auto"``, of the swarm's last round (without a swarm: the
            answer's goal cost).
        found_by: how the answer was found: ``"start"`` (a local solve from the start), ``"seeds"``
            (local solves from other seeds), ``"swarm"``, or ``""`` (no goal configuration found);
            local_solves: the number of local solves run.
        swarm_error, swarm_time_s: error and time when the swarm stopped, before the polish
            (with ``swarm_tol="tol"`` the paper's "average error" and "converging time"); NaN and 0
            when the swarm did not run.
        swarm_q: the swarm's own answer, before the polish; swarm_success: whether it alone met
            the tolerance collision-free (the paper's success); from_swarm: whether ``q`` is the
            swarm's answer (polished or not), rather than a local solve's or the closest free
            configuration seen.
        polished: whether the polish changed ``q``.
        method: what searched: the optimiser's name (``"pso-c"``) when its swarm went first (a named
            ``method``, ``strategy="swarm"``); with the default pipeline ``"auto: local solve"``,
            ``"auto: seeds"``, ``"auto: swarm (pso-c)"`` (the stage that found ``q``, else the last
            that ran); ``"joint goal (no search)"``; ``"no search"`` when the goal was decided
            infeasible before any.
        path: (K, nq) waypoints from ``start`` to ``q``, every straight segment certified
            collision-free (None when no goal configuration or no path was found, or path=False).
        trajectory: the path timed within the joint velocity/acceleration limits (``.t``, ``.q``,
            ``.qd``, ``.sample(dt)``); path_info: how the path was found, its lengths and time.
        swarm_best: the swarm's best configuration after each iteration, 0 first (the HTML ghosts;
            with ``strategy="auto"``, of the swarm's last round).
    """

    success: bool
    status: str
    message: str
    q: np.ndarray
    error: float
    clearance: float
    iterations: int
    evaluations: int
    time_s: float
    history: np.ndarray
    method: str
    goal: np.ndarray
    tol: float
    start: np.ndarray
    swarm_error: float
    swarm_time_s: float
    polished: bool
    found_by: str = "swarm"
    local_solves: int = 0
    swarm_q: np.ndarray | None = None
    swarm_success: bool = False
    rotation_error: float = math.nan
    goal_rotation: np.ndarray | None = None
    rot_tol: float | None = None
    seed: Any = None
    fixed_clearance: float = math.inf
    from_swarm: bool = False
    robot: Robot | None = field(default=None, repr=False)
    scene: Scene | None = field(default=None, repr=False)
    swarm_population: np.ndarray | None = field(default=None, repr=False)
    swarm_population_cost: np.ndarray | None = field(default=None, repr=False)
    path: np.ndarray | None = field(default=None, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    path_info: PathResult | None = field(default=None, repr=False)
    swarm_best: list[np.ndarray] | None = field(default=None, repr=False)

    def save_html(self, path: str | Path, *, swarm: bool = True, camera: Any = None) -> Path:
        """Write one self-contained HTML animation of this plan (:func:`armswarm.viz.save_plan_html`).

        ``swarm=True`` adds faint ghost arms of the swarm's best configuration per iteration;
        ``camera``: ``"auto"`` (default: the arm, its motion and the goal, past the obstacles),
        ``"scene"`` or a position and target (:func:`~armswarm.viz.save_plan_html`).
        """
        from .viz import save_plan_html

        return save_plan_html(self, path, swarm=swarm, camera=camera)

    def show(self, path: str | Path | None = None, *, swarm: bool = True, camera: Any = None,
             meshcat: Any = None) -> Any:
        """Show the animation: inline in Jupyter, else written to ``path`` (default: a file in the
        temporary folder) and opened in the default web browser. Returns the file (None inline).

        ``meshcat``: draw in a live meshcat server instead (``True``: start one; a zmq URL; or a
        ``meshcat.Visualizer``) and return its ``Visualizer`` (:mod:`armswarm.viz.live`).
        """
        if meshcat is not None:
            from .viz.live import show_live

            return show_live(self, meshcat, swarm=swarm, camera=camera)
        if _in_notebook():
            from IPython.display import HTML, display

            display(HTML(self._repr_html_()))
            return None
        import tempfile
        import webbrowser

        if path is None:
            fd, name = tempfile.mkstemp(prefix="armswarm-plan-", suffix=".html")
            os.close(fd)
            path = name
        written = self.save_html(path, swarm=swarm, camera=camera)
        webbrowser.open(written.resolve().as_uri())
        return written

    def _repr_html_(self) -> str | None:
        """Jupyter's rich display: the self-contained page in an iframe (None without a robot), the
        robot's meshes simplified to at most :data:`~armswarm.viz.plan_html.INLINE_MAX_FACES` triangles
        (a Panda plan: about 1.5 MB instead of the 4.3 MB ``save_html`` writes)."""
        if self.robot is None:
            return None
        from .viz.plan_html import plan_iframe

        return plan_iframe(self)

    def row(self) -> dict[str, Any]:
        """The plan as flat named columns: scalars only (``q0..q{nq-1}`` for ``q``, in the order of
        ``robot.joint_names``; ``path_waypoints`` and ``duration_s`` are None without a certified path,
        ``rotation_error`` for a position goal), in a fixed order."""
        out: dict[str, Any] = {
            "success": bool(self.success), "status": self.status, "error": float(self.error),
            "rotation_error": self._rotation_error(), "clearance": float(self.clearance),
            "swarm_error": float(self.swarm_error), "swarm_success": bool(self.swarm_success),
            "found_by": self.found_by, "local_solves": int(self.local_solves),
            "polished": bool(self.polished), "iterations": int(self.iterations),
            "evaluations": int(self.evaluations), "swarm_time_s": float(self.swarm_time_s),
            "time_s": float(self.time_s), "method": self.method,
            "seed": self.seed if isinstance(self.seed, (int, type(None))) else str(self.seed),
        }
        out.update({f"q{i}": float(v) for i, v in enumerate(self.q)})
        out["path_waypoints"] = None if self.path is None else int(len(self.path))
        out["duration_s"] = None if self.trajectory is None else float(self.trajectory.duration)
        out["message"] = self.message
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (lists and plain numbers). ``q``, ``start`` and ``path`` rows are in the order
        of ``joint_names``; ``goal`` is a position of ``tip_frame``; ``rotation_error`` and ``rot_tol``
        are None for position goals; ``trajectory`` is the timed motion as a ``JointTrajectory``-shaped
        dict (:meth:`Trajectory.to_dict <armswarm.path.Trajectory.to_dict>`) or None."""
        return {
            "success": self.success, "status": self.status, "message": self.message,
            "q": self.q.tolist(), "error": self.error, "clearance": _finite_or_none(self.clearance),
            "fixed_clearance": _finite_or_none(self.fixed_clearance),
            "iterations": self.iterations, "evaluations": self.evaluations, "time_s": self.time_s,
            "swarm_error": _finite_or_none(self.swarm_error), "swarm_time_s": self.swarm_time_s,
            "polished": self.polished, "found_by": self.found_by, "local_solves": self.local_solves,
            "swarm_success": self.swarm_success, "rotation_error": self._rotation_error(),
            "rot_tol": None if self.goal_rotation is None else self.rot_tol,
            "joint_names": None if self.robot is None else list(self.robot.joint_names),
            "tip_frame": None if self.robot is None else self.robot.tip,
            "goal_rotation": None if self.goal_rotation is None else self.goal_rotation.tolist(),
            "method": self.method, "goal": self.goal.tolist(), "tol": self.tol, "start": self.start.tolist(),
            "seed": self.seed if isinstance(self.seed, (int, type(None))) else str(self.seed),
            "path": None if self.path is None else self.path.tolist(),
            "path_method": None if self.path_info is None else self.path_info.method,
            "duration_s": None if self.trajectory is None else self.trajectory.duration,
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(
                None if self.robot is None else list(self.robot.joint_names)),
            "robot": None if self.robot is None else self.robot.name,
            "scene": None if self.scene is None else self.scene.name,
        }

    def _rotation_error(self) -> float | None:
        """The orientation error for pose goals; None (JSON null, an empty CSV cell) for position goals."""
        return None if self.goal_rotation is None else float(self.rotation_error)

    def summary(self) -> str:
        """A few readable lines for a terminal."""
        deg = np.degrees(self.q)
        robot = self.robot.name if self.robot is not None else "robot"
        scene = (self.scene.name or f"{len(self.scene)} obstacles") if self.scene is not None else ""
        clearance = f"   clearance {self.clearance:.4g}"
        if self.fixed_clearance < self.clearance:
            clearance += f" (links fixed to the world: {self.fixed_clearance:.4g})"
        if self.swarm_q is not None and self.from_swarm:
            how = f"the swarm's {self.swarm_error:.3g}, polished" if self.polished else "the swarm's answer as it was"
            search = f"  error {self.error:.3e} ({how}){clearance}"
        elif self.swarm_q is not None:
            source = {"start": "a local solve from the start", "seeds": "local solves from seeds"}.get(
                self.found_by, "the closest configuration seen")
            verdict = "" if self.swarm_success else ", not a collision-free answer"
            search = (f"  error {self.error:.3e} (from {source}; the swarm's best: error {self.swarm_error:.3g}"
                      f"{verdict}){clearance}")
        else:
            search = f"  error {self.error:.3e}{clearance}"
        if self.iterations or self.swarm_q is not None:
            effort = (f"  iterations {self.iterations}   evaluations {self.evaluations}"
                      f"   time {self.time_s * 1e3:.2f} ms (swarm {self.swarm_time_s * 1e3:.2f} ms)")
        else:
            effort = (f"  local solves {self.local_solves}   evaluations {self.evaluations}"
                      f"   time {self.time_s * 1e3:.2f} ms")
        lines = [
            f"{'SUCCESS' if self.success else 'FAILED'} [{self.status}] {self.message}",
            f"  robot {robot}, scene {scene}, method {self.method}, seed {self.seed}",
            f"  goal {np.array2string(self.goal, precision=4)}   tol {self.tol:.4g}",
            search, effort,
            f"  q [deg] {np.array2string(deg, precision=2, suppress_small=True)}",
        ]
        if self.path_info is not None:
            info = self.path_info
            timed = f", {self.trajectory.duration:.2f} s at the joint limits" if self.trajectory is not None else ""
            lines.append(f"  path {info.method}: {info.message}{timed}")
        return "\n".join(lines)


def _in_notebook() -> bool:
    """True inside a Jupyter kernel (an IPython shell with a kernel), where HTML displays inline."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return shell is not None and getattr(shell, "kernel", None) is not None


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


"""The outcome of :func:`armswarm.plan`: :class:`Plan`, with its summary, JSON form and flat row.

:data:`FIELDS` is the one schema of a plan's plain forms: :meth:`Plan.row` (named scalar columns,
``q0..q{nq-1}`` for the goal configuration; the batch CSV, the sweep CSV and the paper benchmark pick
their columns from it) and :meth:`Plan.to_dict` (the JSON form) are its projections.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .path import PathResult, Trajectory
from .robot import Robot
from .scene import Scene

if TYPE_CHECKING:
    from .execution import Execution


@dataclass(frozen=True)
class SearchReport:
    """What the goal-configuration search did: :attr:`Plan.search` (its fields are also the plan's
    read-only attributes of the same names, documented on :class:`Plan`)."""

    iterations: int = 0
    evaluations: int = 0
    history: np.ndarray = field(default_factory=lambda: np.empty(0))
    found_by: str = ""
    local_solves: int = 0
    polished: bool = False
    swarm_q: np.ndarray | None = None
    swarm_success: bool = False
    swarm_error: float = math.nan
    swarm_time_s: float = 0.0
    from_swarm: bool = False
    swarm_population: np.ndarray | None = field(default=None, repr=False)
    swarm_population_cost: np.ndarray | None = field(default=None, repr=False)
    swarm_best: list[np.ndarray] | None = field(default=None, repr=False)


def _search_attribute(name: str) -> property:
    return property(lambda plan: getattr(plan.search, name),
                    doc=f"``plan.search.{name}`` (:class:`SearchReport`; see the attributes of :class:`Plan`).")


@dataclass(frozen=True)
class Plan:
    """The outcome of :func:`plan`; ``success`` only after an independent re-check. Frozen: built once,
    by :mod:`armswarm.report`, from three parts: :attr:`search` (:class:`SearchReport`: what the
    goal-configuration search did), :attr:`path_info` (:class:`~armswarm.path.PathResult`: how the path
    was found) and :attr:`trajectory` (:class:`~armswarm.path.Trajectory`: its timing); the search's
    fields and ``path`` are read-only attributes of the plan itself.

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
        allowed_contacts: the pairs (link or object, obstacle) this plan let touch (``simulate`` leaves
            them out of the executed motion's clearance too).
        swarm_best: the swarm's best configuration after each iteration, 0 first (the HTML ghosts;
            with ``strategy="auto"``, of the swarm's last round).
    """

    success: bool
    status: str
    message: str
    q: np.ndarray
    error: float
    clearance: float
    time_s: float
    method: str
    goal: np.ndarray
    tol: float
    start: np.ndarray
    search: SearchReport = field(default_factory=SearchReport)
    rotation_error: float = math.nan
    goal_rotation: np.ndarray | None = None
    rot_tol: float | None = None
    seed: Any = None
    fixed_clearance: float = math.inf
    robot: Robot | None = field(default=None, repr=False)
    scene: Scene | None = field(default=None, repr=False)
    path_info: PathResult | None = field(default=None, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    allowed_contacts: frozenset[tuple[str, str]] = frozenset()

    iterations = _search_attribute("iterations")
    evaluations = _search_attribute("evaluations")
    history = _search_attribute("history")
    found_by = _search_attribute("found_by")
    local_solves = _search_attribute("local_solves")
    polished = _search_attribute("polished")
    swarm_q = _search_attribute("swarm_q")
    swarm_success = _search_attribute("swarm_success")
    swarm_error = _search_attribute("swarm_error")
    swarm_time_s = _search_attribute("swarm_time_s")
    from_swarm = _search_attribute("from_swarm")
    swarm_population = _search_attribute("swarm_population")
    swarm_population_cost = _search_attribute("swarm_population_cost")
    swarm_best = _search_attribute("swarm_best")

    @property
    def path(self) -> np.ndarray | None:
        """(K, nq) certified waypoints from ``start`` to ``q`` (``path_info.path``), or None."""
        return None if self.path_info is None else self.path_info.path

    def save_html(self, path: str | Path, *, swarm: bool = True, camera: Any = None, execution: Any = None) -> Path:
        """Write one self-contained HTML animation of this plan (:func:`armswarm.viz.save_plan_html`).

        ``swarm=True`` adds faint ghost arms of the swarm's best configuration per iteration;
        ``camera``: ``"auto"`` (default: the arm, its motion and the goal, past the obstacles),
        ``"scene"`` or a position and target (:func:`~armswarm.viz.save_plan_html`); ``execution``: an
        :class:`~armswarm.Execution` of this plan (:meth:`simulate`), drawn as a second, translucent arm.
        """
        from .viz import save_plan_html

        return save_plan_html(self, path, swarm=swarm, camera=camera, execution=execution)

    def simulate(self, controller: Any = None, rate_hz: float = 1000.0, *, settle_s: float = 0.5,
                 q0: Any = None, qd0: Any = None, clearance_every: int = 1) -> Execution:
        """Execute :attr:`trajectory` under feedback control on the robot's dynamics and return the
        :class:`~armswarm.Execution` (:func:`armswarm.simulate`: computed torque + PD by default,
        torques clipped at the URDF's effort limits, RK4 at ``rate_hz``, ``settle_s`` at the end)."""
        from .execution import simulate_plan

        return simulate_plan(self, controller=controller, rate_hz=rate_hz, settle_s=settle_s, q0=q0, qd0=qd0,
                             clearance_every=clearance_every)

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
        """The plan as flat named columns (:data:`FIELDS` with ``row=True``, in their order): scalars only,
        ``q0..q{nq-1}`` for ``q`` in the order of ``robot.joint_names``; ``path_waypoints`` and
        ``duration_s`` are None without a certified path, ``rotation_error`` for a position goal."""
        out: dict[str, Any] = {}
        for spec in FIELDS:
            if spec.row:
                value = spec.get(self)
                if spec.name == "q":
                    out.update({f"q{i}": float(v) for i, v in enumerate(value)})
                else:
                    out[spec.name] = value
        return out

    def pick(self, columns: Sequence[str]) -> dict[str, Any]:
        """The named columns of :meth:`row` (names from :func:`row_columns`), for rows that keep a subset."""
        row = self.row()
        return {name: row[name] for name in columns}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (:data:`FIELDS` with ``json=True``: lists, plain numbers, None for what is
        not finite or not there). ``q``, ``start`` and ``path`` rows are in the order of ``joint_names``;
        ``goal`` is a position of ``tip_frame``; ``rotation_error`` and ``rot_tol`` are None for position
        goals; ``trajectory`` is the timed motion as a ``JointTrajectory``-shaped dict
        (:meth:`Trajectory.to_dict <armswarm.path.Trajectory.to_dict>`) or None."""
        return {spec.name: _json_value(spec.get(self)) for spec in FIELDS if spec.json}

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



def _json_value(value: Any) -> Any:
    """A plain JSON value: arrays as lists, non-finite numbers as None."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class Field:
    """One named value of a plan, in its plain form: a column of :meth:`Plan.row` (``row``), a key of
    :meth:`Plan.to_dict` (``json``), or both."""

    name: str
    get: Callable[[Plan], Any]
    row: bool = True
    json: bool = True


def _joint_names(p: Plan) -> list[str] | None:
    return None if p.robot is None else list(p.robot.joint_names)


def _rotation_error(p: Plan) -> float | None:
    """The orientation error for pose goals; None (JSON null, an empty CSV cell) for position goals."""
    return None if p.goal_rotation is None else float(p.rotation_error)


# The one schema of a plan's plain forms: row() (the batch and sweep CSVs, the paper benchmark's rows)
# and to_dict() (--json) are these, in this order.
FIELDS: tuple[Field, ...] = (
    Field("success", lambda p: bool(p.success)),
    Field("status", lambda p: p.status),
    Field("error", lambda p: float(p.error)),
    Field("rotation_error", _rotation_error),
    Field("clearance", lambda p: float(p.clearance)),
    Field("fixed_clearance", lambda p: float(p.fixed_clearance), row=False),
    Field("swarm_error", lambda p: float(p.swarm_error)),
    Field("swarm_success", lambda p: bool(p.swarm_success)),
    Field("found_by", lambda p: p.found_by),
    Field("local_solves", lambda p: int(p.local_solves)),
    Field("polished", lambda p: bool(p.polished)),
    Field("iterations", lambda p: int(p.iterations)),
    Field("evaluations", lambda p: int(p.evaluations)),
    Field("swarm_time_s", lambda p: float(p.swarm_time_s)),
    Field("time_s", lambda p: float(p.time_s)),
    Field("method", lambda p: p.method),
    Field("seed", lambda p: p.seed if isinstance(p.seed, (int, type(None))) else str(p.seed)),
    Field("q", lambda p: np.asarray(p.q, dtype=float)),
    Field("joint_names", _joint_names, row=False),
    Field("tip_frame", lambda p: None if p.robot is None else p.robot.tip, row=False),
    Field("goal", lambda p: np.asarray(p.goal, dtype=float), row=False),
    Field("goal_rotation", lambda p: p.goal_rotation, row=False),
    Field("tol", lambda p: float(p.tol), row=False),
    Field("rot_tol", lambda p: None if p.goal_rotation is None else p.rot_tol, row=False),
    Field("start", lambda p: np.asarray(p.start, dtype=float), row=False),
    Field("path", lambda p: p.path, row=False),
    Field("path_method", lambda p: None if p.path_info is None else p.path_info.method, row=False),
    Field("path_waypoints", lambda p: None if p.path is None else int(len(p.path)), json=False),
    Field("duration_s", lambda p: None if p.trajectory is None else float(p.trajectory.duration)),
    Field("trajectory", lambda p: None if p.trajectory is None else p.trajectory.to_dict(_joint_names(p)), row=False),
    Field("robot", lambda p: None if p.robot is None else p.robot.name, row=False),
    Field("scene", lambda p: None if p.scene is None else p.scene.name, row=False),
    Field("message", lambda p: p.message),
)


def row_columns(*names: str) -> tuple[str, ...]:
    """``names``, checked to be scalar columns of :meth:`Plan.row` (``q`` expands, so it is none): the
    sweep's and the benchmarks' rows name the plan's columns they keep with this, so that a renamed
    column fails where the row is defined, not in a CSV."""
    scalars = {spec.name for spec in FIELDS if spec.row and spec.name != "q"}
    unknown = [name for name in names if name not in scalars]
    if unknown:
        raise ValueError(f"not a column of Plan.row(): {', '.join(unknown)}")
    return names

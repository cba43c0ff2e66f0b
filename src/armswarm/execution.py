"""Execution under feedback control: a timed trajectory tracked by a torque controller on the robot's own
dynamics, torques clipped at the URDF's effort limits (:func:`simulate`, ``Plan.simulate``).

The scheme, at ``rate_hz`` (default 1000 Hz, step ``dt = 1 / rate_hz``):

* at each step time ``t_k = k dt`` the controller (default :class:`~armswarm.control.ComputedTorque`)
  reads the state and the reference ``trajectory.evaluate_all(t_k)`` (positions, velocities,
  accelerations); its torque is clipped at ``robot.model.effortLimit`` (joints without a limit are not
  clipped, and listed) and held constant until ``t_{k+1}`` (a zero-order hold, as a digital controller);
* the state moves on by one classical Runge-Kutta (RK4) step of ``qdd = ABA(q, qd, tau)`` (Pinocchio's
  forward dynamics, the URDF's inertias, gravity on), in the robot's joint coordinates (a continuous
  joint's angle is integrated as it is, then written as (cos, sin) for Pinocchio);
* after the trajectory ends, its last configuration is held (zero velocity and acceleration) for
  ``settle_s`` seconds (default :data:`DEFAULT_SETTLE_S`), so the final error is the error at rest.

What is measured (:class:`Execution`): the joint and tool (tip frame) tracking errors against the
reference at the same times, torque saturation, and the clearance of the executed configurations on
the robot's exact collision geometry (``robot.clearance``), to the obstacles and between its own links,
beside the planned configurations' at the same times.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import checks
from .control import ComputedTorque, Controller, Dynamics, as_controller
from .errors import ArmswarmWarning, InvalidInputError
from .robot import Robot, as_robot
from .scene import ObstacleLike, Scene, as_scene

#: After the trajectory, its last configuration is held this long (s) before the final error is read.
DEFAULT_SETTLE_S = 0.5
DEFAULT_RATE_HZ = 1000.0
#: A simulation takes at most this many control steps (200 s of motion at 1 kHz; a 7-joint arm's
#: record then takes about 100 MB).
MAX_STEPS = 200_000


@dataclass(frozen=True)
class Execution:
    """A simulated execution of a trajectory (:func:`simulate`). Arrays have one row per control step
    time ``t[k] = k / rate_hz``, from 0 to the trajectory's end plus ``settle_s``.

    Attributes:
        t: (T,) times [s]; q, qd: (T, nq) the executed positions and velocities; tau: (T, nq) the
            torques commanded at ``t[k]`` (after clipping), held until ``t[k+1]``; q_ref, qd_ref:
            (T, nq) the reference at the same times; tip, tip_ref: (T, 3) the tip frame's executed
            and planned positions.
        max_joint_error: the largest ``|q - q_ref|`` over joints and times (rad, or the length unit
            for a prismatic joint); max_joint_errors: (nq,) the same per joint.
        max_tip_error: the largest distance between the executed and the planned tip (length unit).
        final_joint_error, final_tip_error: the same at the last time, after settling.
        saturated: whether any commanded torque was clipped; saturated_steps: in how many control
            steps; saturated_joints: the joints clipped at least once; saturation_steps: (nq,) the
            steps per joint; peak_torque: (nq,) the largest ``|tau|`` commanded before clipping.
        effort_limit: (nq,) the limits applied (``inf`` where the URDF gives none: no clipping);
            unlimited_joints: the names of those joints.
        clearance: the minimum over the executed configurations (every ``clearance_every``-th,
            and the last) of ``robot.clearance(q, scene, self_collision=False)``: the exact signed
            distance of the robot's collision geometry (links fixed to the world included: a base
            standing on a table sets it) to the obstacles (negative: penetration; ``inf`` without
            obstacles); self_clearance: the same between the robot's own checked link pairs
            (``robot.clearance(q)``); planned_clearance, planned_self_clearance: the same over the
            reference configurations of the same times; touched: whether an executed configuration
            touched an obstacle or itself (a clearance <= 0); first_contact_s: the first time checked
            at which it did (None).
        joint_limit_excess: how far the executed motion went beyond the joint limits (0: within them).
        completed: False when the state stopped being finite (a diverging custom controller); the
            arrays then end at the last finite step and ``message`` says when.
        rate_hz, settle_s, duration_s (the trajectory's), clearance_every, controller, integrator
            (``"rk4, torque held over each step"``), wall_time_s (the simulation, without the
            clearance); robot, scene, trajectory; plan: the plan executed (None from :func:`simulate`).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tip: np.ndarray
    tip_ref: np.ndarray
    max_joint_error: float
    max_joint_errors: np.ndarray
    max_tip_error: float
    final_joint_error: float
    final_tip_error: float
    saturated: bool
    saturated_steps: int
    saturated_joints: tuple[str, ...]
    saturation_steps: np.ndarray
    peak_torque: np.ndarray
    effort_limit: np.ndarray
    unlimited_joints: tuple[str, ...]
    clearance: float
    self_clearance: float
    planned_clearance: float
    planned_self_clearance: float
    touched: bool
    first_contact_s: float | None
    joint_limit_excess: float
    completed: bool
    message: str
    rate_hz: float
    settle_s: float
    duration_s: float
    clearance_every: int
    controller: Any
    integrator: str
    wall_time_s: float
    robot: Robot | None = field(default=None, repr=False)
    scene: Scene | None = field(default=None, repr=False)
    trajectory: Any = field(default=None, repr=False)
    plan: Any = field(default=None, repr=False)

    def summary(self) -> str:
        """A few readable lines for a terminal."""
        name = self.robot.name if self.robot is not None else "robot"
        how = self.controller.describe() if hasattr(self.controller, "describe") else type(self.controller).__name__
        touched = f", TOUCHED at {self.first_contact_s:.3f} s" if self.touched else ""
        sat = (f"saturated in {self.saturated_steps} of {len(self.t)} steps ({', '.join(self.saturated_joints)})"
               if self.saturated else "no torque saturated")
        lines = [
            f"{'EXECUTED' if self.completed else 'DIVERGED'}: {self.message}",
            f"  robot {name}, {how}, {self.rate_hz:.4g} Hz ({self.integrator}), settle {self.settle_s:.3g} s",
            f"  max error: joints {self.max_joint_error:.3e} rad, tip {self.max_tip_error:.3e}"
            f"   final: joints {self.final_joint_error:.3e}, tip {self.final_tip_error:.3e}",
            f"  {sat}; clearance executed {self.clearance:.4g} (planned {self.planned_clearance:.4g}), self "
            f"{self.self_clearance:.4g} (planned {self.planned_self_clearance:.4g})"
            f"{touched}",
        ]
        if self.unlimited_joints:
            lines.append(f"  no effort limit in the URDF (not clipped): {', '.join(self.unlimited_joints)}")
        return "\n".join(lines)

    def save_html(self, path: str | Path, *, swarm: bool = True, camera: Any = None, title: str | None = None) -> Path:
        """One HTML page with the planned and the executed motion together
        (:func:`armswarm.viz.plan_html.save_execution_html`: with a plan, its page with the executed arm
        added; ``swarm``, ``camera``, ``title`` as for ``Plan.save_html``)."""
        from .viz.plan_html import save_execution_html

        return save_execution_html(self, path, swarm=swarm, camera=camera, title=title)


def _trajectory(value: Any) -> Any:
    duration = getattr(value, "duration", None)
    if not callable(getattr(value, "evaluate_all", None)) or not checks.is_real(duration) \
            or not (math.isfinite(duration) and duration >= 0):
        raise InvalidInputError("trajectory must be an armswarm.path.Trajectory (plan.trajectory) or have .duration "
                                f"(s) and .evaluate_all(times) -> (q, qd, qdd); got {checks.short_repr(value)}")
    return value


def _references(trajectory: Any, times: np.ndarray, nq: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference at ``times``: the trajectory, then its last configuration at rest."""
    q, qd, qdd = (np.array(a, dtype=float) for a in trajectory.evaluate_all(times))
    if q.shape != (len(times), nq) or qd.shape != q.shape or qdd.shape != q.shape:
        raise InvalidInputError(f"the trajectory gives configurations of shape {q.shape}; the robot has {nq} joints")
    after = times > trajectory.duration
    qd[after], qdd[after] = 0.0, 0.0
    return q, qd, qdd


def _initial(value: Any, default: np.ndarray, what: str) -> np.ndarray:
    if value is None:
        return default.copy()
    arr = checks.real_array(value, what, f"{len(default)} finite joint values")
    if arr.shape != default.shape:
        raise InvalidInputError(f"{what} must have {len(default)} joint values, got shape {arr.shape}")
    return arr


def _rk4(dyn: Dynamics, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of (q, qd)' = (qd, ABA(q, qd, tau)), ``tau`` held."""
    a1 = dyn.forward(q, qd, tau)
    v2 = qd + 0.5 * dt * a1
    a2 = dyn.forward(q + 0.5 * dt * qd, v2, tau)
    v3 = qd + 0.5 * dt * a2
    a3 = dyn.forward(q + 0.5 * dt * v2, v3, tau)
    v4 = qd + dt * a3
    a4 = dyn.forward(q + dt * v3, v4, tau)
    return q + dt / 6 * (qd + 2 * v2 + 2 * v3 + v4), qd + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


@dataclass
class _Run:
    """The loop's record (arrays filled step by step)."""

    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    raw: np.ndarray
    steps: int
    diverged_at: float | None = None


def _run(dyn: Dynamics, controller: Controller, times: np.ndarray, refs: tuple, q0: np.ndarray,
         qd0: np.ndarray) -> _Run:
    """The control loop: torque, clip, hold, RK4, for every step time."""
    n, nq = len(times), dyn.nq
    rec = _Run(np.empty((n, nq)), np.empty((n, nq)), np.empty((n, nq)), np.empty((n, nq)), n)
    q_ref, qd_ref, qdd_ref = refs
    limit = dyn.effort_limit
    dt = float(times[1] - times[0]) if n > 1 else 0.0
    q, qd = q0, qd0
    for k in range(n):
        raw = np.asarray(controller.torque(dyn, float(times[k]), q, qd, q_ref[k], qd_ref[k], qdd_ref[k]), dtype=float)
        if raw.shape != (nq,):
            raise InvalidInputError(f"the controller's torque must have shape ({nq},), got {raw.shape}")
        if not (np.all(np.isfinite(raw)) and np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            rec.steps, rec.diverged_at = k, float(times[k])
            break
        tau = np.clip(raw, -limit, limit)
        rec.q[k], rec.qd[k], rec.tau[k], rec.raw[k] = q, qd, tau, raw
        if k + 1 < n:
            q, qd = _rk4(dyn, q, qd, tau, dt)
    return rec


def _clearances(robot: Robot, scene: Scene, Q: np.ndarray, idx: np.ndarray, allowed: Any
                ) -> tuple[np.ndarray, np.ndarray]:
    """The exact clearances of the rows ``idx`` of ``Q``: (to the obstacles but the ``allowed`` contacts,
    between the robot's own links)."""
    Qc = Q[idx]
    obstacles = robot.collision_world(scene, self_collision=False, allowed_contacts=allowed).clearance(Qc) \
        if len(scene) else np.full(len(Qc), np.inf)
    return np.asarray(obstacles, dtype=float).reshape(-1), np.asarray(robot.clearance(Qc), dtype=float).reshape(-1)


def _excess(robot: Robot, Q: np.ndarray) -> float:
    below = np.max(robot.lower - Q, initial=0.0)
    above = np.max(Q - robot.upper, initial=0.0)
    return float(max(below, above, 0.0))


def simulate(robot: Robot, trajectory: Any, obstacles: ObstacleLike = None, *, controller: Any = None,
             rate_hz: float = DEFAULT_RATE_HZ, settle_s: float = DEFAULT_SETTLE_S, q0: Any = None, qd0: Any = None,
             clearance_every: int = 1, plan: Any = None, allowed_contacts: Any = ()) -> Execution:
    """Simulate ``robot`` tracking ``trajectory`` under feedback control (module docstring: the scheme).

    Args:
        robot: the arm; its Pinocchio model's inertias are simulated (a robot without any, such as the
            bundled ``planar5``, raises :class:`~armswarm.errors.RobotModelError` naming the links).
        trajectory: a :class:`~armswarm.path.Trajectory` (``plan.trajectory``), or anything with
            ``.duration`` and ``.evaluate_all(times)``.
        obstacles: the scene the clearance is measured against (None: free space, self-collision only).
        controller: None (:class:`~armswarm.ComputedTorque` at 5 Hz, critically damped), a
            ``ComputedTorque(kp=..., kd=...)``, or any :class:`~armswarm.control.Controller`.
        rate_hz: the control and integration rate (Hz, default 1000); a ``ComputedTorque`` whose
            error dynamics are unstable at this rate is refused.
        settle_s: how long the last configuration is held after the trajectory (s, default 0.5).
        q0, qd0: the initial state (default: the trajectory's start, at its velocity).
        clearance_every: the clearance is computed at every this-many-th executed sample (and the last):
            1 (default) is every sample; on a Panda's meshes each costs about 0.35 ms.
        plan: the :class:`~armswarm.Plan` the trajectory comes from, kept for the page (``Plan.simulate``).
        allowed_contacts: pairs (link or attached object, obstacle) left out of the clearance, as the plan
            let them touch (``Plan.simulate`` passes the plan's).

    The robot's own inertias are simulated: an object it carries (:class:`~armswarm.Attached`) moves with
    its link in the clearance, but its mass is not in the dynamics (a warning says so).
    """
    robot = as_robot(robot)
    trajectory = _trajectory(trajectory)
    scene = as_scene(obstacles)
    controller = as_controller(controller)
    rate = checks.positive(rate_hz, "rate_hz", "rate (Hz)")
    settle = checks.non_negative(settle_s, "settle_s", "time (s)")
    every = checks.count(clearance_every, "clearance_every")
    span = float(trajectory.duration) + settle
    steps = math.floor(span * rate + 1e-9)
    if steps + 1 > MAX_STEPS:
        raise InvalidInputError(f"rate_hz={rate:.4g} over {span:.4g} s is {steps + 1:,} control steps; the limit is "
                                f"{MAX_STEPS:,}: lower rate_hz or settle_s")
    if isinstance(controller, ComputedTorque):
        controller.check_rate(robot.nq, 1.0 / rate, robot.joint_names)
    dyn = Dynamics(robot)
    if robot.attached:
        names = ", ".join(a.name for a in robot.attached)
        warnings.warn(f"simulate: the carried objects ({names}) have no mass in the dynamics; the tracking errors "
                      "and torques are those of the robot alone", ArmswarmWarning, stacklevel=2)
    times = np.arange(steps + 1) / rate
    refs = _references(trajectory, times, robot.nq)
    start = _initial(q0, refs[0][0], "q0"), _initial(qd0, refs[1][0], "qd0")
    began = time.perf_counter()
    run = _run(dyn, controller, times, refs, *start)
    wall = time.perf_counter() - began
    return _measure(robot, scene, trajectory, times, refs, run, dyn,
                    dict(rate_hz=rate, settle_s=settle, duration_s=float(trajectory.duration), clearance_every=every,
                         controller=controller, integrator="rk4, torque held over each step", wall_time_s=wall,
                         robot=robot, scene=scene, trajectory=trajectory, plan=plan,
                         allowed_contacts=allowed_contacts))


def _measure(robot: Robot, scene: Scene, trajectory: Any, times: np.ndarray, refs: tuple, run: _Run, dyn: Dynamics,
             settings: dict[str, Any]) -> Execution:
    """The :class:`Execution` of a finished loop: errors, saturation, clearance."""
    n = run.steps
    if n == 0:
        raise InvalidInputError("the initial state is not finite, or the controller's first torque is not")
    t, Q, Qd, tau, raw = times[:n], run.q[:n], run.qd[:n], run.tau[:n], run.raw[:n]
    q_ref, qd_ref = refs[0][:n], refs[1][:n]
    tip, tip_ref = robot.fk(Q), robot.fk(q_ref)
    joint_err = np.abs(Q - q_ref)
    tip_err = np.linalg.norm(tip - tip_ref, axis=1)
    clipped = np.abs(raw) > dyn.effort_limit
    per_joint = clipped.sum(axis=0)
    idx = np.unique(np.append(np.arange(0, n, settings["clearance_every"]), n - 1))
    allowed = settings.pop("allowed_contacts")
    executed, own = _clearances(robot, scene, Q, idx, allowed)
    planned, planned_own = _clearances(robot, scene, q_ref, idx, allowed)
    touching = idx[(executed <= 0) | (own <= 0)]
    if run.diverged_at is None:
        message = (f"tracked {settings['duration_s']:.3g} s of motion and {settings['settle_s']:.3g} s of settling; "
                   f"largest joint error {joint_err.max():.3g} rad")
    else:
        message = f"the state stopped being finite at t = {run.diverged_at:.4g} s (the controller diverged)"
    return Execution(
        t=t, q=Q, qd=Qd, tau=tau, q_ref=q_ref, qd_ref=qd_ref, tip=tip, tip_ref=tip_ref,
        max_joint_error=float(joint_err.max()), max_joint_errors=joint_err.max(axis=0),
        max_tip_error=float(tip_err.max()), final_joint_error=float(joint_err[-1].max()),
        final_tip_error=float(tip_err[-1]), saturated=bool(clipped.any()),
        saturated_steps=int(clipped.any(axis=1).sum()),
        saturated_joints=tuple(name for name, c in zip(robot.joint_names, per_joint) if c),
        saturation_steps=per_joint, peak_torque=np.abs(raw).max(axis=0), effort_limit=np.array(dyn.effort_limit),
        unlimited_joints=dyn.unlimited_joints, clearance=float(executed.min()), self_clearance=float(own.min()),
        planned_clearance=float(planned.min()), planned_self_clearance=float(planned_own.min()),
        touched=bool(len(touching)), first_contact_s=float(t[touching[0]]) if len(touching) else None,
        joint_limit_excess=_excess(robot, Q), completed=run.diverged_at is None, message=message, **settings)


def simulate_plan(plan: Any, **options: Any) -> Execution:
    """``plan.simulate(...)``: :func:`simulate` on the plan's robot, trajectory and scene."""
    if getattr(plan, "robot", None) is None:
        raise InvalidInputError("the plan has no robot attached (plan.robot is None); plans made by armswarm.plan() "
                                "carry theirs")
    if getattr(plan, "trajectory", None) is None:
        raise InvalidInputError(f"the plan has no trajectory to execute (status {getattr(plan, 'status', '?')!r}: "
                                "no certified path); plan with path=True and simulate a plan that found one")
    return simulate(plan.robot, plan.trajectory, plan.scene, plan=plan,
                    allowed_contacts=getattr(plan, "allowed_contacts", ()), **options)

"""Joint-torque controllers and the rigid-body dynamics they act on (:mod:`armswarm.execution` runs them).

* :class:`Dynamics`: a robot's own Pinocchio model in its joint coordinates (``robot.nq`` values, a
  continuous joint as its angle): inverse dynamics (RNEA), forward dynamics (ABA), the mass matrix
  (CRBA), the URDF's effort limits; it refuses a robot whose links carry no inertia.
* :class:`Controller`: what a controller is, one method ``torque(...)``.
* :class:`ComputedTorque`: computed torque with PD feedback, the default controller.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from . import checks
from .errors import InvalidInputError, RobotModelError
from .robot import Robot

#: The default controller's closed-loop natural frequency (Hz) and damping ratio (1: critical).
DEFAULT_FREQUENCY_HZ = 5.0
DEFAULT_DAMPING = 1.0
# URDF parsers write +-DBL_MAX (or inf) for a joint without an effort limit.
_HUGE_EFFORT = 1e10
# A joint whose diagonal entry of the mass matrix is below this fraction of the largest carries no inertia.
_NO_INERTIA = 1e-12


def _link_of_joint(model: pin.Model, joint: int) -> str:
    """The name of the link a joint moves (its first body frame), for messages."""
    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            return frame.name
    return model.names[joint]


class Dynamics:
    """The rigid-body dynamics of ``robot.model`` (the URDF's inertias, gravity ``model.gravity``: 9.81
    m/s^2 down z by default) in the robot's joint coordinates.

    Attributes:
        robot: the robot; model: its ``pin.Model``; nq: joint coordinates (= velocities).
        effort_limit: (nq,) the URDF's effort limits (N m, or N for a prismatic joint); ``inf`` for a
            joint whose URDF gives none (no ``<limit>``, or an effort that is not a finite number > 0):
            its torque is not clipped. unlimited_joints: the names of those joints.

    Raises:
        RobotModelError: (an :class:`~armswarm.InvalidInputError`) when a joint carries no inertia at
            the reference configuration (the mass matrix is singular: links without an
            ``<inertial>``, such as the bundled ``planar5``), naming the links.
    """

    def __init__(self, robot: Robot):
        self.robot, self.model = robot, robot.model
        self.data = self.model.createData()
        self.nq = robot.nq
        self._continuous = bool(robot.model.nq != robot.model.nv)
        effort = np.array(self.model.effortLimit, dtype=float).reshape(-1)
        given = np.isfinite(effort) & (effort > 0) & (effort < _HUGE_EFFORT)
        self.effort_limit = np.where(given, effort, np.inf)
        self.effort_limit.flags.writeable = False
        self.unlimited_joints = tuple(name for name, ok in zip(robot.joint_names, given) if not ok)
        self._check_inertia(robot.clip(np.zeros(self.nq)))

    def _check_inertia(self, q: np.ndarray) -> None:
        diag = np.diag(self.mass_matrix(q))
        scale = float(np.max(np.abs(diag))) if len(diag) else 0.0
        empty = [j for j in range(self.nq) if not diag[j] > _NO_INERTIA * scale or scale == 0.0]
        if not empty:
            return
        model = self.model
        massless = [_link_of_joint(model, j) for j in range(1, model.njoints) if model.inertias[j].mass <= 0.0]
        joints = ", ".join(self.robot.joint_names[j] for j in empty)
        joints = f"joint {joints} moves" if len(empty) == 1 else f"joints {joints} move"
        links = (f"{'link' if len(massless) == 1 else 'links'} without mass (no <inertial> in the URDF): "
                 f"{', '.join(massless)}" if massless else "the masses it moves lie on its axis")
        raise RobotModelError(
            f"robot {self.robot.name!r} cannot be simulated: {joints} no inertia ({links}); "
            "give every moving link an <inertial> with its mass and inertia")

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        """Joint coordinates (nq,) -> Pinocchio's configuration ((cos, sin) for a continuous joint)."""
        return self.robot.to_pinocchio(q[None, :])[0] if self._continuous else q

    def inverse(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques that give acceleration ``qdd`` at state (``q``, ``qd``): ``M(q) qdd + h(q, qd)`` (RNEA)."""
        return np.array(pin.rnea(self.model, self.data, self.pin_q(q), qd, qdd)).reshape(self.nq)

    def forward(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations under torques ``tau`` at state (``q``, ``qd``) (ABA)."""
        return np.array(pin.aba(self.model, self.data, self.pin_q(q), qd, tau)).reshape(self.nq)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """(nq, nq) the joint-space inertia matrix ``M(q)`` (CRBA, made symmetric)."""
        M = np.array(pin.crba(self.model, self.data, self.pin_q(q))).reshape(self.nq, self.nq)
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``h(q, qd)``: Coriolis, centrifugal and gravity torques (RNEA at zero acceleration)."""
        return self.inverse(q, qd, np.zeros(self.nq))


@runtime_checkable
class Controller(Protocol):
    """A joint-torque controller: :func:`armswarm.simulate` calls ``torque`` once per control step and
    holds the result (clipped at the effort limits) until the next step."""

    def torque(self, dynamics: Dynamics, t: float, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray,
               qd_ref: np.ndarray, qdd_ref: np.ndarray) -> np.ndarray:
        """The (nq,) torques to command at time ``t`` [s] in state (``q``, ``qd``), the reference being
        (``q_ref``, ``qd_ref``, ``qdd_ref``); ``dynamics`` gives the robot's model (:class:`Dynamics`)."""
        ...


def _gain(value: Any, what: str, nq: int) -> np.ndarray:
    arr = checks.real_array(value, what, f"a finite number >= 0 or {nq} of them (one per joint)")
    if arr.ndim == 0:
        arr = np.full(nq, float(arr))
    if arr.shape != (nq,) or not np.all(arr >= 0):
        raise InvalidInputError(f"{what} must be a finite number >= 0 or {nq} of them (one per joint), "
                                f"got {checks.short_repr(value)}")
    return arr


@dataclass(frozen=True)
class ComputedTorque:
    """Computed torque with PD feedback: ``tau = M(q) (qdd_ref + kd (qd_ref - qd) + kp (q_ref - q)) + h(q, qd)``,
    evaluated as one RNEA call. With the exact model and no clipping, every joint's error follows
    ``e'' + kd e' + kp e = 0`` on its own (up to the torque's zero-order hold within a control step).

    Args:
        kp: stiffness (1/s^2), a number or one per joint; default ``(2 pi frequency_hz)^2``.
        kd: damping (1/s), a number or one per joint; default ``2 damping sqrt(kp)`` (from ``kp``, given or not).
        frequency_hz: the closed loop's natural frequency when ``kp`` is not given (default
            :data:`DEFAULT_FREQUENCY_HZ` = 5 Hz: kp = 987 /s^2).
        damping: the damping ratio when ``kd`` is not given (default 1, critical: kd = 62.8 /s).
    """

    kp: float | Sequence[float] | np.ndarray | None = None
    kd: float | Sequence[float] | np.ndarray | None = None
    frequency_hz: float = DEFAULT_FREQUENCY_HZ
    damping: float = DEFAULT_DAMPING

    def __post_init__(self) -> None:
        checks.positive(self.frequency_hz, "ComputedTorque frequency_hz", "frequency (Hz)")
        checks.non_negative(self.damping, "ComputedTorque damping", "damping ratio")
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if value is not None:
                arr = _gain(value, f"ComputedTorque {name}", int(np.size(value)))
                object.__setattr__(self, name, float(arr[0]) if np.ndim(value) == 0 else tuple(arr.tolist()))

    def gains(self, nq: int) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd), each (nq,), for a robot of ``nq`` joints (a per-joint gain of another length is refused)."""
        omega = 2 * math.pi * self.frequency_hz
        kp = _gain(omega**2 if self.kp is None else self.kp, "ComputedTorque kp", nq)
        kd = 2 * self.damping * np.sqrt(kp) if self.kd is None else _gain(self.kd, "ComputedTorque kd", nq)
        return kp, kd

    def describe(self) -> str:
        """A few words for captions and summaries."""
        kp = f"{self.frequency_hz:.3g} Hz" if self.kp is None else f"kp {np.round(self.kp, 4).tolist()}"
        kd = f"damping {self.damping:.3g}" if self.kd is None else f"kd {np.round(self.kd, 4).tolist()}"
        return f"computed torque, {kp}, {kd}"

    def check_rate(self, nq: int, dt: float, joint_names: Sequence[str]) -> None:
        """Refuse gains whose error dynamics are unstable when the torque is held for ``dt`` seconds:
        :func:`held_spectral_radius` >= 1 on some joint."""
        kp, kd = self.gains(nq)
        for j in range(nq):
            radius = held_spectral_radius(float(kp[j]), float(kd[j]), dt)
            if radius >= 1.0:
                raise InvalidInputError(
                    f"ComputedTorque gains kp={kp[j]:.4g}, kd={kd[j]:.4g} on joint {joint_names[j]!r} are unstable at "
                    f"rate_hz={1 / dt:.4g} (the held-torque error map grows by {radius:.3g} a step); raise rate_hz "
                    "or lower the gains")

    def torque(self, dynamics: Dynamics, t: float, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray,
               qd_ref: np.ndarray, qdd_ref: np.ndarray) -> np.ndarray:
        """See the class; ``t`` is not used."""
        kp, kd = self._bound(dynamics.nq)
        return dynamics.inverse(q, qd, qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q))

    def _bound(self, nq: int) -> tuple[np.ndarray, np.ndarray]:
        cached = self.__dict__.get("_gains")
        if cached is None or len(cached[0]) != nq:
            cached = self.gains(nq)
            object.__setattr__(self, "_gains", cached)
        return cached


def held_spectral_radius(kp: float, kd: float, dt: float) -> float:
    """Spectral radius of one step of the error dynamics ``e'' = -kp e - kd e'`` with the right-hand side
    held over ``dt`` (a zero-order hold, integrated exactly): below 1, the error decays from step to step."""
    A = np.array([[1 - kp * dt**2 / 2, dt - kd * dt**2 / 2], [-kp * dt, 1 - kd * dt]])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def as_controller(value: Any) -> Controller:
    """``value`` as a controller: None -> ``ComputedTorque()``; an object with a ``torque`` method as it is."""
    if value is None:
        return ComputedTorque()
    if not callable(getattr(value, "torque", None)):
        raise InvalidInputError(
            "controller must be None (computed torque at the default gains), aw.ComputedTorque(kp=..., kd=...) "
            "or an object with a method torque(dynamics, t, q, qd, q_ref, qd_ref, qdd_ref) -> (nq,) torques; "
            f"got {checks.short_repr(value)}")
    return value

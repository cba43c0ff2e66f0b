"""Timing a geometric path: trapezoidal velocity profiles along its straight segments, at rest at each
waypoint, within per-joint velocity and acceleration limits, so the timed motion follows exactly the
certified geometric path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInputError

# Defaults when the URDF gives no velocity limit (rad/s, or length unit/s for prismatic joints);
# accelerations are never in a URDF: ACCEL_PER_VELOCITY x the velocity limit, per second.
DEFAULT_VELOCITY = 1.0
ACCEL_PER_VELOCITY = 2.0


def joint_limits_for_timing(robot: Any, velocity: np.ndarray | float | None = None,
                            acceleration: np.ndarray | float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(velocity, acceleration) limits per joint: URDF velocities where given, else the documented defaults."""
    if velocity is None:
        v = np.where(np.isfinite(robot.velocity_limits), robot.velocity_limits, DEFAULT_VELOCITY)
    else:
        v = np.broadcast_to(np.asarray(velocity, dtype=float), (robot.nq,)).copy()
    a = ACCEL_PER_VELOCITY * v if acceleration is None else np.broadcast_to(
        np.asarray(acceleration, dtype=float), (robot.nq,)).copy()
    if np.any(~np.isfinite(v) | (v <= 0)) or np.any(~np.isfinite(a) | (a <= 0)):
        raise InvalidInputError(f"velocity and acceleration limits must be finite and > 0, got {v} and {a}")
    return v, a


@dataclass
class _Segment:
    t0: float
    a: np.ndarray
    delta: np.ndarray
    t_acc: float
    t_flat: float
    s_acc: float  # acceleration of the path parameter s in [0, 1]

    @property
    def duration(self) -> float:
        return 2 * self.t_acc + self.t_flat

    def s_and_ds(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Path parameter s(tau) and ds/dtau for local times tau in [0, duration]."""
        a, ta, tf = self.s_acc, self.t_acc, self.t_flat
        peak = a * ta
        s = np.where(tau < ta, 0.5 * a * tau**2,
                     np.where(tau < ta + tf, 0.5 * a * ta**2 + peak * (tau - ta),
                              1.0 - 0.5 * a * np.maximum(self.duration - tau, 0.0) ** 2))
        ds = np.where(tau < ta, a * tau, np.where(tau < ta + tf, peak, a * np.maximum(self.duration - tau, 0.0)))
        return np.clip(s, 0.0, 1.0), ds


class Trajectory:
    """A timed motion along a polyline of waypoints: trapezoidal velocity, at rest at every waypoint.

    Attributes:
        t: (T,) sample times [s], strictly increasing from 0.
        q: (T, nq) configurations; ``qd``: (T, nq) joint velocities [rad/s].
        waypoints: (K, nq) the geometric path it follows; ``duration`` [s].
        velocity_limit, acceleration_limit: (nq,) the limits it respects.
    """

    def __init__(self, waypoints: np.ndarray, velocity_limit: np.ndarray, acceleration_limit: np.ndarray,
                 dt: float = 0.01):
        self.waypoints = np.asarray(waypoints, dtype=float)
        self.velocity_limit, self.acceleration_limit = velocity_limit, acceleration_limit
        self._segments: list[_Segment] = []
        t = 0.0
        for a, b in zip(self.waypoints[:-1], self.waypoints[1:]):
            delta = b - a
            moving = np.abs(delta) > 0
            if not moving.any():
                continue
            s_vel = float(np.min(velocity_limit[moving] / np.abs(delta[moving])))  # max ds/dt
            s_acc = float(np.min(acceleration_limit[moving] / np.abs(delta[moving])))  # max d2s/dt2
            if s_vel**2 / s_acc >= 1.0:  # triangular: never reaches cruise speed
                t_acc, t_flat = math.sqrt(1.0 / s_acc), 0.0
            else:
                t_acc, t_flat = s_vel / s_acc, 1.0 / s_vel - s_vel / s_acc
            seg = _Segment(t, a, delta, t_acc, t_flat, s_acc)
            self._segments.append(seg)
            t += seg.duration
        self.duration = t
        self._sample(dt)

    def _sample(self, dt: float) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidInputError(f"dt must be a finite number > 0 (seconds), got {dt!r}")
        n = max(2, math.ceil(self.duration / dt) + 1)
        times = np.linspace(0.0, self.duration, n) if self.duration > 0 else np.array([0.0, dt])
        self.t = times
        self.q, self.qd = self.evaluate(times)
        self.dt = dt

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Configurations and velocities at ``times`` [s] (clamped to [0, duration])."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        nq = self.waypoints.shape[1]
        q = np.tile(self.waypoints[-1], (len(times), 1))
        qd = np.zeros((len(times), nq))
        for seg in self._segments:
            inside = (times >= seg.t0) & (times < seg.t0 + seg.duration)
            if inside.any():
                s, ds = seg.s_and_ds(times[inside] - seg.t0)
                q[inside] = seg.a + s[:, None] * seg.delta
                qd[inside] = ds[:, None] * seg.delta
        return q, qd

    def sample(self, dt: float) -> Trajectory:
        """The same motion sampled every ``dt`` seconds (the last sample at ``duration``)."""
        out = Trajectory.__new__(Trajectory)
        out.__dict__.update({k: v for k, v in self.__dict__.items() if k not in ("t", "q", "qd", "dt")})
        out._sample(dt)
        return out

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return f"Trajectory({len(self.waypoints)} waypoints, {self.duration:.3f} s, {len(self.t)} samples)"

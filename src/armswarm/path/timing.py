"""Timing a geometric path within per-joint velocity and acceleration limits.

Two time parameterisations, both exact at any time ``t`` (:meth:`Trajectory.evaluate`, samples at
exactly ``t = k * dt``):

* ``"toppra"`` (needs the ``toppra`` package, the ``path`` extra): a cubic spline through the
  waypoints (a chord-length parameter, densified so that it stays close to the straight segments),
  then time-optimal path parameterisation (Pham & Pham, "A new approach to time-optimal path
  parameterization based on reachability analysis", T-RO 2018) under the joint velocity and
  acceleration limits (planned within :data:`TOPPRA_HEADROOM` of them). The arm moves through the
  waypoints without stopping. The spline leaves
  the certified straight segments slightly, so the timed curve is proven collision-free again as
  executed (:func:`prove_timed`); the limits are checked on a dense sampling and, where toppra's
  discretisation overshoots them, the whole motion is slowed by the smallest factor that restores
  them;
* ``"stop"``: trapezoidal velocity along each straight segment, at rest at every waypoint, so the
  motion follows exactly the certified polyline (the fallback when toppra is missing or its curve
  fails the proof). For a single segment it is time-optimal, and around sharp corners a spline
  must slow down about as much: ``"auto"`` takes the quicker of the two.

Limits come from the URDF (velocity) or the documented defaults, times ``velocity_scale`` and
``acceleration_scale`` in (0, 1] (MoveIt's scaling factors).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from ..choices import TIMINGS
from ..errors import InvalidInputError

# Defaults when the URDF gives no velocity limit (rad/s, or length unit/s for prismatic joints);
# accelerations are never in a URDF: ACCEL_PER_VELOCITY x the velocity limit, per second.
DEFAULT_VELOCITY = 1.0
ACCEL_PER_VELOCITY = 2.0
# The spline's waypoints: each straight segment cut into pieces of at most this joint length (rad).
SPLINE_KNOT_SPACING_RAD = 0.3
# toppra's grid: at least this many points, and at most this joint length (rad) between them.
TOPPRA_MIN_GRID = 100
TOPPRA_GRID_SPACING_RAD = 0.02
# Consecutive waypoints this close on every joint (rad, or length unit) count as one before timing.
REPEAT_TOL = 1e-9
# Limits are checked (and restored by slowing down) on samples this far apart in time (s).
LIMIT_CHECK_DT = 1e-4
# toppra plans within this fraction of the limits: its piecewise-constant acceleration between grid
# points overshoots by about half a percent (measured), which the headroom absorbs.
TOPPRA_HEADROOM = 0.98
# The positions, velocities and accelerations (T, nq) of a timing at times (T,).
Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def toppra_available() -> bool:
    try:
        import toppra  # noqa: F401
    except ImportError:
        return False
    return True


def joint_limits_for_timing(robot: Any, velocity: np.ndarray | float | None = None,
                            acceleration: np.ndarray | float | None = None, *, velocity_scale: float = 1.0,
                            acceleration_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(velocity, acceleration) limits per joint: URDF velocities where given, else the documented
    defaults, times the scales (each in (0, 1])."""
    for name, value in (("velocity_scale", velocity_scale), ("acceleration_scale", acceleration_scale)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                or not (0 < float(value) <= 1):
            raise InvalidInputError(f"{name} must be a number in (0, 1], got {value!r}")
    if velocity is None:
        v = np.where(np.isfinite(robot.velocity_limits), robot.velocity_limits, DEFAULT_VELOCITY)
    else:
        v = np.broadcast_to(np.asarray(velocity, dtype=float), (robot.nq,)).copy()
    a = ACCEL_PER_VELOCITY * v if acceleration is None else np.broadcast_to(
        np.asarray(acceleration, dtype=float), (robot.nq,)).copy()
    if np.any(~np.isfinite(v) | (v <= 0)) or np.any(~np.isfinite(a) | (a <= 0)):
        raise InvalidInputError(f"velocity and acceleration limits must be finite and > 0, got {v} and {a}")
    return v * float(velocity_scale), a * float(acceleration_scale)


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

    def s_derivatives(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path parameter s(tau), ds/dtau and d2s/dtau2 for local times tau in [0, duration]."""
        a, ta, tf, T = self.s_acc, self.t_acc, self.t_flat, self.duration
        peak = a * ta
        left = np.maximum(T - tau, 0.0)
        s = np.where(tau < ta, 0.5 * a * tau**2,
                     np.where(tau < ta + tf, 0.5 * a * ta**2 + peak * (tau - ta), 1.0 - 0.5 * a * left**2))
        ds = np.where(tau < ta, a * tau, np.where(tau < ta + tf, peak, a * left))
        dds = np.where(tau < ta, a, np.where(tau < ta + tf, 0.0, -a))
        return np.clip(s, 0.0, 1.0), ds, dds


def cleaned(waypoints: np.ndarray, tol: float = REPEAT_TOL) -> np.ndarray:
    """The waypoints (K, nq) without those that repeat the previous one within ``tol`` on every joint
    (a zero-length segment has no direction to time along; toppra's spline needs a strictly increasing
    parameter). The first and last waypoints stay, exactly as given."""
    if len(waypoints) < 2:
        return waypoints
    keep = np.ones(len(waypoints), dtype=bool)
    last = waypoints[0]
    for i in range(1, len(waypoints)):
        if np.max(np.abs(waypoints[i] - last)) <= tol:
            keep[i] = False
        else:
            last = waypoints[i]
    if not keep[-1]:  # the end repeats the last kept point: end exactly on the given end
        kept = np.flatnonzero(keep)
        keep[kept[-1]] = len(kept) == 1
        keep[-1] = True
    return waypoints[keep]


def _stop_at_waypoints(waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
                       ) -> tuple[float, Evaluate]:
    """(duration, evaluate) of the trapezoidal profile per segment, at rest at every waypoint."""
    segments: list[_Segment] = []
    t = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        delta = b - a
        moving = np.abs(delta) > 0
        if not moving.any():
            continue
        s_vel = float(np.min(velocity[moving] / np.abs(delta[moving])))  # max ds/dt
        s_acc = float(np.min(acceleration[moving] / np.abs(delta[moving])))  # max d2s/dt2
        if s_vel**2 / s_acc >= 1.0:  # triangular: never reaches cruise speed
            t_acc, t_flat = math.sqrt(1.0 / s_acc), 0.0
        else:
            t_acc, t_flat = s_vel / s_acc, 1.0 / s_vel - s_vel / s_acc
        segment = _Segment(t, a, delta, t_acc, t_flat, s_acc)
        segments.append(segment)
        t += segment.duration

    def evaluate(times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = np.tile(waypoints[-1], (len(times), 1))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        for seg in segments:
            inside = (times >= seg.t0) & (times < seg.t0 + seg.duration)
            if inside.any():
                s, ds, dds = seg.s_derivatives(times[inside] - seg.t0)
                q[inside] = seg.a + s[:, None] * seg.delta
                qd[inside] = ds[:, None] * seg.delta
                qdd[inside] = dds[:, None] * seg.delta
        return q, qd, qdd

    return t, evaluate


@njit(cache=True)
def _segment_times(deltas: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> tuple:
    """(T (K,), tau (K + 1,)): each segment's cruise time and each waypoint's blend time (:func:`_blended`).
    T starts at the fastest the velocity limits allow and is stretched where the blends at its two ends
    would overlap; a segment of length 0 (a stop) lasts exactly its two blends."""
    K, n = deltas.shape
    T = np.zeros(K)
    for i in range(K):
        for j in range(n):
            T[i] = max(T[i], abs(deltas[i, j]) / velocity[j])
    tau = np.zeros(K + 1)
    for _ in range(1000):
        for i in range(K + 1):  # the velocity change at waypoint i, u_(i-1) -> u_i
            tau[i] = 0.0
            for j in range(n):
                u_in = deltas[i - 1, j] / T[i - 1] if i > 0 and T[i - 1] > 0 else 0.0
                u_out = deltas[i, j] / T[i] if i < K and T[i] > 0 else 0.0
                tau[i] = max(tau[i], abs(u_out - u_in) / acceleration[j])
        changed = False
        for i in range(K):
            need = 0.5 * (tau[i] + tau[i + 1])
            moving = False
            for j in range(n):
                moving = moving or deltas[i, j] != 0.0
            if not moving:
                T[i] = need
            elif need > T[i] * (1 + 1e-12):
                # slower cruise shortens the blends (velocity changes scale with 1 / T)
                T[i] *= min(math.sqrt(need / T[i]), 1.5) * (1 + 1e-9)
                changed = True
        if not changed:
            return T, tau
    raise RuntimeError("blend timing did not converge")


def _blended(waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, stops: tuple[int, ...] = ()
             ) -> tuple[float, Evaluate, np.ndarray, np.ndarray]:
    """(duration, evaluate, corner arcs, their waypoints) of linear segments with parabolic blends.

    Segment i is crossed at the constant velocity u_i = (w_{i+1} - w_i) / T_i; at waypoint i a blend of
    constant acceleration turns u_{i-1} into u_i (u_{-1} = u_K = 0: from and to rest), centred on the
    time t_i at which the segments' lines pass w_i, lasting tau_i = max_j |u_ij - u_(i-1)j| / a_j
    (:func:`_segment_times`). Velocities stay between segment velocities (within the limits),
    accelerations within theirs. The arm comes to rest at the waypoints in ``stops`` (a zero-length
    segment there). A blend between two moving segments leaves the polyline for the corner triangle
    (w_i - u_(i-1) tau_i / 2, w_i, w_i + u_i tau_i / 2): the corner arcs (C, 3, nq) are (start point,
    velocity x tau, acceleration x tau^2) of those blends, in a parameter t in [0, 1], for the
    collision proof, with the index of each one's waypoint (C,).
    """
    index = np.arange(len(waypoints))
    if stops:  # a stop: the waypoint twice
        index = np.sort(np.concatenate([index, np.asarray(stops, dtype=int)]))
        waypoints = waypoints[index]
    deltas = np.diff(waypoints, axis=0)
    T, tau = _segment_times(np.ascontiguousarray(deltas), np.asarray(velocity, dtype=float),
                            np.asarray(acceleration, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = np.where(T[:, None] > 0, deltas / T[:, None], 0.0)
    u = np.concatenate([np.zeros((1, len(velocity))), cruise, np.zeros((1, len(velocity)))])
    times = tau[0] / 2 + np.concatenate([[0.0], np.cumsum(T)])  # t_i: the lines pass w_i
    duration = float(times[-1] + tau[-1] / 2)
    starts = times - tau / 2

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        # the blend each time falls in, if any; else the segment (cruise) it lies on
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)  # last waypoint time <= t
        nearer_next = (i + 1 < len(times)) & (t >= starts[np.minimum(i + 1, len(times) - 1)])
        b = np.where(nearer_next, i + 1, i)  # the blend whose window may hold t
        inside = np.abs(t - times[b]) <= tau[b] / 2
        q = np.empty((len(t), waypoints.shape[1]))
        qd, qdd = np.empty_like(q), np.zeros_like(q)
        # cruise: on the line of segment i through w_i at t_i
        seg = np.clip(np.where(t < times[i], i - 1, i), 0, len(deltas) - 1)
        q[:] = waypoints[seg] + u[seg + 1] * (t - times[seg])[:, None]
        qd[:] = u[seg + 1]
        if inside.any():
            bb, tt = b[inside], t[inside]
            u_in, u_out, w = u[bb], u[bb + 1], waypoints[bb]
            s = (tt - starts[bb])[:, None]
            acc = (u_out - u_in) / np.where(tau[bb] > 0, tau[bb], 1.0)[:, None]
            q[inside] = w + u_in * (tt - times[bb])[:, None] + 0.5 * acc * s**2
            qd[inside] = u_in + acc * s
            qdd[inside] = acc
        at_end = t >= duration
        q[at_end], qd[at_end], qdd[at_end] = waypoints[-1], 0.0, 0.0
        return q, qd, qdd

    # corners between two moving segments (a blend from or to rest stays on its segment)
    inner = np.arange(1, len(waypoints) - 1)
    inner = inner[np.any(u[inner] != 0, axis=1) & np.any(u[inner + 1] != 0, axis=1)]
    arcs = np.stack([waypoints[inner] - u[inner] * (tau[inner] / 2)[:, None], u[inner] * tau[inner][:, None],
                     (u[inner + 1] - u[inner]) * tau[inner][:, None]], axis=1) if len(inner) else \
        np.zeros((0, 3, waypoints.shape[1]))
    return duration, evaluate, arcs, index[inner]


def _densified(waypoints: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline with each segment cut into equal pieces of at most ``spacing`` joint length."""
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing))
        out.extend(a + (k / n) * (b - a) for k in range(1, n + 1))
    return np.array(out)


def _toppra(waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
            ) -> tuple[float, Evaluate] | None:
    """(duration, evaluate) of toppra's time-optimal motion along a spline through the waypoints, within
    the limits on a dense check (slowed down uniformly where its grid overshoots); None if toppra fails."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    knots = _densified(waypoints, SPLINE_KNOT_SPACING_RAD)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    spline = toppra.SplineInterpolator(s / s[-1], knots, bc_type="clamped")
    grid = np.linspace(0.0, 1.0, max(TOPPRA_MIN_GRID, math.ceil(s[-1] / TOPPRA_GRID_SPACING_RAD) + 1))
    v, a = TOPPRA_HEADROOM * velocity, TOPPRA_HEADROOM * acceleration
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))]
    instance = toppra.algorithm.TOPPRA(constraints, spline, gridpoints=grid, parametrizer="ParametrizeSpline")
    try:
        timed = instance.compute_trajectory(0.0, 0.0)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):  # a badly conditioned path: no smooth timing
        return None
    if timed is None or not math.isfinite(timed.duration) or timed.duration <= 0:
        return None
    raw_duration = float(timed.duration)
    check = np.linspace(0.0, raw_duration, max(2, math.ceil(raw_duration / LIMIT_CHECK_DT) + 1))
    over_v = float(np.max(np.abs(timed(check, 1)) / velocity))
    over_a = float(np.max(np.abs(timed(check, 2)) / acceleration))
    # q(t / k): velocities / k, accelerations / k^2; 0.1% more for what happens between the checks
    slow = max(1.0, 1.001 * over_v, 1.001 * math.sqrt(over_a))
    last = waypoints[-1]

    def evaluate(times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.clip(times / slow, 0.0, raw_duration)
        q, qd, qdd = timed(tau), timed(tau, 1) / slow, timed(tau, 2) / slow**2
        end = times >= raw_duration * slow  # exactly at rest on the goal configuration
        q[end], qd[end], qdd[end] = last, 0.0, 0.0
        q[times <= 0] = waypoints[0]
        return q, qd, qdd

    return raw_duration * slow, evaluate


class Trajectory:
    """A timed motion through a polyline of waypoints, within per-joint velocity and acceleration limits.

    Args:
        waypoints: (K, nq) the geometric path, K >= 1.
        velocity_limit, acceleration_limit: (nq,) limits (rad/s, rad/s^2; length unit for prismatic joints).
        dt: sample spacing of ``t``/``q``/``qd``/``qdd`` (s): samples at exactly ``k * dt``, and the
            last at ``duration`` (computed on first use).
        timing: ``"blend"``, ``"toppra"``, ``"stop"`` or ``"auto"`` (module docstring): ``"auto"`` is
            the quicker of ``"blend"`` and ``"stop"``, and ``"stop"`` for a single straight segment
            (its trapezoid is time-optimal already).
        stops: waypoint indices where a ``"blend"`` motion comes to rest (corners it may not cut).

    Attributes:
        t: (T,) sample times [s]; q, qd, qdd: (T, nq) positions, velocities, accelerations.
        duration [s]; timing: the parameterisation used; waypoints; velocity_limit, acceleration_limit;
        corner_arcs, corner_waypoints: the blend's corner cuts ((C, 3, nq) arcs and their waypoint
        indices, :func:`prove_timed`); stops.
    """

    def __init__(self, waypoints: np.ndarray, velocity_limit: np.ndarray, acceleration_limit: np.ndarray,
                 dt: float = 0.01, *, timing: str = "auto", stops: tuple[int, ...] = ()):
        if timing not in TIMINGS:
            raise InvalidInputError(f"timing must be one of {', '.join(TIMINGS)}; got {timing!r}")
        self.waypoints = cleaned(np.atleast_2d(np.asarray(waypoints, dtype=float)))
        self.velocity_limit = np.asarray(velocity_limit, dtype=float)
        self.acceleration_limit = np.asarray(acceleration_limit, dtype=float)
        self.stops = tuple(sorted(int(i) for i in stops))
        moving = len(self.waypoints) > 1 and bool(np.max(np.abs(np.diff(self.waypoints, axis=0))) > REPEAT_TOL)
        if timing == "toppra" and not toppra_available():
            raise InvalidInputError("timing='toppra' needs the toppra package: pip install 'armswarm[path]'")
        stop = _stop_at_waypoints(self.waypoints, self.velocity_limit, self.acceleration_limit)
        self.corner_arcs = np.zeros((0, 3, self.waypoints.shape[1]))
        self.corner_waypoints = np.zeros(0, dtype=int)
        # "auto" blends the corners (a single straight segment keeps its trapezoid: already time-optimal)
        smooth = None
        if moving and (timing in ("blend", "toppra") or (timing == "auto" and len(self.waypoints) > 2)):
            if timing == "toppra":
                smooth = _toppra(self.waypoints, self.velocity_limit, self.acceleration_limit)
            else:
                duration, evaluate, arcs, corners = _blended(self.waypoints, self.velocity_limit,
                                                             self.acceleration_limit, self.stops)
                smooth = duration, evaluate
        if smooth is not None and (timing in ("blend", "toppra") or smooth[0] < stop[0]):
            self.timing = "toppra" if timing == "toppra" else "blend"
            self.duration, self._evaluate = smooth
            if self.timing == "blend":
                self.corner_arcs, self.corner_waypoints = arcs, corners
        else:  # "auto" keeps the quicker of the two: around sharp corners stopping is as quick
            self.timing = "stop"
            self.duration, self._evaluate = stop
        self._sample(dt)

    @classmethod
    def stopping_at_waypoints(cls, waypoints: np.ndarray, velocity_limit: np.ndarray,
                              acceleration_limit: np.ndarray, dt: float = 0.01) -> Trajectory:
        """The ``"stop"`` timing: exactly the straight segments, at rest at every waypoint."""
        return cls(waypoints, velocity_limit, acceleration_limit, dt, timing="stop")

    def _sample(self, dt: float) -> None:
        """Set the sample spacing (checked now; the samples are computed when first read)."""
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating, np.integer)) \
                or not (math.isfinite(dt) and dt > 0):
            raise InvalidInputError(f"dt must be a finite number > 0 (seconds), got {dt!r}")
        self.dt = float(dt)
        self.__dict__.pop("_samples", None)

    @property
    def _sampled(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        samples = self.__dict__.get("_samples")
        if samples is None:
            n = math.floor(self.duration / self.dt + 1e-9)
            times = np.arange(n + 1) * self.dt
            if self.duration - times[-1] > 1e-9 * max(1.0, self.duration):
                times = np.append(times, self.duration)
            samples = (times, *self.evaluate_all(times))
            self.__dict__["_samples"] = samples
        return samples

    @property
    def t(self) -> np.ndarray:
        """(T,) sample times [s]: exactly ``k * dt``, and the last at ``duration``."""
        return self._sampled[0]

    @property
    def q(self) -> np.ndarray:
        """(T, nq) positions at the sample times."""
        return self._sampled[1]

    @property
    def qd(self) -> np.ndarray:
        """(T, nq) velocities at the sample times."""
        return self._sampled[2]

    @property
    def qdd(self) -> np.ndarray:
        """(T, nq) accelerations at the sample times."""
        return self._sampled[3]

    def evaluate_all(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations at ``times`` [s] (clamped to [0, duration])."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        return self._evaluate(times)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at ``times`` [s] (clamped to [0, duration])."""
        q, qd, _ = self.evaluate_all(times)
        return q, qd

    def sample(self, dt: float) -> Trajectory:
        """The same motion sampled at exactly ``t = k * dt`` (and the last sample at ``duration``)."""
        out = Trajectory.__new__(Trajectory)
        out.__dict__.update({k: v for k, v in self.__dict__.items() if k not in ("_samples", "dt")})
        out._sample(dt)
        return out

    def to_dict(self, joint_names: list[str] | None = None) -> dict[str, Any]:
        """A ``trajectory_msgs/JointTrajectory``-shaped dict: joint_names and points (positions,
        velocities, accelerations, time_from_start in seconds)."""
        names = list(joint_names) if joint_names is not None else [f"q{j}" for j in range(self.q.shape[1])]
        return {"joint_names": names, "timing": self.timing, "duration_s": float(self.duration),
                "points": [{"positions": q.tolist(), "velocities": qd.tolist(), "accelerations": qdd.tolist(),
                            "time_from_start": float(t)} for t, q, qd, qdd in zip(self.t, self.q, self.qd, self.qdd)]}

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return (f"Trajectory({len(self.waypoints)} waypoints, {self.timing}, {self.duration:.3f} s, "
                f"{len(self.t)} samples)")


def write_trajectory_csv(trajectory: Trajectory, joint_names: list[str], path: str | Path) -> Path:
    """The samples as CSV: ``t`` (s), then ``<joint>`` positions, ``<joint>_vel``, ``<joint>_acc`` per joint."""
    out = Path(path)
    header = ["t", *joint_names, *(f"{n}_vel" for n in joint_names), *(f"{n}_acc" for n in joint_names)]
    with out.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for t, q, qd, qdd in zip(trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd):
            writer.writerow([repr(float(t)), *map(repr, q.tolist()), *map(repr, qd.tolist()), *map(repr, qdd.tolist())])
    return out


def timed_and_proven(motion: Any, path: np.ndarray, velocity_limit: np.ndarray, acceleration_limit: np.ndarray,
                     timing: str = "auto", *, fast_only: bool = False) -> Trajectory:
    """The path timed as asked and proven as executed (:func:`prove_timed`): a ``"blend"`` motion whose
    corner arcs the fast model cannot prove comes to rest at those corners instead (at most three
    rounds); what still fails the proof, or a smooth motion slower than stopping, stops at every waypoint
    (the proven polyline exactly)."""
    trajectory = Trajectory(path, velocity_limit, acceleration_limit, timing=timing)
    stop = None
    for _ in range(3):
        if trajectory.timing != "blend" or motion.world.fast is None or not len(trajectory.corner_arcs):
            break
        proven, _ = motion.world.fast.prove_arcs(trajectory.corner_arcs)
        if proven.all():
            return trajectory
        stops = (*trajectory.stops, *trajectory.corner_waypoints[~proven])
        trajectory = Trajectory(path, velocity_limit, acceleration_limit, timing="blend", stops=stops)
        stop = stop or Trajectory.stopping_at_waypoints(path, velocity_limit, acceleration_limit)
        if timing == "auto" and trajectory.duration >= stop.duration:
            return stop
    if prove_timed(motion, trajectory, fast_only=fast_only):
        return trajectory
    return stop or Trajectory.stopping_at_waypoints(path, velocity_limit, acceleration_limit)


def prove_timed(motion: Any, trajectory: Trajectory, *, max_points: int = 200_000, fast_only: bool = False) -> bool:
    """Prove the timed motion collision-free as executed (the curve, not only its waypoints).

    ``"stop"`` follows the proven straight segments exactly. ``"blend"`` leaves them only in its corner
    blends: those arcs are proven on the fast model (:meth:`FastWorld.prove_arcs
    <armswarm.fast.world.FastWorld.prove_arcs>`) when the robot has one. Otherwise (and for toppra's
    spline), between two times ``t0 < t1`` every joint moves at most ``v_j * (t1 - t0)`` (its velocity
    limit), so every arm point at most ``(t1 - t0) * (v @ radii)``: the interval is proven when the two
    ends' rungs (:meth:`MotionChecker.rung_of`) add up to more than that; otherwise its middle time is
    evaluated and the halves are judged the same way. ``fast_only``: give up where the fast model
    cannot prove (rather than run the slower proof on coal).
    """
    if trajectory.timing == "stop":  # exactly the proven straight segments
        return True
    fast = motion.world.fast
    if trajectory.timing == "blend" and fast is not None:
        if not len(trajectory.corner_arcs):
            return True
        proven, _ = fast.prove_arcs(trajectory.corner_arcs)
        if proven.all():
            return True
    if fast_only:
        return False
    speed = float(trajectory.velocity_limit @ motion.radii)
    t = trajectory.t
    rungs = motion.rung_of(trajectory.q)
    if np.any(rungs < 0):
        return False
    lo, hi, r_lo, r_hi = t[:-1], t[1:], rungs[:-1], rungs[1:]
    used = len(t)
    while len(lo):
        open_ = r_lo + r_hi <= (hi - lo) * speed
        lo, hi, r_lo, r_hi = lo[open_], hi[open_], r_lo[open_], r_hi[open_]
        if not len(lo):
            return True
        if used + len(lo) > max_points or np.any(hi - lo < 1e-9):
            return False
        mid = 0.5 * (lo + hi)
        r_mid = motion.rung_of(trajectory.evaluate_all(mid)[0])
        used += len(mid)
        if np.any(r_mid < 0):
            return False
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        r_lo, r_hi = np.concatenate([r_lo, r_mid]), np.concatenate([r_mid, r_hi])
    return True

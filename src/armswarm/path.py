"""From start to goal: collision-free joint-space paths and their time parameterisation.

Motion validity. A joint step ``dq`` moves any point of the arm by at most
``sum_j |dq_j| * r_j`` (:func:`sweep_radii`: ``r_j`` bounds the distance from joint ``j`` to any
geometry beyond it; 1 for a prismatic joint), whatever the configuration. Two checks use this bound:

* :func:`segment_free` (the planner's fast check) samples a straight segment so that consecutive
  samples are at most ``resolution`` apart in the workspace and tests them with one batched
  ``any_in_collision`` call with a security margin of ``resolution / 2`` (a point that enters an
  obstacle between two samples was within half a step of it at one of them, so nothing slips
  through; near-contacts closer than the margin count as collisions). The samples go in
  bisection order and the batch stops at the first collision, so a blocked segment costs a few
  samples, not all of them;
* :func:`certify_path` (the final check, before ``success``) is exact up to the geometry models: a
  segment from ``a`` to ``b`` is free when ``clearance(a) + clearance(b) > 2 * bound(a, b)``
  (every point moves at most ``bound``, and two links at most ``2 * bound`` relative to each other);
  otherwise it is split in two until that holds, a sample collides, or it gets finer than ``1e-9``
  of the reach (then it is reported as not free).

Strategy (:func:`plan_path`): the straight joint-space segment first; when it collides, RRT-Connect
(bidirectional, goal-biased) over the batched collision check, then random shortcutting. The
result is a :class:`Trajectory` of trapezoidal velocity profiles along the straight segments,
stopping at each waypoint, so the timed motion follows exactly the certified geometric path.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError
from .robot import Robot
from .scene import Scene

# Workspace distance between samples of the fast segment check, as a fraction of the reach.
RESOLUTION_PER_REACH = 0.005
# Defaults when the URDF gives no velocity limit (rad/s, or length unit/s for prismatic joints);
# accelerations are never in a URDF: ACCEL_PER_VELOCITY x the velocity limit, per second.
DEFAULT_VELOCITY = 1.0
ACCEL_PER_VELOCITY = 2.0


def sweep_radii(robot: Robot) -> np.ndarray:
    """(nq,) per joint, how far a unit joint motion can move any point of the arm (length unit / rad).

    For a revolute joint: an upper bound on the distance from the joint's origin to any collision
    geometry (bounding sphere) or the tip beyond it, from the kinematic chain's link lengths; for a
    prismatic joint: 1.
    """
    model = robot.model
    geometry = robot.collision_model
    # Points to cover: each geometry's bounding sphere and the tip, each attached to a joint.
    items: list[tuple[int, float]] = []  # (parent joint, distance bound from that joint's origin)
    for obj in geometry.geometryObjects:
        obj.geometry.computeLocalAABB()
        radius = float(obj.geometry.aabb_radius) + float(np.linalg.norm(obj.geometry.aabb_center))
        items.append((obj.parentJoint, float(np.linalg.norm(obj.placement.translation)) + radius))
    tip = model.frames[robot.tip_frame_id]
    items.append((tip.parentJoint, float(np.linalg.norm(tip.placement.translation))))
    radii = np.zeros(robot.nq)
    for jid in range(1, model.njoints):
        iv = model.joints[jid].idx_v
        if model.joints[jid].shortname().startswith("JointModelP"):
            radii[iv] = 1.0
            continue
        best = 0.0
        for joint, dist in items:
            # walk up from the item's joint to jid, adding link lengths (and prismatic travel)
            total, k = dist, joint
            while k and k != jid:
                total += float(np.linalg.norm(model.jointPlacements[k].translation))
                if model.joints[k].shortname().startswith("JointModelP"):
                    v = model.joints[k].idx_v
                    total += max(abs(robot.lower[v]), abs(robot.upper[v]))
                k = model.parents[k]
            if k == jid:
                best = max(best, total)
        radii[iv] = best
    return radii


def motion_bound(radii: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest workspace displacement of any arm point between configurations ``a`` and ``b`` (rows)."""
    return np.abs(np.asarray(b) - np.asarray(a)) @ radii


def segment_free(robot: Robot, scene: Scene, a: np.ndarray, b: np.ndarray, *, radii: np.ndarray,
                 resolution: float, self_collision: bool = True) -> bool:
    """Fast check of the straight segment a -> b: samples at most ``resolution`` apart, one batched call
    that stops at the first collision; the far end and the coarse samples come first (bisection
    order), so a blocked segment is usually refused after a few samples."""
    n = max(1, math.ceil(float(motion_bound(radii, a, b)) / resolution))
    s = _bisection_order(n)[:, None] / n
    samples = a + s * (b - a)
    return not robot.any_in_collision(samples, scene, self_collision=self_collision, margin=0.5 * resolution)


@functools.lru_cache(maxsize=256)
def _bisection_order(n: int) -> np.ndarray:
    """0..n as floats, the end points first, then the midpoints of ever finer halvings: inner
    indices sorted by their lowest set bit, largest first (each index once; read-only, cached)."""
    inner = np.arange(1, n, dtype=np.int64)
    order = np.concatenate([[n, 0], inner[np.lexsort((inner, -(inner & -inner)))]]).astype(float)
    order.setflags(write=False)
    return order


def certify_path(robot: Robot, scene: Scene, path: np.ndarray, *, radii: np.ndarray | None = None,
                 self_collision: bool = True, max_samples: int = 200_000) -> tuple[bool, int]:
    """Certify every straight segment of ``path`` collision-free by clearance (module docstring).

    Returns (free, number of clearance samples used). ``free`` is False when a sample collides,
    when a gap cannot be closed above ``1e-9 * reach``, or when ``max_samples`` is exceeded.
    """
    radii = sweep_radii(robot) if radii is None else radii
    tiny = 1e-9 * robot.reach
    points = np.asarray(path, dtype=float)
    clear = robot.clearance(points, scene, self_collision=self_collision)
    used = len(points)
    if np.any(clear <= 0):
        return False, used
    # Work list of intervals (a, b, clearance a, clearance b), refined level by level in batches.
    A, B, cA, cB = points[:-1], points[1:], clear[:-1], clear[1:]
    while len(A):
        bound = motion_bound(radii, A, B)
        open_ = cA + cB <= 2.0 * bound
        if not open_.any():
            return True, used
        A, B, cA, cB, bound = A[open_], B[open_], cA[open_], cB[open_], bound[open_]
        if np.any(bound < tiny) or used + len(A) > max_samples:
            return False, used
        M = 0.5 * (A + B)
        cM = robot.clearance(M, scene, self_collision=self_collision)
        used += len(M)
        if np.any(cM <= 0):
            return False, used
        A, B = np.concatenate([A, M]), np.concatenate([M, B])
        cA, cB = np.concatenate([cA, cM]), np.concatenate([cM, cB])
    return True, used


@dataclass
class PathResult:
    """What :func:`plan_path` found: waypoints (K, nq) or None, how, and its cost."""

    path: np.ndarray | None
    method: str  # "straight", "rrt-connect" or "none"
    raw_length: float  # joint-space length before shortcutting (rad)
    length: float  # after
    iterations: int  # RRT-Connect iterations (0 for the straight line)
    time_s: float
    message: str


def path_length(path: np.ndarray) -> float:
    """Joint-space length (Euclidean, rad) of a polyline of configurations."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


class _Tree:
    """A growing RRT tree: node array with parent indices."""

    def __init__(self, root: np.ndarray, capacity: int):
        self.nodes = np.empty((capacity, len(root)))
        self.parent = np.empty(capacity, dtype=np.intp)
        self.nodes[0], self.parent[0], self.size = root, -1, 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.size] - q
        return int(np.einsum("ij,ij->i", d, d).argmin())

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.size == len(self.nodes):
            self.nodes = np.concatenate([self.nodes, np.empty_like(self.nodes)])
            self.parent = np.concatenate([self.parent, np.empty_like(self.parent)])
        self.nodes[self.size], self.parent[self.size] = q, parent
        self.size += 1
        return self.size - 1

    def branch(self, i: int) -> list[np.ndarray]:
        """Nodes from node i back to the root."""
        out = []
        while i >= 0:
            out.append(self.nodes[i])
            i = self.parent[i]
        return out


def rrt_connect(robot: Robot, scene: Scene, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
                radii: np.ndarray, resolution: float, step: float | None = None, goal_bias: float = 0.1,
                max_iter: int = 3000, time_budget_s: float = 20.0, self_collision: bool = True
                ) -> tuple[np.ndarray | None, int]:
    """Bidirectional RRT (Kuffner & LaValle 2000) in the joint box; returns (waypoints or None, iterations).

    ``step`` is the extension length in joint space (rad), default 5% of the joint box diagonal;
    with probability ``goal_bias`` a tree extends towards the other tree's root.
    """
    lo, hi = robot.lower, robot.upper
    step = 0.05 * float(np.linalg.norm(hi - lo)) if step is None else step
    trees = [_Tree(start, 1024), _Tree(goal, 1024)]
    deadline = time.perf_counter() + time_budget_s

    def free(a: np.ndarray, b: np.ndarray) -> bool:
        return segment_free(robot, scene, a, b, radii=radii, resolution=resolution, self_collision=self_collision)

    def extend(tree: _Tree, target: np.ndarray) -> tuple[int, bool]:
        """One step from the nearest node towards target: (new node index or -1, reached target)."""
        i = tree.nearest(target)
        near = tree.nodes[i]
        d = target - near
        dist = float(np.linalg.norm(d))
        reached = dist <= step
        new = target if reached else near + d * (step / dist)
        if not free(near, new):
            return -1, False
        return tree.add(new.copy(), i), reached

    for it in range(1, max_iter + 1):
        if time.perf_counter() > deadline:
            return None, it
        a, b = trees[(it + 1) % 2], trees[it % 2]  # alternate which tree explores
        target = b.nodes[0] if rng.random() < goal_bias else lo + rng.random(len(lo)) * (hi - lo)
        ia, _ = extend(a, target)
        if ia < 0:
            continue
        q_new = a.nodes[ia]
        while True:  # CONNECT: grow the other tree towards q_new until blocked or joined
            ib, reached = extend(b, q_new)
            if ib < 0:
                break
            if reached:
                side_a, side_b = a.branch(ia)[::-1], b.branch(ib)[1:]
                path = side_a + side_b if a is trees[0] else (side_b[::-1] + side_a[::-1])
                path = np.array(path)
                if not np.allclose(path[0], start):
                    path = path[::-1]
                return path, it
    return None, max_iter


def shortcut(robot: Robot, scene: Scene, path: np.ndarray, rng: np.random.Generator, *, radii: np.ndarray,
             resolution: float, attempts: int = 200, self_collision: bool = True) -> np.ndarray:
    """Random shortcutting: join two random points of the path by a straight segment when it is free."""
    path = np.array(path, dtype=float)
    for _ in range(attempts):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i < 2:
            continue
        if segment_free(robot, scene, path[i], path[j], radii=radii, resolution=resolution,
                        self_collision=self_collision):
            path = np.concatenate([path[: i + 1], path[j:]])
    return path


def straight_path(start: np.ndarray, goal: np.ndarray, time_s: float) -> PathResult:
    """The two-waypoint path of a straight segment already checked free."""
    path = np.array([start, goal])
    length = path_length(path)
    return PathResult(path, "straight", length, length, 0, time_s, "the straight joint-space segment is collision-free")


def plan_path(robot: Robot, scene: Scene, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
              resolution: float | None = None, max_iter: int = 3000, time_budget_s: float = 20.0,
              shortcut_attempts: int = 200, straight_first: bool = True, self_collision: bool = True) -> PathResult:
    """A collision-free path start -> goal: the straight segment (unless the caller already found it
    blocked: ``straight_first=False``), else RRT-Connect + shortcutting."""
    t0 = time.perf_counter()
    radii = sweep_radii(robot)
    resolution = RESOLUTION_PER_REACH * robot.reach if resolution is None else resolution
    kw = dict(radii=radii, resolution=resolution, self_collision=self_collision)
    if straight_first and segment_free(robot, scene, start, goal, **kw):
        return straight_path(start, goal, time.perf_counter() - t0)
    raw, iterations = rrt_connect(robot, scene, start, goal, rng, max_iter=max_iter, time_budget_s=time_budget_s, **kw)
    if raw is None:
        return PathResult(None, "none", math.nan, math.nan, iterations, time.perf_counter() - t0,
                          f"RRT-Connect found no collision-free path in {iterations} iterations "
                          f"({time.perf_counter() - t0:.2f} s)")
    smooth = shortcut(robot, scene, raw, rng, attempts=shortcut_attempts, **kw)
    return PathResult(smooth, "rrt-connect", path_length(raw), path_length(smooth), iterations,
                      time.perf_counter() - t0, f"RRT-Connect path after {iterations} iterations, "
                      f"{len(raw)} -> {len(smooth)} waypoints after shortcutting")


# ---------------------------------------------------------------------------------------- timing
def joint_limits_for_timing(robot: Robot, velocity: np.ndarray | float | None = None,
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

"""Sampling-based paths: RRT-Connect (bidirectional, goal-biased) over a :class:`MotionChecker`,
then random shortcutting; :func:`plan_path` tries the straight segment first.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .motion import MotionChecker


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


def rrt_connect(motion: MotionChecker, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
                step: float | None = None, goal_bias: float = 0.1, max_iter: int = 3000, time_budget_s: float = 20.0
                ) -> tuple[np.ndarray | None, int]:
    """Bidirectional RRT (Kuffner & LaValle 2000) in the joint box; returns (waypoints or None, iterations).

    ``step`` is the extension length in joint space (rad), default 5% of the joint box diagonal;
    with probability ``goal_bias`` a tree extends towards the other tree's root.
    """
    lo, hi = motion.robot.lower, motion.robot.upper
    step = 0.05 * float(np.linalg.norm(hi - lo)) if step is None else step
    trees = [_Tree(start, 1024), _Tree(goal, 1024)]
    deadline = time.perf_counter() + time_budget_s
    free = motion.segment_free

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


def shortcut(motion: MotionChecker, path: np.ndarray, rng: np.random.Generator, *, attempts: int = 200) -> np.ndarray:
    """Random shortcutting: join two random points of the path by a straight segment when it is free."""
    path = np.array(path, dtype=float)
    for _ in range(attempts):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i < 2:
            continue
        if motion.segment_free(path[i], path[j]):
            path = np.concatenate([path[: i + 1], path[j:]])
    return path


def straight_path(start: np.ndarray, goal: np.ndarray, time_s: float) -> PathResult:
    """The two-waypoint path of a straight segment already checked free."""
    path = np.array([start, goal])
    length = path_length(path)
    return PathResult(path, "straight", length, length, 0, time_s, "the straight joint-space segment is collision-free")


def plan_path(motion: MotionChecker, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
              max_iter: int = 3000, time_budget_s: float = 20.0, shortcut_attempts: int = 200,
              straight_first: bool = True) -> PathResult:
    """A collision-free path start -> goal: the straight segment (unless the caller already found it
    blocked: ``straight_first=False``), else RRT-Connect + shortcutting."""
    t0 = time.perf_counter()
    if straight_first and motion.segment_free(start, goal):
        return straight_path(start, goal, time.perf_counter() - t0)
    raw, iterations = rrt_connect(motion, start, goal, rng, max_iter=max_iter, time_budget_s=time_budget_s)
    if raw is None:
        return PathResult(None, "none", math.nan, math.nan, iterations, time.perf_counter() - t0,
                          f"RRT-Connect found no collision-free path in {iterations} iterations "
                          f"({time.perf_counter() - t0:.2f} s)")
    smooth = shortcut(motion, raw, rng, attempts=shortcut_attempts)
    return PathResult(smooth, "rrt-connect", path_length(raw), path_length(smooth), iterations,
                      time.perf_counter() - t0, f"RRT-Connect path after {iterations} iterations, "
                      f"{len(raw)} -> {len(smooth)} waypoints after shortcutting")

"""Sampling-based paths: RRT-Connect (bidirectional, goal-biased) over a :class:`MotionChecker`,
then shortcutting; :func:`plan_path` tries the straight segment first and proves what it returns.

The planner's segment checks are sampled (cheap); every returned path is then proven collision-free
segment by segment (:meth:`MotionChecker.certify`). A segment the proof refuses (a collision between
samples, or a gap too tight to prove) is planned again with samples four times closer, up to
:data:`REPAIR_ROUNDS` times; a path that still fails is not returned.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..wording import plural
from .motion import MotionChecker
from .retreat import retreat_chains

# How many times a segment that fails the proof is re-planned with finer sampling.
REPAIR_ROUNDS = 3
# RRT-Connect iterations without a connection after which both trees get their retreat chains.
RETREAT_AFTER = 50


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
    certified: bool = False  # every segment proven collision-free (MotionChecker.certify)
    fast: bool = False  # planned and proven on the fast model (armswarm.path.fast)


def path_length(path: np.ndarray) -> float:
    """Joint-space length (Euclidean, rad) of a polyline of configurations."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


class _Tree:
    """A growing RRT tree (a forest when it has several roots): node array with parent indices and
    whether each node is within the planning margin (:meth:`MotionChecker.in_margin`)."""

    def __init__(self, roots: np.ndarray, margins: np.ndarray, capacity: int):
        self.nodes = np.empty((max(capacity, len(roots)), roots.shape[1]))
        self.parent = np.empty(len(self.nodes), dtype=np.intp)
        self.margin = np.empty(len(self.nodes), dtype=bool)
        self.size = 0
        for root, margin in zip(roots, margins):
            self.add(root, -1, bool(margin))
        self.roots = len(roots)

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.size] - q
        return int(np.einsum("ij,ij->i", d, d).argmin())

    def add(self, q: np.ndarray, parent: int, margin: bool) -> int:
        if self.size == len(self.nodes):
            self.nodes = np.concatenate([self.nodes, np.empty_like(self.nodes)])
            self.parent = np.concatenate([self.parent, np.empty_like(self.parent)])
            self.margin = np.concatenate([self.margin, np.empty_like(self.margin)])
        self.nodes[self.size], self.parent[self.size], self.margin[self.size] = q, parent, margin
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

    ``goal`` is one configuration (nq,) or several (G, nq): the goal tree then grows from all of them
    at once, and the path ends at whichever it reaches (``path[-1]``). ``step`` is the extension length
    in joint space (rad), default 5% of the joint box diagonal; with probability ``goal_bias`` a tree
    extends towards one of the other tree's roots. Each node keeps whether it is within the planning
    margin, computed once; edges from such a node are checked without the margin
    (:meth:`MotionChecker.free_prefix`). After :data:`RETREAT_AFTER` iterations without a connection,
    each tree grows the :func:`~armswarm.path.retreat.retreat_chains` of its roots (the tip backed out
    in straight lines), which lead out of narrow passages.
    """
    lo, hi = motion.robot.lower, motion.robot.upper
    step = 0.05 * float(np.linalg.norm(hi - lo)) if step is None else step
    goals = np.atleast_2d(np.asarray(goal, dtype=float))
    trees = [_Tree(start[None], [motion.in_margin(start)], 1024),
             _Tree(goals, [motion.in_margin(g) for g in goals], 1024)]
    deadline = time.perf_counter() + time_budget_s

    for it in range(1, max_iter + 1):
        if time.perf_counter() > deadline:
            return None, it
        if it == RETREAT_AFTER:
            _grow_retreat_chains(motion, trees[0], goals[0])
            _grow_retreat_chains(motion, trees[1], start)
        a, b = trees[(it + 1) % 2], trees[it % 2]  # alternate which tree explores
        if rng.random() < goal_bias:
            target = b.nodes[int(rng.integers(b.roots)) if b.roots > 1 else 0]
        else:
            target = lo + rng.random(len(lo)) * (hi - lo)
        ia, _ = _extend(motion, a, target, step)
        if ia < 0:
            continue
        q_new = a.nodes[ia]
        while True:  # CONNECT: grow the other tree towards q_new until blocked or joined
            ib, reached = _extend(motion, b, q_new, step)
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


def _extend(motion: MotionChecker, tree: _Tree, target: np.ndarray, step: float) -> tuple[int, bool]:
    """One step of at most ``step`` from the nearest node of ``tree`` towards ``target``, as far as it is
    free: (new node index or -1, reached target). A blocked step still grows the tree up to the last free
    sample, so a tree rooted in a tight spot (a goal between poles) creeps out of it."""
    i = tree.nearest(target)
    near = tree.nodes[i]
    d = target - near
    dist = float(np.linalg.norm(d))
    reached = dist <= step
    new = target if reached else near + d * (step / dist)
    close = motion.in_margin(new)
    free = motion.free_prefix(near, new, margin=not (close or tree.margin[i]))
    if len(free) == 0:
        return -1, False
    whole = len(free) == motion.samples_between(near, new)
    if whole:
        return tree.add(new.copy(), i, close), reached
    return tree.add(free[-1].copy(), i, motion.in_margin(free[-1])), False


def _grow_retreat_chains(motion: MotionChecker, tree: _Tree, away_from: np.ndarray) -> None:
    """Add to ``tree`` the retreat chains of each of its roots (the tip backed out in straight lines,
    :func:`~armswarm.path.retreat.retreat_chains`), away from ``away_from``, the other tree's root."""
    for root in range(tree.roots):
        for chain in retreat_chains(motion, tree.nodes[root], away_from):
            parent = root
            for q in chain:
                parent = tree.add(q, parent, motion.in_margin(q))


def shortcut(motion: MotionChecker, path: np.ndarray, rng: np.random.Generator, *, attempts: int = 200,
             batch: int = 16) -> np.ndarray:
    """Shorten a free path: first the farthest-visible pass (from each kept waypoint, a straight segment
    to the farthest later waypoint it sees), then ``attempts`` random shortcuts between points anywhere
    on the path (two random arc-length positions; of each ``batch`` of candidates, the free one that
    saves the most length is taken), then the farthest-visible pass again."""
    path = _farthest_visible(motion, np.array(path, dtype=float))
    for _ in range(math.ceil(attempts / batch)):
        if len(path) < 3:
            break
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        total = seg.sum()
        if total <= 0:
            break
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        u = np.sort(rng.random((batch, 2)) * total, axis=1)
        i = np.clip(np.searchsorted(cum, u[:, 0], side="right") - 1, 0, len(seg) - 1)
        j = np.clip(np.searchsorted(cum, u[:, 1], side="right") - 1, 0, len(seg) - 1)
        useful = j > i  # both on one segment: nothing to gain
        if not useful.any():
            continue
        i, j, u = i[useful], j[useful], u[useful]
        pa = path[i] + ((u[:, 0] - cum[i]) / np.where(seg[i] > 0, seg[i], 1.0))[:, None] * (path[i + 1] - path[i])
        pb = path[j] + ((u[:, 1] - cum[j]) / np.where(seg[j] > 0, seg[j], 1.0))[:, None] * (path[j + 1] - path[j])
        gain = (u[:, 1] - u[:, 0]) - np.linalg.norm(pb - pa, axis=1)
        k = next((k for k in np.argsort(-gain) if gain[k] > 1e-9 and motion.segment_free(pa[k], pb[k])), None)
        if k is not None:
            path = _drop_repeats(np.concatenate([path[: i[k] + 1], [pa[k], pb[k]], path[j[k] + 1:]]))
    return _farthest_visible(motion, path)


def _farthest_visible(motion: MotionChecker, path: np.ndarray) -> np.ndarray:
    """Keep the start; from each kept waypoint jump to the farthest later waypoint in straight sight."""
    if len(path) < 3:
        return path
    kept, i = [0], 0
    while i < len(path) - 1:
        # farthest first; i + 1 is always reachable
        i = next((j for j in range(len(path) - 1, i + 1, -1) if motion.segment_free(path[i], path[j])), i + 1)
        kept.append(i)
    return path[kept]


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-12])
    keep[-1] = True
    return path[keep]


def straight_path(start: np.ndarray, goal: np.ndarray, time_s: float) -> PathResult:
    """The two-waypoint path of a straight segment already proven free."""
    path = np.array([start, goal])
    length = path_length(path)
    return PathResult(path, "straight", length, length, 0, time_s, "the straight joint-space segment is collision-free",
                      certified=True)


def straight_if_free(motion: MotionChecker, start: np.ndarray, goal: np.ndarray) -> bool:
    """True when the straight segment start -> goal passes the sampled check and the proof."""
    return motion.segment_free(start, goal) and motion.certify(np.array([start, goal]))[0]


def plan_path(motion: MotionChecker, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, *,
              max_iter: int = 3000, time_budget_s: float = 20.0, shortcut_attempts: int = 200,
              straight_first: bool = True) -> PathResult:
    """A proven collision-free path start -> goal: the straight segment (unless the caller already
    found it blocked: ``straight_first=False``), else RRT-Connect, shortcutting, the proof and repairs
    (module docstring). ``goal``: (nq,), or (G, nq) goal configurations of which any will do (the path
    ends at the one it reaches)."""
    t0 = time.perf_counter()
    deadline = t0 + time_budget_s
    if straight_first:
        for g in np.atleast_2d(goal):
            if straight_if_free(motion, start, g):
                return straight_path(start, g, time.perf_counter() - t0)
    raw, iterations = rrt_connect(motion, start, goal, rng, max_iter=max_iter, time_budget_s=time_budget_s)
    if raw is None:
        return PathResult(None, "none", math.nan, math.nan, iterations, time.perf_counter() - t0,
                          f"RRT-Connect found no collision-free path in {plural(iterations, 'iteration')} "
                          f"({time.perf_counter() - t0:.2f} s)")
    smooth = shortcut(motion, raw, rng, attempts=shortcut_attempts)
    smooth, repaired, extra = prove_and_repair(motion, smooth, rng, max_iter=max_iter, deadline=deadline)
    iterations += extra
    elapsed = time.perf_counter() - t0
    if smooth is None:
        return PathResult(None, "none", path_length(raw), math.nan, iterations, elapsed,
                          f"RRT-Connect found a path in {plural(iterations, 'iteration')}, but a segment of it "
                          f"failed the collision proof {REPAIR_ROUNDS} times after re-planning")
    note = f", {plural(repaired, 'segment')} re-planned for the proof" if repaired else ""
    return PathResult(smooth, "rrt-connect", path_length(raw), path_length(smooth), iterations, elapsed,
                      f"RRT-Connect path after {plural(iterations, 'iteration')}, {len(raw)} -> {len(smooth)} "
                      f"waypoints after shortcutting{note}", certified=True)


def prove_and_repair(motion: MotionChecker, path: np.ndarray, rng: np.random.Generator, *, max_iter: int,
            deadline: float) -> tuple[np.ndarray | None, int, int]:
    """Prove every segment of ``path``; re-plan a refused one with 4x finer sampling, up to
    :data:`REPAIR_ROUNDS` times (module docstring). Returns (the path with every segment proven, or
    None; segments re-planned; RRT iterations spent)."""
    repaired = iterations = 0
    finer = motion
    for _ in range(REPAIR_ROUNDS + 1):
        bad = motion.first_unproven(path)
        if bad is None:
            return path, repaired, iterations
        if repaired == REPAIR_ROUNDS or time.perf_counter() > deadline:
            break
        finer = MotionChecker(motion.world, motion.resolution, step_rad=finer.step_rad / 4)
        a, b = path[bad], path[bad + 1]
        piece, its = rrt_connect(finer, a, b, rng, max_iter=max_iter,
                                 time_budget_s=max(deadline - time.perf_counter(), 0.0))
        iterations += its
        repaired += 1
        if piece is None:
            break
        piece = shortcut(finer, piece, rng, attempts=50)
        path = np.concatenate([path[:bad], piece, path[bad + 2:]])
    return None, repaired, iterations

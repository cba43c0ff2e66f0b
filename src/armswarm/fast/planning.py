"""Compiled sampling-based planning over proven motions: RRT-Connect and path simplification.

Both run inside one numba call on the fast model (:mod:`armswarm.fast.kernels`): every node is a
configuration whose clearances are all positive, every edge of a path they return a segment
:func:`~armswarm.fast.kernels.prove_segment` proved, so the path is proven collision-free on the exact
geometry as it stands (no sampled check to certify afterwards).

* :func:`rrt_connect`: Kuffner & LaValle's bidirectional RRT with the CONNECT heuristic: the start
  tree and a goal tree (rooted at every goal configuration given) take turns growing towards a
  uniform sample (a step of at most ``step`` in joint space), and the other tree greedily extends
  towards the new node until it is blocked or joins it. First it tries the straight segment to each
  goal. Samples come from a seeded xorshift generator: the same seed gives the same path. An edge's
  proof stops after :data:`LAZY_EVALS` points: what it refutes is not added, what it leaves open joins
  the tree unproven (most edges of a tree never lie on the path). When the trees join, the path through
  them gets the farthest-visible pass (from each kept waypoint, the farthest later one it reaches in a
  proven straight line), and a tree edge is proven in full only where the pass keeps it: a shortcut
  makes the proofs of the edges it passes by unnecessary. An edge that fails dies with its subtree, and
  the trees grow on.
* :func:`simplify`: random shortcuts between points anywhere on that path, then the farthest-visible
  pass again where a shortcut changed it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .clearance import clearances_at
from .kinematics import fk
from .proofs import MAY_COLLIDE, PROVEN, arc_status, proof_work, prove_segment
from .rng import rng_next
from .tip import dls_step, rotation_error, tip_jacobian, tip_pose

# status codes of rrt_connect
FOUND, START_BLOCKED, GOALS_BLOCKED, NOT_FOUND, TREE_FULL = 0, 1, 2, 3, 4
# RRT-Connect iterations without a connection after which every root grows its retreat chains; their
# steps (at most) and damped least squares iterations per step, and the damping.
RETREAT_AFTER = 50
RETREAT_STEPS = 30
RETREAT_ITERATIONS = 2
RETREAT_DAMPING = 0.05
# A step that cannot be proven is tried again at this fraction of its length.
SHORT_STEP = 0.25
# A tree edge's proof stops after this many points: an edge it neither proves nor refutes joins the tree
# unproven, and is proven in full only where the joined path keeps it (most edges never lie on it). On
# MotionBenchMaker (the path stage, paired, against 8 points with every edge of the joined path proven):
# 8 points 0.95x, 4 points 0.74x, 3 the same as 4, 2 0.78x; 1 0.83x at the median but 1.4x in the mean (too
# many edges refuted only when the trees join).
LAZY_EVALS = 4


@njit(cache=True)
def _clear(q: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float, fine: float, work: tuple,
           out: np.ndarray) -> bool:
    """Every component's clearance at ``q`` up to ``cap`` into ``out``; True when all are > 0."""
    ctx, need = work[0], work[4]
    fk(q, arm[0], ctx[0])
    need[:] = cap
    return clearances_at(ctx, arm, obs, need, padding, fine, out)


@njit(cache=True)
def _nearest(nodes: np.ndarray, dead: np.ndarray, size: int, q: np.ndarray) -> int:
    """The live node nearest ``q`` (joint-space distance)."""
    best, bi = np.inf, 0
    nq = len(q)
    for i in range(size):
        if dead[i]:
            continue
        d = 0.0
        for j in range(nq):
            e = nodes[i, j] - q[j]
            d += e * e
            if d >= best:
                break
        if d < best:
            best, bi = d, i
    return bi


@njit(cache=True)
def _extend(nodes: np.ndarray, parent: np.ndarray, clear: np.ndarray, proven: np.ndarray, dead: np.ndarray,
            size: int, target: np.ndarray, step: float, arm: tuple, obs: tuple, cap: float, padding: float,
            fine: float, min_bound: float, work: tuple, new: np.ndarray, cnew: np.ndarray, stats: np.ndarray,
            dq: np.ndarray, still: np.ndarray) -> tuple:
    """One step of a tree from its nearest live node towards ``target``: (new node index or -1, reached
    target). The edge's proof stops after LAZY_EVALS points (``proven`` says whether it finished). A
    step that may collide is tried once more at a quarter of its length (so that a tree rooted in a
    tight spot still creeps out of it). ``dq``, ``still``: (nq,) scratch, and zeros."""
    i = _nearest(nodes, dead, size, target)
    nq = len(target)
    dist = 0.0
    for j in range(nq):
        dist += (target[j] - nodes[i, j]) ** 2
    dist = np.sqrt(dist)
    reached = dist <= step
    scale = 1.0 if reached else step / dist
    ctx, need, mrad = work[0], work[4], arm[8]
    for attempt in range(2):
        if attempt == 1:
            scale *= SHORT_STEP
            reached = False
        for j in range(nq):
            new[j] = nodes[i, j] + scale * (target[j] - nodes[i, j])
        stats[0] += 1
        # the new node's clearances, each as far as this edge needs (with the near node's) and at least
        # half its motion bound, so that the node serves the next edges as well
        fk(new, arm[0], ctx[0])
        for k in range(len(cnew)):
            bound = 0.0
            for j in range(nq):
                bound += abs(new[j] - nodes[i, j]) * mrad[k, j]
            need[k] = min(cap, max(bound - clear[i, k], 0.5 * bound) * (1.0 + 1e-9) + 1e-12)
        if not clearances_at(ctx, arm, obs, need, padding, fine, cnew):
            continue
        for j in range(nq):
            dq[j] = new[j] - nodes[i, j]
        status, evals = arc_status(nodes[i], dq, still, clear[i], cnew, arm, obs, cap, padding, fine, min_bound,
                                   LAZY_EVALS, work)
        stats[0] += evals
        if status != MAY_COLLIDE:
            nodes[size] = new
            clear[size] = cnew
            parent[size] = i
            proven[size] = status == PROVEN
            return size, reached
    return -1, False


@njit(cache=True, inline="always")
def _kill(parent: np.ndarray, dead: np.ndarray, size: int, k: int) -> None:
    """Node k and everything grown from it die (nodes come after their parents)."""
    dead[k] = True
    for i in range(k + 1, size):
        if parent[i] >= 0 and dead[parent[i]]:
            dead[i] = True


@njit(cache=True)
def _joined_nodes(parents: tuple, a: int, ia: int, ib: int) -> tuple:
    """The path through node ``ia`` of tree ``a`` and node ``ib`` of the other (the same configuration),
    start ... goal: (tree, node) per waypoint (the joined configuration once, from the start tree), and
    (tree, child node) per edge (waypoint k to k + 1: the edge from that child to its parent)."""
    s0, s1 = (ia, ib) if a == 0 else (ib, ia)
    n0, k = 0, s0
    while k >= 0:
        n0 += 1
        k = parents[0][k]
    n1, k = 0, s1
    while k >= 0:
        n1 += 1
        k = parents[1][k]
    K = n0 + n1 - 1
    tree, node = np.zeros(K, dtype=np.int64), np.empty(K, dtype=np.int64)
    edge_tree, edge_child = np.zeros(K - 1, dtype=np.int64), np.empty(K - 1, dtype=np.int64)
    k = s0
    for r in range(n0 - 1, -1, -1):  # the start tree's branch, root first: an edge's child is its later end
        node[r] = k
        if r > 0:
            edge_child[r - 1] = k
        k = parents[0][k]
    k = s1
    for r in range(n0, K):  # then the goal tree's, after the joined node: an edge's child is its earlier end
        edge_tree[r - 1], edge_child[r - 1] = 1, k  # (the first: the joined node as the goal tree has it)
        k = parents[1][k]
        tree[r], node[r] = 1, k
    return tree, node, edge_tree, edge_child


@njit(cache=True)
def _joined_shortcut(nodes: tuple, parents: tuple, clears: tuple, proven: tuple, dead: tuple, sizes: np.ndarray,
                     a: int, ia: int, ib: int, arm: tuple, obs: tuple, cap: float, padding: float, fine: float,
                     min_bound: float, max_evals: int, work: tuple, stats: np.ndarray) -> tuple:
    """(ok, path, its waypoints' clearances, the joined path's length): the path through the node where
    the trees join (``ia`` of tree ``a``, ``ib`` of the other) after :func:`_farthest_visible`, which
    proves a tree edge only where it keeps it. An edge that fails its proof dies with its subtree: not
    ok, and the trees grow on."""
    tree, node, edge_tree, edge_child = _joined_nodes(parents, a, ia, ib)
    K, nq, ncomp = len(tree), nodes[0].shape[1], clears[0].shape[1]
    path, C = np.empty((K, nq)), np.empty((K, ncomp))
    edge_proven = np.empty(K - 1, dtype=np.bool_)
    length = 0.0
    for r in range(K):
        path[r], C[r] = nodes[tree[r]][node[r]], clears[tree[r]][node[r]]
        if r > 0:
            edge_proven[r - 1] = proven[edge_tree[r - 1]][edge_child[r - 1]]
            length += np.sqrt(((path[r] - path[r - 1]) ** 2).sum())
    kept, kept_c, failed = _farthest_visible(path, C, edge_proven, arm, obs, cap, padding, fine, min_bound, max_evals,
                                             work, stats)
    for k in range(K - 1):
        proven[edge_tree[k]][edge_child[k]] = edge_proven[k]
    if failed >= 0:
        t = edge_tree[failed]
        _kill(parents[t], dead[t], sizes[t], edge_child[failed])
        return False, kept, kept_c, length
    return True, kept, kept_c, length


@njit(cache=True, inline="always")
def _retreat_directions(root: np.ndarray, toward: np.ndarray, J: np.ndarray, T: np.ndarray, tip: np.ndarray,
                        R0: np.ndarray, p0: np.ndarray) -> np.ndarray:
    """The tip's pose at ``root`` into R0, p0, and the four directions it may back out along (rows, not
    yet normalised): the tool's -z, up, towards the base, towards the tip at ``toward``."""
    R, p = np.empty((3, 3)), np.empty(3)
    fk(toward, J, T)
    tip_pose(T, tip, R, p)
    other = p.copy()
    fk(root, J, T)
    tip_pose(T, tip, R0, p0)
    directions = np.empty((4, 3))
    directions[0, 0], directions[0, 1], directions[0, 2] = -R0[0, 2], -R0[1, 2], -R0[2, 2]
    directions[1, 0], directions[1, 1], directions[1, 2] = 0.0, 0.0, 1.0
    directions[2, 0], directions[2, 1], directions[2, 2] = -p0[0], -p0[1], -p0[2]
    for k in range(3):
        directions[3, k] = other[k] - p0[k]
    return directions


@njit(cache=True, inline="always")
def _toward(cur: np.ndarray, target: np.ndarray, R0: np.ndarray, lower: np.ndarray, upper: np.ndarray, rows: int,
            J: np.ndarray, T: np.ndarray, tip: np.ndarray) -> float:
    """Move ``cur`` (in place) towards the tip at ``target`` with orientation R0 (the first ``rows`` rows
    of the pose error): damped least squares iterations within the limits. Returns how far from
    ``target`` the tip ends."""
    nq = len(cur)
    R, p = np.empty((3, 3)), np.empty(3)
    Jac = np.empty((6, nq))
    e, dq = np.empty(6), np.empty(nq)
    for _ in range(RETREAT_ITERATIONS):
        fk(cur, J, T)
        tip_pose(T, tip, R, p)
        tip_jacobian(T, J, tip, p, Jac)
        for r in range(3):
            e[r] = target[r] - p[r]
        e[3], e[4], e[5] = rotation_error(R0, R)
        dls_step(Jac, rows, e, RETREAT_DAMPING, dq)
        for j in range(nq):
            cur[j] = min(max(cur[j] + dq[j], lower[j]), upper[j])
    fk(cur, J, T)
    tip_pose(T, tip, R, p)
    off = 0.0
    for r in range(3):
        off += (target[r] - p[r]) ** 2
    return math.sqrt(off)


@njit(cache=True)
def _retreat(nodes: np.ndarray, parent: np.ndarray, clear: np.ndarray, size: int, root: int, toward: np.ndarray,
             lower: np.ndarray, upper: np.ndarray, planar: bool, step: float, max_nodes: int, arm: tuple, obs: tuple,
             cap: float, padding: float, fine: float, min_bound: float, max_evals: int, work: tuple) -> int:
    """Grow the retreat chains of node ``root`` into its tree (the tip backed out in straight lines of
    ``step``, orientation held for a spatial arm: along the tool's -z, up, towards the base, towards the
    tip of ``toward``; each step two damped least squares iterations from the last, kept while it stays
    on the line, free and proven). Returns the tree's new size."""
    T, J, tip = work[0][0], arm[0], arm[9]
    R0, p0 = np.empty((3, 3)), np.empty(3)
    cur = np.empty(len(lower))
    ccur = np.empty(clear.shape[1])
    target = np.empty(3)
    directions = _retreat_directions(nodes[root], toward, J, T, tip, R0, p0)
    rows = 3 if planar else 6
    used = np.zeros(4, dtype=np.bool_)
    for d in range(4):
        if planar:
            directions[d, 2] = 0.0
        n = math.sqrt((directions[d] ** 2).sum())
        if n < 1e-9 or (planar and d < 2):  # a planar arm backs out in its plane: to the base, to the other tip
            continue
        directions[d] /= n
        repeat = False
        for k in range(d):
            repeat = repeat or (used[k] and abs((directions[d] * directions[k]).sum()) > 0.99)
        if repeat:
            continue
        used[d] = True
        prev = root
        for k in range(1, RETREAT_STEPS + 1):
            if size >= max_nodes:
                return size
            cur[:] = nodes[prev]
            for r in range(3):
                target[r] = p0[r] + k * step * directions[d, r]
            if _toward(cur, target, R0, lower, upper, rows, J, T, tip) > 0.5 * step or \
                    not _clear(cur, arm, obs, cap, padding, fine, work, ccur):
                break
            ok, _ = prove_segment(nodes[prev], cur, clear[prev], ccur, arm, obs, cap, padding, fine, min_bound,
                                  max_evals, work)
            if not ok:
                break
            nodes[size], clear[size], parent[size] = cur, ccur, prev
            prev = size
            size += 1
    return size


@njit(cache=True, inline="always")
def _straight_goal(start: np.ndarray, goals: np.ndarray, cstart: np.ndarray, cgoals: np.ndarray,
                   free_goal: np.ndarray, arm: tuple, obs: tuple, cap: float, padding: float, fine: float,
                   min_bound: float, max_evals: int, work: tuple, stats: np.ndarray) -> int:
    """The first free goal the straight segment from ``start`` reaches proven, or -1."""
    for k in range(len(goals)):
        if free_goal[k]:
            ok, evals = prove_segment(start, goals[k], cstart, cgoals[k], arm, obs, cap, padding, fine,
                                      min_bound, max_evals, work)
            stats[0] += evals
            if ok:
                return k
    return -1


@njit(cache=True, inline="always")
def _new_trees(start: np.ndarray, cstart: np.ndarray, goals: np.ndarray, cgoals: np.ndarray, free_goal: np.ndarray,
               max_nodes: int) -> tuple:
    """The start tree (rooted at ``start``) and the goal tree (a root per free goal), room for
    ``max_nodes`` nodes and their roots each: (nodes, parents, clearances, whether the edge to the parent
    is proven, whether the node is dead) as pairs (start tree first), sizes."""
    nq, ncomp = len(start), len(cstart)
    cap_nodes = max_nodes + len(goals) + 1
    nodes = (np.empty((cap_nodes, nq)), np.empty((cap_nodes, nq)))
    parents = (np.empty(cap_nodes, dtype=np.int64), np.empty(cap_nodes, dtype=np.int64))
    clears = (np.empty((cap_nodes, ncomp)), np.empty((cap_nodes, ncomp)))
    proven = (np.ones(cap_nodes, dtype=np.bool_), np.ones(cap_nodes, dtype=np.bool_))
    dead = (np.zeros(cap_nodes, dtype=np.bool_), np.zeros(cap_nodes, dtype=np.bool_))
    sizes = np.zeros(2, dtype=np.int64)
    nodes[0][0], clears[0][0], parents[0][0] = start, cstart, -1
    sizes[0] = 1
    for k in range(len(goals)):
        if free_goal[k]:
            s = sizes[1]
            nodes[1][s], clears[1][s], parents[1][s] = goals[k], cgoals[k], -1
            sizes[1] = s + 1
    return nodes, parents, clears, proven, dead, sizes


@njit(cache=True, inline="always")
def _retreat_roots(nodes: tuple, parents: tuple, clears: tuple, sizes: np.ndarray, start: np.ndarray,
                   goals: np.ndarray, lower: np.ndarray, upper: np.ndarray, planar: bool, step: float, max_nodes: int,
                   arm: tuple, obs: tuple, cap: float, padding: float, fine: float, min_bound: float, max_evals: int,
                   work: tuple) -> None:
    """Every root of both trees grows its retreat chains (:func:`_retreat`), the start's towards the
    first goal, the goals' towards the start."""
    for t in range(2):
        toward = goals[0] if t == 0 else start
        for root in range(min(len(goals) + 1, sizes[t])):  # the roots come first
            if parents[t][root] == -1:
                sizes[t] = _retreat(nodes[t], parents[t], clears[t], sizes[t], root, toward, lower, upper, planar,
                                    step, max_nodes, arm, obs, cap, padding, fine, min_bound, max_evals, work)


@njit(cache=True)
def rrt_connect(start: np.ndarray, goals: np.ndarray, lower: np.ndarray, upper: np.ndarray, step: float,
                max_iter: int, max_nodes: int, seed: np.ndarray, planar: bool, retreat_step: float, arm: tuple,
                obs: tuple, cap: float, padding: float, fine: float, min_bound: float, max_evals: int) -> tuple:
    """(status, path (K, nq), its waypoints' clearances (K, components), the joined path's length before
    the farthest-visible pass, iterations, points evaluated) from ``start`` to any of ``goals`` (G, nq)
    (module docstring). ``seed``: one uint64, the generator's state (updated); ``planar``: the arm
    moves in a plane; ``retreat_step``: the tip's step of the retreat chains."""
    nq = len(start)
    ncomp = arm[8].shape[0]
    work = proof_work(arm, obs, max_evals)
    stats = np.zeros(1, dtype=np.int64)
    empty, cempty = np.empty((0, nq)), np.empty((0, ncomp))
    cstart = np.empty(ncomp)
    if not _clear(start, arm, obs, cap, padding, fine, work, cstart):
        return START_BLOCKED, empty, cempty, np.nan, 0, 1
    cgoals, free_goal = np.empty((len(goals), ncomp)), np.zeros(len(goals), dtype=np.bool_)
    for k in range(len(goals)):
        free_goal[k] = _clear(goals[k], arm, obs, cap, padding, fine, work, cgoals[k])
    stats[0] += 1 + len(goals)
    if not free_goal.any():
        return GOALS_BLOCKED, empty, cempty, np.nan, 0, stats[0]
    k = _straight_goal(start, goals, cstart, cgoals, free_goal, arm, obs, cap, padding, fine, min_bound, max_evals,
                       work, stats)
    if k >= 0:  # the straight segment first
        path, C = np.empty((2, nq)), np.empty((2, ncomp))
        path[0], path[1], C[0], C[1] = start, goals[k], cstart, cgoals[k]
        return FOUND, path, C, np.sqrt(((goals[k] - start) ** 2).sum()), 0, stats[0]
    nodes, parents, clears, proven, dead, sizes = _new_trees(start, cstart, goals, cgoals, free_goal, max_nodes)
    target, new, cnew, dq, still = np.empty(nq), np.empty(nq), np.empty(ncomp), np.empty(nq), np.zeros(nq)
    for it in range(1, max_iter + 1):
        if it == RETREAT_AFTER:  # stuck: every root backs its tip out
            _retreat_roots(nodes, parents, clears, sizes, start, goals, lower, upper, planar, retreat_step, max_nodes,
                           arm, obs, cap, padding, fine, min_bound, max_evals, work)
        a = (it + 1) % 2  # the start tree grows first
        b = 1 - a
        for j in range(nq):
            target[j] = lower[j] + rng_next(seed) * (upper[j] - lower[j])
        if sizes[a] >= max_nodes or sizes[b] >= max_nodes:
            return TREE_FULL, empty, cempty, np.nan, it, stats[0]
        ia, _ = _extend(nodes[a], parents[a], clears[a], proven[a], dead[a], sizes[a], target, step, arm, obs, cap,
                        padding, fine, min_bound, work, new, cnew, stats, dq, still)
        if ia < 0:
            continue
        sizes[a] += 1
        q_new = nodes[a][ia]
        while sizes[b] < max_nodes:  # CONNECT: the other tree towards the new node
            ib, reached = _extend(nodes[b], parents[b], clears[b], proven[b], dead[b], sizes[b], q_new, step, arm,
                                  obs, cap, padding, fine, min_bound, work, new, cnew, stats, dq, still)
            if ib < 0:
                break
            sizes[b] += 1
            if reached:  # the trees join: the path is returned once each edge it keeps is proven
                ok, path, C, length = _joined_shortcut(nodes, parents, clears, proven, dead, sizes, a, ia, ib, arm, obs,
                                                       cap, padding, fine, min_bound, max_evals, work, stats)
                if ok:
                    return FOUND, path, C, length, it, stats[0]
                break
    return NOT_FOUND, empty, cempty, np.nan, max_iter, stats[0]


@njit(cache=True)
def _farthest_visible(path: np.ndarray, C: np.ndarray, edge_proven: np.ndarray, arm: tuple, obs: tuple, cap: float,
                      padding: float, fine: float, min_bound: float, max_evals: int, work: tuple,
                      stats: np.ndarray) -> tuple:
    """(path, clearances, -1), keeping the start and jumping from each kept waypoint to the farthest later
    one in proven straight sight; a segment of the path itself (``edge_proven[k]``: waypoint k to k + 1)
    is proven only where it is kept and not proven yet (then ``edge_proven[k]`` is set). When such a
    proof fails: (path, C, k) as given."""
    K = len(path)
    keep = np.zeros(K, dtype=np.bool_)
    keep[0] = True
    i = 0
    while i < K - 1:
        nxt = i + 1
        for j in range(K - 1, i + 1, -1):
            ok, evals = prove_segment(path[i], path[j], C[i], C[j], arm, obs, cap, padding, fine, min_bound,
                                      max_evals, work)
            stats[0] += evals
            if ok:
                nxt = j
                break
        if nxt == i + 1 and not edge_proven[i]:
            ok, evals = prove_segment(path[i], path[i + 1], C[i], C[i + 1], arm, obs, cap, padding, fine, min_bound,
                                      max_evals, work)
            stats[0] += evals
            if not ok:
                return path, C, i
            edge_proven[i] = True
        keep[nxt] = True
        i = nxt
    return path[keep].copy(), C[keep].copy(), -1


@njit(cache=True, inline="always")
def _segment_lengths(path: np.ndarray) -> tuple:
    """(lengths of the path's segments (K - 1,), their sum)."""
    seg = np.empty(len(path) - 1)
    total = 0.0
    for k in range(len(path) - 1):
        seg[k] = np.sqrt(((path[k + 1] - path[k]) ** 2).sum())
        total += seg[k]
    return seg, total


@njit(cache=True, inline="always")
def _locate(seg: np.ndarray, u: float) -> tuple:
    """(index, fraction along it) of the segment that holds the point at length ``u`` along a path of
    segment lengths ``seg``."""
    i, acc = 0, 0.0
    while i < len(seg) - 1 and acc + seg[i] < u:
        acc += seg[i]
        i += 1
    t = (u - acc) / seg[i] if seg[i] > 0 else 0.0
    return i, t


@njit(cache=True, inline="always")
def _splice(path: np.ndarray, C: np.ndarray, i: int, j: int, pa: np.ndarray, ca: np.ndarray, pb: np.ndarray,
            cb: np.ndarray) -> tuple:
    """(path, clearances) with the shortcut pa -> pb (on segments i and j) in place of the waypoints
    between them, without points that repeat their predecessor (a shortcut from a waypoint itself)."""
    K, nq, ncomp = len(path), path.shape[1], C.shape[1]
    n_new = (i + 1) + 2 + (K - j - 1)
    new_path = np.empty((n_new, nq))
    new_c = np.empty((n_new, ncomp))
    new_path[: i + 1], new_c[: i + 1] = path[: i + 1], C[: i + 1]
    new_path[i + 1], new_c[i + 1] = pa, ca
    new_path[i + 2], new_c[i + 2] = pb, cb
    new_path[i + 3:], new_c[i + 3:] = path[j + 1:], C[j + 1:]
    keep = np.ones(n_new, dtype=np.bool_)
    for r in range(1, n_new):
        if np.sqrt(((new_path[r] - new_path[r - 1]) ** 2).sum()) <= 1e-12:
            keep[r] = False
    return new_path[keep].copy(), new_c[keep].copy()


@njit(cache=True)
def simplify(path: np.ndarray, C: np.ndarray, attempts: int, seed: np.ndarray, arm: tuple, obs: tuple, cap: float,
             padding: float, fine: float, min_bound: float, max_evals: int) -> tuple:
    """(shorter path, points evaluated) of a proven path with its waypoints' clearances ``C`` (as
    :func:`rrt_connect` returns them): module docstring. Every segment of the result is proven."""
    nq = path.shape[1]
    ncomp = arm[8].shape[0]
    work = proof_work(arm, obs, max_evals)
    stats = np.zeros(1, dtype=np.int64)
    pa, pb = np.empty(nq), np.empty(nq)
    ca, cb = np.empty(ncomp), np.empty(ncomp)
    spliced = False
    for _ in range(attempts):
        if len(path) < 3:
            break
        seg, total = _segment_lengths(path)
        if total <= 0.0:
            break
        u, v = rng_next(seed) * total, rng_next(seed) * total
        if u > v:
            u, v = v, u
        i, ti = _locate(seg, u)  # the segments holding u and v
        j, tj = _locate(seg, v)
        if j <= i:
            continue
        for r in range(nq):
            pa[r] = path[i, r] + ti * (path[i + 1, r] - path[i, r])
            pb[r] = path[j, r] + tj * (path[j + 1, r] - path[j, r])
        old = (seg[i] * (1 - ti)) + seg[i + 1:j].sum() + seg[j] * tj
        if np.sqrt(((pb - pa) ** 2).sum()) >= old - 1e-9:
            continue
        stats[0] += 2
        if not _clear(pa, arm, obs, cap, padding, fine, work, ca) or \
                not _clear(pb, arm, obs, cap, padding, fine, work, cb):
            continue
        # the pieces path[i] -> pa and pb -> path[j+1] lie on proven segments: only pa -> pb is new
        ok, evals = prove_segment(pa, pb, ca, cb, arm, obs, cap, padding, fine, min_bound, max_evals, work)
        stats[0] += evals
        if ok:
            path, C = _splice(path, C, i, j, pa, ca, pb, cb)
            spliced = True
    if spliced:  # the pass is deterministic: on the path it made itself, it would find exactly its own jumps
        path, C, _ = _farthest_visible(path, C, np.ones(len(path) - 1, dtype=np.bool_), arm, obs, cap, padding, fine,
                                       min_bound, max_evals, work, stats)
    return path, stats[0]

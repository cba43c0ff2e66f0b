"""Quadratic-approximation (QA) hybrids of PSO: "qpso-w" and "qpso-c" (Deep & Bansal 2009; Chyan &
Ponnambalam 2012).

Every iteration ``q = round(qa_share * S)`` particles move by the QA operator and the others by the
PSO-W / PSO-C update; all share one global best. The QA operator fits, per coordinate, the parabola
through three points ``R1, R2, R3`` with costs ``f1, f2, f3`` and jumps to its vertex::

    R* = 0.5 [(R2²-R3²) f1 + (R3²-R1²) f2 + (R1²-R2²) f3] / [(R2-R3) f1 + (R3-R1) f2 + (R1-R2) f3]

Choices made here:

* ``R1`` is the global best position ``g`` (cost ``f_g``); ``R2, R3`` are the *personal bests* of two
  random particles, distinct from each other and from the global-best particle (personal bests
  carry exact costs and are the swarm's memory of good points; current positions are noisier);
* the QA-moved particles are a fresh random subset of exactly ``q`` particles each iteration,
  never the current best particle nor one whose row receives an elite (see ``Solver``); their
  velocity is updated by the PSO rule as usual and only their position is replaced by ``R*``;
  ``q`` is capped at ``S - 1 - n_elites``;
* guard: where the step ``R* - R1`` is not shorter than the box width in that coordinate or not
  finite (zero or tiny denominator, collinear points, non-finite costs), the coordinate falls back
  to a uniform random point between ``R1`` and ``R2``;
* ``R*`` is then kept in the box by the solver's ``bounds_mode`` like any other move.

The solver's form is :class:`QAWorkspace`: preallocated buffers, and a guard that needs no division
(``|num| / 2 < width |den|``), so that ``np.errstate`` is only entered when costs are infinite or huge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from .base import BoxBounds, uniform_block
from .pso import PSOEngine, _check_acc, constriction_factor

__all__ = ["QPSOCParams", "QPSOWParams", "qa_partner_indices", "qa_points", "QAWorkspace", "qa_vertex"]

#: Smallest swarm the QA operator can run with (the global best plus two distinct others).
MIN_POP = 3
#: Bound on the QA intermediates' size (``4 max(w, w²)`` times the cost spread, see
#: ``QPSOEngine._check_safe``) below which the solver needs no ``np.errstate``; float max is 1.8e308.
_NO_OVERFLOW = 1e300

_add, _subtract, _multiply, _divide, _abs, _less = np.add, np.subtract, np.multiply, np.divide, np.abs, np.less


def _check_share(share: float) -> None:
    if not (math.isfinite(share) and 0.0 <= share <= 1.0):
        raise InvalidInputError(f"qa_share must be a fraction 0 <= qa_share <= 1; got {share!r}")


@dataclass(frozen=True, slots=True)
class QPSOWParams:
    """Hyper-parameters of the QA + inertia-weight PSO hybrid (PSO part as :class:`PSOWParams`)."""

    c1: float = 0.4  # c1: cognitive acceleration
    c2: float = 0.6  # c2: social acceleration
    w_start: float = 0.9  # w at iteration 1 (inertia weight)
    w_end: float = 0.4  # w from iteration w_iters + 1 on
    w_iters: int = 100  # iterations over which w falls linearly
    qa_share: float = 0.3  # share of the swarm moved by QA each iteration (Deep & Bansal's CH)

    def __post_init__(self) -> None:
        _check_acc(self.c1, self.c2, "qPSO-W")
        if not (math.isfinite(self.w_start) and math.isfinite(self.w_end)):
            raise InvalidInputError("qPSO-W needs finite inertia weights w_start, w_end")
        if not (isinstance(self.w_iters, (int, np.integer)) and self.w_iters >= 1):
            raise InvalidInputError(f"qPSO-W needs an integer w_iters >= 1; got {self.w_iters!r}")
        _check_share(self.qa_share)


@dataclass(frozen=True, slots=True)
class QPSOCParams:
    """Hyper-parameters of the QA + constriction PSO hybrid; requires ``phi = c1 + c2 > 4``."""

    c1: float = 2.4  # c1: cognitive acceleration
    c2: float = 3.2  # c2: social acceleration
    qa_share: float = 0.3  # share of the swarm moved by QA each iteration (Deep & Bansal's CH)

    def __post_init__(self) -> None:
        _check_acc(self.c1, self.c2, "qPSO-C")
        constriction_factor(self.c1, self.c2)
        _check_share(self.qa_share)

    @property
    def chi(self) -> float:
        """The constriction factor chi for these accelerations."""
        return constriction_factor(self.c1, self.c2)


def qa_vertex(r1: np.ndarray, f1: np.ndarray, r2: np.ndarray, f2: np.ndarray, r3: np.ndarray,
              f3: np.ndarray) -> np.ndarray:
    """The paper's QA formula, literally and elementwise (broadcasting), without any guard.

    Vertex of the parabola through ``(r1, f1), (r2, f2), (r3, f3)``; NaN/inf where it is undefined.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        num = (r2 * r2 - r3 * r3) * f1 + (r3 * r3 - r1 * r1) * f2 + (r1 * r1 - r2 * r2) * f3
        den = (r2 - r3) * f1 + (r3 - r1) * f2 + (r1 - r2) * f3
        return 0.5 * num / den


def qa_partner_offsets(u: np.ndarray, size: int) -> np.ndarray:
    """Two distinct offsets in ``0..size-2`` per row from uniform draws ``u`` ``(..., 2)`` (same shape).

    Partner indices are then ``(ig + 1 + offset) mod size``: distinct and never ``ig``.
    """
    a = (u * np.array([size - 1.0, size - 2.0])).astype(np.intp)
    a[..., 1] += a[..., 1] >= a[..., 0]
    return a


def qa_partner_indices(u: np.ndarray, ig: int, size: int) -> np.ndarray:
    """Indices ``(j2, j3)`` per row from uniform draws ``u`` ``(q, 2)``: distinct, both ``!= ig``.

    Uniform over such ordered pairs; needs ``size >= 3``.
    """
    return (qa_partner_offsets(u, size) + (ig + 1)) % size


def qa_points(r1: np.ndarray, f1: float, R: np.ndarray, fR: np.ndarray, r: np.ndarray,
              width: np.ndarray) -> np.ndarray:
    """Guarded QA points ``R*``, shape ``(q, N)`` (a new array; the inputs are not modified).

    ``r1`` ``(N,)`` or ``(q, N)`` with cost ``f1``; ``R`` ``(2, q, N)`` the points ``R2, R3`` with
    costs ``fR`` ``(2, q)``; ``r`` ``(q, N)`` uniform draws for the fallback; ``width`` ``(N,)`` or
    ``(q, N)`` the box width. Computed relative to ``r1`` (``u = R2 - r1``, ``v = R3 - r1``), which
    is the formula of :func:`qa_vertex` rearranged::

        R* = r1 + 0.5 (v² (f2 - f1) - u² (f3 - f1)) / (v (f2 - f1) - u (f3 - f1))

    Where the step ``R* - r1`` is not shorter than ``width`` or not finite (zero or tiny
    denominator, collinear points, non-finite costs), ``R* = r1 + r u`` instead (uniform between
    ``r1`` and ``R2``). ``R*`` is not clipped here.
    """
    q, n = np.shape(r)
    full = (2, q, n)
    ws = QAWorkspace(np.broadcast_to(np.asarray(r1, dtype=float), full),
                     np.broadcast_to(np.asarray(f1, dtype=float), full),
                     np.broadcast_to(np.asarray(width, dtype=float), (q, n)))
    ws.R[...] = R
    ws.F[...] = np.asarray(fR, dtype=float)[::-1, :, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return ws.points(np.asarray(r, dtype=float)).copy()


class QAWorkspace:
    """The guarded QA step of :func:`qa_points` on ``q`` rows of ``N`` coordinates, with its buffers.

    ``r1`` and ``f1`` ``(2, q, N)`` are the best point and its cost repeated, ``width`` ``(q, N)``;
    they are read at every call, so they may be views of arrays that change. ``out`` ``(q, N)``
    (contiguous) receives the points; by default a buffer of the workspace.

    Per call, load :attr:`R` ``(2, q, N)`` with the points ``[R2, R3]`` and :attr:`F`
    ``(2, q, N)`` with the *other* point's cost ``[f3, f2]``, each repeated along the row
    (``fP.take(J, out=ws.F)`` with a ``(2, q, N)`` index), then call :meth:`points`. Nothing is
    allocated per call and every operand is contiguous and of one shape: numpy's broadcasting and
    strided loops cost as much as the arithmetic at these sizes.

    The guard needs no division, ``|v² a - u² c| / 2 < width |v a - u c|`` (``a = f2 - f1``,
    ``c = f3 - f1``), so only accepted coordinates are divided: finite inputs of moderate size
    raise no floating-point warning. Callers with non-finite or huge costs wrap the call in
    ``np.errstate``.
    """

    def __init__(self, r1: np.ndarray, f1: np.ndarray, width: np.ndarray, out: np.ndarray | None = None):
        q, n = width.shape
        full = (2, q, n)
        self.R = np.empty(full)  # [R2, R3], then [u, v] = [R2 - r1, R3 - r1]
        self.F = np.empty(full)  # [f3, f2], then [c, a], [u c, v a], [u² c, v² a]
        A, B = np.empty(full), np.empty(full)  # A: [den, num / 2]; B: [width |den|, |num / 2|]
        step = np.empty((q, n)) if out is None else out
        self._bufs = (self.R, r1, f1, width, self.R[0], r1[0], self.F, self.F[0], self.F[1], A, A[0],
                      A[1], B, B[0], B[1], np.full((q, n), 0.5), np.empty((q, n), dtype=bool), step)

    def points(self, r: np.ndarray) -> np.ndarray:
        """``R*`` for the loaded points into ``out``, with ``r`` ``(q, N)`` the fallback draws.

        The next call overwrites the result; :attr:`R` and :attr:`F` are overwritten too.
        """
        D, r1, f1, width, u, g, E, E0, E1, A, A0, A1, B, B0, B1, half, ok, step = self._bufs
        sub, mul = _subtract, _multiply  # positional outputs: each call is ~0.05 us quicker than out=
        sub(D, r1, D)  # [u, v]
        sub(E, f1, E)  # [c, a] = [f3 - f1, f2 - f1]
        mul(E, D, E)  # [u c, v a]
        sub(E1, E0, A0)  # den = v a - u c
        mul(E, D, E)  # [u² c, v² a]
        sub(E1, E0, A1)  # num = v² a - u² c
        mul(A1, half, A1)  # num / 2: halving cannot overflow, doubling den could (an array is quicker
        _abs(A, B)  # than the scalar 0.5)
        mul(B0, width, B0)
        _less(B1, B0, ok)  # |num / (2 den)| < width; false where den = 0 or not finite
        mul(r, u, step)  # fallback r u
        _divide(A1, A0, step, where=ok)
        _add(step, g, step)
        return step


class QPSOEngine(PSOEngine):
    """PSO engine whose ``special`` rows move by the QA operator (internal)."""

    name = "qpso"
    min_pop = MIN_POP

    def __init__(self, params: QPSOWParams | QPSOCParams, box: BoxBounds, size: int,
                 velocity_clamp: float | None):
        wmax = float(box.width.max())
        # |QA intermediates| <= max(w, w²) * (cost spread); see _check_safe
        self._overflow_scale = max(wmax, wmax * wmax)
        super().__init__(params, box, size, velocity_clamp)
        q = int(round(params.qa_share * size))
        self.n_special = q  # until the solver caps it with set_rows
        self.doubles_per_iter += q * (2 + self.n)  # partner draws, fallback draws

    def set_rows(self, k: int, q: int) -> None:
        """``k`` elites and ``q`` QA rows per generation, and the QA buffers."""
        super().set_rows(k, q)
        n, G = self.n, self.G
        # full-size operands (rows of G, which holds g in every row) avoid numpy's slow broadcasting
        G2 = G[:2 * q].reshape(2, q, n) if 2 * q <= self.size else np.broadcast_to(G[:q], (2, q, n))
        self._F1 = np.empty((2, q, n))  # fg in every entry, refilled when fg changes
        self._qa = QAWorkspace(G2, self._F1, self.box.W[:q], out=self._inject[k:])
        self._J = np.empty(2 * q * (1 + n), dtype=np.intp)  # partner indices, see refill
        self._J_rows = self._J[:2 * q].reshape(2, q)
        self._J_costs = self._J[2 * q:].reshape(2, q, n)
        self._fg_seen: float | None = None  # the fg that _F1 holds and _safe was checked for
        self._safe = False

    def start(self, X: np.ndarray, f: np.ndarray, rng: np.random.Generator) -> None:
        super().start(X, f, rng)
        self._f_hi = float(self.fP.max())  # personal-best costs only fall until the next (re)start
        self._fg_seen = None

    restart = start

    def refill(self, rng: np.random.Generator, n_gen: int) -> None:
        """PSO draws plus, per generation, QA partner offsets ``(2, q)`` and fallback draws ``(q, N)``."""
        super().refill(rng, n_gen)
        q, n = self.n_special, self.n
        # per generation, one row of partner indices minus ig: the partners' rows [j2, j3] (2 q), then
        # for their costs [j3, j2] repeated along each row (2 q N); one addition of ig makes both
        off = self._off = np.empty((n_gen, 2 * q * (1 + n)), dtype=np.intp)
        rows = off[:, :2 * q].reshape(n_gen, 2, q)
        u = uniform_block(rng, (n_gen, q * (2 + n)))  # per generation: partner draws, then fallback draws
        rows[...] = qa_partner_offsets(u[:, :2 * q].reshape(n_gen, q, 2), self.size).transpose(0, 2, 1)
        rows += 1
        off[:, 2 * q:].reshape(n_gen, 2, q, n)[...] = rows[:, ::-1, :, None]
        self._r = u[:, 2 * q:].reshape(n_gen, q, n)  # each generation's (q, N) block is contiguous

    def _check_safe(self) -> bool:
        """True when the QA arithmetic can neither overflow nor meet a non-finite cost.

        Partners' costs lie in ``[fg, f_hi]`` and ``|u|, |v| <= width``, so every intermediate is at
        most ``4 max(w, w²) (f_hi - fg)``; NaN (all costs infinite) compares false.
        """
        if (self._f_hi - self.fg) * self._overflow_scale <= _NO_OVERFLOW:
            return True
        self._f_hi = float(self.fP.max())  # the bound may be stale (an infinite start cost improved)
        return (self._f_hi - self.fg) * self._overflow_scale <= _NO_OVERFLOW

    def _special_points(self, b: int) -> None:
        """The QA points of block generation ``b`` into ``self._inject[k:]``."""
        if not self.n_special:
            return
        ws = self._qa
        _add(self._off[b], self.ig, self._J)
        self.P.take(self._J_rows, 0, ws.R, "wrap")  # the method (np.take(out=...) is 2x slower), positionally
        self.fP.take(self._J_costs, None, ws.F, "wrap")
        if self.fg != self._fg_seen:  # the global best improved (or a start)
            self._fg_seen = self.fg
            self._F1.fill(self.fg)
            self._safe = self._check_safe()
        if self._safe or self._check_safe():
            ws.points(self._r[b])
        else:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                ws.points(self._r[b])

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
* guard: where the step ``R* - R1`` is not finite or longer than the box width in that coordinate
  (zero or tiny denominator, collinear points, non-finite costs), the coordinate falls back to a
  uniform random point between ``R1`` and ``R2``;
* ``R*`` is then kept in the box by the solver's ``bounds_mode`` like any other move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from .base import BoxBounds
from .pso import PSOEngine, _check_acc, constriction_factor

__all__ = ["QPSOCParams", "QPSOWParams", "qa_partner_indices", "qa_points", "qa_vertex"]

#: Smallest swarm the QA operator can run with (the global best plus two distinct others).
MIN_POP = 3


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
    """Guarded QA points ``R*``, shape ``(q, N)``.

    ``r1`` ``(N,)`` (or its rows repeated, ``(q, N)``) with cost ``f1``; ``R`` ``(2, q, N)`` the
    points ``R2, R3`` with costs ``fR`` ``(2, q)``; ``r`` ``(q, N)`` uniform draws for the fallback;
    ``width`` ``(N,)`` or ``(q, N)`` the box width.
    Computed relative to ``r1`` (``u = R2 - r1``, ``v = R3 - r1``), which is the formula of
    :func:`qa_vertex` rearranged::

        R* = r1 + 0.5 (v² (f2 - f1) - u² (f3 - f1)) / (v (f2 - f1) - u (f3 - f1))

    Where the step ``R* - r1`` is non-finite or longer than ``width``, ``R* = r1 + r u`` instead
    (uniform between ``r1`` and ``R2``). ``R*`` is not clipped here.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        D = np.subtract(R, r1)  # [u, v]
        df = np.subtract(fR, f1)  # [f2 - f1, f3 - f1]
        E = D * df[::-1, :, None]  # [u (f3 - f1), v (f2 - f1)]
        den = np.subtract(E[1], E[0])
        E *= D
        h = np.subtract(E[1], E[0])
        h /= den
        h *= 0.5
        ok = np.abs(h) <= width
        step = np.where(ok, h, r * D[0])
        step += r1
    return step


class QPSOEngine(PSOEngine):
    """PSO engine whose ``special`` rows move by the QA operator (internal)."""

    name = "qpso"
    min_pop = MIN_POP

    def __init__(self, params: QPSOWParams | QPSOCParams, box: BoxBounds, size: int,
                 velocity_clamp: float | None):
        super().__init__(params, box, size, velocity_clamp)
        q = int(round(params.qa_share * size))
        self.n_special = q
        self.doubles_per_iter += q * (2 + self.n)  # partner draws, fallback draws

    def set_special(self, q: int) -> None:
        """The number of QA rows per iteration, as capped by the solver."""
        self.n_special = q

    def refill(self, rng: np.random.Generator, n_gen: int) -> None:
        """PSO draws plus, per generation, QA partner offsets ``(2, q)`` and fallback draws ``(q, N)``."""
        super().refill(rng, n_gen)
        q = self.n_special
        self._off = qa_partner_offsets(rng.random((n_gen, q, 2)), self.size).transpose(0, 2, 1) + 1
        self._r = rng.random((n_gen, q, self.n))

    def propose(self, b: int, t: int, X: np.ndarray, f: np.ndarray,
                special: np.ndarray | None) -> np.ndarray:
        """PSO move for every particle, then the ``special`` rows jump to their QA point."""
        Xn = self._move(b, t, X)
        if special is not None:
            J = self._off[b] + self.ig  # taken modulo the swarm size ("wrap")
            q = J.shape[1]  # full-size rows of g and of the width avoid slow inner broadcasting
            Xn[special] = qa_points(self.G[:q], self.fg, self.P.take(J, axis=0, mode="wrap"),
                                    self.fP.take(J, mode="wrap"), self._r[b], self.box.W[:q])
        return self.box.apply(Xn, self.V)

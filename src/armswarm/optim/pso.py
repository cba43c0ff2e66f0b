"""Particle swarm optimisation: inertia-weight PSO ("pso-w") and Clerc-Kennedy constriction PSO ("pso-c").

Per particle, per coordinate (``r1, r2 ~ U[0, 1]`` drawn independently for every coordinate):

* PSO-W: ``v = w v + c1 r1 (p - x) + c2 r2 (g - x)``, ``x = x + v``; ``w`` falls linearly from
  ``w_start`` (iteration 1) to ``w_end`` (iteration ``w_iters + 1``) and then stays there;
* PSO-C: ``v = chi [v + c1 r1 (p - x) + c2 r2 (g - x)]``, ``x = x + v``, with
  ``chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|``, ``phi = c1 + c2 > 4``.

``p`` is the particle's personal best, ``g`` the swarm's global best. Both are computed as one
``(S, N)`` array update; PSO-C is run as PSO-W with ``w = chi`` and accelerations ``chi c1, chi c2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from .base import BoxBounds, uniform_block

__all__ = ["PSOCParams", "PSOWParams", "constriction_factor", "inertia_weight"]

_add, _subtract, _multiply, _minimum, _maximum, _less = (np.add, np.subtract, np.multiply, np.minimum,
                                                          np.maximum, np.less)


def _check_acc(c1: float, c2: float, what: str) -> None:
    if not (math.isfinite(c1) and math.isfinite(c2) and c1 >= 0 and c2 >= 0):
        raise InvalidInputError(f"{what} needs finite accelerations c1, c2 >= 0; got c1={c1!r}, c2={c2!r}")


def constriction_factor(c1: float, c2: float) -> float:
    """Clerc-Kennedy constriction ``chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|`` for ``phi = c1 + c2``.

    Raises :class:`InvalidInputError` unless ``phi > 4`` (for ``phi <= 4`` the square root is not
    real or ``chi >= 1`` and the swarm is not constricted). ``constriction_factor(2.4, 3.2)`` is 0.3033.
    """
    phi = c1 + c2
    if not phi > 4.0:
        raise InvalidInputError(f"constriction PSO needs phi = c1 + c2 > 4; got c1={c1!r} + c2={c2!r} "
                                f"= {phi!r}")
    return 2.0 / abs(2.0 - phi - math.sqrt(phi * phi - 4.0 * phi))


@dataclass(frozen=True, slots=True)
class PSOWParams:
    """Inertia-weight PSO hyper-parameters (paper's Table 2)."""

    c1: float = 0.4  # c1: cognitive acceleration, pull toward the personal best p
    c2: float = 0.6  # c2: social acceleration, pull toward the global best g
    w_start: float = 0.9  # w at iteration 1 (inertia weight)
    w_end: float = 0.4  # w from iteration w_iters + 1 on
    w_iters: int = 100  # number of iterations over which w falls linearly

    def __post_init__(self) -> None:
        _check_acc(self.c1, self.c2, "PSO-W")
        if not (math.isfinite(self.w_start) and math.isfinite(self.w_end)):
            raise InvalidInputError("PSO-W needs finite inertia weights w_start, w_end")
        if not (isinstance(self.w_iters, (int, np.integer)) and self.w_iters >= 1):
            raise InvalidInputError(f"PSO-W needs an integer w_iters >= 1; got {self.w_iters!r}")


@dataclass(frozen=True, slots=True)
class PSOCParams:
    """Constriction PSO hyper-parameters (paper's Table 2); requires ``phi = c1 + c2 > 4``."""

    c1: float = 2.4  # c1: cognitive acceleration
    c2: float = 3.2  # c2: social acceleration; phi = c1 + c2 = 5.6 gives chi = 0.3033

    def __post_init__(self) -> None:
        _check_acc(self.c1, self.c2, "PSO-C")
        constriction_factor(self.c1, self.c2)

    @property
    def chi(self) -> float:
        """The constriction factor chi for these accelerations."""
        return constriction_factor(self.c1, self.c2)


def inertia_weight(t: int, w_start: float, w_end: float, w_iters: int) -> float:
    """PSO-W inertia weight at iteration ``t >= 1``: ``w_start`` at ``t = 1``, linear to ``w_end`` at
    ``t = w_iters + 1``, constant after."""
    return w_start + (w_end - w_start) * (min(t - 1, w_iters) / w_iters)


class PSOEngine:
    """PSO state (velocities, personal and global bests) and moves for the Solver (internal).

    Initial (and restart) velocities follow SPSO 2007: ``v = (u - x) / 2`` with ``u`` a uniform
    random point of the box, then clamped. The velocity clamp is ``|v| <= velocity_clamp * (hi - lo)``
    per coordinate, applied after every update (``None``: no clamp). Personal bests ``P`` and the
    global best (broadcast to all rows, ``G``) are ``(S, N)`` arrays, and ``[p - x, g - x]`` is one
    ``(2, S, N)`` array that the block's ``[c1 r1, c2 r2]`` multiply at once.
    """

    name = "pso"
    min_pop = 1
    n_special = 0  # rows that move by a special rule (QA rows in qPSO)
    elites_after = False  # elites take pre-chosen rows, which are then neither moved nor evaluated

    def __init__(self, params: PSOWParams | PSOCParams, box: BoxBounds, size: int,
                 velocity_clamp: float | None):
        self.p = params
        self.box = box
        n = box.lo.size
        self.n, self.size = n, size
        self.doubles_per_iter = 2 * size * n  # r1, r2
        if hasattr(params, "w_start"):
            self._w = (params.w_start, params.w_end, params.w_iters)
            scale = 1.0
        else:
            chi = constriction_factor(params.c1, params.c2)
            self._w = (chi, chi, 1)
            scale = chi
        self._c = np.array([scale * params.c1, scale * params.c2])[:, None, None]
        self.vmax = None if velocity_clamp is None else velocity_clamp * box.W
        self._nvmax = None if velocity_clamp is None else -self.vmax
        self.P, self.G = np.empty((size, n)), np.empty((size, n))  # G: g in every row
        self.D = np.empty((2, size, n))
        self._D0, self._D1 = self.D
        self.V = np.empty((size, n))  # filled by start
        self._w_end = np.full((size, n), self._w[1])  # w after w_iters, full-size: quicker than a scalar
        self._better = np.empty(size, dtype=bool)  # rows whose personal best improves, see accept
        self._better_rows = self._better[:, None]

    def set_rows(self, k: int, q: int) -> None:
        """``k`` elites and ``q`` special rows per generation (the solver calls this before any move)."""
        self.n_elites, self.n_special = k, q
        # the points written into the injected rows (k elites, then q special points): one scatter
        self._inject = np.empty((k + q, self.n))
        self._inject_elites = self._inject[:k]

    def start(self, X: np.ndarray, f: np.ndarray, rng: np.random.Generator) -> None:
        """(Re)initialise velocities and bests from the population ``X`` with costs ``f``."""
        box = self.box
        V = self.V  # 0.5 (lo + width u - x), on full-size bounds: X has the population's shape
        _multiply(box.W, rng.random(X.shape), V)
        _add(V, box.LO, V)
        _subtract(V, X, V)
        _multiply(V, 0.5, V)
        self._clamp(V)
        self.P[...] = X
        self.fP = f.copy()
        i = f.argmin()  # ig stays a numpy integer: it is added to index arrays
        self.ig = i
        self.fg = float(f[i])
        self.G[...] = X[i]

    restart = start

    def refill(self, rng: np.random.Generator, n_gen: int) -> None:
        """Draw ``c1 r1`` and ``c2 r2`` for the next ``n_gen`` generations, shape ``(n_gen, 2, S, N)``."""
        self._C = uniform_block(rng, (n_gen, 2, self.size, self.n), self._c)
        # a converged particle's velocity decays geometrically; flush it to 0 long before it turns
        # subnormal (subnormal arithmetic is ~100x slower). |v| < 1e-200 never moves a position.
        V = self.V
        V[np.abs(V) < 1e-200] = 0.0

    def _clamp(self, V: np.ndarray) -> np.ndarray:
        if self.vmax is not None:
            np.minimum(V, self.vmax, out=V)
            np.maximum(V, self._nvmax, out=V)
        return V

    def _move(self, b: int, t: int, X: np.ndarray) -> np.ndarray:
        """Update the velocities in place; return the unbounded new positions ``X + V`` (a new array)."""
        # positional outputs throughout: each ufunc call is ~0.05 us quicker than with out=
        ws, we, wt = self._w
        D, D0, D1, V = self.D, self._D0, self._D1, self.V
        _subtract(self.P, X, D0)  # two subtractions are quicker than one broadcasting X
        _subtract(self.G, X, D1)
        _multiply(D, self._C[b], D)  # [c1 r1 (p - x), c2 r2 (g - x)]
        _multiply(V, self._w_end if t > wt else ws + (we - ws) * ((t - 1) / wt), V)  # inertia_weight(t, ...)
        _add(V, D0, V)
        _add(V, D1, V)
        vmax = self.vmax
        if vmax is not None:
            _minimum(V, vmax, out=V)  # (np.minimum/maximum deprecate a positional output)
            _maximum(V, self._nvmax, out=V)
        return _add(X, V)

    def _special_points(self, b: int) -> None:
        """Write the special rows' points into ``self._inject[k:]`` (plain PSO has none)."""

    def propose(self, b: int, t: int, X: np.ndarray, f: np.ndarray, rows: np.ndarray | None,
                top: np.ndarray | None) -> np.ndarray:
        """New positions of every particle, inside the box (velocities zeroed/flipped at the walls).

        ``rows`` (``k + q`` distinct rows, or None) take the points ``X[top]`` of the ``k`` elites,
        then the ``q`` special points, instead of their move; they keep the velocity of the move.
        """
        Xn = self._move(b, t, X)
        if rows is not None:
            if top is not None:
                X.take(top, 0, self._inject_elites)
            self._special_points(b)
            Xn[rows] = self._inject
        return self.box.apply_moved(Xn, self.V)

    def accept(self, X: np.ndarray, f: np.ndarray, Xn: np.ndarray,
               fn: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Move the swarm to ``Xn``; update personal bests (strictly better) and the global best.

        Returns the new positions, their costs, and the best personal-best cost.
        """
        fP = self.fP
        _less(fn, fP, self._better)
        np.copyto(self.P, Xn, where=self._better_rows)
        _minimum(fP, fn, out=fP)
        fi = float(fP.min())
        if fi < self.fg:
            i = fP.argmin()
            self.fg = fi
            self.ig = i
            self.G[...] = self.P[i]
        return Xn, fn, fi

    def best_point(self, X: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A copy of the global best (the solver's best point: no position beats a personal best)."""
        return self.P[self.ig].copy()

    def memory(self, X: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The population reported in the result: the personal bests and their costs (copies)."""
        return self.P.copy(), self.fP.copy()

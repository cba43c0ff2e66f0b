"""Differential evolution as in Warnakulasooriya & Ponnambalam (sect. 4): DE/rand/1, the paper's crossover.

For each target ``I_i`` of the population:

* mutation: donor ``M = I_r1 + MF (I_r2 - I_r3)``, ``r1, r2, r3`` distinct and different from ``i``;
* crossover: per coordinate draw ``K ~ U[0, 1]``; ``K >= CF`` takes the donor's coordinate, else the
  target's (exactly the paper's rule: no coordinate is forced to come from the donor);
* selection: the trial replaces the target when its cost is ``<=`` the target's.

The operators are plain functions of arrays and uniform draws so they can be tested in isolation;
:class:`DEEngine` strings them together for :class:`~armswarm.optim.Solver`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError, UnknownChoiceError
from .base import BoxBounds

__all__ = ["DEParams", "de_crossover", "de_crossover_mask", "de_donor_indices", "de_mutation", "de_select"]

DE_BASES = ("rand", "best")

#: Smallest population DE can run with (target plus three distinct others).
MIN_POP = 4


@dataclass(frozen=True, slots=True)
class DEParams:
    """Differential-evolution hyper-parameters (paper's Table 2)."""

    mf: float = 0.7  # MF: mutation factor scaling the difference I_r2 - I_r3
    cf: float = 0.5  # CF: crossover factor; a coordinate takes the donor when K >= CF
    # I_r1, the donor's base: "rand", a random member (the paper's words, DE/rand/1), or "best",
    # the current best member (DE/best/1: not the paper's text, but ~4x fewer loops on its arm)
    base: str = "rand"

    def __post_init__(self) -> None:
        if self.base not in DE_BASES:
            raise UnknownChoiceError("DE base", self.base, DE_BASES)
        if not (np.isfinite(self.mf) and self.mf > 0):
            raise InvalidInputError(f"DE needs a finite mutation factor mf > 0; got {self.mf!r}")
        if not 0.0 <= self.cf <= 1.0:
            raise InvalidInputError(f"DE needs a crossover factor 0 <= cf <= 1; got {self.cf!r}")


def de_donor_indices(u: np.ndarray) -> np.ndarray:
    """Donor indices ``(r1, r2, r3)`` for every target, from uniform draws ``u`` of shape ``(..., S, 3)``.

    Row ``i`` of the int result (same shape as ``u``) holds three distinct indices, all different
    from ``i``, uniformly distributed over such ordered triples (for ``u`` uniform in ``[0, 1)``).
    Works by drawing offsets ``1..S-1`` from ``i`` without replacement: the second skips the first,
    the third skips the other two (in sorted order). Leading axes are independent generations
    (the solver computes a block of generations in one go). Needs ``S >= 4``.
    """
    S = u.shape[-2]
    a = (u * np.array([S - 1.0, S - 2.0, S - 3.0])).astype(np.intp)  # a_j in [0, S-1-j)
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    a2 += a2 >= a1
    low = np.minimum(a1, a2)
    a3 += a3 >= low
    a3 += a3 >= np.maximum(a1, a2)
    a += np.arange(1, S + 1)[:, None]  # offset 0..S-2 -> index i+1..i+S-1 (mod S)
    a[a >= S] -= S
    return a


def de_mutation(X: np.ndarray, donors: np.ndarray, mf: float, base: int | None = None) -> np.ndarray:
    """Donor vectors ``M = X[r1] + mf * (X[r2] - X[r3])``, shape ``(S, N)``.

    ``donors`` is ``(3, S)``: the rows ``r1``, ``r2``, ``r3`` (the transpose of
    :func:`de_donor_indices`' result, which keeps the gathered blocks contiguous). With ``base``
    (a row index), every donor starts from ``X[base]`` instead of ``X[r1]`` (DE/best/1).
    """
    Xr = X.take(donors, axis=0)  # (3, S, N), one gather
    M = np.subtract(Xr[1], Xr[2], out=Xr[1])
    M *= mf
    M += Xr[0] if base is None else X[base]
    return M


def de_crossover_mask(K: np.ndarray, cf: float) -> np.ndarray:
    """The paper's crossover rule: True (take the donor's coordinate) where ``K >= CF``."""
    return K >= cf


def de_crossover(target: np.ndarray, donor: np.ndarray, take: np.ndarray) -> np.ndarray:
    """Trial vectors: the ``donor`` coordinate where ``take`` (see :func:`de_crossover_mask`), else the
    ``target``'s (all ``(S, N)``)."""
    return np.where(take, donor, target)


def de_select(X: np.ndarray, f: np.ndarray, T: np.ndarray,
              fT: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Greedy selection: the trial ``T[i]`` replaces ``X[i]`` when ``fT[i] <= f[i]``.

    Returns the new population and costs (new arrays) and the ``(S,)`` bool mask of replaced rows.
    """
    take = fT <= f
    return np.where(take[:, None], T, X), np.where(take, fT, f), take


class DEEngine:
    """DE state and moves for :class:`~armswarm.optim.Solver` (internal)."""

    name = "de"
    min_pop = MIN_POP
    n_special = 0  # rows needing a special move (QA rows in qPSO): none
    elites_after = True  # elites are put back after selection, and only if displaced

    def __init__(self, params: DEParams, box: BoxBounds, size: int, velocity_clamp: float | None):
        self.p = params
        self.box = box
        self.size = size
        self.doubles_per_iter = size * (3 + box.lo.size)  # donor draws, crossover K

    def start(self, X: np.ndarray, f: np.ndarray, rng: np.random.Generator) -> None:
        """Nothing to set up: DE's state is the population itself."""

    restart = start

    def set_rows(self, k: int, q: int) -> None:
        """Nothing to set up: the solver puts DE's elites back itself, and DE has no special rows."""

    def refill(self, rng: np.random.Generator, n_gen: int) -> None:
        """Draw the random numbers of the next ``n_gen`` generations (donors and crossover masks)."""
        S, N = self.size, self.box.lo.size
        self._donors = de_donor_indices(rng.random((n_gen, S, 3))).transpose(0, 2, 1).copy()
        self._take = de_crossover_mask(rng.random((n_gen, S, N)), self.p.cf)  # K ~ U[0, 1]

    def propose(self, b: int, t: int, X: np.ndarray, f: np.ndarray, rows: np.ndarray | None = None,
                top: np.ndarray | None = None) -> np.ndarray:
        """Trial vectors for every target, inside the box, from generation ``b`` of the random block.

        (``rows`` and ``top`` are for the swarm engines' elites; DE's go back after selection.)
        """
        base = int(f.argmin()) if self.p.base == "best" else None
        donor = de_mutation(X, self._donors[b], self.p.mf, base)
        return self.box.apply(de_crossover(X, donor, self._take[b]))

    def accept(self, X: np.ndarray, f: np.ndarray, T: np.ndarray,
               fT: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Select; return the new population, its costs, and its best cost.

        The mask of rows whose trial was taken is kept in ``self.taken``.
        """
        Xn, fn, self.taken = de_select(X, f, T, fT)
        return Xn, fn, float(fn.min())

    def best_point(self, X: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A copy of the best member of the population ``X`` with costs ``f``."""
        return X[f.argmin()].copy()

    def memory(self, X: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The population reported in the result: the population itself."""
        return X, f

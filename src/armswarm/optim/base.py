"""Shared plumbing for the optimisers: bounds, random generators, initial populations, evaluation.

Nothing here knows about a particular method. Conventions used throughout :mod:`armswarm.optim`:

* a population is one ``(S, N)`` float array, ``S`` members (particles) of ``N`` coordinates;
* its costs are one ``(S,)`` float array; a NaN cost is stored as ``+inf`` (never a best);
* ``lo`` and ``hi`` are ``(N,)`` arrays with ``lo < hi``, in the units of the coordinates.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from ..errors import InvalidInputError, UnknownChoiceError

__all__ = [
    "BOUNDS_MODES", "INITS", "Engine", "IterState", "OptimizeResult", "as_generator", "evaluate",
    "initial_population", "latin_hypercube", "parse_bounds", "uniform_block",
]

#: Valid ``bounds_mode`` values.
BOUNDS_MODES = ("clip", "reflect")
#: Valid ``init`` values.
INITS = ("uniform", "lhs")

Objective = Callable[[np.ndarray], Any]


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    """Return the ``numpy.random.Generator`` to draw from (a given Generator is used as is, not copied).

    ``seed`` is ``None`` (fresh OS entropy), a non-negative int, or a ``Generator``. Global numpy
    random state is never used.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        return np.random.default_rng(seed)
    raise InvalidInputError(f"seed must be None, a non-negative int or a numpy.random.Generator; "
                            f"got {seed!r}")


#: numpy's bit generators whose raw outputs are full 64-bit words (MT19937's are 32-bit ones)
_RAW64 = (np.random.PCG64, np.random.PCG64DXSM, np.random.Philox, np.random.SFC64)
_BIG_ENDIAN = sys.byteorder == "big"


def uniform_block(rng: np.random.Generator, shape: tuple[int, ...], scale: Any = 1.0) -> np.ndarray:
    """Uniform draws in ``[0, 1)`` of shape ``shape``, times ``scale`` (broadcast against ``shape``).

    For the large blocks of random numbers the swarm methods draw. With numpy's 64-bit bit
    generators (PCG64, numpy's default, and PCG64DXSM, Philox, SFC64) every raw 64-bit output gives
    two draws of 32-bit resolution (multiples of ``2**-32``), read in little-endian order so that
    every platform gets the same numbers: about twice as fast as ``rng.random``. Other bit
    generators use ``rng.random``. Either way the draws depend only on the generator's state.
    """
    n = math.prod(shape)
    bits = rng.bit_generator
    if isinstance(bits, _RAW64):
        words = bits.random_raw((n + 1) // 2)
        if _BIG_ENDIAN:
            words = words.astype("<u8")
        u = words.view("<u4")[:n].reshape(shape).astype(np.float64)  # exact; then a plain product, which
        u *= scale * 2.0**-32  # is quicker than one product of mixed types
        return u
    return np.multiply(rng.random(shape), scale)


def parse_bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds as two ``(N,)`` float arrays ``(lo, hi)``.

    Accepted forms:

    * an ``(N, 2)`` array-like of ``(lo, hi)`` rows (the scipy convention), e.g. ``[(0, 1), (-2, 2)]``;
    * a ``(2, N)`` array-like ``(lo_array, hi_array)``, accepted only when ``N != 2`` (for a 2x2 input
      the rows form wins, so pass ``np.column_stack([lo, hi])`` when N is 2);
    * any object with ``lb`` and ``ub`` attributes (e.g. ``scipy.optimize.Bounds``).

    Every bound must be finite and ``lo < hi`` in each coordinate.
    """
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):
        lo = np.asarray(bounds.lb, dtype=float).ravel()
        hi = np.asarray(bounds.ub, dtype=float).ravel()
        if lo.shape != hi.shape:
            raise InvalidInputError(f"bounds.lb and bounds.ub must have the same length; got {lo.size} "
                                    f"and {hi.size}")
    else:
        try:
            b = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"bounds must be an (N, 2) array-like of (lo, hi) rows; could not "
                                    f"read {bounds!r} as numbers ({exc})") from None
        if b.ndim == 2 and b.shape[1] == 2 and b.shape[0] >= 1:
            lo, hi = b[:, 0].copy(), b[:, 1].copy()
        elif b.ndim == 2 and b.shape[0] == 2 and b.shape[1] >= 1:
            lo, hi = b[0].copy(), b[1].copy()
        else:
            raise InvalidInputError(f"bounds must be an (N, 2) array-like of (lo, hi) rows (or a (2, N) pair "
                                    f"of lo and hi arrays, N != 2); got shape {b.shape}")
    if lo.size == 0:
        raise InvalidInputError("bounds must describe at least one coordinate (N >= 1)")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise InvalidInputError("bounds must be finite numbers; got a NaN or infinite bound")
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"bounds need lo < hi in every coordinate; coordinate {i} has "
                                f"lo={lo[i]!r}, hi={hi[i]!r}")
    return lo, hi


def latin_hypercube(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    """``n`` Latin-hypercube points in the unit cube, shape ``(n, dim)``, values in ``[0, 1)``.

    Each coordinate's ``n`` values fall one in each of the ``n`` equal strata, at a uniform position
    within the stratum; the strata are paired at random across coordinates.
    """
    strata = np.argsort(rng.random((n, dim)), axis=0)
    return (strata + rng.random((n, dim))) / n


def initial_population(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, size: int, init: str,
                       x0: np.ndarray | None = None) -> np.ndarray:
    """A ``(size, N)`` population inside ``[lo, hi]``: the rows of ``x0`` first, the rest by ``init``.

    ``init`` is ``"uniform"`` (independent uniform points) or ``"lhs"`` (Latin hypercube). ``x0`` is
    an already validated ``(K, N)`` array (``K <= size``) or ``None``.
    """
    k = 0 if x0 is None else x0.shape[0]
    m = size - k
    unit = rng.random((m, lo.size)) if init == "uniform" else latin_hypercube(rng, m, lo.size)
    X = lo + (hi - lo) * unit
    np.minimum(X, hi, out=X)  # lo + w * u can round past hi (np.clip is slower)
    if k:
        X = np.concatenate([x0, X])
    return X


def check_x0(x0: Any, lo: np.ndarray, hi: np.ndarray, size: int) -> np.ndarray | None:
    """Validate user-given initial points: ``(N,)`` or ``(K, N)``, ``1 <= K <= size``, finite, in bounds."""
    if x0 is None:
        return None
    try:
        a = np.array(x0, dtype=float, ndmin=2)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"x0 must be an (N,) or (K, N) array of numbers; ({exc})") from None
    n = lo.size
    if a.ndim != 2 or a.shape[1] != n or not 1 <= a.shape[0] <= size:
        raise InvalidInputError(f"x0 must have shape ({n},) or (K, {n}) with 1 <= K <= pop_size={size}; "
                                f"got shape {np.shape(x0)}")
    if not np.isfinite(a).all():
        raise InvalidInputError("x0 must be finite; it contains NaN or inf")
    if (a < lo).any() or (a > hi).any():
        raise InvalidInputError("x0 rows must lie within bounds (lo <= x0 <= hi in every coordinate)")
    return a


def evaluate(fun: Objective, X: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Costs ``fun(X)`` as a new ``(M,)`` float array for ``X`` of shape ``(M, N)``; NaN becomes ``+inf``.

    With ``out`` (an ``(M,)`` float array) the costs are written there and ``out`` is returned.

    Raises :class:`InvalidInputError` when ``fun`` does not return one number per row.
    """
    returned = fun(X)
    try:
        f = np.asarray(returned, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"fun must return an array of {X.shape[0]} numbers (one cost per row of X); "
                                f"could not convert its result ({exc})") from None
    if f.shape != (X.shape[0],):
        raise InvalidInputError(f"fun must return costs of shape ({X.shape[0]},), one per row of X with "
                                f"shape {X.shape}; it returned shape {f.shape}")
    return np.fmin(f, np.inf, out)  # NaN -> +inf in one call (fmin ignores NaN); never fun's array


class BoxBounds:
    """Keeps points inside ``[lo, hi]`` by clipping or reflecting; precomputes full-size bounds.

    ``apply(X, V)`` returns the bounded array (``X`` itself in ``"clip"`` mode without ``V``, a new
    array otherwise); points already inside are returned exactly as they were. When a
    velocity array ``V`` (same shape) is given it is updated in place: set to 0 on clipped
    coordinates (``"clip"``), sign-flipped on coordinates that end up mirrored (``"reflect"``).
    Arrays of the population's shape ``(S, N)`` use precomputed ``(S, N)`` bound arrays (numpy
    broadcasting costs about as much as the arithmetic at these sizes).
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, size: int, mode: str):
        if mode not in BOUNDS_MODES:
            raise UnknownChoiceError("bounds_mode", mode, BOUNDS_MODES)
        self.lo, self.hi, self.mode = lo, hi, mode
        self.width = hi - lo
        shape = (size, lo.size)
        self.shape = shape
        self.LO = np.broadcast_to(lo, shape).copy()
        self.HI = np.broadcast_to(hi, shape).copy()
        self.W = self.HI - self.LO
        self.W2 = 2.0 * self.W
        #: ``apply(X, V)`` for population-shaped ``X`` with velocities ``V``: the swarm's hot path
        self.apply_moved = self._clip_moved if mode == "clip" else self.apply

    def _clip_moved(self, X: np.ndarray, V: np.ndarray, LO: np.ndarray | None = None,
                    HI: np.ndarray | None = None) -> np.ndarray:
        """Clip ``X`` into ``[LO, HI]`` (default: the full-size bounds) as a new array; zero ``V`` where clipped."""
        Xc = np.maximum(X, self.LO if LO is None else LO)
        np.minimum(Xc, self.HI if HI is None else HI, out=Xc)
        np.putmask(V, np.not_equal(Xc, X), 0.0)  # quicker than copyto(where=) and than V *= (Xc == X)
        return Xc

    def apply(self, X: np.ndarray, V: np.ndarray | None = None) -> np.ndarray:
        """Bring ``X`` ``(M, N)`` into the box (may modify ``X``); see the class docstring for ``V``."""
        if X.shape == self.shape:
            LO, HI, W, W2 = self.LO, self.HI, self.W, self.W2
        else:
            LO, HI, W, W2 = self.lo, self.hi, self.width, 2.0 * self.width
        if self.mode == "clip":
            if V is None:
                np.maximum(X, LO, out=X)
                return np.minimum(X, HI, out=X)
            return self._clip_moved(X, V, LO, HI)
        # reflect: fold the offset from lo into [0, 2w), mirror the upper half back into [0, w]
        Y = np.subtract(X, LO)
        np.mod(Y, W2, out=Y)
        mirrored = Y > W  # only outside coordinates: x - lo <= hi - lo = w inside
        np.subtract(W2, Y, out=Y, where=mirrored)
        Y += LO
        np.maximum(Y, LO, out=Y)  # rounding of lo + (hi - lo)
        np.minimum(Y, HI, out=Y)
        np.copyto(Y, X, where=(X >= LO) & (X <= HI))  # inside stays exact (lo + (x - lo) can round)
        if V is not None:
            np.negative(V, out=V, where=mirrored)
        return Y


@dataclass(frozen=True, slots=True)
class IterState:
    """What a solver looks like after one iteration (generation); passed to ``callback``.

    The arrays are the solver's own and are never modified afterwards (each generation gets new
    arrays), but they are read-only: copy them to change them.

    Attributes:
        iteration: 0 for the evaluated initial population, then 1, 2, ...
        x_best: ``(N,)`` best point found so far.
        f_best: its cost (``inf`` while every cost was NaN/inf).
        X: ``(S, N)`` population of this generation (PSO: current positions, not personal bests).
        f: ``(S,)`` its costs (NaN reported as ``inf``).
        n_evals: objective evaluations (rows passed to ``fun``) so far.
        restarted: True when this iteration was an iterated-local-search restart.
        stall: consecutive iterations without improvement of ``f_best``, this one included.
    """

    iteration: int
    x_best: np.ndarray
    f_best: float
    X: np.ndarray
    f: np.ndarray
    n_evals: int
    restarted: bool
    stall: int


@dataclass(frozen=True, slots=True)
class OptimizeResult:
    """Outcome of :func:`armswarm.optim.minimize` (the dataclass is frozen; its arrays are copies you own).

    Attributes:
        x: ``(N,)`` best point found.
        fun: its cost.
        success: ``target`` reached; with ``target=None``: the run was not stopped by the callback.
        message: one sentence saying why the run stopped.
        n_iter: iterations run when it stopped, the initial population being iteration 0; with a
            ``target``, the iteration at which the best cost first was ``<= target`` (the paper's
            "loop count").
        n_evals: objective evaluations (rows passed to ``fun``).
        history: ``(n_iter + 1,)`` best cost so far after each iteration; index 0 = initial population.
        time_s: wall time of the run in seconds, objective included.
        population: ``(S, N)`` final population (PSO: the personal bests, the swarm's memory).
        population_fun: ``(S,)`` its costs.
        method: the method name.
        params: the hyper-parameter dataclass used.
        n_restarts: iterated-local-search restarts performed.
    """

    x: np.ndarray
    fun: float
    success: bool
    message: str
    n_iter: int
    n_evals: int
    history: np.ndarray
    time_s: float
    population: np.ndarray
    population_fun: np.ndarray
    method: str
    params: Any
    n_restarts: int = 0

    def __repr__(self) -> str:
        """A short summary: the best point and cost, the outcome and the effort (no population, no history)."""
        x = np.array2string(np.asarray(self.x), precision=4, threshold=12, edgeitems=3)
        return (f"OptimizeResult(method={self.method!r}, success={self.success}, fun={self.fun:.6g}, x={x}, "
                f"n_iter={self.n_iter}, n_evals={self.n_evals}, time_s={self.time_s:.3g}, message={self.message!r})")


class Engine(Protocol):
    """What :class:`~armswarm.optim.Solver` asks of a method's engine (DE, PSO, qPSO).

    The solver owns the population ``X`` (S, N), its costs ``f`` (S,), the random blocks, elites and
    restarts; an engine keeps the method's own state (PSO velocities and personal bests) and moves.
    ``b`` is a generation's index in the current random block, ``t`` the iteration (1-based).
    """

    min_pop: ClassVar[int]  # the fewest members the method works with
    elites_after: ClassVar[bool]  # True: elites go back after selection (DE); False: they take rows (PSO)
    n_special: int  # rows that move by a special rule each generation (QA rows in qPSO)
    doubles_per_iter: int  # random doubles one generation draws from the block

    def set_rows(self, k: int, q: int) -> None:
        """Tell the engine the elite count ``k`` and the special-row count ``q`` the solver uses."""

    def start(self, X: np.ndarray, f: np.ndarray, rng: np.random.Generator) -> None:
        """Set up the method's state for the initial population."""

    def restart(self, X: np.ndarray, f: np.ndarray, rng: np.random.Generator) -> None:
        """Set up the method's state again after an iterated-local-search restart."""

    def refill(self, rng: np.random.Generator, n_gen: int) -> None:
        """Draw the random numbers of the next ``n_gen`` generations."""

    def propose(self, b: int, t: int, X: np.ndarray, f: np.ndarray, rows: np.ndarray | None,
                top: np.ndarray | None) -> np.ndarray:
        """The points to evaluate next (inside the box)."""

    def accept(self, X: np.ndarray, f: np.ndarray, Xn: np.ndarray,
               fn: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Take the evaluated points: the new population, its costs and its best cost."""

    def best_point(self, X: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A copy of the best point the method holds."""

    def memory(self, X: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The population reported in a result (PSO: the personal bests)."""

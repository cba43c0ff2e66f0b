"""The options of one optimiser run, checked once: :class:`SolverOptions`.

:class:`~armswarm.optim.Solver` and :func:`~armswarm.optim.minimize` build one from their keywords;
:class:`armswarm.settings.PlanSettings` nests one as its swarm part. The defaults are the seed
paper's (population 60, at most 500 iterations, restart after 50 stalled iterations, 5 elites).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import checks
from ..errors import InvalidInputError, UnknownChoiceError
from .base import BOUNDS_MODES, INITS, Engine, IterState
from .de import DEEngine
from .params import check_method, resolve_params
from .pso import PSOEngine
from .qa import QPSOEngine

__all__ = ["ENGINES", "Callback", "SolverOptions"]

Callback = Callable[[IterState], Any]

#: The engine that moves each method's population.
ENGINES: dict[str, type[Engine]] = {"de": DEEngine, "pso-w": PSOEngine, "pso-c": PSOEngine, "qpso-w": QPSOEngine,
                                    "qpso-c": QPSOEngine}
#: The largest swarm accepted: each round evaluates every member (fk and collision checks), so 10^5
#: members already take seconds per round; 10^9 would exhaust the memory.
MAX_POP_SIZE = 100_000
# Why each engine needs its minimum population.
_MIN_POP_WHY = {"de": "a target and three distinct donors", "qpso-w": "the global best and two others for QA",
                "qpso-c": "the global best and two others for QA", "pso-w": "one particle", "pso-c": "one particle"}


@dataclass(frozen=True)
class SolverOptions:
    """One optimiser run's method and options (see :func:`~armswarm.optim.minimize` for each).

    ``params`` may be given as anything :func:`~armswarm.optim.resolve_params` accepts; it is stored
    resolved (the method's parameter dataclass). ``x0`` (initial points) is checked against the
    bounds when a solver is built; ``callback`` and ``x0`` take no part in comparisons.
    """

    method: str = "pso-c"
    pop_size: int = 60
    max_iter: int = 500
    params: Any = None
    restart_after: int | None = 50
    restart_tol: float = 0.0
    n_elites: int = 5
    init: str = "uniform"
    x0: Any = field(default=None, compare=False)
    bounds_mode: str = "clip"
    velocity_clamp: float | None = 0.5
    callback: Callback | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        method = check_method(self.method)
        set_ = object.__setattr__
        set_(self, "params", resolve_params(method, self.params))
        size = checks.count(self.pop_size, "pop_size", 1, maximum=MAX_POP_SIZE,
                            why=" (each round evaluates the whole population; a larger swarm would not fit in memory "
                                "or time)")
        minimum = ENGINES[method].min_pop
        if size < minimum:
            raise InvalidInputError(f"method {method!r} needs pop_size >= {minimum} ({_MIN_POP_WHY[method]}); "
                                    f"got pop_size={size}")
        set_(self, "pop_size", size)
        set_(self, "max_iter", checks.count(self.max_iter, "max_iter", 0))
        k = checks.count(self.n_elites, "n_elites", 0)
        if k > (size - 1) // 2:
            raise InvalidInputError(f"n_elites must be at most (pop_size - 1) // 2 = {(size - 1) // 2} (each "
                                    f"elite needs a row outside the elites and the best); got "
                                    f"n_elites={k} with pop_size={size}")
        set_(self, "n_elites", k)
        set_(self, "restart_after", checks.count(self.restart_after, "restart_after", 1, none_ok=True))
        if not (checks.is_real(self.restart_tol) and 0.0 <= self.restart_tol < 1.0):
            raise InvalidInputError(f"restart_tol must be a number in [0, 1) (a relative improvement); got "
                                    f"{self.restart_tol!r}")
        set_(self, "restart_tol", float(self.restart_tol))
        checks.choice(self.init, "init", INITS)
        checks.choice(self.bounds_mode, "bounds_mode", BOUNDS_MODES)
        if self.velocity_clamp is not None:
            if not (checks.is_real(self.velocity_clamp) and math.isfinite(self.velocity_clamp)
                    and self.velocity_clamp > 0):
                raise InvalidInputError(f"velocity_clamp must be None or a finite number > 0 (a fraction of "
                                        f"hi - lo); got {self.velocity_clamp!r}")
            set_(self, "velocity_clamp", float(self.velocity_clamp))
        if self.callback is not None and not callable(self.callback):
            raise InvalidInputError(f"callback must be None or callable as callback(state) -> bool; got "
                                    f"{type(self.callback).__name__}")
        if self.x0 is not None:
            x0 = np.array(self.x0, dtype=float)  # a copy: later changes to the caller's array do not leak in
            x0.flags.writeable = False
            set_(self, "x0", x0)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_options(cls, options: Mapping[str, Any], *, what: str = "optimizer option") -> SolverOptions:
        """Build from a mapping of option names, refusing an unknown name with the valid ones listed."""
        for name in options:
            if name not in cls.names():
                raise UnknownChoiceError(what, name, cls.names())
        return cls(**options)

    def replace(self, **changes: Any) -> SolverOptions:
        """A copy with some options changed (checked again); another ``method`` without ``params``
        takes that method's default parameters."""
        if changes.get("method", self.method) != self.method and "params" not in changes:
            changes["params"] = None
        return dataclasses.replace(self, **changes)

"""Generic, vectorised, robot-free population optimisers over a box.

``minimize(fun, bounds, method=...)`` minimises a batch objective ``fun(X) -> f`` (``X`` of shape
``(M, N)``, ``f`` of shape ``(M,)``) with one of :data:`METHODS`:

* ``"de"``: differential evolution (Warnakulasooriya & Ponnambalam, sect. 4);
* ``"pso-w"`` / ``"pso-c"``: inertia-weight / constriction particle swarm;
* ``"qpso-w"`` / ``"qpso-c"``: the same hybridised with quadratic approximation (Deep & Bansal 2009).

All share iterated local search (restarts), elite preservation, bounds handling, a repair hook and
target/max-iteration stopping. :class:`Solver` exposes the same run one generation at a time.
"""

from .base import IterState, OptimizeResult, parse_bounds
from .de import DEParams
from .options import SolverOptions
from .params import METHODS, PARAM_TYPES, PRESETS, resolve_params
from .pso import PSOCParams, PSOWParams
from .qa import QPSOCParams, QPSOWParams
from .solver import Solver, minimize

# The operators (de_mutation, qa_points, ...) stay in their modules: armswarm.optim.de, .pso, .qa.
__all__ = [
    "METHODS", "PARAM_TYPES", "PRESETS", "DEParams", "IterState", "OptimizeResult", "PSOCParams", "PSOWParams",
    "QPSOCParams", "QPSOWParams", "Solver", "SolverOptions", "minimize", "parse_bounds", "resolve_params",
]

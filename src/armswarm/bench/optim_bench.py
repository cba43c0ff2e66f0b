"""Benchmarks of :mod:`armswarm.optim`: optimiser overhead per iteration, and a side-by-side with scipy.

Run ``python -m armswarm.bench.optim_bench`` (scipy needed for the second part only). It prints
Markdown tables and :func:`main` returns their rows as dicts.

* :func:`overhead`: microseconds per iteration spent in the optimiser itself (objective excluded:
  the time of calling the objective on an array of the same shape is measured separately and
  subtracted), for every method at ``S = 60``, ``N = 7``, median over repeats. The objective returns
  random costs, so the swarm never collapses (no degenerate or subnormal arithmetic) and every
  generation looks like an exploring one.
* :func:`versus_scipy`: objective evaluations and wall time until the best cost first reaches a
  target on the 7-D shifted sphere and Rosenbrock functions, for every method and for
  ``scipy.optimize.differential_evolution(vectorized=True, updating="deferred")``; medians over
  seeds, all measured in the same process.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from armswarm import tables
from armswarm.optim import METHODS, Solver, minimize

__all__ = ["CONFIGS", "SCIPY_CONFIGS", "main", "markdown_table", "overhead", "rosenbrock", "shifted_sphere",
           "versus_scipy"]

DIM = 7
BOUNDS = [(-5.0, 5.0)] * DIM
SHIFT = np.linspace(-2.0, 2.5, DIM)  # minimum of the shifted sphere, inside the box


def shifted_sphere(X: np.ndarray) -> np.ndarray:
    """``sum((x - SHIFT)^2)`` per row of ``X`` ``(M, 7)``; minimum 0 at ``SHIFT``."""
    d = X - SHIFT
    return np.einsum("ij,ij->i", d, d)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    """Rosenbrock function per row of ``X`` ``(M, N)``; minimum 0 at ``(1, ..., 1)``."""
    a = X[:, :-1]
    return (100.0 * (X[:, 1:] - a * a) ** 2 + (1.0 - a) ** 2).sum(axis=1)


def overhead(methods: Sequence[str] = METHODS, pop_size: int = 60, dim: int = DIM, n_iter: int = 1000,
             repeats: int = 9, **options: Any) -> list[dict[str, Any]]:
    """Median optimiser overhead in microseconds per iteration, one row per method.

    ``options`` go to :class:`~armswarm.optim.Solver` (defaults: elites, restarts, clamp all on;
    the occasional restart is included in the average). Each repeat builds a fresh solver per
    method, times ``n_iter`` steps, and subtracts the time of ``n_iter`` objective calls on an
    array of the shape the solver evaluates. The methods take turns within each repeat, so that a
    slow spell of the machine falls on all of them alike.
    """
    bounds = [(-5.0, 5.0)] * dim
    n_elites = options.get("n_elites", 5)
    per_iter: dict[str, list[float]] = {method: [] for method in methods}
    for rep in range(repeats):
        for method in methods:
            cost_rng = np.random.default_rng(1000 + rep)

            def fun(X: np.ndarray, _r: np.random.Generator = cost_rng) -> np.ndarray:
                return _r.random(X.shape[0])

            solver = Solver(fun, bounds, method, seed=rep, pop_size=pop_size, **options)
            t0 = time.perf_counter()
            for _ in range(n_iter):
                solver.step()
            t_total = time.perf_counter() - t0
            Xe = np.zeros((pop_size - (0 if method == "de" else n_elites), dim))  # rows evaluated per step
            t0 = time.perf_counter()
            for _ in range(n_iter):
                fun(Xe)
            t_fun = time.perf_counter() - t0
            per_iter[method].append((t_total - t_fun) / n_iter * 1e6)
    return [{"method": method, "S": pop_size, "N": dim, "us_per_iter": statistics.median(times),
             "us_per_iter_min": min(times)} for method, times in per_iter.items()]


class _Counted:
    """Wraps a row-batch objective; counts rows evaluated and records when the target was first met."""

    def __init__(self, fun: Callable[[np.ndarray], np.ndarray], target: float, transpose: bool):
        self.fun, self.target, self.transpose = fun, target, transpose
        self.n_evals = 0
        self.evals_at_target: int | None = None
        self.time_at_target: float | None = None
        self.t0 = time.perf_counter()

    def __call__(self, X: np.ndarray) -> np.ndarray:
        Xr = X.T if self.transpose else X  # scipy's vectorized fun gets X of shape (N, S)
        f = self.fun(Xr)
        if self.evals_at_target is None:
            hit = np.flatnonzero(f <= self.target)
            if hit.size:
                self.evals_at_target = self.n_evals + int(hit[0]) + 1
                self.time_at_target = time.perf_counter() - self.t0
        self.n_evals += Xr.shape[0]
        return f


def _scipy_run(fun: Callable, target: float, seed: int, pop_size: int, max_iter: int,
               **de_options: Any) -> _Counted:
    import inspect

    from scipy.optimize import differential_evolution  # benchmark peer only

    counted = _Counted(fun, target, transpose=True)
    init = np.random.default_rng(seed).uniform(-5.0, 5.0, (pop_size, DIM))
    seed_kw = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"

    def stop(intermediate_result: Any) -> bool:
        return counted.evals_at_target is not None

    differential_evolution(counted, BOUNDS, maxiter=max_iter, init=init, tol=0.0, atol=0.0, polish=False,
                           vectorized=True, updating="deferred", callback=stop, **{seed_kw: seed},
                           **de_options)
    return counted


#: Configurations compared by :func:`versus_scipy`: label -> minimize() keywords. The first five
#: are the defaults (paper presets, restarts after 50 stalls, 5 elites); the last three use
#: textbook parameters for smooth valleys.
CONFIGS: dict[str, dict[str, Any]] = {
    **{m: {"method": m} for m in METHODS},
    "de, restart_after=None": {"method": "de", "restart_after": None},
    "pso-c, c1=c2=2.05": {"method": "pso-c", "params": {"c1": 2.05, "c2": 2.05}},
    "qpso-w, w=0.7298, c1=c2=1.49445": {
        "method": "qpso-w", "params": {"c1": 1.49445, "c2": 1.49445, "w_start": 0.7298, "w_end": 0.7298}},
}

#: scipy configurations: label -> differential_evolution() keywords.
SCIPY_CONFIGS: dict[str, dict[str, Any]] = {
    "scipy DE (defaults: best1bin, F=0.5-1, CR=0.7)": {},
    "scipy DE (rand1bin, F=0.7, CR=0.5)": {"strategy": "rand1bin", "mutation": 0.7, "recombination": 0.5},
}


def versus_scipy(seeds: Sequence[int] = range(7), pop_size: int = 60, max_iter: int = 3000,
                 problems: dict[str, tuple[Callable, float]] | None = None,
                 configs: dict[str, dict[str, Any]] | None = None,
                 scipy_configs: dict[str, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Evaluations and milliseconds until the best cost is ``<= target`` (medians over seeds that got there).

    ``problems`` maps a name to ``(fun, target)``; default: the 7-D shifted sphere to 1e-8 and the
    7-D Rosenbrock to 1e-4. ``configs`` / ``scipy_configs`` default to :data:`CONFIGS` /
    :data:`SCIPY_CONFIGS`. Every run gets at most ``max_iter`` generations of ``pop_size``
    members; scipy runs start from a same-sized uniform population, polishing off, and stop
    through their callback once the target is met. Evaluations are counted up to the first row
    that met the target, the time from the start of the run to that evaluation.
    """
    problems = problems or {"sphere-7": (shifted_sphere, 1e-8), "rosenbrock-7": (rosenbrock, 1e-4)}
    configs = CONFIGS if configs is None else configs
    scipy_configs = SCIPY_CONFIGS if scipy_configs is None else scipy_configs
    rows = []
    for pname, (fun, target) in problems.items():
        runs: dict[str, list[tuple[int | None, float | None]]] = {}
        for seed in seeds:
            for label, kw in configs.items():
                counted = _Counted(fun, target, transpose=False)
                kw = dict(kw)
                method = kw.pop("method")
                minimize(counted, BOUNDS, method, seed=seed, pop_size=pop_size, max_iter=max_iter,
                         target=target, **kw)
                runs.setdefault(label, []).append((counted.evals_at_target, counted.time_at_target))
            for label, opts in scipy_configs.items():
                c = _scipy_run(fun, target, seed, pop_size, max_iter, **opts)
                runs.setdefault(label, []).append((c.evals_at_target, c.time_at_target))
        for label, results in runs.items():
            ok = [(e, t) for e, t in results if e is not None]
            rows.append({
                "problem": pname, "target": target, "optimizer": label,
                "reached": f"{len(ok)}/{len(results)}",
                "median_evals": statistics.median(e for e, _ in ok) if ok else None,
                "median_ms": 1e3 * statistics.median(t for _, t in ok) if ok else None,
            })
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table (columns in the order of the first row's keys)."""
    if not rows:
        return ""
    cols = list(rows[0])

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            if abs(v) < 1e-2 or abs(v) >= 1e6:
                return f"{v:.4g}"
            return f"{v:.0f}" if abs(v) >= 1000 else f"{v:.1f}"
        return str(v)

    return tables.markdown_table(cols, ([fmt(r[c]) for c in cols] for r in rows), left=len(cols))


def main() -> dict[str, list[dict[str, Any]]]:
    """Run both benchmarks, print them as Markdown tables, return the rows."""
    out = {"overhead": overhead()}
    print("## Optimiser overhead per iteration (S=60, N=7, objective excluded)\n")
    print(markdown_table(out["overhead"]) + "\n")
    out["versus_scipy"] = versus_scipy()
    print("## Evaluations and time to target, 7-D (medians over seeds that reached it)\n")
    print(markdown_table(out["versus_scipy"]))
    return out


if __name__ == "__main__":
    main()

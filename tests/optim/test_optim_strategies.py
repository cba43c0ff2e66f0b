"""Shared strategies, observed from outside: restarts, elites, repair, NaN handling, stopping, init."""

import dataclasses

import numpy as np
import pytest

from armswarm.errors import InvalidInputError, UnknownChoiceError
from armswarm.optim import (
    METHODS,
    DEParams,
    PSOCParams,
    PSOWParams,
    Solver,
    minimize,
)
from armswarm.optim.base import latin_hypercube

BOUNDS = [(-5.0, 5.0)] * 4


def sphere(X):
    return (X**2).sum(axis=1)


def record(states):
    def cb(state):
        states.append(state)
        return False

    return cb


@pytest.mark.parametrize("method", METHODS)
def test_restart_after_exactly_the_stated_stall_keeps_the_best(method):
    states = []
    res = minimize(lambda X: np.zeros(len(X)), BOUNDS, method, seed=0, max_iter=35, restart_after=10,
                   callback=record(states))
    restarts = [s.iteration for s in states if s.restarted]
    assert restarts == [11, 22, 33]  # 10 non-improving iterations, then a restart iteration
    assert res.n_restarts == 3
    x_best = states[0].x_best
    for t in restarts:
        before, after = states[t - 1], states[t]
        np.testing.assert_array_equal(after.x_best, x_best)
        np.testing.assert_array_equal(after.X[0], x_best)  # the best is kept
        assert not np.isin(after.X[1:], before.X).any()  # everything else is new
        assert after.stall == 0
    assert [s.stall for s in states[1:12]] == list(range(1, 11)) + [0]


def test_no_restart_when_disabled():
    states = []
    res = minimize(lambda X: np.zeros(len(X)), BOUNDS, "pso-c", seed=0, max_iter=60, restart_after=None,
                   callback=record(states))
    assert res.n_restarts == 0 and not any(s.restarted for s in states)


def test_restart_tol_counts_tiny_improvements_as_stall():
    # the best improves by a factor (1 - 1e-9) every time: a strict stall count never triggers
    calls = []

    def slowly_better(X):
        calls.append(1)
        return np.full(len(X), 1.0 - 1e-9 * len(calls))

    plain = minimize(slowly_better, BOUNDS, "pso-w", seed=0, max_iter=30, restart_after=5, n_elites=0)
    calls.clear()
    tol = minimize(slowly_better, BOUNDS, "pso-w", seed=0, max_iter=30, restart_after=5, n_elites=0,
                   restart_tol=1e-6)
    assert plain.n_restarts == 0 and tol.n_restarts > 0


@pytest.mark.parametrize("method", METHODS)
def test_elites_survive_into_the_next_generation(method):
    k = 5
    states = []
    minimize(sphere, BOUNDS, method, seed=1, max_iter=40, n_elites=k, restart_after=None,
             callback=record(states))
    for prev, cur in zip(states, states[1:]):
        elites = prev.X[np.argsort(prev.f, kind="stable")[:k]]
        for e in elites:
            rows = np.flatnonzero((cur.X == e).all(axis=1))
            assert rows.size >= 1, (cur.iteration, e)
            # it came with its cost
            assert np.isin(cur.f[rows], prev.f[(prev.X == e).all(axis=1)]).all()


def test_without_elites_the_swarm_moves_on():
    states = []
    minimize(sphere, BOUNDS, "pso-w", seed=1, max_iter=20, n_elites=0, restart_after=None,
             callback=record(states))
    lost = 0
    for prev, cur in zip(states, states[1:]):
        best = prev.X[np.argmin(prev.f)]
        lost += not (cur.X == best).all(axis=1).any()
    assert lost > 10


@pytest.mark.parametrize("method", METHODS)
def test_repair_is_applied_to_every_evaluated_point(method):
    grid = 0.25
    seen = []

    def fun(X):
        seen.append(X.copy())
        return sphere(X - 0.3)

    def snap(X, rng):
        assert isinstance(rng, np.random.Generator)
        return np.round(X / grid) * grid

    res = minimize(fun, [(-2.0, 2.0)] * 3, method, seed=2, max_iter=30, repair=snap, restart_after=5)
    allX = np.concatenate(seen)
    assert len(seen) > 30
    np.testing.assert_array_equal(allX, np.round(allX / grid) * grid)
    np.testing.assert_array_equal(res.x, np.round(res.x / grid) * grid)
    np.testing.assert_allclose(res.x, 0.25)  # the grid point nearest to 0.3


def test_repair_must_keep_the_shape():
    with pytest.raises(InvalidInputError, match="repair must return an array of the shape"):
        minimize(sphere, BOUNDS, "de", repair=lambda X, rng: X[:-1])


@pytest.mark.parametrize("method", METHODS)
def test_nan_costs_never_become_the_best(method):
    def fun(X):
        f = sphere(X) - 1.0
        f[X[:, 0] < 1.0] = np.nan  # where the true minimum lies
        return f

    states = []
    res = minimize(fun, BOUNDS, method, seed=3, max_iter=60, callback=record(states))
    assert np.isfinite(res.fun) and res.x[0] >= 1.0
    assert res.fun == pytest.approx(fun(res.x[None])[0])
    assert not np.isnan(res.history).any() and not np.isnan(res.population_fun).any()
    for s in states:
        assert not np.isnan(s.f).any()
        assert s.x_best[0] >= 1.0 or not np.isfinite(s.f_best)


def test_all_nan_objective_runs_and_reports_inf():
    res = minimize(lambda X: np.full(len(X), np.nan), BOUNDS, "qpso-c", seed=0, max_iter=20)
    assert res.fun == np.inf and res.x.shape == (4,) and np.isinf(res.history).all()


@pytest.mark.parametrize("method", METHODS)
def test_target_stops_at_the_first_iteration_reaching_it(method):
    target = 1e-4
    res = minimize(sphere, BOUNDS, method, seed=4, max_iter=500, target=target)
    assert res.success and "target" in res.message
    assert len(res.history) == res.n_iter + 1
    assert res.history[res.n_iter] <= target < res.history[res.n_iter - 1]
    assert res.fun == res.history[-1] <= target
    # the same run without a target passes the same iterations
    full = minimize(sphere, BOUNDS, method, seed=4, max_iter=res.n_iter + 10)
    np.testing.assert_array_equal(full.history[: res.n_iter + 1], res.history)


def test_target_met_by_the_initial_population():
    res = minimize(sphere, BOUNDS, "de", seed=0, pop_size=20, target=1e9)
    assert res.success and res.n_iter == 0 and len(res.history) == 1 and res.n_evals == 20


def test_target_not_reached_and_no_target():
    res = minimize(sphere, BOUNDS, "pso-w", seed=0, max_iter=5, target=-1.0)
    assert not res.success and res.n_iter == 5 and len(res.history) == 6
    res = minimize(sphere, BOUNDS, "pso-w", seed=0, max_iter=5)
    assert res.success and res.n_iter == 5
    assert (np.diff(res.history) <= 0).all()


def test_callback_can_stop_the_run():
    res = minimize(sphere, BOUNDS, "pso-c", seed=0, max_iter=100, callback=lambda s: s.iteration == 7)
    assert not res.success and res.n_iter == 7 and "callback" in res.message


def test_n_evals_counts_rows_passed_to_fun():
    rows = []
    res = minimize(lambda X: rows.append(len(X)) or np.zeros(len(X)), BOUNDS, "qpso-w", seed=0, max_iter=80,
                   restart_after=7)
    assert res.n_evals == sum(rows) and res.n_restarts > 0


def test_x0_rows_are_in_the_initial_population():
    x0 = np.array([[1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 0.0, 0.0]])
    states = []
    res = minimize(sphere, BOUNDS, "pso-c", seed=0, max_iter=0, x0=x0, callback=record(states))
    np.testing.assert_array_equal(states[0].X[:2], x0)
    np.testing.assert_array_equal(res.x, x0[1])  # the optimum itself
    res = minimize(sphere, BOUNDS, "de", seed=0, max_iter=0, x0=x0[0])
    assert res.fun <= 30.0


def test_latin_hypercube_has_one_point_per_stratum():
    rng = np.random.default_rng(0)
    P = latin_hypercube(rng, 25, 6)
    assert P.shape == (25, 6) and P.min() >= 0 and P.max() < 1
    for j in range(6):
        np.testing.assert_array_equal(np.sort(np.floor(P[:, j] * 25)), np.arange(25))
    states = []
    minimize(sphere, [(-1, 1), (10, 20)], "pso-w", seed=0, pop_size=30, max_iter=0, init="lhs",
             callback=record(states))
    X = states[0].X
    np.testing.assert_array_equal(np.sort(np.floor((X[:, 0] + 1) / 2 * 30)), np.arange(30))
    np.testing.assert_array_equal(np.sort(np.floor((X[:, 1] - 10) / 10 * 30)), np.arange(30))


def test_params_presets_instances_and_overrides():
    assert minimize(sphere, BOUNDS, "pso-c", max_iter=1).params == PSOCParams(2.4, 3.2)
    assert minimize(sphere, BOUNDS, "pso-c", max_iter=1, params="chyan2012").params == PSOCParams(5.8, 2.8)
    assert minimize(sphere, BOUNDS, "pso-w", max_iter=1, params="chyan2012").params == PSOWParams(0.7, 1.0)
    assert minimize(sphere, BOUNDS, "de", max_iter=1, params="chyan2012").params == DEParams()
    p = minimize(sphere, BOUNDS, "pso-w", max_iter=1, params={"c1": 2.0}).params
    assert p == PSOWParams(c1=2.0)
    assert minimize(sphere, BOUNDS, "de", max_iter=1, params=DEParams(mf=0.5)).params.mf == 0.5
    with pytest.raises(UnknownChoiceError, match="c1, c2, w_start, w_end, w_iters") as err:
        minimize(sphere, BOUNDS, "pso-w", params={"chi": 1.0})
    assert err.value.value == "chi"
    with pytest.raises(UnknownChoiceError, match="seed, chyan2012"):
        minimize(sphere, BOUNDS, "pso-w", params="nope")
    with pytest.raises(InvalidInputError, match="PSOWParams"):
        minimize(sphere, BOUNDS, "pso-w", params=PSOCParams())


def test_result_and_state_are_read_only():
    res = minimize(sphere, BOUNDS, "de", seed=0, max_iter=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.fun = 0.0
    solver = Solver(sphere, BOUNDS, "pso-w", seed=0)
    state = solver.state
    assert state.iteration == 0 and state.X.shape == (60, 4) and state.f.shape == (60,)
    with pytest.raises(ValueError):
        state.X[0, 0] = 1.0
    solver.step()
    assert solver.state.iteration == 1 and solver.iteration == 1
    assert state.iteration == 0  # an old state is not changed by later steps
    assert [s.iteration for s in solver.iterate(4)] == [1, 2, 3, 4]

"""The optimiser's fast paths against plain formulas: 32-bit uniform blocks, the solver's QA step,
exact reflection of inside points, evaluate's output buffer, and no floating-point warnings."""

import numpy as np
import pytest

from armswarm.optim import METHODS, Solver, minimize
from armswarm.optim.base import BoxBounds, evaluate, uniform_block
from armswarm.optim.qa import qa_points, qa_vertex


def _copy(rng: np.random.Generator) -> np.random.Generator:
    twin = np.random.Generator(type(rng.bit_generator)())
    twin.bit_generator.state = rng.bit_generator.state
    return twin


@pytest.mark.parametrize("bits", [np.random.PCG64, np.random.PCG64DXSM, np.random.Philox, np.random.SFC64])
@pytest.mark.parametrize("shape, scale", [((7,), 1.0), ((3, 5), 3.0),  # odd counts: half a last word
                                          ((2, 3, 4), np.array([2.0, 0.5])[:, None, None])])
def test_uniform_block_is_the_raw_words_low_half_first(bits, shape, scale):
    rng = np.random.Generator(bits(4))
    twin = _copy(rng)
    got = uniform_block(rng, shape, scale)
    n = int(np.prod(shape))
    words = twin.bit_generator.random_raw((n + 1) // 2)
    halves = np.stack([words & 0xFFFFFFFF, words >> 32], axis=-1).ravel()[:n]  # little-endian order
    # one rounding of the same exact product either way: equal to the last bit
    np.testing.assert_array_equal(got, (halves * 2.0**-32).reshape(shape) * scale)
    # the generator moved on by exactly those words
    np.testing.assert_array_equal(rng.bit_generator.random_raw(4), twin.bit_generator.random_raw(4))


def test_uniform_block_is_uniform_in_unit_interval():
    u = uniform_block(np.random.default_rng(0), (200_000,))
    assert u.min() >= 0.0 and u.max() < 1.0
    assert np.all(u * 2.0**32 == np.floor(u * 2.0**32))  # 32-bit resolution
    counts, _ = np.histogram(u, bins=20, range=(0.0, 1.0))
    expected = u.size / 20
    chi2 = ((counts - expected) ** 2 / expected).sum()
    assert chi2 < 43.8  # 19 degrees of freedom, p = 0.001
    assert abs(u.mean() - 0.5) < 4 * (1 / 12 / u.size) ** 0.5


def test_uniform_block_uses_generator_random_for_32_bit_bit_generators():
    rng = np.random.Generator(np.random.MT19937(3))  # its raw outputs are 32-bit words
    twin = _copy(rng)
    np.testing.assert_array_equal(uniform_block(rng, (4, 6), 2.0), 2.0 * twin.random((4, 6)))


def _guarded_qa(g, fg, R, fR, r, width):
    """The paper's formula (qa_vertex) with the documented guard, written out independently."""
    with np.errstate(all="ignore"):
        vertex = qa_vertex(g, fg, R[0], fR[0][:, None], R[1], fR[1][:, None])
        ok = np.isfinite(vertex) & (np.abs(vertex - g) < width)
    return np.where(ok, vertex, g + r * (R[0] - g)), ok


@pytest.mark.parametrize("method", ["qpso-w", "qpso-c"])
def test_the_solvers_qa_rows_are_the_guarded_paper_formula(method):
    rng = np.random.default_rng(1)
    centre = rng.uniform(-1, 1, 6)

    def quadratic(X):
        return ((X - centre) ** 2 * np.arange(1, 7)).sum(axis=1)

    fell_back = accepted = 0
    for seed in range(20):
        s = Solver(quadratic, [(-3, 3)] * 6, method, seed=seed, pop_size=30)
        for _ in range(seed % 7):
            s.step()
        eng = s._engine
        q = eng.n_special
        assert q == round(0.3 * 30)
        eng.refill(np.random.default_rng(seed), 1)  # a fresh block of one generation, b = 0
        g, fg, ig = eng.G[0].copy(), eng.fg, int(eng.ig)
        P, fP, r = eng.P.copy(), eng.fP.copy(), eng._r[0].copy()
        eng._special_points(0)
        J = eng._J_rows % s._size
        assert J.shape == (2, q) and (J[0] != J[1]).all() and (J != ig).all()
        np.testing.assert_array_equal(eng._J_costs % s._size, np.repeat(J[::-1, :, None], 6, axis=2))
        want, vertex_ok = _guarded_qa(g, fg, P[J], fP[J], r, s._box.width)
        np.testing.assert_allclose(eng._inject[s._k:], want, rtol=1e-9, atol=1e-12)
        accepted += vertex_ok.sum()
        fell_back += (~vertex_ok).sum()
    assert accepted > 0 and fell_back > 0  # both branches of the guard were compared


@pytest.mark.parametrize("method", METHODS)
def test_no_floating_point_warning_with_finite_or_infinite_or_huge_costs(method):
    def rosen(X):
        return (100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2).sum(axis=1)

    def half_infinite(X):  # +inf outside a ball: partners' costs can be infinite
        return np.where((X**2).sum(axis=1) < 9.0, rosen(X), np.inf)

    def huge(X):  # products of cost differences would overflow without the guard's errstate
        return 1e303 * (1.0 + rosen(X))

    with np.errstate(divide="raise", over="raise", invalid="raise"):
        for fun in (rosen, half_infinite, huge):
            res = minimize(fun, [(-3, 3)] * 5, method, seed=0, max_iter=60, restart_after=15)
            assert res.n_iter == 60 and res.fun <= res.history[0]


@pytest.mark.parametrize("method", METHODS)
def test_the_best_point_has_the_best_cost(method):
    def terraced(X):  # plateaus: the best stalls, so the run restarts several times
        return np.round(((X - 0.3) ** 2).sum(axis=1), 1)

    res = minimize(terraced, [(-2, 2)] * 4, method, seed=3, max_iter=60, restart_after=4)
    assert res.n_restarts >= 2
    assert terraced(res.x[None])[0] == res.fun
    assert res.fun == res.history[-1] == min(res.history)


def test_qa_with_costs_near_float_max_finds_the_vertex():
    # den = -1.2e308 is finite but 2 den is not: the step must still be the vertex, which the
    # same parabola with costs scaled by 1e-307 (the vertex does not depend on the scale) gives
    got = qa_points(np.array([2.0]), 0.0, np.array([[[3.0]], [[1.0]]]), np.array([[8e307], [4e307]]),
                    np.full((1, 1), 0.5), np.array([4.0]))
    assert got[0, 0] == pytest.approx(qa_vertex(2.0, 0.0, 3.0, 8.0, 1.0, 4.0), abs=1e-12)
    assert got[0, 0] == pytest.approx(2.0 - 1.0 / 6.0, abs=1e-12)


def test_reflect_returns_inside_points_exactly():
    lo, hi = np.full(3, -5.0), np.full(3, 5.0)
    X = np.array([[0.1, 0.7, -4.3], [4.9, -0.3, 3.3]])
    assert not np.array_equal((X - lo) + lo, X)  # the naive fold would move these by an ulp
    box = BoxBounds(lo, hi, 2, "reflect")
    V = np.ones_like(X)
    np.testing.assert_array_equal(box.apply(X.copy(), V), X)
    np.testing.assert_array_equal(V, 1.0)  # nothing mirrored
    out = box.apply(np.array([[5.5, 0.1, -6.0]]))
    np.testing.assert_allclose(out, [[4.5, 0.1, -4.0]], atol=1e-12)
    assert out[0, 1] == 0.1


def test_evaluate_writes_into_out_and_never_into_funs_array():
    returned = np.array([1.0, np.nan, 3.0])
    out = np.zeros(3)
    assert evaluate(lambda X: returned, np.zeros((3, 2)), out=out) is out
    np.testing.assert_array_equal(out, [1.0, np.inf, 3.0])
    f = evaluate(lambda X: returned, np.zeros((3, 2)))
    assert f is not returned and np.isnan(returned[1])  # fun's own array is left as it was

"""The building blocks against hand computations: chi, inertia weight, QA vertex, DE operators."""

import math

import numpy as np
import pytest

from armswarm.errors import InvalidInputError
from armswarm.optim import PSOCParams, QPSOCParams, minimize
from armswarm.optim.de import de_crossover, de_crossover_mask, de_donor_indices, de_mutation, de_select
from armswarm.optim.pso import constriction_factor, inertia_weight
from armswarm.optim.qa import qa_partner_indices, qa_points, qa_vertex


def test_constriction_factor_matches_closed_form():
    c1, c2 = 2.4, 3.2
    phi = c1 + c2
    closed = 2.0 / abs(2.0 - phi - math.sqrt(phi**2 - 4.0 * phi))
    assert constriction_factor(c1, c2) == pytest.approx(closed, abs=1e-12)
    assert constriction_factor(c1, c2) == pytest.approx(0.3033, abs=1e-4)
    assert PSOCParams().chi == pytest.approx(0.3033, abs=1e-4)
    assert constriction_factor(2.05, 2.05) == pytest.approx(0.72984, abs=1e-5)  # Clerc's classic value


@pytest.mark.parametrize("c1, c2", [(2.0, 2.0), (1.0, 1.5), (0.0, 0.0)])
def test_constriction_refuses_phi_at_most_4(c1, c2):
    with pytest.raises(InvalidInputError, match="phi = c1 \\+ c2 > 4"):
        constriction_factor(c1, c2)
    with pytest.raises(InvalidInputError, match="phi"):
        PSOCParams(c1=c1, c2=c2)
    with pytest.raises(InvalidInputError, match="phi"):
        QPSOCParams(c1=c1, c2=c2)
    for method in ("pso-c", "qpso-c"):
        with pytest.raises(InvalidInputError, match="phi"):
            minimize(lambda X: X[:, 0], [(0, 1)] * 2, method, params={"c1": c1, "c2": c2})


def test_inertia_weight_schedule():
    assert inertia_weight(1, 0.9, 0.4, 100) == pytest.approx(0.9)
    assert inertia_weight(51, 0.9, 0.4, 100) == pytest.approx(0.65)
    assert inertia_weight(101, 0.9, 0.4, 100) == pytest.approx(0.4)
    assert inertia_weight(1000, 0.9, 0.4, 100) == pytest.approx(0.4)


def test_qa_lands_on_the_vertex_of_a_1d_parabola():
    rng = np.random.default_rng(0)
    a, m, c = 3.0, 0.37, -2.0
    for _ in range(50):
        x = rng.uniform(-5, 5, 3)
        fx = a * (x - m) ** 2 + c
        assert qa_vertex(x[0], fx[0], x[1], fx[1], x[2], fx[2]) == pytest.approx(m, abs=1e-9)
        out = qa_points(np.array([x[0]]), fx[0], x[1:].reshape(2, 1, 1), fx[1:].reshape(2, 1),
                        np.zeros((1, 1)), np.array([10.0]))
        assert out.shape == (1, 1)
        assert out[0, 0] == pytest.approx(m, abs=1e-9)


def test_qa_points_agree_with_the_literal_formula():
    rng = np.random.default_rng(1)
    q, n = 6, 4
    r1, R = rng.normal(size=n), rng.normal(size=(2, q, n))
    f1, fR = 0.1, rng.uniform(0.5, 2.0, (2, q))
    want = qa_vertex(r1, f1, R[0], fR[0][:, None], R[1], fR[1][:, None])
    got = qa_points(r1, f1, R, fR, rng.random((q, n)), np.full(n, 1e9))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_qa_on_a_quadratic_moving_one_coordinate_finds_its_minimiser():
    # three points equal except in coordinate 2 of a separable quadratic: that coordinate lands on
    # its minimiser, the others have a zero denominator and stay at r1 (fallback r1 + r*0)
    m = np.array([0.5, -1.0, 2.0])
    f = lambda x: ((x - m) ** 2 * np.array([1.0, 2.0, 3.0])).sum(-1)  # noqa: E731
    r1 = np.array([0.0, 0.0, 1.0])
    R = np.array([[[0.0, 0.0, 4.0]], [[0.0, 0.0, -3.0]]])
    out = qa_points(r1, f(r1), R, f(R), np.full((1, 3), 0.5), np.full(3, 10.0))
    np.testing.assert_allclose(out[0], [0.0, 0.0, 2.0], atol=1e-12)


def test_qa_guard_falls_back_between_r1_and_r2():
    r1 = np.zeros(2)
    R = np.array([[[1.0, 2.0]], [[2.0, 4.0]]])
    r = np.full((1, 2), 0.25)
    width = np.full(2, 10.0)
    # collinear costs (f linear along the line): zero denominator
    out = qa_points(r1, 0.0, R, np.array([[1.0], [2.0]]), r.copy(), width)
    np.testing.assert_allclose(out[0], 0.25 * R[0, 0])
    # a non-finite cost
    with np.errstate(all="raise"):  # the guard itself must not warn or raise
        out = qa_points(r1, 0.0, R, np.array([[np.inf], [2.0]]), r.copy(), width)
    np.testing.assert_allclose(out[0], 0.25 * R[0, 0])
    # a vertex farther than the box width away
    out = qa_points(r1, 0.0, R, np.array([[1.0], [2.0 + 1e-9]]), r.copy(), width)
    np.testing.assert_allclose(out[0], 0.25 * R[0, 0])


def test_qa_partners_are_distinct_and_not_the_global_best():
    rng = np.random.default_rng(2)
    for size in (3, 4, 10, 60):
        for ig in {0, size // 2, size - 1}:
            J = qa_partner_indices(rng.random((5000, 2)), ig, size)
            assert J.min() >= 0 and J.max() < size
            assert (J[:, 0] != J[:, 1]).all()
            assert (J != ig).all()
            assert len(np.unique(J)) == size - 1  # every other particle can be picked


def test_de_crossover_takes_donor_where_k_at_least_cf():
    target = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    donor = -target
    K = np.array([[0.5, 0.49, 0.9, 0.0], [0.51, 1.0 - 1e-12, 0.5 - 1e-12, 0.2]])
    trial = de_crossover(target, donor, de_crossover_mask(K, 0.5))
    expected = np.array([[-1.0, 2.0, -3.0, 4.0], [-5.0, -6.0, 7.0, 8.0]])  # K >= CF -> donor
    np.testing.assert_array_equal(trial, expected)
    assert de_crossover_mask(K, 0.0).all()  # CF = 0: all donor
    assert not de_crossover_mask(K, 1.0).any()  # K < 1 always: all target


def test_de_donors_distinct_and_not_the_target():
    rng = np.random.default_rng(3)
    for S in (4, 5, 60):
        u = rng.random((2000, S, 3))
        idx = de_donor_indices(u)
        assert idx.shape == (2000, S, 3)
        assert idx.min() >= 0 and idx.max() < S
        target = np.arange(S)[None, :, None]
        assert (idx != target).all()
        assert (idx[..., 0] != idx[..., 1]).all()
        assert (idx[..., 0] != idx[..., 2]).all()
        assert (idx[..., 1] != idx[..., 2]).all()
        # roughly uniform over the S-1 other members, for each of r1, r2, r3
        for j in range(3):
            counts = np.bincount(idx[:, 0, j], minlength=S)
            assert counts[0] == 0
            expected = 2000 / (S - 1)
            assert np.abs(counts[1:] - expected).max() < 6 * np.sqrt(expected)


def test_de_mutation_formula():
    X = np.arange(12.0).reshape(4, 3) ** 2
    donors = np.array([[1, 2, 3, 0], [2, 3, 0, 1], [3, 0, 1, 2]])  # rows r1, r2, r3 per target
    M = de_mutation(X, donors, 0.7)
    expected = X[donors[0]] + 0.7 * (X[donors[1]] - X[donors[2]])
    np.testing.assert_allclose(M, expected)


def test_de_selection_keeps_ties_as_the_trial():
    X, T = np.zeros((3, 2)), np.ones((3, 2))
    Xn, fn, taken = de_select(X, np.array([1.0, 1.0, 1.0]), T, np.array([0.5, 1.0, 2.0]))
    np.testing.assert_array_equal(taken, [True, True, False])
    np.testing.assert_array_equal(Xn, [[1, 1], [1, 1], [0, 0]])
    np.testing.assert_array_equal(fn, [0.5, 1.0, 1.0])


def test_de_best_base_starts_every_donor_from_the_best_member():
    from armswarm.optim.de import de_mutation

    X = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 4.0], [3.0, 9.0]])
    donors = np.array([[1, 2, 3, 0], [2, 3, 0, 1], [3, 0, 1, 2]])  # (3, S): r1, r2, r3 per target
    rand = de_mutation(X, donors, 0.5)
    best = de_mutation(X, donors, 0.5, base=2)
    np.testing.assert_allclose(rand, X[donors[0]] + 0.5 * (X[donors[1]] - X[donors[2]]))
    np.testing.assert_allclose(best, X[2] + 0.5 * (X[donors[1]] - X[donors[2]]))


def test_de_base_choice_is_validated_and_best_converges_faster_on_a_sphere():
    import pytest

    from armswarm.optim import DEParams, minimize

    with pytest.raises(ValueError, match="unknown DE base 'worst'"):
        DEParams(base="worst")
    sphere = lambda X: ((X - 0.3) ** 2).sum(axis=1)  # noqa: E731
    loops = {b: [minimize(sphere, [(-5, 5)] * 5, "de", seed=s, target=1e-6, params={"base": b}).n_iter
                 for s in range(3)] for b in ("rand", "best")}
    assert max(loops["best"]) < min(loops["rand"])

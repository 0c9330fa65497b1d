"""The batched SVR solver: each problem of a batch answers as it would alone."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import fit_svr, standardise
from shipid.identification.linear import fit_svr_grid
from shipid.identification.svr_solver import solve_svr, solve_svr_batch
from support import training_problem

TOL = 1e-9


def _fold(equation="N", stride=3):
    """A standardised training fold of the paper's problem (trial 0 held out), thinned."""
    problem = training_problem()
    train = np.flatnonzero(problem.trial_index != 0)[::stride]
    X, y, _, _ = standardise(problem.features[equation][train], problem.targets[equation][train])
    return X, y


def _weights(X, Cs):
    """The identification's weights 1 / C on standardised columns, one row per C."""
    return np.array([np.full(X.shape[1], 1 / C) for C in Cs])


def _assert_same_answer(batched, alone, y):
    """Both certified to TOL (relative to F, floored at 1e-6 sum |y|, as solve_svr stops), so
    their objectives differ by at most that bound."""
    bound = TOL * max(alone.primal, 1e-6 * float(np.abs(y).sum()))
    assert batched.converged and alone.converged
    assert 0 <= batched.gap <= bound
    assert batched.primal == pytest.approx(alone.primal, rel=0, abs=2 * bound)
    np.testing.assert_allclose(batched.z, alone.z, rtol=1e-5, atol=1e-5 * np.abs(alone.z).max())
    assert np.abs(batched.beta).max() <= 1


def test_each_problem_of_a_batch_answers_as_solved_alone():
    X, y = _fold()
    Cs = [1e3, 1e5, 1e8, 1e3, 1e8]
    eps = [0.0, 0.0, 0.0, 0.05, 0.01]
    q = _weights(X, Cs)
    batch = solve_svr_batch(X, y, q, eps, TOL)
    assert len(batch) == len(Cs)
    for b, solution in enumerate(batch):
        _assert_same_answer(solution, solve_svr(X, y, q[b], eps[b], TOL), y)


def test_problems_leave_the_batch_at_their_own_iteration():
    """A tube wider than every target (optimum z = 0) converges long before C = 1e8, eps = 0;
    the early one is frozen at its own best iterate while the other runs on."""
    X, y = _fold("Y")
    eps = [1.1 * float(np.abs(y).max()), 0.0, 0.2]
    q = _weights(X, [1e3, 1e8, 1e4])
    batch = solve_svr_batch(X, y, q, eps, TOL)
    alone = [solve_svr(X, y, q[b], eps[b], TOL) for b in range(3)]
    iterations = [solution.iterations for solution in batch]
    assert len(set(iterations)) == 3
    for solved, single in zip(batch, alone, strict=True):
        assert abs(solved.iterations - single.iterations) <= 1
    np.testing.assert_allclose(batch[0].z, 0, atol=1e-6)
    for solved, single in zip(batch[1:], alone[1:], strict=True):
        _assert_same_answer(solved, single, y)


def test_fit_svr_grid_with_an_intercept_matches_fit_svr():
    """The free intercept column (q = 0) projected out of every dual point of the batch."""
    problem = training_problem()
    X, y = problem.features["N"][::3], problem.targets["N"][::3]
    points = [(1e2, 0.0), (1e6, 1e-6), (1e4, 0.0)]
    grid = fit_svr_grid(X, y, points, fit_intercept=True, tol=TOL)
    y_scale = np.sqrt(np.mean(y * y))
    for (C, epsilon), fitted in zip(points, grid, strict=True):
        single = fit_svr(X, y, C, epsilon, fit_intercept=True, tol=TOL)
        assert fitted.info["converged"]
        assert fitted.info["objective"] == pytest.approx(single.info["objective"], rel=2 * TOL)
        scale = np.sqrt(np.mean(X * X, axis=0))  # compared on standardised columns
        np.testing.assert_allclose(fitted.coef * scale, single.coef * scale, atol=1e-5 * y_scale)
        assert fitted.intercept == pytest.approx(single.intercept, abs=1e-5 * y_scale)


def test_batch_input_is_checked():
    X, y = _fold("X", stride=8)
    q = _weights(X, [1e3, 1e4])
    with pytest.raises(InputError, match="q must be"):
        solve_svr_batch(X, y, q, [0.0])
    mixed = q.copy()
    mixed[1, 0] = 0.0
    with pytest.raises(InputError, match="same unknowns free"):
        solve_svr_batch(X, y, mixed, [0.0, 0.0])
    with pytest.raises(InputError, match="no \\(C, epsilon\\) points"):
        fit_svr_grid(X, y, [])

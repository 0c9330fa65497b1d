"""Regressors: scikit-learn contract, exactness of the SVR solver, agreement with references."""

import numpy as np
import pytest
from scipy import sparse
from scipy.optimize import linprog
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV
from sklearn.svm import SVR
from sklearn.utils.estimator_checks import parametrize_with_checks

from shipid.errors import InputError
from shipid.identification import (
    CrossValidatedRidge,
    LeastAbsoluteDeviation,
    LeastSquares,
    LinearEpsilonSVR,
    SklearnSVR,
    solve_svr,
    standardise,
    svr_objective,
)
from shipid.identification.svr_solver import dual_objective, feasible_dual
from shipid.terms import EQUATIONS
from support import training_problem


@parametrize_with_checks(
    [
        LinearEpsilonSVR(),
        SklearnSVR(),
        LeastSquares(),
        CrossValidatedRidge(),
        LeastAbsoluteDeviation(),
    ]
)
def test_scikit_learn_contract(estimator, check):
    check(estimator)


def _synthetic(n=200, p=4, intercept=0.7, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, p)) * np.logspace(-3, 0, p)
    w = rng.standard_normal(p) * 10
    return X, X @ w + intercept + noise * rng.standard_normal(n), w


def _standardised_problem(equation, stride):
    problem = training_problem()
    X, y, _, _ = standardise(
        problem.features[equation][::stride], problem.targets[equation][::stride]
    )
    return X, y


def test_ols_agrees_with_numpy_lstsq():
    problem = training_problem()
    for eq in EQUATIONS:
        X, y = problem.features[eq], problem.targets[eq]
        reference = np.linalg.lstsq(X, y, rcond=None)[0]
        coef = LeastSquares(fit_intercept=False).fit(X, y).coef_
        np.testing.assert_allclose(coef, reference, rtol=1e-8, atol=0)


@pytest.mark.parametrize(("C", "epsilon"), [(0.1, 0.05), (1.0, 0.01), (10.0, 0.1)])
def test_svr_objective_no_worse_than_converged_libsvm(C, epsilon):
    X, y = _standardised_problem("Y", stride=8)
    libsvm = SVR(kernel="linear", C=C, epsilon=epsilon, tol=1e-7).fit(X, y)
    assert libsvm.fit_status_ == 0
    ours = LinearEpsilonSVR(C=C, epsilon=epsilon).fit(X, y)
    reference = svr_objective(X, y, libsvm.coef_.ravel(), libsvm.intercept_[0], C, epsilon)
    mine = svr_objective(X, y, ours.coef_, ours.intercept_, C, epsilon)
    assert mine == pytest.approx(ours.objective_, rel=1e-12)
    assert mine <= reference * (1 + 1e-6)
    assert mine >= reference * (1 - 1e-3)  # libsvm converged: both at the same optimum
    assert ours.duality_gap_ <= 1e-8 * mine


def test_svr_at_the_papers_setting_is_exact():
    """C = 1e8, eps = 0, all 2400 samples: sandwiched by HiGHS on the LP limit.

    (Its speed is measured by benchmarks/bench_identify.py, not here.)
    """
    problem = training_problem()
    fitted = {eq: LinearEpsilonSVR(C=1e8, fit_intercept=False) for eq in EQUATIONS}
    for eq in EQUATIONS:
        fitted[eq].fit(problem.features[eq], problem.targets[eq])
    for eq in EQUATIONS:
        X, y, C = problem.features[eq], problem.targets[eq], 1e8
        n, p = X.shape
        # the loss alone, min sum|y - Xw|, as the LP  min 1'(s+t)  s.t.  Xw + s - t = y
        # (sparse: two n x n identities beside X, which HiGHS would otherwise get dense)
        eye = sparse.identity(n, format="csr")
        lp = linprog(
            np.r_[np.zeros(p), np.ones(2 * n)],
            A_eq=sparse.hstack([sparse.csr_matrix(X), eye, -eye], format="csr"),
            b_eq=y,
            bounds=[(None, None)] * p + [(0, None)] * (2 * n),
            method="highs",
        )
        assert lp.status == 0
        lower = C * lp.fun  # the optimum of eq. (20) is at least this
        upper = svr_objective(X, y, lp.x[:p], 0.0, C, 0.0)  # and at most this
        ours = fitted[eq].objective_
        assert lower * (1 - 1e-7) <= ours <= upper * (1 + 1e-7)
        assert fitted[eq].duality_gap_ <= 1e-8 * ours


def test_solver_certificate_is_a_valid_bound():
    X, y = _standardised_problem("N", stride=4)
    q = np.full(X.shape[1], 1e-3)
    solution = solve_svr(X, y, q, eps=0.01)
    assert solution.converged
    assert 0 <= solution.gap <= 1e-8 * solution.primal
    # any other dual-feasible point gives a lower bound, any other z a higher objective
    rng = np.random.default_rng(3)
    for _ in range(20):
        beta = feasible_dual(
            X, q, np.clip(solution.beta + 0.05 * rng.standard_normal(len(y)), -1, 1)
        )
        assert dual_objective(X, y, q, 0.01, beta) <= solution.primal
        z = solution.z + 1e-3 * rng.standard_normal(len(solution.z))
        assert 0.5 * z @ (q * z) + np.maximum(np.abs(y - X @ z) - 0.01, 0).sum() >= solution.dual


def test_svr_intercept_on_and_off():
    X, y, w = _synthetic()
    with_b = LinearEpsilonSVR(C=1e6).fit(X, y)
    np.testing.assert_allclose(with_b.coef_, w, rtol=1e-6)
    assert with_b.intercept_ == pytest.approx(0.7, rel=1e-6)
    without = LinearEpsilonSVR(C=1e6, fit_intercept=False).fit(X, y - 0.7)
    np.testing.assert_allclose(without.coef_, w, rtol=1e-6)
    assert without.intercept_ == 0.0


def test_svr_units_of_c_and_epsilon_are_the_users():
    """Rescaling the problem's units must not change the answer (the scaling is internal)."""
    X, y, _ = _synthetic(noise=0.05, seed=4)
    base = LinearEpsilonSVR(C=2.0, epsilon=0.02).fit(X, y)
    # with y -> k y, w -> k w, C -> k C and epsilon -> k epsilon eq. (20) is k^2 times itself
    k = 1e-4
    scaled = LinearEpsilonSVR(C=2.0 * k, epsilon=0.02 * k).fit(X, k * y)
    np.testing.assert_allclose(scaled.coef_, k * base.coef_, rtol=1e-5)
    # a tube wider than every target leaves w = 0
    wide = LinearEpsilonSVR(C=1e3, epsilon=1.1 * np.abs(y).max(), fit_intercept=False).fit(X, y)
    np.testing.assert_allclose(wide.coef_, 0, atol=1e-6)


def test_lad_matches_the_primal_lp():
    X, y, _ = _synthetic(n=120, noise=0.3, seed=5)
    lad = LeastAbsoluteDeviation().fit(X, y)
    n, p = X.shape
    design = np.column_stack([X, np.ones(n)])
    lp = linprog(
        np.r_[np.zeros(p + 1), np.ones(2 * n)],
        A_eq=np.hstack([design, np.eye(n), -np.eye(n)]),
        b_eq=y,
        bounds=[(None, None)] * (p + 1) + [(0, None)] * (2 * n),
        method="highs",
    )
    assert lad.fit_info_["objective"] == pytest.approx(lp.fun, rel=1e-9)


def test_lad_limit_of_svr():
    X, y = _standardised_problem("X", stride=6)
    lad = LeastAbsoluteDeviation(fit_intercept=False).fit(X, y)
    svr = LinearEpsilonSVR(C=1e10, fit_intercept=False).fit(X, y)
    np.testing.assert_allclose(svr.coef_, lad.coef_, rtol=1e-4)


def test_sklearn_svr_undoes_its_scaling_and_reports_intercept():
    X, y, w = _synthetic(noise=0.0, seed=6)
    fitted = SklearnSVR(C=1e3, epsilon=0.0, tol=1e-6).fit(X * 1e-4, y * 1e-4)
    np.testing.assert_allclose(fitted.coef_, w, rtol=1e-2)
    assert fitted.intercept_ == pytest.approx(0.7e-4, rel=1e-2)
    wide = SklearnSVR(C=1.0, epsilon=2 * np.abs(y).max()).fit(X, y)
    np.testing.assert_allclose(wide.coef_, 0, atol=1e-12)


def test_ridge_picks_a_strength_from_its_grid():
    X, y, w = _synthetic(noise=0.0, seed=7)
    ridge = CrossValidatedRidge(alphas=[1e-12, 1e-3, 1.0]).fit(X, y)
    assert ridge.alpha_ == 1e-12
    np.testing.assert_allclose(ridge.coef_, w, rtol=1e-6)
    noisy = CrossValidatedRidge(alphas=[1e-12, 1e-2, 1e3]).fit(*_synthetic(noise=50.0)[:2])
    assert noisy.alpha_ > 1e-12


def test_estimators_work_in_grid_search():
    X, y, _ = _synthetic(noise=0.1, seed=8)
    search = GridSearchCV(LinearEpsilonSVR(), {"C": [0.1, 10.0], "epsilon": [0.0, 0.1]}, cv=3)
    search.fit(X, y)
    assert search.best_params_["C"] == 10.0
    assert clone(search.best_estimator_).get_params() == search.best_estimator_.get_params()


@pytest.mark.parametrize(
    "estimator",
    [
        LinearEpsilonSVR(C=0),
        LinearEpsilonSVR(epsilon=-1),
        SklearnSVR(C=-1.0),
        LinearEpsilonSVR(C=np.inf),
    ],
)
def test_bad_hyperparameters(estimator):
    X, y, _ = _synthetic()
    with pytest.raises(InputError, match=r"C must be a positive|epsilon must be a non-negative"):
        estimator.fit(X, y)

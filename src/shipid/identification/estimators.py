"""Linear regressors for the identification, with the scikit-learn estimator contract.

Every class stores its keyword arguments in the constructor and nothing else, validates in
``fit(X, y)`` (X shape (n, p), y shape (n,)) and returns ``self``, and exposes ``coef_``
(shape (p,)), ``intercept_`` (0.0 without one) and ``fit_info_`` (a dict of solver facts for the
diagnostics), so they work with ``clone``, pipelines and ``GridSearchCV``.  The identification
fits them without intercept (``fit_intercept=False``): the Y and N matrices carry their own
constant column (Y0, N0) and the X equation has no constant term.

Internally the columns and the target are divided by their root mean square ("standardised");
the coefficients are scaled back on output.  How that interacts with C and epsilon:

* :class:`LinearEpsilonSVR` (``svr``) solves eq. (20) *in the user's units*:
  ``min 1/2 ||w||^2 + C sum max(0, |y_i - x_i w - b| - epsilon)``.  The scaling is a change of
  variables (``w_j = z_j t / s_j``, ``b = t z_b`` for column scales ``s`` and target scale
  ``t``), under which the objective is ``C t`` times
  ``1/2 sum_j (t / (C s_j^2)) z_j^2 + sum max(0, |y'_i - x'_i z - z_b| - epsilon / t)``, solved
  exactly by :func:`~shipid.identification.svr_solver.solve_svr`.
* :class:`SklearnSVR` (``svr-sklearn``) cannot do that: libsvm's regulariser is ``||w||^2`` of
  whatever columns it is given, and on the raw primed columns (values from 1e-6 to 1) its
  absolute stopping tolerance is meaningless.  It therefore solves eq. (20) on the standardised
  problem, with C as given and epsilon divided by the target scale (so that epsilon keeps the
  units of y); its regulariser acts on the standardised weights ``z``.

The numerics of ``svr``, ``ols`` and ``lad`` are in :mod:`shipid.identification.linear` (no
scikit-learn), which the identification calls directly; these classes validate their input
and call it.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.validation import check_is_fitted, validate_data

from shipid.errors import non_negative, positive
from shipid.identification.linear import (
    LinearFit,
    fit_least_absolute_deviation,
    fit_least_squares,
    fit_svr,
    standardise,
    svr_objective,
)

__all__ = [
    "CrossValidatedRidge",
    "LeastAbsoluteDeviation",
    "LeastSquares",
    "LinearEpsilonSVR",
    "SklearnSVR",
    "standardise",
    "svr_objective",
]


class _LinearRegressor(RegressorMixin, BaseEstimator):
    """Shared ``predict`` and input validation."""

    def _validated(self, X: Any, y: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return validate_data(self, X, y, y_numeric=True, dtype=np.float64)

    def _store(self, fit: LinearFit) -> None:
        """Keep a :class:`~shipid.identification.linear.LinearFit` as ``coef_``,
        ``intercept_`` and ``fit_info_``."""
        self.coef_ = fit.coef
        self.intercept_ = fit.intercept
        self.fit_info_ = fit.info

    def predict(self, X: Any) -> NDArray[np.float64]:
        """``X @ coef_ + intercept_``, shape (n,)."""
        check_is_fitted(self, "coef_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return X @ self.coef_ + self.intercept_


class LinearEpsilonSVR(_LinearRegressor):
    """Exact linear epsilon-SVR, eq. (20), with or without intercept.

    Parameters
    ----------
    C : float
        Weight of the epsilon-insensitive loss, > 0 (user's units, see the module docstring).
    epsilon : float
        Half-width of the insensitive tube, >= 0, in the units of y.
    fit_intercept : bool
        Fit an unregularised intercept ``b``.
    tol : float
        Certified relative optimality gap (see :func:`~shipid.identification.svr_solver.solve_svr`).
    max_iter : int
        Interior point iterations at most.

    Attributes
    ----------
    coef_ : ndarray, shape (p,)
    intercept_ : float
    objective_ : float
        Eq. (20) at the solution, user's units.
    duality_gap_ : float
        Certified bound on ``objective_`` minus the optimum, user's units.
    n_iter_ : int
    fit_info_ : dict
    """

    def __init__(
        self,
        C: float = 1.0,
        epsilon: float = 0.0,
        fit_intercept: bool = True,
        tol: float = 1e-8,
        max_iter: int = 100,
    ) -> None:
        self.C = C
        self.epsilon = epsilon
        self.fit_intercept = fit_intercept
        self.tol = tol
        self.max_iter = max_iter

    def fit(self, X: Any, y: Any) -> LinearEpsilonSVR:
        """Solve eq. (20) for ``X`` (n, p) and ``y`` (n,)
        (:func:`~shipid.identification.linear.fit_svr`)."""
        X, y = self._validated(X, y)
        self._store(
            fit_svr(
                X,
                y,
                self.C,
                self.epsilon,
                self.fit_intercept,
                self.tol,
                self.max_iter,
                warning=ConvergenceWarning,
            )
        )
        self.objective_ = self.fit_info_["objective"]
        self.duality_gap_ = self.fit_info_["duality_gap"]
        self.n_iter_ = self.fit_info_["n_iter"]
        return self


class SklearnSVR(_LinearRegressor):
    """``sklearn.svm.SVR(kernel="linear")`` as the paper used it, on standardised data.

    Parameters
    ----------
    C : float
        Passed to libsvm as is, > 0.
    epsilon : float
        In the units of y, >= 0; libsvm gets ``epsilon / target_scale``.
    tol : float
        libsvm's stopping tolerance (on the standardised problem).
    max_iter : int
        libsvm iterations at most, -1 for no limit.

    Attributes
    ----------
    coef_ : ndarray, shape (p,)
        ``sum_i (alpha*_i - alpha_i) x_i`` (libsvm's ``coef_``), scaled back to y and X units.
    intercept_ : float
        libsvm's ``b``, in units of y (libsvm always fits one).
    column_scale_, target_scale_ : ndarray of shape (p,), float
        The standardisation used.
    n_iter_ : int
    fit_info_ : dict
    """

    def __init__(
        self, C: float = 1.0, epsilon: float = 0.0, tol: float = 1e-3, max_iter: int = -1
    ) -> None:
        self.C = C
        self.epsilon = epsilon
        self.tol = tol
        self.max_iter = max_iter

    def fit(self, X: Any, y: Any) -> SklearnSVR:
        """Fit libsvm's linear epsilon-SVR to the standardised ``X`` (n, p), ``y`` (n,)."""
        X, y = self._validated(X, y)
        positive(self.C, "C")
        non_negative(self.epsilon, "epsilon")
        started = time.perf_counter()
        Xs, ys, self.column_scale_, self.target_scale_ = standardise(X, y)
        from sklearn.svm import SVR

        svr = SVR(
            kernel="linear",
            C=self.C,
            epsilon=self.epsilon / self.target_scale_,
            tol=self.tol,
            max_iter=self.max_iter,
        ).fit(Xs, ys)
        self.coef_ = svr.coef_.ravel() * self.target_scale_ / self.column_scale_
        self.intercept_ = float(svr.intercept_[0] * self.target_scale_)
        self.n_iter_ = int(np.sum(svr.n_iter_))
        self.fit_info_ = {"n_iter": self.n_iter_, "fit_time_s": time.perf_counter() - started}
        return self


class LeastSquares(_LinearRegressor):
    """Ordinary least squares by ``numpy.linalg.lstsq`` (SVD), optionally with intercept."""

    def __init__(self, fit_intercept: bool = True) -> None:
        self.fit_intercept = fit_intercept

    def fit(self, X: Any, y: Any) -> LeastSquares:
        """Minimise ``||y - X w - b||^2`` for ``X`` (n, p), ``y`` (n,)."""
        X, y = self._validated(X, y)
        self._store(fit_least_squares(X, y, self.fit_intercept))
        return self


class CrossValidatedRidge(_LinearRegressor):
    """Ridge regression on standardised columns, strength chosen by cross-validation.

    The columns are scaled to unit root mean square and the target likewise, so
    ``alphas`` (relative to the number of samples, i.e. sklearn's alpha divided by n) are
    comparable between equations; ``sklearn.linear_model.RidgeCV`` picks one by efficient
    leave-one-out cross-validation.

    Parameters
    ----------
    alphas : sequence of float, optional
        Candidate strengths; default ``10**-14 ... 10**0`` (29 values).
    fit_intercept : bool
    """

    def __init__(self, alphas: Any = None, fit_intercept: bool = True) -> None:
        self.alphas = alphas
        self.fit_intercept = fit_intercept

    def fit(self, X: Any, y: Any) -> CrossValidatedRidge:
        """Fit ``X`` (n, p), ``y`` (n,); ``alpha_`` is the chosen relative strength."""
        X, y = self._validated(X, y)
        started = time.perf_counter()
        alphas = np.logspace(-14, 0, 29) if self.alphas is None else np.asarray(self.alphas)
        Xs, ys, column_scale, target_scale = standardise(X, y)
        from sklearn.linear_model import RidgeCV

        ridge = RidgeCV(alphas=alphas * len(y), fit_intercept=self.fit_intercept).fit(Xs, ys)
        self.coef_ = ridge.coef_ * target_scale / column_scale
        self.intercept_ = float(ridge.intercept_ * target_scale)
        self.alpha_ = float(ridge.alpha_ / len(y))
        self.fit_info_ = {"alpha": self.alpha_, "fit_time_s": time.perf_counter() - started}
        return self


class LeastAbsoluteDeviation(_LinearRegressor):
    """Least absolute deviations, ``min sum |y_i - x_i w - b|``: eq. (20) with epsilon = 0 and
    C -> infinity (:func:`~shipid.identification.linear.fit_least_absolute_deviation`)."""

    def __init__(self, fit_intercept: bool = True) -> None:
        self.fit_intercept = fit_intercept

    def fit(self, X: Any, y: Any) -> LeastAbsoluteDeviation:
        """Fit ``X`` (n, p), ``y`` (n,)."""
        X, y = self._validated(X, y)
        self._store(fit_least_absolute_deviation(X, y, self.fit_intercept))
        return self

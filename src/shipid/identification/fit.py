"""From a regression problem to identified coefficients: one estimator per equation.

:data:`METHODS` names the estimators the CLI offers; :func:`make_estimator` builds one with
the identification's settings (no intercept: the matrices carry their own constant columns),
:func:`fit_equation` fits one equation as that estimator would (``svr``, ``ols`` and ``lad``
by :mod:`~shipid.identification.linear`, without importing scikit-learn), :func:`fit_problem`
fits X, Y and N and collects the diagnostics (the whole chain from trials is
:class:`~shipid.identification.pipeline.Pipeline`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError, non_negative, positive
from shipid.identification.linear import (
    LinearFit,
    fit_least_absolute_deviation,
    fit_least_squares,
    fit_svr,
    fit_svr_grid,
)
from shipid.identification.regression import RegressionProblem
from shipid.identification.remedies import Remedy, parse_remedy
from shipid.ship import Ship
from shipid.terms import EQUATIONS
from shipid.trial import Trial

if TYPE_CHECKING:
    from sklearn.base import RegressorMixin

    from shipid.identification.results import IdentifiedCoefficients

LIBSVM_MAX_ITER = 10_000_000
"""Iteration cap of ``svr-sklearn`` (seconds per equation here; the uncapped paper setting,
C = 1e8, runs for hours): libsvm then stops with a ConvergenceWarning, never silently."""


def _estimators() -> ModuleType:
    """:mod:`shipid.identification.estimators`, imported on first use (it brings sklearn)."""
    from shipid.identification import estimators

    return estimators


METHODS: dict[str, Callable[[float, float], RegressorMixin]] = {
    "svr": lambda C, eps: _estimators().LinearEpsilonSVR(C=C, epsilon=eps, fit_intercept=False),
    "svr-sklearn": lambda C, eps: _estimators().SklearnSVR(
        C=C, epsilon=eps, max_iter=LIBSVM_MAX_ITER
    ),
    "ols": lambda C, eps: _estimators().LeastSquares(fit_intercept=False),
    "ridge": lambda C, eps: _estimators().CrossValidatedRidge(fit_intercept=False),
    "lad": lambda C, eps: _estimators().LeastAbsoluteDeviation(fit_intercept=False),
}
"""Estimator factories by method name; ``C`` and ``epsilon`` matter to the SVR methods only."""

SVR_METHODS = ("svr", "svr-sklearn")

Hyperparameter = float | Mapping[str, float]
"""One value for all equations, or one per equation ``"X"``, ``"Y"``, ``"N"``."""


def _per_equation(value: Hyperparameter, equation: str) -> float:
    return float(value[equation]) if isinstance(value, Mapping) else float(value)


def check_settings(method: str, C: Hyperparameter, epsilon: Hyperparameter) -> None:
    """Raise :class:`InputError` for an unknown method, C <= 0 or epsilon < 0."""
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    for equation in EQUATIONS:
        positive(_per_equation(C, equation), "C")
        non_negative(_per_equation(epsilon, equation), "epsilon")


def make_estimator(method: str, C: float = 1e8, epsilon: float = 0.0) -> RegressorMixin:
    """A fresh, unfitted estimator for ``method`` (a key of :data:`METHODS`)."""
    check_settings(method, C, epsilon)
    return METHODS[method](C, epsilon)


_DIRECT: dict[str, Callable[[NDArray[np.float64], NDArray[np.float64], float, float], LinearFit]]
_DIRECT = {
    "svr": lambda X, y, C, eps: fit_svr(X, y, C, eps, fit_intercept=False),
    "ols": lambda X, y, C, eps: fit_least_squares(X, y, fit_intercept=False),
    "lad": lambda X, y, C, eps: fit_least_absolute_deviation(X, y, fit_intercept=False),
}
"""The methods whose estimator only wraps a function of :mod:`~shipid.identification.linear`:
that function, called with the estimator's settings."""


def fit_equation(
    method: str,
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    C: float = 1e8,
    epsilon: float = 0.0,
) -> LinearFit:
    """Fit one equation, ``X`` (n, p) float, ``y`` (n,) float, as :func:`make_estimator`'s
    estimator would; ``svr``, ``ols`` and ``lad`` without importing scikit-learn."""
    check_settings(method, C, epsilon)
    direct = _DIRECT.get(method)
    if direct is not None:
        return direct(X, y, C, epsilon)
    estimator = make_estimator(method, C, epsilon).fit(X, y)
    return LinearFit(estimator.coef_, estimator.intercept_, estimator.fit_info_)


def fit_equation_grid(
    method: str,
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    points: Sequence[tuple[float, float]],
) -> list[LinearFit]:
    """:func:`fit_equation` at every ``(C, epsilon)`` of ``points``, in order; for ``svr`` (no
    intercept, as :data:`_DIRECT` fits it) the points are solved together by
    :func:`~shipid.identification.linear.fit_svr_grid`."""
    if method == "svr":
        for C, epsilon in points:
            check_settings(method, C, epsilon)
        return fit_svr_grid(X, y, points, fit_intercept=False)
    return [fit_equation(method, X, y, C, epsilon) for C, epsilon in points]


def fit_problem(
    problem: RegressionProblem,
    ship: Ship | None = None,
    method: str = "svr",
    C: Hyperparameter = 1e8,
    epsilon: Hyperparameter = 0.0,
    settings: Mapping[str, Any] | None = None,
    remedy: str | Remedy | None = None,
) -> IdentifiedCoefficients:
    """Fit each equation of ``problem`` with ``method`` and collect the results.

    Parameters
    ----------
    problem : RegressionProblem
    ship : Ship, optional
        Its coefficients become the reference the errors are measured against.
    method : str
        A key of :data:`METHODS`.
    C, epsilon : float or mapping of equation to float
        SVR hyperparameters (user's units, see :mod:`shipid.identification.estimators`).
    settings : mapping, optional
        Extra entries for the result's ``settings`` (e.g. how the problem was built).
    remedy : str or Remedy, optional
        A drift remedy (:mod:`shipid.identification.remedies`; a spec is parsed by
        :func:`~shipid.identification.remedies.parse_remedy`) applied to ``problem`` before
        the fit; the diagnostics describe the problem actually fitted.
    """
    check_settings(method, C, epsilon)
    chosen = parse_remedy(remedy) if isinstance(remedy, str) else remedy
    problem, expand = chosen.apply(problem) if chosen else (problem, dict)
    values: dict[str, float] = {}
    diagnostics = problem.diagnostics()
    for equation in EQUATIONS:
        fitted = fit_equation(
            method,
            problem.features[equation],
            problem.targets[equation],
            _per_equation(C, equation),
            _per_equation(epsilon, equation),
        )
        diagnostics[equation].update(fitted.info, intercept=fitted.intercept)
        values.update(zip(problem.column_names[equation], map(float, fitted.coef), strict=True))
    values = expand(values)
    broken = [name for name, value in values.items() if not np.isfinite(value)]
    if broken:
        raise InputError(
            f"the regression gave non-finite coefficient(s) {', '.join(broken)}: the trials' "
            "values overflow it (check their units), or its columns are degenerate"
        )
    used = {
        "derivative": problem.derivative,
        "n_samples": problem.n_samples,
        "trials": list(problem.trial_names),
        **(settings or {}),
    }
    if chosen:
        used["remedy"] = chosen.describe()
    if method in SVR_METHODS:
        used.update(C=_settings_value(C), epsilon=_settings_value(epsilon))
    from shipid.identification.results import IdentifiedCoefficients

    return IdentifiedCoefficients(
        values=values,
        reference=dict(ship.coefficients) if ship else {},
        method=method,
        settings=used,
        diagnostics=diagnostics,
        ship=ship.name if ship else "",
        model=problem.model,
    )


def _settings_value(value: Hyperparameter) -> float | dict[str, float]:
    return dict(value) if isinstance(value, Mapping) else float(value)


def subset_regression(
    problem: RegressionProblem,
    trials: Sequence[Trial],
    ship: Ship,
    method: str = "svr",
    C: Hyperparameter = 1e8,
    epsilon: Hyperparameter = 0.0,
    remedy: Remedy | None = None,
) -> Callable[[list[Trial]], IdentifiedCoefficients]:
    """``regress(subset)``: the same fit on some of ``trials``, the objects ``problem`` was
    built from (by identity), from their rows of ``problem`` (:meth:`RegressionProblem.select`)
    instead of estimating their derivatives again.  The refinement's leave-one-trial-out check
    reruns the regression this way."""
    position = {id(trial): i for i, trial in enumerate(trials)}

    def regress(subset: list[Trial]) -> IdentifiedCoefficients:
        missing = [trial.name for trial in subset if id(trial) not in position]
        if missing:
            raise InputError(f"trials {missing} are not among those the problem was built from")
        rows = problem.select([position[id(trial)] for trial in subset])
        return fit_problem(rows, ship, method, C, epsilon, remedy=remedy)

    return regress

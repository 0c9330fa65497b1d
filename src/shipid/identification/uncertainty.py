"""How far to trust each coefficient: standard errors, correlations and bootstrap intervals.

* **Gauss-Newton covariance** of an output-error fit
  (:class:`~shipid.identification.output_error.OutputErrorFit`): ``s^2 (J^T J)^-1`` with
  ``J`` the Jacobian of the weighted residuals in all unknowns (coefficients and segment
  states) and ``s^2 = |r|^2 / (m - p)`` the residual variance, so that a misjudged noise
  level rescales the errors instead of faking precision.  The coefficient block (mapped
  through the fit's basis when coefficients are tied, so a tied one inherits its partner's
  error) gives standard errors and the correlation matrix; the inverse is taken through the
  singular values of ``J``, so directions the data do not determine show as huge errors
  rather than as a failure.
* **Bootstrap over trials**: the trials are resampled with replacement (seeded) and the fit is
  repeated from the same start, in parallel (joblib); percentile intervals of each coefficient.

A coefficient whose relative standard error exceeds 100 % is flagged *undetermined*: the data
cannot tell its value from zero, and the tables say so instead of presenting it as a result.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from joblib import Parallel, delayed
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from shipid.errors import InputError
from shipid.identification.output_error import (
    OutputErrorFit,
    OutputErrorProblem,
    OutputErrorSettings,
    fit_output_error,
)
from shipid.identification.output_error.settings import DEFAULTS
from shipid.identification.results import IdentifiedCoefficients
from shipid.model import ABKOWITZ_40
from shipid.ship import Ship
from shipid.trial import Trial

UNDETERMINED_PCT = 100.0
"""Relative standard error (per cent) above which a coefficient is flagged undetermined."""


@dataclass(frozen=True)
class Uncertainty:
    """Uncertainty of a model's coefficients (its vector order).

    Attributes
    ----------
    values : ndarray, shape (40,)
        The coefficients the errors refer to.
    standard_error : ndarray, shape (40,)
        Gauss-Newton standard errors (nondimensional, like the coefficients).
    correlation : ndarray, shape (40, 40)
    residual_variance : float
        ``|r|^2 / (m - p)`` of the weighted residuals (about 1 if the noise levels are right).
    bootstrap_low, bootstrap_high : ndarray, shape (40,), or None
        Bootstrap percentile interval (see ``level``), when computed.
    level : float
        Coverage of the bootstrap interval (e.g. 0.95).
    n_bootstrap : int
        Bootstrap resamples used (0: none).
    names : tuple of str
        The coefficient names, in vector order.
    """

    values: NDArray[np.float64]
    standard_error: NDArray[np.float64]
    correlation: NDArray[np.float64]
    residual_variance: float
    bootstrap_low: NDArray[np.float64] | None = None
    bootstrap_high: NDArray[np.float64] | None = None
    level: float = 0.95
    n_bootstrap: int = 0
    names: tuple[str, ...] = ABKOWITZ_40.coefficient_names

    @property
    def relative_error_pct(self) -> NDArray[np.float64]:
        """``100 standard_error / |value|``, shape (40,) (inf for a zero value)."""
        with np.errstate(divide="ignore"):
            return 100.0 * self.standard_error / np.abs(self.values)

    @property
    def undetermined(self) -> tuple[str, ...]:
        """Names of the coefficients with relative standard error above 100 %."""
        flagged = self.relative_error_pct > UNDETERMINED_PCT
        return tuple(n for n, bad in zip(self.names, flagged, strict=True) if bad)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary, stored as ``diagnostics["uncertainty"]`` by :func:`attach`."""
        document: dict[str, Any] = {
            "standard_error": dict(zip(self.names, self.standard_error, strict=True)),
            "relative_error_pct": dict(zip(self.names, self.relative_error_pct, strict=True)),
            "undetermined": list(self.undetermined),
            "undetermined_above_pct": UNDETERMINED_PCT,
            "residual_variance": self.residual_variance,
            "correlation": {"names": list(self.names), "matrix": self.correlation},
            "n_bootstrap": self.n_bootstrap,
        }
        if self.bootstrap_low is not None and self.bootstrap_high is not None:
            document["bootstrap"] = {
                "level": self.level,
                "low": dict(zip(self.names, self.bootstrap_low, strict=True)),
                "high": dict(zip(self.names, self.bootstrap_high, strict=True)),
            }
        return document


def gauss_newton(fit: OutputErrorFit) -> Uncertainty:
    """Standard errors and correlations of the coefficients of an output-error fit."""
    jacobian, residuals = fit.jacobian, fit.residuals
    m, p = jacobian.shape
    if m <= p:
        raise InputError(f"{m} residuals cannot determine {p} unknowns")
    variance = float(residuals @ residuals) / (m - p)
    with threadpool_limits(limits=1, user_api="blas"):
        _, singular, vt = np.linalg.svd(jacobian, full_matrices=False)
    inverse = np.where(singular > singular[0] * 1e-14, 1.0 / singular, np.inf)
    n_free = fit.basis.shape[1]
    # rows: singular directions, mapped from the free parameters to all 40 coefficients
    block = (vt[:, :n_free] @ fit.basis.T) * inverse[:, None]
    with np.errstate(invalid="ignore"):
        covariance = variance * (block.T @ block)
    standard_error = np.sqrt(np.diag(covariance))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(standard_error, standard_error)
    return Uncertainty(fit.coefficients, standard_error, correlation, variance, names=fit.names)


def bootstrap(
    start: NDArray[np.float64],
    trials: Sequence[Trial],
    ship: Ship,
    *,
    n_resamples: int,
    seed: int,
    settings: OutputErrorSettings = DEFAULTS,
    n_jobs: int = 2,
    basis: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Output-error refits on trials resampled with replacement, shape (n_resamples, 40).

    Parameters
    ----------
    start : ndarray, shape (40,)
        Start of every refit (the regression estimate).
    trials : sequence of Trial
    ship : Ship
    n_resamples : int
        Number of resamples (>= 2).
    seed : int
        Seed of ``numpy.random.default_rng`` drawing the resamples.
    settings, basis
        As :func:`shipid.identification.output_error.refine` (every field used; a time
        budget gives each refit the share a refinement's fit gets).
    n_jobs : int
        joblib workers.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise InputError(f"bootstrap seed must be an integer, got {seed!r}")
    if n_resamples < 2:
        raise InputError(f"bootstrap needs at least 2 resamples, got {n_resamples}")
    rng = np.random.default_rng(seed)
    draws = [rng.integers(0, len(trials), len(trials)) for _ in range(n_resamples)]
    fits = Parallel(n_jobs=n_jobs)(
        delayed(_refit)(start, [trials[i] for i in draw], ship, settings, basis) for draw in draws
    )
    return np.array(fits)


def _refit(
    start: NDArray[np.float64],
    trials: list[Trial],
    ship: Ship,
    settings: OutputErrorSettings,
    basis: NDArray[np.float64] | None,
) -> NDArray[np.float64]:
    problem = OutputErrorProblem(trials, ship, settings)
    share = None if settings.time_budget is None else settings.time_budget / (len(trials) + 1)
    deadline = None if share is None else time.monotonic() + share
    return fit_output_error(start, problem, basis=basis, deadline=deadline).coefficients


def with_bootstrap(
    uncertainty: Uncertainty, samples: NDArray[np.float64], level: float = 0.95
) -> Uncertainty:
    """``uncertainty`` with percentile intervals of bootstrap ``samples`` (n, 40)."""
    if not 0 < level < 1:
        raise InputError(f"interval level must be between 0 and 1, got {level!r}")
    tail = 50.0 * (1.0 - level)
    low, high = np.percentile(samples, [tail, 100.0 - tail], axis=0)
    return replace(
        uncertainty, bootstrap_low=low, bootstrap_high=high, level=level, n_bootstrap=len(samples)
    )


def attach(result: IdentifiedCoefficients, uncertainty: Uncertainty) -> IdentifiedCoefficients:
    """``result`` with ``diagnostics["uncertainty"]`` set (shown by its tables and JSON)."""
    return replace(result, diagnostics={**result.diagnostics, "uncertainty": uncertainty.to_dict()})

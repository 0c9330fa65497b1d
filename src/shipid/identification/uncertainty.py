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
from dataclasses import replace

import numpy as np
from joblib import Parallel, delayed
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.blas import one_blas_thread
from shipid.identification.output_error import (
    OutputErrorFit,
    OutputErrorProblem,
    OutputErrorSettings,
    fit_output_error,
)
from shipid.identification.output_error.settings import DEFAULTS
from shipid.identification.results import IdentifiedCoefficients, Uncertainty
from shipid.ship import Ship
from shipid.trial import Trial


def gauss_newton(fit: OutputErrorFit) -> Uncertainty:
    """Standard errors and correlations of the coefficients of an output-error fit."""
    # one BLAS thread: these tall QRs and the SVD run many times slower with competing threads
    with one_blas_thread():
        # the block-reduced Jacobian: the same J^T J, so the same singular values and vectors
        jacobian, residuals = fit.blocks.compressed(), fit.residuals
        m, p = len(residuals), jacobian.shape[1]
        if m <= p:
            raise InputError(f"{m} residuals cannot determine {p} unknowns")
        variance = float(residuals @ residuals) / (m - p)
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
    """``result`` with its :attr:`~IdentifiedCoefficients.uncertainty` set (shown by its tables
    and JSON)."""
    return replace(result, uncertainty=uncertainty)

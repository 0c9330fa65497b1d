"""Noise levels weighting the output-error residuals: the start, and the maximum-likelihood update.

For fixed coefficients the maximum-likelihood estimate of a white measurement noise covariance
is the residual covariance (Maine & Iliff, *Identification of dynamic systems*, NASA RP-1138,
1985).  Here it is diagonal, one variance per trial and channel: the mean squared residual of
that channel over the trial.  Channels whose noise is given keep their level.  The first
weights come from the robust estimate of the data (:func:`shipid.noise.estimate_noise`).

A floor of ``1e-9`` times a channel's spread in the trial (plus ``1e-12``) keeps the weights
finite when a model reproduces a clean record to rounding.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from shipid.noise import MOTION, estimate_noise
from shipid.trial import Trial


def start_sigma(trial: Trial, noise: Mapping[str, float] | None) -> NDArray[np.float64]:
    """Noise level of each :data:`~shipid.noise.MOTION` channel (SI), shape (6,): given in
    ``noise``, else the robust estimate from the trial."""
    given = dict(noise or {})
    levels = given if set(given) >= set(MOTION) else {**estimate_noise(trial), **given}
    return np.array([float(levels[c]) for c in MOTION])


def sigma_floor(trial: Trial) -> NDArray[np.float64]:
    """Smallest noise level of each channel (SI), shape (6,)."""
    return np.array([1e-9 * float(np.ptp(getattr(trial, c))) + 1e-12 for c in MOTION])


def ml_sigma(
    mse: NDArray[np.float64],
    previous: NDArray[np.float64],
    fixed: NDArray[np.bool_],
    floor: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Maximum-likelihood noise levels from mean squared residuals.

    Parameters
    ----------
    mse : ndarray, shape (n_trials, 6)
        Mean squared measurement residual of each trial and channel (SI units squared).
    previous : ndarray, shape (n_trials, 6)
        The current levels (kept where ``fixed``).
    fixed : ndarray of bool, shape (6,)
        Channels whose noise level is given.
    floor : ndarray, shape (n_trials, 6)
    """
    return np.where(fixed, previous, np.maximum(np.sqrt(mse), floor))


def negative_log_likelihood(
    mse: NDArray[np.float64],
    counts: NDArray[np.float64],
    sigma: NDArray[np.float64],
    fixed: NDArray[np.bool_],
    floor: NDArray[np.float64],
) -> float:
    """Gaussian negative log-likelihood of residuals, up to a constant, the variance of each
    estimated channel at its maximum-likelihood value.

    ``sum n/2 ln(mse)`` over trials and estimated channels (``mse`` floored at ``floor^2``),
    plus ``sum n/2 mse / sigma^2`` over the channels whose level is given (``fixed``).
    ``mse``, ``sigma`` and ``floor`` have shape (n_trials, 6), ``counts`` (n_trials,) the
    samples of each trial, ``fixed`` (6,).
    """
    estimated = np.log(np.maximum(mse, floor**2))
    given = mse / sigma**2
    return float(0.5 * np.sum(counts[:, None] * np.where(fixed, given, estimated)))

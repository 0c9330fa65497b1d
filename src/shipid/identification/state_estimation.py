"""State estimation before regression: a Rauch-Tung-Striebel smoother on the kinematics.

The derivative method ``kalman`` (:class:`KinematicSmoother`) estimates the motion states
(u, v, r) and their time derivatives of one trial from *all* its measured channels, fusing
positions and heading with the velocities through the kinematic relations::

    dpsi/dt = r,    dx/dt = u cos psi - v sin psi,    dy/dt = u sin psi + v cos psi.

Three linear smoothers, each a constant-acceleration model (state: a position-like channel,
its rate and its acceleration, driven by white jerk of spectral density ``q``), run per trial:

1. heading: measured ``psi`` (unwrapped) and ``r``; gives smoothed psi, r and dr/dt;
2. earth x and 3. earth y: measured ``x``, ``y`` and the earth-frame velocities rotated from the
   measured ``u, v`` with the smoothed heading (their noise variances rotated alike; the small
   correlation between the two earth axes is neglected).

The body-frame states follow by rotating back, ``u = xd cos psi + yd sin psi``,
``v = -xd sin psi + yd cos psi``, and the accelerations by differentiating that rotation,
``du/dt = xdd cos psi + ydd sin psi + r v``, ``dv/dt = -xdd sin psi + ydd cos psi - r u``.
So states and accelerations come from one consistent estimate, as in the EKF + RTS smoother
before least squares of Alexandersson, Mao & Ringsberg (2022), Ocean Eng. 266:112940 (theirs
smooths on the full ship model; this one only on the kinematics, so no coefficient is assumed).

A rate may be unmeasured: :func:`estimate_motion` runs the same smoothers on what a source has
(the heading smoother on psi alone when r is missing, the x and y smoothers on the positions
alone when u, v are missing), which is how the importer fills those channels.

Noise levels: each channel's white-noise standard deviation is given (``sigma``) or estimated
from the data by :func:`shipid.noise.noise_sigma` (the normalised median absolute third
difference, robust to quantised records; a smooth signal's third difference at 2 Hz is far below
the noise of interest); the jerk density ``q`` of each smoother maximises the Kalman filter's
likelihood of the measurements (bounded search over log q).

Why no library: ``filterpy`` (the well-kept Kalman package on PyPI) runs its filter and RTS
smoother step by step in Python and has no likelihood-based noise tuning; the model here is
linear with 3 states and 2 measurements, so a compiled 90-line filter-smoother (numba, as the
simulator) is both shorter to verify and about a hundred times faster, which matters in the
noise study's likelihood searches.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from shipid.errors import InputError
from shipid.identification.derivatives import DerivativeEstimate
from shipid.noise import MOTION, noise_sigma

CHANNELS = MOTION
"""Trial columns the smoother reads, in the order of its ``signals``."""

UNIFORM = 0.01
"""Largest departure of a sampling interval from the median one, as a fraction of it."""

_LOG_Q_RANGE = (-30.0, 3.0)
"""Search interval of ln q around the rough jerk scale of the data (see :func:`_jerk_scale`)."""


def constant_acceleration(dt: float, q: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Transition matrix and process noise covariance of the white-jerk model over ``dt`` s.

    Returns
    -------
    F, Q : ndarray, shape (3, 3)
        For the state (p, dp/dt, d2p/dt2) and jerk spectral density ``q`` (units of p^2/s^5).
    """
    F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    Q = q * np.array(
        [
            [dt**5 / 20, dt**4 / 8, dt**3 / 6],
            [dt**4 / 8, dt**3 / 3, dt**2 / 2],
            [dt**3 / 6, dt**2 / 2, dt],
        ]
    )
    return F, Q


# The kernels below are written out in scalars and 3-element loops, the RTS step's symmetric
# 3x3 solve by hand (L D L', no square roots, no pivoting: the predicted covariance is positive
# definite): numba compiles np.linalg, `@` and whole-array assignments, with their shape checks
# and error messages, in seconds (the kernel written with them took 9-10 s, these under 2 s).


@njit(cache=True, error_model="numpy")
def _filter_smooth(z, variance, F, Q, x0, P0):
    """Kalman filter and RTS smoother measuring the first m (1 or 2) of three states.

    z, variance : (n, m) measurements and their noise variances; F, Q : (3, 3) transition and
    process noise; x0 (3,), P0 (3, 3) : the first sample's prior.  Returns the smoothed states
    (n, 3) and the log-likelihood of the measurements.
    """
    n = z.shape[0]
    xp, xf = np.empty((n, 3)), np.empty((n, 3))  # predicted, filtered (xp[0], Pp[0] unused)
    Pp, Pf = np.empty((n, 3, 3)), np.empty((n, 3, 3))
    loglik = _update(z[0], variance[0], x0, P0, xf[0], Pf[0])
    for k in range(1, n):
        _predict(F, Q, xf[k - 1], Pf[k - 1], xp[k], Pp[k])
        loglik += _update(z[k], variance[k], xp[k], Pp[k], xf[k], Pf[k])
    xs, gap = xf.copy(), np.empty(3)
    for k in range(n - 2, -1, -1):
        _smooth_step(F, Pf[k], xp[k + 1], Pp[k + 1], xs[k + 1], xs[k], gap)
    return xs, loglik


@njit(cache=True, error_model="numpy")
def _predict(F, Q, x, P, x_next, P_next):
    """x_next = F x and P_next = F P F' + Q (all 3 states)."""
    for i in range(3):
        x_next[i] = F[i, 0] * x[0] + F[i, 1] * x[1] + F[i, 2] * x[2]
        for j in range(3):
            total = Q[i, j]
            for b in range(3):
                total += (F[i, 0] * P[0, b] + F[i, 1] * P[1, b] + F[i, 2] * P[2, b]) * F[j, b]
            P_next[i, j] = total


@njit(cache=True, error_model="numpy")
def _update(z, variance, x, P, x_new, P_new):
    """Measurement update of prior (x, P) by z (m,) of variances (m,), m = 1 or 2, into
    (x_new, P_new); returns the measurement's log-likelihood."""
    m = z.shape[0]
    s00 = P[0, 0] + variance[0]
    e0 = z[0] - x[0]
    if m == 2:  # the 2x2 innovation covariance inverted by hand
        s01, s10, s11 = P[0, 1], P[1, 0], P[1, 1] + variance[1]
        det = s00 * s11 - s01 * s10
        i00, i01, i10, i11 = s11 / det, -s01 / det, -s10 / det, s00 / det
        e1 = z[1] - x[1]
    else:  # no second measurement: its gain column is zero
        det = s00
        i00, i01, i10, i11 = 1.0 / det, 0.0, 0.0, 0.0
        e1 = 0.0
    for i in range(3):
        k0 = P[i, 0] * i00 + P[i, 1] * i10
        k1 = P[i, 0] * i01 + P[i, 1] * i11
        x_new[i] = x[i] + k0 * e0 + k1 * e1
        for j in range(3):
            P_new[i, j] = P[i, j] - (k0 * P[0, j] + k1 * P[1, j])
    for i in range(3):
        for j in range(i):
            P_new[i, j] = P_new[j, i] = 0.5 * (P_new[i, j] + P_new[j, i])
    weighted = e0 * (i00 * e0 + i01 * e1) + e1 * (i10 * e0 + i11 * e1)
    return -0.5 * (math.log(det) + weighted + m * math.log(2.0 * math.pi))


@njit(cache=True, error_model="numpy")
def _smooth_step(F, P, x_pred, P_pred, x_next, x, gap):
    """RTS step: x (3,), filtered on entry, += P F' P_pred^-1 (x_next - x_pred), with P (3, 3)
    its filtered covariance, (x_pred, P_pred) the next sample's prediction and x_next its
    smoothed state; gap (3,) is workspace."""
    for i in range(3):
        gap[i] = x_next[i] - x_pred[i]
    _solve_symmetric(P_pred, gap)
    b0 = F[0, 0] * gap[0] + F[1, 0] * gap[1] + F[2, 0] * gap[2]
    b1 = F[0, 1] * gap[0] + F[1, 1] * gap[1] + F[2, 1] * gap[2]
    b2 = F[0, 2] * gap[0] + F[1, 2] * gap[1] + F[2, 2] * gap[2]
    for i in range(3):
        x[i] += P[i, 0] * b0 + P[i, 1] * b1 + P[i, 2] * b2


@njit(cache=True, error_model="numpy")
def _solve_symmetric(A, b):
    """Overwrite b (3,) with A^-1 b for a symmetric positive definite A (3, 3): A = L D L'."""
    d0 = A[0, 0]
    l10, l20 = A[1, 0] / d0, A[2, 0] / d0
    d1 = A[1, 1] - l10 * l10 * d0
    l21 = (A[2, 1] - l20 * l10 * d0) / d1
    d2 = A[2, 2] - l20 * l20 * d0 - l21 * l21 * d1
    b[1] -= l10 * b[0]
    b[2] -= l20 * b[0] + l21 * b[1]
    b[0], b[1], b[2] = b[0] / d0, b[1] / d1, b[2] / d2
    b[1] -= l21 * b[2]
    b[0] -= l10 * b[1] + l20 * b[2]


def _jerk_scale(rate: NDArray[np.float64], dt: float) -> float:
    """Rough jerk spectral density of the data: mean squared second difference of the rate."""
    second = np.diff(rate, n=2) / dt**2
    return float(np.mean(second * second)) * dt + 1e-300


def smooth_channel(
    z: NDArray[np.float64], variance: NDArray[np.float64], dt: float
) -> NDArray[np.float64]:
    """Smoothed (p, dp/dt, d2p/dt2) from measured p (and dp/dt), the jerk density by likelihood.

    Parameters
    ----------
    z : ndarray, shape (n, 2) or (n, 1)
        Measured p and dp/dt, or p alone (its rate then starts from the first difference).
    variance : ndarray, same shape as z
        Their white-noise variances.
    dt : float
        Sampling interval, s.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    rate = z[:, 1] if z.shape[1] == 2 else np.diff(z[:, 0]) / dt
    x0 = np.array([z[0, 0], rate[0], 0.0])
    spread = np.array([np.std(z[:, 0]), np.std(rate), np.std(np.diff(rate)) / dt])
    P0 = np.diag((spread + np.sqrt(variance[0].max())) ** 2 + 1e-300)
    scale = math.log(_jerk_scale(rate, dt))

    def run(log_q: float) -> tuple[NDArray[np.float64], float]:
        F, Q = constant_acceleration(dt, math.exp(log_q))
        states, loglik = _filter_smooth(z, variance, F, Q, x0, P0)
        return states, loglik

    best = minimize_scalar(
        lambda log_q: -run(log_q)[1],
        bounds=(scale + _LOG_Q_RANGE[0], scale + _LOG_Q_RANGE[1]),
        method="bounded",
        options={"xatol": 0.05},
    )
    return run(float(best.x))[0]


@dataclass(frozen=True)
class KinematicSmoother:
    """The ``kalman`` derivative method (see the module docstring).

    Attributes
    ----------
    sigma : Mapping[str, float], optional
        White-noise standard deviation of some of :data:`CHANNELS` (SI units, rad); the others
        are estimated from the data by :func:`shipid.noise.noise_sigma`.
    trim : int
        Samples dropped at each end of a trial (the smoother has no end bias, but its end
        estimates rest on one side's data only).
    """

    sigma: Mapping[str, float] = field(default_factory=dict)
    trim: int = 2
    channels: ClassVar[tuple[str, ...]] = CHANNELS

    def __post_init__(self) -> None:
        unknown = sorted(set(self.sigma) - set(CHANNELS))
        if unknown:
            raise InputError(f"kalman sigma for unknown channel(s) {', '.join(unknown)}")
        if not all(math.isfinite(s) and s > 0 for s in self.sigma.values()):
            raise InputError("kalman sigma values must be positive numbers")
        if self.trim < 0:
            raise InputError(f"kalman trim must be >= 0, got {self.trim}")

    @property
    def min_samples(self) -> int:
        return 2 * self.trim + 8

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        """Smoothed u, v, r and their derivatives from ``signals`` (n, 6) of :data:`CHANNELS`."""
        measured = dict(zip(CHANNELS, signals.T, strict=True))
        measured["psi"] = np.unwrap(measured["psi"])
        sigma = {c: self.sigma.get(c) or noise_sigma(measured[c]) for c in CHANNELS}
        values, rates = _smooth_motion(measured, sigma, dt)
        kept = np.arange(self.trim, len(signals) - self.trim)
        return DerivativeEstimate(kept, values[kept], rates[kept])


def estimate_motion(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    psi: NDArray[np.float64],
    u: NDArray[np.float64] | None = None,
    v: NDArray[np.float64] | None = None,
    r: NDArray[np.float64] | None = None,
    source: str = "trial",
) -> dict[str, NDArray[np.float64]]:
    """The unmeasured ones of u, v (body-fixed, m/s) and r (rad/s), estimated by the smoother.

    The three smoothers of the module docstring run on what is measured: the heading on psi
    (rad) and r when given, psi alone otherwise; earth x and y (m) on the positions and the
    rotated u, v when given, on the positions alone otherwise.  Each channel's noise comes from
    :func:`shipid.noise.noise_sigma`.  t (s) must be uniformly sampled; all arrays shape (n,).

    Returns
    -------
    dict
        Channel name -> estimate, shape (n,), for each of u, v, r given as None.

    Raises
    ------
    InputError
        When only one of u, v is given, or the time (named by ``source``) is not uniform.
    """
    if (u is None) != (v is None):
        raise InputError(f"{source}: u and v must be measured together or both estimated")
    missing = [c for c, value in (("u", u), ("v", v), ("r", r)) if value is None]
    intervals = np.diff(t)
    dt = float(np.median(intervals))
    if np.max(np.abs(intervals - dt)) > UNIFORM * dt:
        raise InputError(
            f"{source}: estimating {', '.join(missing)} needs uniformly sampled time; the "
            f"intervals range over {np.min(intervals):.4g}-{np.max(intervals):.4g} s"
        )
    given = {"x": x, "y": y, "psi": np.unwrap(psi), "u": u, "v": v, "r": r}
    measured = {c: value for c, value in given.items() if value is not None}
    sigma = {c: noise_sigma(value) for c, value in measured.items()}
    values, _ = _smooth_motion(measured, sigma, dt)
    return {c: values[:, ("u", "v", "r").index(c)] for c in missing}


def _smooth_motion(
    measured: Mapping[str, NDArray[np.float64]], sigma: Mapping[str, float], dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Smoothed (u, v, r) and (du/dt, dv/dt, dr/dt), shapes (n, 3), from the channels of
    :data:`CHANNELS` (r, or u and v, absent when not measured) with white-noise ``sigma``."""
    ones = np.ones(len(measured["psi"]))

    def smooth(channel: str, rate: NDArray[np.float64] | None = None, rate_variance=None):
        z, variance = [measured[channel]], [ones * sigma[channel] ** 2]
        if rate is not None:
            z.append(rate)
            variance.append(rate_variance)
        return smooth_channel(np.column_stack(z), np.column_stack(variance), dt)

    r_m = measured.get("r")
    heading = smooth("psi", r_m, None if r_m is None else ones * sigma["r"] ** 2)
    psi, r, rdot = heading.T
    c, s = np.cos(psi), np.sin(psi)
    u_m, v_m = measured.get("u"), measured.get("v")
    if u_m is None or v_m is None:
        along_x, along_y = smooth("x"), smooth("y")
    else:
        var_u, var_v = sigma["u"] ** 2, sigma["v"] ** 2
        along_x = smooth("x", c * u_m - s * v_m, c * c * var_u + s * s * var_v)
        along_y = smooth("y", s * u_m + c * v_m, s * s * var_u + c * c * var_v)
    (_, xd, xdd), (_, yd, ydd) = along_x.T, along_y.T
    u, v = c * xd + s * yd, -s * xd + c * yd
    udot, vdot = c * xdd + s * ydd + r * v, -s * xdd + c * ydd - r * u
    return np.column_stack([u, v, r]), np.column_stack([udot, vdot, rdot])

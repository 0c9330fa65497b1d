"""The ``kalman`` derivative method: RTS smoothing of the kinematics before regression."""

import math
from functools import cache

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import KinematicSmoother, build_problem, derivative_estimator
from shipid.identification.state_estimation import (
    _filter_smooth,
    _jerk_scale,
    constant_acceleration,
)
from shipid.manoeuvres import Turning, ZigZag
from shipid.noise import NoiseModel, noise_sigma
from shipid.simulate import simulate
from support import mariner

DURATION = 200.0


@cache
def record(kind: str, rate: float):
    manoeuvre = (
        ZigZag(math.radians(20), math.radians(20))
        if kind == "zigzag"
        else Turning(math.radians(35))
    )
    return simulate(mariner(), manoeuvre, duration=DURATION, rate=rate)


@cache
def true_rates(kind: str) -> np.ndarray:
    """du/dt, dv/dt, dr/dt at the 2 Hz samples: 5-point differences of a 20 Hz record."""
    fine = record(kind, 20.0)
    estimate = derivative_estimator("central4")(np.column_stack([fine.u, fine.v, fine.r]), 0.05)
    rates = np.full((len(fine), 3), np.nan)
    rates[estimate.kept] = estimate.rates
    return rates[::10]


def relative_rate_error(name: str, kind: str, level: float, seed: int) -> np.ndarray:
    """RMS error of each estimated rate over the RMS of the true rate (interior samples)."""
    noisy = NoiseModel(relative=level).apply(record(kind, 2.0), seed)
    estimator = derivative_estimator(name)
    channels = getattr(estimator, "channels", ("u", "v", "r"))
    estimate = estimator(np.column_stack([getattr(noisy, c) for c in channels]), 0.5)
    truth = true_rates(kind)
    error = (estimate.rates - truth[estimate.kept])[5:-5]
    return np.sqrt(np.mean(error**2, axis=0) / np.nanmean(truth**2, axis=0))


def test_kalman_is_registered_and_reads_all_kinematic_channels():
    estimator = derivative_estimator("kalman", trim=1)
    assert isinstance(estimator, KinematicSmoother)
    assert estimator.channels == ("x", "y", "psi", "u", "v", "r")
    problem = build_problem([record("turning", 2.0)], mariner(), estimator)
    assert problem.derivative == "kalman(sigma={}, trim=1)"
    assert problem.n_samples == len(record("turning", 2.0)) - 2


@pytest.mark.parametrize("seed", [1, 2])
def test_smoother_beats_finite_differences_on_noisy_data_and_compares_with_spline(seed):
    kalman = relative_rate_error("kalman", "zigzag", 0.01, seed)
    central4 = relative_rate_error("central4", "zigzag", 0.01, seed)
    spline = relative_rate_error("spline", "zigzag", 0.01, seed)
    assert np.all(kalman < 0.3 * central4)
    # measured: the GCV spline's rates are about twice as accurate as the smoother's here
    assert np.all(kalman < 3 * spline)


def test_smoother_keeps_clean_data_clean():
    assert np.all(relative_rate_error("kalman", "turning", 0.0, 0) < 1e-3)


def test_given_sigma_is_used_and_bad_settings_are_input_errors():
    noisy = NoiseModel(relative=0.01).apply(record("zigzag", 2.0), 3)
    signals = np.column_stack([getattr(noisy, c) for c in KinematicSmoother.channels])
    estimated = KinematicSmoother()(signals, 0.5)
    given = KinematicSmoother(sigma={"r": 1e-6})(signals, 0.5)
    assert not np.allclose(estimated.rates[:, 2], given.rates[:, 2])
    for options in ({"sigma": {"w": 1.0}}, {"sigma": {"u": -1.0}}, {"trim": -1}):
        with pytest.raises(InputError):
            derivative_estimator("kalman", **options)


def reference_filter_smooth(z, variance, F, Q, x0, P0):
    """The kernel's filter and RTS smoother in textbook form: NumPy, np.linalg, float64."""
    n, m = z.shape
    H = np.eye(3)[:m]
    x, P, loglik = x0, P0, 0.0
    predicted, filtered = [], []
    for k in range(n):
        if k > 0:
            x, P = F @ x, F @ P @ F.T + Q
        predicted.append((x, P))
        S = H @ P @ H.T + np.diag(variance[k])
        e = z[k] - H @ x
        K = P @ H.T @ np.linalg.inv(S)
        x, P = x + K @ e, P - K @ H @ P
        P = 0.5 * (P + P.T)
        filtered.append((x, P))
        _, log_det = np.linalg.slogdet(S)
        loglik -= 0.5 * (log_det + e @ np.linalg.solve(S, e) + m * math.log(2 * math.pi))
    smoothed = [filtered[-1][0]]
    for k in range(n - 2, -1, -1):
        (x, P), (x_next, P_next) = filtered[k], predicted[k + 1]
        gain = P @ F.T @ np.linalg.inv(P_next)
        smoothed.append(x + gain @ (smoothed[-1] - x_next))
    return np.array(smoothed[::-1]), loglik


def random_case(seed: int, m: int):
    """Random walk measurements, noise variances, jerk density, interval and prior."""
    rng = np.random.default_rng(seed)
    n = 80
    z = np.cumsum(rng.normal(size=(n, m)), axis=0)
    variance = rng.uniform(0.01, 1.0, size=(n, m))
    F, Q = constant_acceleration(rng.uniform(0.1, 1.0), 10 ** rng.uniform(-4.0, 0.0))
    A = rng.normal(size=(3, 3))
    return z, variance, F, Q, rng.normal(size=3), A @ A.T + np.eye(3)


def recorded_cases(kind: str, m: int):
    """Noisy (1 %) records of a manoeuvre as the smoother sees them: heading (and yaw rate),
    earth x (and its rate), prior from the data, jerk densities around the data's scale."""
    noisy = NoiseModel(relative=0.01).apply(record(kind, 2.0), 5)
    psi = np.unwrap(noisy.psi)
    xd = noisy.u * np.cos(psi) - noisy.v * np.sin(psi)
    dt = 0.5
    for channel, rate in ((psi, noisy.r), (noisy.x, xd)):
        columns = [channel, rate][:m]
        z = np.column_stack(columns)
        variance = np.column_stack([np.full(len(c), noise_sigma(c) ** 2) for c in columns])
        spread = np.array([np.std(channel), np.std(rate), np.std(np.diff(rate)) / dt])
        P0 = np.diag((spread + np.sqrt(variance[0].max())) ** 2)
        x0 = np.array([channel[0], rate[0], 0.0])
        for log_factor in (-9.0, -6.0, -3.0, 0.0):
            F, Q = constant_acceleration(dt, _jerk_scale(rate, dt) * math.exp(log_factor))
            yield z, variance, F, Q, x0, P0


@pytest.mark.parametrize("m", [1, 2])
def test_kernel_matches_a_numpy_reference_of_the_same_filter_and_smoother(m):
    cases = [random_case(seed, m) for seed in range(4)]
    cases += [c for kind in ("zigzag", "turning") for c in recorded_cases(kind, m)]
    for case in cases:
        states, loglik = _filter_smooth(*case)
        expected, expected_loglik = reference_filter_smooth(*case)
        scale = np.max(np.abs(expected), axis=0)
        assert np.max(np.abs(states - expected) / scale) < 1e-9
        assert abs(loglik - expected_loglik) < 1e-9 * abs(expected_loglik)

"""The ``kalman`` derivative method: RTS smoothing of the kinematics before regression."""

import math
from functools import cache

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import KinematicSmoother, build_problem, derivative_estimator
from shipid.manoeuvres import Turning, ZigZag
from shipid.noise import NoiseModel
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

"""delta_c reconstruction on rudder signals of shipid's simulator, with noise and rounding."""

from __future__ import annotations

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.io import reconstruct_command
from shipid.manoeuvres import Turning, ZigZag
from shipid.ship import load_ship
from shipid.simulate import simulate

MANOEUVRES = {
    "zigzag 10/10": ZigZag(np.radians(10), np.radians(10), execute_time=13.3),
    "zigzag 20/20 port": ZigZag(np.radians(20), np.radians(20), first="port", execute_time=7.0),
    "turn 35": Turning(np.radians(35), "starboard", execute_time=20.1),
}
NEUTRAL = np.radians(-0.9)


def _three_digits(values: np.ndarray) -> np.ndarray:
    """The values printed with three significant digits (%.2E), as in the MARIN files."""
    return np.array([float(f"{v:.2E}") for v in values])


@pytest.fixture(scope="module")
def simulated():
    trials = simulate(load_ship("mariner"), list(MANOEUVRES.values()), duration=300, rate=5)
    return dict(zip(MANOEUVRES, trials, strict=True))


@pytest.mark.parametrize("noise_deg", [0.0, 0.05])
@pytest.mark.parametrize("name", list(MANOEUVRES))
def test_orders_neutral_and_execute_from_noisy_rounded_rudder(simulated, name, noise_deg):
    trial = simulated[name]
    noise = np.random.default_rng(1).standard_normal(len(trial))
    measured_deg = np.degrees(trial.delta + NEUTRAL) + noise_deg * noise
    command = reconstruct_command(trial.t, np.radians(_three_digits(measured_deg)))
    truth = trial.delta_c + NEUTRAL
    steps = np.flatnonzero(np.diff(command)) + 1
    true_steps = np.flatnonzero(np.diff(truth)) + 1
    assert len(steps) == len(true_steps)
    assert np.all(np.abs(trial.t[steps] - trial.t[true_steps]) <= 1.01 / 5)  # one sample
    np.testing.assert_allclose(np.degrees(command[steps]), np.degrees(truth[true_steps]), atol=0.1)
    assert abs(np.degrees(command[0] - NEUTRAL)) < 0.05  # the neutral offset is kept


def test_a_rudder_at_rest_has_no_activity():
    t = np.arange(600) * 0.5
    delta = np.radians(-1.0 + 0.05 * np.random.default_rng(2).standard_normal(len(t)))
    with pytest.raises(InputError, match=r"run7: no rudder activity .* range is 0\.\d+ deg"):
        reconstruct_command(t, delta, source="run7")


def test_orders_smaller_than_min_step_are_noise():
    t = np.arange(400) * 0.5
    delta = np.radians(np.clip((t - 50) * 2.0, 0, 0.5))  # a half-degree move
    with pytest.raises(InputError, match="no rudder activity"):
        reconstruct_command(t, delta)
    command = reconstruct_command(t, delta, min_step=np.radians(0.2))
    assert np.degrees(command[-1]) == pytest.approx(0.5)


@pytest.mark.parametrize("rate_deg_s", [2.32, 2.5, 5.0])
def test_command_steps_at_the_last_sample_before_the_ramp(rate_deg_s):
    """At 1 Hz the smoothed rate starts a ramp's core a sample early, while the rudder still
    rests: the command must not step before the rudder leaves its plateau."""
    t = np.arange(200.0)
    ramps = np.clip((t - 60) * rate_deg_s, 0, 10) + np.clip((120 - t) * rate_deg_s, -20, 0)
    command = reconstruct_command(t, np.radians(ramps))
    steps = np.flatnonzero(np.diff(command)) + 1
    np.testing.assert_array_equal(steps, [60, 120])  # delta is still 0 and 10 deg there

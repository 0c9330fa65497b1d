"""Rudder reconstruction: order times solved from the actuator's ramps reproduce the record."""

import math

import numpy as np
import pytest

from shipid.identification.rudder import actuator_response, reconstruct_rudder, rudder_orders
from shipid.manoeuvres import RudderSequence, Turning, ZigZag
from shipid.simulate import initial_state, simulate

rad = math.radians
ZIGZAGS = [
    ZigZag(rad(20), rad(20), execute_time=3.3),
    ZigZag(rad(10), rad(10), first="port"),
    ZigZag(rad(30), rad(5), execute_time=1.7),
]


def replay(ship, trial, sequence, rate=2.0):
    return simulate(
        ship,
        sequence,
        duration=trial.t[-1] + 0.5,
        rate=rate,
        initial=initial_state(trial, ship, 0),
    )


@pytest.fixture(scope="module")
def records(mariner):
    return simulate(mariner, ZIGZAGS, duration=150, rate=2)


@pytest.fixture(scope="module")
def fine_records(mariner):
    return simulate(mariner, ZIGZAGS, duration=150, rate=40)


def test_orders_fall_between_samples(mariner, records):
    """The test is not trivial: reversals are not on the 2 Hz grid."""
    for trial in records:
        times = reconstruct_rudder(trial, mariner.rudder).time
        assert len(times) >= 3
        offsets = np.abs(times * 2 - np.round(times * 2))
        assert np.max(offsets) > 0.05


def test_reconstructed_input_reproduces_the_measured_rudder(mariner, records):
    for trial in records:
        sequence = reconstruct_rudder(trial, mariner.rudder)
        assert np.max(np.abs(replay(mariner, trial, sequence).delta - trial.delta)) < 1e-6


def test_reconstruction_beats_hold_and_linear_interpolation(mariner, records, fine_records):
    """Between samples (at 40 Hz) against a zero-order hold on delta_c and linear delta."""
    for trial, fine in zip(records, fine_records, strict=True):
        ours = replay(mariner, trial, reconstruct_rudder(trial, mariner.rudder), rate=40)
        hold = replay(mariner, trial, RudderSequence(trial.t, trial.delta_c), rate=40)
        inside = fine.t <= trial.t[-1]
        linear = np.interp(fine.t[inside], trial.t, trial.delta)
        error = np.max(np.abs(ours.delta - fine.delta))
        assert error < 1e-6
        assert np.max(np.abs(hold.delta - fine.delta)) > 1000 * error
        assert np.max(np.abs(linear - fine.delta[inside])) > 1000 * error


def test_order_times_robust_to_rudder_noise(mariner, records):
    """0.1 deg encoder noise on delta moves the solved times by a few hundredths of a second."""
    rng = np.random.default_rng(3)
    for trial in records:
        data = trial.data.copy()
        data[:, 7] += rng.normal(0.0, rad(0.1), len(trial))
        noisy = type(trial)(data, name=trial.name)
        clean_times = reconstruct_rudder(trial, mariner.rudder).time
        noisy_times = reconstruct_rudder(noisy, mariner.rudder).time
        assert np.max(np.abs(noisy_times - clean_times)) < 0.03


def test_turn_executed_at_the_first_sample(mariner):
    trial = simulate(mariner, Turning(rad(35)), duration=30, rate=2)
    assert rudder_orders(trial) == [(0, float(trial.delta_c[0]))]
    sequence = reconstruct_rudder(trial, mariner.rudder)
    np.testing.assert_array_equal(sequence.time, [0.0])
    assert np.max(np.abs(replay(mariner, trial, sequence).delta - trial.delta)) < 1e-12


def test_actuator_response_ramps_then_lags(mariner):
    rudder = mariner.rudder
    elapsed = np.array([0.0, 1.0, 5.0, 7.0])
    angle = actuator_response(0.0, rad(30), elapsed, rudder)
    # 30 deg at 5 deg/s: on the rate limit until 5 deg short (5 s), then exp(-(t - 5) / 1 s)
    np.testing.assert_allclose(angle[:3], np.radians([0.0, 5.0, 25.0]))
    np.testing.assert_allclose(angle[3], rad(30 - 5 * math.exp(-2.0)))


def test_closed_form_actuator_agrees_with_the_simulated_one(mariner):
    """The reconstruction's closed-form response and the kernel's integrated actuator are two
    models of one rudder: after each order they must give the same angle."""
    orders = np.array([0.0, 1.3, 21.7])  # s: off the sample grid
    commands = np.radians([0.0, 30.0, -10.0])
    sequence = RudderSequence(orders, commands, interpolation="previous")
    trial = simulate(mariner, sequence, duration=40, rate=40)
    for k, (order, command) in enumerate(zip(orders[1:], commands[1:], strict=True), start=1):
        stop = orders[k + 1] if k + 1 < len(orders) else trial.t[-1] + 1
        after = (trial.t >= order) & (trial.t < stop)
        start = float(np.interp(order, trial.t, trial.delta))
        expected = actuator_response(start, command, trial.t[after] - order, mariner.rudder)
        np.testing.assert_allclose(trial.delta[after], expected, rtol=0, atol=rad(1e-6))

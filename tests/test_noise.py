import math

import numpy as np
import pytest

from shipid import InputError, ZigZag, simulate
from shipid.noise import MOTION, SENSOR, NoiseModel, estimate_noise, noise_sigma, parse_noise


@pytest.fixture(scope="module")
def clean(mariner):
    return simulate(mariner, ZigZag(math.radians(20), math.radians(20)), duration=600, rate=10)


def test_relative_noise_has_the_requested_size(clean):
    noisy = parse_noise("relative:0.01").apply(clean, seed=7)
    for channel in MOTION:
        added = getattr(noisy, channel) - getattr(clean, channel)
        expected = 0.01 * np.std(getattr(clean, channel))
        assert np.std(added) == pytest.approx(expected, rel=0.05)
        assert abs(np.mean(added)) < 4 * expected / math.sqrt(len(clean))
    np.testing.assert_array_equal(noisy.delta, clean.delta)  # relative noise leaves the rudder
    np.testing.assert_array_equal(noisy.delta_c, clean.delta_c)
    np.testing.assert_array_equal(noisy.t, clean.t)
    np.testing.assert_allclose(noisy.U, np.hypot(noisy.u, noisy.v))


def test_sensor_preset_and_drift(clean):
    noisy = parse_noise("sensor").apply(clean, seed=1)
    assert np.std(noisy.x - clean.x) == pytest.approx(SENSOR["x"], rel=0.05)
    assert np.std(noisy.delta - clean.delta) == pytest.approx(SENSOR["delta"], rel=0.05)
    drifting = NoiseModel(drift={"psi": (0.0, 1e-4)}).apply(clean, seed=3)
    added = drifting.psi - clean.psi
    rate = np.polyfit(clean.t, added, 1)[0]
    assert added[0] == 0 and rate != 0
    np.testing.assert_allclose(added, rate * clean.t, atol=1e-12)
    assert not np.array_equal(parse_noise("sensor+drift").apply(clean, seed=1).psi, noisy.psi)


def test_same_seed_same_record_bit_for_bit(clean):
    model = parse_noise("relative:0.02")
    assert np.array_equal(model.apply(clean, seed=5).data, model.apply(clean, seed=5).data)
    assert not np.array_equal(model.apply(clean, seed=5).data, model.apply(clean, seed=6).data)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("gaussian", "unknown noise spec"),
        ("relative:-0.1", "non-negative"),
        ("relative:abc", "needs a number"),
        ("sensor:2", "unknown noise spec"),
    ],
)
def test_bad_noise_specs(spec, message):
    with pytest.raises(InputError, match=message):
        parse_noise(spec)


def test_bad_models_and_seeds(clean):
    with pytest.raises(InputError, match="unknown channel"):
        NoiseModel(sigma={"z": 1.0})
    with pytest.raises(InputError, match="non-negative"):
        NoiseModel(sigma={"x": -1.0})
    with pytest.raises(InputError, match="seed must be an integer"):
        parse_noise("sensor").apply(clean, seed=1.5)


def test_noise_sigma_spec_converts_units_and_names_mistakes():
    from shipid.noise import parse_noise_sigma

    sigma = parse_noise_sigma("psi=0.1deg, r=0.02deg/s, x=0.5m, u=0.01")
    assert sigma == pytest.approx(
        {"psi": np.radians(0.1), "r": np.radians(0.02), "x": 0.5, "u": 0.01}
    )
    for spec, message in [
        ("q=1", "channel of x, y, u, v, psi, r"),
        ("psi=0.1grad", "unit of rad, deg"),
        ("psi=-1deg", "positive"),
        ("psi=1,psi=2", "each channel once"),
        (" , ", "at least one"),
    ]:
        with pytest.raises(InputError, match=message):
            parse_noise_sigma(spec)


def test_noise_sigma_recovers_white_noise_on_a_smooth_signal():
    t = np.arange(0, 300, 0.5)
    smooth = 50 * np.sin(t / 40)
    noisy = smooth + np.random.default_rng(5).normal(0, 0.2, len(t))
    assert noise_sigma(noisy) == pytest.approx(0.2, rel=0.1)


def test_noise_of_a_quantised_record_is_its_rounding_not_zero():
    # a track printed to 10 m (as MARIN's positions above 1000 m): most third differences are
    # exactly zero, so their median is; the level must be that of the rounding (q / sqrt(12))
    t = np.arange(4000) * 0.135
    track = 8.0 * t + 50 * np.sin(t / 60)
    level = noise_sigma(np.round(track, -1))
    assert 0.3 * 10 / np.sqrt(12) < level < 2 * 10 / np.sqrt(12)


def test_noise_estimate_matches_the_added_noise(mariner):
    trial = simulate(mariner, ZigZag(math.radians(20), math.radians(20)), duration=120, rate=2)
    model = parse_noise("relative:0.01")
    estimated = estimate_noise(model.apply(trial, seed=5))
    for channel, sigma in model.white_sigma(trial).items():
        assert estimated[channel] == pytest.approx(sigma, rel=0.25), channel

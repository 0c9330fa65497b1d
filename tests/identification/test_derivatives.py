"""Acceleration estimators: orders of accuracy, dropped samples, registry."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import DERIVATIVES, derivative_estimator

DT = 0.5
N = 41


def _signals(powers):
    t = DT * np.arange(N)
    return t, np.column_stack([t**p for p in powers])


@pytest.mark.parametrize(
    ("name", "exact_degree", "dropped"),
    [
        ("euler", 1, (0, 1)),
        ("central", 2, (1, 1)),
        ("central4", 4, (2, 2)),
    ],
)
def test_finite_differences_are_exact_to_their_degree_and_drop_their_stencil(
    name, exact_degree, dropped
):
    t, x = _signals(range(exact_degree + 1))
    estimate = derivative_estimator(name)(x, DT)
    np.testing.assert_array_equal(estimate.kept, np.arange(dropped[0], N - dropped[1]))
    expected = np.column_stack(
        [p * t[estimate.kept] ** max(p - 1, 0) for p in range(exact_degree + 1)]
    )
    np.testing.assert_allclose(estimate.rates, expected, rtol=1e-10, atol=1e-9)
    np.testing.assert_array_equal(estimate.values, x[estimate.kept])
    # one degree more is no longer exact
    _, higher = _signals([exact_degree + 1])
    rates = derivative_estimator(name)(higher, DT).rates[:, 0]
    truth = (exact_degree + 1) * t[estimate.kept] ** exact_degree
    assert np.max(np.abs(rates - truth)) > 1e-6


def test_euler_is_the_papers_forward_difference():
    x = np.array([[1.0], [3.0], [7.0]])
    estimate = derivative_estimator("euler")(x, 0.5)
    np.testing.assert_array_equal(estimate.rates[:, 0], [4.0, 8.0])
    np.testing.assert_array_equal(estimate.kept, [0, 1])


def test_central4_converges_at_fourth_order():
    errors = []
    for dt in (0.4, 0.2):
        t = dt * np.arange(200)
        estimate = derivative_estimator("central4")(np.sin(t)[:, None], dt)
        errors.append(np.max(np.abs(estimate.rates[:, 0] - np.cos(t[estimate.kept]))))
    assert 14 < errors[0] / errors[1] < 18


def test_savgol_exact_for_its_order_and_drops_half_a_window():
    t, x = _signals(range(4))
    estimate = derivative_estimator("savgol", window=9, order=3)(x, DT)
    np.testing.assert_array_equal(estimate.kept, np.arange(4, N - 4))
    expected = np.column_stack([p * t[estimate.kept] ** max(p - 1, 0) for p in range(4)])
    np.testing.assert_allclose(estimate.rates, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(estimate.values, x[estimate.kept], rtol=1e-9, atol=1e-9)


def test_smoothing_states_can_be_switched_off():
    rng = np.random.default_rng(0)
    x = np.sin(DT * np.arange(N))[:, None] + 0.01 * rng.standard_normal((N, 1))
    for name in ("savgol", "spline"):
        raw = derivative_estimator(name, smooth_states=False)(x, DT)
        smooth = derivative_estimator(name)(x, DT)
        np.testing.assert_array_equal(raw.values, x[raw.kept])
        assert not np.allclose(smooth.values, x[smooth.kept])


def test_spline_differentiates_a_noisy_sine_better_than_differences():
    rng = np.random.default_rng(1)
    t = DT * np.arange(400)
    clean = np.sin(0.2 * t)
    noisy = (clean + 1e-3 * rng.standard_normal(len(t)))[:, None]
    spline = derivative_estimator("spline")(noisy, DT)
    central = derivative_estimator("central4")(noisy, DT)
    spline_error = np.abs(spline.rates[:, 0] - 0.2 * np.cos(0.2 * t[spline.kept])).max()
    central_error = np.abs(central.rates[:, 0] - 0.2 * np.cos(0.2 * t[central.kept])).max()
    assert spline_error < central_error / 3
    np.testing.assert_array_equal(spline.kept, np.arange(3, len(t) - 3))


def test_registry_names_and_errors():
    assert set(DERIVATIVES) == {"euler", "central", "central4", "savgol", "spline", "kalman"}
    with pytest.raises(InputError, match="central4"):
        derivative_estimator("fivepoint")
    with pytest.raises(InputError, match="window"):
        derivative_estimator("savgol", window=6)
    with pytest.raises(InputError, match="order"):
        derivative_estimator("savgol", window=5, order=5)
    with pytest.raises(InputError, match="euler"):
        derivative_estimator("euler", window=5)
    with pytest.raises(InputError, match="lam"):
        derivative_estimator("spline", lam=-1.0)

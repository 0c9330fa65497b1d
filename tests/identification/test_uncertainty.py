"""Coefficient uncertainty: Gauss-Newton standard errors, the >100 % flag, bootstrap, tables."""

import json
import math
from functools import cache

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import (
    IdentifiedCoefficients,
    OutputErrorProblem,
    OutputErrorSettings,
    Structured,
    fit_output_error,
)
from shipid.identification.uncertainty import (
    Uncertainty,
    attach,
    bootstrap,
    gauss_newton,
    with_bootstrap,
)
from shipid.manoeuvres import ZigZag
from shipid.noise import parse_noise
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.terms import COEFFICIENT_NAMES

rad = math.radians
NOISE = parse_noise("relative:0.01")


@cache
def noisy_fit():
    """A fit of two noisy 120 s zig-zags, with the true noise levels given."""
    ship = load_ship("mariner")
    clean = simulate(
        ship, [ZigZag(rad(20), rad(20)), ZigZag(rad(10), rad(10), first="port")], duration=120
    )
    assert isinstance(clean, list)
    trials = [NOISE.apply(t, seed=11 + i) for i, t in enumerate(clean)]
    sigma = {
        c: float(np.mean([NOISE.white_sigma(t)[c] for t in clean])) for c in "x y psi u v r".split()
    }
    problem = OutputErrorProblem(trials, ship, OutputErrorSettings(noise=sigma, max_evaluations=8))
    return trials, fit_output_error(ship.coefficient_vector(), problem)


def test_gauss_newton_shapes_and_correlation():
    _, fit = noisy_fit()
    result = gauss_newton(fit)
    n = len(COEFFICIENT_NAMES)
    assert result.standard_error.shape == (n,)
    assert result.correlation.shape == (n, n)
    assert np.all(result.standard_error > 0)
    np.testing.assert_allclose(result.correlation, result.correlation.T, atol=1e-12)
    np.testing.assert_allclose(np.diag(result.correlation), 1.0)
    assert np.all(np.abs(result.correlation) <= 1 + 1e-9)


def test_residual_variance_near_one_with_the_true_noise_levels():
    _, fit = noisy_fit()
    assert gauss_newton(fit).residual_variance == pytest.approx(1.0, abs=0.3)


def test_short_zigzags_leave_some_coefficients_undetermined():
    """Two 120 s zig-zags cannot fix all 40 coefficients; the large forces they can."""
    _, fit = noisy_fit()
    result = gauss_newton(fit)
    assert 0 < len(result.undetermined) < len(COEFFICIENT_NAMES)
    for name in ("Yd", "Nd", "Nr"):
        assert name not in result.undetermined


def test_flag_is_relative_standard_error_above_100_percent():
    values = np.ones(len(COEFFICIENT_NAMES))
    errors = np.full(len(COEFFICIENT_NAMES), 0.5)
    errors[COEFFICIENT_NAMES.index("N0")] = 1.01
    errors[COEFFICIENT_NAMES.index("Y0")] = 1.0  # exactly 100 %: not flagged
    result = Uncertainty(values, errors, np.eye(len(values)), 1.0)
    assert result.undetermined == ("N0",)


def test_attached_uncertainty_shows_in_table_and_json(tmp_path):
    ship = load_ship("mariner")
    _, fit = noisy_fit()
    values = dict(zip(COEFFICIENT_NAMES, map(float, fit.coefficients), strict=True))
    result = attach(IdentifiedCoefficients(values, dict(ship.coefficients)), gauss_newton(fit))
    frame = result.to_frame()
    flagged = frame.index[frame["undetermined"]].tolist()
    assert flagged == list(gauss_newton(fit).undetermined)
    assert "std. error (%)" in result.to_markdown()
    assert "**undetermined**" in result.to_markdown()
    path = tmp_path / "c.json"
    result.write_json(path)
    document = json.loads(path.read_text())["diagnostics"]["uncertainty"]
    assert document["undetermined"] == flagged
    assert len(document["correlation"]["matrix"]) == len(COEFFICIENT_NAMES)
    assert IdentifiedCoefficients.read_json(path).to_frame()["undetermined"].tolist() == (
        frame["undetermined"].tolist()
    )


def test_bootstrap_is_seeded_and_gives_intervals():
    ship = load_ship("mariner")
    trials, fit = noisy_fit()
    settings = OutputErrorSettings(segment=60.0, max_evaluations=3)
    options = {"n_resamples": 2, "settings": settings, "n_jobs": 2}
    first = bootstrap(ship.coefficient_vector(), trials, ship, seed=4, **options)
    second = bootstrap(ship.coefficient_vector(), trials, ship, seed=4, **options)
    assert first.shape == (2, len(COEFFICIENT_NAMES))
    np.testing.assert_array_equal(first, second)
    result = with_bootstrap(gauss_newton(fit), first)
    assert np.all(result.bootstrap_low <= result.bootstrap_high)
    assert result.to_dict()["bootstrap"]["level"] == 0.95


@pytest.mark.parametrize(
    ("options", "message"),
    [({"seed": 1.5, "n_resamples": 2}, "integer"), ({"seed": 1, "n_resamples": 1}, "at least 2")],
)
def test_bootstrap_bad_input(options, message):
    ship = load_ship("mariner")
    trials, _ = noisy_fit()
    with pytest.raises(InputError, match=message):
        bootstrap(ship.coefficient_vector(), trials, ship, **options)


def test_a_tied_coefficient_inherits_its_partners_error():
    trials, _ = noisy_fit()
    ship = load_ship("mariner")
    structured = Structured()
    problem = OutputErrorProblem(trials, ship)
    fit = fit_output_error(ship.coefficient_vector(), problem, basis=structured.basis())
    result = gauss_newton(fit)
    index = {name: i for i, name in enumerate(COEFFICIENT_NAMES)}
    for tie in structured.ties:
        i, j = index[tie.name], index[tie.other]
        assert result.standard_error[i] == pytest.approx(
            abs(tie.factor) * result.standard_error[j], rel=1e-9
        )
        assert result.correlation[i, j] == pytest.approx(np.sign(tie.factor), abs=1e-9)

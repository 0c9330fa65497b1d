"""Output-error refinement on short clean trials: improvement, rejection, divergence, sameness."""

import math

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import (
    IdentifiedCoefficients,
    OutputErrorProblem,
    OutputErrorSettings,
    Structured,
    fit_output_error,
    refine,
)
from shipid.identification.output_error.shooting import make_segments
from shipid.noise import MOTION, parse_noise
from shipid.simulate import simulate
from shipid.terms import COEFFICIENT_NAMES
from support import COARSE_STEP, SHORT, short_trials

rad = math.radians
Settings = OutputErrorSettings


def coarse(**settings):
    """Refinement settings at the step the ``coarse=True`` trials were simulated with."""
    return Settings(max_step=COARSE_STEP, **settings)


def coefficients(ship, vector, method="perturbed"):
    values = dict(zip(COEFFICIENT_NAMES, map(float, vector), strict=True))
    return IdentifiedCoefficients(values, dict(ship.coefficients), method=method, ship=ship.name)


def errors(vector, ship):
    truth = ship.coefficient_vector()
    return np.abs(vector - truth) / np.abs(truth)


def perturbed(ship, size=0.01, seed=0):
    rng = np.random.default_rng(seed)
    return ship.coefficient_vector() * (1 + size * rng.standard_normal(len(COEFFICIENT_NAMES)))


def test_refinement_recovers_the_truth_from_a_perturbed_start(mariner):
    start = coefficients(mariner, perturbed(mariner))
    trials = list(short_trials(coarse=True))
    refinement = refine(start, trials, mariner, settings=coarse(segment=60, ml_iterations=1))
    assert refinement.accepted, refinement.message
    assert "kept" in refinement.message
    refined = refinement.result.vector()
    assert np.median(errors(start.vector(), mariner)) > 4e-3
    assert np.max(errors(refined, mariner)) < 1e-6
    assert refinement.result.method == "perturbed+output-error"
    assert refinement.result.refinement.accepted is True


def test_refinement_rejected_when_it_predicts_left_out_trials_worse(mariner):
    """Two trials of the Mariner and one of a ship with a 30 % larger Nd: the exact Mariner
    start predicts each left-out Mariner trial perfectly, a refit on the mixture does not."""
    other = short_trials(coarse=True, Nd=1.3 * mariner.coefficients["Nd"])
    trials = [*short_trials(coarse=True)[:2], other[2]]
    start = coefficients(mariner, mariner.coefficient_vector(), method="truth")
    refinement = refine(start, trials, mariner, settings=coarse(segment=60, max_evaluations=6))
    assert not refinement.accepted
    assert "rejected" in refinement.message
    np.testing.assert_array_equal(refinement.result.vector(), start.vector())
    assert refinement.result.method == "truth"
    assert refinement.result.refinement.accepted is False


def test_divergence_names_trial_and_coefficients(mariner):
    vector = mariner.coefficient_vector().copy()
    vector[COEFFICIENT_NAMES.index("Xu")] = 5.0  # surge speed grows without bound
    with pytest.raises(InputError, match=r"zigzag_20_20_starboard.*Xu") as caught:
        refine(coefficients(mariner, vector), list(short_trials()[:2]), mariner)
    assert "diverged" in str(caught.value) or "blew up" in str(caught.value)


def test_same_inputs_same_output_bit_for_bit(mariner):
    trials = list(short_trials(coarse=True)[:2])
    problem = OutputErrorProblem(trials, mariner, coarse(max_evaluations=4))
    first = fit_output_error(perturbed(mariner, seed=1), problem)
    second = fit_output_error(perturbed(mariner, seed=1), problem)
    np.testing.assert_array_equal(first.coefficients, second.coefficients)
    np.testing.assert_array_equal(first.jacobian, second.jacobian)
    np.testing.assert_array_equal(first.residuals, second.residuals)


def test_segments_cover_the_trial_and_restart_the_rudder(mariner):
    trial = short_trials()[0]
    segments = make_segments(trial, 0, mariner, 50.0)
    assert [(s.start, s.stop) for s in segments] == [(0, 100), (100, 240)]
    assert [s.boundary for s in segments] == [True, False]
    # the second segment starts with the command active at t = 50 s
    assert segments[1].rudder.command[0] == trial.delta_c[100]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda ship, trials: refine(
                coefficients(ship, ship.coefficient_vector()), trials[:1], ship
            ),
            "at least two trials",
        ),
        (lambda ship, trials: Settings(segment=-1.0), "segment"),
        (lambda ship, trials: make_segments(trials[0], 0, ship, -1.0), "segment length"),
        (lambda ship, trials: Settings(noise={"q": 1.0}), "unknown"),
        (lambda ship, trials: Settings(noise={"x": -1.0}), "positive"),
        (lambda ship, trials: Settings(continuity=0.0), "continuity"),
        (lambda ship, trials: Settings(max_evaluations=0), "max_evaluations"),
        (lambda ship, trials: Settings(ml_iterations=True), "ml_iterations"),
        (lambda ship, trials: Settings(covariance="full"), "covariance"),
        (lambda ship, trials: Settings(time_budget=-1.0), "time_budget"),
        (lambda ship, trials: Settings(max_step=float("nan")), "max_step"),
        (
            lambda ship, trials: OutputErrorProblem(
                [trials[0], simulate(ship, SHORT[0], duration=60, rate=4)], ship
            ),
            "sample intervals",
        ),
        (
            lambda ship, trials: fit_output_error(
                ship.coefficient_vector(), OutputErrorProblem(trials, ship), basis=np.eye(39)
            ),
            "basis must have shape",
        ),
    ],
)
def test_bad_input(mariner, call, message):
    with pytest.raises(InputError, match=message):
        call(mariner, list(short_trials()))


def test_a_structured_basis_keeps_the_ties_and_reaches_the_truth(mariner):
    structured = Structured()
    basis = structured.basis()
    free = np.linalg.lstsq(basis, mariner.coefficient_vector(), rcond=None)[0]
    rng = np.random.default_rng(3)
    start = basis @ (free * (1 + 0.01 * rng.standard_normal(len(free))))
    problem = OutputErrorProblem(
        list(short_trials(coarse=True)), mariner, coarse(max_evaluations=20)
    )
    fit = fit_output_error(start, problem, basis=basis)
    values = dict(zip(COEFFICIENT_NAMES, fit.coefficients, strict=True))
    for tie in structured.ties:
        assert values[tie.name] == pytest.approx(tie.factor * values[tie.other], rel=1e-12)
    assert fit.jacobian.shape[1] == basis.shape[1] + 6 * problem.n_segments
    assert np.median(errors(start, mariner)) > 4e-3
    assert np.max(errors(fit.coefficients, mariner)) < 1e-6


def test_given_noise_levels_replace_the_estimate_of_their_channels_only(mariner):
    trial = simulate(mariner, SHORT[0], duration=60, rate=4)
    estimated = OutputErrorProblem([trial], mariner).sigma
    given = OutputErrorProblem([trial], mariner, Settings(noise={"x": 0.5})).sigma
    column = list(MOTION).index("x")
    assert given[:, column] == pytest.approx(0.5)
    np.testing.assert_array_equal(np.delete(given, column, 1), np.delete(estimated, column, 1))


def test_trials_at_their_own_approach_speed_simulate_per_ship_in_the_same_order(mariner):
    """With ``approach_speed="trial"`` each trial has its own ship (batched apart); trials
    simulated at U0 give the same residuals and Jacobian as with the ship's U0."""
    from shipid.identification.output_error.fit import _Objective

    trials = list(short_trials()[:2])
    vector = perturbed(mariner, seed=2)
    results = []
    for approach in ("ship", "trial"):
        problem = OutputErrorProblem(trials, mariner, Settings(approach_speed=approach))
        objective = _Objective(problem, vector, np.eye(len(vector)))
        theta = np.concatenate([vector, problem.measured_states().ravel()])
        results.append((objective.residuals(theta), objective.jacobian(theta)))
    assert len(problem._groups) == 2
    for ship_side, trial_side in zip(*results, strict=True):
        np.testing.assert_allclose(trial_side, ship_side, rtol=1e-12, atol=1e-12)


def test_a_diverging_trial_step_gives_non_finite_residuals_for_the_optimiser_to_reject(mariner):
    from shipid.identification.output_error.fit import _Objective

    problem = OutputErrorProblem(list(short_trials()[:1]), mariner)
    vector = mariner.coefficient_vector()
    objective = _Objective(problem, vector, np.eye(len(vector)))
    theta = np.concatenate([vector, problem.measured_states().ravel()])
    assert np.all(np.isfinite(objective.residuals(theta)))
    diverging = theta.copy()
    diverging[COEFFICIENT_NAMES.index("Xu")] = 5.0
    assert np.all(np.isnan(objective.residuals(diverging)))


def test_time_budget_stops_the_fits_and_says_so(mariner):
    start = coefficients(mariner, perturbed(mariner))
    settings = coarse(time_budget=1e-3, max_evaluations=20, ml_iterations=1)
    calls = []
    trials = list(short_trials(coarse=True)[:2])
    refinement = refine(
        start, trials, mariner, settings=settings, progress=lambda *a: calls.append(a)
    )
    assert "time budget of 0.001 s spent: 3 of 3 fits" in refinement.message
    assert refinement.fit.budget_spent
    assert refinement.result.refinement.budget_spent is True
    assert calls == [(1, 3), (2, 3), (3, 3)]  # progress keeps working


def test_ml_weights_are_the_residual_levels_and_given_channels_stay(mariner):
    """On data with white noise of known size, the maximum-likelihood levels of a fit from
    the truth come out near the noise added; a channel given keeps its level."""
    model = parse_noise("relative:0.01")
    clean = short_trials()[1]
    trial = model.apply(clean, seed=3)
    problem = OutputErrorProblem([trial, trial], mariner, Settings(noise={"r": 1e-3}))
    fit = fit_output_error(mariner.coefficient_vector(), problem, free_coefficients=False)
    added = model.white_sigma(clean)
    for j, channel in enumerate(MOTION):
        expected = 1e-3 if channel == "r" else added[channel]
        assert fit.sigma[0, j] == pytest.approx(expected, rel=0.25), channel
    assert fit.n_fits > 1

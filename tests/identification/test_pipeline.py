"""The identification pipeline: settings checked up front, the same result as its steps, the
regression estimate carried out of a failed refinement, warnings and progress reported."""

import dataclasses
import warnings

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import (
    BootstrapSettings,
    IdentifiabilityWarning,
    OutputErrorSettings,
    Pipeline,
    RefinementFailed,
    SearchSettings,
    fit_problem,
)
from shipid.identification import pipeline as pipeline_module
from shipid.identification.derivatives import (
    FivePointDifference,
    SavitzkyGolay,
    SmoothingSpline,
    noise_share,
)
from shipid.identification.remedies import Structured
from shipid.noise import parse_noise
from shipid.terms import EQUATIONS
from support import mariner, training_problem, training_trials


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"derivative": "fivepoint"}, "fivepoint"),
        ({"estimator": "svm"}, "svm"),
        ({"C": 0.0}, "C must be a positive"),
        ({"epsilon": -1e-9}, "epsilon must be a non-negative"),
        ({"remedy": "bogus"}, "bogus"),
        ({"remedy": "difference", "search": SearchSettings()}, "without a remedy"),
        ({"estimator": "ols", "search": SearchSettings()}, "not of 'ols'"),
        ({"uncertainty": BootstrapSettings(2)}, "give refine settings"),
        ({"approach": "mean"}, "approach must be"),
    ],
)
def test_bad_settings_are_refused_when_built(settings, message):
    with pytest.raises(InputError, match=message):
        Pipeline(**settings)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: BootstrapSettings(1), "n_resamples"),
        (lambda: BootstrapSettings(5, seed=-1), "seed"),
        (lambda: BootstrapSettings(5, n_jobs=0), "n_jobs"),
        (lambda: SearchSettings(C_grid=()), "must not be empty"),
        (lambda: SearchSettings(epsilon_grid=(0.0, -1.0)), "epsilon"),
        (lambda: SearchSettings(n_jobs=0), "n_jobs"),
    ],
)
def test_bad_search_and_bootstrap_settings(build, message):
    with pytest.raises(InputError, match=message):
        build()


def test_labels_name_the_derivative_and_remedy_objects_too():
    pipeline = Pipeline(SavitzkyGolay(window=9), "ols", Structured(), refine=OutputErrorSettings())
    assert pipeline.label == "ols:savgol+structured(mariner-pmm)+refine"
    assert Pipeline(remedy="none").remedy is None
    assert Pipeline.from_spec(Pipeline("spline", "ridge", "difference").label) == Pipeline(
        "spline", "ridge", "difference"
    )


def test_fit_is_the_regression_with_its_standard_errors_bit_for_bit():
    problem = training_problem()
    expected = fit_problem(problem, mariner(), "svr", 1e8, 0.0)
    result = Pipeline("central4", "svr").fit(list(training_trials()), mariner())
    np.testing.assert_array_equal(result.vector(), expected.vector())
    assert result.settings == {**expected.settings, "approach_speed": "ship", "ignore_ends_s": 0.0}
    errors = result.diagnostics["regression_uncertainty"]["standard_error"]
    for equation in EQUATIONS:
        assert problem.standard_errors(equation, expected.values).items() <= errors.items()


def test_a_failed_refinement_carries_the_regression_estimate(monkeypatch):
    def diverging(*args):
        raise InputError("trial 'turn': the simulation diverged")

    monkeypatch.setattr(pipeline_module, "_refine", diverging)
    pipeline = Pipeline("central4", "ols", refine=OutputErrorSettings())
    with pytest.raises(RefinementFailed, match="diverged") as caught:
        pipeline.fit(list(training_trials()), mariner())
    regression = dataclasses.replace(pipeline, refine=None).fit(list(training_trials()), mariner())
    start = caught.value.start
    np.testing.assert_array_equal(start.vector(), regression.vector())
    assert (
        start.diagnostics["regression_uncertainty"]
        == (regression.diagnostics["regression_uncertainty"])
    )


def test_refining_needs_two_trials_before_any_work(monkeypatch):
    monkeypatch.setattr(pipeline_module, "build_problem", None)  # never reached
    with pytest.raises(InputError, match="at least two trials"):
        Pipeline(refine=OutputErrorSettings()).fit(training_trials()[0], mariner())


def test_identifiability_doubts_are_warnings(monkeypatch):
    monkeypatch.setattr(pipeline_module, "check_identifiable", lambda problem: ["one side only"])
    with pytest.warns(IdentifiabilityWarning, match="one side only"):
        Pipeline("central4", "ols").fit(list(training_trials()), mariner())


def test_progress_is_reported_per_stage(monkeypatch):
    def refine(start, trials, ship, regress, basis, settings, progress):
        for done in range(1, len(trials) + 2):
            progress(done, len(trials) + 1)
        raise InputError("stop here")

    monkeypatch.setattr(pipeline_module, "_refine", refine)
    seen = []
    with pytest.raises(RefinementFailed):
        Pipeline("central4", "ols", refine=OutputErrorSettings()).fit(
            list(training_trials()), mariner(), progress=lambda *report: seen.append(report)
        )
    stage = pipeline_module.REFINE_STAGE
    assert seen == [(stage, done, 5) for done in range(1, 6)]


def test_accelerations_dominated_by_noise_are_warned_about():
    noisy = [parse_noise("relative:0.01").apply(t, seed=k) for k, t in enumerate(training_trials())]
    with pytest.warns(IdentifiabilityWarning, match=r"du/dt 5\d %, dv/dt 2\d %, dr/dt 1\d %"):
        Pipeline("central4", "ols").fit(noisy, mariner())
    # a smoother that models the noise is warned too: its flags do not measure the bias
    with pytest.warns(IdentifiabilityWarning, match=r"the trials are noisy .* far off without"):
        Pipeline("kalman", "ols").fit(noisy, mariner())
    for quiet in (Pipeline("central4", "ols"), Pipeline("kalman", "ols")):  # clean trials
        with warnings.catch_warnings():
            warnings.simplefilter("error", IdentifiabilityWarning)
            quiet.fit(list(training_trials()), mariner())
        with warnings.catch_warnings():  # asked not to warn: no warning filter needed
            warnings.simplefilter("error", IdentifiabilityWarning)
            Pipeline("central4", "ols").fit(noisy, mariner(), warn=False)


def test_the_noise_share_is_the_noise_variance_over_the_estimated_one():
    rng = np.random.default_rng(1)
    white = rng.standard_normal((20000, 1))  # nothing but noise: all of the variance is noise
    share = noise_share(FivePointDifference(), [white], [0.5])
    assert share is not None and abs(share[0] - 1) < 0.05
    assert noise_share(SmoothingSpline(), [white], [0.5]) is None  # not a fixed linear filter


def test_trials_far_from_the_ships_u0_warn_when_expanded_about_it():
    """A ship file whose U0 is in knots (15 for 7.7 m/s): expanding the trials about it
    misleads, and the fit says so (not about their own approach speeds)."""
    from dataclasses import replace

    from shipid.identification.pipeline import IdentifiabilityWarning

    knots = replace(mariner(), U0=15.0)
    with pytest.warns(IdentifiabilityWarning, match=r"approaches at 7.7.* U0 of 15 m/s"):
        Pipeline("central4", "ols").fit(training_trials(), knots)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentifiabilityWarning)
        Pipeline("central4", "ols", approach="trial").fit(training_trials(), knots)

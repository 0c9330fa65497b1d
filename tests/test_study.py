"""The noise study: method specs, a tiny deterministic run, files and the CLI."""

import io
import math
from dataclasses import replace

import pandas as pd
import pytest
from typer.testing import CliRunner

from shipid.cli import app
from shipid.errors import InputError
from shipid.identification import IdentifiedCoefficients, OutputErrorSettings, Pipeline
from shipid.identification import pipeline as pipeline_module
from shipid.identification.output_error import Refinement
from shipid.manoeuvres import paper_training_set
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.study import (
    StudyResult,
    StudySettings,
    check_levels,
    check_seeds,
    major_coefficients,
    run_noise_study,
    study_figure,
    summarise,
    write_study,
)

TINY = StudySettings(training_duration=150, turn_duration=400, zigzag_duration=250, n_jobs=1)
METHODS = ["lad:central4", "ols:kalman+structured"]


@pytest.fixture(scope="module")
def tiny():
    return run_noise_study([0.0, 0.01], 2, METHODS, settings=replace(TINY, n_jobs=2))


def test_method_specs_parse_to_canonical_labels():
    assert Pipeline.from_spec("svr:spline") == Pipeline("spline", "svr")
    spec = Pipeline.from_spec("ridge:kalman+noise-injection:0.02")
    assert spec.remedy == "noise-injection:0.02"
    assert spec.label == "ridge:kalman+noise-injection:0.02"
    assert (
        Pipeline.from_spec("svr:spline+refine+structured").label == "svr:spline+structured+refine"
    )
    assert Pipeline.from_spec("ols:central4+none").label == "ols:central4"


@pytest.mark.parametrize(
    "spec",
    [
        "foo:central4",
        "svr:foo",
        "svr",
        "svr:spline+foo",
        "svr:spline+difference+structured",
        "svr:spline+refine+refine",
    ],
)
def test_bad_method_specs_are_input_errors(spec):
    with pytest.raises(InputError):
        Pipeline.from_spec(spec)


def test_the_refinement_runs_after_the_regression(monkeypatch):
    assert Pipeline.from_spec("svr:spline+refine").refine == OutputErrorSettings()
    with pytest.raises(InputError, match="bogus"):
        Pipeline.from_spec("svr:spline+bogus")

    steps = []

    def oracle(start, trials, ship, regress, basis, settings, progress):
        # stands in for refine: the truth, not kept
        steps.append(settings.max_step)
        truth = IdentifiedCoefficients(values=dict(ship.coefficients), reference=start.reference)
        return Refinement(truth, accepted=False, message="oracle", fit=None, held_out={})

    monkeypatch.setattr(pipeline_module, "_refine", oracle)
    assert Pipeline.from_spec("svr:spline+structured+refine").refine is not None
    study = run_noise_study([0.02], [0], ["ols:central4", "ols:central4+refine"], settings=TINY)
    plain, refined = study.runs["coef_worst_pct"]
    assert plain > 1 and refined == 0
    assert steps == [0.25]  # the coarsest RK4 step within 1e-3 deg on the clean trials


def test_a_diverging_refinement_scores_its_start_and_the_study_goes_on(monkeypatch):
    def diverging(*args):
        raise InputError("simulation of turning_35_starboard from 0 diverged")

    monkeypatch.setattr(pipeline_module, "_refine", diverging)
    study = run_noise_study([0.02], [0], ["ols:central4", "ols:central4+refine"], settings=TINY)
    plain, refined = study.runs.to_dict("records")
    assert [plain["refinement_failed"], refined["refinement_failed"]] == [False, True]
    assert refined["coef_median_pct"] == plain["coef_median_pct"]  # the regression's score
    assert list(study.summary["n_refinement_failed"]) == [0, 1]


@pytest.mark.parametrize("levels", [[-0.01], [math.nan], []])
def test_bad_levels(levels):
    with pytest.raises(InputError):
        check_levels(levels)


@pytest.mark.parametrize("seeds", [0, 1.5, [1, 2.0], "3", True])
def test_bad_seeds(seeds):
    with pytest.raises(InputError):
        check_seeds(seeds)


def test_tiny_study_scores_every_method_and_noise_hurts(tiny):
    runs, summary = tiny.runs, tiny.summary
    assert len(runs) == 2 * 2 * len(METHODS)
    assert not runs["diverged"].any()
    clean = summary[(summary["level"] == 0) & (summary["method"] == "lad:central4")].iloc[0]
    noisy = summary[(summary["level"] == 0.01) & (summary["method"] == "lad:central4")].iloc[0]
    assert clean["coef_median_pct"] < 0.01 and clean["td_error_pct"] < 0.01
    assert noisy["coef_median_pct"] > 100 * clean["coef_median_pct"]
    assert list(summary["n_seeds"]) == [2] * 4


def test_results_are_kept_per_run_and_match_their_rows(tiny):
    assert len(tiny.results) == len(tiny.runs)
    for row in tiny.runs.itertuples():
        result = tiny.results[(row.level, row.seed, row.method)]
        assert result.summary()["median_error_pct"] == row.coef_median_pct
    assert tiny.runs["undetermined"].isna().all()  # regressions carry no uncertainty


def test_one_level_is_drawn_as_bars_and_several_as_lines(tiny):
    one = study_figure(tiny.summary[tiny.summary["level"] == 0.01])
    assert all(len(ax.patches) == len(METHODS) and not ax.lines for ax in one.axes)
    assert all(len(ax.texts) == len(METHODS) for ax in one.axes)  # each bar's value
    several = study_figure(tiny.summary)
    assert all(len(ax.lines) == len(METHODS) and not ax.patches for ax in several.axes)


def test_a_figure_whose_column_has_no_finite_value_says_so(tiny):
    """Every run diverged (or no held-out turn reached its tactical diameter): that panel
    cannot be drawn on a log axis, says so, and the figure still saves."""
    for summary in (tiny.summary[tiny.summary["level"] == 0.01].copy(), tiny.summary.copy()):
        summary["td_error_pct"] = math.nan
        figure = study_figure(summary)
        figure.savefig(io.BytesIO(), format="png")
        panel = next(ax for ax in figure.axes if "tactical" in ax.get_title())
        assert "no finite value" in [text.get_text() for text in panel.texts]
        assert panel.get_xscale() == panel.get_yscale() == "linear"


@pytest.mark.slow
def test_study_is_deterministic_bit_for_bit(tiny, tmp_path):
    """Two cells of the tiny study (on two worker processes) again, in this process: the same
    rows and the same files, bit for bit."""
    again = run_noise_study([0.01], [1], METHODS, settings=TINY)
    runs = tiny.runs
    rows = runs[(runs["level"] == 0.01) & (runs["seed"] == 1)].reset_index(drop=True)
    pd.testing.assert_frame_equal(again.runs, rows, check_exact=True)
    write_study(StudyResult(rows, summarise(rows)), tmp_path / "a")
    write_study(again, tmp_path / "b")
    for name in ("runs.csv", "summary.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert (tmp_path / "a" / "noise_study.png").stat().st_size > 10_000


@pytest.mark.slow
def test_cli_happy_path_and_bad_input(tmp_path):
    runner = CliRunner()
    out = tmp_path / "study"
    args = ["study", "noise", "--levels", "0.01", "--seeds", "1", "--methods", "ols:central4"]
    args += ["--n-jobs", "1"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    names = ["cells", "noise_study.png", "runs.csv", "summary.csv"]
    assert sorted(p.name for p in out.iterdir()) == names
    assert len(list((out / "cells").iterdir())) == 1  # one cell: 1 level, 1 seed, 1 method
    again = runner.invoke(app, [*args, "--out", str(out)])
    assert again.exit_code == 2 and "--resume" in again.output  # exists: --resume or --force
    resumed = runner.invoke(app, [*args, "--out", str(out), "--resume"])
    assert resumed.exit_code == 0 and "0 of 1 cells computed now" in resumed.output
    for bad in (
        ["--levels", "-0.01"],
        ["--levels", "a,b"],
        ["--seeds", "1.5"],
        ["--methods", "svr:nope"],
    ):
        target = tmp_path / "never"
        failed = runner.invoke(app, ["study", "noise", *bad, "--out", str(target)])
        assert failed.exit_code == 2, (bad, failed.output)
        assert not target.exists()


def test_major_coefficients_are_the_large_force_terms():
    ship = load_ship("mariner")
    clean = simulate(ship, paper_training_set(), duration=150, rate=2)
    major = major_coefficients(ship, clean)
    assert {"Xu", "Yv", "Yr", "Yd", "Nv", "Nr", "Nd"} <= set(major)
    assert not {"Yvdd", "Nvdd", "Y0", "N0"} & set(major)

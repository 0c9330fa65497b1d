"""Undefined metrics are not numbers, identifiability is told before fitting, standard errors
are flagged, outputs are written all together or not at all, and trials can be resampled."""

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from shipid import Turning, simulate
from shipid.cli import app
from shipid.errors import InputError
from shipid.files import atomic_outputs, check_output_paths
from shipid.identification import build_problem, fit_problem
from shipid.identification.regression import check_identifiable
from shipid.metrics import trial_metrics, turning_metrics
from shipid.trial import COLUMNS, Trial
from support import mariner, training_problem, training_trials


def test_a_turn_on_the_wrong_side_of_its_track_has_no_diameter_and_no_verdict():
    turn = training_trials()[0]
    data = turn.data.copy()
    data[:, COLUMNS.index("y")] *= -1  # the track mirrored: transfer against the heading
    m = turning_metrics(Trial(data, name="mirrored"))
    assert m.tactical_diameter_m is None and m.transfer_m is None
    assert "not positive: not a turning circle" in m.reasons["tactical_diameter_m"]
    with pytest.raises(InputError, match="'mirrored': columns 'u', 'v' integrate to a track"):
        trial_metrics(Trial(data, name="mirrored"), mariner().L)  # u, v do not follow it


def test_a_turn_that_never_reaches_180_deg_says_why(tmp_path):
    short = simulate(mariner(), Turning(math.radians(35)), duration=60)
    m = turning_metrics(short)
    assert m.tactical_diameter_m is None
    assert m.reasons["tactical_diameter_m"].startswith("the heading change never reaches 180 deg")
    short.write(tmp_path / "short.csv")
    shown = (
        CliRunner()
        .invoke(app, ["metrics", str(tmp_path / "short.csv"), "--ship", "mariner"])
        .stdout
    )
    assert "tactical diameter (m): not reached: the heading change never reaches 180 deg" in shown
    assert "<= 804.7 m (5.00 L): not judged" in shown


def test_metrics_show_units_and_lengths_rounded(tmp_path):
    training_trials()[0].write(tmp_path / "turn.csv")
    shown = (
        CliRunner().invoke(app, ["metrics", str(tmp_path / "turn.csv"), "--ship", "mariner"]).stdout
    )
    frame = trial_metrics(training_trials()[0], mariner().L)
    diameter = frame.value("tactical_diameter_m")
    assert f"{diameter:.1f} m ({diameter / mariner().L:.2f} L)" in shown
    assert f"{100 * frame.value('speed_loss'):.1f} %" in shown and " m/s" in shown


def test_one_sided_and_unexcited_problems():
    turn = training_trials()[0]
    with pytest.raises(InputError, match="the trials do not separate") as caught:
        check_identifiable(build_problem([turn], mariner()))
    assert "no trial turns to port" in str(caught.value)
    assert check_identifiable(training_problem()) == []  # zig-zags go both ways


def test_regression_standard_errors_match_the_textbook_formula():
    problem = training_problem()
    result = fit_problem(problem, mariner(), "ols")
    for equation in "XYN":
        a, b = problem.features[equation], problem.targets[equation]
        names = problem.column_names[equation]
        c = np.array([result.values[n] for n in names])
        sigma2 = np.sum((b - a @ c) ** 2) / (len(b) - len(names))
        expected = np.sqrt(sigma2 * np.diag(np.linalg.inv(a.T @ a)))
        errors = problem.standard_errors(equation, result.values)
        assert np.allclose([errors[n] for n in names], expected, rtol=1e-6)


def test_flags_are_graded_and_reach_the_json():
    result = fit_problem(training_problem(), mariner(), "ols")
    errors = {name: 0.0 for name in result.values}
    errors |= {"Yv": 0.6 * abs(result.values["Yv"]), "Nr": 2 * abs(result.values["Nr"])}
    flagged = result.with_regression_errors(errors)
    assert flagged.flags() == {"Yv": "above 50 %", "Nr": "above 100 %"}
    assert '"Nr": "above 100 %"' in flagged.to_json()
    assert "regression_rel_std_error_pct" in flagged.to_frame()
    assert flagged.flag_summary() == [
        "standard error above 100 % of the value: Nr",
        "standard error above 50 % of the value: Yv",
    ]
    assert result.with_regression_errors({n: 0.0 for n in result.values}).flag_summary() == []


def test_outputs_are_written_all_together_or_not_at_all(tmp_path):
    first, second = tmp_path / "a.csv", tmp_path / "b.png"
    first.write_text("old")
    with pytest.raises(RuntimeError), atomic_outputs(first, second) as (a, _):
        Path(a).write_text("new")
        raise RuntimeError("the second writer fails")
    assert first.read_text() == "old" and not second.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]
    (tmp_path / "x").mkdir()
    with pytest.raises(InputError, match=r"--plot .*: the same file as --out"):
        check_output_paths({"--out": (first, ()), "--plot": (tmp_path / "x/../a.csv", ())})


def test_resample_interpolates_and_holds_the_command():
    zigzag = training_trials()[1]  # 2 Hz
    half = zigzag.resample(1.0)
    assert len(half) == 300 and np.allclose(np.diff(half.t), 1.0)
    assert np.array_equal(half.psi, zigzag.psi[::2]) and np.array_equal(half.t, zigzag.t[::2])
    quarter = zigzag.resample(4.0)
    assert np.allclose(quarter.psi[1::2], 0.5 * (zigzag.psi[:-1] + zigzag.psi[1:]))
    assert set(np.unique(quarter.delta_c)) <= set(np.unique(zigzag.delta_c))
    with pytest.raises(InputError, match="positive number of Hz"):
        zigzag.resample(0)
    with pytest.raises(InputError, match="over 10 times its own 2 Hz"):
        zigzag.resample(1e6)
    dropped = Trial(np.delete(zigzag.data, np.s_[100:106], axis=0), name="dropout")
    with pytest.raises(InputError, match=r"'dropout': 3.5 s between the samples at t = 49.5 "):
        dropped.resample(2.0)  # a logger's dropout: resampling would invent 6 samples


def test_no_output_overwrites_or_deletes_an_input(tmp_path, monkeypatch):
    """--force replaces an output folder, never one holding the command's inputs (the trial,
    the coefficients, the current folder); no output file may be an input."""
    turn, zigzag = training_trials()[:2]
    turn.write(tmp_path / "turn.csv")
    zigzag.write(tmp_path / "zigzag.csv")
    (tmp_path / "notes.txt").write_text("mine")
    runner = CliRunner()
    coefficients = tmp_path / "c.json"
    args = ["identify", str(tmp_path / "turn.csv"), str(tmp_path / "zigzag.csv")]
    assert (
        runner.invoke(app, [*args, "--ship", "mariner", "--out", str(coefficients)]).exit_code == 0
    )
    table = runner.invoke(
        app,
        [
            *args,
            "--ship",
            "mariner",
            "--out",
            str(tmp_path / "d.json"),
            "--table",
            str(tmp_path / "turn.csv"),
        ],
    )
    assert table.exit_code == 2 and "--table" in table.output and "is the input" in table.output
    validate = [
        "validate",
        str(tmp_path / "turn.csv"),
        "--ship",
        "mariner",
        "--coefficients",
        str(coefficients),
    ]
    for out in (tmp_path, "."):
        monkeypatch.chdir(tmp_path)
        result = runner.invoke(app, [*validate, "--out", str(out), "--force"])
        assert result.exit_code == 2 and "holds the input" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "c.json",
        "notes.txt",
        "turn.csv",
        "zigzag.csv",
    ]


def test_a_trial_given_twice_is_refused(tmp_path):
    """The same records twice (the same file, or a copy) would be counted twice in a fit."""
    turn, zigzag = training_trials()[:2]
    turn.write(tmp_path / "turn.csv")
    turn.write(tmp_path / "copy.csv")
    zigzag.write(tmp_path / "zigzag.csv")
    runner = CliRunner()
    out = ["--ship", "mariner", "--out", str(tmp_path / "c.json")]
    for twice, message in (
        ("turn.csv", "a trial named 'turn' is given already"),
        ("copy.csv", "the same records as"),
    ):
        files = [str(tmp_path / "turn.csv"), str(tmp_path / "zigzag.csv"), str(tmp_path / twice)]
        result = runner.invoke(app, ["identify", *files, *out])
        assert result.exit_code == 2 and message in result.output
    assert not (tmp_path / "c.json").exists()
    levels = runner.invoke(
        app, ["study", "noise", "--levels", "0.01,0.01", "--out", str(tmp_path / "s")]
    )
    assert levels.exit_code == 2 and "given twice" in levels.output

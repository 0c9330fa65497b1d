"""``shipid identify --refine``: refined coefficients with their uncertainty, or a clear refusal."""

import json

import pytest
from typer.testing import CliRunner

from shipid.cli import app
from shipid.errors import InputError
from shipid.identification import pipeline as pipeline_module
from shipid.identification.remedies import MARINER_PMM_TIES
from support import short_trials, write_trials

pytestmark = pytest.mark.slow  # end to end: identify --refine runs

runner = CliRunner()


def run(*args):
    return runner.invoke(app, ["identify", "--ship", "mariner", *map(str, args)])


@pytest.fixture(scope="module")
def trial_files(tmp_path_factory):
    return write_trials(tmp_path_factory.mktemp("short_trials"), short_trials())


def test_refine_writes_refinement_and_uncertainty_and_keeps_structured_ties(trial_files, tmp_path):
    """One refined run (of the structured estimate, the refinement's basis path) for every
    check of the written refinement."""
    out, table = tmp_path / "refined.json", tmp_path / "refined.md"
    result = run(
        *trial_files, "--remedy", "structured", "--refine", "--segment", "50",
        "--out", out, "--table", table,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    refinement = document["diagnostics"]["refinement"]
    assert refinement["message"] in " ".join(result.output.split())
    # clean data: the refit predicts every left-out trial better than the regression does
    assert refinement["accepted"] and refinement["segment_s"] == 50.0
    assert document["method"] == "svr+output-error"
    assert "std. error (%)" in table.read_text()
    assert "output-error refinement, fits done" in result.stderr
    values = document["coefficients"]
    relative = document["diagnostics"]["uncertainty"]["relative_error_pct"]
    for tie in MARINER_PMM_TIES:
        assert values[tie.name] == pytest.approx(tie.factor * values[tie.other], rel=1e-12)
        assert relative[tie.name] == pytest.approx(relative[tie.other], rel=1e-9)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--segment", "-5"), "--segment"),
        (("--bootstrap", "-1"), "--bootstrap"),
        (("--bootstrap", "1"), "--bootstrap"),
    ],
)
def test_refine_bad_input_exits_2_without_output(trial_files, tmp_path, extra, message):
    out = tmp_path / "refined.json"
    result = run(*trial_files, "--refine", *extra, "--out", out)
    assert result.exit_code == 2
    assert message in " ".join(result.output.split())
    assert not out.exists()


def test_refine_needs_two_trials(trial_files, tmp_path):
    result = run(trial_files[0], "--refine", "--out", tmp_path / "c.json")
    assert result.exit_code == 2
    assert "at least two trials" in " ".join(result.output.split())


def test_a_diverging_refinement_writes_the_regression_estimate(trial_files, tmp_path, monkeypatch):
    def diverging(*args):
        raise InputError("trial 'x': the simulation diverged")

    monkeypatch.setattr(pipeline_module, "_refine", diverging)
    out, table = tmp_path / "c.json", tmp_path / "c.md"
    result = run(*trial_files, "--method", "ols", "--refine", "--out", out, "--table", table)
    assert result.exit_code == 2
    assert f"diverged; the regression estimate was written to {out}" in " ".join(
        result.output.split()
    )
    document = json.loads(out.read_text())
    assert document["method"] == "ols" and "refinement" not in document["diagnostics"]
    assert "regression_uncertainty" in document["diagnostics"]
    assert "the simulation diverged" in document["settings"]["refinement_failed"]  # recorded
    assert not table.exists()

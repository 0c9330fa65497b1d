"""``shipid validate``: identified coefficients against measured trials, end to end."""

import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from shipid.cli import app
from shipid.manoeuvres import Turning, ZigZag
from shipid.simulate import simulate
from support import mariner, write_trials

runner = CliRunner()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A 35 deg turn and a 20/20 zig-zag of the Mariner as measured trials, a 10/10 zig-zag
    as the training trial, the true coefficients and the same with Nr 20 % weaker."""
    folder = tmp_path_factory.mktemp("validate")
    ship = mariner()
    measured = simulate(
        ship,
        [Turning(math.radians(35), execute_time=10), ZigZag(math.radians(20), math.radians(20))],
        duration=400,
        rate=2,
    )
    training = simulate(ship, ZigZag(math.radians(10), math.radians(10)), duration=300, rate=2)
    paths = {
        "measured": write_trials(folder, measured),
        "training": write_trials(folder, [training]),
    }
    for name, factor in (("true", 1.0), ("weak", 0.8)):
        values = ship.coefficients | {"Nr": factor * ship.coefficients["Nr"]}
        (folder / f"{name}.json").write_text(json.dumps({"coefficients": values}))
        paths[name] = folder / f"{name}.json"
    return paths


def _validate(files, coefficients, out, *extra):
    args = ["validate", *map(str, files["measured"]), "--coefficients", str(files[coefficients])]
    return runner.invoke(app, [*args, "--ship", "mariner", "--out", str(out), *extra])


def test_the_true_coefficients_predict_the_trials_and_a_report_is_written(files, tmp_path):
    result = _validate(files, "true", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "predicting the trials: 2/2" in result.stderr
    table = pd.read_csv(tmp_path / "out" / "tables" / "predictions.csv")
    assert set(table["kind"]) == {"turning", "zigzag"}
    assert table["error"].abs().max() < 0.05  # % and deg: the replay is the record
    assert len(list((tmp_path / "out" / "figures").glob("*.png"))) == 2
    assert (
        "every trial: measured, predicted and the error"
        in (tmp_path / "out" / "report.md").read_text()
    )


def test_wrong_coefficients_show_and_the_turn_is_flagged_outside_the_training(files, tmp_path):
    result = _validate(files, "weak", tmp_path / "out", "--training", str(files["training"][0]))
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tmp_path / "out" / "tables" / "predictions.csv")
    turn = table[table["kind"] == "turning"].set_index("metric")["error"]
    assert turn["tactical_diameter_m"] < -5  # weaker yaw damping: a tighter turn
    assert "turning_35_starboard: advance_pct" in result.stdout
    assert "outside the training states: " in result.stdout
    assert "**Extrapolation.**" in (tmp_path / "out" / "report.md").read_text()
    again = _validate(files, "weak", tmp_path / "out")
    assert again.exit_code == 2 and "exists" in again.stderr


def test_the_replay_is_expanded_about_the_speed_the_file_says(tmp_path):
    # A record approaching 0.4 m/s above U0: true coefficients identified about U0 replay it
    # only when expanded about U0 (settings.approach_speed = "ship", as `identify` writes).
    ship = mariner()
    record = simulate(
        ship,
        ZigZag(math.radians(20), math.radians(20), execute_time=20),
        duration=300,
        rate=2,
        initial=np.array([0.4, 0, 0, 0, 0, 0, 0]),
    )
    (trial,) = write_trials(tmp_path, [record])
    worst = {}
    for approach in ("ship", "trial", "mean"):
        coefficients = tmp_path / f"{approach}.json"
        settings = {"approach_speed": approach}
        coefficients.write_text(
            json.dumps({"coefficients": dict(ship.coefficients), "settings": settings})
        )
        out = tmp_path / f"out-{approach}"
        options = ["--ship", "mariner", "--coefficients", str(coefficients), "--out", str(out)]
        result = runner.invoke(app, ["validate", str(trial), *options])
        if approach == "mean":
            assert result.exit_code == 2 and "settings.approach_speed" in result.stderr
            assert not out.exists()
            continue
        assert result.exit_code == 0, result.output
        table = pd.read_csv(out / "tables" / "predictions.csv")
        worst[approach] = table["heading_rmse_deg"].max()
    assert worst["ship"] < 0.01 < 0.1 < worst["trial"]


def test_training_trials_may_be_given_as_a_folder(files, tmp_path):
    folder = tmp_path / "training"
    folder.mkdir()
    shutil.copy(files["training"][0], folder)
    result = _validate(files, "weak", tmp_path / "out", "--training", str(folder))
    assert result.exit_code == 0, result.output
    assert "training states from 1 trial(s): zigzag_10_10_starboard" in result.stdout
    assert "outside the training states: " in result.stdout
    empty = tmp_path / "empty"
    empty.mkdir()
    refused = _validate(files, "weak", tmp_path / "none", "--training", str(empty))
    assert refused.exit_code == 2 and "no trial files" in refused.stderr
    assert not (tmp_path / "none").exists()


def test_coefficients_of_another_ship_are_refused(files, tmp_path):
    document = json.loads(files["true"].read_text()) | {"ship": "Bravo"}
    other = tmp_path / "bravo.json"
    other.write_text(json.dumps(document))
    result = _validate({**files, "other": other}, "other", tmp_path / "out")
    assert result.exit_code == 2 and not (tmp_path / "out").exists()
    assert "identified for ship 'Bravo' (member 'ship'), not 'Mariner'" in result.output
    assert "Traceback" not in result.output

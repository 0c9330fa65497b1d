"""Bad input on the command line: exit 2, a message naming the flag or file, the user's text
verbatim, no traceback, no Python warning and no output file written (nor one overwritten)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from shipid.cli import app
from shipid.cli._app import reports_input_errors
from shipid.terms import COEFFICIENT_NAMES
from shipid.trial import COLUMNS, Trial
from support import training_trials, write_trials

runner = CliRunner()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    turn, zigzag = training_trials()[:2]
    paths = dict(zip(("turn", "zigzag"), write_trials(folder, [turn, zigzag]), strict=True))
    degrees = turn.data.copy()
    degrees[:, COLUMNS.index("psi")] = np.degrees(degrees[:, COLUMNS.index("psi")])
    Trial(degrees, name="deg").write(paths.setdefault("psi_degrees", folder / "deg.csv"))
    Trial(turn.data[:2], name="two").write(paths.setdefault("two_rows", folder / "two.csv"))
    t = np.arange(40) * 0.5  # a straight run: rudder amidships, no yaw
    straight = np.column_stack([t, 7.7 * t, *np.zeros((2, 40)), 7.7 + 0 * t, *np.zeros((4, 40))])
    straight = np.column_stack([straight, 7.7 + 0 * t])
    Trial(straight, name="straight").write(paths.setdefault("straight", folder / "s.csv"))
    (paths.setdefault("bad_toml", folder / "ship.toml")).write_bytes(b'name = "x\xff"\n')
    partial = {"coefficients": {"Nd": -200e-5}}
    (paths.setdefault("partial", folder / "partial.json")).write_text(json.dumps(partial))
    return paths


SIM = ["simulate", "--rudder", "10", "--duration", "60"]
IDENTIFY = ["identify", "--ship", "mariner"]
METRICS = ["metrics", "--ship", "mariner"]
VALIDATE = ["validate", "--ship", "mariner"]
CASES = [
    ([*SIM, "--ship", "{bad_toml}", "--out", "{tmp}/a.csv"], "ship.toml: not UTF-8 text"),
    ([*SIM, "--noise", "sensor", "--seed", "-1", "--out", "{tmp}/a.csv"], "--seed must be"),
    ([*SIM, "--out", "/proc/a.csv"], "--out /proc/a.csv: cannot write in folder"),
    ([*SIM, "--out", "{tmp}/a.csv", "--plot", "{tmp}/a.gif"], "--plot {tmp}/a.gif: use a .png"),
    ([*SIM, "--out", "{tmp}/a.csv", "--plot", "{tmp}/no/a.png"], "folder '{tmp}/no' does not"),
    ([*SIM, "--out", "{tmp}/[red]x[/]/a.csv"], "folder '{tmp}/[red]x[/]' does not exist"),
    ([*SIM, "--manoeuvre", "turning", "--heading", "5", "--out", "{tmp}/a.csv"], "--heading ap"),
    ([*SIM, "--hold", "5", "--out", "{tmp}/a.csv"], "--hold applies to --manoeuvre prbs only"),
    ([*SIM, "--side", "port", "--out", "{tmp}/a.csv"], "--side applies to --manoeuvre turning"),
    ([*SIM, "--manoeuvre", "turning", "--first", "port", "--out", "{tmp}/a.csv"], "--first ap"),
    (
        [*IDENTIFY, "{turn}", "{zigzag}", "--savgol-window", "9", "--out", "{tmp}/c.json"],
        "--savgol-window apply only with --derivative savgol",
    ),
    ([*SIM, "--execute-time", "90", "--out", "{tmp}/a.csv"], "--execute-time 90 s must lie"),
    ([*SIM, "--rate", "0", "--out", "{tmp}/a.csv"], "--rate must be a positive number"),
    ([*SIM, "--rate", "5000", "--out", "{tmp}/a.csv"], "--rate 5000 Hz: at most 100 Hz"),
    ([*SIM, "--coefficients", "{partial}", "--out", "{tmp}/a.csv"], "missing: Xu, Xuu"),
    (
        [*IDENTIFY, "{turn}", "{zigzag}", "--search", "--n-jobs", "0", "--out", "{tmp}/c.json"],
        "--n-jobs must be at least 1",
    ),
    (
        [*IDENTIFY, "{turn}", "{zigzag}", "--segment", "30", "--out", "{tmp}/c.json"],
        "--segment apply only with --refine",
    ),
    (
        [*IDENTIFY, "{turn}", "{zigzag}", "--bootstrap", "5", "--out", "{tmp}/c.json"],
        "--bootstrap apply only with --refine",
    ),
    (
        [*IDENTIFY, "{turn}", "--out", "{tmp}/c.json", "--table", "{tmp}/no/t.md"],
        "--table {tmp}/no/t.md: output folder",
    ),
    ([*IDENTIFY, "{straight}", "--out", "{tmp}/c.json"], "the rudder never moves"),
    ([*IDENTIFY, "{turn}", "--out", "{tmp}/c.json"], "the trials do not separate"),
    ([*IDENTIFY, "{psi_degrees}", "{zigzag}", "--out", "{tmp}/c.json"], "looks like degrees"),
    ([*METRICS, "{psi_degrees}"], "column 'psi' looks like degrees"),
    ([*METRICS, "{two_rows}"], "metrics need at least 10"),
    (["resample", "{turn}", "--rate", "0", "--out", "{tmp}/r.csv"], "rate must be a positive"),
    (
        [*VALIDATE, "{turn}", "--coefficients", "{tmp}/none.json", "--out", "{tmp}/v"],
        "coefficient file '{tmp}/none.json' does not exist",
    ),
    (
        [*VALIDATE, "{turn}", "--coefficients", "{partial}", "--out", "{tmp}/v"],
        "missing: Xu, Xuu",
    ),
    (["resample", "{turn}", "--rate", "1", "--out", "{turn}"], "the same file as the input"),
]


@pytest.mark.parametrize(("args", "message"), CASES)
def test_bad_input_exits_2_cleanly_writing_nothing(files, tmp_path, args, message):
    names = {**{k: str(v) for k, v in files.items()}, "tmp": str(tmp_path)}
    before = {p: p.read_bytes() for p in map(type(tmp_path), map(str, files.values()))}
    result = runner.invoke(app, [a.format(**names) for a in args])
    assert result.exit_code == 2 and isinstance(result.exception, SystemExit), result.output
    assert message.format(**names) in result.stderr
    assert "Traceback" not in result.output and "Warning" not in result.stderr
    assert list(tmp_path.iterdir()) == []
    assert {p: p.read_bytes() for p in before} == before


def test_a_failing_plot_leaves_an_existing_out_file_untouched(tmp_path):
    out = tmp_path / "trial.csv"
    out.write_text("precious")
    args = [*SIM, "--out", str(out), "--plot", str(tmp_path / "missing" / "p.png")]
    assert runner.invoke(app, args).exit_code == 2
    assert out.read_text() == "precious"


def test_partial_coefficients_are_accepted_only_with_the_flag(files, tmp_path):
    out = tmp_path / "a.csv"
    result = runner.invoke(
        app, [*SIM, "--coefficients", str(files["partial"]), "--partial", "--out", str(out)]
    )
    assert result.exit_code == 0
    kept = [name for name in COEFFICIENT_NAMES if name != "Nd"]
    assert f"lacks {', '.join(kept)}; kept the ship's values" in result.stderr
    assert out.is_file()


def test_a_zigzag_that_never_reverses_is_reported(tmp_path):
    args = ["simulate", "--rudder", "10", "--heading", "60", "--duration", "30"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "a.csv")])
    assert result.exit_code == 0
    assert "warning: the heading change never reaches 60 deg within --duration 30 s" in (
        result.stderr
    )


def test_every_command_turns_bad_input_into_exit_2():
    commands = list(app.registered_commands)
    commands += [c for g in app.registered_groups for c in g.typer_instance.registered_commands]
    wrapped = reports_input_errors(lambda: None).__code__
    assert len(commands) >= 6
    assert all(c.callback.__code__ is wrapped for c in commands), [c.name for c in commands]

"""``shipid validate``: identified coefficients against measured trials."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, progress, reports_input_errors, shown_warnings


@app.command("validate")
@reports_input_errors
def validate_command(
    trial_files: Annotated[
        list[Path],
        typer.Argument(help="Measured trial files (.csv or .parquet).", metavar="TRIAL"),
    ],
    coefficients: Annotated[
        Path, typer.Option(help="Coefficient file (.json, as `shipid identify` writes).")
    ],
    out: Annotated[Path, typer.Option(help="Output folder.")],
    ship: Annotated[
        str,
        typer.Option(help="The trials' ship: built-in ship name or path of a TOML ship file."),
    ],
    training: Annotated[
        list[Path] | None,
        typer.Option(
            help="The trials the coefficients were identified from, a file or a folder of "
            "them (repeat the option per file): predictions leaving the states they covered "
            "are flagged."
        ),
    ] = None,
    force: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Predict each measured trial from its measured initial state with the identified
    coefficients (turns with their measured rudder, zig-zags closed loop) and compare the
    IMO metrics; writes a report, a table and a figure per trial."""
    from shipid.files import check_output_folder
    from shipid.jobs.validate import fitted_ship, validate_measured, write_validation
    from shipid.trial import Trial, read_distinct

    check_output_folder(out, force, [*trial_files, coefficients, *(training or []), ship])
    fitted, approach = fitted_ship(ship, coefficients)
    trials = read_distinct(trial_files)
    trained = [Trial.read(path) for path in _trial_files(training or [])]
    if trained:
        names = ", ".join(trial.name for trial in trained)
        console.print(f"training states from {len(trained)} trial(s): {names}")
    with shown_warnings(), progress("predicting the trials") as report:
        comparisons = validate_measured(fitted, trials, trained, report, approach)
    folder = write_validation(comparisons, fitted, out, force=force)
    for c in comparisons:
        flags = "; ".join(c.outside_training)
        flags = f"; outside the training states: {flags}" if flags else ""
        console.print(f"{c.name}: {c.summary()}{flags}")
    console.print(f"report written to {folder}/report.html")


def _trial_files(paths: list[Path]) -> list[Path]:
    """The paths, each folder replaced by the trial files (.csv, .parquet) in it."""
    from shipid.errors import InputError

    files = []
    for path in paths:
        if not path.is_dir():
            files.append(path)
            continue
        found = sorted(p for p in path.iterdir() if p.suffix in (".csv", ".parquet"))
        if not found:
            raise InputError(f"--training {path}: no trial files (.csv, .parquet) in the folder")
        files.extend(found)
    return files

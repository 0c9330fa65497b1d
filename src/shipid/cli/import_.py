"""``shipid import``: measured trial files -> shipid trial CSV files."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors, warn


@app.command("import")
@reports_input_errors
def import_command(
    files: Annotated[list[Path], typer.Argument(help="Measured trial files.")],
    fmt: Annotated[
        str, typer.Option("--format", help="Built-in format (marin, hsva) or a format file.")
    ],
    out: Annotated[Path, typer.Option(help="Folder for the trial CSV files (one per input).")],
    ship: Annotated[
        str,
        typer.Option(
            help="The trials' ship (name or TOML file): its starboard rudder sign and the "
            "bounds the trials are checked against."
        ),
    ],
    force: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Import measured trials into shipid CSV files (SI units, radians), all or nothing."""
    from shipid.files import check_output_folder, staged_directory
    from shipid.io import describe_import, import_trials, load_format
    from shipid.ship import load_ship

    inputs: list[str | Path] = [*files, fmt, ship]
    check_output_folder(out, force, inputs)
    format_ = load_format(fmt)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        trials = import_trials(files, format_, load_ship(ship))
    with staged_directory(out, force, inputs) as stage:
        for trial in trials:
            trial.write(stage / f"{trial.name}.csv")
    for warning in caught:
        warn(str(warning.message))
    for trial in trials:
        console.print(describe_import(trial, format_), highlight=False, soft_wrap=True)
    console.print(f"wrote {len(trials)} trial(s) to {out}")

"""``shipid casestudy``: identify on measured trials, predict the others, write the report."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, error_console, reports_input_errors


@app.command("casestudy")
@reports_input_errors
def casestudy_command(
    case: Annotated[str, typer.Argument(help="Built-in case (kvlcc2) or a case file (TOML).")],
    out: Annotated[Path, typer.Option(help="Output folder.")],
    data: Annotated[
        Path | None,
        typer.Option(help="Folder of the measured files (default: the case file's `data`)."),
    ] = None,
    force: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Import a case's measured trials, identify the model on its training trials, predict
    every other trial from its measured initial state and write a report."""
    from shipid.files import check_output_folder
    from shipid.jobs.casestudy.case import load_case, run_case
    from shipid.jobs.casestudy.report import write_case

    loaded = load_case(case)
    check_output_folder(out, force, [case, data or loaded.data])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = run_case(
            loaded,
            data,
            progress=lambda m: error_console.print(
                m, highlight=False, markup=False, soft_wrap=True
            ),
        )
        folder = write_case(result, out, force=force)
    for warning in caught:
        error_console.print(
            f"warning: {warning.message}", highlight=False, markup=False, soft_wrap=True
        )
    for c in result.predictions:
        console.print(f"{c.name}: {c.summary()}", highlight=False, markup=False, soft_wrap=True)
    console.print(
        f"report written to {folder}/report.html", highlight=False, markup=False, soft_wrap=True
    )

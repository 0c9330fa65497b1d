"""``shipid reproduce``: the project's main job."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors, stages


@app.command("reproduce")
@reports_input_errors
def reproduce_command(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("results"),
    force: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
    study: Annotated[
        bool, typer.Option(help="Include the small noise study (--no-study: the paper only).")
    ] = True,
    svg: Annotated[bool, typer.Option(help="Also write every figure as SVG.")] = False,
) -> None:
    """Reproduce the paper's Tables III-V and Figures 1-3, with our identifications beside
    them, predictions of unseen manoeuvres, the IMO check and a small noise study."""
    from shipid.jobs import reproduce as job

    settings = replace(
        job.PAPER,
        study_seeds=job.PAPER.study_seeds if study else 0,
        figure_formats=("png", "svg") if svg else ("png",),
    )
    with stages("starting") as stage:
        folder = job.reproduce(out, force=force, progress=stage, settings=settings)
    console.print(f"results written to {folder}/")

"""``shipid reproduce``: the project's main job."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors
from shipid.reproduce import reproduce


@app.command("reproduce")
@reports_input_errors
def reproduce_command(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("results"),
    force: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Simulate the paper's training manoeuvres; write trials, figures and IMO metrics."""
    with console.status("starting") as status:
        folder = reproduce(out, force=force, progress=lambda message: status.update(message))
    console.print(f"results written to {folder}/")

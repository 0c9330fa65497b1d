"""``shipid resample``: a trial sampled again at a uniform rate."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors
from shipid.errors import InputError


@app.command("resample")
@reports_input_errors
def resample_command(
    trial_file: Annotated[Path, typer.Argument(help="Trial file (.csv or .parquet).")],
    rate: Annotated[float, typer.Option(help="New sampling rate, Hz (e.g. 2).")],
    out: Annotated[Path, typer.Option(help="Trial file to write (.csv or .parquet).")],
) -> None:
    """Resample a trial uniformly: columns interpolated linearly in time (heading unwrapped),
    the commanded rudder delta_c held; no low-pass filter."""
    from shipid.files import check_output_paths
    from shipid.io.files import TRIAL_SUFFIXES
    from shipid.trial import Trial

    check_output_paths({"--out": (out, TRIAL_SUFFIXES)})
    if out.resolve() == trial_file.resolve():
        raise InputError(f"--out {out}: the same file as the input; give another file")
    trial = Trial.read(trial_file).resample(rate)
    trial.write(out)
    console.print(f"wrote {out} ({len(trial)} samples at {rate:g} Hz)")

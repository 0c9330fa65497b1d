"""``shipid study noise``: identification methods compared over noise levels and seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shipid.cli._app import Group, app, console, reports_input_errors
from shipid.errors import InputError

study_app = typer.Typer(help="Studies over many simulated trials.", cls=Group, no_args_is_help=True)
app.add_typer(study_app, name="study")

DEFAULT_METHODS = (
    "svr:central4,svr:spline,svr:kalman,ridge:spline,svr:spline+structured,svr:kalman+refine"
)
"""The paper's solver on raw, spline and Kalman derivatives, ridge, the structured remedy and
the best general method (``+refine``: about 20 s per run of the 20 x 4 default runs)."""


def _split(text: str, option: str) -> list[str]:
    parts = [part.strip() for part in text.split(",") if part.strip()]
    if not parts:
        raise InputError(f"{option}: give a comma-separated list")
    if len(set(parts)) < len(parts):
        raise InputError(f"{option} {text!r}: an entry is given twice (each is run once)")
    return parts


def _levels(text: str) -> list[float]:
    parts = _split(text, "--levels")
    try:
        levels = [float(part) for part in parts]
    except ValueError:
        raise InputError(f"--levels {text!r}: give numbers, e.g. 0,0.005,0.01") from None
    if len(set(levels)) < len(levels):
        raise InputError(f"--levels {text!r}: a level is given twice (each is run once)")
    return levels


@study_app.command("noise")
@reports_input_errors
def noise_command(
    levels: Annotated[
        str, typer.Option(help="Relative noise levels, comma-separated (0.01 = 1 %).")
    ] = "0,0.005,0.01,0.02",
    seeds: Annotated[int, typer.Option(help="Number of noise seeds per level (0, 1, ...).")] = 20,
    methods: Annotated[
        str,
        typer.Option(help="Method specs ESTIMATOR:DERIVATIVE[+REMEDY][+refine], comma-separated."),
    ] = DEFAULT_METHODS,
    out: Annotated[
        Path, typer.Option(help="Output folder (finished cells are kept in its cells/).")
    ] = Path("noise_study"),
    force: Annotated[
        bool, typer.Option(help="Start an existing output folder again (drops its cells).")
    ] = False,
    resume: Annotated[
        bool, typer.Option(help="Continue an existing output folder: compute missing cells only.")
    ] = False,
    n_jobs: Annotated[
        int, typer.Option(help="Local worker processes (1: serial), or --scheduler local's.")
    ] = 2,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Run on Dask: 'local' (a LocalCluster of --n-jobs workers) "
            "or a scheduler address such as tcp://host:8786."
        ),
    ] = None,
) -> None:
    """Identify over noise levels and seeds; write runs.csv, summary.csv and noise_study.png.

    Progress (cells done, total, time left) goes to stderr."""
    from shipid.executor import Executor, ProgressLine
    from shipid.study import StudySettings, run_study_folder

    if resume and force:
        raise InputError("--resume continues the output folder, --force replaces it: give one")
    result = run_study_folder(
        out,
        _levels(levels),
        seeds,
        _split(methods, "--methods"),
        settings=StudySettings(n_jobs=n_jobs),
        executor=Executor(n_jobs=n_jobs, scheduler=scheduler),
        resume=resume,
        force=force,
        progress=ProgressLine("noise study"),
    )
    console.print(result.summary.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    console.print(
        f"wrote {out}/runs.csv, summary.csv and noise_study.png "
        f"({result.computed} of {len(result.runs)} cells computed now)"
    )

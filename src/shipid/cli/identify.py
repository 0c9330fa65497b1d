"""``shipid identify``: coefficients from trial files."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from shipid.cli._app import app, console, reports_input_errors, shown_warnings, stage_progress
from shipid.errors import InputError
from shipid.identification.names import APPROACHES, DERIVATIVE_NAMES, METHOD_NAMES

if TYPE_CHECKING:
    from rich.table import Table

    from shipid.identification import IdentifiedCoefficients

T = TypeVar("T")


Method = Enum("Method", {name: name for name in METHOD_NAMES}, type=str)  # type: ignore[misc]
Derivative = Enum("Derivative", {name: name for name in DERIVATIVE_NAMES}, type=str)  # type: ignore[misc]
Approach = Enum("Approach", {name: name for name in APPROACHES}, type=str)  # type: ignore[misc]
DEFAULT_METHOD = Method("svr")
DEFAULT_DERIVATIVE = Derivative("central4")
DEFAULT_APPROACH = Approach("ship")


MAX_SAMPLES = 200_000
"""Most trial samples ``identify`` takes (all trials together); more: resample first."""


@app.command("identify")
@reports_input_errors
def identify_command(
    trial_files: Annotated[
        list[Path], typer.Argument(help="Trial files (.csv or .parquet).", metavar="TRIAL")
    ],
    ship: Annotated[
        str,
        typer.Option(
            help="Built-in ship name or path of a TOML ship file: "
            "masses, and the reference to compare with."
        ),
    ],
    model: Annotated[
        str | None,
        typer.Option(
            help="Identify this registered term set instead of the ship file's: "
            "abkowitz-40, abkowitz-reference or abkowitz-asymmetric (README, Models).",
        ),
    ] = None,
    method: Annotated[Method, typer.Option(help="Regression method.")] = DEFAULT_METHOD,
    derivative: Annotated[
        Derivative,
        typer.Option(help="Acceleration estimator."),
    ] = DEFAULT_DERIVATIVE,
    C: Annotated[float, typer.Option("--C", help="SVR loss weight C (> 0).")] = 1e8,
    epsilon: Annotated[float, typer.Option(help="SVR tube half-width (>= 0, target units).")] = 0.0,
    out: Annotated[Path, typer.Option(help="Coefficient file to write (.json).")] = Path(
        "coefficients.json"
    ),
    table: Annotated[
        Path | None,
        typer.Option(help="Also write the paper's Tables III-V (.md) or the full table (.csv)."),
    ] = None,
    search: Annotated[
        bool,
        typer.Option(help="Choose C and epsilon per equation by leave-one-manoeuvre-out search."),
    ] = False,
    savgol_window: Annotated[
        int | None, typer.Option(help="Savitzky-Golay window, samples [default: 7].")
    ] = None,
    savgol_order: Annotated[
        int | None, typer.Option(help="Savitzky-Golay polynomial order [default: 3].")
    ] = None,
    n_jobs: Annotated[
        int, typer.Option(help="Parallel workers (>= 1) for --search and --bootstrap.")
    ] = 2,
    remedy: Annotated[
        str,
        typer.Option(
            help="Drift remedy against noisy accelerations: none; noise-injection[:K] (noise of "
            "K times each feature's RMS added to the features, 0 < K <= 1, default 0.01); "
            "difference (fit differences of successive samples); "
            "structured[:TIES] (tie coefficients the physics relates)."
        ),
    ] = "none",
    refine: Annotated[
        bool,
        typer.Option(
            help="Refine by output error (kept only if it predicts left-out trials better) "
            "and report standard errors."
        ),
    ] = False,
    segment: Annotated[
        float | None, typer.Option(help="--refine only: shooting segment length, s [default: 60].")
    ] = None,
    bootstrap: Annotated[
        int | None,
        typer.Option(help="--refine only: bootstrap resamples over trials [default: 0, none]."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="--refine only: seed of the bootstrap [default: 0].")
    ] = None,
    approach: Annotated[
        Approach,
        typer.Option(
            "--approach-speed",
            help="Expand each trial about the ship's U0 (ship) or about the trial's own "
            "approach speed, the mean u before its first rudder order (trial: for measured "
            "trials, whose approach speeds differ).",
        ),
    ] = DEFAULT_APPROACH,
    ignore_ends: Annotated[
        float,
        typer.Option(
            help="Seconds at either end of each trial the regression leaves out: velocities "
            "a smoother estimated from positions at import rest on one side there.",
            metavar="SECONDS",
        ),
    ] = 0.0,
    noise_sigma: Annotated[
        str | None,
        typer.Option(
            help="Known noise levels, e.g. psi=0.1deg,r=0.02deg/s,x=0.5m,u=0.01m/s (channels "
            "x, y, u, v, psi, r; no unit: SI), for --derivative kalman and --refine; the "
            "channels not given are estimated from the trials."
        ),
    ] = None,
) -> None:
    """Identify the coefficients of the ship's model from trials (SI units, radians).

    Refuses trials that cannot determine the coefficients (naming those no trial excites)
    and flags every coefficient whose standard error exceeds 50 % or 100 % of its value.
    """
    from shipid.files import atomic_outputs, check_output_paths
    from shipid.identification import (
        BootstrapSettings,
        OutputErrorSettings,
        Pipeline,
        RefinementFailed,
        SearchSettings,
        derivative_estimator,
    )
    from shipid.identification.fit import SVR_METHODS
    from shipid.model import get_model
    from shipid.noise import parse_noise_sigma
    from shipid.ship import load_ship
    from shipid.trial import read_distinct

    if search and remedy != "none":
        raise InputError("--search tunes C and epsilon without a remedy: drop --remedy or --search")
    if search and method.value not in SVR_METHODS:
        raise InputError("--search tunes C and epsilon: use it with --method svr or svr-sklearn")
    if n_jobs < 1:
        raise InputError(f"--n-jobs must be at least 1 worker, got {n_jobs}")
    check_output_paths(
        {"--out": (out, (".json",)), "--table": (table, (".md", ".csv"))}, [*trial_files, ship]
    )
    given = [
        f
        for f, v in (("--segment", segment), ("--bootstrap", bootstrap), ("--seed", seed))
        if v is not None
    ]
    if given and not refine:
        raise InputError(f"{', '.join(given)} apply only with --refine: add --refine or drop them")
    sigma = {} if noise_sigma is None else parse_noise_sigma(noise_sigma)
    if sigma and not (refine or derivative.value == "kalman"):
        raise InputError("--noise-sigma applies to --derivative kalman and to --refine")
    savgol = {"--savgol-window": savgol_window, "--savgol-order": savgol_order}
    given_savgol = [flag for flag, value in savgol.items() if value is not None]
    if given_savgol and derivative.value != "savgol":
        raise InputError(f"{', '.join(given_savgol)} apply only with --derivative savgol")
    options: dict[str, object] = (
        {
            "window": 7 if savgol_window is None else savgol_window,
            "order": 3 if savgol_order is None else savgol_order,
        }
        if derivative.value == "savgol"
        else {}
    )
    if derivative.value == "kalman" and sigma:
        options["sigma"] = sigma
    refinement = None
    if refine:
        length = OutputErrorSettings.segment if segment is None else segment
        refinement = _flagged("--segment", OutputErrorSettings, segment=length, noise=sigma or None)
    pipeline = Pipeline(
        derivative_estimator(derivative.value, **options),
        method.value,
        remedy,
        search=SearchSettings(n_jobs=n_jobs) if search else None,
        refine=refinement,
        uncertainty=_flagged("--bootstrap", BootstrapSettings, bootstrap, seed or 0, n_jobs)
        if refine and bootstrap
        else None,
        C=C,
        epsilon=epsilon,
        approach=approach.value,
        ignore_ends=ignore_ends,
    )
    loaded = load_ship(ship) if model is None else load_ship(ship).with_model(get_model(model))
    trials = read_distinct(trial_files)
    total = sum(len(trial) for trial in trials)
    if total > MAX_SAMPLES:
        raise InputError(
            f"{total} samples in all: identify takes at most {MAX_SAMPLES}; resample the trials "
            "first, e.g. shipid resample IN --rate 2 --out OUT"
        )
    with stage_progress() as report, shown_warnings():
        try:
            result = pipeline.fit(trials, loaded, progress=report)
        except RefinementFailed as failure:
            settings = {**failure.start.settings, "refinement_failed": str(failure)}
            with atomic_outputs(out) as temporaries:
                replace(failure.start, settings=settings).write_json(temporaries[0])
            raise InputError(f"{failure}; the regression estimate was written to {out}") from None
    with atomic_outputs(*([out, table] if table else [out])) as temporaries:
        result.write_json(temporaries[0])
        if table is not None:
            result.write_table(temporaries[1])
    _print_summary(result, out, table, loaded.starboard_rudder_sign())


def _flagged(flag: str, build: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``build(*args, **kwargs)``, its :class:`InputError` prefixed with the ``flag`` at fault."""
    try:
        return build(*args, **kwargs)
    except InputError as error:
        raise InputError(f"{flag}: {error}") from None


def _print_summary(
    result: IdentifiedCoefficients, out: Path, table: Path | None, starboard_sign: float
) -> None:
    from shipid.identification.checks import describe_checks, physical_checks

    if result.refinement is not None:
        console.print(result.refinement.message)
    if result.uncertainty is not None and result.uncertainty.undetermined:
        undetermined = ", ".join(result.uncertainty.undetermined)
        console.print(f"undetermined (standard error above 100 %): {undetermined}")
    console.print(_equation_grid(result))
    summary = result.summary()
    if summary["n_above_10pct"]:
        console.print(f"{summary['n_above_10pct']} coefficient(s) more than 10 % off")
    checks = physical_checks(result.values, starboard_sign)
    for line in result.flag_summary() + describe_checks(checks):
        console.print(line)
    console.print(f"wrote {out}" + (f" and {table}" if table else ""))


def _equation_grid(result: IdentifiedCoefficients) -> Table:
    """Per equation: the errors against the ship's reference coefficients (if it has them),
    the condition number and the largest variance inflation factor."""
    from rich.table import Table

    rows = result.equation_summary()
    compared = bool(rows["worst"].notna().any())
    derivative = str(result.settings["derivative"]).partition("(")[0]
    against = f"errors against {result.ship}" if compared else "no reference coefficients"
    grid = Table(title=f"{result.method}, {derivative} derivatives: {against}")
    errors = ("median error (%)", "worst error (%)", "worst") if compared else ()
    for column in ("equation", *errors, "condition number", "largest VIF"):
        grid.add_column(column, justify="right")
    for equation, row in rows.iterrows():
        missing = row.isna()
        if not compared and missing["largest_vif_column"]:
            continue  # the all-equations row holds errors only
        cells = [str(equation)]
        if compared:
            cells += (
                ["—", "—", "—"]
                if missing["worst"]
                else [
                    f"{row['median_error_pct']:.3g}",
                    f"{row['worst_error_pct']:.3g}",
                    row["worst"],
                ]
            )
        cells += (
            ["", ""]
            if missing["largest_vif_column"]
            else [
                f"{row['condition_number']:.3g}",
                f"{row['largest_vif']:.3g} ({row['largest_vif_column']})",
            ]
        )
        grid.add_row(*cells)
    return grid

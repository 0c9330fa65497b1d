"""``shipid identify``: coefficients from trial files."""

from __future__ import annotations

from enum import Enum, StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from shipid.cli._app import app, console, progress, reports_input_errors, warn
from shipid.errors import InputError
from shipid.identification.names import DERIVATIVE_NAMES, METHOD_NAMES

if TYPE_CHECKING:
    from shipid.identification import (
        IdentifiedCoefficients,
    )


Method = Enum("Method", {name: name for name in METHOD_NAMES}, type=str)  # type: ignore[misc]
Derivative = Enum("Derivative", {name: name for name in DERIVATIVE_NAMES}, type=str)  # type: ignore[misc]
Approach = StrEnum("Approach", ["ship", "trial"])
DEFAULT_METHOD = Method("svr")
DEFAULT_DERIVATIVE = Derivative("central4")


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
    ] = "mariner",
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
    savgol_window: Annotated[int, typer.Option(help="Savitzky-Golay window, samples.")] = 7,
    savgol_order: Annotated[int, typer.Option(help="Savitzky-Golay polynomial order.")] = 3,
    n_jobs: Annotated[
        int, typer.Option(help="Parallel workers (>= 1) for --search and --bootstrap.")
    ] = 2,
    remedy: Annotated[
        str,
        typer.Option(
            help="Drift remedy against noisy accelerations: none; noise-injection[:K] (fit "
            "on K noisy copies); difference (fit differences of successive samples); "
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
    ] = Approach.ship,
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
    from shipid.cli.refine import RefineOptions, refine_and_report
    from shipid.files import atomic_outputs, check_output_paths
    from shipid.identification import (
        build_problem,
        derivative_estimator,
        fit_problem,
        parse_remedy,
        refinement_basis,
        search_hyperparameters,
    )
    from shipid.identification.estimators import check_non_negative, check_positive
    from shipid.identification.fit import SVR_METHODS, check_settings, subset_regression
    from shipid.identification.regression import check_identifiable
    from shipid.noise import parse_noise_sigma
    from shipid.ship import load_ship
    from shipid.terms import EQUATIONS
    from shipid.trial import Trial
    from shipid.validation import approach_speed

    method_name, derivative_name = method.value, derivative.value
    check_positive(C, "--C")
    check_non_negative(epsilon, "--epsilon")
    check_settings(method_name, C, epsilon)
    chosen_remedy = parse_remedy(remedy)
    if search and chosen_remedy is not None:
        raise InputError("--search tunes C and epsilon without a remedy: drop --remedy or --search")
    if search and method_name not in SVR_METHODS:
        raise InputError("--search tunes C and epsilon: use it with --method svr or svr-sklearn")
    if n_jobs < 1:
        raise InputError(f"--n-jobs must be at least 1 worker, got {n_jobs}")
    check_output_paths({"--out": (out, (".json",)), "--table": (table, (".md", ".csv"))})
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
    refine_options = RefineOptions(
        60.0 if segment is None else segment,
        bootstrap or 0,
        seed or 0,
        n_jobs,
        sigma,
        approach.value,
    )
    if refine:
        refine_options.check(len(trial_files))
    options: dict[str, object] = (
        {"window": savgol_window, "order": savgol_order} if derivative_name == "savgol" else {}
    )
    if derivative_name == "kalman" and sigma:
        options["sigma"] = sigma
    estimator = derivative_estimator(derivative_name, **options)
    loaded = load_ship(ship)
    trials = [Trial.read(path) for path in trial_files]
    total = sum(len(trial) for trial in trials)
    if total > MAX_SAMPLES:
        raise InputError(
            f"{total} samples in all: identify takes at most {MAX_SAMPLES}; resample the trials "
            "first, e.g. shipid resample IN --rate 2 --out OUT"
        )
    speeds = [approach_speed(t) for t in trials] if approach is Approach.trial else None
    problem = build_problem(trials, loaded, estimator, speeds)
    for message in check_identifiable(problem):
        warn(message)
    if search:
        with progress("leave-one-manoeuvre-out search") as report:
            found = search_hyperparameters(problem, method_name, n_jobs=n_jobs, progress=report)
        result = fit_problem(
            problem,
            loaded,
            method_name,
            found.C,
            found.epsilon,
            settings={"search": "leave-one-manoeuvre-out"},
        )
    else:
        result = fit_problem(problem, loaded, method_name, C, epsilon, remedy=chosen_remedy)
    result = result.with_regression_errors(
        {
            name: error
            for equation in EQUATIONS
            for name, error in problem.standard_errors(equation, result.values).items()
        }
    )
    if refine:
        used_C, used_epsilon = result.settings.get("C", C), result.settings.get("epsilon", epsilon)
        result = refine_and_report(
            result,
            trials,
            loaded,
            subset_regression(
                problem, trials, loaded, method_name, used_C, used_epsilon, chosen_remedy
            ),
            refine_options,
            out,
            basis=refinement_basis(chosen_remedy),
        )
    with atomic_outputs(*([out, table] if table else [out])) as temporaries:
        result.write_json(temporaries[0])
        if table is not None:
            result.write_table(temporaries[1])
    _print_summary(result, out, table)


def _print_summary(result: IdentifiedCoefficients, out: Path, table: Path | None) -> None:
    from rich.table import Table

    summary = result.summary()
    grid = Table(
        title=f"{result.method}, {str(result.settings['derivative']).partition('(')[0]} "
        "derivatives: "
        f"errors against {result.ship or 'no reference'}"
    )
    for column in (
        "equation",
        "median error (%)",
        "worst error (%)",
        "worst",
        "condition number",
        "largest VIF",
    ):
        grid.add_column(column, justify="right")
    frame = result.to_frame()
    for equation in ("X", "Y", "N", "all"):
        rows = frame if equation == "all" else frame[frame["equation"] == equation]
        errors = rows["rel_error_pct"].abs().dropna()
        collinearity = _collinearity(result, equation)
        if errors.empty:
            grid.add_row(equation, "—", "—", "—", *collinearity)
        else:
            grid.add_row(
                equation,
                f"{errors.median():.3g}",
                f"{errors.max():.3g}",
                str(errors.idxmax()),
                *collinearity,
            )
    console.print(grid)
    if summary["n_above_10pct"]:
        console.print(f"{summary['n_above_10pct']} coefficient(s) more than 10 % off")
    flags = result.flags()
    for level in sorted(set(flags.values()), reverse=True):
        names = [name for name, flag in flags.items() if flag == level]
        console.print(f"standard error {level} of the value: {', '.join(names)}")
    console.print(f"wrote {out}" + (f" and {table}" if table else ""))


def _collinearity(result: IdentifiedCoefficients, equation: str) -> tuple[str, str]:
    """Condition number (unit-norm columns) and the largest VIF with its column, as text."""
    diagnostics = result.diagnostics.get(equation)
    if not diagnostics:
        return "", ""
    vif = diagnostics["vif"]
    worst = max(vif, key=vif.get)
    return f"{diagnostics['condition_number']:.3g}", f"{vif[worst]:.3g} ({worst})"

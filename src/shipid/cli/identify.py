"""``shipid identify``: coefficients from trial files."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors
from shipid.errors import InputError
from shipid.identification.names import DERIVATIVE_NAMES, METHOD_NAMES

if TYPE_CHECKING:
    from shipid.identification.results import IdentifiedCoefficients

Method = Enum("Method", {name: name for name in METHOD_NAMES}, type=str)  # type: ignore[misc]
Derivative = Enum("Derivative", {name: name for name in DERIVATIVE_NAMES}, type=str)  # type: ignore[misc]
DEFAULT_METHOD = Method("svr")
DEFAULT_DERIVATIVE = Derivative("central4")


def _check_output(path: Path, suffixes: tuple[str, ...], option: str) -> None:
    if path.suffix.lower() not in suffixes:
        raise InputError(f"{option} {path}: use a {' or '.join(suffixes)} file name")
    if not path.parent.is_dir():
        raise InputError(f"{option} {path}: output folder {str(path.parent)!r} does not exist")


@app.command("identify")
@reports_input_errors
def identify_command(
    trial_files: Annotated[list[Path], typer.Argument(help="Trial files (.csv or .parquet).")],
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
    n_jobs: Annotated[int, typer.Option(help="Parallel workers for --search and --bootstrap.")] = 2,
    remedy: Annotated[
        str,
        typer.Option(
            help="Drift remedy: none, noise-injection[:K], difference or structured[:TIES] "
            "(see shipid.identification.remedies)."
        ),
    ] = "none",
    refine: Annotated[
        bool,
        typer.Option(
            help="Refine by output error (kept only if it predicts left-out trials better) "
            "and report standard errors."
        ),
    ] = False,
    segment: Annotated[float, typer.Option(help="--refine: shooting segment length, s.")] = 60.0,
    bootstrap: Annotated[
        int, typer.Option(help="--refine: bootstrap resamples over trials (0: none).")
    ] = 0,
    seed: Annotated[int, typer.Option(help="--refine: seed of the bootstrap resampling.")] = 0,
) -> None:
    """Identify the 40 Abkowitz coefficients from trials (SI units, radians)."""
    from shipid.cli.refine import RefineOptions
    from shipid.identification.derivatives import derivative_estimator
    from shipid.identification.fit import (
        SVR_METHODS,
        check_settings,
        fit_problem,
        subset_regression,
    )
    from shipid.identification.regression import build_problem
    from shipid.identification.remedies import parse_remedy, refinement_basis
    from shipid.ship import load_ship
    from shipid.trial import Trial

    method_name, derivative_name = method.value, derivative.value
    check_settings(method_name, C, epsilon)
    chosen_remedy = parse_remedy(remedy)
    if search and chosen_remedy is not None:
        raise InputError("--search tunes C and epsilon without a remedy: drop --remedy or --search")
    _check_output(out, (".json",), "--out")
    refine_options = RefineOptions(segment, bootstrap, seed, n_jobs)
    if refine:
        refine_options.check(len(trial_files))
    if table is not None:
        _check_output(table, (".md", ".csv"), "--table")
    options = (
        {"window": savgol_window, "order": savgol_order} if derivative_name == "savgol" else {}
    )
    estimator = derivative_estimator(derivative_name, **options)
    loaded = load_ship(ship)
    trials = [Trial.read(path) for path in trial_files]
    problem = build_problem(trials, loaded, estimator)
    if search:
        if method_name not in SVR_METHODS:
            raise InputError(
                "--search tunes C and epsilon: use it with --method svr or svr-sklearn"
            )
        from rich.progress import Progress

        from shipid.identification.search import search_hyperparameters

        with Progress(console=console, transient=True) as bar:
            task = bar.add_task("leave-one-manoeuvre-out search", total=None)
            found = search_hyperparameters(
                problem,
                method_name,
                n_jobs=n_jobs,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
            )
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
    if refine:
        from shipid.cli.refine import refine_and_report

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
    result.write_json(out)
    if table is not None:
        result.write_table(table)
    _print_summary(result, out, table)


def _print_summary(result: IdentifiedCoefficients, out: Path, table: Path | None) -> None:
    from rich.table import Table

    summary = result.summary()
    grid = Table(
        title=f"{result.method}, {result.settings['derivative']}: "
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
    console.print(f"wrote {out}" + (f" and {table}" if table else ""))


def _collinearity(result: IdentifiedCoefficients, equation: str) -> tuple[str, str]:
    """Condition number (unit-norm columns) and the largest VIF with its column, as text."""
    diagnostics = result.diagnostics.get(equation)
    if not diagnostics:
        return "", ""
    vif = diagnostics["vif"]
    worst = max(vif, key=vif.get)
    return f"{diagnostics['condition_number']:.3g}", f"{vif[worst]:.3g} ({worst})"

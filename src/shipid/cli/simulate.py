"""``shipid simulate`` and ``shipid metrics``."""

from __future__ import annotations

import json
import math
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import numpy as np
import pandas as pd
import typer
from rich.table import Table

from shipid.cli._app import app, console, reports_input_errors
from shipid.errors import InputError
from shipid.manoeuvres import Manoeuvre, RudderSequence, Turning, ZigZag
from shipid.metrics import trial_metrics
from shipid.noise import parse_noise
from shipid.plotting import save_figure, trial_figure
from shipid.ship import Ship, load_coefficients, load_ship
from shipid.simulate import simulate
from shipid.trial import Trial


class ManoeuvreKind(StrEnum):
    turning = "turning"
    zigzag = "zigzag"
    prbs = "prbs"
    sequence = "sequence"


class Direction(StrEnum):
    port = "port"
    starboard = "starboard"


class TrialKind(StrEnum):
    turning = "turning"
    zigzag = "zigzag"


ShipOption = Annotated[str, typer.Option(help="Built-in ship name or path of a TOML ship file.")]


def load_ship_with(ship: str, coefficients: Path | None) -> Ship:
    """The ship, with hydrodynamic coefficients replaced from a JSON file if one is given."""
    loaded = load_ship(ship)
    return loaded.with_coefficients(load_coefficients(coefficients)) if coefficients else loaded


def positive_radians(degrees: float, flag: str) -> float:
    """An angle flag given in degrees, checked positive and finite, in radians."""
    if not (math.isfinite(degrees) and degrees > 0):
        raise InputError(f"{flag} must be a positive angle in degrees, got {degrees!r}")
    return math.radians(degrees)


def _rudder_radians(rudder: float | None, ship: Ship, what: str) -> float:
    if rudder is None:
        raise InputError(f"--rudder is required for {what}")
    positive_radians(rudder, "--rudder")
    limit = math.degrees(ship.rudder.max_angle)
    if rudder > limit:
        raise InputError(f"--rudder {rudder:g} deg exceeds the ship's limit of {limit:g} deg")
    return math.radians(rudder)


def _read_sequence(path: Path | None, execute_time: float) -> RudderSequence:
    """A rudder sequence from a CSV file with columns ``t`` (s) and ``delta_c_deg`` (deg)."""
    if path is None:
        raise InputError("--sequence FILE is required for --manoeuvre sequence")
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as err:
        raise InputError(f"{path}: cannot be read ({err})") from None
    missing = [c for c in ("t", "delta_c_deg") if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    return RudderSequence(
        frame["t"].to_numpy(float),
        np.radians(frame["delta_c_deg"].to_numpy(float)),
        execute_time=execute_time,
        name=path.stem,
    )


def build_manoeuvre(
    kind: ManoeuvreKind,
    ship: Ship,
    rudder: float | None,
    heading: float | None,
    first: Direction,
    side: Direction,
    execute_time: float,
    hold: float,
    duration: float,
    seed: int,
    sequence: Path | None,
) -> Manoeuvre:
    """The manoeuvre the ``simulate`` options describe (angles given in degrees)."""
    if kind is ManoeuvreKind.sequence:
        return _read_sequence(sequence, execute_time)
    delta = _rudder_radians(rudder, ship, f"--manoeuvre {kind.value}")
    if kind is ManoeuvreKind.turning:
        return Turning(delta, side=side.value, execute_time=execute_time)
    if kind is ManoeuvreKind.prbs:
        return RudderSequence.prbs(
            delta, hold_time=hold, duration=duration, seed=seed, execute_time=execute_time
        )
    angle = delta if heading is None else positive_radians(heading, "--heading")
    return ZigZag(delta, angle, first=first.value, execute_time=execute_time)


@app.command("simulate")
@reports_input_errors
def simulate_command(
    out: Annotated[Path, typer.Option(help="Trial file to write (.csv or .parquet).")],
    ship: ShipOption = "mariner",
    manoeuvre: Annotated[
        ManoeuvreKind, typer.Option(help="Manoeuvre type.")
    ] = ManoeuvreKind.zigzag,
    rudder: Annotated[float | None, typer.Option(help="Rudder angle magnitude, deg.")] = None,
    heading: Annotated[
        float | None,
        typer.Option(
            help="Zig-zag heading change that reverses the rudder, deg (default: the rudder angle)."
        ),
    ] = None,
    first: Annotated[Direction, typer.Option(help="Zig-zag first execute.")] = Direction.starboard,
    side: Annotated[Direction, typer.Option(help="Turning side.")] = Direction.starboard,
    execute_time: Annotated[float, typer.Option(help="Time of the first rudder order, s.")] = 0.0,
    duration: Annotated[float, typer.Option(help="Length of the record, s.")] = 300.0,
    rate: Annotated[float, typer.Option(help="Output sampling rate, Hz.")] = 2.0,
    max_step: Annotated[float, typer.Option(help="Largest integration step, s.")] = 0.05,
    hold: Annotated[float, typer.Option(help="PRBS: time between sign draws, s.")] = 10.0,
    seed: Annotated[int, typer.Option(help="Random seed of the PRBS and of the noise.")] = 0,
    noise: Annotated[
        str | None,
        typer.Option(
            help="Measurement noise: relative:K (K x each channel's std), sensor, sensor+drift."
        ),
    ] = None,
    sequence: Annotated[
        Path | None,
        typer.Option(help="Sequence: CSV with columns t (s) and delta_c_deg (deg, model sign)."),
    ] = None,
    coefficients: Annotated[
        Path | None,
        typer.Option(
            help="JSON file whose member 'coefficients' replaces the ship's coefficients."
        ),
    ] = None,
    plot: Annotated[Path | None, typer.Option(help="Figure to write (.png, .svg).")] = None,
) -> None:
    """Simulate a manoeuvre and write the trial (SI units, radians)."""
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise InputError(f"--out {out}: use a .csv or .parquet file name")
    loaded = load_ship_with(ship, coefficients)
    plan = build_manoeuvre(
        manoeuvre,
        loaded,
        rudder,
        heading,
        first,
        side,
        execute_time,
        hold,
        duration,
        seed,
        sequence,
    )
    noise_model = parse_noise(noise) if noise is not None else None
    trial = simulate(loaded, plan, duration=duration, rate=rate, max_step=max_step)
    assert isinstance(trial, Trial)
    if noise_model is not None:
        trial = noise_model.apply(trial, seed=seed)
    figure = trial_figure([trial], title=f"{loaded.name}: {plan.label}", ship=loaded)
    trial.write(out)
    if plot is not None:
        save_figure(figure, plot)
    console.print(
        f"wrote {out} ({len(trial)} samples at {rate:g} Hz)" + (f" and {plot}" if plot else "")
    )


@app.command("metrics")
@reports_input_errors
def metrics_command(
    trial_file: Annotated[Path, typer.Argument(help="Trial file (.csv or .parquet).")],
    ship: ShipOption = "mariner",
    kind: Annotated[
        TrialKind | None, typer.Option(help="Manoeuvre type (default: inferred from delta_c).")
    ] = None,
    heading: Annotated[
        float | None, typer.Option(help="Zig-zag heading angle, deg (default: inferred).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
) -> None:
    """IMO manoeuvring metrics of a trial and the MSC.137(76) criteria they can be judged on."""
    trial = Trial.read(trial_file)
    result = trial_metrics(
        trial,
        load_ship(ship).L,
        kind=kind.value if kind else None,
        heading=None if heading is None else positive_radians(heading, "--heading"),
    )
    if as_json:
        typer.echo(json.dumps(result, indent=2))
        return
    table = Table(title=f"{trial_file.name}: {result['kind']}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in result.items():
        if key not in ("kind", "criteria"):
            table.add_row(key, _shown(value))
    verdict = {True: "[green]pass[/]", False: "[red]FAIL[/]", None: "not reached"}
    for criterion in result["criteria"]:  # type: ignore[attr-defined]
        shown = _shown(criterion["value"])
        table.add_row(
            f"criterion {criterion['name']}",
            f"{shown} <= {criterion['limit']:.2f} {criterion['unit']}: "
            f"{verdict[criterion['passed']]}",
        )
    console.print(table)


def _shown(value: object) -> str:
    if value is None:
        return "not reached"
    return f"{value:.2f}" if isinstance(value, float) else str(value)

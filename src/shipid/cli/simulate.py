"""``shipid simulate`` and ``shipid metrics``."""

from __future__ import annotations

import json
import math
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from shipid.cli._app import app, console, reports_input_errors, shown_warnings, warn
from shipid.errors import InputError, positive

if TYPE_CHECKING:
    from shipid.manoeuvres import Manoeuvre
    from shipid.ship import Ship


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


FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def positive_radians(degrees: float, flag: str) -> float:
    """An angle flag given in degrees, checked positive and finite, in radians."""
    return math.radians(positive(degrees, flag, "angle in degrees"))


def _rudder_radians(rudder: float | None, ship: Ship, what: str) -> float:
    if rudder is None:
        raise InputError(f"--rudder is required for {what}")
    positive_radians(rudder, "--rudder")
    limit = math.degrees(ship.rudder.max_angle)
    if rudder > limit:
        raise InputError(f"--rudder {rudder:g} deg exceeds the ship's limit of {limit:g} deg")
    return math.radians(rudder)


def build_manoeuvre(
    kind: ManoeuvreKind,
    ship: Ship,
    rudder: float | None,
    heading: float | None,
    first: Direction | None,
    side: Direction | None,
    execute_time: float,
    hold: float,
    duration: float,
    seed: int,
    sequence: Path | None,
) -> Manoeuvre:
    """The manoeuvre the ``simulate`` options describe (angles given in degrees)."""
    from shipid.io.files import read_rudder_sequence
    from shipid.manoeuvres import RudderSequence, Turning, ZigZag

    side = side or Direction.starboard
    first = first or Direction.starboard

    if kind is ManoeuvreKind.sequence:
        if sequence is None:
            raise InputError("--sequence FILE is required for --manoeuvre sequence")
        return read_rudder_sequence(sequence, execute_time=execute_time)
    delta = _rudder_radians(rudder, ship, f"--manoeuvre {kind.value}")
    if kind is ManoeuvreKind.turning:
        return Turning(delta, side=side.value, execute_time=execute_time)
    if kind is ManoeuvreKind.prbs:
        return RudderSequence.prbs(
            delta, hold_time=hold, duration=duration, seed=seed, execute_time=execute_time
        )
    angle = delta if heading is None else positive_radians(heading, "--heading")
    return ZigZag(delta, angle, first=first.value, execute_time=execute_time)


MAX_RATE = 100.0
"""Hz: the largest output rate ``simulate`` writes (a 300 s record: 30 000 samples)."""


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
            help="Zig-zag only: heading change that reverses the rudder, deg "
            "(default: the rudder angle)."
        ),
    ] = None,
    first: Annotated[
        Direction | None, typer.Option(help="Zig-zag first execute [default: starboard].")
    ] = None,
    side: Annotated[
        Direction | None, typer.Option(help="Turning side [default: starboard].")
    ] = None,
    execute_time: Annotated[
        float, typer.Option(help="Time of the first rudder order, s (before --duration).")
    ] = 0.0,
    duration: Annotated[float, typer.Option(help="Length of the record, s.")] = 300.0,
    rate: Annotated[float, typer.Option(help="Output sampling rate, Hz.")] = 2.0,
    max_step: Annotated[float, typer.Option(help="Largest integration step, s.")] = 0.05,
    hold: Annotated[
        float | None, typer.Option(help="PRBS only: time between sign draws, s [default: 10].")
    ] = None,
    seed: Annotated[int, typer.Option(help="Random seed (>= 0) of the PRBS and of the noise.")] = 0,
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
            help=(
                "JSON file whose member 'coefficients' (every coefficient of the ship's model:"
                " 40 for abkowitz-40) replaces the ship's."
            )
        ),
    ] = None,
    partial: Annotated[
        bool,
        typer.Option(help="Accept a --coefficients file lacking names: the ship's values fill in."),
    ] = False,
    plot: Annotated[Path | None, typer.Option(help="Figure to write (.png, .svg, .pdf).")] = None,
) -> None:
    """Simulate a manoeuvre and write the trial (SI units, radians)."""
    from shipid.files import atomic_outputs, check_output_paths
    from shipid.io.files import TRIAL_SUFFIXES
    from shipid.manoeuvres import ZigZag
    from shipid.metrics import infer_kind
    from shipid.noise import parse_noise
    from shipid.plotting import save_figure, trial_figure
    from shipid.ship import load_ship_with
    from shipid.simulate import simulate
    from shipid.trial import Trial

    check_output_paths(
        {"--out": (out, TRIAL_SUFFIXES), "--plot": (plot, FIGURE_SUFFIXES)},
        [path for path in (sequence, coefficients, ship) if path is not None],
    )
    for flag, value in (("--duration", duration), ("--rate", rate), ("--max-step", max_step)):
        positive(value, flag)
    if rate > MAX_RATE:
        raise InputError(f"--rate {rate:g} Hz: at most {MAX_RATE:g} Hz (a manoeuvre needs less)")
    if not (math.isfinite(execute_time) and 0 <= execute_time < duration):
        raise InputError(
            f"--execute-time {execute_time:g} s must lie in [0, --duration {duration:g} s)"
        )
    if seed < 0:
        raise InputError(f"--seed must be a non-negative integer, got {seed}")
    _refuse_ignored(
        manoeuvre, heading=heading, first=first, side=side, hold=hold, sequence=sequence
    )
    with shown_warnings():
        loaded = load_ship_with(ship, coefficients, partial)
    plan = build_manoeuvre(
        manoeuvre,
        loaded,
        rudder,
        heading,
        first,
        side,
        execute_time,
        10.0 if hold is None else positive(hold, "--hold"),
        duration,
        seed,
        sequence,
    )
    noise_model = parse_noise(noise) if noise is not None else None
    trial = simulate(loaded, plan, duration=duration, rate=rate, max_step=max_step)
    assert isinstance(trial, Trial)
    if isinstance(plan, ZigZag) and infer_kind(trial) != "zigzag":
        warn(
            f"the heading change never reaches {math.degrees(plan.heading):g} deg within "
            f"--duration {duration:g} s: the rudder is never reversed (a turn, not a zig-zag)"
        )
    if noise_model is not None:
        trial = noise_model.apply(trial, seed=seed)
    figure = (
        trial_figure([trial], title=f"{loaded.name}: {plan.label}", ship=loaded) if plot else None
    )
    with atomic_outputs(*([out, plot] if plot else [out])) as temporaries:
        trial.write(temporaries[0])
        if figure is not None:
            save_figure(figure, temporaries[1])
    console.print(
        f"wrote {out} ({len(trial)} samples at {rate:g} Hz)" + (f" and {plot}" if plot else "")
    )


def _refuse_ignored(kind: ManoeuvreKind, **given: object) -> None:
    """Refuse a flag that the manoeuvre ``kind`` would ignore."""
    applies = {
        "heading": ManoeuvreKind.zigzag,
        "first": ManoeuvreKind.zigzag,
        "side": ManoeuvreKind.turning,
        "hold": ManoeuvreKind.prbs,
        "sequence": ManoeuvreKind.sequence,
    }
    for name, value in given.items():
        if value is not None and kind is not applies[name]:
            raise InputError(
                f"--{name} applies to --manoeuvre {applies[name].value} only, not {kind.value}"
            )


@app.command("metrics")
@reports_input_errors
def metrics_command(
    trial_file: Annotated[Path, typer.Argument(help="Trial file (.csv or .parquet).")],
    ship: Annotated[
        str,
        typer.Option(
            help="The trial's ship: built-in ship name or path of a TOML ship file (its length "
            "L gives the multiples of L and the criteria)."
        ),
    ],
    kind: Annotated[
        TrialKind | None, typer.Option(help="Manoeuvre type (default: inferred from delta_c).")
    ] = None,
    heading: Annotated[
        float | None, typer.Option(help="Zig-zag heading angle, deg (default: inferred).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
) -> None:
    """IMO manoeuvring metrics of a trial and the MSC.137(76) criteria they can be judged on.

    Distances in m and in ship lengths L; a metric the trial does not define is shown as
    "not reached" with the reason.  --json keeps full precision.
    """
    from rich.table import Table

    from shipid.metrics import trial_metrics
    from shipid.ship import load_ship
    from shipid.trial import Trial

    loaded = load_ship(ship)
    trial = Trial.read(trial_file)
    result = trial_metrics(
        trial,
        loaded.L,
        kind=kind.value if kind else None,
        heading=None if heading is None else positive_radians(heading, "--heading"),
        rudder_limit=loaded.rudder.max_angle,
        starboard_sign=loaded.known_starboard_rudder_sign(),
    )
    if heading is not None and result.kind != "zigzag":
        raise InputError("--heading is the zig-zag heading angle; this trial is a turn")
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=2))
        return
    table = Table(title=f"{trial_file.name}: {result.kind}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    shown = {**vars(result.metrics), "length_over_speed_s": result.length_over_speed_s}
    for key, value in shown.items():
        if key in _SHOWN:
            label, unit = _SHOWN[key]
            table.add_row(label, _with_unit(value, unit, loaded.L))
    for criterion in result.criteria:
        verdict = {True: "pass", False: "FAIL", None: "not judged"}[criterion.passed]
        table.add_row(
            f"criterion: {criterion.name.replace('_', ' ')}",
            f"{_with_unit(criterion.value, criterion.unit, loaded.L)} <= "
            f"{_with_unit(criterion.limit, criterion.unit, loaded.L)}: {verdict}",
        )
    console.print(table)
    if not result.criteria:
        console.print(
            "criteria: none apply (MSC.137(76) judges 35 deg turns and 10/10, 20/20 zig-zags)"
        )
    for key, reason in result.reasons.items():
        console.print(f"{_SHOWN[key][0]} ({_SHOWN[key][1]}): not reached: {reason}")


_SHOWN: dict[str, tuple[str, str]] = {
    "side": ("side", ""),
    "first_execute": ("first execute", ""),
    "rudder_deg": ("rudder", "deg"),
    "heading_deg": ("heading", "deg"),
    "execute_time_s": ("first execute at", "s"),
    "approach_speed_m_s": ("approach speed", "m/s"),
    "advance_m": ("advance", "m"),
    "transfer_m": ("transfer", "m"),
    "tactical_diameter_m": ("tactical diameter", "m"),
    "steady_turning_diameter_m": ("steady turning diameter", "m"),
    "speed_loss": ("speed loss", "%"),
    "speed_loss_m_s": ("speed loss", "m/s"),
    "time_to_second_execute_s": ("time to second execute", "s"),
    "initial_turning_distance_m": ("initial turning distance", "m"),
    "first_overshoot_deg": ("first overshoot", "deg"),
    "second_overshoot_deg": ("second overshoot", "deg"),
    "length_over_speed_s": ("L / V", "s"),
}
"""Metric key -> (label, display unit) of the ``metrics`` table."""


def _with_unit(value: object, unit: str, length: float) -> str:
    """A metric for display: rounded, with its unit, lengths also in multiples of L."""
    if value is None:
        return "not reached"
    if not isinstance(value, float | int) or isinstance(value, bool):
        return str(value)
    if unit == "%":
        return f"{100 * value:.1f} %"
    if unit == "m":
        return f"{value:.1f} m ({value / length:.2f} L)"
    return f"{value:.2f} {unit}"

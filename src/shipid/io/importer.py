"""Import of measured free-running trials into :class:`~shipid.trial.Trial` objects.

The steps, in order: read the text table the format describes (blank rows dropped, any other bad
row an error naming the file and line), convert to SI units, rebuild rounded time stamps, unwrap
the heading, resample uneven stamps, negate y, v, psi, r of z-up axes, turn latitude and
longitude into x, y (m north and east of the first fix), turn earth-fixed velocities into
body-fixed ones, move positions and velocities from the point measured to midship, Froude-scale
to full scale, convert the rudder sign, estimate u, v and/or r
when the source lacks them (:func:`shipid.identification.state_estimation.estimate_motion`),
reconstruct ``delta_c`` when the source has none (:mod:`shipid.io.command`) and check the
measured channels against each other (:mod:`shipid.io.consistency`). Positions and heading are
kept as measured (x, y need not point along the initial heading).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pymap3d
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.io.command import reconstruct_command
from shipid.io.consistency import check_approach, check_velocity_frame, check_yaw_rate
from shipid.io.formats import CLOCK, DATETIME, Z_UP_NEGATED, Format, load_format
from shipid.metrics import execute_index
from shipid.ship import Ship
from shipid.trial import MAX_GAP, Trial

Channels = dict[str, NDArray[np.float64]]
REBUILD_JITTER = 0.1  # sample intervals a stamp may differ from t0 + i / rate beyond rounding


def import_trial(
    path: str | Path, fmt: Format | str | Path, starboard_rudder: Ship | float | None = None
) -> Trial:
    """Read one measured trial described by ``fmt`` (a :class:`Format`, built-in name or path).

    ``starboard_rudder`` is the sign of the model's rudder angle that turns the ship to
    starboard (a :class:`Ship` gives :meth:`Ship.starboard_rudder_sign`); a format whose
    ``[rudder] sign = "physical"`` needs it, one giving the model sign does not.
    The trial's angle channels are checked (:func:`shipid.trial.check_trial_data`), with
    a :class:`Ship` against its plausibility bounds too (r', the rudder limit, a ship turning
    away from its rudder orders or turning without rudder).
    The result is in SI units and radians at full scale when ``[scale]`` is given; the
    trial's ``n`` holds the propeller speed (rev/s) when the format maps it.

    With a :class:`Ship`, the straight approach before the first order is checked against
    it (:func:`shipid.io.consistency.check_approach`): its drift angle, and its speed against
    the ship's U0.

    Estimated channels are not checked: the velocity frame check (u, v against the track) is
    skipped when u, v are estimated from that track, the yaw rate check (r against dpsi/dt)
    when r is estimated from psi; either would pass by construction.

    Raises
    ------
    InputError
        For an unreadable file, a bad row (naming the line), a missing column, time stamps
        not fitting ``[time] rebuild``, non-uniform time when a channel is estimated, a yaw
        rate off by the degree factor, or a trial without rudder activity when ``delta_c``
        must be reconstructed.
    """
    fmt = fmt if isinstance(fmt, Format) else load_format(fmt)
    path = Path(path)
    values, lines, stamps = read_source(path, fmt)
    channels = {c: values[c] * fmt.factor(c) for c in values}
    channels["t"] = _time(channels["t"], lines, stamps, fmt, path)
    for angle in ("psi", "cog"):  # continuous for the resampling's interpolation
        if angle in channels:
            channels[angle] = np.unwrap(channels[angle])
    if fmt.resample_rate is not None:
        channels = _resampled(channels, fmt.resample_rate, lines, path)
    _axes(channels, fmt)
    if "lat" in channels:  # absolute positions: no axes to negate
        channels["x"], channels["y"] = north_east(
            channels.pop("lat"), channels.pop("lon"), str(path)
        )
    if fmt.velocities == "ground":  # over ground: north and east velocities
        sog, cog = channels.pop("sog"), channels.pop("cog")
        channels["u"], channels["v"] = sog * np.cos(cog), sog * np.sin(cog)
    raw_u, raw_v = channels.get("u"), channels.get("v")
    if fmt.velocities in ("earth", "ground"):
        channels["u"], channels["v"] = _earth_to_body(channels["u"], channels["v"], channels["psi"])
    track = channels["x"], channels["y"]  # of the point measured, as its velocities
    if fmt.measured_at is not None:
        _to_midship(channels, *fmt.measured_at)
    start = float(channels["t"][0])  # the clock's start stays: a time of day, say
    for channel in channels:
        channels[channel] = channels[channel] * fmt.froude(channel)
    channels["t"] = start + (channels["t"] - start * fmt.froude("t"))  # durations full scale
    _rudder_sign(channels, fmt, starboard_rudder, path)
    if fmt.estimated:
        channels |= _estimate(channels, str(path), fmt)
    if "delta_c" not in channels:
        channels["delta_c"] = reconstruct_command(
            channels["t"], channels["delta"], source=str(path)
        )
    t, psi = channels["t"], channels["psi"]
    if raw_u is not None and raw_v is not None and fmt.velocities is not None:
        scale, length = fmt.froude("u"), fmt.froude("x")
        x, y = track[0] * length, track[1] * length
        check_velocity_frame(t, x, y, psi, raw_u * scale, raw_v * scale, fmt.velocities, str(path))
    if "r" not in fmt.estimated:
        check_yaw_rate(t, psi, channels["r"], str(path))
    channels["U"] = np.hypot(channels["u"], channels["v"])
    ship = starboard_rudder if isinstance(starboard_rudder, Ship) else None
    trial = Trial.from_columns(channels, name=path.stem, source=str(path), ship=ship)
    if ship is not None:
        check_approach(trial, ship.U0, str(path))
    return trial


def north_east(
    lat: NDArray[np.float64], lon: NDArray[np.float64], source: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """North and east (m) of the first fix in its local tangent plane (WGS84, height 0), from
    latitude and longitude in rad; shipid's earth axes (x north, y east).

    Raises
    ------
    InputError
        When a latitude is beyond +-90 deg or a longitude beyond +-360 deg (angles read in the
        wrong unit), naming ``source``, the channel and the row.
    """
    for name, values, limit in (("lat", lat, math.pi / 2), ("lon", lon, 2 * math.pi)):
        bad = np.flatnonzero(np.abs(values) > limit)
        if bad.size:
            raise InputError(
                f"{source}: column {name!r} is {math.degrees(values[bad[0]]):g} deg at row "
                f"{bad[0]}, beyond +-{math.degrees(limit):g} deg: is its unit right?"
            )
    north, east, _ = pymap3d.geodetic2ned(lat, lon, 0.0, lat[0], lon[0], 0.0, deg=False)
    return np.asarray(north, dtype=float), np.asarray(east, dtype=float)


def import_trials(
    paths: Iterable[str | Path],
    fmt: Format | str | Path,
    starboard_rudder: Ship | float | None = None,
) -> list[Trial]:
    """:func:`import_trial` of every path with one format (loaded once); stems must differ."""
    fmt = fmt if isinstance(fmt, Format) else load_format(fmt)
    files = [Path(p) for p in paths]
    stems = [f.stem for f in files]
    repeated = sorted({s for s in stems if stems.count(s) > 1})
    if repeated:
        raise InputError(f"input files share the name(s) {', '.join(repeated)}")
    return [import_trial(f, fmt, starboard_rudder) for f in files]


def describe_import(trial: Trial, fmt: Format) -> str:
    """One line about an imported trial: samples, duration, rate, approach speed, steps done."""
    duration = float(trial.t[-1] - trial.t[0])
    approach = trial.U[: max(execute_index(trial), 1)]  # the first sample, ordered at once
    return (
        f"{trial.name}: {len(trial)} samples, {duration:.1f} s at {1 / trial.sample_interval:.3g}"
        f" Hz, approach speed {float(np.mean(approach)):.2f} m/s"
        + "".join(f"; {step}" for step in fmt.transformations())
    )


def read_source(path: Path, fmt: Format) -> tuple[Channels, NDArray[np.int_], list[str]]:
    """The mapped channels (source units), the file line (1-based) of each row, the time texts.

    Raises
    ------
    InputError
        When the file is missing, not decodable in the format's encoding, lacks a mapped
        column, or has a row with the wrong field count or a non-numeric mapped field.
    """
    lines = _decoded_lines(path, fmt)
    skip = _preamble(lines, fmt)
    names = fmt.names or _without_trailing_empty(
        _split(_header(lines, fmt, path, skip), fmt.delimiter)
    )
    missing = [f"{c} = {s!r}" for c, s in fmt.columns.items() if s not in names]
    if missing:
        raise InputError(
            f"{path}: column(s) missing from the header ({', '.join(missing)}); "
            f"the file has {', '.join(names)}"
        )
    index = {c: names.index(s) for c, s in fmt.columns.items()}
    stamp_readers = {CLOCK: _clock, DATETIME: _datetime}
    readers = [(j, stamp_readers.get(fmt.units[c], _number)) for c, j in index.items()]
    rows, numbers, stamps = [], [], []
    first = skip + fmt.header_lines
    for number, line in enumerate(lines[first:], start=first + 1):
        if fmt.comment is not None and line.lstrip().startswith(fmt.comment):
            continue
        fields = _split(line, fmt.delimiter)
        if not any(fields):
            continue
        if len(fields) == len(names) + 1:
            fields = list(_without_trailing_empty(fields))
        if fmt.decimal != ".":
            fields = [field.replace(fmt.decimal, ".") for field in fields]
        if len(fields) != len(names):
            raise InputError(f"{path}, line {number}: {len(fields)} fields, expected {len(names)}")
        rows.append([read(fields[j], path, number, names[j]) for j, read in readers])
        numbers.append(number)
        stamps.append(fields[index["t"]])
    if not rows:
        raise InputError(f"{path}: no data rows after {first} header line(s)")
    table = np.array(rows)
    channels = {c: table[:, k] for k, c in enumerate(index)}
    if fmt.units["t"] == CLOCK:
        channels["t"] = _past_midnight(channels["t"])
    if fmt.units["t"] == DATETIME:
        channels["t"] = channels["t"] - 86400.0 * math.floor(channels["t"][0] / 86400.0)
    return channels, np.array(numbers), stamps


def _decoded_lines(path: Path, fmt: Format) -> list[str]:
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a measured trial file")
    if not path.is_file():
        raise InputError(f"trial file {str(path)!r} does not exist")
    raw = path.read_bytes()
    if raw.startswith(b"\xef\xbb\xbf") and fmt.encoding.lower().replace("_", "-") in (
        "utf-8",
        "utf8",
    ):
        raw = raw[3:]  # a byte-order mark (spreadsheet exports), not part of the header
    try:
        text = raw.decode(fmt.encoding)
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError(
            f"{path}: not decodable as {fmt.encoding} (line {line}, byte {raw[err.start]:#04x}); "
            f"check source.encoding in {fmt.origin}"
        ) from None
    return text.splitlines()


def _preamble(lines: list[str], fmt: Format) -> int:
    """How many comment and blank lines open the file, if the format's ``comment_preamble``
    leaves them out of its header counts; else 0."""
    if not fmt.comment_preamble:
        return 0
    assert fmt.comment is not None
    count = 0
    while count < len(lines) and (
        not lines[count].strip() or lines[count].lstrip().startswith(fmt.comment)
    ):
        count += 1
    return count


def _header(lines: list[str], fmt: Format, path: Path, skip: int) -> str:
    assert fmt.header_row is not None
    if len(lines) < skip + fmt.header_row:
        raise InputError(f"{path}: no header line {fmt.header_row} (the file is too short)")
    return lines[skip + fmt.header_row - 1]


def _without_trailing_empty(fields: list[str]) -> tuple[str, ...]:
    """The fields without an empty last one: a line ended by a delimiter, as many loggers and
    spreadsheets write."""
    return tuple(fields[:-1] if fields and not fields[-1] else fields)


def _split(line: str, delimiter: str | None) -> list[str]:
    """A line's fields: separated by whitespace (``delimiter`` None), or by ``delimiter`` and
    stripped; a one-character delimiter is read as CSV, so a field in double quotes (as
    spreadsheets write names) loses its quotes and may hold the delimiter."""
    if delimiter is None:
        return line.split()
    if len(delimiter) == 1:
        return [
            f.strip()
            for f in next(csv.reader([line], delimiter=delimiter, skipinitialspace=True), [])
        ]
    return [field.strip() for field in line.split(delimiter)]


def _number(text: str, path: Path, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise InputError(f"{path}, line {line}: column {column!r}: {text!r} is not a number")
    return value


def _clock(text: str, path: Path, line: int, column: str) -> float:
    """Seconds since midnight of a clock stamp ``hh:mm:ss[.fff]`` (or ``mm:ss[.fff]``)."""
    try:
        parts = [float(part) for part in text.split(":")]
    except ValueError:
        parts = []
    if (
        len(parts) not in (2, 3)
        or not all(math.isfinite(p) and p >= 0 for p in parts)
        or any(p >= 60 for p in parts[1:])
    ):
        raise InputError(
            f"{path}, line {line}: column {column!r}: {text!r} is not a clock time hh:mm:ss"
        )
    seconds = 0.0
    for part in parts:
        seconds = 60 * seconds + part
    return seconds


def _datetime(text: str, path: Path, line: int, column: str) -> float:
    """POSIX seconds of an ISO 8601 date-time stamp (UTC unless it gives an offset)."""
    try:
        stamp = datetime.fromisoformat(text)
    except ValueError:
        raise InputError(
            f"{path}, line {line}: column {column!r}: {text!r} is not an ISO 8601 date-time "
            "(e.g. 2026-05-03T12:34:56.789)"
        ) from None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=UTC)
    return stamp.timestamp()


def _past_midnight(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clock seconds made continuous across midnight: a fall of more than 12 h adds a day."""
    days = np.concatenate([[0], np.cumsum(np.diff(t) < -43200.0)])
    return t + 86400.0 * days


def _time(
    t: NDArray[np.float64], lines: NDArray[np.int_], stamps: list[str], fmt: Format, path: Path
) -> NDArray[np.float64]:
    """The time (s): rebuilt at ``fmt.rebuild_rate`` (checked against the stamps) or as given.

    A rebuilt time must match every stamp within the stamp's printed rounding (half its last
    digit) plus :data:`REBUILD_JITTER` sample intervals; a wrong rate or a lost row fails.
    """
    if fmt.rebuild_rate is None:
        steps = np.diff(t)
        bad = np.flatnonzero(steps <= 0)
        if bad.size:
            k = bad[0]
            why = (
                f"repeats the stamp of the line before (stamps printed rounded: give [time] "
                f"rebuild = RATE in {fmt.origin}; a row the logger wrote twice: remove it)"
                if steps[k] == 0
                else f"goes back by {-steps[k]:.6g} s (two records joined, or a clock reset?)"
            )
            raise InputError(
                f"{path}, line {lines[k + 1]}: time is not strictly increasing: it {why}"
            )
        return t
    rebuilt = t[0] + np.arange(len(t)) / fmt.rebuild_rate
    rounding = np.array([_half_quantum(s) for s in stamps]) * fmt.factor("t")
    allowed = rounding * (1 + 1e-9) + REBUILD_JITTER / fmt.rebuild_rate
    bad = np.flatnonzero(np.abs(rebuilt - t) > allowed)
    if bad.size:
        k = int(bad[0])
        raise InputError(
            f"{path}, line {lines[k]}: time stamp {stamps[k]} does not fit the time rebuilt at "
            f"{fmt.rebuild_rate:g} Hz ({rebuilt[k]:.6g} s, rounding allows {allowed[k]:.3g} s)"
        )
    return rebuilt


def _resampled(channels: Channels, rate: float, lines: NDArray[np.int_], path: Path) -> Channels:
    """The channels interpolated linearly onto ``t0 + i / rate`` (Hz; the heading unwrapped),
    the command ``delta_c`` held from its latest sample.

    Raises
    ------
    InputError
        At a gap longer than :data:`shipid.trial.MAX_GAP` median intervals (naming the line after
        it): interpolation would invent the samples lost there; and for a rate more than 5 %
        above the source's (interpolated samples carry nothing new, and the velocities
        estimated from them would differentiate the interpolation's corners).
    """
    t = channels["t"]
    steps = np.diff(t)
    median = float(np.median(steps))
    if rate > 1.05 / median:
        raise InputError(
            f"{path}: [time] resample = {rate:g} Hz is above the source's rate, "
            f"{1 / median:.4g} Hz (median interval {median:.4g} s): give at most that"
        )
    gaps = np.flatnonzero(steps > MAX_GAP * median)
    if gaps.size:
        k = int(gaps[0])
        raise InputError(
            f"{path}, line {lines[k + 1]}: {steps[k]:.6g} s since the previous sample, "
            f"{steps[k] / median:.1f} times the median interval {median:.6g} s: samples are "
            "missing there, and resampling would invent them"
        )
    times = t[0] + np.arange(math.floor((t[-1] - t[0]) * rate + 1e-9) + 1) / rate
    resampled = {c: np.interp(times, t, values) for c, values in channels.items()}
    if "delta_c" in channels:
        resampled["delta_c"] = channels["delta_c"][np.searchsorted(t, times, side="right") - 1]
    return resampled


def _half_quantum(text: str) -> float:
    """Half the last printed digit of a number's or a stamp's text, e.g. 0.005 for
    ``1.36E+00``, 0.0005 for ``12:34:56.789+02:00``."""
    if ":" in text:  # a clock or date-time stamp: the decimals of its seconds
        decimals = text.partition(".")[2]
        return 0.5 * 10.0 ** -(len(decimals) - len(decimals.lstrip("0123456789")))
    mantissa, _, exponent = text.lower().partition("e")
    return 0.5 * 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))


def _estimate(channels: Channels, source: str, fmt: Format) -> Channels:
    """The u, v and/or r the source lacks, from the smoother on the SI, full-scale channels."""
    # imported here: the smoother's numba kernel is loaded only when a channel is missing
    from shipid.identification.state_estimation import estimate_motion

    t, x, y, psi = (channels[c] for c in ("t", "x", "y", "psi"))
    measured = {c: channels[c] for c in ("u", "v", "r") if c in channels}
    try:
        return estimate_motion(t, x, y, psi, source=source, **measured)
    except InputError as err:
        if fmt.rebuild_rate is not None or fmt.resample_rate is not None:
            raise
        scaled = " (at full scale)" if fmt.froude_factor is not None else ""
        raise InputError(
            f"{err}{scaled}: in {fmt.origin}, give [time] rebuild = RATE for stamps printed "
            "rounded, or resample = RATE for a logger's uneven clock (RATE in the source's Hz)"
        ) from None


def _earth_to_body(
    u: NDArray[np.float64], v: NDArray[np.float64], psi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Body-fixed (u, v) from earth-fixed (dx/dt, dy/dt), m/s, with the heading psi (rad)."""
    cos, sin = np.cos(psi), np.sin(psi)
    return u * cos + v * sin, -u * sin + v * cos


def _to_midship(channels: Channels, forward: float, starboard: float) -> None:
    """Move x, y (m) and body-fixed u, v (m/s) in place from the point measured, ``forward``
    and ``starboard`` of midship (m), to midship: the point's position is midship's plus the
    offset turned by psi, its velocity midship's plus r times the offset turned by 90 deg
    (u_p = u - r starboard, v_p = v + r forward; r from dpsi/dt when not measured)."""
    psi = channels["psi"]
    cos, sin = np.cos(psi), np.sin(psi)
    channels["x"] = channels["x"] - (forward * cos - starboard * sin)
    channels["y"] = channels["y"] - (forward * sin + starboard * cos)
    if "u" in channels:
        r = channels["r"] if "r" in channels else np.gradient(psi, channels["t"])
        channels["u"] = channels["u"] + r * starboard
        channels["v"] = channels["v"] - r * forward


def _axes(channels: Channels, fmt: Format) -> None:
    """Turn z-up axes (y to port, psi and r counter-clockwise) into shipid's z-down ones; the
    rudder is not negated (its sign is ``[rudder]``'s)."""
    if fmt.axes == "z-up":
        for channel in Z_UP_NEGATED:
            if channel in channels:
                channels[channel] = -channels[channel]


def _starboard_sign(starboard_rudder: Ship | float | None, fmt: Format, path: Path) -> float:
    if starboard_rudder is None:
        raise InputError(
            f"{path}: format {fmt.name!r} gives the rudder's physical sign (positive to "
            f"{fmt.rudder_positive}); which sign of the model's delta turns the ship to "
            "starboard is the ship's: give the ship (--ship)"
        )
    if isinstance(starboard_rudder, Ship):
        return starboard_rudder.starboard_rudder_sign()
    if starboard_rudder not in (1.0, -1.0):
        raise InputError(f"the starboard rudder sign must be +1 or -1, got {starboard_rudder!r}")
    return float(starboard_rudder)


def _rudder_sign(
    channels: Channels, fmt: Format, starboard_rudder: Ship | float | None, path: Path
) -> None:
    """Convert physical rudder angles (positive to ``fmt.rudder_positive``) to the model sign."""
    if fmt.rudder_sign == "model":
        return
    positive = 1.0 if fmt.rudder_positive == "starboard" else -1.0
    sign = _starboard_sign(starboard_rudder, fmt, path) * positive
    for channel in ("delta", "delta_c"):
        if channel in channels:
            channels[channel] = sign * channels[channel]

"""Format files: a TOML description of one source of measured trials (see docs/importing.md).

A format file has the tables ``[source]`` (how to read the text), ``[columns]`` (shipid channel
= source column name; positions as x, y or as lat, lon), ``[units]`` (unit of every mapped
channel), ``[frame]`` (velocities body- or earth-fixed, required when u, v are mapped; axes
z-down or z-up) and optionally ``[scale]`` (model-to-full Froude factor), ``[time]`` (rebuild
rounded time stamps at a known rate, or resample uneven ones) and ``[rudder]`` (sign convention
of the rudder channels). Anything unknown is rejected with an error naming it and the format
file.
"""

from __future__ import annotations

import codecs
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from shipid.errors import InputError, positive

REQUIRED_CHANNELS: tuple[str, ...] = ("t", "x", "y", "psi", "delta")
GEODETIC_CHANNELS: tuple[str, str] = ("lat", "lon")
"""Latitude and longitude (WGS84), which a source may give instead of x, y: converted at import
to north and east of the first fix (:func:`shipid.io.importer.north_east`)."""
Z_UP_NEGATED: tuple[str, ...] = ("y", "v", "psi", "r", "cog")
"""Channels whose sign z-up axes (y to port, angles counter-clockwise) turn round."""
ESTIMABLE_CHANNELS: tuple[str, ...] = ("u", "v", "r")
"""Channels a source may lack (u and v together): estimated at import by the kinematic
smoother (:func:`shipid.identification.state_estimation.estimate_motion`)."""
GROUND_CHANNELS: tuple[str, str] = ("sog", "cog")
"""Speed and course over ground (a GPS's; the course clockwise from north), which a source may
give instead of u, v: turned at import into body-fixed u, v by the heading."""
OPTIONAL_CHANNELS: tuple[str, ...] = ("delta_c", "n")
CHANNELS: tuple[str, ...] = (
    REQUIRED_CHANNELS + GEODETIC_CHANNELS + ESTIMABLE_CHANNELS + GROUND_CHANNELS + OPTIONAL_CHANNELS
)

KIND: dict[str, str] = {
    "t": "time",
    "x": "length",
    "y": "length",
    "psi": "angle",
    "lat": "angle",
    "lon": "angle",
    "u": "speed",
    "v": "speed",
    "sog": "speed",
    "cog": "angle",
    "r": "rate",
    "delta": "angle",
    "delta_c": "angle",
    "n": "revolutions",
}
"""The physical kind of each channel, which decides its allowed units and Froude scaling."""

_DEG = math.pi / 180.0
CLOCK = "hh:mm:ss"
"""The time unit of clock stamps (``hh:mm:ss[.fff]`` or ``mm:ss[.fff]``), read as seconds since
midnight (a day added at each midnight the record passes)."""
DATETIME = "iso8601"
"""The time unit of ISO 8601 date-time stamps (``2026-05-03T12:34:56.789``, a space for the
``T``, an optional UTC offset; without one, UTC), read as seconds since midnight UTC of the
first stamp's date."""
_UNITS_OF_KIND: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, CLOCK: 1.0, DATETIME: 1.0},
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3},
    "angle": {"rad": 1.0, "deg": _DEG},
    "speed": {"m/s": 1.0, "knots": 1852 / 3600, "km/h": 1 / 3.6, "cm/s": 1e-2, "mm/s": 1e-3},
    "rate": {"rad/s": 1.0, "deg/s": _DEG, "rad/min": 1 / 60, "deg/min": _DEG / 60},
    "revolutions": {"rps": 1.0, "Hz": 1.0, "rpm": 1 / 60},
}
UNITS: dict[str, tuple[str, float]] = {
    unit: (kind, factor) for kind, units in _UNITS_OF_KIND.items() for unit, factor in units.items()
}
"""Unit name -> (kind, factor to shipid's unit: s, m, rad, m/s, rad/s, rev/s)."""

FROUDE_EXPONENT: dict[str, float] = {
    "time": 0.5,
    "length": 1.0,
    "angle": 0.0,
    "speed": 0.5,
    "rate": -0.5,
    "revolutions": -0.5,
}
"""Model-to-full scaling: a value of a kind is multiplied by lambda ** exponent."""

_TABLES: dict[str, tuple[str, ...]] = {
    "source": (
        "delimiter",
        "header_lines",
        "encoding",
        "columns",
        "header_row",
        "decimal",
        "comment",
        "comment_preamble",
    ),
    "columns": CHANNELS,
    "units": CHANNELS,
    "frame": ("velocities", "axes", "measured_at"),
    "scale": ("froude_factor",),
    "time": ("rebuild", "resample"),
    "rudder": ("sign", "positive"),
}
_TOP_KEYS = ("name", "description")
BUILTIN_FORMATS: tuple[str, ...] = ("marin", "hsva")


@dataclass(frozen=True)
class Format:
    """A parsed, validated format file.

    ``delimiter`` is None for whitespace; ``names`` the source column names of a headerless
    file (None when ``header_row``, 1-based line of the names, is given); ``columns`` maps
    channel -> source column; ``units`` channel -> unit name; ``velocities`` is ``"body"`` or
    ``"earth"`` (None when u, v are not mapped: they are estimated); ``axes`` ``"z-down"``
    (shipid's: y to starboard, psi and r positive turning to starboard) or ``"z-up"`` (y to
    port, psi and r positive counter-clockwise: y, v, psi, r are negated); ``froude_factor``
    lambda (None: no scaling); ``rebuild_rate`` Hz (None: stamps used as given);
    ``resample_rate`` Hz (None: the samples kept where they are);
    ``rudder_sign`` ``"model"`` or ``"physical"`` with ``rudder_positive`` the side
    (``"starboard"`` or ``"port"``) a positive physical angle turns the ship to; ``decimal``
    the decimal mark of the numbers (``"."`` or ``","``); ``comment`` the text that starts a
    line to skip (None: no comment lines); ``comment_preamble`` True when a file may open with
    any number of comment (and blank) lines that ``header_lines`` and ``header_row`` do not
    count (a logger that writes a run's metadata as comments); ``measured_at`` the point the
    positions and velocities are measured at (a GPS antenna, a tracking target), m forward of
    midship and to starboard at the file's scale (None: midship).
    """

    name: str
    origin: str
    delimiter: str | None
    header_lines: int
    encoding: str
    names: tuple[str, ...] | None
    header_row: int | None
    columns: dict[str, str]
    units: dict[str, str]
    velocities: str | None
    axes: str = "z-down"
    froude_factor: float | None = None
    rebuild_rate: float | None = None
    resample_rate: float | None = None
    rudder_sign: str = "model"
    rudder_positive: str = "starboard"
    decimal: str = "."
    comment: str | None = None
    comment_preamble: bool = False
    measured_at: tuple[float, float] | None = None

    def factor(self, channel: str) -> float:
        """Factor from the source unit of ``channel`` to shipid's SI unit (before scaling)."""
        return UNITS[self.units[channel]][1]

    def froude(self, channel: str) -> float:
        """Model-to-full factor of ``channel`` (1 without ``[scale]``)."""
        if self.froude_factor is None:
            return 1.0
        return float(self.froude_factor ** FROUDE_EXPONENT[KIND[channel]])

    @property
    def estimated(self) -> tuple[str, ...]:
        """The channels of :data:`ESTIMABLE_CHANNELS` the source lacks (estimated at import;
        u, v not when :data:`GROUND_CHANNELS` give them)."""
        given = {*self.columns, *(("u", "v") if "sog" in self.columns else ())}
        return tuple(c for c in ESTIMABLE_CHANNELS if c not in given)

    def transformations(self) -> list[str]:
        """What importing with this format does beyond reading, one short phrase each."""
        steps = []
        if "lat" in self.columns:
            steps.append("x, y north and east of the first fix from lat, lon (WGS84)")
        if self.rebuild_rate is not None:
            steps.append(f"time rebuilt at {self.rebuild_rate:g} Hz")
        if self.resample_rate is not None:
            steps.append(f"resampled at {self.resample_rate:g} Hz (linear)")
        if self.axes == "z-up":
            negated = [c for c in Z_UP_NEGATED if c in self.columns]
            steps.append(f"{', '.join(negated)} negated (z-up axes)")
        if self.velocities == "earth":
            steps.append("u, v earth-fixed -> body-fixed")
        if self.measured_at is not None:
            forward, starboard = self.measured_at
            steps.append(
                f"moved to midship from the point measured, {forward:g} m forward and "
                f"{starboard:g} m to starboard"
            )
        if self.velocities == "ground":
            steps.append("u, v from sog, cog (over ground) -> body-fixed")
        if self.froude_factor is not None:
            steps.append(f"Froude-scaled x{self.froude_factor:g}")
        if self.rudder_sign == "physical":
            steps.append(f"rudder sign from physical (positive to {self.rudder_positive})")
        if self.estimated:
            used = ("x", "y", "psi", "r") if "u" in self.estimated else ("psi",)
            given = {*self.columns, *(("x", "y") if "lat" in self.columns else ())}
            steps.append(
                f"{', '.join(self.estimated)} estimated from "
                f"{', '.join(c for c in used if c in given)} (kinematic smoother)"
            )
        if "delta_c" not in self.columns:
            steps.append("delta_c reconstructed from delta")
        return steps


def load_format(name_or_path: str | Path) -> Format:
    """A built-in format (:data:`BUILTIN_FORMATS`, e.g. ``"marin"``) or a format file's path.

    Raises
    ------
    InputError
        For an unknown name, a missing or invalid file (naming the file and the key).
    """
    text = str(name_or_path)
    if text in BUILTIN_FORMATS:
        resource = resources.files("shipid.io").joinpath(f"formats/{text}.toml")
        return parse_format(resource.read_text(encoding="utf-8"), f"format {text!r}")
    path = Path(name_or_path)
    if not path.is_file():
        raise InputError(
            f"format {text!r} is neither a built-in format ({', '.join(BUILTIN_FORMATS)}) "
            "nor an existing file"
        )
    try:
        content = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"format file {str(path)!r} cannot be read ({err})") from None
    return parse_format(content, str(path))


def parse_format(text: str, origin: str = "<string>") -> Format:
    """Parse and validate the TOML text of a format file; ``origin`` names it in errors."""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{origin}: invalid TOML: {err}") from None
    _check_keys(document, origin)
    source = document.get("source", {})
    names, header_row = _names(source, origin)
    columns = _string_table(document, "columns", origin)
    _check_channels(columns, origin)
    if names is not None:
        absent = [f"{k} = {v!r}" for k, v in columns.items() if v not in names]
        if absent:
            raise InputError(f"{origin}: [columns] names no source column: {', '.join(absent)}")
    units = _units(document, columns, origin)
    time = document.get("time", {})
    if "rebuild" in time and "resample" in time:
        raise InputError(
            f"{origin}: [time] gives both rebuild (stamps rounded from a uniform clock) and "
            "resample (stamps uneven): one or the other"
        )
    rudder = document.get("rudder", {})
    frame = document.get("frame", {})
    return Format(
        name=_string(document, "name", origin, default=Path(origin).stem),
        origin=origin,
        delimiter=_delimiter(source, origin),
        header_lines=_integer(source, "header_lines", origin, default=0, minimum=0),
        encoding=_encoding(source, origin),
        names=names,
        header_row=header_row,
        columns=columns,
        units=units,
        velocities=_velocities(document, columns, origin),
        axes=_choice(frame, "frame.axes", ("z-down", "z-up"), origin, "z-down"),
        froude_factor=_positive(document.get("scale", {}), "froude_factor", "scale", origin),
        rebuild_rate=_positive(time, "rebuild", "time", origin),
        resample_rate=_positive(time, "resample", "time", origin),
        rudder_sign=_choice(rudder, "rudder.sign", ("model", "physical"), origin, "model"),
        rudder_positive=_choice(
            rudder, "rudder.positive", ("starboard", "port"), origin, "starboard"
        ),
        decimal=_decimal(source, origin),
        comment=_comment(source, origin),
        comment_preamble=_preamble(source, origin),
        measured_at=_point(frame, origin),
    )


def _point(frame: dict[str, Any], origin: str) -> tuple[float, float] | None:
    """``frame.measured_at``: [forward, starboard] of midship, m, two finite numbers."""
    if "measured_at" not in frame:
        return None
    value = frame["measured_at"]
    if not (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        and all(math.isfinite(v) for v in value)
    ):
        raise InputError(
            f"{origin}: frame.measured_at must be [forward, starboard], the point measured in m "
            f"from midship (two numbers), got {value!r}"
        )
    return float(value[0]), float(value[1])


def _check_channels(columns: dict[str, str], origin: str) -> None:
    """The mapped channels must include t, psi, delta and the positions: x and y, or lat and
    lon (not both); u and v come together or not at all."""
    geodetic = any(c in columns for c in GEODETIC_CHANNELS)
    if geodetic and any(c in columns for c in ("x", "y")):
        raise InputError(
            f"{origin}: [columns] maps both x, y and lat, lon: give the positions one way"
        )
    needed = [c for c in REQUIRED_CHANNELS if not (geodetic and c in ("x", "y"))]
    missing = [c for c in needed + list(GEODETIC_CHANNELS if geodetic else ()) if c not in columns]
    if missing:
        raise InputError(f"{origin}: [columns] lacks channel(s) {', '.join(missing)}")
    if ("sog" in columns) != ("cog" in columns):
        raise InputError(f"{origin}: [columns] maps one of sog, cog: map both, or neither")
    if "sog" in columns and "u" in columns:
        raise InputError(f"{origin}: [columns] maps both u, v and sog, cog: give one of them")
    if ("u" in columns) != ("v" in columns):
        alone, other = ("u", "v") if "u" in columns else ("v", "u")
        raise InputError(
            f"{origin}: [columns] maps {alone!r} but not {other!r} (map both, or neither to "
            "have them estimated)"
        )


def _check_keys(document: dict[str, Any], origin: str) -> None:
    for key, value in document.items():
        if key in _TOP_KEYS:
            continue
        if key not in _TABLES or not isinstance(value, dict):
            raise InputError(f"{origin}: unknown table or key {key!r}")
        unknown = [k for k in value if k not in _TABLES[key]]
        if unknown:
            what = "channel(s)" if key in ("columns", "units") else "key(s)"
            raise InputError(f"{origin}: unknown {what} in [{key}]: {', '.join(unknown)}")
    for table in ("source", "columns", "units"):
        if table not in document:
            raise InputError(f"{origin}: missing table [{table}]")


def _string(table: dict[str, Any], key: str, where: str, default: str | None = None) -> str:
    value = table.get(key, default)
    if not isinstance(value, str):
        raise InputError(f"{where}: key {key!r} must be a string, got {value!r}")
    return value


def _string_table(document: dict[str, Any], table: str, origin: str) -> dict[str, str]:
    values = document.get(table, {})
    for key, value in values.items():
        if not isinstance(value, str) or not value:
            raise InputError(f"{origin}: [{table}] {key} must be a non-empty string")
    return dict(values)


def _integer(table: dict[str, Any], key: str, origin: str, default: int, minimum: int) -> int:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InputError(f"{origin}: source.{key} must be an integer >= {minimum}, got {value!r}")
    return value


def _positive(table: dict[str, Any], key: str, section: str, origin: str) -> float | None:
    if key not in table:
        return None
    return positive(table[key], f"{origin}: {section}.{key}")


def _choice(
    table: dict[str, Any], key: str, allowed: tuple[str, ...], origin: str, default: str = ""
) -> str:
    name = key.split(".")[1]
    value = table.get(name, default or None)
    if value not in allowed:
        raise InputError(f"{origin}: {key} must be one of {', '.join(allowed)}, got {value!r}")
    return str(value)


def _velocities(document: dict[str, Any], columns: dict[str, str], origin: str) -> str | None:
    """``frame.velocities``: required when u, v are mapped, refused when they are estimated;
    ``"ground"`` for sog, cog (earth-fixed by definition: refused too)."""
    frame = document.get("frame", {})
    if "sog" in columns:
        if "velocities" in frame:
            raise InputError(
                f"{origin}: frame.velocities is given, but [columns] maps sog, cog: over "
                "ground they are earth-fixed"
            )
        return "ground"
    if "u" in columns:
        if "frame" not in document:
            raise InputError(f"{origin}: missing table [frame] (u, v are mapped)")
        return _choice(frame, "frame.velocities", ("body", "earth"), origin)
    if "velocities" in frame:
        raise InputError(
            f"{origin}: frame.velocities is given, but [columns] maps no u, v (they are "
            "estimated from the track)"
        )
    return None


def _delimiter(source: dict[str, Any], origin: str) -> str | None:
    value = _string(source, "delimiter", f"{origin}: [source]", default="whitespace")
    if value == "whitespace":
        return None
    if not value:
        raise InputError(f"{origin}: source.delimiter {value!r} is not a usable delimiter")
    return value


def _decimal(source: dict[str, Any], origin: str) -> str:
    """The decimal mark, "." or ","; refused when it is also the field delimiter."""
    mark = _choice(source, "source.decimal", (".", ","), origin, ".")
    if mark == source.get("delimiter", "whitespace"):
        raise InputError(
            f"{origin}: source.decimal {mark!r} is also the delimiter; files with decimal "
            'commas separate their fields by another character, e.g. delimiter = ";"'
        )
    return mark


def _preamble(source: dict[str, Any], origin: str) -> bool:
    """``source.comment_preamble``: a boolean, and only with ``source.comment``."""
    value = source.get("comment_preamble", False)
    if not isinstance(value, bool):
        raise InputError(f"{origin}: source.comment_preamble must be true or false, got {value!r}")
    if value and "comment" not in source:
        raise InputError(f"{origin}: source.comment_preamble needs source.comment")
    return value


def _comment(source: dict[str, Any], origin: str) -> str | None:
    if "comment" not in source:
        return None
    value = _string(source, "comment", f"{origin}: [source]")
    if not value.strip():
        raise InputError(f'{origin}: source.comment must be a non-blank text such as "#"')
    return value


def _encoding(source: dict[str, Any], origin: str) -> str:
    value = _string(source, "encoding", f"{origin}: [source]", default="utf-8")
    try:
        codecs.lookup(value)
    except LookupError:
        raise InputError(f"{origin}: source.encoding {value!r} is not a known encoding") from None
    return value


def _names(source: dict[str, Any], origin: str) -> tuple[tuple[str, ...] | None, int | None]:
    """The column names of a headerless file, or the line of the header (exactly one given)."""
    if ("columns" in source) == ("header_row" in source):
        raise InputError(f"{origin}: [source] needs exactly one of 'columns' and 'header_row'")
    if "header_row" in source:
        row = _integer(source, "header_row", origin, default=1, minimum=1)
        if row > source.get("header_lines", 0):
            raise InputError(
                f"{origin}: source.header_row {row} is not within source.header_lines "
                f"({source.get('header_lines', 0)})"
            )
        return None, row
    names = source["columns"]
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise InputError(f"{origin}: source.columns must be a list of non-empty strings")
    if len(set(names)) != len(names):
        raise InputError(f"{origin}: source.columns repeats a name")
    return tuple(names), None


def _units(document: dict[str, Any], columns: dict[str, str], origin: str) -> dict[str, str]:
    units = _string_table(document, "units", origin)
    for channel, unit in units.items():
        if channel not in columns:
            raise InputError(f"{origin}: [units] gives {channel!r}, which [columns] does not map")
        if unit not in UNITS:
            raise InputError(
                f"{origin}: unknown unit {unit!r} for channel {channel!r} "
                f"(known: {', '.join(UNITS)})"
            )
        if UNITS[unit][0] != KIND[channel]:
            allowed = [u for u, (kind, _) in UNITS.items() if kind == KIND[channel]]
            raise InputError(
                f"{origin}: unit {unit!r} does not fit channel {channel!r} "
                f"(use {', '.join(allowed)})"
            )
    missing = [c for c in columns if c not in units]
    if missing:
        raise InputError(f"{origin}: [units] lacks the unit of channel(s) {', '.join(missing)}")
    return units

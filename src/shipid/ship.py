"""Ships as data: the TOML ship file, its validation and the :class:`Ship` it loads into.

A ship file has the top-level keys ``name`` and ``source`` and the tables ``[particulars]``
(``L`` in m, ``U0`` in m/s, optionally ``breadth``, ``draft`` in m and ``displacement`` in m^3),
``[mass]`` (``m``, ``Iz``, ``xG``: nondimensional prime system), ``[added_mass]`` (``Xudot``,
``Yvdot``, ``Yrdot``, ``Nvdot``, ``Nrdot``), ``[rudder]`` (``max_angle_deg``,
``max_rate_deg_s``, ``time_constant_s``) and ``[coefficients]`` (the 40 names of
:data:`shipid.terms.COEFFICIENT_NAMES`, nondimensional values, *not* in units of 1e-5).
The packaged Mariner (``src/shipid/ships/mariner.toml``) is the worked example.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.terms import ADDED_MASS_NAMES, COEFFICIENT_NAMES

_SECTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # table: (required keys, optional keys)
    "particulars": (("L", "U0"), ("breadth", "draft", "displacement")),
    "mass": (("m", "Iz", "xG"), ()),
    "added_mass": (ADDED_MASS_NAMES, ()),
    "rudder": (("max_angle_deg", "max_rate_deg_s", "time_constant_s"), ()),
    "coefficients": (COEFFICIENT_NAMES, ()),
}
_TOP_LEVEL = ("name", "source")
_POSITIVE = {
    "L",
    "U0",
    "breadth",
    "draft",
    "displacement",
    "m",
    "Iz",
    "max_angle_deg",
    "max_rate_deg_s",
    "time_constant_s",
}


@dataclass(frozen=True)
class RudderLimits:
    """The rudder actuator: saturation, rate limit and first-order lag.

    Attributes
    ----------
    max_angle : float
        Saturation of the command, rad.
    max_rate : float
        Largest rate of the actual rudder, rad/s.
    time_constant : float
        Time constant of the first-order lag of the actual behind the commanded angle, s.
    """

    max_angle: float
    max_rate: float
    time_constant: float


@dataclass(frozen=True, eq=False)
class Ship:
    """A ship's particulars, masses and hydrodynamic coefficients (nondimensional, prime system).

    Attributes
    ----------
    name, source : str
        Display name and the origin of the values.
    L : float
        Length between perpendiculars, m.
    U0 : float
        Nominal approach speed, m/s; the Taylor expansion is about u = U0, v = r = delta = 0.
    m, Iz, xG : float
        m' = m / (0.5 rho L^3), I'z = Iz / (0.5 rho L^5), x'G = xG / L.
    added_mass : Mapping[str, float]
        ``Xudot, Yvdot, Yrdot, Nvdot, Nrdot`` (prime system).
    coefficients : Mapping[str, float]
        The 40 hydrodynamic coefficients keyed by :data:`shipid.terms.COEFFICIENT_NAMES`.
    rudder : RudderLimits
    particulars : Mapping[str, float]
        Everything in ``[particulars]`` (L, U0 and the optional breadth, draft, displacement).
    """

    name: str
    source: str
    L: float
    U0: float
    m: float
    Iz: float
    xG: float
    added_mass: Mapping[str, float]
    coefficients: Mapping[str, float]
    rudder: RudderLimits
    particulars: Mapping[str, float]

    @property
    def mass_matrix(self) -> NDArray[np.float64]:
        """Nondimensional rigid-body plus added mass, shape (3, 3), rows (X, Y, N).

        ``[[m'-Xudot, 0, 0], [0, m'-Yvdot, m'x'G-Yrdot], [0, m'x'G-Nvdot, I'z-Nrdot]]``
        """
        a = self.added_mass
        mxg = self.m * self.xG
        return np.array(
            [
                [self.m - a["Xudot"], 0.0, 0.0],
                [0.0, self.m - a["Yvdot"], mxg - a["Yrdot"]],
                [0.0, mxg - a["Nvdot"], self.Iz - a["Nrdot"]],
            ]
        )

    def coefficient_vector(self) -> NDArray[np.float64]:
        """The 40 coefficients as an array, shape (40,), in :data:`~shipid.terms.TERMS` order."""
        return np.array([self.coefficients[name] for name in COEFFICIENT_NAMES])

    def with_coefficients(self, values: Mapping[str, float]) -> Ship:
        """A copy whose hydrodynamic coefficients named in ``values`` are replaced; masses stay."""
        unknown = sorted(set(values) - set(COEFFICIENT_NAMES))
        if unknown:
            raise InputError(f"unknown coefficient name(s) {', '.join(unknown)}")
        merged = {**self.coefficients, **{k: float(v) for k, v in values.items()}}
        return replace(self, coefficients=MappingProxyType(merged))

    def starboard_rudder_sign(self) -> float:
        """Sign of the model's delta that turns the ship to starboard (heading increasing, r > 0).

        A rudder angle delta gives a yaw moment Nd * delta, so starboard needs
        delta of sign ``sign(Nd)``: for the Mariner (Nd < 0) a starboard turn is delta < 0.
        """
        return math.copysign(1.0, self.coefficients["Nd"])


BUILTIN_SHIPS: tuple[str, ...] = ("mariner",)


def load_ship(ship: str | Path) -> Ship:
    """Load a packaged ship by name (``"mariner"``) or a user's ship file by path.

    Raises
    ------
    InputError
        If the name is unknown, the file is missing, or any key is missing, unknown,
        duplicated or not a finite number; the message names the key and the file.
    """
    if isinstance(ship, str) and ship.lower() in BUILTIN_SHIPS:
        resource = resources.files("shipid.ships") / f"{ship.lower()}.toml"
        return parse_ship(resource.read_text(encoding="utf-8"), origin=f"built-in ship {ship!r}")
    path = Path(ship)
    if not path.is_file():
        raise InputError(
            f"ship {str(ship)!r} is neither a built-in ship ({', '.join(BUILTIN_SHIPS)}) "
            "nor an existing ship file"
        )
    return parse_ship(_read_text(path), origin=str(path))


def _read_text(path: Path) -> str:
    """The UTF-8 text of a user's file; InputError naming the file if it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: not UTF-8 text (byte {err.start}: {err.reason})") from None
    except OSError as err:
        raise InputError(f"{path}: cannot be read ({err.strerror})") from None


def parse_ship(text: str, origin: str = "<string>") -> Ship:
    """Parse and validate the text of a TOML ship file; ``origin`` names it in error messages."""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        duplicate = _find_duplicate_key(text)
        detail = f"duplicated key {duplicate!r}" if duplicate else f"invalid TOML: {err}"
        raise InputError(f"{origin}: {detail}") from None
    unknown = sorted(set(document) - set(_TOP_LEVEL) - set(_SECTIONS))
    if unknown:
        raise InputError(f"{origin}: unknown key(s) {', '.join(unknown)}")
    for key in _TOP_LEVEL:
        if not isinstance(document.get(key), str):
            raise InputError(f"{origin}: key {key!r} must be given as a string")
    tables = {section: _read_section(document, section, origin) for section in _SECTIONS}
    particulars, mass, rudder = tables["particulars"], tables["mass"], tables["rudder"]
    return Ship(
        name=document["name"],
        source=document["source"],
        L=particulars["L"],
        U0=particulars["U0"],
        m=mass["m"],
        Iz=mass["Iz"],
        xG=mass["xG"],
        added_mass=MappingProxyType(tables["added_mass"]),
        coefficients=MappingProxyType(tables["coefficients"]),
        rudder=RudderLimits(
            max_angle=math.radians(rudder["max_angle_deg"]),
            max_rate=math.radians(rudder["max_rate_deg_s"]),
            time_constant=rudder["time_constant_s"],
        ),
        particulars=MappingProxyType(particulars),
    )


def _read_section(document: dict[str, Any], section: str, origin: str) -> dict[str, float]:
    table = document.get(section)
    if not isinstance(table, dict):
        raise InputError(f"{origin}: missing table [{section}]")
    required, optional = _SECTIONS[section]
    unknown = [key for key in table if key not in required and key not in optional]
    if unknown:
        raise InputError(f"{origin}: unknown key(s) in [{section}]: {', '.join(unknown)}")
    missing = [key for key in required if key not in table]
    if missing:
        raise InputError(f"{origin}: missing key(s) in [{section}]: {', '.join(missing)}")
    values = {}
    for key, value in table.items():
        values[key] = _finite_number(value, f"{origin}: key {section}.{key}")
        if key in _POSITIVE and values[key] <= 0:
            raise InputError(f"{origin}: key {section}.{key} must be positive, got {value!r}")
    return values


def _finite_number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where} must be a finite number, got {value!r}")
    return float(value)


_TABLE_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]")
_KEY_LINE = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")


def _find_duplicate_key(text: str) -> str | None:
    """The first key defined twice in one table of a TOML text (for the error message only)."""
    seen: set[tuple[str, str]] = set()
    table = ""
    for line in text.splitlines():
        if header := _TABLE_HEADER.match(line):
            table = header.group(1)
            continue
        if key := _KEY_LINE.match(line):
            entry = (table, key.group(1))
            if entry in seen:
                return f"{table}.{entry[1]}" if table else entry[1]
            seen.add(entry)
    return None


def load_coefficients(path: str | Path, partial: bool = False) -> dict[str, float]:
    """Read hydrodynamic coefficients from a JSON file with a member ``coefficients``.

    The member maps coefficient names (:data:`~shipid.terms.COEFFICIENT_NAMES`) to
    nondimensional values.  It must hold all 40 unless ``partial``; then the names it leaves
    out keep the ship's values when applied with :meth:`Ship.with_coefficients`.
    """
    return read_coefficient_document(path, partial)[1]


def read_coefficient_document(
    path: str | Path, partial: bool = False
) -> tuple[dict[str, Any], dict[str, float]]:
    """The whole JSON document of a coefficient file, and its validated ``coefficients``.

    Raises
    ------
    InputError
        If the file is missing or not JSON, lacks the member, lacks a name (unless
        ``partial``), or holds an unknown name or a value that is not a finite number.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"coefficient file {str(path)!r} does not exist")
    try:
        document = json.loads(_read_text(path))
    except json.JSONDecodeError as err:
        raise InputError(f"{path}: invalid JSON: {err}") from None
    members = document.get("coefficients") if isinstance(document, dict) else None
    if not isinstance(members, dict):
        raise InputError(f"{path}: needs a member 'coefficients' mapping names to values")
    unknown = sorted(set(members) - set(COEFFICIENT_NAMES))
    if unknown:
        raise InputError(f"{path}: unknown coefficient name(s) {', '.join(unknown)}")
    values = {name: _finite_number(v, f"{path}: coefficient {name}") for name, v in members.items()}
    missing = [name for name in COEFFICIENT_NAMES if name not in members]
    if missing and not partial:
        raise InputError(
            f"{path}: coefficient(s) missing: {', '.join(missing)}; give all "
            f"{len(COEFFICIENT_NAMES)} (or, in simulate, --partial to keep the ship's values)"
        )
    return document, values

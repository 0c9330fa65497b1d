"""Ships as data: the TOML ship file, its validation and the :class:`Ship` it loads into.

A ship file has the top-level keys ``name``, ``source`` and optionally ``model`` (the name of
the manoeuvring model, default ``"abkowitz-40"``), and the tables

* ``[particulars]``: ``L`` (m, length between perpendiculars), ``U0`` (m/s, approach speed),
  optionally ``breadth``, ``draft`` (m) and ``displacement`` (m^3);
* ``[mass]``: ``units = "prime"`` (the default) with ``m``, ``Iz``, ``xG`` in the prime system,
  or ``units = "dimensional"`` with ``rho`` (kg/m^3), ``xG`` (m), the mass as ``mass`` (kg)
  and/or ``rho`` times ``particulars.displacement``, and exactly one of ``kzz`` (m),
  ``kzz_over_L`` or ``Iz`` (kg m^2), about the point ``inertia_about`` (``"G"``, the default,
  or ``"midship"``);
* ``[added_mass]``: ``units = "prime"`` (the default) with the derivatives ``Xudot``,
  ``Yvdot``, ``Yrdot``, ``Nvdot``, ``Nrdot``, or ``units = "mmg"`` with the added masses
  ``mx``, ``my``, ``Jz`` of the MMG standard (needs ``particulars.draft``);
* ``[rudder]``: ``max_angle_deg``, ``max_rate_deg_s``, ``time_constant_s`` and optionally
  ``starboard_sign``;
* ``model``, optional: the manoeuvring model (:mod:`shipid.model`), a registered name
  (default ``"abkowitz-40"``) or a table ``[model]`` (``base``, ``terms``, ``drop``,
  ``speed_scaling``);
* ``[coefficients]``, optional: every coefficient name of the model or none (a ship whose
  coefficients are to be identified); nondimensional values, *not* in units of 1e-5.

Conventions of the conversion to shipid's prime system (``docs/ship_files.md`` has examples):

* Body axes at midship (half Lpp): x forward, y to starboard; shipid's equations of motion are
  written about this origin, so the prime ``Iz`` is the yaw moment of inertia **about
  midship**. ``xG`` is the longitudinal centre of gravity measured from midship, positive
  forward (m in dimensional units, x'G = xG / L in prime).
* Prime system: m' = m / (0.5 rho L^3), I'z = Iz / (0.5 rho L^5), x'G = xG / L.
* Dimensional mass: m = ``mass``, or rho times ``particulars.displacement``; when both are
  given they must agree within :data:`MASS_TOLERANCE`.
* Yaw inertia: Iz = m kzz^2 (``kzz_over_L`` is kzz / L) or ``Iz`` as given, about
  ``inertia_about``. About ``"G"`` (the naval architect's usual radius of gyration) it is moved
  to midship by the parallel axis theorem, Iz_midship = Iz_G + m xG^2; about ``"midship"`` it
  is taken as it is (and must exceed m xG^2).
* Added-mass signs: the derivatives are negative for positive added masses,
  Xudot = -m_x, Yvdot = -m_y, Nrdot = -J_z (each in the prime system).
* MMG added masses (Yasukawa & Yoshimura 2015) are nondimensionalised by 0.5 rho L^2 d
  (m'x, m'y) and 0.5 rho L^4 d (J'z), d the draft, so in the prime system
  Xudot' = -m'x d/L, Yvdot' = -m'y d/L, Nrdot' = -J'z d/L. J_z is the added moment of inertia
  about midship (the MMG equations are written there). The MMG standard gives no cross
  added masses: Yrdot = Nvdot = 0.
* ``starboard_sign`` (+1 or -1) is the sign of the model's rudder angle delta that turns the
  ship to starboard (heading increasing, r > 0). Without it the sign is sign(Nd) (the yaw
  moment Nd delta must be positive); a file must give it when it has no ``[coefficients]``,
  and it must agree with Nd when it has.

The packaged Mariner (``ships/mariner.toml``, prime units) and KVLCC2 (``ships/kvlcc2.toml``,
dimensional and MMG inputs, no coefficients) are the worked examples.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.model import ABKOWITZ_40, Model, model_from_spec
from shipid.terms import ADDED_MASS_NAMES

MASS_TOLERANCE = 1e-3
MAX_PRIME_COEFFICIENT = 5.0
"""Largest plausible magnitude of a prime hydrodynamic coefficient (nondimensional)."""
GYRATION_RANGE = (0.1, 0.45)
"""Plausible yaw radius of gyration about G over L (ships: 0.2-0.3; a uniform rod 0.29)."""
"""Largest relative difference allowed between ``mass`` and rho times the displacement."""

_Layout = tuple[tuple[str, ...], tuple[str, ...]]  # a table's (required, optional) keys
_PARTICULARS: _Layout = (("L", "U0"), ("breadth", "draft", "displacement"))
_RUDDER: _Layout = (("max_angle_deg", "max_rate_deg_s", "time_constant_s"), ("starboard_sign",))
_INERTIA_KEYS = ("kzz", "kzz_over_L", "Iz")
# the forms of [mass] and [added_mass], chosen by their key `units`
_MASS: dict[str, _Layout] = {
    "prime": (("m", "Iz", "xG"), ("units",)),
    "dimensional": (("rho", "xG"), ("units", "mass", *_INERTIA_KEYS, "inertia_about")),
}
_ADDED_MASS: dict[str, _Layout] = {
    "prime": (ADDED_MASS_NAMES, ("units",)),
    "mmg": (("mx", "my", "Jz"), ("units",)),
}
_TOP_LEVEL = ("name", "source", "model", "particulars", "mass", "added_mass", "rudder")
_TOP_LEVEL_OPTIONAL = ("coefficients",)
_TEXT = {"units", "inertia_about"}
_INERTIA_POINTS = ("G", "midship")
_POSITIVE = {
    "L",
    "U0",
    "breadth",
    "draft",
    "displacement",
    "m",
    "Iz",
    "rho",
    "mass",
    "kzz",
    "kzz_over_L",
    "max_angle_deg",
    "max_rate_deg_s",
    "time_constant_s",
}
_NON_NEGATIVE = {"mx", "my", "Jz"}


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
        m' = m / (0.5 rho L^3), I'z = Iz / (0.5 rho L^5) about midship, x'G = xG / L.
    added_mass : Mapping[str, float]
        ``Xudot, Yvdot, Yrdot, Nvdot, Nrdot`` (prime system).
    coefficients : Mapping[str, float]
        The hydrodynamic coefficients keyed by the model's coefficient names, or
        empty for a ship whose coefficients are unknown (:attr:`has_coefficients`).
    rudder : RudderLimits
    particulars : Mapping[str, float]
        Everything in ``[particulars]`` (L, U0 and the optional breadth, draft, displacement).
    model : Model
        The term set and speed scaling the coefficients belong to (:mod:`shipid.model`).
    starboard_sign : float or None
        The ship file's ``[rudder] starboard_sign`` (+1 or -1), None when it infers it from Nd.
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
    model: Model = ABKOWITZ_40
    starboard_sign: float | None = None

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

    @property
    def has_coefficients(self) -> bool:
        """Whether the ship has its hydrodynamic coefficients (False: to be identified)."""
        return bool(self.coefficients)

    def coefficient_vector(self) -> NDArray[np.float64]:
        """The coefficients as an array, shape (n,), in the order of :attr:`model`.

        Raises
        ------
        InputError
            If the ship has no coefficients.
        """
        if not self.has_coefficients:
            raise InputError(
                f"ship {self.name!r} has no coefficients; identify them or give --coefficients"
            )
        return self.model.vector(self.coefficients, f"ship {self.name!r}: coefficients")

    def with_coefficients(self, values: Mapping[str, float]) -> Ship:
        """A copy whose hydrodynamic coefficients named in ``values`` are replaced; masses stay.

        A ship without coefficients needs all of its model's (a partial set stays an error).
        """
        names = self.model.coefficient_names
        unknown = sorted(set(values) - set(names))
        if unknown:
            raise InputError(f"unknown coefficient name(s) {', '.join(unknown)}")
        merged = {**self.coefficients, **{k: float(v) for k, v in values.items()}}
        missing = [name for name in names if name not in merged]
        if missing:
            raise InputError(
                f"ship {self.name!r} has no coefficients of its own: give all "
                f"{len(names)}, missing {', '.join(missing)}"
            )
        ordered = {name: merged[name] for name in names}
        return replace(self, coefficients=MappingProxyType(ordered))

    def with_model(self, model: Model) -> Ship:
        """A copy with another term set and no coefficients (they belong to the old one); a
        starboard rudder sign known from the old ones' Nd is kept as the ship's."""
        if model == self.model:
            return self
        sign = self.known_starboard_rudder_sign()
        return replace(self, model=model, coefficients={}, starboard_sign=sign)

    def starboard_rudder_sign(self) -> float:
        """Sign of the model's delta that turns the ship to starboard (heading increasing, r > 0).

        The ship file's ``[rudder] starboard_sign`` if it gives one; otherwise, as a rudder
        angle delta gives a yaw moment Nd * delta, ``sign(Nd)``: for the Mariner (Nd < 0) a
        starboard turn is delta < 0.  :class:`InputError` when neither is known.
        """
        sign = self.known_starboard_rudder_sign()
        if sign is None:
            raise InputError(
                f"ship {self.name!r}: the starboard rudder sign is unknown "
                "(no [rudder] starboard_sign and no nonzero coefficient Nd)"
            )
        return sign

    def known_starboard_rudder_sign(self) -> float | None:
        """:meth:`starboard_rudder_sign`, or None when the ship file does not tell it."""
        if self.starboard_sign is not None:
            return self.starboard_sign
        nd = self.coefficients.get("Nd", 0.0)
        return math.copysign(1.0, nd) if nd != 0 else None


BUILTIN_SHIPS: tuple[str, ...] = ("mariner", "kvlcc2")


def load_ship(ship: str | Path) -> Ship:
    """Load a packaged ship by name (``"mariner"``, ``"kvlcc2"``) or a user's ship file by path.

    Raises
    ------
    InputError
        If the name is unknown, the file is missing, or any key is missing, unknown,
        duplicated, not a finite number or inconsistent with another; the message names the
        key and the file.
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


def load_ship_with(
    ship: str | Path, coefficients: str | Path | None = None, partial: bool = False
) -> Ship:
    """:func:`load_ship`, its hydrodynamic coefficients replaced from a coefficient file
    (:func:`load_coefficients`, for the ship's model) if one is given.

    With ``partial``, the names the file lacks keep the ship's values, and a ``UserWarning``
    names them; a file identified for another ship (its member ``ship``) warns too: its
    coefficients are another hull's, with this ship's masses.
    """
    loaded = load_ship(ship)
    if coefficients is None:
        return loaded
    document, values = read_coefficient_document(coefficients, partial, loaded.model)
    other = identified_for_another(document, loaded)
    if other is not None:
        warnings.warn(
            f"{coefficients} was identified for ship {other!r}, not {loaded.name!r}: its "
            "coefficients with this ship's masses and rudder",
            stacklevel=2,
        )
    kept = [name for name in loaded.model.coefficient_names if name not in values]
    if kept:
        warnings.warn(
            f"{coefficients} lacks {', '.join(kept)}; kept the ship's values", stacklevel=2
        )
    return loaded.with_coefficients(values)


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
    unknown = sorted(set(document) - set(_TOP_LEVEL) - set(_TOP_LEVEL_OPTIONAL))
    if unknown:
        raise InputError(f"{origin}: unknown key(s) {', '.join(unknown)}")
    for key in ("name", "source"):
        if not isinstance(document.get(key), str):
            raise InputError(f"{origin}: key {key!r} must be given as a string")
    model = model_from_spec(document.get("model", ABKOWITZ_40.name), origin)
    particulars, _ = _read_table(document, "particulars", _PARTICULARS, origin)
    rudder, _ = _read_table(document, "rudder", _RUDDER, origin)
    coefficients = (
        _read_table(document, "coefficients", (model.coefficient_names, ()), origin)[0]
        if "coefficients" in document
        else {}
    )
    _check_nondimensional(coefficients, origin)
    mass_units, mass, mass_texts = _read_form(document, "mass", _MASS, origin)
    about = mass_texts.get("inertia_about", "G")
    m, Iz, xG = _prime_mass(mass_units, mass, about, particulars, origin)
    added_units, added, _ = _read_form(document, "added_mass", _ADDED_MASS, origin)
    return Ship(
        name=document["name"],
        source=document["source"],
        L=particulars["L"],
        U0=particulars["U0"],
        m=m,
        Iz=Iz,
        xG=xG,
        added_mass=MappingProxyType(_prime_added_mass(added_units, added, particulars, origin)),
        coefficients=MappingProxyType(coefficients),
        rudder=RudderLimits(
            max_angle=math.radians(rudder["max_angle_deg"]),
            max_rate=math.radians(rudder["max_rate_deg_s"]),
            time_constant=rudder["time_constant_s"],
        ),
        particulars=MappingProxyType(particulars),
        model=model,
        starboard_sign=_starboard_sign(rudder.get("starboard_sign"), coefficients, origin),
    )


def _read_table(
    document: dict[str, Any], section: str, layout: _Layout, origin: str, hint: str = ""
) -> tuple[dict[str, float], dict[str, str]]:
    """The numbers and the texts of table ``section``, its keys checked against ``layout``."""
    table = document.get(section)
    if not isinstance(table, dict):
        raise InputError(f"{origin}: missing table [{section}]")
    required, optional = layout
    unknown = [key for key in table if key not in required and key not in optional]
    if unknown:
        raise InputError(f"{origin}: unknown key(s) in [{section}]: {', '.join(unknown)}{hint}")
    missing = [key for key in required if key not in table]
    if missing:
        raise InputError(f"{origin}: missing key(s) in [{section}]: {', '.join(missing)}")
    numbers: dict[str, float] = {}
    texts: dict[str, str] = {}
    for key, value in table.items():
        where = f"{origin}: key {section}.{key}"
        if key in _TEXT:
            texts[key] = _text(value, where)
            continue
        numbers[key] = number = _finite_number(value, where)
        if key in _POSITIVE and number <= 0:
            raise InputError(f"{where} must be positive, got {value!r}")
        if key in _NON_NEGATIVE and number < 0:
            raise InputError(f"{where} must not be negative, got {value!r}")
    return numbers, texts


def _read_form(
    document: dict[str, Any], section: str, forms: Mapping[str, _Layout], origin: str
) -> tuple[str, dict[str, float], dict[str, str]]:
    """Table ``section`` in the form its key ``units`` chooses: (units, numbers, texts)."""
    table = document.get(section)
    table = table if isinstance(table, dict) else {}
    units = table.get("units", "prime")
    if not isinstance(units, str) or units not in forms:
        choices = " or ".join(f'"{name}"' for name in forms)
        raise InputError(f"{origin}: key {section}.units must be {choices}, got {units!r}")
    own = forms[units][0] + forms[units][1]
    others = {key: name for name, layout in forms.items() for key in layout[0] + layout[1]}
    foreign = sorted({others[key] for key in table if key not in own and key in others})
    hint = (
        f" (keys of units = {foreign[0]!r}: both {units} and {foreign[0]} values given, keep one)"
        if foreign
        else ""
    )
    numbers, texts = _read_table(document, section, forms[units], origin, hint)
    return units, numbers, texts


def _prime_mass(
    units: str,
    numbers: dict[str, float],
    about: str,
    particulars: Mapping[str, float],
    origin: str,
) -> tuple[float, float, float]:
    """(m', I'z about midship, x'G) from a [mass] table in either units; the radius of
    gyration about G must be within :data:`GYRATION_RANGE` of L."""
    L = particulars["L"]
    xG = numbers["xG"] / (L if units == "dimensional" else 1.0)
    if abs(xG) > 0.5:
        raise InputError(
            f"{origin}: key mass.xG = {numbers['xG']!r} puts the centre of gravity outside the "
            "ship (|xG| > L/2)"
        )
    if units == "prime":
        mass, inertia = numbers["m"], numbers["Iz"]
    else:
        scale = 0.5 * numbers["rho"] * L**3
        mass = _dimensional_mass(numbers, particulars, origin) / scale
        inertia = _inertia_about_midship(numbers, about, mass * scale, L, origin) / (scale * L**2)
    gyration = math.sqrt(max(inertia / mass - xG**2, 0.0))  # kzz / L about G
    low, high = GYRATION_RANGE
    if not low <= gyration <= high:
        keys = [key for key in _INERTIA_KEYS if key in numbers]
        raise InputError(
            f"{origin}: key mass.{keys[0] if keys else 'Iz'} gives a yaw radius of gyration "
            f"about G of {gyration:.3g} L ({gyration * L:.4g} m), outside {low:g}-{high:g} L "
            "(ships have 0.2-0.3 L): is its unit right (kzz in m, kzz_over_L a ratio, Iz in "
            "kg m^2)?"
        )
    return mass, inertia, xG


def _dimensional_mass(
    numbers: dict[str, float], particulars: Mapping[str, float], origin: str
) -> float:
    """The ship's mass, kg, from ``mass.mass`` and/or rho times the displacement."""
    if "displacement" not in particulars:
        if "mass" not in numbers:
            raise InputError(
                f'{origin}: [mass] units = "dimensional" needs mass.mass (kg) or '
                "particulars.displacement (m^3)"
            )
        return numbers["mass"]
    displaced = numbers["rho"] * particulars["displacement"]
    given = numbers.get("mass", displaced)
    if abs(given - displaced) > MASS_TOLERANCE * displaced:
        raise InputError(
            f"{origin}: key mass.mass = {given:.6g} kg disagrees with mass.rho times "
            f"particulars.displacement = {displaced:.6g} kg (by more than "
            f"{100 * MASS_TOLERANCE:g} %)"
        )
    return given


def _inertia_about_midship(
    numbers: dict[str, float], about: str, mass: float, L: float, origin: str
) -> float:
    """Yaw moment of inertia about midship, kg m^2 (parallel axis theorem from G)."""
    given = [key for key in _INERTIA_KEYS if key in numbers]
    if len(given) != 1:
        raise InputError(
            f'{origin}: [mass] units = "dimensional" needs exactly one of mass.kzz (m), '
            f"mass.kzz_over_L or mass.Iz (kg m^2), got {', '.join(given) or 'none'}"
        )
    key = given[0]
    if about not in _INERTIA_POINTS:
        raise InputError(
            f'{origin}: key mass.inertia_about must be "G" or "midship", got {about!r}'
        )
    radius = numbers[key] * (L if key == "kzz_over_L" else 1.0)
    inertia = numbers["Iz"] if key == "Iz" else mass * radius**2
    transfer = mass * numbers["xG"] ** 2  # m xG^2, kg m^2
    if about == "G":
        return inertia + transfer
    if inertia <= transfer:
        raise InputError(
            f"{origin}: key mass.{key} about midship gives Iz = {inertia:.6g} kg m^2, not more "
            f"than m xG^2 = {transfer:.6g} kg m^2 (the inertia about G would not be positive)"
        )
    return inertia


def _check_nondimensional(coefficients: Mapping[str, float], origin: str) -> None:
    """Refuse coefficients beyond :data:`MAX_PRIME_COEFFICIENT` in magnitude: prime
    coefficients are fractions (the largest of the Mariner's and KVLCC2's is 0.2), those
    tables print them in units of 1e-5."""
    large = {
        name: value for name, value in coefficients.items() if abs(value) > MAX_PRIME_COEFFICIENT
    }
    if large:
        name, value = max(large.items(), key=lambda item: abs(item[1]))
        more = f" (and {len(large) - 1} more)" if len(large) > 1 else ""
        raise InputError(
            f"{origin}: key coefficients.{name} = {value:g}{more} is beyond "
            f"{MAX_PRIME_COEFFICIENT:g}: prime coefficients are nondimensional, well below 1; "
            f"in units of 1e-5, as tables print them, write {value:g}e-5"
        )


def _prime_added_mass(
    units: str,
    numbers: dict[str, float],
    particulars: Mapping[str, float],
    origin: str,
) -> dict[str, float]:
    """The five added-mass derivatives in the prime system from [added_mass] in either units;
    Xudot, Yvdot and Nrdot must not be positive (the water adds mass and inertia)."""
    if units == "prime":
        for name in ("Xudot", "Yvdot", "Nrdot"):
            if numbers[name] > 0:
                raise InputError(
                    f"{origin}: key added_mass.{name} = {numbers[name]:g} is positive: the "
                    "added-mass derivatives are negative (m' - Xudot' is the surge mass); "
                    "is its sign right?"
                )
        return numbers
    if "draft" not in particulars:
        raise InputError(
            f'{origin}: [added_mass] units = "mmg" needs particulars.draft (the MMG added '
            "masses are per 0.5 rho L^2 d)"
        )
    ratio = particulars["draft"] / particulars["L"]  # d / L
    return {
        "Xudot": -numbers["mx"] * ratio,
        "Yvdot": -numbers["my"] * ratio,
        "Yrdot": 0.0,
        "Nvdot": 0.0,
        "Nrdot": -numbers["Jz"] * ratio,
    }


def _starboard_sign(
    sign: float | None, coefficients: Mapping[str, float], origin: str
) -> float | None:
    """The file's starboard rudder sign, checked against Nd; None when Nd gives it."""
    if sign is not None and sign not in (1.0, -1.0):
        raise InputError(f"{origin}: key rudder.starboard_sign must be 1 or -1, got {sign:g}")
    nd = coefficients.get("Nd", 0.0)
    if sign is None and nd == 0:
        raise InputError(
            f"{origin}: give [rudder] starboard_sign (1 or -1, the sign of a rudder angle that "
            "turns the ship to starboard): there is no nonzero coefficients.Nd to infer it from"
        )
    if sign is not None and nd != 0 and math.copysign(1.0, nd) != sign:
        raise InputError(
            f"{origin}: key rudder.starboard_sign = {sign:g} contradicts coefficients.Nd = "
            f"{nd:g} (a starboard turn needs a rudder angle of the sign of Nd)"
        )
    return sign


def _text(value: object, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{where} must be a non-empty string, got {value!r}")
    return value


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


def load_coefficients(
    path: str | Path, partial: bool = False, model: Model | None = None
) -> dict[str, float]:
    """Read hydrodynamic coefficients from a JSON file with a member ``coefficients``.

    The member maps the coefficient names of ``model`` (default: the file's own member
    ``model``, else ``abkowitz-40``) to nondimensional values.  It must hold all of them unless
    ``partial``; then the names it leaves out keep the ship's values when applied with
    :meth:`Ship.with_coefficients`.
    """
    return read_coefficient_document(path, partial, model)[1]


def read_coefficient_document(
    path: str | Path, partial: bool = False, model: Model | None = None, adopt: bool = False
) -> tuple[dict[str, Any], dict[str, float]]:
    """The whole JSON document of a coefficient file, and its validated ``coefficients``:
    those of the model the file names, else of ``model`` (else the Mariner's).

    Raises
    ------
    InputError
        If the file is missing or not JSON, lacks the member, lacks a name (unless
        ``partial``), holds an unknown name or a value that is not a finite number, or was
        written for another model than ``model`` (unless ``adopt``: then it is read for its
        own, :func:`file_model`).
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
    own = file_model(document, path)
    if (
        not adopt
        and own is not None
        and model is not None
        and own.coefficient_names != model.coefficient_names
    ):
        raise InputError(
            f"{path}: written for model {own.describe()}, not the ship's {model.describe()}"
        )
    names = (own or model or ABKOWITZ_40).coefficient_names
    unknown = sorted(set(members) - set(names))
    if unknown:
        raise InputError(f"{path}: unknown coefficient name(s) {', '.join(unknown)}")
    values = {name: _finite_number(v, f"{path}: coefficient {name}") for name, v in members.items()}
    missing = [name for name in names if name not in members]
    if missing and not partial:
        raise InputError(
            f"{path}: coefficient(s) missing: {', '.join(missing)}; give all "
            f"{len(names)} (or, in simulate, --partial to keep the ship's values)"
        )
    _check_nondimensional(values, str(path))
    return document, values


def identified_for_another(document: dict[str, Any], ship: Ship) -> str | None:
    """The name of the ship a coefficient document was identified for (its member ``ship``),
    when that is not ``ship``; None when it is, or the document does not say."""
    named = document.get("ship")
    return named if isinstance(named, str) and named and named != ship.name else None


def file_model(document: dict[str, Any], path: str | Path) -> Model | None:
    """The model a coefficient file's ``document`` names (member ``model``), if any."""
    return model_from_spec(document["model"], str(path)) if "model" in document else None

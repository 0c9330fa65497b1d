"""Physical plausibility of identified coefficients: the signs a naval architect expects.

A regression can fit a record well with coefficients of the wrong sign (collinear columns trade
against each other), and such a model may still diverge or mislead on another manoeuvre.  These
checks state the sign each key derivative has on any conventional displacement ship, in
shipid's axes (y to starboard, r > 0 turning to starboard):

* ``Yv < 0``, ``Nr < 0``: sway and yaw damping;
* ``Nv < 0``: the destabilising (Munk) yaw moment of drift is bow-out, as for the Mariner and
  the KVLCC2's published MMG derivatives;
* ``Xvv < 0``: drift adds resistance;
* ``sign(Nd)`` equals the ship's starboard rudder sign: a starboard rudder turns the ship to
  starboard; ``Yd`` has the opposite sign (the rudder is aft of the pivot point).

A failed check is reported, never corrected: it says the data did not determine that
coefficient, or the model form is not the ship's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class PhysicalCheck:
    """One sign check.

    Attributes
    ----------
    name : str
        The coefficient (``"Nd"``).
    expected : str
        ``"< 0"``, ``"> 0"``.
    value : float
    passed : bool
    meaning : str
        Why the sign is expected.
    """

    name: str
    expected: str
    value: float
    passed: bool
    meaning: str


_NEGATIVE = {
    "Yv": "sway damping",
    "Nr": "yaw damping",
    "Nv": "drift yaw moment (Munk moment, bow out)",
    "Xvv": "drift adds resistance",
}


def physical_checks(values: Mapping[str, float], starboard_sign: float) -> list[PhysicalCheck]:
    """The sign checks of the module docstring for the coefficients ``values`` has.

    ``starboard_sign`` is the model rudder sign that turns the ship to starboard
    (:meth:`shipid.ship.Ship.starboard_rudder_sign`).
    """
    checks = [
        PhysicalCheck(name, "< 0", float(values[name]), values[name] < 0, meaning)
        for name, meaning in _NEGATIVE.items()
        if name in values
    ]
    rudder = "> 0" if starboard_sign > 0 else "< 0"
    if "Nd" in values:
        checks.append(
            PhysicalCheck(
                "Nd",
                rudder,
                float(values["Nd"]),
                values["Nd"] * starboard_sign > 0,
                "a starboard rudder turns the ship to starboard",
            )
        )
    if "Yd" in values:
        checks.append(
            PhysicalCheck(
                "Yd",
                "> 0" if starboard_sign < 0 else "< 0",
                float(values["Yd"]),
                values["Yd"] * starboard_sign < 0,
                "the rudder's side force pushes the stern out of the turn",
            )
        )
    return checks


def describe_checks(checks: list[PhysicalCheck]) -> list[str]:
    """The checks as lines to print: one per failed check, then the passed ones together."""
    lines = [
        f"sign check FAILED: {c.name} = {c.value:+.4g}, expected {c.expected} ({c.meaning}); "
        "the trials did not determine it, or the model form is not the ship's"
        for c in checks
        if not c.passed
    ]
    passed = [c.name for c in checks if c.passed]
    if passed:
        lines.append(f"sign checks passed: {', '.join(passed)}")
    return lines

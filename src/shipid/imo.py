"""The IMO standard manoeuvres of a ship and the MSC.137(76) criteria check on them.

The check simulates, from a straight approach at the ship's nominal speed, the 35 deg turning
circle to port and to starboard and the 10/10 and 20/20 zig-zags with the first execute to
either side, and judges each with :func:`shipid.metrics.criteria`.  The stopping test needs a
propulsion model and is not part of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shipid.manoeuvres import Manoeuvre, Turning, ZigZag
from shipid.metrics import (
    Criterion,
    TurningMetrics,
    ZigZagMetrics,
    criteria,
    turning_metrics,
    zigzag_metrics,
)
from shipid.ship import Ship
from shipid.simulate import simulate

TURNING_DURATION = 900.0  # s: long enough for 180 deg of heading change and a steady turn
ZIGZAG_DURATION = 400.0  # s: past the second overshoot


def standard_manoeuvres(ship: Ship) -> list[Manoeuvre]:
    """35 deg (or the rudder limit) turns both ways; 10/10 and 20/20 zig-zags both ways."""
    turn = min(math.radians(35), ship.rudder.max_angle)
    rad = math.radians
    return [
        *(Turning(turn, side=side) for side in ("port", "starboard")),
        *(ZigZag(rad(a), rad(a), first=side) for a in (10, 20) for side in ("port", "starboard")),
    ]


@dataclass(frozen=True)
class Assessment:
    """One criterion judged on one standard manoeuvre."""

    manoeuvre: str
    criterion: Criterion


def assess(ship: Ship, coefficients: NDArray[np.float64] | None = None) -> list[Assessment]:
    """The MSC.137(76) criteria on the standard manoeuvres, with the ship's (or given) coefficients.

    Parameters
    ----------
    ship : Ship
    coefficients : ndarray, shape (n_coefficients,), optional
        Coefficients in the order of the ship's model (:attr:`Ship.model`) replacing the
        ship's (e.g. identified ones).
    """
    manoeuvres = standard_manoeuvres(ship)
    turns = [m for m in manoeuvres if isinstance(m, Turning)]
    zigzags = [m for m in manoeuvres if isinstance(m, ZigZag)]
    turn_trials = simulate(ship, turns, duration=TURNING_DURATION, coefficients=coefficients)
    zigzag_trials = simulate(ship, zigzags, duration=ZIGZAG_DURATION, coefficients=coefficients)
    assert isinstance(turn_trials, list) and isinstance(zigzag_trials, list)
    measured: list[tuple[str, TurningMetrics | ZigZagMetrics]] = [
        (t.label, turning_metrics(trial)) for t, trial in zip(turns, turn_trials, strict=True)
    ]
    measured += [
        (z.label, zigzag_metrics(trial, heading=z.heading))
        for z, trial in zip(zigzags, zigzag_trials, strict=True)
    ]
    return [
        Assessment(label, c)
        for label, metrics in measured
        for c in criteria(metrics, ship.L, ship.U0)
    ]

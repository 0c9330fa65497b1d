"""Validation by re-simulation: the identified model against the reference on chosen manoeuvres.

Each manoeuvre is simulated twice in one batched call, with the ship's own (reference)
coefficients and with the identified ones, and compared sample by sample (heading RMSE, final
position error) and by the IMO metrics of :mod:`shipid.metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shipid.manoeuvres import Manoeuvre, Turning, ZigZag
from shipid.metrics import trial_metrics
from shipid.ship import Ship
from shipid.simulate import simulate
from shipid.trial import Trial


@dataclass(frozen=True)
class Validation:
    """One manoeuvre simulated with the reference and the identified coefficients.

    Attributes
    ----------
    name : str
        The manoeuvre's label.
    reference, predicted : Trial
    heading_rmse_deg : float
        Root-mean-square heading difference over the whole record, deg.
    final_position_error_m : float
        Distance between the two final positions, m.
    reference_metrics, predicted_metrics : dict
        :func:`shipid.metrics.trial_metrics` of each trial (empty for a rudder sequence).
    """

    name: str
    reference: Trial
    predicted: Trial
    heading_rmse_deg: float
    final_position_error_m: float
    reference_metrics: dict[str, object]
    predicted_metrics: dict[str, object]


def validate(
    ship: Ship,
    identified: NDArray[np.float64],
    manoeuvres: Sequence[Manoeuvre],
    *,
    duration: float,
    rate: float = 2.0,
) -> list[Validation]:
    """Compare the identified coefficients (shape (40,), term order) with the ship's own.

    Parameters
    ----------
    ship : Ship
        Supplies the reference coefficients, the masses and the rudder.
    identified : ndarray, shape (40,)
    manoeuvres : sequence of manoeuvres
    duration, rate : float
        Record length (s) and sampling rate (Hz) of every simulation.
    """
    count = len(manoeuvres)
    sets = np.vstack(
        [np.tile(ship.coefficient_vector(), (count, 1)), np.tile(identified, (count, 1))]
    )
    trials = simulate(ship, list(manoeuvres) * 2, coefficients=sets, duration=duration, rate=rate)
    assert isinstance(trials, list)
    return [
        _compare(m, ref, pred, ship.L)
        for m, ref, pred in zip(manoeuvres, trials[:count], trials[count:], strict=True)
    ]


def _metrics(manoeuvre: Manoeuvre, trial: Trial, length: float) -> dict[str, object]:
    """IMO metrics with the manoeuvre's own kind and heading (not inferred from the record)."""
    if isinstance(manoeuvre, Turning):
        return trial_metrics(trial, length, kind="turning", check=False)
    if isinstance(manoeuvre, ZigZag):
        return trial_metrics(trial, length, kind="zigzag", heading=manoeuvre.heading, check=False)
    return {}


def _compare(manoeuvre: Manoeuvre, reference: Trial, predicted: Trial, length: float) -> Validation:
    heading_error = np.unwrap(predicted.psi) - np.unwrap(reference.psi)
    return Validation(
        name=manoeuvre.label,
        reference=reference,
        predicted=predicted,
        heading_rmse_deg=math.degrees(float(np.sqrt(np.mean(heading_error**2)))),
        final_position_error_m=float(
            np.hypot(predicted.x[-1] - reference.x[-1], predicted.y[-1] - reference.y[-1])
        ),
        reference_metrics=_metrics(manoeuvre, reference, length),
        predicted_metrics=_metrics(manoeuvre, predicted, length),
    )

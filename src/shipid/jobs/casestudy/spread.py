"""Prediction spread: the case's regression refitted on bootstrap resamples of its trials.

Each resample draws as many training trials as the case has, with replacement (a seeded
generator, so the spread is reproducible); the case's regression (its pipeline and chosen
model) is fitted on the resample and every trial not trained on is predicted as the case
predicts it.  The 5-95 % range of each predicted metric over the resamples shows how much a
prediction depends on which trials trained the model: wide where the trials disagree.  A
resample the regression refuses (it cannot determine the model) is counted as failed; a
prediction that diverges is counted per trial; neither enters a range.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from shipid.errors import InputError
from shipid.identification.results import IdentifiedCoefficients
from shipid.trial import Trial
from shipid.validation import MeasuredComparison

SPREAD_METRICS: tuple[str, ...] = (
    "advance_m",
    "transfer_m",
    "tactical_diameter_m",
    "speed_loss",
    "first_overshoot_deg",
    "second_overshoot_deg",
)
"""The predicted metrics (m, fraction, deg) whose spread is measured."""

PERCENTILES: tuple[float, float] = (5.0, 95.0)
"""The range reported: from the 5th to the 95th percentile of the resamples' predictions."""

MIN_RESAMPLES = 5
"""Fewer resamples say nothing about a 5-95 % range."""

Fit = Callable[[list[Trial]], IdentifiedCoefficients]
Predict = Callable[[IdentifiedCoefficients], list[MeasuredComparison]]
Progress = Callable[[str], None]


@dataclass(frozen=True)
class Spread:
    """The predictions of every resample's fit.

    Attributes
    ----------
    resamples : int
        Resamples drawn.
    failed : int
        Resamples the regression refused.
    ranges : dict
        Trial name -> metric -> (5 %, 95 %) percentiles of the predicted values (units of
        :data:`SPREAD_METRICS`), over the resamples whose prediction reached the metric.
    diverged : dict
        Trial name -> resamples whose prediction of it diverged.
    """

    resamples: int
    failed: int
    ranges: dict[str, dict[str, tuple[float, float]]]
    diverged: dict[str, int]


def prediction_spread(
    training: Sequence[Trial],
    fit: Fit,
    predict: Predict,
    resamples: int,
    seed: int = 0,
    progress: Progress = lambda message: None,
) -> Spread:
    """:class:`Spread` of ``predict(fit(resample))`` over ``resamples`` bootstrap resamples."""
    rng = np.random.default_rng(seed)
    values: dict[str, dict[str, list[float]]] = {}
    diverged: dict[str, int] = {}
    failed = 0
    for k in range(resamples):
        progress(f"prediction spread: resample {k + 1} of {resamples}")
        drawn = [training[i] for i in rng.integers(0, len(training), len(training))]
        try:
            comparisons = predict(fit(drawn))
        except InputError:
            failed += 1
            continue
        for c in comparisons:
            diverged[c.name] = diverged.get(c.name, 0) + (c.predicted is None)
            trial = values.setdefault(c.name, {})
            for key in SPREAD_METRICS:
                predicted = c.metrics.get(key, (None, None))[1]
                if predicted is not None:
                    trial.setdefault(key, []).append(predicted)
    ranges = {
        name: {
            key: (float(np.percentile(v, PERCENTILES[0])), float(np.percentile(v, PERCENTILES[1])))
            for key, v in metrics.items()
        }
        for name, metrics in values.items()
    }
    return Spread(resamples, failed, ranges, diverged)

"""shipid: ship manoeuvring system identification with the Abkowitz model.

>>> import numpy as np, shipid
>>> ship = shipid.load_ship("mariner")
>>> trial = shipid.simulate(ship, shipid.ZigZag(np.radians(20), np.radians(20)), duration=300)
>>> len(trial), float(trial.t[1])
(600, 0.5)
>>> round(shipid.zigzag_metrics(trial).first_overshoot_deg, 1)
7.8

The names below are imported on first use (:mod:`shipid._lazy`), so that ``import shipid``
and the command line start quickly.
"""

from typing import TYPE_CHECKING

from shipid._lazy import lazy_exports

_EXPORTS = {
    "shipid.errors": ("InputError",),
    "shipid.identification.pipeline": ("Pipeline",),
    "shipid.io": ("TrialConsistencyWarning", "import_trial", "import_trials", "load_format"),
    "shipid.manoeuvres": ("RudderSequence", "Turning", "ZigZag", "paper_training_set"),
    "shipid.metrics": ("criteria", "trial_metrics", "turning_metrics", "zigzag_metrics"),
    "shipid.plotting": ("save_figure", "trial_figure"),
    "shipid.ship": ("Ship", "load_coefficients", "load_ship"),
    "shipid.simulate": ("simulate",),
    "shipid.terms": ("COEFFICIENT_NAMES", "TERMS"),
    "shipid.trial": ("COLUMNS", "Trial", "Trials"),
}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
    from shipid.errors import InputError
    from shipid.identification.pipeline import Pipeline
    from shipid.io import TrialConsistencyWarning, import_trial, import_trials, load_format
    from shipid.manoeuvres import RudderSequence, Turning, ZigZag, paper_training_set
    from shipid.metrics import criteria, trial_metrics, turning_metrics, zigzag_metrics
    from shipid.plotting import save_figure, trial_figure
    from shipid.ship import Ship, load_coefficients, load_ship
    from shipid.simulate import simulate
    from shipid.terms import COEFFICIENT_NAMES, TERMS
    from shipid.trial import COLUMNS, Trial, Trials

__all__ = [
    "COEFFICIENT_NAMES",
    "COLUMNS",
    "TERMS",
    "InputError",
    "Pipeline",
    "RudderSequence",
    "Ship",
    "Trial",
    "TrialConsistencyWarning",
    "Trials",
    "Turning",
    "ZigZag",
    "criteria",
    "import_trial",
    "import_trials",
    "load_coefficients",
    "load_format",
    "load_ship",
    "paper_training_set",
    "save_figure",
    "simulate",
    "trial_figure",
    "trial_metrics",
    "turning_metrics",
    "zigzag_metrics",
]

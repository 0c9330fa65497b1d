"""shipid: ship manoeuvring system identification with the Abkowitz model."""

from shipid.errors import InputError
from shipid.manoeuvres import RudderSequence, Turning, ZigZag, paper_training_set
from shipid.ship import Ship, load_coefficients, load_ship
from shipid.simulate import simulate
from shipid.terms import COEFFICIENT_NAMES, TERMS
from shipid.trial import COLUMNS, Trial

__all__ = [
    "COEFFICIENT_NAMES",
    "COLUMNS",
    "TERMS",
    "InputError",
    "RudderSequence",
    "Ship",
    "Trial",
    "Turning",
    "ZigZag",
    "load_coefficients",
    "load_ship",
    "paper_training_set",
    "simulate",
]

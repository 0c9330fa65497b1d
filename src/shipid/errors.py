"""The exception raised for bad user input (files, values, options), and the number checks
that raise it."""

import math
from numbers import Real


class InputError(ValueError):
    """Bad user input: the message names the file, key, column or value at fault.

    The command-line interface turns it into a message on stderr and exit code 2.
    """


def _finite(value: object, what: str, condition: str, kind: str) -> float:
    """``value`` as a float if it is a finite real number (booleans and strings refused)."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise InputError(f"{what} must be a {condition} {kind}, got {value!r}")
    return float(value)


def positive(value: object, what: str, kind: str = "number") -> float:
    """``value`` as a float if it is a finite real number above zero, else :class:`InputError`
    saying "``what`` must be a positive ``kind``"."""
    number = _finite(value, what, "positive", kind)
    if number <= 0:
        raise InputError(f"{what} must be a positive {kind}, got {value!r}")
    return number


def non_negative(value: object, what: str, kind: str = "number") -> float:
    """``value`` as a float if it is a finite real number >= 0, else :class:`InputError`."""
    number = _finite(value, what, "non-negative", kind)
    if number < 0:
        raise InputError(f"{what} must be a non-negative {kind}, got {value!r}")
    return number

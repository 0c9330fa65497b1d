"""The shared number checks: what they accept, and the message of what they refuse."""

import math

import numpy as np
import pytest

from shipid.errors import InputError, non_negative, positive


@pytest.mark.parametrize("value", [1, 2.5, np.float64(1e-9), np.int64(3)])
def test_positive_accepts_finite_numbers_above_zero_as_floats(value):
    assert positive(value, "rate") == float(value)
    assert isinstance(positive(value, "rate"), float)


@pytest.mark.parametrize("value", [0, -1.0, math.nan, math.inf, True, "2", None])
def test_positive_refuses_naming_the_value_and_what_it_is(value):
    with pytest.raises(InputError, match=r"--rate must be a positive number of Hz, got "):
        positive(value, "--rate", "number of Hz")


def test_non_negative_accepts_zero_and_refuses_below():
    assert non_negative(0, "epsilon") == 0.0
    for bad in (-1e-12, math.nan, False):
        with pytest.raises(InputError, match="epsilon must be a non-negative number"):
            non_negative(bad, "epsilon")

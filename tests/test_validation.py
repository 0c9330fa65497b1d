import math

import numpy as np
import pytest

from shipid import Turning, ZigZag
from shipid.terms import COEFFICIENT_NAMES
from shipid.validation import validate


def test_reference_coefficients_validate_perfectly(mariner):
    results = validate(
        mariner,
        mariner.coefficient_vector(),
        [Turning(math.radians(25), "port"), ZigZag(math.radians(20), math.radians(10))],
        duration=200,
    )
    assert [r.name for r in results] == ["turning_25_port", "zigzag_20_10_starboard"]
    for r in results:
        assert r.heading_rmse_deg == 0 and r.final_position_error_m == 0
        assert r.reference_metrics == r.predicted_metrics


def test_a_changed_rudder_derivative_shows_up(mariner):
    changed = mariner.coefficient_vector().copy()
    changed[COEFFICIENT_NAMES.index("Nd")] *= 1.1
    (result,) = validate(
        mariner, changed, [ZigZag(math.radians(20), math.radians(20))], duration=300
    )
    assert result.heading_rmse_deg > 0.1 and result.final_position_error_m > 1
    assert result.predicted_metrics.value("first_overshoot_deg") != pytest.approx(
        result.reference_metrics.value("first_overshoot_deg"), abs=0.01
    )
    assert np.array_equal(result.reference.t, result.predicted.t)

import math

import numpy as np
import pytest

from shipid import Turning, ZigZag
from shipid.simulate import simulate
from shipid.terms import COEFFICIENT_NAMES
from shipid.validation import compare_measured, validate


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


def test_where_a_record_and_its_replay_reversed_the_rudder_is_compared(mariner):
    """A zig-zag flown by the replay's own rule reverses where its replay does.  One whose
    helmsman counted the check angle from a course 1.5 deg to port of the initial one reversed
    1.5 deg early, then 1.5 deg late (from the heading at the execute); the replay, counting
    from the execute heading, reverses the second time more than 3 deg before the record."""
    plans = [
        ZigZag(math.radians(10), math.radians(10), execute_time=10),
        ZigZag(math.radians(10), math.radians(10), execute_time=10, reference_heading=-0.02618),
    ]
    same, other = compare_measured(
        mariner, mariner.coefficient_vector(), simulate(mariner, plans, duration=300, rate=10)
    )
    second, third = "second_execute_heading_deg", "third_execute_heading_deg"
    for key in (second, third):
        assert same.metrics[key][0] == pytest.approx(10.0, abs=0.15)
        assert abs(same.errors[key]) < 0.05
    (measured_second, replayed_second), (measured_third, replayed_third) = (
        other.metrics[second],
        other.metrics[third],
    )
    assert measured_third - measured_second > 3.0
    assert measured_second + measured_third == pytest.approx(20.0, abs=0.15)
    assert replayed_third == pytest.approx(replayed_second, abs=0.15)
    assert other.errors[third] < -3.0

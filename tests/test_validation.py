import math
from dataclasses import replace

import numpy as np
import pytest

from shipid import Turning, ZigZag, validation
from shipid.errors import InputError
from shipid.metrics import zigzag_metrics
from shipid.simulate import SimulationDiverged, simulate
from shipid.terms import COEFFICIENT_NAMES
from shipid.trial import COLUMNS, Trial
from shipid.validation import (
    StateEnvelope,
    approach_speed,
    compare_measured,
    find_repeats,
    validate,
)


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


def test_a_replay_is_timed_from_the_records_execute_despite_a_neutral_offset(mariner):
    """A record holding its rudder 0.8 deg off amidships before its first order (as MARIN's
    do) is replayed from that rudder with the command amidships until the execute: the
    replay's execute is its first order, not its first sample, so its time to the second
    execute and its overshoots are counted from the same instant as the record's."""
    plan = ZigZag(math.radians(10), math.radians(10), execute_time=20)
    record = simulate(mariner, plan, duration=300)
    columns = {name: getattr(record, name).copy() for name in COLUMNS}
    before = record.t < 20.0
    columns["delta"][before] = columns["delta_c"][before] = math.radians(-0.8)
    (comparison,) = compare_measured(
        mariner, mariner.coefficient_vector(), [Trial.from_columns(columns)]
    )
    assert comparison.predicted is not None
    assert zigzag_metrics(comparison.predicted).execute_time_s == pytest.approx(20.0, abs=0.5)
    measured, predicted = comparison.metrics["time_to_second_execute_s"]
    assert predicted == pytest.approx(measured, abs=1.0)


def test_records_of_the_same_manoeuvre_are_paired_and_their_difference_measured(mariner):
    """A 10/10 zig-zag and a turn of a slightly different ship (another facility's model) repeat
    the record's manoeuvres; a 20/20, a port-first 10/10 and a 10/10 20 % faster do not."""
    other_ship = mariner.with_coefficients({"Nr": 0.9 * mariner.coefficients["Nr"]})
    faster = replace(mariner, U0=1.2 * mariner.U0)
    zigzag = ZigZag(math.radians(10), math.radians(10), execute_time=10)
    turn = Turning(math.radians(35), "starboard", execute_time=10)
    records = simulate(mariner, [zigzag, turn], duration=400, rate=4)
    candidates = [
        *simulate(other_ship, [zigzag, turn], duration=400, rate=4),
        *simulate(
            mariner,
            [
                ZigZag(math.radians(20), math.radians(20), execute_time=10),
                ZigZag(math.radians(10), math.radians(10), "port", 10),
            ],
            duration=400,
            rate=4,
        ),
        simulate(faster, zigzag, duration=400, rate=4),
    ]
    coefficients = mariner.coefficient_vector()
    measured = compare_measured(mariner, coefficients, records)
    others = compare_measured(mariner, coefficients, candidates)
    repeats = find_repeats(measured, others, mariner.L)
    assert [(r.record.kind, r.repeat is others[0] or r.repeat is others[1]) for r in repeats] == [
        ("zigzag", True),
        ("turning", True),
    ]
    zz, tc = repeats
    second = "second_overshoot_deg"
    assert zz.differences[second] == pytest.approx(
        others[0].metrics[second][0] - measured[0].metrics[second][0]
    )
    assert abs(zz.differences[second]) > 0.1
    advance, repeat_advance = measured[1].metrics["advance_m"][0], others[1].metrics["advance_m"][0]
    assert tc.differences["advance_pct"] == pytest.approx(
        100 * (repeat_advance - advance) / advance
    )


def test_a_replay_is_expanded_about_the_speed_the_coefficients_were_identified_about(mariner):
    # The record starts 0.4 m/s above U0 and slows during its approach: its own approach
    # speed is not the U0 its (true) coefficients are expanded about.
    initial = np.array([0.4, 0, 0, 0, 0, 0, 0])
    plan = ZigZag(math.radians(20), math.radians(20), execute_time=20)
    record = simulate(mariner, plan, duration=300, rate=2, initial=initial)
    assert approach_speed(record) - mariner.U0 > 0.2
    coefficients = mariner.coefficient_vector()
    (about_ship,) = compare_measured(mariner, coefficients, [record], approach="ship")
    (about_trial,) = compare_measured(mariner, coefficients, [record], approach="trial")
    assert about_ship.heading_rmse_deg < 0.01
    assert about_trial.heading_rmse_deg > 0.1
    start = 0.4 / (mariner.U0 + 0.4)  # u' = du / U of the first sample, about U0
    assert StateEnvelope.of(mariner, [record], "ship").high[0] == pytest.approx(start)
    assert StateEnvelope.of(mariner, [record], "trial").high[0] < start - 0.02
    with pytest.raises(InputError, match="approach must be one of ship, trial"):
        compare_measured(mariner, coefficients, [record], approach="mean")


def test_a_diverged_prediction_keeps_what_it_reached_before(mariner, monkeypatch):
    """A turn whose prediction blows up after its tactical diameter still reports its advance,
    transfer and tactical diameter (the speed loss after 360 deg, not reached, is None), and
    says that it diverged."""
    measured = simulate(mariner, Turning(math.radians(35)), duration=700.0)
    honest = validation.predict_measured

    def diverging(*args, **kwargs):
        head = honest(*args, **kwargs)
        turned = np.abs(np.unwrap(head.psi) - head.psi[0])
        cut = int(np.searchsorted(turned, math.radians(270.0)))  # past 180 deg, before 360
        raise SimulationDiverged(
            "simulation of turn diverged: non-finite state", Trial(head.data[:cut], head.name)
        )

    monkeypatch.setattr(validation, "predict_measured", diverging)
    zigzag = simulate(mariner, ZigZag(math.radians(10), math.radians(10)), duration=300.0)
    envelope = StateEnvelope.of(mariner, [zigzag])  # a gentle zig-zag's states
    (c,) = compare_measured(mariner, mariner.coefficient_vector(), [measured], envelope)
    assert any(flag.startswith("r' spans") for flag in c.outside_training)  # up to it diverged
    assert c.predicted is None and c.problem is not None and c.heading_rmse_deg is None
    for key in ("advance_m", "transfer_m", "tactical_diameter_m"):
        assert c.metrics[key][1] == pytest.approx(c.metrics[key][0], rel=1e-6)
    assert c.metrics["speed_loss"][1] is None and "speed_loss_pp" not in c.errors
    assert c.summary().startswith("simulation of turn diverged: non-finite state; before it: ")
    assert "tactical_diameter_pct +0.00" in c.summary()


def test_a_record_with_a_dropout_is_compared_at_its_own_samples(mariner):
    """A logger that lost 6 s of a zig-zag: the prediction is compared at the samples the
    record has, so it scores as the complete record does (with the exact coefficients, 0)."""
    record = simulate(mariner, ZigZag(math.radians(20), math.radians(20)), duration=300, rate=2)
    dropout = Trial(np.delete(record.data, np.s_[200:212], axis=0), name="dropout")
    complete, gapped = compare_measured(mariner, mariner.coefficient_vector(), [record, dropout])
    assert gapped.predicted is not None and np.allclose(gapped.predicted.t, dropout.t)
    assert gapped.heading_rmse_deg == pytest.approx(complete.heading_rmse_deg, abs=1e-3)
    assert gapped.heading_rmse_deg < 0.01
    assert abs(gapped.errors["time_to_second_execute_s"]) < 0.05


def test_a_trial_whose_propeller_speed_varies_is_told(mariner):
    """The models have no propeller input: a record whose rpm changes by 20 % is compared,
    and identified from, with a warning naming it; a constant rpm is not told."""
    from shipid.identification import Pipeline
    from shipid.identification.pipeline import IdentifiabilityWarning

    records = simulate(
        mariner,
        [ZigZag(math.radians(20), math.radians(20)), Turning(math.radians(35))],
        duration=300,
        rate=2,
    )
    steady, slowed = (Trial(r.data, name=r.name, n=np.full(len(r), 1.5)) for r in records)
    slowed = Trial(slowed.data, name="slowed", n=np.linspace(1.5, 1.2, len(slowed)))
    assert validation.propeller_varies(steady) is None
    with pytest.warns(
        validation.PropellerWarning, match=r"'slowed': the propeller speed n varies by 22 %"
    ):
        compare_measured(mariner, mariner.coefficient_vector(), [steady, slowed])
    with pytest.warns(IdentifiabilityWarning, match=r"'slowed': the propeller speed"):
        Pipeline("central4", "ols").fit([steady, slowed], mariner)

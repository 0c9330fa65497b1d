import math

import numpy as np
import pytest

from shipid import Trial, Turning, ZigZag, simulate
from shipid.errors import InputError
from shipid.io.command import reconstruct_command
from shipid.metrics import (
    criteria,
    execute_index,
    infer_kind,
    overshoot_limits,
    trial_metrics,
    turning_metrics,
    zigzag_metrics,
)
from shipid.trial import COLUMNS

rad = math.radians


def synthetic_trial(t, x, y, psi, delta_c, speed=5.0):
    """A trial of the given track and heading, its rudder at the command but amidships at the
    first sample (a command at t = 0 the rudder has not reached yet)."""
    zeros = np.zeros_like(t)
    delta = np.where(np.arange(len(t)) == 0, 0.0, delta_c)
    north, east = np.gradient(x, t), np.gradient(y, t)  # body-fixed u, v consistent with the track
    columns = {
        "t": t,
        "x": x,
        "y": y,
        "psi": psi,
        "u": north * np.cos(psi) + east * np.sin(psi),
        "v": -north * np.sin(psi) + east * np.cos(psi),
        "r": np.gradient(psi, t),
        "delta": delta,
        "delta_c": delta_c,
        "U": zeros + speed,
    }
    return Trial.from_columns(columns, name="synthetic")


def test_circle_geometry_gives_exact_advance_transfer_and_diameter():
    # a straight approach along heading 30 deg, then a starboard circle of radius R at speed V
    radius, speed, heading0 = 400.0, 5.0, rad(30)
    t = np.arange(0, 1200, 0.5)
    turning = t >= 100
    psi = heading0 + np.where(turning, (t - 100) * speed / radius, 0.0)
    along = np.where(turning, radius * np.sin(psi - heading0), speed * (t - 100))
    across = np.where(turning, radius * (1 - np.cos(psi - heading0)), 0.0)
    x = 50 + along * np.cos(heading0) - across * np.sin(heading0)
    y = -20 + along * np.sin(heading0) + across * np.cos(heading0)
    trial = synthetic_trial(t, x, y, psi, np.where(turning, -rad(35), 0.0), speed)
    m = turning_metrics(trial)
    assert m.side == "starboard" and m.execute_time_s == 100.0
    assert m.advance_m == pytest.approx(radius, rel=1e-5)
    assert m.transfer_m == pytest.approx(radius, rel=1e-5)
    assert m.tactical_diameter_m == pytest.approx(2 * radius, rel=1e-5)
    assert m.steady_turning_diameter_m == pytest.approx(2 * radius, rel=1e-9)
    assert m.speed_loss == pytest.approx(0.0, abs=1e-12)


def test_overshoots_of_a_synthetic_zigzag():
    # heading 15 sin(2 pi t / 100) deg after the execute at t = 0, rudder reversed at +/-10 deg
    t = np.arange(0, 400, 0.5)
    psi = rad(15) * np.sin(2 * np.pi * t / 100)
    command = np.empty_like(t)
    sign, state = -1.0, 1.0  # model sign -1 is starboard; switch at |psi| = 10 deg
    for k, p in enumerate(psi):
        if state * p >= rad(10):
            sign, state = -sign, -state
        command[k] = rad(20) * sign
    trial = synthetic_trial(t, 5.0 * t, np.zeros_like(t), psi, command)
    m = zigzag_metrics(trial)
    assert m.heading_deg == pytest.approx(10) and m.rudder_deg == pytest.approx(20)
    assert m.first_overshoot_deg == pytest.approx(5.0, abs=1e-3)
    assert m.second_overshoot_deg == pytest.approx(5.0, abs=1e-3)
    expected_time = 100 * math.asin(10 / 15) / (2 * np.pi)
    assert m.time_to_second_execute_s == pytest.approx(expected_time, abs=0.01)
    assert m.initial_turning_distance_m == pytest.approx(5.0 * expected_time, abs=0.05)


def test_overshoot_limits_by_length_over_speed():
    assert overshoot_limits(5) == (10.0, 25.0)
    assert overshoot_limits(20.85) == pytest.approx((5 + 0.5 * 20.85, 17.5 + 0.75 * 20.85))
    assert overshoot_limits(35) == (20.0, 40.0)


def test_mariner_fails_the_tactical_diameter_criterion(mariner):
    for side in ("port", "starboard"):
        trial = simulate(mariner, Turning(rad(35), side), duration=700)
        result = trial_metrics(trial, mariner.L)
        verdicts = {c.name: c for c in result.criteria}
        assert verdicts["advance"].passed is True
        assert verdicts["tactical_diameter"].passed is False
        assert 6.2 < result.value("tactical_diameter_L") < 6.8  # "about 6.4 L"
        assert result.length_over_speed_s == pytest.approx(20.85, abs=0.01)
        assert result.to_dict()["tactical_diameter_L"] == result.value("tactical_diameter_L")


def test_mariner_zigzags_pass_their_criteria_and_kind_is_inferred(mariner):
    trial = simulate(mariner, ZigZag(rad(10), rad(10), first="port"), duration=300)
    assert infer_kind(trial) == "zigzag"
    result = trial_metrics(trial, mariner.L)
    assert result.metrics.first_execute == "port" and result.value("heading_deg") == 10
    assert {c.name for c in result.criteria} == {
        "initial_turning_distance",
        "first_overshoot_10_10",
        "second_overshoot_10_10",
    }
    assert all(c.passed for c in result.criteria)
    assert 0 < result.value("first_overshoot_deg") < 10
    with pytest.raises(KeyError, match="advance_m"):
        result.value("advance_m")  # a turning metric, not a zig-zag's


@pytest.mark.parametrize(("first", "rate"), [("starboard", 0.5), ("port", 1.0), ("port", 10.0)])
def test_reversal_headings_are_where_the_closed_loop_reversed(mariner, first, rate):
    """Dated by the rudder's ramp between samples: the check angle, though the sample after
    the reversal has turned up to 1.2 deg further at 0.5 Hz."""
    plan = ZigZag(rad(20), rad(10), first=first, execute_time=10.0)
    trial = simulate(mariner, plan, duration=300, rate=rate)
    got = zigzag_metrics(trial).reversal_headings_deg
    assert len(got) >= 4
    np.testing.assert_allclose(got, 10.0, rtol=0, atol=0.01)
    reversed_at = np.flatnonzero(np.diff(np.sign(trial.delta_c[round(10 * rate) :])))
    sampled = np.degrees(np.abs(trial.psi[round(10 * rate) + reversed_at + 1] - trial.psi[0]))
    assert np.max(sampled) > 10.2  # the sample after the reversal is not its heading


def test_reversal_headings_of_a_record_whose_command_is_rebuilt(mariner):
    """A command rebuilt from the rudder steps at the last sample before the ramp, up to a
    sample before the order; the ramp still dates it."""
    plan = ZigZag(rad(10), rad(10), first="port", execute_time=10.0)
    trial = simulate(mariner, plan, duration=300, rate=1.0)
    columns = {name: getattr(trial, name) for name in COLUMNS}
    rebuilt = Trial.from_columns(columns | {"delta_c": reconstruct_command(trial.t, trial.delta)})
    # the rebuilt execute is a sample early, and the Mariner, with its asymmetry terms, yaws
    # before its first order: the heading changes are counted from the heading there
    offset = math.degrees(trial.psi[execute_index(trial)] - trial.psi[execute_index(rebuilt)])
    expected = [abs(side * 10.0 + offset) for side in (-1, 1, -1)]  # port first
    got = zigzag_metrics(rebuilt).reversal_headings_deg
    np.testing.assert_allclose(got[:3], expected, rtol=0, atol=0.01)


def test_short_trials_report_events_as_not_reached(mariner):
    turn = simulate(mariner, Turning(rad(35)), duration=60)
    m = turning_metrics(turn)
    assert (
        m.advance_m is None
        and m.tactical_diameter_m is None
        and m.steady_turning_diameter_m is None
    )
    verdicts = criteria(m, mariner.L, m.approach_speed_m_s)
    assert [c.passed for c in verdicts] == [None, None]
    assert (
        criteria(turning_metrics(simulate(mariner, Turning(rad(20)), duration=60)), mariner.L, 7.7)
        == []
    )


def test_zigzag_that_never_reaches_its_heading_reports_no_events(mariner):
    weak = mariner.with_coefficients({"Nd": -5e-5, "Yd": 10e-5})
    trial = simulate(weak, ZigZag(rad(5), rad(30)), duration=100)
    with pytest.raises(Exception, match="never reversed"):
        zigzag_metrics(trial)
    m = zigzag_metrics(trial, heading=rad(30))
    assert m.first_overshoot_deg is None and m.time_to_second_execute_s is None


def _with(trial, **columns):
    """``trial`` with some columns replaced."""
    return Trial.from_columns({name: getattr(trial, name) for name in COLUMNS} | columns)


def test_noisy_records_keep_their_execute_steady_turn_and_turning_distance(mariner):
    """Measurement noise must not move the execute (a first rudder sample 0.3 deg off its
    command), unsettle a steady turn (r scattered by 0.3 %) or lengthen the initial turning
    distance (fixes scattered by 1 m)."""
    noise = np.random.default_rng(7)
    zigzag = simulate(mariner, ZigZag(rad(10), rad(10), execute_time=10.0), duration=200, rate=2)
    delta = zigzag.delta.copy()
    delta[0] = rad(-0.3)
    noisy = _with(
        zigzag,
        delta=delta,
        x=zigzag.x + noise.normal(0, 1.0, len(zigzag)),
        y=zigzag.y + noise.normal(0, 1.0, len(zigzag)),
    )
    clean, measured = zigzag_metrics(zigzag), zigzag_metrics(noisy)
    assert measured.execute_time_s == clean.execute_time_s == 10.0
    assert measured.time_to_second_execute_s == pytest.approx(clean.time_to_second_execute_s)
    assert measured.initial_turning_distance_m == pytest.approx(
        clean.initial_turning_distance_m, abs=0.5
    )
    turn = simulate(mariner, Turning(rad(35)), duration=900, rate=2)
    scattered = _with(turn, r=turn.r * (1 + noise.normal(0, 0.003, len(turn))))
    steady, noisy_steady = turning_metrics(turn), turning_metrics(scattered)
    assert noisy_steady.steady_turning_diameter_m == pytest.approx(
        steady.steady_turning_diameter_m, rel=2e-3
    )
    late = np.clip((turn.t - (turn.t[-1] - 60.0)) / 60.0, 0.0, 1.0)
    drifting = _with(turn, r=turn.r * (1 + 0.02 * late))  # +2 % over the last minute
    assert turning_metrics(drifting).steady_turning_diameter_m is None


def test_a_steering_gear_that_accelerates_into_its_ramp_is_dated_where_it_moves(mariner):
    """A rudder taking 4 s to reach its rate (HSVA's take about 2) is dated by its first
    sample clearly off the old angle, within a second of its start, not where the line
    through its ramp starts, 2 s after it."""
    plan = ZigZag(rad(10), rad(10), execute_time=10.0)
    trial = simulate(mariner, plan, duration=200, rate=3)
    delta = np.array(trial.delta_c)
    for k in np.flatnonzero(np.diff(trial.delta_c)) + 1:  # the command's first sample ...
        start = trial.t[k] - 0.2  # ... is up to a sample after the order
        step = trial.delta_c[k] - trial.delta_c[k - 1]
        since = np.clip(trial.t - start, 0.0, None)
        moved = rad(2.32) * np.where(since < 4.0, since**2 / 8.0, since - 2.0)
        later = trial.t >= start
        delta[later] = trial.delta_c[k - 1] + np.sign(step) * np.minimum(moved, abs(step))[later]
    per_second = math.degrees(float(np.max(np.abs(trial.r))))  # deg of heading
    got = zigzag_metrics(_with(trial, delta=delta)).reversal_headings_deg
    assert len(got) >= 2
    assert all(10.0 - 0.2 * per_second <= value <= 10.0 + 1.0 * per_second for value in got)


def test_the_check_angle_of_a_record_whose_command_is_logged_late(mariner):
    """A logged command two samples behind the rudder (held from the logger's previous
    sample when resampled) still gives the 20/20 zig-zag its 20 deg check angle."""
    trial = simulate(mariner, ZigZag(rad(20), rad(20), execute_time=10.0), duration=200, rate=2)
    late = np.concatenate([np.repeat(trial.delta_c[:1], 2), trial.delta_c[:-2]])
    assert zigzag_metrics(_with(trial, delta_c=late)).heading_deg == 20.0


@pytest.mark.parametrize(("duration", "settles"), [(900.0, True), (250.0, False)])
def test_a_noisy_rate_of_turn_settles_only_when_the_record_shows_it(mariner, duration, settles):
    """A sea trial's rate-of-turn indicator (noise 0.3 deg/min at 1 Hz): a turn steady for
    minutes settles, within 0.1 % of the clean steady diameter; one ended while its speed
    still falls (250 s) does not, noise or not."""
    turn = simulate(mariner, Turning(math.radians(35)), duration=duration, rate=1)
    noise = math.radians(0.3 / 60) * np.random.default_rng(3).standard_normal(len(turn))
    columns = {c: getattr(turn, c) for c in COLUMNS} | {"r": turn.r + noise}
    noisy = turning_metrics(Trial.from_columns(columns))
    clean = turning_metrics(turn)
    if settles:
        assert clean.steady_turning_diameter_m is not None
        assert noisy.steady_turning_diameter_m == pytest.approx(
            clean.steady_turning_diameter_m, rel=1e-3
        )
    else:
        assert clean.steady_turning_diameter_m is None and noisy.steady_turning_diameter_m is None
        assert "not shown settled" in noisy.reasons["speed_loss"]


def test_overshoots_of_a_noisy_heading_are_not_lifted_by_its_noise(mariner):
    """Heading noise of 0.1 deg (a gyro at 1 Hz) lifts the largest sample of a peak: the
    overshoots, averaged over 20 noise draws (first and second together, so the execute
    heading's own noise cancels), stay within 0.06 deg of the clean ones (0.11 deg with the
    three-sample parabola)."""
    record = simulate(mariner, ZigZag(math.radians(10), math.radians(10)), duration=400, rate=1)
    clean = zigzag_metrics(record)
    lifts = []
    for seed in range(20):
        noise = math.radians(0.1) * np.random.default_rng(seed).standard_normal(len(record))
        columns = {c: getattr(record, c) for c in COLUMNS} | {"psi": record.psi + noise}
        noisy = zigzag_metrics(Trial.from_columns(columns))
        lifts.append(noisy.first_overshoot_deg - clean.first_overshoot_deg)
        lifts.append(noisy.second_overshoot_deg - clean.second_overshoot_deg)
    assert abs(float(np.mean(lifts))) < 0.06


def test_overshoots_of_a_heading_printed_to_a_tenth_of_a_degree():
    """A logger printing four significant digits (0.1 deg steps near 30 deg) of a slow swing
    (30 sin(2 pi t / 400) deg at 1 Hz): each peak is a flat run of equal samples, and the
    overshoots stay within the print's 0.05 deg of the true 10 deg."""
    t = np.arange(0.0, 1000.0)
    psi = rad(30) * np.sin(2 * np.pi * t / 400)
    command = np.empty_like(t)
    sign, state = -1.0, 1.0
    for k, p in enumerate(psi):
        if state * p >= rad(20):
            sign, state = -sign, -state
        command[k] = rad(20) * sign
    printed = np.radians(np.round(np.degrees(psi), 1))
    m = zigzag_metrics(synthetic_trial(t, 5.0 * t, np.zeros_like(t), printed, command))
    assert m.first_overshoot_deg == pytest.approx(10.0, abs=0.05)
    assert m.second_overshoot_deg == pytest.approx(10.0, abs=0.05)


def test_a_record_starting_after_its_execute_is_refused(mariner):
    """A 20/20 zig-zag cut 30 s after its execute: the rudder sits at its order from the
    first sample, and no metric may be measured from there."""
    record = simulate(mariner, ZigZag(math.radians(20), math.radians(20)), duration=300, rate=2)
    cut = Trial(record.data[60:], name="cut")
    with pytest.raises(InputError, match=r"'cut': ordered -20 deg from the first sample on"):
        zigzag_metrics(cut)
    plan = ZigZag(math.radians(20), math.radians(20), execute_time=20.0)
    at_peak = simulate(mariner, plan, duration=300, rate=2)  # cut near a heading peak, r ~ 0
    with pytest.raises(InputError, match="the record starts after its first execute"):
        zigzag_metrics(Trial(at_peak.data[120:], name="peak"))


def test_criteria_apply_to_measured_rudder_and_check_angles_near_nominal(mariner):
    """A record's 10.7 deg plateau for a 10/10 zig-zag and 34.2 deg for a 35 deg turn are
    those manoeuvres; a 15/5 zig-zag has no criterion."""
    zz = simulate(mariner, ZigZag(math.radians(10.7), math.radians(10)), duration=300, rate=2)
    names = [c.name for c in trial_metrics(zz, mariner.L).criteria]
    assert names == ["initial_turning_distance", "first_overshoot_10_10", "second_overshoot_10_10"]
    turn = simulate(mariner, Turning(math.radians(34.2)), duration=400, rate=2)
    assert [c.name for c in trial_metrics(turn, mariner.L).criteria] == [
        "advance",
        "tactical_diameter",
    ]
    other = simulate(mariner, ZigZag(math.radians(15), math.radians(5)), duration=300, rate=2)
    assert trial_metrics(other, mariner.L).criteria == ()


def test_a_prbs_read_as_a_zigzag_has_no_overshoots(mariner):
    """A pseudo-random rudder sequence reverses the rudder at no check heading: read as a
    zig-zag, its "overshoots" would be negative; they are undefined, with the reason."""
    from shipid.manoeuvres import RudderSequence

    prbs = RudderSequence.prbs(math.radians(10), 10.0, 300.0, seed=1, execute_time=10.0)
    record = simulate(mariner, prbs, duration=300, rate=2)
    m = zigzag_metrics(record)
    undefined = [
        k for k in ("first_overshoot_deg", "second_overshoot_deg") if getattr(m, k) is None
    ]
    assert undefined and all("not a zig-zag" in m.reasons[k] for k in undefined)


def test_legitimate_records_the_new_checks_must_accept(mariner):
    """A 2 deg turn ordered at t = 0, a straight approach on a 2.3 deg neutral helm, and a
    zig-zag whose rudder reads 0.3 deg off its logged command: each measured as it is."""
    small = simulate(mariner, Turning(math.radians(2)), duration=300, rate=2)
    assert turning_metrics(small).execute_time_s == 0.0
    plan = ZigZag(math.radians(10), math.radians(10), execute_time=20.0)
    record = simulate(mariner, plan, duration=300, rate=2)
    columns = {c: getattr(record, c).copy() for c in COLUMNS}
    before = record.t < 20.0
    columns["delta"][before] = columns["delta_c"][before] = math.radians(-2.3)
    assert zigzag_metrics(Trial.from_columns(columns)).heading_deg == pytest.approx(10.0)
    offset = {c: getattr(record, c) for c in COLUMNS} | {"delta": record.delta + math.radians(0.3)}
    m = zigzag_metrics(Trial.from_columns(offset))
    assert m.heading_deg == pytest.approx(10.0)
    assert m.first_overshoot_deg == pytest.approx(
        zigzag_metrics(record).first_overshoot_deg, abs=0.05
    )

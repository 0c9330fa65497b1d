"""One plausibility rule for the angle channels of every trial: each class of unit mistake is
refused naming the column, and legitimate records (wrapped heading, noise, drift) pass."""

import math

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import build_problem
from shipid.manoeuvres import RudderSequence, Turning, ZigZag
from shipid.metrics import trial_metrics
from shipid.noise import parse_noise
from shipid.plausibility import check_angle_channels
from shipid.simulate import simulate
from shipid.trial import COLUMNS, Trial
from support import mariner, training_trials


def _with(trial, **columns):
    data = trial.data.copy()
    for name, transform in columns.items():
        data[:, COLUMNS.index(name)] = transform(data[:, COLUMNS.index(name)])
    return data


def _turn():
    return training_trials()[0]  # the 35 deg turning circle


def _zigzag():
    return training_trials()[1]


@pytest.mark.parametrize(
    ("trial", "columns", "message"),
    [
        (_turn, {"psi": np.degrees}, "column 'psi' looks like degrees: dpsi/dt is 57.3 x r"),
        (_zigzag, {"psi": np.degrees}, "column 'psi' looks like degrees"),
        (_turn, {"r": np.degrees}, "column 'r' looks like deg/s: r is 57.3 x dpsi/dt"),
        (_zigzag, {"r": lambda r: 5 * r}, "columns 'psi' and 'r' disagree"),
        (_turn, {"r": lambda r: 1e-3 * r}, "columns 'psi' and 'r' disagree"),  # r barely turns
        (_zigzag, {"delta": np.degrees}, "column 'delta' reaches"),
        (_zigzag, {"delta_c": np.degrees}, "column 'delta_c' reaches"),
        (_zigzag, {"delta_c": np.zeros_like}, "the command does not describe this rudder"),
        (_zigzag, {"delta_c": np.negative}, "the command does not describe this rudder"),
    ],
)
def test_unit_mistakes_are_refused_by_every_reader(tmp_path, trial, columns, message):
    data = _with(trial(), **columns)
    path = tmp_path / "bad.csv"
    Trial(data, name="bad").write(path)  # the constructor does not validate; readers do
    with pytest.raises(InputError, match=message) as caught:
        Trial.read(path)
    assert str(path) in str(caught.value)
    with pytest.raises(InputError, match=message):
        Trial.from_columns(dict(zip(COLUMNS, data.T, strict=True)), source="bad")


def test_a_heading_jump_is_refused_naming_the_row():
    data = _with(_zigzag(), psi=lambda psi: psi + np.where(np.arange(len(psi)) >= 100, 1.0, 0.0))
    with pytest.raises(InputError, match=r"column .psi. jumps by 57\.3 deg at row 100"):
        check_angle_channels(data, "trial")


def test_wrapped_noisy_and_drifting_records_pass():
    for trial in training_trials():
        wrapped = _with(trial, psi=lambda psi: np.angle(np.exp(1j * psi)))
        check_angle_channels(wrapped, "wrapped", mariner().L, mariner().rudder.max_angle)
        for spec in ("sensor+drift", "relative:0.05"):
            noisy = parse_noise(spec).apply(trial, seed=3)
            check_angle_channels(noisy.data, spec, mariner().L, mariner().rudder.max_angle)


def test_with_the_ship_known_rudder_and_yaw_rate_are_bounded():
    ship = mariner()
    beyond = _with(_zigzag(), delta=lambda d: d * 5, delta_c=lambda d: d * 5)  # 50 deg
    check_angle_channels(beyond, "trial")  # no ship: below 90 deg is possible
    with pytest.raises(InputError, match=r"beyond 45 deg \(the ship.s rudder limit is 40 deg"):
        check_angle_channels(beyond, "trial", ship.L, ship.rudder.max_angle)
    both = _with(_turn(), psi=np.degrees, r=np.degrees)  # consistent with each other ...
    with pytest.raises(InputError, match=r"columns 'u', 'v' integrate to a track up to"):
        check_angle_channels(both, "trial")  # ... but not with u, v and the track
    with pytest.raises(InputError, match=r"column 'r' reaches .* r' = \|r\| L / U = "):
        check_angle_channels(both, "trial", ship.L)


def test_identify_and_metrics_apply_the_same_rule():
    bad = Trial(_with(_turn(), psi=np.degrees), name="turn")
    with pytest.raises(InputError, match="column 'psi' looks like degrees"):
        build_problem([bad, *training_trials()[1:]], mariner())
    with pytest.raises(InputError, match="column 'psi' looks like degrees"):
        trial_metrics(bad, mariner().L)
    both = Trial(_with(_turn(), psi=np.degrees, r=np.degrees), name="turn")
    with pytest.raises(InputError, match="column 'r' reaches"):
        trial_metrics(both, mariner().L)
    assert math.isclose(
        trial_metrics(training_trials()[0], mariner().L).value("tactical_diameter_L"),
        trial_metrics(training_trials()[0], mariner().L).value("tactical_diameter_m") / mariner().L,
    )


def test_earth_fixed_velocities_in_a_trial_are_refused():
    trial = training_trials()[1]  # a zig-zag, body-fixed velocities as shipid writes them
    check_angle_channels(np.asarray(trial.data, float), "zz.csv")
    earth = np.array(trial.data, dtype=float)
    cos, sin = np.cos(trial.psi), np.sin(trial.psi)
    u, v = COLUMNS.index("u"), COLUMNS.index("v")
    earth[:, u], earth[:, v] = trial.u * cos - trial.v * sin, trial.u * sin + trial.v * cos
    with pytest.raises(InputError, match=r"zz\.csv: columns 'u', 'v' look earth-fixed"):
        check_angle_channels(earth, "zz.csv")


def _checked_with_the_ship(data, sign=None):
    ship = mariner()
    sign = ship.starboard_rudder_sign() if sign is None else sign
    check_angle_channels(data, "trial", ship.L, ship.rudder.max_angle, starboard_sign=sign)


@pytest.mark.parametrize("index", range(4))
def test_a_ship_turning_away_from_its_rudder_is_refused(index):
    trial = training_trials()[index]  # the turn and the three zig-zags
    _checked_with_the_ship(trial.data)
    with pytest.raises(InputError, match=r"turns away from its rudder: after (\d) of \1 "):
        _checked_with_the_ship(trial.data, sign=-mariner().starboard_rudder_sign())
    flipped = _with(trial, delta=np.negative, delta_c=np.negative)  # a reversed rudder sign
    with pytest.raises(InputError, match="the rudder's sign is reversed"):
        _checked_with_the_ship(flipped)
    z_up = _with(trial, y=np.negative, v=np.negative, psi=np.negative, r=np.negative)
    with pytest.raises(InputError, match="or the axes are z-up"):
        _checked_with_the_ship(z_up)


def test_noisy_and_small_orders_are_judged_fairly():
    ship = mariner()
    for trial in training_trials():
        noisy = parse_noise("sensor+drift").apply(trial, seed=5)
        _checked_with_the_ship(noisy.data)
    tiny = simulate(ship, ZigZag(math.radians(1), math.radians(1)), duration=200, rate=2)
    flipped = _with(tiny, delta=np.negative, delta_c=np.negative)
    _checked_with_the_ship(flipped)  # 2 deg reversals are below MIN_ORDER: not judged


@pytest.mark.parametrize("index", range(4))
def test_a_turn_or_swing_without_any_rudder_is_refused(index):
    zeroed = _with(training_trials()[index], delta=np.zeros_like, delta_c=np.zeros_like)
    check_angle_channels(zeroed, "trial")  # without the ship's length there is no r'
    with pytest.raises(InputError, match=r"column 'delta' never moves .* (turns at|swings)"):
        check_angle_channels(zeroed, "trial", mariner().L)


def test_a_straight_run_without_rudder_passes():
    still = RudderSequence(np.array([0.0, 1.0]), np.zeros(2), name="straight")
    run = simulate(mariner(), still, duration=200, rate=2)
    noisy = parse_noise("sensor+drift").apply(run, seed=2)
    _checked_with_the_ship(noisy.data)


def test_identification_refuses_a_trial_with_the_rudder_reversed():
    flipped = Trial(_with(_zigzag(), delta=np.negative, delta_c=np.negative), name="zz")
    with pytest.raises(InputError, match="zz: the ship turns away from its rudder"):
        build_problem([*training_trials()[:1], flipped], mariner())


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        ({c: (lambda s: s * 3600 / 1852) for c in ("u", "v", "U")}, "integrate to a track"),
        ({"x": lambda x: x / 0.3048, "y": lambda y: y / 0.3048}, "integrate to a track"),  # feet
        ({"t": lambda t: 1.5 * t}, "integrate to a track"),
        ({"psi": lambda psi: psi + math.radians(40)}, "integrate to a track"),
        ({"U": lambda U: 2 * U}, "column 'U' is .* but sqrt\\(u\\^2 \\+ v\\^2\\)"),
        ({"u": lambda u: np.where(np.arange(len(u)) == 7, 1e300, u)}, "column 'u' is 1e\\+300"),
        ({"r": lambda r: np.where(np.arange(len(r)) == 7, 1e300, r)}, "no ship turns so fast"),
    ],
)
def test_velocities_speed_and_track_must_agree(columns, message):
    """Speeds in knots, positions in feet, a time base off, a heading offset, a U column not
    the speed of u, v, or garbage: each refused by every reader, the ship unknown."""
    with pytest.raises(InputError, match=message):
        check_angle_channels(_with(_turn(), **columns), "trial")


@pytest.mark.parametrize(
    "columns",
    [
        {"x": lambda x: x / 0.3048, "y": lambda y: y / 0.3048},
        {"psi": lambda psi: psi + math.radians(40)},
    ],
)
def test_a_long_turning_circle_in_feet_or_off_heading_is_refused(columns):
    """Round and round, a circle's path grows while its extent does not: positions in feet
    or a 40 deg heading offset miss the 700 s circle by under a quarter of its path, but by
    over half its extent."""
    circle = simulate(mariner(), Turning(math.radians(35)), duration=700, rate=2)
    with pytest.raises(InputError, match=r"integrate to a track up to .* extent"):
        check_angle_channels(_with(circle, **columns), "trial")


def test_a_fast_prbs_and_a_long_turn_in_a_current_are_readable():
    """A PRBS holding each order 1 s (the rudder reversed mid-ramp, momentarily still) and a
    30-minute turning circle drifting in a 0.5 m/s current are legitimate records."""
    prbs = RudderSequence.prbs(math.radians(20), 1.0, 300.0, seed=0, execute_time=10.0)
    check_angle_channels(simulate(mariner(), prbs, duration=300, rate=2).data, "prbs")
    circle = simulate(mariner(), Turning(math.radians(35)), duration=1800, rate=1)
    drifted = _with(circle, x=lambda x: x + 0.5 * circle.t)
    check_angle_channels(drifted, "turn in a current", mariner().L)

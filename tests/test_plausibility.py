"""One plausibility rule for the angle channels of every trial: each class of unit mistake is
refused naming the column, and legitimate records (wrapped heading, noise, drift) pass."""

import math

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import build_problem
from shipid.metrics import trial_metrics
from shipid.noise import parse_noise
from shipid.plausibility import check_angle_channels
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
    both = _with(_turn(), psi=np.degrees, r=np.degrees)  # consistent with each other
    check_angle_channels(both, "trial")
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

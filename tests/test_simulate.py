"""The simulator against the independent reference results of ../shared/notes/mariner.md."""

import dataclasses
import math
import multiprocessing
import warnings

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from shipid import InputError, RudderSequence, Trial, Trials, Turning, ZigZag, simulate
from shipid.dynamics import ship_parameters, state_derivative
from shipid.model import model_from_spec
from shipid.simulate import coarsest_step
from shipid.terms import TERMS, kernel_tables

rad = math.radians


def heading_extrema_deg(trial, count):
    """Heading at the first ``count`` yaw-rate sign changes, refined by a parabola, deg."""
    psi = np.degrees(trial.psi)
    turns = np.flatnonzero(np.sign(trial.r[1:]) != np.sign(trial.r[:-1]))
    turns = turns[turns > 0][:count]
    a, b, c = psi[turns - 1], psi[turns], psi[turns + 1]
    return b - 0.125 * (a - c) ** 2 / (a - 2 * b + c)


def crossing(trial, level):
    """(x, y) where psi first passes ``level`` (rad, negative: port turn), interpolated."""
    k = int(np.flatnonzero(trial.psi <= level)[0])
    f = (level - trial.psi[k - 1]) / (trial.psi[k] - trial.psi[k - 1])
    return (
        trial.x[k - 1] + f * (trial.x[k] - trial.x[k - 1]),
        trial.y[k - 1] + f * (trial.y[k] - trial.y[k - 1]),
    )


def test_mss_zigzag_20_20_heading_extrema(mariner):
    # MSS settings: zero initial state, first order at 9.5 s, switching on the absolute heading
    zigzag = ZigZag(rad(20), rad(20), first="starboard", execute_time=9.5, reference_heading=0.0)
    trial = simulate(mariner, zigzag, duration=400, rate=10)
    np.testing.assert_allclose(heading_extrema_deg(trial, 3), [27.80, -26.32, 27.21], atol=0.03)


def test_mss_turning_circle_35_deg(mariner):
    # model delta = +35 deg turns the Mariner to port; first order at 99.5 s
    trial = simulate(
        mariner, Turning(rad(35), side="port", execute_time=99.5), duration=700, rate=10
    )
    assert trial.delta_c.max() == pytest.approx(rad(35))
    x90, _ = crossing(trial, -math.pi / 2)
    _, y180 = crossing(trial, -math.pi)
    assert x90 == pytest.approx(1448.1, abs=0.05)
    assert -y180 == pytest.approx(1027.6, abs=0.05)


def test_fixed_step_rk4_agrees_with_adaptive_solve_ivp(mariner):
    turn = Turning(rad(25), side="starboard", execute_time=0.0)
    trial = simulate(mariner, turn, duration=200, rate=1)
    coef, params = mariner.coefficient_vector(), ship_parameters(mariner)
    tables = kernel_tables(TERMS)

    def rhs(t, state):
        out = np.empty(7)
        state_derivative(state, -rad(25), coef, *tables, params, out)
        return out

    ref = solve_ivp(
        rhs, (0, 199), np.zeros(7), t_eval=trial.t, rtol=1e-11, atol=1e-11, method="DOP853"
    )
    np.testing.assert_allclose(trial.psi, ref.y[5], atol=1e-6)
    np.testing.assert_allclose(trial.x, ref.y[3], atol=1e-4)
    # the adaptive solver's own error near the actuator's rate-limit kinks is ~1e-6 rad
    np.testing.assert_allclose(trial.delta, ref.y[6], atol=1e-5)


def test_results_do_not_depend_on_the_step(mariner):
    zigzag = ZigZag(rad(15), rad(15), execute_time=3.3)
    coarse = simulate(mariner, zigzag, duration=300, rate=2, max_step=0.1)
    fine = simulate(mariner, zigzag, duration=300, rate=2, max_step=0.01)
    assert np.max(np.abs(np.degrees(coarse.psi - fine.psi))) < 1e-3
    assert np.max(np.hypot(coarse.x - fine.x, coarse.y - fine.y)) < 1e-2


def test_coarsest_step_keeps_the_heading_within_the_tolerance(mariner):
    manoeuvres = [Turning(math.radians(35)), ZigZag(math.radians(20), math.radians(20))]
    timing = {"duration": 120.0, "rate": 2.0}
    loose = coarsest_step(mariner, manoeuvres, tolerance=math.radians(1e-3), **timing)
    assert loose == 0.25  # RK4 at 0.25 s is within ~1e-6 deg on the Mariner
    fine = [t.psi for t in simulate(mariner, manoeuvres, max_step=0.0125, **timing)]
    coarse = [t.psi for t in simulate(mariner, manoeuvres, max_step=loose, **timing)]
    assert np.degrees(np.max(np.abs(np.subtract(coarse, fine)))) <= 1e-3
    # nothing meets an impossible tolerance: the smallest candidate
    assert coarsest_step(mariner, manoeuvres, tolerance=1e-15, **timing) == 0.05
    with pytest.raises(InputError, match="RK4 step"):
        coarsest_step(mariner, manoeuvres, candidates=(0.1, -1.0), **timing)


def test_sampling_columns_and_rudder_actuator(mariner):
    trial = simulate(
        mariner, Turning(rad(35), side="starboard", execute_time=10.0), duration=300, rate=2
    )
    assert len(trial) == 600 and trial.t[-1] == 299.5
    assert np.all(trial.delta_c[trial.t < 10] == 0) and np.all(
        trial.delta_c[trial.t >= 10] == -rad(35)
    )
    rate = np.abs(np.diff(trial.delta)) / np.diff(trial.t)
    assert rate.max() <= rad(5) * (1 + 1e-9)
    np.testing.assert_allclose(trial.U, np.hypot(trial.u, trial.v))
    assert trial.r[-1] > 0  # starboard: heading increasing


def test_speed_falls_and_the_turn_settles(mariner):
    trial = simulate(mariner, Turning(rad(35), "starboard"), duration=900, rate=1)
    assert trial.U[-1] < 0.85 * trial.U[0]
    last = trial.t > 840
    assert np.ptp(trial.r[last]) < 1e-3 * np.abs(trial.r[last]).mean()


def test_straight_running_without_asymmetry_stays_straight(symmetric_mariner, mariner):
    still = RudderSequence([0.0], [0.0])
    trial = simulate(symmetric_mariner, still, duration=300)
    assert np.max(np.abs(trial.psi)) == 0 and np.max(np.abs(trial.y)) == 0
    drifting = simulate(mariner, still, duration=300)
    assert drifting.psi[-1] > rad(1)  # the real Mariner's asymmetry turns it slowly to starboard


@settings(max_examples=8, deadline=None)
@given(rudder=st.floats(2, 40), heading=st.floats(2, 30), execute=st.floats(0, 20))
def test_mirrored_manoeuvres_mirror_the_track(symmetric_mariner, rudder, heading, execute):
    port, starboard = (
        simulate(
            symmetric_mariner,
            ZigZag(rad(rudder), rad(heading), first=side, execute_time=execute),
            duration=200,
        )
        for side in ("port", "starboard")
    )
    for column in ("y", "psi", "v", "r", "delta", "delta_c"):
        np.testing.assert_allclose(getattr(port, column), -getattr(starboard, column), atol=1e-9)
    np.testing.assert_allclose(port.x, starboard.x, atol=1e-9)


def test_port_and_starboard_differ_with_asymmetry(mariner):
    port, starboard = (
        simulate(mariner, Turning(rad(35), side), duration=600) for side in ("port", "starboard")
    )
    assert abs(abs(port.y[-1]) - abs(starboard.y[-1])) > 10


def test_batch_equals_single_runs_and_broadcasts_coefficients(mariner):
    manoeuvres = [
        Turning(rad(20), "port"),
        ZigZag(rad(10), rad(10)),
        RudderSequence.prbs(rad(10), 15, 300, seed=1),
    ]
    batch = simulate(mariner, manoeuvres, duration=120)
    for m, trial in zip(manoeuvres, batch, strict=True):
        np.testing.assert_array_equal(trial.data, simulate(mariner, m, duration=120).data)
        assert trial.name == m.label
    sets = np.tile(mariner.coefficient_vector(), (3, 1))
    sets[1, 0] *= 2
    runs = simulate(mariner, manoeuvres[0], coefficients=sets, duration=120)
    np.testing.assert_array_equal(runs[0].data, runs[2].data)
    assert not np.array_equal(runs[0].u, runs[1].u)
    with pytest.raises(InputError, match="cannot be paired"):
        simulate(mariner, manoeuvres[:2], coefficients=sets)


def test_a_batch_is_a_typed_collection_with_a_table_and_a_figure(mariner):
    batch = simulate(mariner, [Turning(rad(20)), ZigZag(rad(10), rad(10))], duration=60)
    assert isinstance(batch, Trials) and isinstance(batch, list) and len(batch) == 2
    assert isinstance(simulate(mariner, Turning(rad(20)), duration=60), Trial)
    frame = batch.to_dataframe()
    assert list(frame.columns[:2]) == ["trial", "t"] and len(frame) == 2 * 120
    assert list(frame["trial"].unique()) == [trial.name for trial in batch]
    np.testing.assert_array_equal(frame[frame["trial"] == batch[1].name]["psi"], batch[1].psi)
    assert len(batch.plot(ship=mariner).axes) == 5  # track, heading, rudder, two differences


def test_rudder_sequence_interpolation(mariner):
    hold = simulate(mariner, RudderSequence([0, 10], [0.1, 0.2]), duration=20, rate=4)
    linear = simulate(
        mariner, RudderSequence([0, 10], [0.1, 0.2], interpolation="linear"), duration=20, rate=4
    )
    at5 = hold.t == 5.0
    assert hold.delta_c[at5] == pytest.approx(0.1) and linear.delta_c[at5] == pytest.approx(0.15)
    assert hold.delta_c[-1] == linear.delta_c[-1] == pytest.approx(0.2)
    prbs = RudderSequence.prbs(rad(10), 10, 100, seed=3)
    assert np.array_equal(prbs.command, RudderSequence.prbs(rad(10), 10, 100, seed=3).command)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"duration": 0}, "duration must be a positive number"),
        ({"duration": -5}, "duration must be a positive number"),
        ({"rate": float("nan")}, "rate must be a positive number"),
        ({"rate": "fast"}, "rate must be a positive number"),
    ],
)
def test_bad_simulation_settings(mariner, kwargs, message):
    with pytest.raises(InputError, match=message):
        simulate(mariner, Turning(rad(10)), **kwargs)


def test_bad_manoeuvres(mariner):
    with pytest.raises(InputError, match="exceeds the ship's limit of 40 deg"):
        simulate(mariner, Turning(rad(45)))
    with pytest.raises(InputError, match="positive angle"):
        ZigZag(rad(10), -rad(5))
    with pytest.raises(InputError, match="side must be"):
        Turning(rad(10), side="left")
    with pytest.raises(InputError, match="strictly increasing"):
        RudderSequence([0, 0], [0.1, 0.2])


def test_restart_from_a_recorded_state_continues_the_trial(mariner):
    from shipid.simulate import initial_state

    turn = Turning(rad(20), "port")
    whole = simulate(mariner, turn, duration=200, rate=2)
    k = 200  # t = 100 s
    rest = simulate(
        mariner,
        RudderSequence([0.0], [whole.delta_c[k]]),
        duration=100,
        rate=2,
        initial=initial_state(whole, mariner, k),
    )
    for column in ("x", "y", "psi", "u", "v", "r", "delta"):
        np.testing.assert_allclose(getattr(rest, column), getattr(whole, column)[k:], atol=1e-9)
    with pytest.raises(InputError, match="initial must hold finite states"):
        simulate(mariner, turn, initial=np.zeros(5))


def test_reference_speed_scaling_matches_an_independent_numpy_model(mariner):
    """U0 instead of the instantaneous speed: u' = du/U0, v' = v/U0, r' = r L/U0, forces
    scaled by U0^2/L; against solve_ivp of the same equations written here in numpy."""
    from shipid.terms import TERMS

    ship = dataclasses.replace(mariner, model=model_from_spec({"speed_scaling": "reference"}))
    turn = Turning(rad(20), side="port", execute_time=0.0)
    trial = simulate(ship, turn, duration=150, rate=1)
    coef, mass, L, U0 = ship.coefficient_vector(), ship.mass_matrix, ship.L, ship.U0
    command, limits = -rad(20) * ship.starboard_rudder_sign(), ship.rudder  # to port
    powers = np.array([t.powers for t in TERMS])
    rows = np.array(["XYN".index(t.equation) for t in TERMS])

    def rhs(t, s):
        du, v, r, psi, delta = s[0], s[1], s[2], s[5], s[6]
        monomials = np.prod(np.array([du / U0, v / U0, r * L / U0, delta]) ** powers, axis=1)
        forces = np.bincount(rows, coef * monomials, minlength=3) * U0**2 / L
        acc = np.linalg.solve(mass, forces) / np.array([1.0, 1.0, L])
        rate = np.clip((command - delta) / limits.time_constant, -limits.max_rate, limits.max_rate)
        u = U0 + du
        return [*acc, u * np.cos(psi) - v * np.sin(psi), u * np.sin(psi) + v * np.cos(psi), r, rate]

    ref = solve_ivp(rhs, (0, 149), np.zeros(7), t_eval=trial.t, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(trial.psi, ref.y[5], atol=1e-6)
    np.testing.assert_allclose(trial.x, ref.y[3], atol=1e-3)
    np.testing.assert_allclose(trial.u - U0, ref.y[0], atol=1e-6)
    # and the scaling matters: the instantaneous model turns differently
    assert np.max(np.abs(simulate(mariner, turn, duration=150, rate=1).psi - trial.psi)) > 1e-3


def _simulate_a_batch(ship) -> None:
    simulate(ship, [ZigZag(math.radians(10), math.radians(10))] * 2, duration=20, rate=2)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="batches run on one thread")
def test_a_forked_child_simulates_batches_after_its_parent(mariner):
    """The batch thread pool is per process: a child forked after its parent simulated a batch
    starts its own (the parent's threads do not survive a fork) instead of waiting forever."""
    _simulate_a_batch(mariner)
    child = multiprocessing.get_context("fork").Process(target=_simulate_a_batch, args=(mariner,))
    with warnings.catch_warnings():  # Python 3.12+ warns of forking a threaded process: the point
        warnings.filterwarnings("ignore", "This process .* is multi-threaded", DeprecationWarning)
        child.start()
    child.join(timeout=60)
    if child.is_alive():
        child.kill()
    assert child.exitcode == 0

"""Forward sensitivities of the RK4 solution against Richardson-extrapolated central
differences of plain simulations."""

import dataclasses
import math

import numpy as np
import pytest

from shipid import Turning, ZigZag, simulate
from shipid.simulate import simulate_sensitivities
from shipid.terms import COEFFICIENT_NAMES

rad = math.radians
INITIAL = np.array([0.1, 0.05, 0.001, 5.0, -3.0, 0.02, 0.01])
STATE_SCALE = np.array([1.0, 1.0, 0.01, 100.0, 100.0, 1.0, 1.0])  # typical size, SI
COLUMNS = ["Xu", "Xvv", "Yv", "Yvdd", "Nr", "Nd", "N0"]  # coefficient columns checked


def states(ship, manoeuvres, coef, initial):
    trials = simulate(ship, manoeuvres, coefficients=coef, initial=initial, duration=60)
    return np.stack(
        [np.column_stack([t.u - ship.U0, t.v, t.r, t.x, t.y, t.psi, t.delta]) for t in trials]
    )


def richardson(ship, manoeuvres, j, h):
    """d states / d column j (coefficients, then initial states): central differences at
    steps h, h/2, h/4, extrapolated twice (error of order h^6)."""
    theta = np.concatenate([ship.coefficient_vector(), INITIAL])
    n_coef = len(COEFFICIENT_NAMES)

    def central(step):
        plus, minus = theta.copy(), theta.copy()
        plus[j] += step
        minus[j] -= step
        run = [states(ship, manoeuvres, t[:n_coef], t[n_coef:]) for t in (plus, minus)]
        return (run[0] - run[1]) / (2 * step)

    d1, d2, d4 = central(h), central(h / 2), central(h / 4)
    return (16 * (4 * d4 - d2) / 3 - (4 * d2 - d1) / 3) / 15


@pytest.fixture(scope="module")
def smooth_rudder(mariner):
    """The Mariner with an unclipped rudder rate: the RK4 map is smooth in every parameter
    (with the clip, a stage crossing the clip's kink makes finite differences inexact)."""
    return dataclasses.replace(mariner, rudder=dataclasses.replace(mariner.rudder, max_rate=50.0))


@pytest.mark.parametrize(
    "manoeuvres",
    [
        [Turning(rad(35), "port", execute_time=2.0)],
        # reversals: relative to the heading at execute, and to an absolute heading
        [
            ZigZag(rad(20), rad(10), execute_time=3.0),
            ZigZag(rad(10), rad(5), reference_heading=0.0),
        ],
    ],
    ids=["turn", "zigzags"],
)
def test_sensitivities_are_the_derivatives_of_the_rk4_solution(smooth_rudder, manoeuvres):
    ship = smooth_rudder
    trials, sens = simulate_sensitivities(ship, manoeuvres, initial=INITIAL, duration=60)
    n_coef = len(COEFFICIENT_NAMES)
    assert sens.shape == (len(manoeuvres), 120, 7, n_coef + 7)
    np.testing.assert_array_equal(
        states(ship, manoeuvres, ship.coefficient_vector(), INITIAL)[..., 5],
        np.stack([t.psi for t in trials]),
    )
    columns = [COEFFICIENT_NAMES.index(name) for name in COLUMNS] + list(range(n_coef, n_coef + 7))
    for j in columns:
        exact = sens[..., j] / STATE_SCALE
        # a step moving the normalised trajectory by about 1e-3: rounding stays below 1e-12
        step = 1e-3 / np.max(np.abs(exact))
        reference = richardson(ship, manoeuvres, j, step) / STATE_SCALE
        error = np.max(np.abs(exact - reference)) / np.max(np.abs(reference))
        assert error < 1e-10, (j, error)


def test_initial_only_columns_are_the_initial_state_columns(mariner):
    zigzag = [ZigZag(rad(15), rad(15), execute_time=2.0)]
    _, full = simulate_sensitivities(mariner, zigzag, initial=INITIAL, duration=30)
    _, initial_only = simulate_sensitivities(
        mariner, zigzag, initial=INITIAL, duration=30, initial_only=True
    )
    np.testing.assert_array_equal(initial_only, full[..., len(COEFFICIENT_NAMES) :])


def test_refinement_jacobian_matches_differences_of_its_residuals(mariner):
    """The residual Jacobian (rows: samples and continuity defects; columns: free parameters
    through a basis and segment states) against central differences of the residuals."""
    from shipid.identification.output_error import OutputErrorProblem, OutputErrorSettings
    from shipid.identification.output_error.fit import _Objective

    ship = dataclasses.replace(mariner, rudder=dataclasses.replace(mariner.rudder, max_rate=50.0))
    trials = simulate(ship, [ZigZag(rad(20), rad(20)), Turning(rad(20))], duration=40)
    problem = OutputErrorProblem(trials, ship, OutputErrorSettings(segment=15.0))
    start = ship.coefficient_vector()
    basis = np.eye(len(start))[:, [0, 10, 26, 31]]
    basis[11, 1] = 0.5  # a tie: Yr moves with Yv
    objective = _Objective(problem, start, basis)
    theta = np.concatenate(
        [np.linalg.lstsq(basis, start, rcond=None)[0], problem.measured_states().ravel()]
    )
    exact = objective.jacobian(theta)
    assert exact.shape == (len(objective.residuals(theta)), 4 + 6 * problem.n_segments)
    scale = np.concatenate([np.abs(theta[:4]), np.tile(STATE_SCALE[:6], problem.n_segments)])

    def central(j, h):
        step = np.zeros_like(theta)
        step[j] = h
        return (objective.residuals(theta + step) - objective.residuals(theta - step)) / (2 * h)

    for j in range(exact.shape[1]):
        h = 1e-3 * scale[j]
        reference = (4 * central(j, h / 2) - central(j, h)) / 3
        error = np.max(np.abs(exact[:, j] - reference)) / np.max(np.abs(reference))
        assert error < 1e-8, (j, error)


def test_sensitivities_across_the_rudders_rate_limit_are_exact(mariner):
    """With the Mariner's own rudder (rate clipped at 5 deg/s) the ramps end off the step
    grid (after the execute at 3.01 s and every reversal): the kernel splits the step there,
    so the RK4 map stays smooth and its derivative exact, the ramp's end moving with the
    rudder angle at the order (the initial delta column) and with the reversal time."""
    manoeuvres = [ZigZag(rad(20), rad(10), execute_time=3.01)]
    _, sens = simulate_sensitivities(mariner, manoeuvres, initial=INITIAL, duration=60)
    n_coef = len(COEFFICIENT_NAMES)
    for j in [COEFFICIENT_NAMES.index("Nd"), COEFFICIENT_NAMES.index("Nr"), n_coef + 6]:
        exact = sens[..., j] / STATE_SCALE
        step = 1e-3 / np.max(np.abs(exact))
        reference = richardson(mariner, manoeuvres, j, step) / STATE_SCALE
        error = np.max(np.abs(exact - reference)) / np.max(np.abs(reference))
        assert error < 1e-9, (j, error)

"""The independent-clean-data target (issue 11): clean trials from another integrator, with
rudder orders off the sample grid, refined from the regression the CLI would run."""

from functools import cache

import numpy as np

from independent_trials import ORDER_GRID, independent_trials
from shipid.identification import OutputErrorSettings, Pipeline, refine
from shipid.identification.rudder import reconstruct_rudder
from shipid.ship import load_ship
from shipid.simulate import simulate


@cache
def trials():
    return tuple(independent_trials(load_ship("mariner"), 120.0))


def regress(used):
    return Pipeline("central4", "ols").fit(list(used), load_ship("mariner"))


def median_error(vector, ship):
    truth = ship.coefficient_vector()
    return float(np.median(np.abs(vector - truth) / np.abs(truth)))


def test_independent_trials_have_orders_off_the_sample_grid_and_are_not_shipids():
    ship = load_ship("mariner")
    orders = np.concatenate([reconstruct_rudder(t, ship.rudder).time for t in trials()])
    assert len(orders) > 6
    np.testing.assert_allclose(orders / ORDER_GRID, np.round(orders / ORDER_GRID), atol=1e-6)
    assert np.any(np.abs(orders / 0.5 - np.round(orders / 0.5)) > 0.1)
    turn = trials()[0]  # the same model: shipid's RK4 agrees, but not to rounding
    replay = simulate(ship, reconstruct_rudder(turn, ship.rudder), duration=120.0)
    difference = np.max(np.abs(replay.psi - turn.psi))
    assert 1e-12 < difference < 1e-5


def test_refinement_of_independent_clean_data_is_kept_and_improves_the_median():
    ship = load_ship("mariner")
    start = regress(trials())
    settings = OutputErrorSettings(max_evaluations=4, ml_iterations=1)
    refinement = refine(start, list(trials()), ship, regress=regress, settings=settings)
    assert refinement.accepted, refinement.message
    assert median_error(refinement.result.vector(), ship) < 0.5 * median_error(start.vector(), ship)

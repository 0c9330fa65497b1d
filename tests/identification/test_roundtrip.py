"""The round trip: simulate with the Mariner, identify, compare with the ship file."""

import numpy as np

from shipid.identification import fit_problem
from shipid.manoeuvres import paper_training_set
from shipid.simulate import simulate
from support import mariner, training_problem, training_trials


def test_svr_with_five_point_derivatives_recovers_every_coefficient():
    result = fit_problem(training_problem("central4"), mariner(), "svr", C=1e8, epsilon=0.0)
    errors = result.to_frame()["rel_error_pct"].abs()
    assert errors.max() < 0.5
    assert errors.median() < 0.005
    # and the identified model flies the training manoeuvres like the true one
    ship = mariner().with_coefficients(result.values)
    for true, again in zip(training_trials(), simulate(ship, paper_training_set()), strict=True):
        assert np.degrees(np.max(np.abs(true.psi - again.psi))) < 0.01


def test_euler_derivatives_reproduce_the_papers_parameter_drift():
    """Not a target: the paper's eq. (12) at 2 Hz, reported as it comes out."""
    result = fit_problem(training_problem("euler"), mariner(), "svr", C=1e8, epsilon=0.0)
    summary = result.summary()
    assert summary["median_error_pct"] > 1
    assert summary["worst_error_pct"] > 100

"""Leave-one-manoeuvre-out search over C and epsilon."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import build_problem, search_hyperparameters
from shipid.identification.fit import make_estimator
from shipid.identification.search import held_out_score
from shipid.terms import EQUATIONS
from support import mariner, short_problem, short_trials, training_problem, training_trials

C_GRID = (1e3, 1e8)
EPS_GRID = (0.0, 1e-6)


@pytest.fixture(scope="module")
def result():
    calls = []
    found = search_hyperparameters(
        short_problem(),
        C_grid=C_GRID,
        epsilon_grid=EPS_GRID,
        n_jobs=2,
        progress=lambda *state: calls.append(state),
    )
    return found, calls


def test_table_has_every_grid_point_and_the_best_is_its_minimum(result):
    found, calls = result
    table = found.table
    assert len(table) == len(EQUATIONS) * len(C_GRID) * len(EPS_GRID)
    assert list(table["equation"].unique()) == list(EQUATIONS)
    assert calls[-1] == (len(table), len(table)) and len(calls) == len(table)
    for eq in EQUATIONS:
        rows = table[table["equation"] == eq]
        best = rows.loc[rows["score"].idxmin()]
        assert found.best[eq] == {"C": best["C"], "epsilon": best["epsilon"]}
    assert found.C.keys() == found.epsilon.keys() == set(EQUATIONS)


def test_scores_are_held_out_errors_and_parallel_runs_agree(result):
    found, _ = result
    problem = short_problem()
    X, y = problem.features["N"], problem.targets["N"]
    folds = held_out_score("svr", 1e3, 1e-6, X, y, problem.trial_index)
    assert folds.shape == (len(short_trials()),)
    for trial in range(len(folds)):  # fold k holds out trial k, fitted on the others
        held = problem.trial_index == trial
        fitted = make_estimator("svr", 1e3, 1e-6).fit(X[~held], y[~held])
        residual = y[held] - fitted.predict(X[held])
        assert folds[trial] == pytest.approx(np.sqrt(np.mean(residual**2) / np.mean(y[held] ** 2)))
    row = found.table.query("equation == 'N' and C == 1e3 and epsilon == 1e-6").iloc[0]
    assert row["score"] == pytest.approx(folds.mean(), rel=1e-9)
    # a tube of 1e-6 (1 % of the targets) fits the held-out trials worse than none
    zero = found.table.query("equation == 'N' and C == 1e3 and epsilon == 0").iloc[0]
    assert zero["score"] < row["score"]
    assert np.all(found.table["score"] > 0)


def test_search_needs_two_trials_and_an_svr_method():
    with pytest.raises(InputError, match="at least two trials"):
        search_hyperparameters(build_problem(training_trials()[0], mariner()))
    with pytest.raises(InputError, match="not of 'ols'"):
        search_hyperparameters(training_problem(), method="ols")
    with pytest.raises(InputError, match="C must be a positive"):
        search_hyperparameters(training_problem(), C_grid=(0.0,))

"""Leave-one-manoeuvre-out search over C and epsilon."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.identification import build_problem, search_hyperparameters
from shipid.identification.fit import fit_equation, fit_equation_grid, make_estimator
from shipid.identification.search import fold_scores, leave_one_group_out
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
    tasks = len(EQUATIONS) * len(short_trials())  # one per (equation, held-out trial)
    assert calls == [(done, tasks) for done in range(1, tasks + 1)]
    for eq in EQUATIONS:
        rows = table[table["equation"] == eq]
        best = rows.loc[rows["score"].idxmin()]
        assert found.best[eq] == {"C": best["C"], "epsilon": best["epsilon"]}
    assert found.C.keys() == found.epsilon.keys() == set(EQUATIONS)


def test_scores_are_held_out_errors_and_parallel_runs_agree(result):
    found, _ = result
    problem = short_problem()
    X, y = problem.features["N"], problem.targets["N"]
    folds = [
        fold_scores("svr", [(1e3, 1e-6)], X[train], y[train], X[test], y[test])[0]
        for train, test in leave_one_group_out(problem.trial_index)
    ]
    assert len(folds) == len(short_trials())
    for trial in range(len(folds)):  # fold k holds out trial k, fitted on the others
        held = problem.trial_index == trial
        fitted = make_estimator("svr", 1e3, 1e-6).fit(X[~held], y[~held])
        residual = y[held] - fitted.predict(X[held])
        assert folds[trial] == pytest.approx(np.sqrt(np.mean(residual**2) / np.mean(y[held] ** 2)))
    folds = np.array(folds)
    row = found.table.query("equation == 'N' and C == 1e3 and epsilon == 1e-6").iloc[0]
    assert row["score"] == pytest.approx(folds.mean(), rel=1e-9)
    # a tube of 1e-6 (1 % of the targets) fits the held-out trials worse than none
    zero = found.table.query("equation == 'N' and C == 1e3 and epsilon == 0").iloc[0]
    assert zero["score"] < row["score"]
    assert np.all(found.table["score"] > 0)


def test_grid_fits_are_the_single_fits():
    """The batch of svr fits, as the search makes them, answers as each fit alone (the final
    fit of the search is a single fit): coefficients equal to the certified tolerance."""
    problem = short_problem()
    X, y = problem.features["Y"], problem.targets["Y"]
    points = [(C, eps) for C in C_GRID for eps in EPS_GRID]
    for (C, eps), fitted in zip(points, fit_equation_grid("svr", X, y, points), strict=True):
        single = fit_equation("svr", X, y, C, eps)
        scale = np.sqrt(np.mean(X * X, axis=0))
        np.testing.assert_allclose(
            fitted.coef * scale, single.coef * scale, atol=1e-6 * np.sqrt(np.mean(y * y))
        )


def test_search_needs_two_trials_and_an_svr_method():
    with pytest.raises(InputError, match="at least two trials"):
        search_hyperparameters(build_problem(training_trials()[0], mariner()))
    with pytest.raises(InputError, match="not of 'ols'"):
        search_hyperparameters(training_problem(), method="ols")
    with pytest.raises(InputError, match="C must be a positive"):
        search_hyperparameters(training_problem(), C_grid=(0.0,))

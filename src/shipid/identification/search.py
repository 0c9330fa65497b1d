"""Hyperparameter search for the SVR methods: a grid over (C, epsilon), per equation, scored by
leave-one-manoeuvre-out cross-validation.

For every equation and grid point the estimator is fitted on all trials but one and scored on
the held-out trial (:func:`leave_one_group_out` with the trial index as group).
The score is the held-out *target* prediction error, the root mean square of
``y - X w`` over the held-out rows divided by the root mean square of its targets (so that
manoeuvres of different severity weigh alike), averaged over the held-out trials; lower is
better.  One task per (equation, held-out trial) fits every grid point
(:func:`~shipid.identification.fit.fit_equation_grid`: for ``svr`` the whole grid is one batch of
:func:`~shipid.identification.svr_solver.solve_svr_batch`); the tasks run through a
:class:`~shipid.executor.Executor` (by default ``n_jobs`` local processes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.executor import Executor
from shipid.identification.fit import SVR_METHODS, check_settings, fit_equation_grid
from shipid.identification.regression import RegressionProblem
from shipid.terms import EQUATIONS

if TYPE_CHECKING:
    import pandas as pd

C_GRID: tuple[float, ...] = (1e3, 1e4, 1e5, 1e6, 1e7, 1e8)
"""The paper's range of C."""

EPSILON_GRID: tuple[float, ...] = (0.0, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6)
"""Zero and 1e-10 up: the primed targets are of order 1e-4."""


@dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search_hyperparameters`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (equation, C, epsilon): ``score`` (mean over folds) and ``score_std``.
    best : dict
        Per equation, ``{"C": ..., "epsilon": ...}`` of the lowest score.
    """

    table: pd.DataFrame
    best: dict[str, dict[str, float]]

    @property
    def C(self) -> dict[str, float]:
        """Best C per equation."""
        return {eq: params["C"] for eq, params in self.best.items()}

    @property
    def epsilon(self) -> dict[str, float]:
        """Best epsilon per equation."""
        return {eq: params["epsilon"] for eq, params in self.best.items()}


def leave_one_group_out(
    groups: NDArray[np.int64],
) -> list[tuple[NDArray[np.intp], NDArray[np.intp]]]:
    """``(train, test)`` row indices holding out each group in turn (in sorted group order),
    as ``sklearn.model_selection.LeaveOneGroupOut().split`` gives them."""
    return [
        (np.flatnonzero(groups != group), np.flatnonzero(groups == group))
        for group in np.unique(groups)
    ]


def fold_scores(
    method: str,
    points: Sequence[tuple[float, float]],
    X_train: NDArray[np.float64],
    y_train: NDArray[np.float64],
    X_test: NDArray[np.float64],
    y_test: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The normalised held-out RMS target error of the fit on ``(X_train, y_train)`` at each
    ``(C, epsilon)`` of ``points``, scored on ``(X_test, y_test)``: shape (len(points),)."""
    fits = fit_equation_grid(method, X_train, y_train, points)
    normal = np.mean(y_test**2)
    return np.array([np.sqrt(np.mean((y_test - f.predict(X_test)) ** 2) / normal) for f in fits])


def search_hyperparameters(
    problem: RegressionProblem,
    method: str = "svr",
    C_grid: Sequence[float] = C_GRID,
    epsilon_grid: Sequence[float] = EPSILON_GRID,
    n_jobs: int = 2,
    progress: Callable[[int, int], None] | None = None,
    executor: Executor | None = None,
) -> SearchResult:
    """Score every (C, epsilon) of the grids on every equation; pick the best per equation.

    Parameters
    ----------
    problem : RegressionProblem
        Needs at least two trials.
    method : {"svr", "svr-sklearn"}
    C_grid, epsilon_grid : sequence of float
        C > 0 and epsilon >= 0, user's units.
    n_jobs : int
        Local worker processes of the default executor.
    progress : callable, optional
        Called as ``progress(done, total)`` after each (equation, held-out trial) task.
    executor : Executor, optional
        Where the tasks run (default ``Executor(n_jobs)``).
    """
    import pandas as pd

    if method not in SVR_METHODS:
        raise InputError(
            f"the search tunes C and epsilon of {' or '.join(SVR_METHODS)}, not of {method!r}"
        )
    if len(problem.trial_names) < 2:
        raise InputError("leave-one-manoeuvre-out search needs at least two trials")
    if not C_grid or not epsilon_grid:
        raise InputError("the C and epsilon grids must not be empty")
    for C in C_grid:
        for epsilon in epsilon_grid:
            check_settings(method, C, epsilon)
    points = [(float(C), float(eps)) for C in C_grid for eps in epsilon_grid]
    by_fold = _fold_scores(method, problem, points, executor or Executor(n_jobs), progress)
    rows = [
        (eq, C, eps, float(by_fold[e, :, k].mean()), float(by_fold[e, :, k].std()))
        for e, eq in enumerate(EQUATIONS)
        for k, (C, eps) in enumerate(points)
    ]
    table = (
        pd.DataFrame(rows, columns=["equation", "C", "epsilon", "score", "score_std"])
        .sort_values(["equation", "C", "epsilon"], key=_equation_order)
        .reset_index(drop=True)
    )
    best = {}
    for eq in EQUATIONS:
        winner = table.loc[table[table["equation"] == eq]["score"].idxmin()]
        best[eq] = {"C": float(winner["C"]), "epsilon": float(winner["epsilon"])}
    return SearchResult(table, best)


def _fold_scores(
    method: str,
    problem: RegressionProblem,
    points: list[tuple[float, float]],
    executor: Executor,
    progress: Callable[[int, int], None] | None,
) -> NDArray[np.float64]:
    """:func:`fold_scores` of every (equation, held-out trial), one task each: shape
    (equations, folds, points)."""
    folds = leave_one_group_out(problem.trial_index)
    tasks = [
        (method, points, X[train], y[train], X[test], y[test])
        for X, y in ((problem.features[eq], problem.targets[eq]) for eq in EQUATIONS)
        for train, test in folds
    ]
    scores = np.empty((len(tasks), len(points)))
    for done, (index, fold) in enumerate(executor.run(fold_scores, tasks), start=1):
        scores[index] = fold
        if progress is not None:
            progress(done, len(tasks))
    return scores.reshape(len(EQUATIONS), len(folds), len(points))


def _equation_order(column: pd.Series) -> pd.Series:
    return column.map(EQUATIONS.index) if column.name == "equation" else column

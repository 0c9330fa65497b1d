"""Hyperparameter search for the SVR methods: a grid over (C, epsilon), per equation, scored by
leave-one-manoeuvre-out cross-validation.

For every equation and grid point the estimator is fitted on all trials but one and scored on
the held-out trial (:func:`leave_one_group_out` with the trial index as group).
The score is the held-out *target* prediction error, the root mean square of
``y - X w`` over the held-out rows divided by the root mean square of its targets (so that
manoeuvres of different severity weigh alike), averaged over the held-out trials; lower is
better.  Grid points run through a :class:`~shipid.executor.Executor` (by default ``n_jobs``
local processes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.executor import Executor
from shipid.identification.fit import SVR_METHODS, check_settings, fit_equation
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


def held_out_score(
    method: str,
    C: float,
    epsilon: float,
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    groups: NDArray[np.int64],
) -> NDArray[np.float64]:
    """Normalised held-out RMS target error of each leave-one-group-out fold, shape (folds,)."""
    scores = []
    for train, test in leave_one_group_out(groups):
        fitted = fit_equation(method, X[train], y[train], C, epsilon)
        residual = y[test] - fitted.predict(X[test])
        scores.append(np.sqrt(np.mean(residual**2) / np.mean(y[test] ** 2)))
    return np.array(scores)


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
        Called as ``progress(done, total)`` after each grid point.
    executor : Executor, optional
        Where the grid points run (default ``Executor(n_jobs)``).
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
    points = [
        (eq, float(C), float(eps)) for eq in EQUATIONS for C in C_grid for eps in epsilon_grid
    ]
    tasks = [
        (method, eq, C, eps, problem.features[eq], problem.targets[eq], problem.trial_index)
        for eq, C, eps in points
    ]
    rows = []
    for done, (_, row) in enumerate((executor or Executor(n_jobs)).run(_scored, tasks), start=1):
        rows.append(row)
        if progress is not None:
            progress(done, len(points))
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


def _scored(
    method: str,
    equation: str,
    C: float,
    epsilon: float,
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    groups: NDArray[np.int64],
) -> tuple[str, float, float, float, float]:
    scores = held_out_score(method, C, epsilon, X, y, groups)
    return equation, C, epsilon, float(scores.mean()), float(scores.std())


def _equation_order(column: pd.Series) -> pd.Series:
    return column.map(EQUATIONS.index) if column.name == "equation" else column

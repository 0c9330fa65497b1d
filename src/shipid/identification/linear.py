"""The identification's linear fits in numpy (and scipy) alone, without scikit-learn.

Each ``fit_*`` function takes ``X`` (shape (n, p)) and ``y`` (shape (n,)) as float arrays and
returns a :class:`LinearFit`.  The scikit-learn estimators of
:mod:`shipid.identification.estimators` validate their input and call these functions, and the
identification (:func:`shipid.identification.fit.fit_problem`) calls them directly, so that its
default methods do not import scikit-learn (about 2 s).  See the estimators' module docstring
for how the standardisation interacts with C and epsilon.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError, non_negative, positive
from shipid.identification.svr_solver import SVRSolution, solve_svr_batch


@dataclass(frozen=True)
class LinearFit:
    """A fitted ``y = X coef + intercept``.

    Attributes
    ----------
    coef : ndarray, shape (p,)
    intercept : float
        0.0 without one.
    info : dict
        Solver facts for the diagnostics (``fit_time_s`` always).
    """

    coef: NDArray[np.float64]
    intercept: float
    info: dict[str, Any]

    def predict(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """``X @ coef + intercept``, shape (n,)."""
        return X @ self.coef + self.intercept


def standardise(
    X: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """Divide each column and the target by its root mean square (zero ones by 1).

    Returns
    -------
    X_scaled : ndarray, shape (n, p)
    y_scaled : ndarray, shape (n,)
    column_scale : ndarray, shape (p,)
    target_scale : float
        ``X = X_scaled * column_scale`` and ``y = y_scaled * target_scale``.
    """
    column_scale = np.sqrt(np.mean(X * X, axis=0))
    column_scale = np.where(column_scale > 0, column_scale, 1.0)
    target_scale = float(np.sqrt(np.mean(y * y))) or 1.0
    return X / column_scale, y / target_scale, column_scale, target_scale


def svr_objective(
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    coef: NDArray[np.float64],
    intercept: float,
    C: float,
    epsilon: float,
) -> float:
    """The objective of eq. (20), ``1/2 ||w||^2 + C sum max(0, |y_i - x_i w - b| - epsilon)``."""
    residual = y - X @ coef - intercept
    return float(0.5 * coef @ coef + C * np.maximum(np.abs(residual) - epsilon, 0.0).sum())


def fit_svr(
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    C: float = 1.0,
    epsilon: float = 0.0,
    fit_intercept: bool = True,
    tol: float = 1e-8,
    max_iter: int = 100,
    warning: type[Warning] = RuntimeWarning,
) -> LinearFit:
    """Exact linear epsilon-SVR, eq. (20) in the user's units (C > 0; epsilon >= 0 in the units
    of y), by :func:`~shipid.identification.svr_solver.solve_svr` on the standardised problem.

    ``info`` holds ``objective`` (eq. 20 at the solution), ``duality_gap`` (its certified bound
    on the distance to the optimum), ``n_iter`` and ``converged``; a fit that did not reach
    ``tol`` (relative gap) within ``max_iter`` iterations warns with category ``warning``.
    """
    return fit_svr_grid(X, y, [(C, epsilon)], fit_intercept, tol, max_iter, warning)[0]


def fit_svr_grid(
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    points: Sequence[tuple[float, float]],
    fit_intercept: bool = True,
    tol: float = 1e-8,
    max_iter: int = 100,
    warning: type[Warning] = RuntimeWarning,
) -> list[LinearFit]:
    """:func:`fit_svr` of the same ``X``, ``y`` at every ``(C, epsilon)`` of ``points``, the
    standardised problems solved together by
    :func:`~shipid.identification.svr_solver.solve_svr_batch`; one fit per point, in order
    (their ``fit_time_s`` is the time of the whole batch)."""
    if not points:
        raise InputError("fit_svr_grid: no (C, epsilon) points given")
    for C, epsilon in points:
        positive(C, "C")
        non_negative(epsilon, "epsilon")
    started = time.perf_counter()
    Xs, ys, column_scale, target_scale = standardise(X, y)
    Cs, epsilons = (np.array(values, dtype=np.float64) for values in zip(*points, strict=True))
    weights = target_scale / (Cs[:, None] * column_scale**2)
    if fit_intercept:
        Xs = np.column_stack([Xs, np.ones(len(ys))])
        weights = np.column_stack([weights, np.zeros(len(Cs))])
    solutions = solve_svr_batch(Xs, ys, weights, epsilons / target_scale, tol, max_iter)
    elapsed = time.perf_counter() - started
    fits = []  # a loop, not a comprehension: the warnings' stacklevel counts frames
    for C, solution in zip(Cs, solutions, strict=True):
        fits.append(
            _user_units(solution, C, column_scale, target_scale, fit_intercept, elapsed, warning)
        )
    return fits


def _user_units(
    solution: SVRSolution,
    C: float,
    column_scale: NDArray[np.float64],
    target_scale: float,
    fit_intercept: bool,
    elapsed: float,
    warning: type[Warning],
) -> LinearFit:
    """The fit of one standardised solution in the user's units (warning if not converged)."""
    if not solution.converged:
        warnings.warn(
            f"LinearEpsilonSVR stopped after {solution.iterations} iterations with a "
            f"relative optimality gap of {solution.gap / max(solution.primal, 1e-300):.2g}",
            warning,
            stacklevel=5,  # the caller of fit_svr
        )
    z = solution.z * target_scale
    return LinearFit(
        coef=z[: len(column_scale)] / column_scale,
        intercept=float(z[-1]) if fit_intercept else 0.0,
        info={
            "objective": C * target_scale * solution.primal,
            "duality_gap": C * target_scale * solution.gap,
            "n_iter": solution.iterations,
            "converged": solution.converged,
            "fit_time_s": elapsed,
        },
    )


def fit_least_squares(
    X: NDArray[np.float64], y: NDArray[np.float64], fit_intercept: bool = True
) -> LinearFit:
    """Ordinary least squares by ``numpy.linalg.lstsq`` (SVD); ``info["rank"]`` of the design."""
    started = time.perf_counter()
    design = np.column_stack([X, np.ones(len(y))]) if fit_intercept else X
    solution, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    return LinearFit(
        coef=np.asarray(solution[: X.shape[1]], dtype=np.float64),
        intercept=float(solution[-1]) if fit_intercept else 0.0,
        info={"rank": int(rank), "fit_time_s": time.perf_counter() - started},
    )


def fit_least_absolute_deviation(
    X: NDArray[np.float64], y: NDArray[np.float64], fit_intercept: bool = True
) -> LinearFit:
    """Least absolute deviations, ``min sum |y_i - x_i w - b|``: eq. (20) with epsilon = 0 and
    C -> infinity.

    Solved as the dual linear program ``max y'beta`` subject to ``X'beta = 0`` (and
    ``1'beta = 0`` with an intercept), ``-1 <= beta_i <= 1``, by HiGHS's dual simplex
    (``scipy.optimize.linprog``) on standardised data; the weights are the equality rows'
    multipliers.  ``info`` holds the ``objective`` (user's units) and ``n_iter``.
    """
    from scipy.optimize import linprog

    started = time.perf_counter()
    Xs, ys, column_scale, target_scale = standardise(X, y)
    if fit_intercept:
        Xs = np.column_stack([Xs, np.ones(len(ys))])
    result = linprog(-ys, A_eq=Xs.T, b_eq=np.zeros(Xs.shape[1]), bounds=(-1, 1), method="highs-ds")
    if result.status != 0:
        raise RuntimeError(f"HiGHS failed on the least-absolute-deviation LP: {result.message}")
    z = -result.eqlin.marginals
    p = X.shape[1]
    coef = z[:p] * target_scale / column_scale
    intercept = float(z[p] * target_scale) if fit_intercept else 0.0
    return LinearFit(
        coef=coef,
        intercept=intercept,
        info={
            "objective": float(np.abs(y - X @ coef - intercept).sum()),
            "n_iter": int(result.nit),
            "fit_time_s": time.perf_counter() - started,
        },
    )

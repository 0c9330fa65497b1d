"""The optimiser loop: a least-squares output-error fit, with maximum-likelihood noise weights.

:func:`fit_output_error` minimises the weighted residuals of an
:class:`~shipid.identification.output_error.problem.OutputErrorProblem` over the coefficients
(or the free parameters ``z`` of tied coefficients ``basis @ z``) and the segment initial
states, with :func:`scipy.optimize.least_squares` (trust region reflective, ``x_scale`` the
coefficient magnitudes and the channel noise levels, the exact Jacobian of the problem).

With ``covariance = "ml"`` (Maine & Iliff's output-error method) the weights are iterated: the
first come from the *start* model's residuals after fitting the segment initial states alone;
then the fit runs with the weights fixed, the per-trial, per-channel variances are re-estimated
from its residuals (:func:`.noise.ml_sigma`), and it is rerun from where it stopped, until no
sigma changes by more than ``ml_tolerance`` or after ``ml_iterations`` fits.  A clean but
slightly mismatched record is so weighted by its actual mismatch, not as infinitely precise.

A trial step whose simulation diverges is rejected and the trust region shrunk (its residuals
are reported non-finite to the optimiser); only a diverging start is an error.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import OptimizeResult, least_squares
from threadpoolctl import threadpool_limits

from shipid.errors import InputError
from shipid.identification.output_error.noise import ml_sigma
from shipid.identification.output_error.problem import N_FREE_STATES, Diverged, OutputErrorProblem

_COEFFICIENT_FLOOR = 1e-6  # smallest x_scale of a coefficient (nondimensional)


@dataclass(frozen=True)
class OutputErrorFit:
    """The result of one output-error least-squares fit.

    Attributes
    ----------
    coefficients : ndarray, shape (n_coefficients,)
    basis : ndarray, shape (n_coefficients, p)
        The fitted coefficients are ``basis @ z`` for ``p`` free parameters ``z`` (the
        identity unless coefficients are tied, see :func:`fit_output_error`).
    states : ndarray, shape (n_segments, 6)
        Fitted segment initial states ``[du, v, r, x, y, psi]`` (SI units).
    residuals : ndarray, shape (m,)
        Weighted residuals at the solution (dimensionless), weighted by ``sigma``.
    jacobian : ndarray, shape (m, p + 6 n_segments)
        d residuals / d ``[z, states]`` at the solution.
    cost : float
        Half the sum of squared residuals.
    n_evaluations : int
        Residual evaluations of the optimiser, over all its fits.
    status : str
        The optimiser's message (and whether the time budget stopped it).
    names : tuple of str
        The coefficient names (the ship's model), in vector order.
    sigma : ndarray, shape (n_trials, 6)
        The noise levels (SI units) of each trial and channel that weighted the residuals.
    mse : ndarray, shape (n_trials, 6)
        Mean squared measurement residual of each trial and channel at the solution (SI).
    n_fits : int
        Least-squares fits run (more than one when the weights were re-estimated).
    budget_spent : bool
        Whether the time budget stopped the fit before it converged.
    """

    coefficients: NDArray[np.float64]
    basis: NDArray[np.float64]
    states: NDArray[np.float64]
    residuals: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    cost: float
    n_evaluations: int
    status: str
    names: tuple[str, ...]
    sigma: NDArray[np.float64]
    mse: NDArray[np.float64]
    n_fits: int = 1
    budget_spent: bool = False


class _Objective:
    """Residuals and Jacobian of an :class:`OutputErrorProblem` in the unknowns
    ``[z, states]``, the coefficients being ``basis @ z``; without a basis the coefficients
    stay at ``base`` and only the states are unknown.

    A simulation that diverges at the first point raises :class:`Diverged`; later (a trial
    step of the optimiser) it gives non-finite residuals, which the optimiser rejects.  Past
    the ``deadline`` (:func:`time.monotonic`), an evaluation raises :class:`_Spent` once the
    optimiser has accepted a point (:attr:`accepted`: the point, its residuals, Jacobian).
    """

    def __init__(
        self,
        problem: OutputErrorProblem,
        base: NDArray[np.float64],
        basis: NDArray[np.float64] | None,
        deadline: float | None = None,
    ) -> None:
        self.problem = problem
        self.base = base
        self.basis = basis
        self.deadline = deadline
        self.n_coef = 0 if basis is None else basis.shape[1]
        self.size = 0  # residuals of a successful evaluation (0: none yet)
        self.evaluations = 0
        self.last = np.empty(0)
        self.last_residuals = np.empty(0)
        self.accepted: tuple[NDArray, NDArray, NDArray] | None = None

    def split(self, theta: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        coefficients = self.base if self.basis is None else self.basis @ theta[: self.n_coef]
        states = theta[self.n_coef :].reshape(self.problem.n_segments, N_FREE_STATES)
        return coefficients, states

    def residuals(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        spent = self.deadline is not None and time.monotonic() > self.deadline
        if spent and self.accepted is not None:
            raise _Spent
        self.evaluations += 1
        self.last = theta
        coefficients, states = self.split(theta)
        try:
            simulated = self.problem.simulate_sets(coefficients[None], states[None])
        except Diverged:
            if not self.size:
                raise
            return np.full(self.size, np.nan)
        found = self.problem.residuals(simulated[0], states)
        self.size = len(found)
        self.last_residuals = found
        return found

    def jacobian(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact (the discrete model's forward sensitivities), every segment in one pass.
        The optimiser asks for it at each accepted point, just after its residuals."""
        coefficients, states = self.split(theta)
        _, sens = self.problem.sensitivities(coefficients, states, self.basis is None)
        jac = self.problem.residual_jacobian(sens, self.basis)
        self.accepted = (np.array(theta), self.last_residuals, jac)
        return jac


class _Spent(Exception):
    """The time budget of a fit ran out."""


def fit_output_error(
    start: NDArray[np.float64],
    problem: OutputErrorProblem,
    *,
    free_coefficients: bool = True,
    basis: NDArray[np.float64] | None = None,
    deadline: float | None = None,
) -> OutputErrorFit:
    """Least-squares output-error fit of the coefficients (and segment states) from ``start``.

    Parameters
    ----------
    start : ndarray, shape (n_coefficients,)
        Initial coefficients (kept fixed when ``free_coefficients`` is false).
    problem : OutputErrorProblem
        Its settings give the evaluations per fit and the covariance mode (see the module).
    free_coefficients : bool
        False fits the segment initial states only (held-out scoring).
    basis : ndarray, shape (n_coefficients, p), optional
        Fit coefficients of the form ``basis @ z`` only (tied coefficients, e.g.
        :meth:`shipid.identification.remedies.Structured.basis`), starting from the
        least-squares projection of ``start``; default all free.
    deadline : float, optional
        :func:`time.monotonic` time at which the optimiser stops at its best point so far.

    Raises
    ------
    InputError
        If the simulation diverges at the start; the message names the segment's trial and
        the coefficients that moved most from ``start``.
    """
    start = np.asarray(start, float)
    basis = _checked_basis(basis, len(start)) if free_coefficients else None
    z0 = (
        np.empty(0)
        if basis is None
        else np.asarray(np.linalg.lstsq(basis, start, rcond=None)[0], float)
    )
    states = problem.measured_states().ravel()
    settings = problem.settings
    fits: list[tuple[OutputErrorProblem, Any, bool]] = []
    # one BLAS thread: the SVDs of the tall Jacobian run ~40x slower with oversubscribed
    # threads here, and a single thread keeps the result bit-for-bit reproducible
    with threadpool_limits(limits=1, user_api="blas"):
        rounds = 1
        if settings.covariance == "ml" and not problem.fixed.all():
            found, spent = _fit_once(start, problem, None, states, z0, deadline)
            fits.append((problem, found, spent))
            problem = _reweighted(problem, found.fun)
            states, rounds = found.x, settings.ml_iterations
        theta = np.concatenate([z0, states])
        for k in range(rounds):
            found, spent = _fit_once(start, problem, basis, theta, z0, deadline)
            fits.append((problem, found, spent))
            theta = found.x
            if spent or k == rounds - 1:
                break
            following = _reweighted(problem, found.fun)
            change = np.max(np.abs(following.sigma / problem.sigma - 1.0))
            if change <= settings.ml_tolerance:
                break
            problem = following
    return _result(start, basis, fits)


def _reweighted(problem: OutputErrorProblem, residuals: NDArray[np.float64]) -> Any:
    """``problem`` weighted by the maximum-likelihood levels of the residuals of a fit."""
    mse = problem.channel_mse(residuals)
    return problem.with_sigma(ml_sigma(mse, problem.sigma, problem.fixed, problem.floor))


def _fit_once(
    start: NDArray[np.float64],
    problem: OutputErrorProblem,
    basis: NDArray[np.float64] | None,
    theta0: NDArray[np.float64],
    z0: NDArray[np.float64],
    deadline: float | None,
) -> tuple[Any, bool]:
    """One least-squares fit from ``theta0`` (``[z, states]``, or the states alone without a
    basis) with the problem's weights fixed; the result and whether the deadline stopped it."""
    objective = _Objective(problem, start, basis, deadline)
    coef_scale = np.maximum(np.abs(z0), _COEFFICIENT_FLOOR) if basis is not None else z0[:0]
    scale = np.concatenate([coef_scale, problem.state_scale().ravel()])
    try:
        found = least_squares(
            objective.residuals,
            theta0,
            jac=objective.jacobian,
            method="trf",
            x_scale=scale,
            ftol=1e-12,
            xtol=1e-12,
            gtol=1e-12,
            max_nfev=problem.settings.max_evaluations,
        )
    except Diverged as error:
        moved = objective.split(objective.last)[0]
        names = problem.ship.model.coefficient_names
        raise InputError(f"{error}; {_most_changed(start, moved, names)}") from None
    except _Spent:
        assert objective.accepted is not None
        x, fun, jac = objective.accepted
        cost = 0.5 * float(fun @ fun)
        message = "stopped at the best point so far"
        found = OptimizeResult(
            x=x, fun=fun, jac=jac, cost=cost, nfev=objective.evaluations, message=message
        )
        return found, True
    return found, False


def _result(
    start: NDArray[np.float64],
    basis: NDArray[np.float64] | None,
    fits: list[tuple[OutputErrorProblem, Any, bool]],
) -> OutputErrorFit:
    problem, found, spent = fits[-1]
    objective = _Objective(problem, start, basis)
    coefficients, states = objective.split(found.x)
    status = str(found.message) + ("; time budget spent" if spent else "")
    return OutputErrorFit(
        coefficients=np.array(coefficients),
        basis=np.eye(len(start), 0) if basis is None else basis,
        states=states,
        residuals=found.fun,
        jacobian=found.jac,
        cost=float(found.cost),
        n_evaluations=sum(int(f.nfev) for _, f, _ in fits),
        status=status,
        names=problem.ship.model.coefficient_names,
        sigma=problem.sigma,
        mse=problem.channel_mse(found.fun),
        n_fits=len(fits),
        budget_spent=spent,
    )


def _checked_basis(basis: NDArray[np.float64] | None, n: int) -> NDArray[np.float64]:
    """``basis`` as a float array of shape (n, p), the identity (all free) when None."""
    if basis is None:
        return np.eye(n)
    basis = np.asarray(basis, float)
    if basis.ndim != 2 or basis.shape[0] != n:
        raise InputError(f"coefficient basis must have shape ({n}, p), got {basis.shape}")
    return basis


def _most_changed(
    start: NDArray[np.float64], moved: NDArray[np.float64], names: Sequence[str], count: int = 3
) -> str:
    change = np.abs(moved - start) / np.maximum(np.abs(start), _COEFFICIENT_FLOOR)
    order = np.argsort(-change, kind="stable")[:count]
    listed = ", ".join(f"{names[i]} ({100 * change[i]:.3g} %)" for i in order)
    return f"coefficients most changed from the start: {listed}"

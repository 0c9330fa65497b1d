"""The optimiser loop: a least-squares output-error fit, with maximum-likelihood noise weights.

:func:`fit_output_error` minimises the weighted residuals of an
:class:`~shipid.identification.output_error.problem.OutputErrorProblem` over the coefficients
(or the free parameters ``z`` of tied coefficients ``basis @ z``) and the segment initial
states, with the block Levenberg-Marquardt of :mod:`.solver` (the segment states eliminated
per block, the unknowns scaled by the coefficient magnitudes and the channel noise levels,
the exact Jacobian of the problem).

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

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.blas import one_blas_thread
from shipid.identification.output_error.noise import ml_sigma
from shipid.identification.output_error.problem import N_FREE_STATES, Diverged, OutputErrorProblem
from shipid.identification.output_error.solver import BlockJacobian, Solution, levenberg_marquardt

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
    blocks : BlockJacobian
        d residuals / d ``[z, states]`` at the solution, in block form (:attr:`jacobian`:
        dense, shape (m, p + 6 n_segments)).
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
    blocks: BlockJacobian
    cost: float
    n_evaluations: int
    status: str
    names: tuple[str, ...]
    sigma: NDArray[np.float64]
    mse: NDArray[np.float64]
    n_fits: int = 1
    budget_spent: bool = False

    @property
    def jacobian(self) -> NDArray[np.float64]:
        """d residuals / d ``[z, states]`` at the solution, dense, shape (m, p + 6 n_segments)."""
        return self.blocks.dense()


class _Objective:
    """Residuals and Jacobian of an :class:`OutputErrorProblem` in the unknowns
    ``[z, states]``, the coefficients being ``basis @ z``; without a basis the coefficients
    stay at ``base`` and only the states are unknown.

    A simulation that diverges at the first point raises :class:`Diverged`; later (a trial
    step of the optimiser) it gives non-finite residuals, which the optimiser rejects.  The
    sensitivities of the last Jacobian are kept (:attr:`known`, with its point): they do not
    depend on the weights, so a reweighted problem starts from them (``known``).
    """

    def __init__(
        self,
        problem: OutputErrorProblem,
        base: NDArray[np.float64],
        basis: NDArray[np.float64] | None,
        known: tuple[NDArray, NDArray] | None = None,
    ) -> None:
        self.problem = problem
        self.base = base
        self.basis = basis
        self.n_coef = 0 if basis is None else basis.shape[1]
        self.size = 0  # residuals of a successful evaluation (0: none yet)
        self.last = np.empty(0)
        self.known = known

    def split(self, theta: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        coefficients = self.base if self.basis is None else self.basis @ theta[: self.n_coef]
        states = theta[self.n_coef :].reshape(self.problem.n_segments, N_FREE_STATES)
        return coefficients, states

    def residuals(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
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
        return found

    def blocks(self, theta: NDArray[np.float64]) -> BlockJacobian:
        """Exact (the discrete model's forward sensitivities), every segment in one pass."""
        if self.known is not None and np.array_equal(self.known[0], theta):
            sens = self.known[1]
        else:
            coefficients, states = self.split(theta)
            sens = self.problem.sensitivities(coefficients, states, self.basis is None)[1]
            self.known = (np.array(theta), sens)
        return self.problem.residual_jacobian(sens, self.basis)

    def jacobian(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`blocks` as a dense array, shape (m, len(theta))."""
        return self.blocks(theta).dense()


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
    fits: list[tuple[OutputErrorProblem, Solution]] = []
    # one BLAS thread: the small dense solves gain nothing from threads, and a single thread
    # keeps the result bit-for-bit reproducible
    with one_blas_thread():
        rounds = 1
        if settings.covariance == "ml" and not problem.fixed.all():
            found = _fit_once(start, _Objective(problem, start, None), states, z0, deadline)
            fits.append((problem, found))
            problem = _reweighted(problem, found.fun)
            states, rounds = found.x, settings.ml_iterations
        theta = np.concatenate([z0, states])
        known = None
        for k in range(rounds):
            objective = _Objective(problem, start, basis, known)
            found = _fit_once(start, objective, theta, z0, deadline)
            fits.append((problem, found))
            theta, known = found.x, objective.known
            if found.spent or k == rounds - 1:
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
    objective: _Objective,
    theta0: NDArray[np.float64],
    z0: NDArray[np.float64],
    deadline: float | None,
) -> Solution:
    """One least-squares fit from ``theta0`` (``[z, states]``, or the states alone without a
    basis) with the problem's weights fixed."""
    problem = objective.problem
    coef_scale = np.maximum(np.abs(z0), _COEFFICIENT_FLOOR) if objective.n_coef else z0[:0]
    scale = np.concatenate([coef_scale, problem.state_scale().ravel()])
    try:
        return levenberg_marquardt(
            objective.residuals,
            objective.blocks,
            theta0,
            scale,
            max_nfev=problem.settings.max_evaluations,
            deadline=deadline,
        )
    except Diverged as error:
        moved = objective.split(objective.last)[0]
        names = problem.ship.model.coefficient_names
        raise InputError(f"{error}; {_most_changed(start, moved, names)}") from None


def _result(
    start: NDArray[np.float64],
    basis: NDArray[np.float64] | None,
    fits: list[tuple[OutputErrorProblem, Solution]],
) -> OutputErrorFit:
    problem, found = fits[-1]
    coefficients, states = _Objective(problem, start, basis).split(found.x)
    return OutputErrorFit(
        coefficients=np.array(coefficients),
        basis=np.eye(len(start), 0) if basis is None else basis,
        states=states,
        residuals=found.fun,
        blocks=found.jac,
        cost=found.cost,
        n_evaluations=sum(f.nfev for _, f in fits),
        status=found.message + ("; time budget spent" if found.spent else ""),
        names=problem.ship.model.coefficient_names,
        sigma=problem.sigma,
        mse=problem.channel_mse(found.fun),
        n_fits=len(fits),
        budget_spent=found.spent,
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

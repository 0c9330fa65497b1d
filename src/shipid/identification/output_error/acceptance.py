"""Leave-one-trial-out acceptance: a refinement is kept only if it predicts unseen trials better.

:func:`refine` fits all trials from the start, then, for each trial, refits without it (from the
regression rerun without it, when given) and scores the held-out trial with the fold's start
and with the fold's refit (:func:`held_out_cost`); the refined estimate is kept only if the
summed score of the refits is lower.  Otherwise the start is returned, flagged.

The score of a held-out trial with coefficients fixed is its best mismatch over its segment
initial states.  With the maximum-likelihood weighting (``covariance = "ml"``) it is the
trial's Gaussian negative log-likelihood at its own maximum-likelihood variances,
``sum over channels n/2 ln(mean squared residual)`` (channels of given noise: the weighted
sum of squares): each side is weighted by its own residuals, so the comparison does not
depend on a noise level estimated once for both, and a ratio of mismatches counts the same
on every channel and trial whatever their units (halving every residual of a channel gains
``n ln 2`` on any trial).  With ``"fixed"`` weights it is half the weighted sum of squares.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.output_error.fit import OutputErrorFit, fit_output_error
from shipid.identification.output_error.noise import negative_log_likelihood
from shipid.identification.output_error.problem import OutputErrorProblem
from shipid.identification.output_error.settings import DEFAULTS, OutputErrorSettings
from shipid.identification.results import IdentifiedCoefficients, RefinementSummary
from shipid.ship import Ship
from shipid.trial import Trial


@dataclass(frozen=True)
class Refinement:
    """What :func:`refine` returns.

    Attributes
    ----------
    result : IdentifiedCoefficients
        The refined estimate if accepted, else the start; its ``refinement`` tells.
    accepted : bool
    message : str
        Why the refinement was kept or rejected (and whether the time budget ran out).
    fit : OutputErrorFit
        The fit on all trials (for :mod:`shipid.identification.uncertainty`).
    held_out : dict
        Per trial (``"index:name"``), the held-out score of the start and of the refit
        without that trial.
    """

    result: IdentifiedCoefficients
    accepted: bool
    message: str
    fit: OutputErrorFit
    held_out: dict[str, dict[str, float]]


def held_out_cost(
    coefficients: NDArray[np.float64],
    trial: Trial,
    ship: Ship,
    *,
    settings: OutputErrorSettings = DEFAULTS,
    deadline: float | None = None,
) -> float:
    """Score of ``trial`` predicted with fixed ``coefficients`` (shape (n_coefficients,)), its
    segment initial states fitted (until ``deadline``, :func:`time.monotonic`, if given): the
    negative log-likelihood (``"ml"``) or half the weighted sum of squares (``"fixed"``); see
    the module docstring."""
    problem = OutputErrorProblem([trial], ship, settings)
    fit = fit_output_error(coefficients, problem, free_coefficients=False, deadline=deadline)
    if settings.covariance == "fixed":
        return fit.cost
    return negative_log_likelihood(
        fit.mse, problem.counts(), fit.sigma, problem.fixed, problem.floor
    )


def refine(
    start: IdentifiedCoefficients,
    trials: Sequence[Trial],
    ship: Ship,
    *,
    regress: Callable[[list[Trial]], IdentifiedCoefficients] | None = None,
    basis: NDArray[np.float64] | None = None,
    settings: OutputErrorSettings = DEFAULTS,
    progress: Callable[[int, int], Any] | None = None,
) -> Refinement:
    """Refine ``start`` by output error on ``trials``; keep it only if it predicts better.

    Parameters
    ----------
    start : IdentifiedCoefficients
        The regression estimate to start from (and to fall back to).
    trials : sequence of Trial
        At least two, for the leave-one-trial-out check.
    ship : Ship
        Masses, rudder, and the reference for the result's errors.
    regress : callable(trials) -> IdentifiedCoefficients, optional
        The regression that produced ``start``, rerun without each held-out trial so that
        both sides of the comparison have not seen it.  Without it every fold starts from
        ``start`` itself, which has seen the held-out trial: a conservative check.
    basis : ndarray, shape (n_coefficients, p), optional
        Refine only coefficients of the form ``basis @ z`` (see :func:`fit_output_error`):
        pass the structured remedy's basis to keep its ties.
    settings : OutputErrorSettings
        Segments, weighting, evaluations and time budget: each of the ``n_trials + 1`` fits
        may use the time left over the fits left.  The held-out scores are not limited: a
        score cut short would make the comparison unfair.
    progress : callable(done, total), optional
        Called after each of the ``n_trials + 1`` fits.

    Raises
    ------
    InputError
        Fewer than two trials, or a simulation diverging at a fit's start (naming the trial
        and coefficients).
    """
    trials = list(trials)
    if len(trials) < 2:
        raise InputError("refinement needs at least two trials (it is validated leave-one-out)")
    total = len(trials) + 1
    budget = _Budget(settings.time_budget, total)

    def fit(vector: NDArray[np.float64], used: list[Trial]) -> OutputErrorFit:
        problem = OutputErrorProblem(used, ship, settings)
        return fit_output_error(vector, problem, basis=basis, deadline=budget.deadline())

    def score(vector: NDArray[np.float64], trial: Trial) -> float:
        return held_out_cost(vector, trial, ship, settings=settings)

    full = fit(start.vector(), trials)
    stopped = int(full.budget_spent)
    if progress:
        progress(1, total)
    held_out = {}
    for i, trial in enumerate(trials):
        rest = trials[:i] + trials[i + 1 :]
        fold_start = (regress(rest) if regress else start).vector()
        fold = fit(fold_start, rest)
        stopped += int(fold.budget_spent)
        held_out[f"{i}:{trial.name}"] = {
            "start": score(fold_start, trial),
            "refined": score(fold.coefficients, trial),
        }
        if progress:
            progress(i + 2, total)
    spent = (
        f"; time budget of {settings.time_budget:g} s spent: {stopped} of {total} fits stopped "
        "before converging"
        if stopped
        else ""
    )
    return _decide(start, full, held_out, settings, spent)


class _Budget:
    """Deadlines (:func:`time.monotonic`) of ``operations`` successive operations sharing
    ``seconds`` (None: no limit): each may use the time left over the operations left."""

    def __init__(self, seconds: float | None, operations: int) -> None:
        self.end = None if seconds is None else time.monotonic() + seconds
        self.left = operations

    def deadline(self) -> float | None:
        if self.end is None:
            return None
        now = time.monotonic()
        share = max(self.end - now, 0.0) / max(self.left, 1)
        self.left -= 1
        return now + share


def _decide(
    start: IdentifiedCoefficients,
    fit: OutputErrorFit,
    held_out: dict[str, dict[str, float]],
    settings: OutputErrorSettings,
    budget: str,
) -> Refinement:
    before = sum(v["start"] for v in held_out.values())
    after = sum(v["refined"] for v in held_out.values())
    accepted = after < before
    verdict = "kept" if accepted else "rejected, keeping the start"
    what = "negative log-likelihood" if settings.covariance == "ml" else "cost"
    message = (
        f"refinement {verdict}: leave-one-trial-out held-out {what} {after:.6g} "
        f"against {before:.6g} for the start{budget}"
    )
    summary = RefinementSummary(
        accepted=accepted,
        message=message,
        segment_s=settings.segment,
        covariance=settings.covariance,
        cost=fit.cost,
        evaluations=fit.n_evaluations,
        fits=fit.n_fits,
        status=fit.status,
        budget_spent=bool(budget),
        held_out=held_out,
        start_summary=start.summary(),
    )
    if accepted:
        values = dict(zip(fit.names, map(float, fit.coefficients), strict=True))
        result_settings = {
            **start.settings,
            "start_method": start.method,
            "segment_s": settings.segment,
        }
        result = replace(
            start,
            values=values,
            method=f"{start.method}+output-error",
            settings=result_settings,
            refinement=summary,
        )
    else:
        result = replace(start, refinement=summary)
    return Refinement(result, accepted, message, fit, held_out)

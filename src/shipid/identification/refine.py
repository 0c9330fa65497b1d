"""Output-error refinement: coefficients that make simulated trajectories match the measured ones.

Starting from a regression estimate, :func:`refine` minimises the weighted mismatch between
measured and simulated ``x, y, psi, u, v, r`` of all trials together.

Design
------
* **Input.** Each trial is replayed with its commanded rudder reconstructed between samples
  (:func:`shipid.identification.rudder.reconstruct_rudder`), so the fit does not chase an
  interpolated input.
* **Multiple shooting.** Each trial is cut into segments of about ``segment`` seconds.  Every
  segment is simulated from its own initial state ``[du, v, r, x, y, psi]``, an extra unknown
  (started at the measured sample; the rudder angle comes from the reconstructed actuator),
  so a long trial cannot drift away from its record.  The end state of each segment minus the
  next segment's initial state is a residual too, weighted ``continuity`` (1000) times a
  measurement: a stiff penalty, so the fit keeps the information of the whole trajectory
  (with weight 1 the segments could absorb a heading error of one noise sigma at every
  boundary; on one 1 % noise record that doubled the heading error of a held-out 800 s turn).
* **Weighting.** Each channel's residual is divided by its noise standard deviation, given or
  estimated per trial from the residual of a Savitzky-Golay smoothing fit
  (:func:`estimate_noise`).
* **Optimiser.** :func:`scipy.optimize.least_squares`, trust region reflective, ``x_scale`` the
  coefficient magnitudes and the channel noise levels.  The Jacobian is exact: the forward
  sensitivities of every segment to the coefficients and its initial state, integrated with
  the state in one compiled pass (:func:`shipid.simulate.simulate_sensitivities`); each
  segment's state only moves its own segment and its continuity defect.
* **Ties.** With a structured parameter vector (``basis``, from
  :meth:`~shipid.identification.remedies.Structured.basis`) the fit moves only the free
  coefficients and keeps every tie, so refining a structured estimate does not undo it.
* **Acceptance.** The refined estimate is kept only if it predicts trials it was not fitted on
  better than its start: leave-one-trial-out, each trial's held-out cost (the best weighted
  mismatch over its segment initial states with the coefficients fixed) is compared, summed,
  between the refit-without-it and the start.  Otherwise the start is returned, flagged.

Everything is deterministic: the same inputs give the same output bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.signal import savgol_coeffs, savgol_filter
from threadpoolctl import threadpool_limits

from shipid.errors import InputError
from shipid.identification.results import IdentifiedCoefficients
from shipid.identification.rudder import reconstruct_rudder
from shipid.manoeuvres import RudderSequence
from shipid.ship import Ship
from shipid.simulate import initial_state, simulate, simulate_sensitivities
from shipid.trial import COLUMNS, Trial

CHANNELS: tuple[str, ...] = ("x", "y", "psi", "u", "v", "r")
"""Measured channels compared with the simulation."""

_STATE_OF_CHANNEL = (3, 4, 5, 0, 1, 2)  # index in [du, v, r, x, y, psi, delta] of each channel
_N_FREE_STATES = len(CHANNELS)
_COEFFICIENT_FLOOR = 1e-6  # smallest x_scale of a coefficient (nondimensional)
_NOISE_WINDOW, _NOISE_ORDER = 11, 3  # Savitzky-Golay fit used by estimate_noise


@dataclass(frozen=True)
class Segment:
    """One shooting segment: samples ``[start, stop)`` of trial ``trial`` (index).

    ``rudder`` is the reconstructed command from the segment's start (time 0), ``delta0`` the
    actuator angle there (rad), ``boundary`` whether the next segment follows (then the
    simulation runs one sample further, to ``stop``, for the continuity residual).
    """

    trial: int
    start: int
    stop: int
    rudder: RudderSequence
    delta0: float
    boundary: bool

    @property
    def n_simulated(self) -> int:
        """Samples simulated, the boundary sample included."""
        return self.stop - self.start + int(self.boundary)


@dataclass(frozen=True)
class OutputErrorFit:
    """The result of one output-error least-squares fit.

    Attributes
    ----------
    coefficients : ndarray, shape (40,)
    basis : ndarray, shape (40, p)
        The fitted coefficients are ``basis @ z`` for ``p`` free parameters ``z`` (the
        identity unless coefficients are tied, see :func:`fit_output_error`).
    states : ndarray, shape (n_segments, 6)
        Fitted segment initial states ``[du, v, r, x, y, psi]`` (SI units).
    residuals : ndarray, shape (m,)
        Weighted residuals at the solution (dimensionless).
    jacobian : ndarray, shape (m, p + 6 n_segments)
        d residuals / d ``[z, states]`` at the solution.
    cost : float
        Half the sum of squared residuals.
    n_evaluations : int
        Residual evaluations of the optimiser.
    status : str
        The optimiser's message.
    names : tuple of str
        The coefficient names (the ship's model), in vector order.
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


@dataclass(frozen=True)
class Refinement:
    """What :func:`refine` returns.

    Attributes
    ----------
    result : IdentifiedCoefficients
        The refined estimate if accepted, else the start; ``diagnostics["refinement"]`` tells.
    accepted : bool
    message : str
        Why the refinement was kept or rejected.
    fit : OutputErrorFit
        The fit on all trials (for :mod:`shipid.identification.uncertainty`).
    held_out : dict
        Per trial (``"index:name"``), the held-out cost of the start and of the refit without
        that trial.
    """

    result: IdentifiedCoefficients
    accepted: bool
    message: str
    fit: OutputErrorFit
    held_out: dict[str, dict[str, float]]


def estimate_noise(trial: Trial) -> dict[str, float]:
    """Noise standard deviation of each channel of :data:`CHANNELS` (SI units) in one trial.

    The residual of a Savitzky-Golay fit (11 samples, cubic) over the interior samples, scaled
    by ``1 / sqrt(1 - h)`` with ``h`` the fit's weight on the centre sample (the residual of a
    local least-squares fit has variance ``(1 - h) sigma^2`` for white noise).  A floor of
    ``1e-9`` times the channel's spread (plus 1e-12) keeps clean data finite.
    """
    if len(trial) < 2 * _NOISE_WINDOW:
        raise InputError(f"trial {trial.name!r}: too short to estimate its noise")
    half = _NOISE_WINDOW // 2
    centre = savgol_coeffs(_NOISE_WINDOW, _NOISE_ORDER)[half]
    sigma = {}
    for channel in CHANNELS:
        values = getattr(trial, channel)
        residual = (values - savgol_filter(values, _NOISE_WINDOW, _NOISE_ORDER))[half:-half]
        level = math.sqrt(float(np.mean(residual**2)) / (1.0 - centre))
        sigma[channel] = max(level, 1e-9 * float(np.ptp(values)) + 1e-12)
    return sigma


def make_segments(trial: Trial, index: int, ship: Ship, segment: float) -> list[Segment]:
    """Cut ``trial`` into shooting segments of about ``segment`` seconds (the last up to 1.5x)."""
    if not (math.isfinite(segment) and segment > 0):
        raise InputError(f"segment length must be a positive number of seconds, got {segment!r}")
    rudder = reconstruct_rudder(trial, ship.rudder)
    length = max(2, round(segment / trial.sample_interval))
    starts = list(range(0, len(trial), length))
    if len(starts) > 1 and len(trial) - starts[-1] < length / 2:
        starts.pop()
    stops = [*starts[1:], len(trial)]
    delta = _actuator_angles(trial, ship, rudder)
    return [
        Segment(
            trial=index,
            start=start,
            stop=stop,
            rudder=_shifted(rudder, trial.t[start] - trial.t[0], f"{trial.name} from {start}"),
            delta0=float(delta[start]),
            boundary=stop < len(trial),
        )
        for start, stop in zip(starts, stops, strict=True)
    ]


def _actuator_angles(trial: Trial, ship: Ship, rudder: RudderSequence) -> NDArray[np.float64]:
    """The rudder angle of the reconstructed input at every sample, shape (n,) rad.

    The actuator does not depend on the hull, so the replay runs without hydrodynamic forces
    (all coefficients zero): it needs none of the ship's, which may be unknown.
    """
    replay = simulate(
        ship,
        rudder,
        duration=len(trial) * trial.sample_interval,
        rate=1.0 / trial.sample_interval,
        coefficients=np.zeros(ship.model.n_coefficients),
        initial=initial_state(trial, ship, 0),
    )
    assert isinstance(replay, Trial)
    return replay.delta[: len(trial)]


def _shifted(rudder: RudderSequence, start: float, name: str) -> RudderSequence:
    """``rudder`` seen from ``start`` (s): the command then at time 0, later orders shifted."""
    times = rudder.execute_time + rudder.time
    active = rudder.command[times <= start]
    later = times > start
    return RudderSequence(
        np.concatenate([[0.0], times[later] - start]),
        np.concatenate([[active[-1] if active.size else 0.0], rudder.command[later]]),
        name=name,
    )


class OutputErrorProblem:
    """Weighted multiple-shooting residuals of trials, and their batched Jacobian.

    Parameters
    ----------
    trials : sequence of Trial
    ship : Ship
        Masses and rudder (its coefficients are not used).
    segment : float
        Shooting segment length, s.
    noise : mapping of channel to sigma (SI units), optional
        The same for all trials; estimated per trial by :func:`estimate_noise` if omitted.
    continuity : float
        Weight of the continuity defects relative to a measurement: a defect of
        ``sigma / continuity`` costs as much as a one-sigma measurement residual.  The model
        is continuous, so only robustness asks for a finite value.
    """

    def __init__(
        self,
        trials: Sequence[Trial],
        ship: Ship,
        segment: float,
        noise: Mapping[str, float] | None = None,
        continuity: float = 1e3,
    ) -> None:
        if not trials:
            raise InputError("output-error refinement needs at least one trial")
        self.trials = list(trials)
        intervals = {round(trial.sample_interval, 9) for trial in self.trials}
        if len(intervals) > 1:
            raise InputError(
                f"trials have different sample intervals ({', '.join(map(str, sorted(intervals)))}"
                " s); resample them to one rate"
            )
        self.ship = ship
        self.segments = [
            s for i, trial in enumerate(self.trials) for s in make_segments(trial, i, ship, segment)
        ]
        self.sigma = np.array([_noise_row(trial, noise) for trial in self.trials])  # (n_trials, 6)
        self.measured = [_channel_data(trial) for trial in self.trials]
        self.rate = 1.0 / self.trials[0].sample_interval
        self.n_samples = max(s.n_simulated for s in self.segments)
        self.continuity = _positive(continuity, "continuity weight")

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    def measured_states(self) -> NDArray[np.float64]:
        """Segment initial states ``[du, v, r, x, y, psi]`` from the measured samples."""
        return np.array(
            [
                initial_state(self.trials[s.trial], self.ship, s.start)[:_N_FREE_STATES]
                for s in self.segments
            ]
        )

    def state_scale(self) -> NDArray[np.float64]:
        """Typical size of a state change, per segment and state (the channel noise levels)."""
        sigma = self.sigma[[s.trial for s in self.segments]]  # channel order
        scale = np.empty_like(sigma)
        scale[:, list(_STATE_OF_CHANNEL)] = sigma
        return scale

    def simulate_sets(
        self, coefficient_sets: NDArray[np.float64], state_sets: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Simulated channels for each (coefficients, states) pair, every segment.

        Parameters
        ----------
        coefficient_sets : ndarray, shape (k, 40)
        state_sets : ndarray, shape (k, n_segments, 6)

        Returns
        -------
        ndarray, shape (k, n_segments, n_samples, 6)
            ``x, y, psi, u, v, r``; samples past a segment's end are undefined.
        """
        k = len(coefficient_sets)
        trials = self._run(
            simulate,
            np.repeat(coefficient_sets, self.n_segments, axis=0),
            state_sets.reshape(k * self.n_segments, _N_FREE_STATES),
            k,
        )
        assert isinstance(trials, list)
        return self._channels(trials).reshape(k, self.n_segments, self.n_samples, _N_FREE_STATES)

    def sensitivities(
        self, coefficients: NDArray[np.float64], states: NDArray[np.float64], initial_only: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Simulated channels (n_segments, n_samples, 6) of one (coefficients (40,), states
        (n_segments, 6)) pair and their exact derivatives (n_segments, n_samples, 6, P) with
        respect to the 40 coefficients (omitted if ``initial_only``) and the segment's own
        initial state ``[du, v, r, x, y, psi]`` (:func:`shipid.simulate.simulate_sensitivities`).
        """
        trials, sens = self._run(
            partial(simulate_sensitivities, initial_only=initial_only),
            coefficients[None],
            states,
            1,
        )
        n_columns = sens.shape[3] - 1  # the actuator angle's initial state is not an unknown
        return self._channels(trials), sens[:, :, list(_STATE_OF_CHANNEL), :n_columns]

    def _run(
        self, simulator: Callable[..., Any], coefficients: NDArray, states: NDArray, k: int
    ) -> Any:
        """``simulator`` over every segment of k (coefficients, states) pairs (stacked)."""
        delta0 = np.tile([s.delta0 for s in self.segments], k)[:, None]
        try:
            return simulator(
                self.ship,
                [s.rudder for s in self.segments] * k,
                coefficients=coefficients,
                initial=np.concatenate([states, delta0], axis=1),
                duration=(self.n_samples - 0.5) / self.rate,
                rate=self.rate,
            )
        except InputError as error:
            raise _Diverged(str(error)) from None

    def _channels(self, trials: list[Trial]) -> NDArray[np.float64]:
        """``x, y, psi, u, v, r`` of segment trials, (n, n_samples, 6), checked for blow-up."""
        columns = [COLUMNS.index(c) for c in CHANNELS]
        out = np.stack([t.data[:, columns] for t in trials])
        names = [s.rudder.name for s in self.segments]
        _check_blow_up(out.reshape(-1, self.n_segments, *out.shape[1:]), self.ship.U0, names)
        return out

    def residuals(self, simulated: NDArray[np.float64], states: NDArray[np.float64]) -> NDArray:
        """Weighted residuals of one simulation (n_segments, n_samples, 6) and its states."""
        parts = []
        for j, seg in enumerate(self.segments):
            sigma = self.sigma[seg.trial]
            count = seg.stop - seg.start
            measured = self.measured[seg.trial][seg.start : seg.stop]
            parts.append(((simulated[j, :count] - measured) / sigma).ravel())
            if seg.boundary:
                end = simulated[j, count]
                following = states[j + 1][list(_STATE_OF_CHANNEL)]
                following = following + np.array([0, 0, 0, self.ship.U0, 0, 0])
                parts.append((end - following) * self.continuity / sigma)
        return np.concatenate(parts)

    def residual_jacobian(
        self, sens: NDArray[np.float64], basis: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """d :meth:`residuals` / d ``[z, states]`` from :meth:`sensitivities` ``sens``, the
        coefficients being ``basis @ z`` (no coefficient columns when ``basis`` is None)."""
        n_coef = 0 if basis is None else basis.shape[1]
        counts = [(s.stop - s.start + int(s.boundary)) * _N_FREE_STATES for s in self.segments]
        jac = np.zeros((sum(counts), n_coef + self.n_segments * _N_FREE_STATES))
        first = 0
        for j, (seg, count) in enumerate(zip(self.segments, counts, strict=True)):
            sigma = self.sigma[seg.trial]
            weighted = sens[j, : count // _N_FREE_STATES] / sigma[None, :, None]
            if seg.boundary:
                weighted[-1] *= self.continuity
            weighted = weighted.reshape(count, -1)
            rows = slice(first, first + count)
            if basis is not None:
                jac[rows, :n_coef] = weighted[:, : basis.shape[0]] @ basis
            own = n_coef + j * _N_FREE_STATES
            jac[rows, own : own + _N_FREE_STATES] = weighted[:, -_N_FREE_STATES:]
            if seg.boundary:  # the defect's term in the next segment's initial state
                defect = first + count - _N_FREE_STATES + np.arange(_N_FREE_STATES)
                column = own + _N_FREE_STATES + np.array(_STATE_OF_CHANNEL)
                jac[defect, column] = -self.continuity / sigma
            first += count
        return jac


def _positive(value: float, what: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{what} must be a positive number, got {value!r}")
    return float(value)


class _Diverged(Exception):
    """A simulation went non-finite or blew up (message names the segment)."""


def _check_blow_up(out: NDArray[np.float64], speed: float, names: Sequence[str]) -> None:
    """Raise :class:`_Diverged` where a sway or surge speed change exceeds the nominal speed."""
    bad = np.abs(out[..., 3] - speed) > speed
    bad |= np.abs(out[..., 4]) > speed
    if np.any(bad):
        segment = int(np.argwhere(bad)[0][1])
        raise _Diverged(f"simulation of {names[segment]} blew up (|u - U0| or |v| > U0)")


def _noise_row(trial: Trial, noise: Mapping[str, float] | None) -> NDArray[np.float64]:
    """The noise level of each channel (SI): given in ``noise``, else estimated."""
    unknown = sorted(set(noise or {}) - set(CHANNELS))
    if unknown:
        raise InputError(f"noise levels for unknown channel(s) {', '.join(unknown)}")
    given = dict(noise or {})
    levels = given if set(given) >= set(CHANNELS) else {**estimate_noise(trial), **given}
    row = np.array([float(levels[c]) for c in CHANNELS])
    if not np.all(np.isfinite(row) & (row > 0)):
        raise InputError("noise levels must be positive and finite")
    return row


def _channel_data(trial: Trial) -> NDArray[np.float64]:
    return trial.data[:, [COLUMNS.index(c) for c in CHANNELS]]


class _Objective:
    """Residuals and Jacobian of an :class:`OutputErrorProblem` in the unknowns
    ``[z, states]``, the coefficients being ``basis @ z``; without a basis the coefficients
    stay at ``base`` and only the states are unknown."""

    def __init__(
        self,
        problem: OutputErrorProblem,
        base: NDArray[np.float64],
        basis: NDArray[np.float64] | None,
    ) -> None:
        self.problem = problem
        self.base = base
        self.basis = basis
        self.n_coef = 0 if basis is None else basis.shape[1]

    def split(self, theta: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        coefficients = self.base if self.basis is None else self.basis @ theta[: self.n_coef]
        states = theta[self.n_coef :].reshape(self.problem.n_segments, _N_FREE_STATES)
        return coefficients, states

    def residuals(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        coefficients, states = self.split(theta)
        simulated = self.problem.simulate_sets(coefficients[None], states[None])
        return self.problem.residuals(simulated[0], states)

    def jacobian(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact (the discrete model's forward sensitivities), every segment in one pass."""
        coefficients, states = self.split(theta)
        _, sens = self.problem.sensitivities(coefficients, states, self.basis is None)
        return self.problem.residual_jacobian(sens, self.basis)


def fit_output_error(
    start: NDArray[np.float64],
    problem: OutputErrorProblem,
    *,
    free_coefficients: bool = True,
    basis: NDArray[np.float64] | None = None,
    max_evaluations: int = 60,
) -> OutputErrorFit:
    """Least-squares output-error fit of the coefficients (and segment states) from ``start``.

    Parameters
    ----------
    start : ndarray, shape (40,)
        Initial coefficients (kept fixed when ``free_coefficients`` is false).
    problem : OutputErrorProblem
    free_coefficients : bool
        False fits the segment initial states only (held-out scoring).
    basis : ndarray, shape (40, p), optional
        Fit coefficients of the form ``basis @ z`` only (tied coefficients, e.g.
        :meth:`shipid.identification.remedies.Structured.basis`), starting from the
        least-squares projection of ``start``; default all 40 free.
    max_evaluations : int
        Largest number of residual evaluations.

    Raises
    ------
    InputError
        If a simulation diverges; the message names the segment's trial and the coefficients
        that moved most from ``start``.
    """
    start = np.asarray(start, float)
    basis = _checked_basis(basis, len(start)) if free_coefficients else None
    objective = _Objective(problem, start, basis)
    z0 = np.empty(0) if basis is None else np.linalg.lstsq(basis, start, rcond=None)[0]
    coef_scale = np.maximum(np.abs(z0), _COEFFICIENT_FLOOR)
    scale = np.concatenate([coef_scale, problem.state_scale().ravel()])
    theta0 = np.concatenate([z0, problem.measured_states().ravel()])
    current = [theta0]

    def residuals(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        current[0] = theta
        return objective.residuals(theta)

    try:
        # one BLAS thread: the SVDs of the tall Jacobian run ~40x slower with oversubscribed
        # threads here, and a single thread keeps the result bit-for-bit reproducible
        with threadpool_limits(limits=1, user_api="blas"):
            found = _solve(residuals, objective, theta0, scale, max_evaluations)
    except _Diverged as error:
        moved = objective.split(current[0])[0]
        names = problem.ship.model.coefficient_names
        raise InputError(f"{error}; {_most_changed(start, moved, names)}") from None
    coefficients, states = objective.split(found.x)
    return OutputErrorFit(
        coefficients=np.array(coefficients),
        basis=np.eye(len(start), 0) if basis is None else basis,
        states=states,
        residuals=found.fun,
        jacobian=found.jac,
        cost=float(found.cost),
        n_evaluations=int(found.nfev),
        status=str(found.message),
        names=problem.ship.model.coefficient_names,
    )


def _checked_basis(basis: NDArray[np.float64] | None, n: int) -> NDArray[np.float64]:
    """``basis`` as a float array of shape (n, p), the identity (all free) when None."""
    if basis is None:
        return np.eye(n)
    basis = np.asarray(basis, float)
    if basis.ndim != 2 or basis.shape[0] != n:
        raise InputError(f"coefficient basis must have shape ({n}, p), got {basis.shape}")
    return basis


def _solve(
    residuals: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    objective: _Objective,
    theta0: NDArray[np.float64],
    scale: NDArray[np.float64],
    max_evaluations: int,
) -> Any:
    return least_squares(
        residuals,
        theta0,
        jac=objective.jacobian,
        method="trf",
        x_scale=scale,
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
        max_nfev=max_evaluations,
    )


def _most_changed(
    start: NDArray[np.float64], moved: NDArray[np.float64], names: Sequence[str], count: int = 3
) -> str:
    change = np.abs(moved - start) / np.maximum(np.abs(start), _COEFFICIENT_FLOOR)
    order = np.argsort(-change, kind="stable")[:count]
    listed = ", ".join(f"{names[i]} ({100 * change[i]:.3g} %)" for i in order)
    return f"coefficients most changed from the start: {listed}"


def held_out_cost(
    coefficients: NDArray[np.float64],
    trial: Trial,
    ship: Ship,
    *,
    segment: float,
    noise: Mapping[str, float] | None = None,
    continuity: float = 1e3,
) -> float:
    """Best weighted mismatch (half sum of squares) of ``trial`` over its segment initial
    states, with the coefficients (shape (40,)) fixed."""
    problem = OutputErrorProblem([trial], ship, segment, noise, continuity)
    return fit_output_error(coefficients, problem, free_coefficients=False).cost


def refine(
    start: IdentifiedCoefficients,
    trials: Sequence[Trial],
    ship: Ship,
    *,
    regress: Callable[[list[Trial]], IdentifiedCoefficients] | None = None,
    basis: NDArray[np.float64] | None = None,
    segment: float = 60.0,
    noise: Mapping[str, float] | None = None,
    continuity: float = 1e3,
    max_evaluations: int = 60,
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
    basis : ndarray, shape (40, p), optional
        Refine only coefficients of the form ``basis @ z`` (see :func:`fit_output_error`):
        pass the structured remedy's basis to keep its ties.
    segment : float
        Shooting segment length, s.
    noise : mapping of channel to sigma (SI units), optional
        Noise levels of some or all of :data:`CHANNELS`; the others estimated per trial.
    continuity : float
        Weight of the segment continuity defects (see :class:`OutputErrorProblem`).
    max_evaluations : int
        Residual evaluations allowed per fit.
    progress : callable(done, total), optional
        Called after each of the ``n_trials + 1`` fits.

    Raises
    ------
    InputError
        Fewer than two trials, or a diverging simulation (naming the trial and coefficients).
    """
    trials = list(trials)
    if len(trials) < 2:
        raise InputError("refinement needs at least two trials (it is validated leave-one-out)")

    def fit(vector: NDArray[np.float64], used: list[Trial]) -> OutputErrorFit:
        problem = OutputErrorProblem(used, ship, segment, noise, continuity)
        return fit_output_error(vector, problem, basis=basis, max_evaluations=max_evaluations)

    def score(vector: NDArray[np.float64], trial: Trial) -> float:
        return held_out_cost(
            vector, trial, ship, segment=segment, noise=noise, continuity=continuity
        )

    total = len(trials) + 1
    full = fit(start.vector(), trials)
    if progress:
        progress(1, total)
    held_out = {}
    for i, trial in enumerate(trials):
        rest = trials[:i] + trials[i + 1 :]
        fold_start = (regress(rest) if regress else start).vector()
        held_out[f"{i}:{trial.name}"] = {
            "start": score(fold_start, trial),
            "refined": score(fit(fold_start, rest).coefficients, trial),
        }
        if progress:
            progress(i + 2, total)
    return _decide(start, full, held_out, segment)


def _decide(
    start: IdentifiedCoefficients,
    fit: OutputErrorFit,
    held_out: dict[str, dict[str, float]],
    segment: float,
) -> Refinement:
    before = sum(v["start"] for v in held_out.values())
    after = sum(v["refined"] for v in held_out.values())
    accepted = after < before
    verdict = "kept" if accepted else "rejected, keeping the start"
    message = (
        f"refinement {verdict}: leave-one-trial-out held-out cost {after:.6g} "
        f"against {before:.6g} for the start"
    )
    info = {
        "accepted": accepted,
        "message": message,
        "segment_s": segment,
        "cost": fit.cost,
        "evaluations": fit.n_evaluations,
        "status": fit.status,
        "held_out": held_out,
        "start_summary": start.summary(),
    }
    diagnostics = {**start.diagnostics, "refinement": info}
    if accepted:
        values = dict(zip(fit.names, map(float, fit.coefficients), strict=True))
        settings = {**start.settings, "start_method": start.method, "segment_s": segment}
        result = replace(
            start,
            values=values,
            method=f"{start.method}+output-error",
            settings=settings,
            diagnostics=diagnostics,
        )
    else:
        result = replace(start, diagnostics=diagnostics)
    return Refinement(result, accepted, message, fit, held_out)

"""The output-error problem: weighted multiple-shooting residuals of trials, their exact Jacobian.

Each segment's simulated ``x, y, psi, u, v, r`` minus the measured samples, divided by the
channel's noise level in that trial, is a residual; so is the end state of each segment minus
the next segment's initial state, weighted ``continuity`` times a measurement (a stiff
penalty: the fit keeps the information of the whole trajectory; with weight 1 the segments
could absorb a heading error of one noise sigma at every boundary, which on one 1 % noise
record doubled the heading error of a held-out 800 s turn).

The Jacobian is exact: the forward sensitivities of every segment to the coefficients and its
initial state, integrated with the state in one compiled pass
(:func:`shipid.simulate.simulate_sensitivities`); each segment's state only moves its own
segment and its continuity defect.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.output_error.noise import sigma_floor, start_sigma
from shipid.identification.output_error.settings import DEFAULTS, OutputErrorSettings
from shipid.identification.output_error.shooting import make_segments
from shipid.identification.output_error.solver import BlockJacobian, SegmentBlock
from shipid.noise import MOTION
from shipid.ship import Ship
from shipid.simulate import initial_state, simulate, simulate_sensitivities
from shipid.trial import COLUMNS, Trial
from shipid.validation import expanded_about

STATE_OF_CHANNEL = (3, 4, 5, 0, 1, 2)
"""Index in ``[du, v, r, x, y, psi, delta]`` of each channel of :data:`~shipid.noise.MOTION`."""

N_FREE_STATES = len(MOTION)
"""Unknown initial states per segment: ``[du, v, r, x, y, psi]``."""

MAX_JACOBIAN_BYTES = 1e9
"""Largest memory the sensitivities and the block Jacobian of one evaluation may take."""


class Diverged(Exception):
    """A simulation went non-finite or blew up (message names the segment)."""


class OutputErrorProblem:
    """Weighted multiple-shooting residuals of trials, and their batched Jacobian.

    Parameters
    ----------
    trials : sequence of Trial
        Sampled at one rate.
    ship : Ship
        Masses and rudder (its coefficients are not used).
    settings : OutputErrorSettings
        Segment length, continuity weight, given noise levels, integration step.

    Attributes
    ----------
    sigma : ndarray, shape (n_trials, 6)
        Noise level of each trial and channel (SI units) weighting the residuals: given, or
        the robust estimate from the data; see :meth:`with_sigma`.
    fixed : ndarray of bool, shape (6,)
        Channels whose level is given in ``settings.noise``.
    floor : ndarray, shape (n_trials, 6)
        Smallest level a re-estimate may take (:func:`.noise.sigma_floor`).
    """

    def __init__(
        self,
        trials: Sequence[Trial],
        ship: Ship,
        settings: OutputErrorSettings = DEFAULTS,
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
        self.settings = settings
        self.ships = [expanded_about(ship, t, settings.approach_speed) for t in self.trials]
        self.segments = [
            s
            for i, trial in enumerate(self.trials)
            for s in make_segments(trial, i, self.ships[i], settings.segment, settings.max_step)
        ]
        self._groups = _groups([self.ships[s.trial] for s in self.segments])
        self._check_size()
        self.sigma = np.array([start_sigma(trial, settings.noise) for trial in self.trials])
        self.fixed = np.array([c in (settings.noise or {}) for c in MOTION])
        self.floor = np.array([sigma_floor(trial) for trial in self.trials])
        self.measured = [trial.data[:, [COLUMNS.index(c) for c in MOTION]] for trial in trials]
        self.rate = 1.0 / self.trials[0].sample_interval
        self.n_samples = max(s.n_simulated for s in self.segments)
        self.continuity = settings.continuity

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    def _check_size(self) -> None:
        """Raise :class:`InputError` if the sensitivities and the block Jacobian of one
        evaluation exceed :data:`MAX_JACOBIAN_BYTES`."""
        rows = sum(s.n_simulated for s in self.segments) * N_FREE_STATES
        n_coef = self.ship.model.n_coefficients
        padded = self.n_segments * max(s.n_simulated for s in self.segments)
        size = 8.0 * (padded * (N_FREE_STATES + 1) * (n_coef + 7) + rows * (n_coef + 6))
        if size > MAX_JACOBIAN_BYTES:
            raise InputError(
                f"output-error refinement of {len(self.trials)} trials ({rows // 6} samples, "
                f"{self.n_segments} segments) needs {size / 1e9:.1f} GB of sensitivities (at "
                f"most {MAX_JACOBIAN_BYTES / 1e9:g} GB): resample the trials to a lower rate "
                "(shipid resample)"
            )

    def with_sigma(self, sigma: NDArray[np.float64]) -> OutputErrorProblem:
        """The same problem weighted by the noise levels ``sigma`` (n_trials, 6), SI."""
        other = copy.copy(self)
        other.sigma = np.asarray(sigma, float)
        return other

    def measured_states(self) -> NDArray[np.float64]:
        """Segment initial states ``[du, v, r, x, y, psi]`` from the measured samples."""
        return np.array(
            [
                initial_state(self.trials[s.trial], self.ships[s.trial], s.start)[:N_FREE_STATES]
                for s in self.segments
            ]
        )

    def state_scale(self) -> NDArray[np.float64]:
        """Typical size of a state change, per segment and state (the channel noise levels)."""
        sigma = self.sigma[[s.trial for s in self.segments]]  # channel order
        scale = np.empty_like(sigma)
        scale[:, list(STATE_OF_CHANNEL)] = sigma
        return scale

    def simulate_sets(
        self, coefficient_sets: NDArray[np.float64], state_sets: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Simulated channels for each (coefficients, states) pair, every segment.

        Parameters
        ----------
        coefficient_sets : ndarray, shape (k, n_coefficients)
        state_sets : ndarray, shape (k, n_segments, 6)

        Returns
        -------
        ndarray, shape (k, n_segments, n_samples, 6)
            ``x, y, psi, u, v, r``; samples past a segment's end are undefined.

        Raises
        ------
        Diverged
            If a simulation goes non-finite or blows up.
        """
        k = len(coefficient_sets)
        trials = self._run(
            simulate,
            np.repeat(coefficient_sets, self.n_segments, axis=0),
            state_sets.reshape(k * self.n_segments, N_FREE_STATES),
            k,
        )
        assert isinstance(trials, list)
        return self._channels(trials).reshape(k, self.n_segments, self.n_samples, N_FREE_STATES)

    def sensitivities(
        self, coefficients: NDArray[np.float64], states: NDArray[np.float64], initial_only: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Simulated channels (n_segments, n_samples, 6) of one (coefficients (n,), states
        (n_segments, 6)) pair and their exact derivatives (n_segments, n_samples, 6, P) with
        respect to the coefficients (omitted if ``initial_only``) and the segment's own
        initial state ``[du, v, r, x, y, psi]`` (:func:`shipid.simulate.simulate_sensitivities`).
        """
        trials, sens = self._run(
            partial(simulate_sensitivities, initial_only=initial_only),
            coefficients[None],
            states,
            1,
        )
        n_columns = sens.shape[3] - 1  # the actuator angle's initial state is not an unknown
        return self._channels(trials), sens[:, :, list(STATE_OF_CHANNEL), :n_columns]

    def _run(
        self, simulator: Callable[..., Any], coefficients: NDArray, states: NDArray, k: int
    ) -> Any:
        """``simulator`` over every segment of k (coefficients, states) pairs (stacked, set
        by set; one coefficient row serves every segment), one batch per distinct ship
        (approach speed); its output in that order."""
        delta0 = np.tile([s.delta0 for s in self.segments], k)[:, None]
        initial = np.concatenate([states, delta0], axis=1)
        outputs = []
        for ship, members in self._groups:
            rows = np.array([j + n * self.n_segments for n in range(k) for j in members])
            try:
                outputs.append(
                    simulator(
                        ship,
                        [self.segments[j % self.n_segments].rudder for j in rows],
                        coefficients=coefficients if len(coefficients) == 1 else coefficients[rows],
                        initial=initial[rows],
                        duration=(self.n_samples - 0.5) / self.rate,
                        rate=self.rate,
                        max_step=self.settings.max_step,
                    )
                )
            except InputError as error:
                raise Diverged(str(error)) from None
        if len(outputs) == 1:
            return outputs[0]
        return _reassemble(outputs, self._groups, k, self.n_segments)

    def _channels(self, trials: list[Trial]) -> NDArray[np.float64]:
        """``x, y, psi, u, v, r`` of segment trials, (n, n_samples, 6), checked for blow-up."""
        columns = [COLUMNS.index(c) for c in MOTION]
        out = np.stack([t.data[:, columns] for t in trials])
        names = [s.rudder.name for s in self.segments]
        speeds = np.array([self.ships[s.trial].U0 for s in self.segments])
        _check_blow_up(out.reshape(-1, self.n_segments, *out.shape[1:]), speeds, names)
        return out

    def residuals(self, simulated: NDArray[np.float64], states: NDArray[np.float64]) -> NDArray:
        """Weighted residuals of one simulation (n_segments, n_samples, 6) and its states:
        per segment its samples' ``(simulated - measured) / sigma`` (row-major, channels
        last), then its continuity defect if it has a boundary."""
        parts = []
        for j, seg in enumerate(self.segments):
            sigma = self.sigma[seg.trial]
            count = seg.stop - seg.start
            measured = self.measured[seg.trial][seg.start : seg.stop]
            parts.append(((simulated[j, :count] - measured) / sigma).ravel())
            if seg.boundary:
                end = simulated[j, count]
                following = states[j + 1][list(STATE_OF_CHANNEL)]
                following = following + np.array([0, 0, 0, self.ships[seg.trial].U0, 0, 0])
                parts.append((end - following) * self.continuity / sigma)
        return np.concatenate(parts)

    def channel_mse(self, residuals: NDArray[np.float64]) -> NDArray[np.float64]:
        """Mean squared measurement residual (SI units squared) of each trial and channel,
        shape (n_trials, 6), from weighted :meth:`residuals` (continuity defects left out)."""
        total = np.zeros_like(self.sigma)
        counts = np.zeros(len(self.trials))
        first = 0
        for seg in self.segments:
            count = seg.stop - seg.start
            block = residuals[first : first + count * N_FREE_STATES].reshape(count, -1)
            total[seg.trial] += np.sum((block * self.sigma[seg.trial]) ** 2, axis=0)
            counts[seg.trial] += count
            first += (count + int(seg.boundary)) * N_FREE_STATES
        return total / counts[:, None]

    def counts(self) -> NDArray[np.float64]:
        """Samples of each trial, shape (n_trials,)."""
        return np.array([float(len(trial)) for trial in self.trials])

    def residual_jacobian(
        self, sens: NDArray[np.float64], basis: NDArray[np.float64] | None
    ) -> BlockJacobian:
        """d :meth:`residuals` / d ``[z, states]`` from :meth:`sensitivities` ``sens``, the
        coefficients being ``basis @ z`` (no coefficient columns when ``basis`` is None), in
        block form: each segment's rows, and its continuity defect's link to the next state."""
        n_coef = 0 if basis is None else basis.shape[1]
        blocks = []
        first = 0
        for j, seg in enumerate(self.segments):
            sigma = self.sigma[seg.trial]
            count = seg.n_simulated * N_FREE_STATES
            weighted = sens[j, : seg.n_simulated] / sigma[None, :, None]
            if seg.boundary:
                weighted[-1] *= self.continuity
            weighted = weighted.reshape(count, -1)
            own = weighted[:, -N_FREE_STATES:]
            columns = [weighted[:, : basis.shape[0]] @ basis] if basis is not None else []
            link = None
            if seg.boundary:  # the defect's term in the next segment's initial state
                link = np.zeros((N_FREE_STATES, N_FREE_STATES))
                link[np.arange(N_FREE_STATES), list(STATE_OF_CHANNEL)] = -self.continuity / sigma
            blocks.append(SegmentBlock(first, np.hstack([*columns, own]), link))
            first += count
        return BlockJacobian(n_coef, tuple(blocks))


def _groups(ships: Sequence[Ship]) -> list[tuple[Ship, list[int]]]:
    """Segment indices by ship (the same object), in order of first appearance."""
    groups: dict[int, tuple[Ship, list[int]]] = {}
    for j, ship in enumerate(ships):
        groups.setdefault(id(ship), (ship, []))[1].append(j)
    return list(groups.values())


def _reassemble(
    outputs: list[Any], groups: list[tuple[Ship, list[int]]], k: int, n_segments: int
) -> Any:
    """Per-group simulator outputs (a list of trials, or (trials, sensitivities)) back in
    the stacked segment order."""
    rows = np.concatenate(
        [[j + n * n_segments for n in range(k) for j in members] for _, members in groups]
    )
    order = np.argsort(rows, kind="stable")
    if isinstance(outputs[0], list):
        trials = [t for output in outputs for t in output]
        return [trials[i] for i in order]
    trials = [t for output, _ in outputs for t in output]
    sens = np.empty((len(rows), *outputs[0][1].shape[1:]))  # the large array copied once
    first = 0
    for _, part in outputs:
        sens[rows[first : first + len(part)]] = part
        first += len(part)
    return [trials[i] for i in order], sens


def _check_blow_up(
    out: NDArray[np.float64], speed: NDArray[np.float64], names: Sequence[str]
) -> None:
    """Raise :class:`Diverged` where a sway or surge speed change exceeds the approach speed
    (``speed``, m/s, per segment; ``out`` is (k, n_segments, n_samples, 6))."""
    speed = speed[None, :, None]
    bad = np.abs(out[..., 3] - speed) > speed
    bad |= np.abs(out[..., 4]) > speed
    bad |= ~np.isfinite(out).all(axis=-1)
    if np.any(bad):
        segment = int(np.argwhere(bad)[0][1])
        raise Diverged(f"simulation of {names[segment]} blew up (|u - U0| or |v| > U0)")

"""Fast, batched simulation of manoeuvres with the Abkowitz model.

Integration is classical fourth-order Runge-Kutta at a fixed step no larger than
``max_step`` (default 0.05 s), chosen so that every output sample falls on a step; the output
is the state at the samples ``t = k / rate`` for ``0 <= t < duration``.  Rudder orders and
zig-zag reversals split the step at their exact times (the reversal found on the cubic Hermite
heading curve of the step), so results do not depend on where the steps fall.  A batch of
(coefficient set, manoeuvre) pairs runs on threads, one compiled kernel call per trial
(:func:`shipid.dynamics.integrate_one`, which releases the GIL).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from shipid.dynamics import (
    HOLD,
    LINEAR,
    N_STATES,
    SCHEDULE,
    ZIGZAG,
    integrate_one,
    ship_parameters,
)
from shipid.errors import InputError, positive
from shipid.manoeuvres import (
    Manoeuvre,
    RudderSequence,
    Turning,
    ZigZag,
    side_sign,
    validate_against_limit,
)
from shipid.ship import Ship
from shipid.trial import COLUMNS, Trial, Trials

_N_OUTPUT = 8  # x, y, psi, u, v, r, delta, delta_c


@dataclass(frozen=True)
class _Encoded:
    """Manoeuvres packed as arrays for the kernel (batch size B, K schedule knots at most)."""

    kind: NDArray[np.int64]  # (B,)
    execute_time: NDArray[np.float64]  # (B,) s
    zigzag_rudder: NDArray[np.float64]  # (B,) rad, model sign of the first execute
    zigzag_direction: NDArray[np.float64]  # (B,) +1 first execute to starboard, -1 to port
    zigzag_heading: NDArray[np.float64]  # (B,) rad, heading change that reverses the rudder
    zigzag_reference: NDArray[np.float64]  # (B,) rad absolute, NaN: the heading at execute
    knot_time: NDArray[np.float64]  # (B, K) s, absolute
    knot_value: NDArray[np.float64]  # (B, K) rad, model sign
    n_knots: NDArray[np.int64]  # (B,)
    interpolation: NDArray[np.int64]  # (B,)


def _encode(manoeuvres: Sequence[Manoeuvre], starboard_signs: NDArray[np.float64]) -> _Encoded:
    size = len(manoeuvres)
    knots = [_knots(m, s) for m, s in zip(manoeuvres, starboard_signs, strict=True)]
    width = max(1, *(len(t) for t, _ in knots))
    knot_time = np.full((size, width), np.inf)
    knot_value = np.zeros((size, width))
    for b, (t, v) in enumerate(knots):
        knot_time[b, : len(t)] = t
        knot_value[b, : len(v)] = v
    return _Encoded(
        kind=np.array([ZIGZAG if isinstance(m, ZigZag) else SCHEDULE for m in manoeuvres]),
        execute_time=np.array([m.execute_time for m in manoeuvres], dtype=float),
        zigzag_rudder=np.array(
            [
                m.rudder * side_sign(m.first) * s if isinstance(m, ZigZag) else 0.0
                for m, s in zip(manoeuvres, starboard_signs, strict=True)
            ]
        ),
        zigzag_direction=np.array(
            [side_sign(m.first) if isinstance(m, ZigZag) else 0.0 for m in manoeuvres]
        ),
        zigzag_heading=np.array([m.heading if isinstance(m, ZigZag) else 0.0 for m in manoeuvres]),
        zigzag_reference=np.array(
            [
                m.reference_heading
                if isinstance(m, ZigZag) and m.reference_heading is not None
                else np.nan
                for m in manoeuvres
            ]
        ),
        knot_time=knot_time,
        knot_value=knot_value,
        n_knots=np.array([len(t) for t, _ in knots], dtype=np.int64),
        interpolation=np.array(
            [
                LINEAR if isinstance(m, RudderSequence) and m.interpolation == "linear" else HOLD
                for m in manoeuvres
            ],
            dtype=np.int64,
        ),
    )


def _knots(
    manoeuvre: Manoeuvre, starboard_sign: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Schedule knots (absolute time s, model-sign command rad); a zig-zag has none."""
    if isinstance(manoeuvre, Turning):
        value = manoeuvre.rudder * side_sign(manoeuvre.side) * starboard_sign
        return np.array([manoeuvre.execute_time]), np.array([value])
    if isinstance(manoeuvre, RudderSequence):
        return manoeuvre.execute_time + manoeuvre.time, manoeuvre.command
    return np.zeros(0), np.zeros(0)


def _coefficient_sets(ship: Ship, coefficients: ArrayLike | None) -> NDArray[np.float64]:
    if coefficients is None:
        return ship.coefficient_vector()[None, :]
    sets = np.atleast_2d(np.asarray(coefficients, dtype=float))
    n_terms = ship.model.n_coefficients
    if sets.ndim != 2 or sets.shape[1] != n_terms:
        raise InputError(
            f"coefficients must have shape (n_sets, {n_terms}) for model {ship.model.name!r}, "
            f"got {sets.shape}"
        )
    if not np.all(np.isfinite(sets)):
        raise InputError("coefficients contain NaN or infinite values")
    return sets


def _starboard_signs(ship: Ship, sets: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per coefficient set, the model rudder sign that turns to starboard, shape (n_sets,).

    The ship file's ``starboard_sign`` if it gives one, else the sign of each set's Nd.
    """
    if ship.starboard_sign is not None:
        return np.full(len(sets), float(ship.starboard_sign))
    if "Nd" not in ship.model.coefficient_names:
        raise InputError(
            f"ship {ship.name!r}: give [rudder] starboard_sign (its model has no Nd to infer it)"
        )
    signs = np.sign(sets[:, ship.model.coefficient_names.index("Nd")])
    if np.any(signs == 0):
        raise InputError("coefficient Nd is zero: the rudder cannot turn the ship")
    return signs


def simulate(
    ship: Ship,
    manoeuvre: Manoeuvre | Sequence[Manoeuvre],
    *,
    duration: float = 300.0,
    rate: float = 2.0,
    coefficients: ArrayLike | None = None,
    max_step: float = 0.05,
    initial: ArrayLike | None = None,
) -> Trial | Trials:
    """Simulate one manoeuvre, or a batch, with the ship's (or given) coefficients.

    Parameters
    ----------
    ship : Ship
        Particulars, masses, rudder limits and (unless ``coefficients`` is given) coefficients.
    manoeuvre : Turning, ZigZag, RudderSequence, or a sequence of them
    duration : float
        Length of the record, s; samples at ``t = k / rate`` for ``0 <= t < duration``.
    rate : float
        Output sampling rate, Hz.
    coefficients : array_like, shape (n_coefficients,) or (n_sets, n_coefficients), optional
        Coefficient vectors in the order of the ship's model (:attr:`Ship.model`) replacing its own.
        Manoeuvres and coefficient sets pair up like numpy broadcasting: one of either is
        used with every one of the other, otherwise their counts must match.
    max_step : float
        Largest RK4 step, s.
    initial : array_like, shape (7,) or (n, 7), optional
        Initial state(s) ``[du, v, r, x, y, psi, delta]`` (:data:`shipid.dynamics.STATE_NAMES`,
        SI units; see :func:`initial_state`), broadcast over the batch like the coefficients.
        Default: the straight approach at U0 from the origin, heading 0.

    Returns
    -------
    Trial or Trials
        A single trial when one manoeuvre and at most one coefficient vector were given, else
        a :class:`~shipid.trial.Trials` (a list, with ``to_dataframe()`` and ``plot()``).
    """
    single = not isinstance(manoeuvre, Sequence) and (
        coefficients is None or np.ndim(coefficients) == 1
    )
    manoeuvres = list(manoeuvre) if isinstance(manoeuvre, Sequence) else [manoeuvre]
    sets = _coefficient_sets(ship, coefficients)
    starts = _initial_states(initial)
    single = single and len(starts) == 1
    trials, _ = _simulate_batch(ship, manoeuvres, sets, starts, duration, rate, max_step)
    return trials[0] if single else Trials(trials)


STEP_CANDIDATES: tuple[float, ...] = (0.25, 0.1, 0.05)
"""RK4 steps (s) :func:`coarsest_step` chooses from, largest first; the last is the default."""


def coarsest_step(
    ship: Ship,
    manoeuvres: Sequence[Manoeuvre],
    *,
    duration: float,
    rate: float,
    tolerance: float = math.radians(1e-3),
    candidates: Sequence[float] = STEP_CANDIDATES,
) -> float:
    """The largest RK4 step of ``candidates`` (s) that simulates ``manoeuvres`` (with the
    ship's coefficients, ``duration`` s at ``rate`` Hz) with the heading within ``tolerance``
    (rad) of a run at a quarter of the smallest candidate; the smallest candidate if none
    does.  Studies of noisy data so choose a step several times larger than the default
    at no visible cost in accuracy (the RK4 heading error is ~1e-6 deg on the Mariner's
    zig-zags at 0.25 s)."""
    steps = sorted(positive(step, "RK4 step") for step in candidates)

    def headings(step: float) -> NDArray[np.float64]:
        trials = simulate(ship, list(manoeuvres), duration=duration, rate=rate, max_step=step)
        assert isinstance(trials, list)
        return np.stack([trial.psi for trial in trials])

    reference = headings(steps[0] / 4)
    for step in reversed(steps[1:]):
        if np.max(np.abs(headings(step) - reference)) <= tolerance:
            return step
    return steps[0]


def simulate_sensitivities(
    ship: Ship,
    manoeuvres: Sequence[Manoeuvre],
    *,
    coefficients: ArrayLike | None = None,
    initial: ArrayLike | None = None,
    duration: float = 300.0,
    rate: float = 2.0,
    max_step: float = 0.05,
    initial_only: bool = False,
) -> tuple[list[Trial], NDArray[np.float64]]:
    """Simulate a batch like :func:`simulate`, with the exact derivatives of every sample.

    Returns the trials and ``sensitivity``, shape (B, n_samples, 7, n_terms + 7):
    ``sensitivity[b, k, i, j]`` is d state_i / d theta_j at sample k of trial b, the state
    ``[du, v, r, x, y, psi, delta]`` (:data:`shipid.dynamics.STATE_NAMES`, SI units) and
    ``theta`` the n_terms coefficients followed by the 7 initial states (``initial_only``:
    the 7 initial states alone, shape (B, n_samples, 7, 7)).  They are the exact derivatives
    of the discrete RK4 solution, zig-zag reversal times included.
    """
    sets = _coefficient_sets(ship, coefficients)
    starts = _initial_states(initial)
    n_columns = N_STATES + (0 if initial_only else sets.shape[1])
    return _simulate_batch(
        ship, list(manoeuvres), sets, starts, duration, rate, max_step, n_columns
    )


def _initial_states(initial: ArrayLike | None) -> NDArray[np.float64]:
    """Initial states as (n, 7), the straight approach at U0 from the origin when None."""
    starts = (
        np.zeros((1, N_STATES)) if initial is None else np.atleast_2d(np.asarray(initial, float))
    )
    if starts.ndim != 2 or starts.shape[1] != N_STATES or not np.all(np.isfinite(starts)):
        raise InputError(
            f"initial must hold finite states of shape (n, {N_STATES}), got {starts.shape}"
        )
    return starts


def initial_state(trial: Trial, ship: Ship, index: int = 0) -> NDArray[np.float64]:
    """The state ``[du, v, r, x, y, psi, delta]`` of a trial at sample ``index``, shape (7,).

    ``du = u - ship.U0``; pass the result to :func:`simulate` (``initial=``) with that ship.
    """
    value = dict(zip(COLUMNS, trial.data[index], strict=True))
    return np.array(
        [
            value["u"] - ship.U0,
            value["v"],
            value["r"],
            value["x"],
            value["y"],
            value["psi"],
            value["delta"],
        ]
    )


def _simulate_batch(
    ship: Ship,
    manoeuvres: list[Manoeuvre],
    sets: NDArray[np.float64],
    starts: NDArray[np.float64],
    duration: float,
    rate: float,
    max_step: float,
    n_columns: int = 0,
) -> tuple[list[Trial], NDArray[np.float64]]:
    """The trials and their sensitivities (B, n_samples, 7, n_columns): n_columns is 0 (none),
    7 (initial states) or n_terms + 7; see :func:`simulate_sensitivities`."""
    duration = positive(duration, "duration")
    rate = positive(rate, "rate")
    max_step = positive(max_step, "max_step")
    if not manoeuvres:
        raise InputError("no manoeuvre to simulate")
    for m in manoeuvres:
        validate_against_limit(m, ship.rudder.max_angle)
    size = max(len(manoeuvres), len(sets), len(starts))
    if any(count not in (1, size) for count in (len(manoeuvres), len(sets), len(starts))):
        raise InputError(
            f"{len(manoeuvres)} manoeuvres, {len(sets)} coefficient sets and {len(starts)} "
            "initial states cannot be paired"
        )
    manoeuvres = manoeuvres * (size // len(manoeuvres))
    sets = np.array(np.broadcast_to(sets, (size, sets.shape[1])), order="C")  # one kernel type
    n_samples = math.floor(duration * rate - 1e-9) + 1
    interval = 1.0 / rate
    stride = max(1, math.ceil(interval / max_step - 1e-9))
    sided = any(not isinstance(m, RudderSequence) for m in manoeuvres)
    enc = _encode(manoeuvres, _starboard_signs(ship, sets) if sided else np.ones(len(sets)))
    out = np.empty((size, n_samples, _N_OUTPUT))
    sens = np.empty((size, n_samples, N_STATES, n_columns))
    initial = np.array(np.broadcast_to(starts, (size, N_STATES)), order="C")
    tables, params = ship.model.kernel_tables(), ship_parameters(ship)

    def run(b: int) -> None:
        integrate_one(
            initial[b],
            sets[b],
            *tables,
            params,
            enc.kind[b],
            enc.execute_time[b],
            enc.zigzag_rudder[b],
            enc.zigzag_direction[b],
            enc.zigzag_heading[b],
            enc.zigzag_reference[b],
            enc.knot_time[b],
            enc.knot_value[b],
            enc.n_knots[b],
            enc.interpolation[b],
            interval / stride,
            stride,
            out[b],
            sens[b],
        )

    _run_batch(run, size)
    time = np.linspace(0.0, (n_samples - 1) * interval, n_samples)
    return [_to_trial(time, out[b], manoeuvres[b].label) for b in range(size)], sens


def _run_batch(run: Callable[[int], None], size: int) -> None:
    """``run(b)`` for every trial b < size: in the calling thread for one, else spread over
    numba's thread count (:func:`numba.get_num_threads`); the kernel releases the GIL."""
    workers = min(size, numba.get_num_threads())
    if workers == 1:
        for b in range(size):
            run(b)
        return
    list(_thread_pool(workers).map(run, range(size)))


@cache
def _thread_pool(workers: int) -> ThreadPoolExecutor:
    """One pool per size, kept for the process: a refinement simulates hundreds of small
    batches, and would otherwise start and join threads for each.  A forked child forgets the
    parent's pools (their threads do not survive the fork) and starts its own."""
    return ThreadPoolExecutor(workers, thread_name_prefix="shipid-simulate")


os.register_at_fork(after_in_child=_thread_pool.cache_clear)


class SimulationDiverged(InputError):
    """A simulation whose state ran away (sailing backwards or at twice its first speed) and
    stopped being finite; ``head`` holds the samples before it ran away (None with fewer than
    two), for what the model predicted until then."""

    def __init__(self, message: str, head: Trial | None) -> None:
        super().__init__(message)
        self.head = head


def _to_trial(time: NDArray[np.float64], samples: NDArray[np.float64], name: str) -> Trial:
    speed = np.hypot(samples[:, 3], samples[:, 4])
    data = np.column_stack([time, samples, speed])
    assert data.shape[1] == len(COLUMNS)
    finite = np.all(np.isfinite(data), axis=1)
    if not np.all(finite):
        end, where = _divergence(data, finite)
        raise SimulationDiverged(
            f"simulation of {name} diverged: {where}",
            Trial(data[:end], name=name) if end >= 2 else None,
        )
    return Trial(data, name=name)


def _divergence(data: NDArray[np.float64], finite: NDArray[np.bool_]) -> tuple[int, str]:
    """Where a simulated record (rows of :data:`~shipid.trial.COLUMNS`) ran away (sailing
    backwards or at twice its first speed; else its last finite sample), and what it says."""
    bad = int(np.argmin(finite))
    where = f"non-finite state from t = {data[bad, 0]:.6g} s"
    if bad == 0:
        return 0, where
    head = {name: data[:bad, k] for k, name in enumerate(COLUMNS)}
    away = np.flatnonzero((head["u"] < 0.0) | (head["U"] > 2.0 * head["U"][0]))
    k, what = (int(away[0]), "ran away") if away.size else (bad - 1, "last finite")
    return k, (
        f"{where}; {what} at t = {head['t'][k]:.6g} s with u = {head['u'][k]:.3g} m/s, "
        f"v = {head['v'][k]:.3g} m/s, r = {math.degrees(head['r'][k]):.3g} deg/s"
    )

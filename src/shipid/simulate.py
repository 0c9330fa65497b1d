"""Fast, batched simulation of manoeuvres with the Abkowitz model.

Integration is classical fourth-order Runge-Kutta at a fixed step no larger than
``max_step`` (default 0.05 s), chosen so that every output sample falls on a step; the output
is the state at the samples ``t = k / rate`` for ``0 <= t < duration``.  Rudder orders and
zig-zag reversals split the step at their exact times (the reversal found on the cubic Hermite
heading curve of the step), so results do not depend on where the steps fall.  The kernel is
compiled with numba and runs a batch of (coefficient set, manoeuvre) pairs in parallel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from shipid.errors import InputError
from shipid.manoeuvres import (
    Manoeuvre,
    RudderSequence,
    Turning,
    ZigZag,
    side_sign,
    validate_against_limit,
)
from shipid.model import N_STATES, ship_parameters, state_derivative
from shipid.ship import Ship
from shipid.terms import COEFFICIENT_NAMES
from shipid.trial import COLUMNS, Trial

_SCHEDULE, _ZIGZAG = 0, 1
_HOLD, _LINEAR = 0, 1
_TIME_TOLERANCE = 1e-9  # s: a rudder order at t is applied at a step starting within this of t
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
        kind=np.array([_ZIGZAG if isinstance(m, ZigZag) else _SCHEDULE for m in manoeuvres]),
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
                _LINEAR if isinstance(m, RudderSequence) and m.interpolation == "linear" else _HOLD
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


@njit(cache=True)
def _segment_command(
    t: float,
    j: int,
    knot_time: NDArray[np.float64],
    knot_value: NDArray[np.float64],
    n_knots: int,
    interpolation: int,
) -> float:
    """Scheduled command (rad) at t on segment j (the last knot at or before t; -1: none)."""
    if j < 0:
        return 0.0
    if interpolation == _HOLD or j == n_knots - 1:
        return knot_value[j]
    fraction = (t - knot_time[j]) / (knot_time[j + 1] - knot_time[j])
    return knot_value[j] + fraction * (knot_value[j + 1] - knot_value[j])


@njit(cache=True)
def _last_knot_at(t: float, j: int, knot_time: NDArray[np.float64], n_knots: int) -> int:
    """Advance the segment index j past every knot at or before t."""
    while j + 1 < n_knots and knot_time[j + 1] <= t + _TIME_TOLERANCE:
        j += 1
    return j


@njit(cache=True)
def _rk4_step(state, h, command, coef, params, work):
    """Advance ``state`` in place by one RK4 step h (s); ``command`` is (start, mid, end), rad.

    ``work`` is scratch of shape (6, 16): rows k1..k4, the stage state and the monomials.
    """
    n = state.shape[0]
    k1, k2, k3, k4, monomials = work[0], work[1], work[2], work[3], work[5]
    stage = work[4, :n]
    state_derivative(state, command[0], coef, params, k1, monomials)
    for i in range(n):
        stage[i] = state[i] + 0.5 * h * k1[i]
    state_derivative(stage, command[1], coef, params, k2, monomials)
    for i in range(n):
        stage[i] = state[i] + 0.5 * h * k2[i]
    state_derivative(stage, command[1], coef, params, k3, monomials)
    for i in range(n):
        stage[i] = state[i] + h * k3[i]
    state_derivative(stage, command[2], coef, params, k4, monomials)
    for i in range(n):
        state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def _crossing_fraction(
    psi0: float, r0: float, psi1: float, r1: float, h: float, target: float, sign: float
) -> float:
    """Fraction of a step at which the cubic Hermite heading curve reaches ``target`` (rad).

    ``sign * (psi - target)`` is negative at the start of the step and >= 0 at its end.
    """
    low, high = 0.0, 1.0
    for _ in range(60):
        s = 0.5 * (low + high)
        s2, s3 = s * s, s * s * s
        psi = (
            (2 * s3 - 3 * s2 + 1) * psi0
            + (s3 - 2 * s2 + s) * h * r0
            + (-2 * s3 + 3 * s2) * psi1
            + (s3 - s2) * h * r1
        )
        if sign * (psi - target) >= 0.0:
            high = s
        else:
            low = s
    return high


@njit(cache=True)
def _integrate_one(
    initial,
    coef,
    params,
    kind,
    execute_time,
    zz_rudder,
    zz_direction,
    zz_heading,
    zz_reference,
    knot_time,
    knot_value,
    n_knots,
    interpolation,
    h,
    stride,
    out,
):
    """Integrate one manoeuvre; write samples (x, y, psi, u, v, r, delta, delta_c) into ``out``.

    Rudder orders (schedule knots, the zig-zag execute) and the zig-zag reversals split the
    RK4 step at their exact times, so results do not depend on where the steps fall.
    """
    n_out = out.shape[0]
    state = initial.copy()
    saved = np.empty_like(state)
    work = np.empty((6, 16))
    command = np.zeros(3)
    j = -1  # schedule segment: last knot at or before the current time
    zz_started, zz_command, zz_sign, zz_target = False, 0.0, zz_direction, 0.0
    total_steps = (n_out - 1) * stride
    t = 0.0
    for step in range(total_steps + 1):
        t = step * h
        if step % stride == 0:
            j = _last_knot_at(t, j, knot_time, n_knots)
            if kind == _ZIGZAG and not zz_started and t >= execute_time - _TIME_TOLERANCE:
                reference = state[5] if math.isnan(zz_reference) else zz_reference
                zz_started, zz_command, zz_target = (
                    True,
                    zz_rudder,
                    reference + zz_sign * zz_heading,
                )
            row = out[step // stride]
            row[0], row[1], row[2] = state[3], state[4], state[5]
            row[3], row[4], row[5] = params[1] + state[0], state[1], state[2]
            row[6] = state[6]
            row[7] = (
                zz_command
                if kind == _ZIGZAG
                else _segment_command(t, j, knot_time, knot_value, n_knots, interpolation)
            )
        if step == total_steps:
            break
        t_end = (step + 1) * h
        t_a = t
        while t_a < t_end - _TIME_TOLERANCE:
            j = _last_knot_at(t_a, j, knot_time, n_knots)
            if kind == _ZIGZAG and not zz_started and t_a >= execute_time - _TIME_TOLERANCE:
                reference = state[5] if math.isnan(zz_reference) else zz_reference
                zz_started, zz_command, zz_target = (
                    True,
                    zz_rudder,
                    reference + zz_sign * zz_heading,
                )
            t_b = t_end
            if j + 1 < n_knots and knot_time[j + 1] < t_b - _TIME_TOLERANCE:
                t_b = knot_time[j + 1]
            if kind == _ZIGZAG and not zz_started and execute_time < t_b - _TIME_TOLERANCE:
                t_b = execute_time
            if kind == _ZIGZAG:
                command[0] = command[1] = command[2] = zz_command
            else:
                command[0] = _segment_command(t_a, j, knot_time, knot_value, n_knots, interpolation)
                command[1] = _segment_command(
                    0.5 * (t_a + t_b), j, knot_time, knot_value, n_knots, interpolation
                )
                command[2] = _segment_command(t_b, j, knot_time, knot_value, n_knots, interpolation)
            saved[:] = state
            _rk4_step(state, t_b - t_a, command, coef, params, work)
            if zz_started and zz_sign * (state[5] - zz_target) >= 0.0:
                fraction = _crossing_fraction(
                    saved[5], saved[2], state[5], state[2], t_b - t_a, zz_target, zz_sign
                )
                t_b = t_a + fraction * (t_b - t_a)
                state[:] = saved
                _rk4_step(state, t_b - t_a, command, coef, params, work)
                zz_command, zz_sign = -zz_command, -zz_sign
                zz_target += 2.0 * zz_sign * zz_heading
            t_a = t_b


@njit(cache=True, parallel=True)
def _integrate_batch(
    initial,
    coef,
    params,
    kind,
    execute_time,
    zz_rudder,
    zz_direction,
    zz_heading,
    zz_reference,
    knot_time,
    knot_value,
    n_knots,
    interpolation,
    h,
    stride,
    out,
):
    for b in prange(out.shape[0]):
        _integrate_one(
            initial[b],
            coef[b],
            params,
            kind[b],
            execute_time[b],
            zz_rudder[b],
            zz_direction[b],
            zz_heading[b],
            zz_reference[b],
            knot_time[b],
            knot_value[b],
            n_knots[b],
            interpolation[b],
            h,
            stride,
            out[b],
        )


def _positive(value: float, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a positive number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise InputError(f"{what} must be a positive number, got {value!r}")
    return number


def _coefficient_sets(ship: Ship, coefficients: ArrayLike | None) -> NDArray[np.float64]:
    if coefficients is None:
        return ship.coefficient_vector()[None, :]
    sets = np.atleast_2d(np.asarray(coefficients, dtype=float))
    if sets.ndim != 2 or sets.shape[1] != len(COEFFICIENT_NAMES):
        raise InputError(
            f"coefficients must have shape (n_sets, {len(COEFFICIENT_NAMES)}), got {sets.shape}"
        )
    if not np.all(np.isfinite(sets)):
        raise InputError("coefficients contain NaN or infinite values")
    return sets


def simulate(
    ship: Ship,
    manoeuvre: Manoeuvre | Sequence[Manoeuvre],
    *,
    duration: float = 300.0,
    rate: float = 2.0,
    coefficients: ArrayLike | None = None,
    max_step: float = 0.05,
) -> Trial | list[Trial]:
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
    coefficients : array_like, shape (40,) or (n_sets, 40), optional
        Coefficient vectors in :data:`shipid.terms.TERMS` order replacing the ship's.
        Manoeuvres and coefficient sets pair up like numpy broadcasting: one of either is
        used with every one of the other, otherwise their counts must match.
    max_step : float
        Largest RK4 step, s.

    Returns
    -------
    Trial or list of Trial
        A single trial when one manoeuvre and at most one coefficient vector were given.
    """
    single = not isinstance(manoeuvre, Sequence) and (
        coefficients is None or np.ndim(coefficients) == 1
    )
    manoeuvres = list(manoeuvre) if isinstance(manoeuvre, Sequence) else [manoeuvre]
    sets = _coefficient_sets(ship, coefficients)
    trials = _simulate_batch(ship, manoeuvres, sets, duration, rate, max_step)
    return trials[0] if single else trials


def _simulate_batch(
    ship: Ship,
    manoeuvres: list[Manoeuvre],
    sets: NDArray[np.float64],
    duration: float,
    rate: float,
    max_step: float,
) -> list[Trial]:
    duration = _positive(duration, "duration")
    rate = _positive(rate, "rate")
    max_step = _positive(max_step, "max_step")
    if not manoeuvres:
        raise InputError("no manoeuvre to simulate")
    for m in manoeuvres:
        validate_against_limit(m, ship.rudder.max_angle)
    size = max(len(manoeuvres), len(sets))
    if len(manoeuvres) not in (1, size) or len(sets) not in (1, size):
        raise InputError(
            f"{len(manoeuvres)} manoeuvres and {len(sets)} coefficient sets cannot be paired"
        )
    manoeuvres = manoeuvres * (size // len(manoeuvres))
    sets = np.ascontiguousarray(np.broadcast_to(sets, (size, sets.shape[1])))
    n_samples = math.floor(duration * rate - 1e-9) + 1
    interval = 1.0 / rate
    stride = max(1, math.ceil(interval / max_step - 1e-9))
    starboard = np.sign(sets[:, COEFFICIENT_NAMES.index("Nd")])
    if np.any(starboard == 0):
        raise InputError("coefficient Nd is zero: the rudder cannot turn the ship")
    enc = _encode(manoeuvres, starboard)
    out = np.empty((size, n_samples, _N_OUTPUT))
    _integrate_batch(
        np.zeros((size, N_STATES)),
        sets,
        ship_parameters(ship),
        enc.kind,
        enc.execute_time,
        enc.zigzag_rudder,
        enc.zigzag_direction,
        enc.zigzag_heading,
        enc.zigzag_reference,
        enc.knot_time,
        enc.knot_value,
        enc.n_knots,
        enc.interpolation,
        interval / stride,
        stride,
        out,
    )
    time = np.linspace(0.0, (n_samples - 1) * interval, n_samples)
    return [_to_trial(time, out[b], manoeuvres[b].label) for b in range(size)]


def _to_trial(time: NDArray[np.float64], samples: NDArray[np.float64], name: str) -> Trial:
    speed = np.hypot(samples[:, 3], samples[:, 4])
    data = np.column_stack([time, samples, speed])
    assert data.shape[1] == len(COLUMNS)
    if not np.all(np.isfinite(data)):
        raise InputError(f"simulation of {name} diverged (non-finite state)")
    return Trial(data, name=name)

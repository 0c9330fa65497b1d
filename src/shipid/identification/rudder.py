"""The commanded rudder between samples, reconstructed from a trial and the actuator's dynamics.

A trial samples the commanded rudder ``delta_c`` at, say, 2 Hz, so a rudder order (a zig-zag
reversal, a turn's execute) is only known to lie between two samples.  Replaying the record with
a zero-order hold on ``delta_c`` shifts every order by up to one sample; interpolating ``delta``
linearly cuts the corners of the actuator's ramps.  Either error is large next to what an
output-error fit resolves, and the fit chases it (``../shared/notes/identification.md``).

The actuator is known (:class:`shipid.ship.RudderLimits`): the command is saturated, and the
actual angle follows it as a first-order lag of time constant T with its rate clipped at
``max_rate``.  After an order at time t0 the angle is therefore a known function of t0 alone:
it ramps at exactly ``max_rate`` from its value at t0 until within ``T * max_rate`` of the
command, then approaches it exponentially.  Each order's time is solved by least squares of the
measured ``delta`` samples up to the next order against that response (all samples share the
same sensitivity to t0, so noise on ``delta`` averages out over the ramp).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from shipid.manoeuvres import RudderSequence
from shipid.ship import RudderLimits
from shipid.trial import Trial


def actuator_response(
    start: float, command: float, elapsed: NDArray[np.float64], rudder: RudderLimits
) -> NDArray[np.float64]:
    """Actual rudder angle (rad) ``elapsed`` seconds (array) after a constant command began.

    Parameters
    ----------
    start : float
        Actual angle when the command began, rad.
    command : float
        Commanded angle, rad (saturated at ``rudder.max_angle``).
    elapsed : ndarray
        Times since the command began, s, >= 0.
    rudder : RudderLimits
    """
    target = min(max(command, -rudder.max_angle), rudder.max_angle)
    error = target - start
    band = rudder.time_constant * rudder.max_rate  # |error| below which the lag is linear
    ramp = _ramp_duration(start, command, rudder)
    sign = math.copysign(1.0, error)
    linear_error = error if ramp == 0.0 else sign * band
    lagged = target - linear_error * np.exp(-(elapsed - ramp) / rudder.time_constant)
    return np.where(elapsed <= ramp, start + sign * rudder.max_rate * elapsed, lagged)


def _ramp_duration(start: float, command: float, rudder: RudderLimits) -> float:
    """Time (s) the actuator spends at its rate limit after a command ``command`` from ``start``."""
    target = min(max(command, -rudder.max_angle), rudder.max_angle)
    band = rudder.time_constant * rudder.max_rate
    return max(abs(target - start) - band, 0.0) / rudder.max_rate


def rudder_orders(trial: Trial) -> list[tuple[int, float]]:
    """Sample indices where ``delta_c`` changes and the new command (rad), in time order.

    An order reported at sample k happened in ``(t[k-1], t[k]]``; one at sample 0 (a command
    already non-zero) happened at the start of the record.
    """
    command = trial.delta_c
    changed = np.flatnonzero(np.diff(command) != 0) + 1
    first = [0] if command[0] != 0 else []
    return [(int(k), float(command[k])) for k in (*first, *changed)]


def reconstruct_rudder(trial: Trial, rudder: RudderLimits) -> RudderSequence:
    """The commanded rudder of ``trial`` with each order at its solved exact time.

    Parameters
    ----------
    trial : Trial
        Measured record; ``delta_c`` exact (as logged), ``delta`` possibly noisy.
    rudder : RudderLimits
        The ship's actuator.

    Returns
    -------
    RudderSequence
        Orders at times (s, from the trial's first sample) with ``"previous"`` hold; simulated
        from the trial's first state it reproduces the measured ``delta``.
    """
    time = trial.t - trial.t[0]
    delta = trial.delta
    orders = rudder_orders(trial)
    times: list[float] = []
    state_time, state_angle, state_command = 0.0, float(delta[0]), 0.0
    for n, (k, command) in enumerate(orders):
        stop = orders[n + 1][0] if n + 1 < len(orders) else len(time)
        low = time[k - 1] if k > 0 else 0.0
        order_time = _solve_order_time(
            (state_time, state_angle, state_command),
            command,
            time[k:stop],
            delta[k:stop],
            (low, time[k]),
            rudder,
        )
        before = actuator_response(
            state_angle, state_command, np.array([order_time - state_time]), rudder
        )
        state_time, state_angle, state_command = order_time, float(before[0]), command
        times.append(order_time)
    if not times:
        return RudderSequence(np.array([0.0]), np.array([0.0]), name=trial.name)
    return RudderSequence(np.array(times), np.array([c for _, c in orders]), name=trial.name)


def _solve_order_time(
    previous: tuple[float, float, float],
    command: float,
    sample_time: NDArray[np.float64],
    measured: NDArray[np.float64],
    bracket: tuple[float, float],
    rudder: RudderLimits,
) -> float:
    """Least-squares order time in ``bracket`` (s) given the actuator state before it.

    ``previous`` is (time s, actual angle rad, command rad) of the last order (or the start).
    """
    since, angle, held = previous
    low, high = bracket
    if high <= low:
        return float(high)
    earliest = actuator_response(angle, held, np.array([low - since]), rudder)[0]
    ramp = _ramp_duration(float(earliest), command, rudder)
    on_ramp = sample_time <= low + ramp  # surely on the ramp whatever the order time
    if np.any(on_ramp):
        sample_time, measured = sample_time[on_ramp], measured[on_ramp]

    def mismatch(order_time: float) -> float:
        at_order = actuator_response(angle, held, np.array([order_time - since]), rudder)[0]
        model = actuator_response(float(at_order), command, sample_time - order_time, rudder)
        return float(np.sum((model - measured) ** 2))

    found = minimize_scalar(
        mismatch, bounds=(low, high), method="bounded", options={"xatol": 1e-12}
    )
    return float(found.x)

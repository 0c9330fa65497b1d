"""Clean Mariner trials *not* produced by shipid's simulator: the independent-clean-data target.

The same model (:func:`shipid.dynamics.state_derivative`: the Abkowitz forces, masses and the
rate-limited rudder actuator) integrated by another integrator, scipy's ``solve_ivp`` DOP853
with tight tolerances, between rudder orders.  A zig-zag's reversal is ordered at the first
multiple of ``ORDER_GRID`` (0.025 s) after the heading change reaches its target, and every
first order is off the 0.5 s sample grid, so neither the orders nor the integrator's steps
line up with the samples or with shipid's RK4 steps.  Sampled at 2 Hz.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from shipid.dynamics import ship_parameters, state_derivative
from shipid.ship import Ship
from shipid.trial import Trial

ORDER_GRID = 0.025
"""s: rudder orders happen on this time grid."""

TOLERANCE = {"rtol": 1e-11, "atol": 1e-12}


def manoeuvres() -> list[tuple[str, float, float, float]]:
    """(name, rudder rad, heading change rad (0: a turn), first order time s): the paper's
    training set (35 deg turn, 10/10, 15/15, 20/20 zig-zags), first orders off the grid."""
    rad = math.radians
    return [
        ("turning_35", rad(35), 0.0, 1.675),
        ("zigzag_10_10", rad(10), rad(10), 2.325),
        ("zigzag_15_15", rad(15), rad(15), 1.125),
        ("zigzag_20_20", rad(20), rad(20), 3.775),
    ]


def independent_trials(ship: Ship, duration: float, rate: float = 2.0) -> list[Trial]:
    """The :func:`manoeuvres` of ``ship`` (its own coefficients), ``duration`` s each."""
    return [_trial(ship, *spec, duration, rate) for spec in manoeuvres()]


def _trial(
    ship: Ship,
    name: str,
    rudder: float,
    heading: float,
    first_order: float,
    duration: float,
    rate: float,
) -> Trial:
    """One manoeuvre: straight at U0 until ``first_order`` (s), then the turn or zig-zag."""
    model = (ship.coefficient_vector(), *ship.model.kernel_tables(), ship_parameters(ship))
    starboard = math.copysign(1.0, ship.coefficients["Nd"])  # N = Nd delta > 0 turns to starboard
    times = np.arange(round(duration * rate)) / rate
    samples = np.zeros((len(times), 8))  # the 7 states, then the command
    state, t, command, direction = np.zeros(7), 0.0, 0.0, 1.0
    order: float | None = first_order
    while t < times[-1]:
        if order is not None:  # hold the command until the order, then give it
            state = _piece(model, command, (t, order), state, times, samples, None)[1]
            t, order, command = order, None, direction * starboard * rudder
            continue
        target = direction * heading if heading else None
        t_end, state = _piece(model, command, (t, times[-1]), state, times, samples, target)
        if t_end < times[-1]:  # the heading change reached: reverse at the next grid time
            direction = -direction
            order = math.ceil(t_end / ORDER_GRID - 1e-9) * ORDER_GRID
        t = t_end
    return _to_trial(name, times, samples, ship)


def _piece(
    model: tuple,
    command: float,
    span: tuple[float, float],
    state: np.ndarray,
    times: np.ndarray,
    samples: np.ndarray,
    target: float | None,
) -> tuple[float, np.ndarray]:
    """Integrate ``model`` (coefficients, powers, equation, params) over ``span`` (s) with a
    constant command (rad), filling the samples inside (states, command); stop where the
    heading reaches ``target`` (rad) when given.  The end time and state."""
    if span[1] <= span[0]:
        return span[0], state
    out = np.empty(7)

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        state_derivative(y, command, *model, out)
        return out.copy()

    events = None
    if target is not None:

        def events(_t: float, y: np.ndarray) -> float:
            return y[5] - target

        events.terminal = True  # type: ignore[attr-defined]
    solution = solve_ivp(
        f, span, state, method="DOP853", dense_output=True, events=events, **TOLERANCE
    )
    end = float(solution.t[-1])
    inside = (times >= span[0]) & (times <= end)
    if np.any(inside):
        samples[inside, :7] = solution.sol(times[inside]).T
        samples[inside, 7] = command
    return end, solution.y[:, -1]


def _to_trial(name: str, times: np.ndarray, samples: np.ndarray, ship: Ship) -> Trial:
    du, v, r, x, y, psi, delta, command = samples.T
    u = ship.U0 + du
    columns = {"t": times, "x": x, "y": y, "psi": psi, "u": u, "v": v, "r": r, "delta": delta}
    columns |= {"delta_c": command, "U": np.hypot(u, v)}
    return Trial.from_columns(columns, name=name, source=f"independent trial {name}")

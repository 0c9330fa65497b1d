"""The 3-DOF nonlinear Abkowitz model: the right-hand side of the equations of motion.

Units and conventions (SI and radians throughout):

* State vector, shape (7,): ``[du, v, r, x, y, psi, delta]`` with du = u - U0 the surge speed
  perturbation (m/s), v the sway speed (m/s, positive to starboard), r the yaw rate (rad/s,
  positive turning to starboard), x, y the earth-frame position (m; x along the initial
  heading psi = 0, y to starboard of it), psi the heading (rad), delta the actual rudder
  angle (rad, the model's sign: for the Mariner positive delta turns the ship to port).
* Forces: the paper's eqs. (2)-(4), evaluated from the term table of :mod:`shipid.terms` in the
  prime system nondimensionalised by the *instantaneous* speed U = sqrt((U0 + du)^2 + v^2):
  u' = du/U, v' = v/U, r' = r L/U.
* Accelerations: du/dt = X' (U^2/L) / m11 and [dv/dt, L dr/dt] = M^-1 [Y', N'] (U^2/L), with
  M = [[m22, m23], [m32, m33]] from :attr:`shipid.ship.Ship.mass_matrix`.
* Rudder: the command is saturated at +/- max_angle; the actual angle follows it as a first
  order lag of time constant T whose rate is clipped at +/- max_rate.

Reference: Chislett & Strom-Tejsen (1965); Fossen's Marine Systems Simulator, ``mariner.m``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from shipid.ship import Ship
from shipid.terms import equation_index, powers_table

STATE_NAMES: tuple[str, ...] = ("du", "v", "r", "x", "y", "psi", "delta")
N_STATES = len(STATE_NAMES)

# Flat indices of each term's four factors in the monomial table of ``primed_forces``
# (row-major (variable, power) with powers 0..3), and the term ranges of X, Y and N.
_FACTOR_INDEX = powers_table() + np.arange(0, 16, 4)
_equation_of_term = equation_index()
_EQUATION_BOUNDS = np.searchsorted(_equation_of_term, np.arange(4))
assert np.all(np.diff(_equation_of_term) >= 0), "the term table must be ordered X, Y, N"


def ship_parameters(ship: Ship) -> NDArray[np.float64]:
    """Pack the ship's constants for the compiled kernels, shape (10,).

    ``[L, U0, m11, m22, m23, m32, m33, max_angle, max_rate, time_constant]``
    """
    mass = ship.mass_matrix
    rudder = ship.rudder
    return np.array(
        [
            ship.L,
            ship.U0,
            mass[0, 0],
            mass[1, 1],
            mass[1, 2],
            mass[2, 1],
            mass[2, 2],
            rudder.max_angle,
            rudder.max_rate,
            rudder.time_constant,
        ]
    )


@njit(cache=True)
def _fill_monomials(
    up: float, vp: float, rp: float, delta: float, out: NDArray[np.float64]
) -> None:
    """Powers 0..3 of u', v', r', delta into ``out`` (shape (16,)), row-major (variable, power)."""
    for i, value in enumerate((up, vp, rp, delta)):
        out[4 * i] = 1.0
        out[4 * i + 1] = value
        out[4 * i + 2] = value * value
        out[4 * i + 3] = value * value * value


@njit(cache=True)
def _term_sum(
    first: int, stop: int, coef: NDArray[np.float64], monomials: NDArray[np.float64]
) -> float:
    total = 0.0
    for k in range(first, stop):
        f = _FACTOR_INDEX[k]
        total += coef[k] * monomials[f[0]] * monomials[f[1]] * monomials[f[2]] * monomials[f[3]]
    return total


@njit(cache=True)
def primed_forces(
    du: float,
    v: float,
    r: float,
    delta: float,
    coef: NDArray[np.float64],
    params: NDArray[np.float64],
    monomials: NDArray[np.float64],
) -> tuple[float, float, float]:
    """Nondimensional X', Y', N' of eqs. (2)-(4) at one state (du, v in m/s, r in rad/s).

    ``coef`` has shape (40,) in term order; ``monomials`` is scratch space of shape (16,).
    """
    length, u_nominal = params[0], params[1]
    speed = math.sqrt((u_nominal + du) ** 2 + v * v)
    _fill_monomials(du / speed, v / speed, r * length / speed, delta, monomials)
    bounds = _EQUATION_BOUNDS
    return (
        _term_sum(bounds[0], bounds[1], coef, monomials),
        _term_sum(bounds[1], bounds[2], coef, monomials),
        _term_sum(bounds[2], bounds[3], coef, monomials),
    )


@njit(cache=True)
def state_derivative(
    state: NDArray[np.float64],
    delta_c: float,
    coef: NDArray[np.float64],
    params: NDArray[np.float64],
    out: NDArray[np.float64],
    monomials: NDArray[np.float64],
) -> None:
    """Write d(state)/dt into ``out`` (shape (7,)) for the rudder command ``delta_c`` (rad).

    ``coef`` is the coefficient vector, shape (40,), in :data:`shipid.terms.TERMS` order,
    ``params`` the output of :func:`ship_parameters` and ``monomials`` scratch of shape (16,).
    """
    length, u_nominal = params[0], params[1]
    m11, m22, m23, m32, m33 = params[2], params[3], params[4], params[5], params[6]
    max_angle, max_rate, time_constant = params[7], params[8], params[9]
    du, v, r, psi, delta = state[0], state[1], state[2], state[5], state[6]
    x_force, y_force, n_moment = primed_forces(du, v, r, delta, coef, params, monomials)
    u_total = u_nominal + du
    scale = (u_total * u_total + v * v) / length  # U^2 / L
    det = m22 * m33 - m23 * m32
    out[0] = x_force * scale / m11
    out[1] = (m33 * y_force - m23 * n_moment) * scale / det
    out[2] = (-m32 * y_force + m22 * n_moment) * scale / (det * length)
    cos_psi, sin_psi = math.cos(psi), math.sin(psi)
    out[3] = u_total * cos_psi - v * sin_psi
    out[4] = u_total * sin_psi + v * cos_psi
    out[5] = r
    command = min(max(delta_c, -max_angle), max_angle)
    out[6] = min(max((command - delta) / time_constant, -max_rate), max_rate)

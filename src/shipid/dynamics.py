"""The compiled 3-DOF Abkowitz model: equations of motion, their RK4 integration and its
forward sensitivities.

Every kernel of the model lives in this one module: numba's on-disk cache tracks only the
source file of each function, so kernels calling kernels in other files would keep stale
copies (the state estimator's self-contained kernel lives with it).

Units and conventions (SI and radians throughout):

* State vector, shape (7,): ``[du, v, r, x, y, psi, delta]`` with du = u - U0 the surge speed
  perturbation (m/s), v the sway speed (m/s, positive to starboard), r the yaw rate (rad/s,
  positive turning to starboard), x, y the earth-frame position (m; x along the initial
  heading psi = 0, y to starboard of it), psi the heading (rad), delta the actual rudder
  angle (rad, the model's sign: for the Mariner positive delta turns the ship to port).
* Forces: the paper's eqs. (2)-(4) in the prime system, a sum of coefficient times monomial
  of (u', v', r', delta) given by the term tables ``powers`` (n_terms, 4) int64 exponents and
  ``equation`` (n_terms,) int64, 0/1/2 for X/Y/N (:func:`shipid.terms.kernel_tables`).
  Nondimensionalised by the speed U: the *instantaneous* U = sqrt((U0 + du)^2 + v^2)
  (speed scaling 0) or the nominal U0 (speed scaling 1); u' = du/U, v' = v/U, r' = r L/U.
* Accelerations: du/dt = X' (U^2/L) / m11 and [dv/dt, L dr/dt] = M^-1 [Y', N'] (U^2/L), with
  M = [[m22, m23], [m32, m33]] from :attr:`shipid.ship.Ship.mass_matrix`.
* Rudder: the command is saturated at +/- max_angle; the actual angle follows it as a first
  order lag of time constant T whose rate is clipped at +/- max_rate.
* Integration: classical RK4; rudder orders, zig-zag reversals and the ends of the rudder's
  rate-limited ramps split the step at their exact time (see :func:`integrate_one`).
* Sensitivities (optional): the derivatives of the state with respect to the n_terms
  coefficients and the 7 initial states (columns in that order), propagated through the same
  RK4 stages (the exact derivative of the discrete map), including the zig-zag reversal time,
  differentiated implicitly through its Hermite crossing equation, and the ramp's end time,
  which moves with the rudder angle at its order.

Reference: Chislett & Strom-Tejsen (1965); Fossen's Marine Systems Simulator, ``mariner.m``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from shipid.model import SPEED_SCALINGS
from shipid.ship import Ship

STATE_NAMES: tuple[str, ...] = ("du", "v", "r", "x", "y", "psi", "delta")
N_STATES = len(STATE_NAMES)
SCHEDULE, ZIGZAG = 0, 1  # manoeuvre kinds
HOLD, LINEAR = 0, 1  # interpolation of a rudder schedule between its knots
_TIME_TOLERANCE = 1e-9  # s: a rudder order at t is applied at a step starting within this of t


def ship_parameters(ship: Ship) -> NDArray[np.float64]:
    """Pack the ship's constants for the compiled kernels, shape (11,).

    ``[L, U0, m11, m22, m23, m32, m33, max_angle, max_rate, time_constant, speed_scaling]``
    (speed_scaling 0: instantaneous speed, 1: the nominal speed U0).
    """
    scaling = ship.model.speed_scaling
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
            float(SPEED_SCALINGS.index(scaling)),
        ]
    )


# Whole-array comparisons and array-to-array assignments are written as loops in these kernels:
# numba compiles them, with their shape checks and error messages, in seconds
# (benchmarks/bench_compile.py).


@njit(cache=True, error_model="numpy")
def _monomial_tree(powers):
    """The term set's monomials as a tree: node 0 is 1, node m is node ``parent[m]`` times
    variable ``var[m]`` (0..3: u', v', r', delta); ``term_node[k]`` is term k's monomial.

    Shared monomials (e.g. Yv and Nv) and shared factors are evaluated once.
    """
    n_terms = powers.shape[0]
    size = 1
    for k in range(n_terms):
        for v in range(4):
            size += powers[k, v]
    exponents = np.zeros((size, 4), np.int64)
    parent, var = np.zeros(size, np.int64), np.zeros(size, np.int64)
    term_node = np.empty(n_terms, np.int64)
    n, walk = 1, np.zeros(4, np.int64)
    for k in range(n_terms):
        node = 0
        for v in range(4):
            walk[v] = 0
        for v in range(4):
            for _ in range(powers[k, v]):
                walk[v] += 1
                found = _node_of(exponents, n, walk)
                if found < 0:
                    for w in range(4):
                        exponents[n, w] = walk[w]
                    parent[n], var[n], found = node, v, n
                    n += 1
                node = found
        term_node[k] = node
    return parent[:n], var[:n], term_node


@njit(cache=True, error_model="numpy")
def _node_of(exponents, n, walk):
    """The last of the first ``n`` nodes whose exponents are ``walk``; -1 if none."""
    found = -1
    for m in range(n):
        if (
            exponents[m, 0] == walk[0]
            and exponents[m, 1] == walk[1]
            and exponents[m, 2] == walk[2]
            and exponents[m, 3] == walk[3]
        ):
            found = m
    return found


@njit(cache=True, error_model="numpy")
def _model(coef, powers, equation):
    """The force model for the kernels from the term tables: ``nodes`` (n_nodes, 6), one row
    per monomial of :func:`_monomial_tree` holding its parent node, its variable (0..3, as
    floats), its X, Y, N coefficients and a slot for its value; and ``term_node`` (n_terms,).

    One array keeps the hot loop free of numba's reference counting of many arrays.
    """
    parent, var, term_node = _monomial_tree(powers)
    nodes = np.zeros((parent.shape[0], 6))
    for m in range(parent.shape[0]):
        nodes[m, 0], nodes[m, 1] = parent[m], var[m]
    for k in range(coef.shape[0]):
        nodes[term_node[k], 2 + equation[k]] += coef[k]
    return nodes, term_node


@njit(cache=True, error_model="numpy")
def _forces(primed, nodes):
    """X', Y', N' of the primed variables ``primed`` = (u', v', r', delta); leaves each
    monomial's value in ``nodes[:, 5]``."""
    nodes[0, 5] = 1.0
    f_x, f_y, f_n = nodes[0, 2], nodes[0, 3], nodes[0, 4]
    for m in range(1, nodes.shape[0]):
        value = nodes[int(nodes[m, 0]), 5] * primed[int(nodes[m, 1])]
        nodes[m, 5] = value
        f_x += nodes[m, 2] * value
        f_y += nodes[m, 3] * value
        f_n += nodes[m, 4] * value
    return f_x, f_y, f_n


@njit(cache=True, error_model="numpy")
def _force_gradient(primed, nodes, dmono, grad):
    """``grad[e, i]`` = dF_e / d(u', v', r', delta)[i] after :func:`_forces` filled the
    monomials; ``dmono`` (n_nodes, 4) is scratch."""
    dmono[0, :] = 0.0
    grad[:] = 0.0
    for m in range(1, nodes.shape[0]):
        p, v = int(nodes[m, 0]), int(nodes[m, 1])
        for i in range(4):
            dmono[m, i] = dmono[p, i] * primed[v]
        dmono[m, v] += nodes[p, 5]
        for e in range(3):
            for i in range(4):
                grad[e, i] += nodes[m, 2 + e] * dmono[m, i]


@njit(cache=True, error_model="numpy")
def polynomial_forces(up, vp, rp, delta, coef, powers, equation):
    """X', Y', N' (nondimensional) of the primed motion variables; coef has shape (n_terms,)."""
    return _forces((up, vp, rp, delta), _model(coef, powers, equation)[0])


@njit(cache=True, error_model="numpy")
def _parameters(params):
    """The :func:`ship_parameters` array as a tuple, the kernels' form."""
    return (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
    )


@njit(cache=True, error_model="numpy")
def _speed(du, v, p):
    """The nondimensionalising speed U (m/s) and dU/d(du), dU/dv; ``p`` from
    :func:`_parameters`."""
    u_total = p[1] + du
    if p[10] == 1.0:
        return p[1], 0.0, 0.0
    speed = math.sqrt(u_total * u_total + v * v)
    return speed, u_total / speed, v / speed


@njit(cache=True, error_model="numpy")
def _rates(y, delta_c, nodes, p):
    """d(state)/dt as a 7-tuple at the state ``y`` (7-tuple) for the command ``delta_c``
    (rad), the :func:`_model` ``nodes`` and the :func:`_parameters` ``p``."""
    length, u_nominal = p[0], p[1]
    m11, m22, m23, m32, m33 = p[2], p[3], p[4], p[5], p[6]
    max_angle, max_rate, time_constant = p[7], p[8], p[9]
    du, v, r, psi, delta = y[0], y[1], y[2], y[5], y[6]
    u_total = u_nominal + du
    speed = _speed(du, v, p)[0]
    x_force, y_force, n_moment = _forces((du / speed, v / speed, r * length / speed, delta), nodes)
    scale = speed * speed / length  # U^2 / L
    det = m22 * m33 - m23 * m32
    cos_psi, sin_psi = math.cos(psi), math.sin(psi)
    command = min(max(delta_c, -max_angle), max_angle)
    return (
        x_force * scale / m11,
        (m33 * y_force - m23 * n_moment) * scale / det,
        (-m32 * y_force + m22 * n_moment) * scale / (det * length),
        u_total * cos_psi - v * sin_psi,
        u_total * sin_psi + v * cos_psi,
        r,
        min(max((command - delta) / time_constant, -max_rate), max_rate),
    )


@njit(cache=True, error_model="numpy")
def state_derivative(state, delta_c, coef, powers, equation, params, out):
    """Write d(state)/dt into ``out`` (shape (7,)) for the rudder command ``delta_c`` (rad).

    ``coef`` is the coefficient vector (n_terms,) of the term tables ``powers``, ``equation``
    (:func:`shipid.terms.kernel_tables`) and ``params`` the output of :func:`ship_parameters`.
    """
    y = (state[0], state[1], state[2], state[3], state[4], state[5], state[6])
    rates = _rates(y, delta_c, _model(coef, powers, equation)[0], _parameters(params))
    for i in range(N_STATES):
        out[i] = rates[i]


@njit(cache=True, error_model="numpy")
def _tangent(state, delta_c, nodes, terms, p, work, sens, out):
    """``out`` (7, P) = d f / d state @ ``sens`` (7, P) + d f / d coefficients (first n_terms
    columns if P = n_terms + 7), f the state derivative at ``state``; ``terms`` is
    (term_node, equation), ``work`` from :func:`_work`."""
    dmono, grad = work[0], work[1]
    term_node, equation = terms
    length, u_nominal = p[0], p[1]
    m11, m22, m23, m32, m33 = p[2], p[3], p[4], p[5], p[6]
    max_angle, max_rate, time_constant = p[7], p[8], p[9]
    du, v, r, psi, delta = state[0], state[1], state[2], state[5], state[6]
    u_total = u_nominal + du
    speed, ds_du, ds_dv = _speed(du, v, p)
    up, vp, rp = du / speed, v / speed, r * length / speed
    forces = _forces((up, vp, rp, delta), nodes)
    _force_gradient((up, vp, rp, delta), nodes, dmono, grad)
    scale = speed * speed / length
    det = m22 * m33 - m23 * m32
    # d(primed variable)/d(du, v) and d(scale)/d(du, v)
    dup = ((1.0 - up * ds_du) / speed, -up * ds_dv / speed)
    dvp = (-vp * ds_du / speed, (1.0 - vp * ds_dv) / speed)
    drp = (-rp * ds_du / speed, -rp * ds_dv / speed)
    dscale = (2.0 * speed * ds_du / length, 2.0 * speed * ds_dv / length)
    for e in range(3):  # grad row e becomes d(F_e scale)/d(du, v, r, delta)
        g_u, g_v, g_r, g_d = grad[e, 0], grad[e, 1], grad[e, 2], grad[e, 3]
        grad[e, 0] = scale * (g_u * dup[0] + g_v * dvp[0] + g_r * drp[0]) + forces[e] * dscale[0]
        grad[e, 1] = scale * (g_u * dup[1] + g_v * dvp[1] + g_r * drp[1]) + forces[e] * dscale[1]
        grad[e, 2] = scale * g_r * length / speed
        grad[e, 3] = scale * g_d
    for i in range(4):  # mix into accelerations: rows du/dt, dv/dt, dr/dt
        g_y, g_n = grad[1, i], grad[2, i]
        grad[0, i] /= m11
        grad[1, i] = (m33 * g_y - m23 * g_n) / det
        grad[2, i] = (-m32 * g_y + m22 * g_n) / (det * length)
    cos_psi, sin_psi = math.cos(psi), math.sin(psi)
    dx_dpsi, dy_dpsi = -u_total * sin_psi - v * cos_psi, u_total * cos_psi - v * sin_psi
    command = min(max(delta_c, -max_angle), max_angle)
    rate = (command - delta) / time_constant
    dd_dd = -1.0 / time_constant if -max_rate < rate < max_rate else 0.0
    for q in range(sens.shape[1]):
        s_u, s_v, s_r, s_psi, s_d = sens[0, q], sens[1, q], sens[2, q], sens[5, q], sens[6, q]
        for i in range(3):
            out[i, q] = grad[i, 0] * s_u + grad[i, 1] * s_v + grad[i, 2] * s_r + grad[i, 3] * s_d
        out[3, q] = cos_psi * s_u - sin_psi * s_v + dx_dpsi * s_psi
        out[4, q] = sin_psi * s_u + cos_psi * s_v + dy_dpsi * s_psi
        out[5, q] = s_r
        out[6, q] = dd_dd * s_d
    n_coef = term_node.shape[0] if sens.shape[1] > N_STATES else 0  # coefficient columns?
    for k in range(n_coef):  # explicit dependence on the coefficients
        value = nodes[term_node[k], 5] * scale
        if equation[k] == 0:
            out[0, k] += value / m11
        elif equation[k] == 1:
            out[1, k] += m33 * value / det
            out[2, k] -= m32 * value / (det * length)
        else:
            out[1, k] -= m23 * value / det
            out[2, k] += m22 * value / (det * length)


@njit(cache=True, error_model="numpy")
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
    if interpolation == HOLD or j == n_knots - 1:
        return knot_value[j]
    fraction = (t - knot_time[j]) / (knot_time[j + 1] - knot_time[j])
    return knot_value[j] + fraction * (knot_value[j + 1] - knot_value[j])


@njit(cache=True, error_model="numpy")
def _segment_commands(t_a, t_b, j, knot_time, knot_value, n_knots, interpolation):
    """The scheduled command (rad) at the start, middle and end of a step from t_a to t_b (s)
    within segment j."""
    return (
        _segment_command(t_a, j, knot_time, knot_value, n_knots, interpolation),
        _segment_command(0.5 * (t_a + t_b), j, knot_time, knot_value, n_knots, interpolation),
        _segment_command(t_b, j, knot_time, knot_value, n_knots, interpolation),
    )


@njit(cache=True, error_model="numpy")
def _last_knot_at(t: float, j: int, knot_time: NDArray[np.float64], n_knots: int) -> int:
    """Advance the segment index j past every knot at or before t."""
    while j + 1 < n_knots and knot_time[j + 1] <= t + _TIME_TOLERANCE:
        j += 1
    return j


@njit(cache=True, error_model="numpy")
def _stage(y, a, k):
    """The RK4 stage state y + a k (7-tuples)."""
    return (
        y[0] + a * k[0],
        y[1] + a * k[1],
        y[2] + a * k[2],
        y[3] + a * k[3],
        y[4] + a * k[4],
        y[5] + a * k[5],
        y[6] + a * k[6],
    )


@njit(cache=True, error_model="numpy")
def _rk4_sum(y, h, k1, k2, k3, k4, i):
    """Component i of the state after an RK4 step of h (s) with stage rates k1..k4."""
    return y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, error_model="numpy")
def _rk4_states(y, h, command, nodes, p):
    """One RK4 step of h (s) from the state ``y`` (7-tuple) for the command (start, mid, end),
    rad: the state after it, the stage states and the stage rates (4-tuples of 7-tuples)."""
    k1 = _rates(y, command[0], nodes, p)
    y2 = _stage(y, 0.5 * h, k1)
    k2 = _rates(y2, command[1], nodes, p)
    y3 = _stage(y, 0.5 * h, k2)
    k3 = _rates(y3, command[1], nodes, p)
    y4 = _stage(y, h, k3)
    k4 = _rates(y4, command[2], nodes, p)
    end = (
        _rk4_sum(y, h, k1, k2, k3, k4, 0),
        _rk4_sum(y, h, k1, k2, k3, k4, 1),
        _rk4_sum(y, h, k1, k2, k3, k4, 2),
        _rk4_sum(y, h, k1, k2, k3, k4, 3),
        _rk4_sum(y, h, k1, k2, k3, k4, 4),
        _rk4_sum(y, h, k1, k2, k3, k4, 5),
        _rk4_sum(y, h, k1, k2, k3, k4, 6),
    )
    return end, (y, y2, y3, y4), (k1, k2, k3, k4)


@njit(cache=True, error_model="numpy")
def _rk4_sensitivities(stages, rates, sens, h, dh, command, nodes, terms, p, work):
    """Advance the sensitivities ``sens`` (7, P) in place through the RK4 step of h (s) whose
    stage states and rates :func:`_rk4_states` returned; ``dh`` (P,) is the derivative of h
    with respect to the columns (non-zero after a zig-zag reversal), ``terms`` (term_node,
    equation), ``work`` from :func:`_work`."""
    kk, stage_sens = work[2], work[3]
    n_sens = sens.shape[1]
    _tangent(stages[0], command[0], nodes, terms, p, work, sens, kk[0])
    for s in range(3):
        a = 0.5 if s < 2 else 1.0
        k = rates[s]
        for i in range(N_STATES):
            k_i = k[i]  # a tuple indexed once, not per column
            for q in range(n_sens):
                stage_sens[i, q] = sens[i, q] + a * (h * kk[s, i, q] + k_i * dh[q])
        c = command[1] if s < 2 else command[2]
        _tangent(stages[s + 1], c, nodes, terms, p, work, stage_sens, kk[s + 1])
    for i in range(N_STATES):
        total = rates[0][i] + 2.0 * rates[1][i] + 2.0 * rates[2][i] + rates[3][i]
        for q in range(n_sens):
            sens[i, q] += (
                h / 6.0 * (kk[0, i, q] + 2.0 * kk[1, i, q] + 2.0 * kk[2, i, q] + kk[3, i, q])
                + total / 6.0 * dh[q]
            )


@njit(cache=True, error_model="numpy")
def _work(n_nodes, n_sens):
    """Scratch of :func:`_rk4_sensitivities`: monomial gradients (n_nodes, 4), force gradient
    (3, 4), stage tangents (4, 7, P), stage sensitivities (7, P)."""
    return (
        np.empty((n_nodes, 4)),
        np.empty((3, 4)),
        np.empty((4, N_STATES, n_sens)),
        np.empty((N_STATES, n_sens)),
    )


@njit(cache=True, error_model="numpy")
def _hermite(s, psi0, r0, psi1, r1, h):
    """Cubic Hermite heading (rad) at fraction s of a step h (s) and its weights."""
    s2, s3 = s * s, s * s * s
    w00, w10, w01, w11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    return w00 * psi0 + w10 * h * r0 + w01 * psi1 + w11 * h * r1, (w00, w10, w01, w11)


@njit(cache=True, error_model="numpy")
def _crossing_fraction(
    psi0: float, r0: float, psi1: float, r1: float, h: float, target: float, sign: float
) -> float:
    """Fraction of a step at which the cubic Hermite heading curve reaches ``target`` (rad).

    ``sign * (psi - target)`` is negative at the start of the step and >= 0 at its end.
    """
    low, high = 0.0, 1.0
    for _ in range(60):
        s = 0.5 * (low + high)
        if sign * (_hermite(s, psi0, r0, psi1, r1, h)[0] - target) >= 0.0:
            high = s
        else:
            low = s
    return high


@njit(cache=True, error_model="numpy")
def _crossing_tangent(s, start, start_sens, end, end_sens, h, dh, dtarget, out):
    """d(fraction)/d(columns) into ``out`` (P,), by implicit differentiation of
    ``hermite(s; psi, r at the step's start and end, h) = target``."""
    psi0, r0, psi1, r1 = start[5], start[2], end[5], end[2]
    s2 = s * s
    slope = (
        (6 * s2 - 6 * s) * psi0
        + (3 * s2 - 4 * s + 1) * h * r0
        + (6 * s - 6 * s2) * psi1
        + (3 * s2 - 2 * s) * h * r1
    )
    w00, w10, w01, w11 = _hermite(s, psi0, r0, psi1, r1, h)[1]
    for p in range(out.shape[0]):
        moved = (
            w00 * start_sens[5, p]
            + w10 * h * start_sens[2, p]
            + w01 * end_sens[5, p]
            + w11 * h * end_sens[2, p]
            + (w10 * r0 + w11 * r1) * dh[p]
        )
        out[p] = (dtarget[p] - moved) / slope


@njit(cache=True, error_model="numpy", nogil=True)
def integrate_one(
    initial,
    coef,
    powers,
    equation,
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
    sens_out,
):
    """Integrate one manoeuvre; write samples (x, y, psi, u, v, r, delta, delta_c) into ``out``
    (n_out, 8) and, when ``sens_out`` (n_out, 7, P) has P = n_terms + 7 columns, the state's
    derivatives with respect to the coefficients and the initial state there (P = 7: to the
    initial state only; P = 0: none).

    Rudder orders (schedule knots, the zig-zag execute), the zig-zag reversals and the ends of
    the rudder's rate-limited ramps (:func:`_ramp_end`; held commands only) split the RK4 step
    at their exact times, so results do not depend on where the steps fall.
    """
    n_out, n_sens = out.shape[0], sens_out.shape[2]
    y = (initial[0], initial[1], initial[2], initial[3], initial[4], initial[5], initial[6])
    sens = np.zeros((N_STATES, n_sens))
    for i in range(N_STATES if n_sens else 0):
        sens[i, n_sens - N_STATES + i] = 1.0
    saved_sens = np.empty_like(sens)
    start_time_sens, step_sens = np.zeros(n_sens), np.zeros(n_sens)
    target_sens, fraction_sens = np.zeros(n_sens), np.zeros(n_sens)
    nodes, term_node = _model(coef, powers, equation)
    terms, par = (term_node, equation), _parameters(params)
    work = _work(nodes.shape[0], n_sens)
    held = kind == ZIGZAG or interpolation == HOLD  # commands constant between orders
    ramp_command, ramp_end, ramp_sens = math.nan, math.inf, np.zeros(n_sens)
    j = -1  # schedule segment: last knot at or before the current time
    zz_started, zz_command, zz_sign, zz_target = False, 0.0, zz_direction, 0.0
    total_steps = (n_out - 1) * stride
    t = 0.0
    for step in range(total_steps + 1):
        t = step * h
        if step % stride == 0:
            j = _last_knot_at(t, j, knot_time, n_knots)
            if kind == ZIGZAG and not zz_started and t >= execute_time - _TIME_TOLERANCE:
                zz_started, zz_command = True, zz_rudder
                zz_target = _zigzag_target(y, sens, zz_reference, zz_sign, zz_heading, target_sens)
            row = out[step // stride]
            row[0], row[1], row[2] = y[3], y[4], y[5]
            row[3], row[4], row[5] = params[1] + y[0], y[1], y[2]
            row[6] = y[6]
            row[7] = (
                zz_command
                if kind == ZIGZAG
                else _segment_command(t, j, knot_time, knot_value, n_knots, interpolation)
            )
            if n_sens:
                _copy_rows(sens, sens_out[step // stride])
        if step == total_steps:
            break
        t_end = (step + 1) * h
        t_a = t
        for p in range(n_sens):  # d t_a / d columns: non-zero after a reversal in this step
            start_time_sens[p] = 0.0
        while t_a < t_end - _TIME_TOLERANCE:
            j = _last_knot_at(t_a, j, knot_time, n_knots)
            if kind == ZIGZAG and not zz_started and t_a >= execute_time - _TIME_TOLERANCE:
                zz_started, zz_command = True, zz_rudder
                zz_target = _zigzag_target(y, sens, zz_reference, zz_sign, zz_heading, target_sens)
            if held:
                ordered = (
                    zz_command
                    if kind == ZIGZAG
                    else _segment_command(t_a, j, knot_time, knot_value, n_knots, interpolation)
                )
                if ordered != ramp_command:  # an order (or the start): a ramp may begin
                    ramp_command = ordered
                    ramp_end, slope = _ramp_end(t_a, ordered, y[6], par)
                    for p in range(n_sens):
                        ramp_sens[p] = start_time_sens[p] + slope * sens[6, p]
            t_b = t_end
            if j + 1 < n_knots and knot_time[j + 1] < t_b - _TIME_TOLERANCE:
                t_b = knot_time[j + 1]
            if kind == ZIGZAG and not zz_started and execute_time < t_b - _TIME_TOLERANCE:
                t_b = execute_time
            at_ramp_end = t_a + _TIME_TOLERANCE < ramp_end < t_b - _TIME_TOLERANCE
            if at_ramp_end:
                t_b = ramp_end
            command = (
                (zz_command, zz_command, zz_command)
                if kind == ZIGZAG
                else _segment_commands(t_a, t_b, j, knot_time, knot_value, n_knots, interpolation)
            )
            saved = y
            _copy_rows(sens, saved_sens)
            for p in range(n_sens):  # t_b is fixed, or the ramp's end
                step_sens[p] = (ramp_sens[p] if at_ramp_end else 0.0) - start_time_sens[p]
            y, stages, rates = _rk4_states(saved, t_b - t_a, command, nodes, par)
            if n_sens:
                _rk4_sensitivities(
                    stages, rates, sens, t_b - t_a, step_sens, command, nodes, terms, par, work
                )
            if zz_started and zz_sign * (y[5] - zz_target) >= 0.0:
                fraction = _crossing_fraction(
                    saved[5], saved[2], y[5], y[2], t_b - t_a, zz_target, zz_sign
                )
                _crossing_tangent(
                    fraction,
                    saved,
                    saved_sens,
                    y,
                    sens,
                    t_b - t_a,
                    step_sens,
                    target_sens,
                    fraction_sens,
                )
                for p in range(n_sens):  # the shortened step (t_b - t_a) fraction
                    step_sens[p] = fraction * step_sens[p] + (t_b - t_a) * fraction_sens[p]
                t_b = t_a + fraction * (t_b - t_a)
                _copy_rows(saved_sens, sens)
                y, stages, rates = _rk4_states(saved, t_b - t_a, command, nodes, par)
                if n_sens:
                    _rk4_sensitivities(
                        stages, rates, sens, t_b - t_a, step_sens, command, nodes, terms, par, work
                    )
                for p in range(n_sens):
                    start_time_sens[p] += step_sens[p]
                zz_command, zz_sign = -zz_command, -zz_sign
                zz_target += 2.0 * zz_sign * zz_heading
            else:
                for p in range(n_sens):
                    start_time_sens[p] = ramp_sens[p] if at_ramp_end else 0.0
                if at_ramp_end:
                    ramp_end = math.inf
            t_a = t_b


@njit(cache=True, error_model="numpy")
def _ramp_end(t, command, delta, p):
    """When a rudder at ``delta`` (rad) given ``command`` (rad) at ``t`` (s) stops ramping at
    its rate limit (s; inf if it starts within the lag's linear band ``T * max_rate``), and the
    derivative of that time with respect to ``delta`` (s/rad); ``p`` from :func:`_parameters`.

    The ramp ends ``(|command - delta| - T max_rate) / max_rate`` after the order
    (:func:`shipid.identification.rudder.actuator_response`); the rudder angle has a kink there
    (its rate turns from constant to exponentially decaying), where RK4 loses its order.
    """
    max_angle, max_rate, time_constant = p[7], p[8], p[9]
    error = min(max(command, -max_angle), max_angle) - delta
    excess = abs(error) - time_constant * max_rate
    if excess <= 0.0:
        return math.inf, 0.0
    return t + excess / max_rate, -math.copysign(1.0, error) / max_rate


@njit(cache=True, error_model="numpy")
def _zigzag_target(state, sens, reference, sign, heading, target_sens):
    """Heading (rad) that reverses the first zig-zag execute; its derivative into target_sens."""
    for p in range(target_sens.shape[0]):
        target_sens[p] = sens[5, p] if math.isnan(reference) else 0.0
    if math.isnan(reference):
        return state[5] + sign * heading
    return reference + sign * heading


@njit(cache=True, error_model="numpy")
def _copy_rows(source, target):
    """``target[:] = source`` for two (rows, columns) arrays, element by element (see the
    note above :func:`_monomial_tree`)."""
    for i in range(source.shape[0]):
        for j in range(source.shape[1]):
            target[i, j] = source[i, j]

"""Benchmark-only baseline: a minimal scalar numba RK4 of the Mariner's 40-term model.

Written plainly for benchmarks/bench_kernel.py, not used by shipid: the polynomial written
out, the state in scalars, a fixed step, the rudder actuator (saturated command, first-order
lag, rate clip) and the simplest zig-zag reversal (the rudder is reversed after the first
step that ends past the target heading).  Same units and state as :mod:`shipid.dynamics`.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def forces(up, vp, rp, d, c):
    """X', Y', N' of the Mariner's 40 terms, coefficients ``c`` in shipid.terms.TERMS order."""
    x = (
        c[0] * up
        + c[1] * up * up
        + c[2] * up * up * up
        + c[3] * vp * vp
        + c[4] * rp * rp
        + c[5] * vp * rp
        + c[6] * d * d
        + c[7] * up * d * d
        + c[8] * vp * d
        + c[9] * up * vp * d
    )
    y = (
        c[10] * vp
        + c[11] * rp
        + c[12] * vp * vp * vp
        + c[13] * vp * vp * rp
        + c[14] * up * vp
        + c[15] * up * rp
        + c[16] * d
        + c[17] * d * d * d
        + c[18] * up * d
        + c[19] * up * up * d
        + c[20] * vp * d * d
        + c[21] * vp * vp * d
        + c[22]
        + c[23] * up
        + c[24] * up * up
    )
    n = (
        c[25] * vp
        + c[26] * rp
        + c[27] * vp * vp * vp
        + c[28] * vp * vp * rp
        + c[29] * up * vp
        + c[30] * up * rp
        + c[31] * d
        + c[32] * d * d * d
        + c[33] * up * d
        + c[34] * up * up * d
        + c[35] * vp * d * d
        + c[36] * vp * vp * d
        + c[37]
        + c[38] * up
        + c[39] * up * up
    )
    return x, y, n


@njit(cache=True, error_model="numpy")
def rates(du, v, r, psi, delta, command, c, p):
    """d/dt of (du, v, r, x, y, psi, delta); ``p`` is shipid.dynamics.ship_parameters."""
    length, u0, m11, m22, m23, m32, m33 = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    u = u0 + du
    speed = math.sqrt(u * u + v * v)
    fx, fy, fn = forces(du / speed, v / speed, r * length / speed, delta, c)
    scale = speed * speed / length
    det = m22 * m33 - m23 * m32
    command = min(max(command, -p[7]), p[7])
    return (
        fx * scale / m11,
        (m33 * fy - m23 * fn) * scale / det,
        (-m32 * fy + m22 * fn) * scale / (det * length),
        u * math.cos(psi) - v * math.sin(psi),
        u * math.sin(psi) + v * math.cos(psi),
        r,
        min(max((command - delta) / p[9], -p[8]), p[8]),
    )


@njit(cache=True, error_model="numpy")
def simulate(c, p, rudder, heading, h, stride, out):
    """Rudder ``rudder`` (rad, model sign) from t = 0, reversed at heading changes of
    ``heading`` (rad; 0: a turn, never reversed); samples (x, y, psi, u, v, r, delta, delta_c)
    every ``stride`` steps of ``h`` (s) into ``out`` (n_out, 8)."""
    du = v = r = x = y = psi = delta = 0.0
    command, sign = rudder, 1.0 if rudder < 0 else -1.0  # Mariner: delta < 0 turns starboard
    for step in range((out.shape[0] - 1) * stride + 1):
        if step % stride == 0:
            row = out[step // stride]
            row[0], row[1], row[2], row[3] = x, y, psi, p[1] + du
            row[4], row[5], row[6], row[7] = v, r, delta, command
        a = rates(du, v, r, psi, delta, command, c, p)
        b = rates(
            du + 0.5 * h * a[0],
            v + 0.5 * h * a[1],
            r + 0.5 * h * a[2],
            psi + 0.5 * h * a[5],
            delta + 0.5 * h * a[6],
            command,
            c,
            p,
        )
        e = rates(
            du + 0.5 * h * b[0],
            v + 0.5 * h * b[1],
            r + 0.5 * h * b[2],
            psi + 0.5 * h * b[5],
            delta + 0.5 * h * b[6],
            command,
            c,
            p,
        )
        f = rates(
            du + h * e[0],
            v + h * e[1],
            r + h * e[2],
            psi + h * e[5],
            delta + h * e[6],
            command,
            c,
            p,
        )
        du += h / 6.0 * (a[0] + 2.0 * b[0] + 2.0 * e[0] + f[0])
        v += h / 6.0 * (a[1] + 2.0 * b[1] + 2.0 * e[1] + f[1])
        r += h / 6.0 * (a[2] + 2.0 * b[2] + 2.0 * e[2] + f[2])
        x += h / 6.0 * (a[3] + 2.0 * b[3] + 2.0 * e[3] + f[3])
        y += h / 6.0 * (a[4] + 2.0 * b[4] + 2.0 * e[4] + f[4])
        psi += h / 6.0 * (a[5] + 2.0 * b[5] + 2.0 * e[5] + f[5])
        delta += h / 6.0 * (a[6] + 2.0 * b[6] + 2.0 * e[6] + f[6])
        if heading > 0.0 and sign * psi >= heading:
            command, sign = -command, -sign

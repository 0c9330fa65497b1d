"""Benchmark: shipid's compiled RK4 simulator against scipy's solve_ivp on the same model.

Run on demand (not part of the test suite):  .venv/bin/python benchmarks/bench_simulate.py

Both integrate the same right-hand side (``shipid.dynamics.state_derivative``); solve_ivp uses
RK45 with rtol = 1e-8 and handles the zig-zag's rudder reversals with terminal events.  Times
are medians of repeated runs after a warm-up; the batch rows time one call simulating many
manoeuvres (or coefficient sets) on all cores.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from shipid import Turning, ZigZag, load_ship, simulate
from shipid.dynamics import ship_parameters, state_derivative
from shipid.terms import TERMS, kernel_tables

DURATION, RATE = 300.0, 2.0


def median_time(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def solve_ivp_run(ship, manoeuvre):
    """The baseline: piecewise solve_ivp between rudder orders, sampled at RATE."""
    coef, params = ship.coefficient_vector(), ship_parameters(ship)
    tables = kernel_tables(TERMS)
    starboard = ship.starboard_rudder_sign()
    side = manoeuvre.first if isinstance(manoeuvre, ZigZag) else manoeuvre.side
    direction = 1.0 if side == "starboard" else -1.0
    command = manoeuvre.rudder * direction * starboard
    t_eval = np.arange(0, DURATION, 1 / RATE)

    def rhs(t, state):
        out = np.empty(7)
        state_derivative(state, command, coef, *tables, params, out)
        return out

    t0, state, pieces = 0.0, np.zeros(7), []
    while t0 < t_eval[-1]:
        events = None
        if isinstance(manoeuvre, ZigZag):
            target = direction * manoeuvre.heading

            def reversal(t, s, target=target):
                return s[5] - target

            reversal.terminal = True
            events = reversal
        sol = solve_ivp(
            rhs,
            (t0, t_eval[-1]),
            state,
            t_eval=t_eval[(t_eval >= t0)],
            events=events,
            rtol=1e-8,
            atol=1e-9,
        )
        pieces.append(
            sol.y[:, sol.t < (sol.t_events[0][0] if events and sol.t_events[0].size else np.inf)]
        )
        if not (events and sol.t_events[0].size):
            break
        t0, state = sol.t_events[0][0], sol.y_events[0][0]
        command, direction = -command, -direction
    return np.concatenate(pieces, axis=1)


def main() -> None:
    ship = load_ship("mariner")
    cases = {
        "35 deg turning circle": Turning(math.radians(35), "starboard"),
        "20/20 zig-zag": ZigZag(math.radians(20), math.radians(20)),
    }
    start = time.perf_counter()
    simulate(ship, cases["20/20 zig-zag"], duration=DURATION, rate=RATE)
    first_call = time.perf_counter() - start
    rows = []
    for name, manoeuvre in cases.items():
        ours = median_time(lambda m=manoeuvre: simulate(ship, m, duration=DURATION, rate=RATE), 50)
        baseline = median_time(lambda m=manoeuvre: solve_ivp_run(ship, m), 3)
        trial = simulate(ship, manoeuvre, duration=DURATION, rate=RATE)
        reference = solve_ivp_run(ship, manoeuvre)
        n = min(reference.shape[1], len(trial))
        gap = np.degrees(np.max(np.abs(trial.psi[:n] - reference[5, :n])))
        rows.append((name, ours, baseline, gap))
    batch = [ZigZag(math.radians(a), math.radians(a)) for a in np.linspace(5, 35, 1000)]
    simulate(ship, batch[:4], duration=DURATION, rate=RATE)
    batch_time = median_time(lambda: simulate(ship, batch, duration=DURATION, rate=RATE), 3)
    sets = ship.coefficient_vector() * (
        1 + 0.05 * np.random.default_rng(0).standard_normal((1000, 40))
    )
    sets_time = median_time(
        lambda: simulate(ship, batch[500], coefficients=sets, duration=DURATION, rate=RATE), 3
    )

    print(
        f"Mariner, {DURATION:.0f} s manoeuvres sampled at {RATE:g} Hz; shipid RK4 at its default "
        "step (0.05 s); solve_ivp RK45 rtol 1e-8."
    )
    print(f"first call in this process (JIT compile or cache load): {first_call:.2f} s\n")
    print("| case | shipid | solve_ivp | speed-up | max heading gap |")
    print("|---|---|---|---|---|")
    for name, ours, baseline, gap in rows:
        print(
            f"| {name} | {ours * 1e3:.2f} ms | {baseline * 1e3:.0f} ms | {baseline / ours:.0f}x | "
            f"{gap:.1e} deg |"
        )
    print(
        f"| batch: 1000 zig-zags in one call | {batch_time / 1000 * 1e3:.2f} ms per trial "
        f"({batch_time:.2f} s) | | | |"
    )
    print(
        f"| batch: 1000 coefficient sets in one call | {sets_time / 1000 * 1e3:.2f} ms per trial "
        f"({sets_time:.2f} s) | | | |"
    )


if __name__ == "__main__":
    main()

"""Benchmark: the table-driven kernel against the generated-polynomial kernel it replaced,
and one trial with and without the parallel batch loop.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_kernel.py

Both kernels integrate the same manoeuvres (Mariner, 300 s at 2 Hz, step 0.05 s) from the same
encoded inputs, interleaved in one process so that machine load affects both alike; times are
medians.  ``_kernel_before.py`` is the old kernel kept verbatim for this comparison.  The last
row times one zig-zag through ``integrate_batch`` (prange over a batch of one) against
``integrate_one`` called directly, as :func:`shipid.simulate.simulate` now does.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

import _kernel_before as before  # this folder is on the path of a script run
from shipid import Turning, ZigZag, load_ship
from shipid.dynamics import integrate_batch, integrate_one, ship_parameters
from shipid.simulate import _encode
from shipid.terms import COEFFICIENT_NAMES, TERMS, kernel_tables

DURATION, RATE, STEP = 300.0, 2.0, 0.05


def runners(ship, manoeuvres, sets):
    """Callables running the batch with the old and the new kernel, and their outputs."""
    size = len(manoeuvres)
    enc = _encode(manoeuvres, np.sign(sets[:, COEFFICIENT_NAMES.index("Nd")]))
    n_samples = math.floor(DURATION * RATE - 1e-9) + 1
    stride = round(1 / RATE / STEP)
    initial = np.zeros((size, 7))
    args = (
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
        1 / RATE / stride,
        stride,
    )
    params = ship_parameters(ship)
    old_out, new_out = np.empty((size, n_samples, 8)), np.empty((size, n_samples, 8))
    no_sens = np.empty((size, n_samples, 7, 0))
    tables = kernel_tables(TERMS)

    def old():
        before.integrate_batch(initial, sets, params[:10], *args, old_out)

    def new():
        integrate_batch(initial, sets, *tables, params, *args, new_out, no_sens)

    def direct():
        one = [a[0] for a in args[:10]]
        integrate_one(
            initial[0], sets[0], *tables, params, *one, *args[10:], new_out[0], no_sens[0]
        )

    return old, new, direct, old_out, new_out


def median_times(functions, repeat):
    times = [[] for _ in functions]
    for _ in range(repeat):
        for i, function in enumerate(functions):
            start = time.perf_counter()
            function()
            times[i].append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def main() -> None:
    ship = load_ship("mariner")
    coef = ship.coefficient_vector()
    cases = {
        "one 35 deg turn": [Turning(math.radians(35), "starboard")],
        "one 20/20 zig-zag": [ZigZag(math.radians(20), math.radians(20))],
        "batch of 200 zig-zags": [
            ZigZag(math.radians(a), math.radians(a)) for a in np.linspace(5, 35, 200)
        ],
    }
    print("| case | generated polynomial | term tables | ratio | max state difference |")
    print("|---|---|---|---|---|")
    for name, manoeuvres in cases.items():
        sets = np.array(np.broadcast_to(coef, (len(manoeuvres), len(coef))))
        old, new, direct, old_out, new_out = runners(ship, manoeuvres, sets)
        old(), new()  # compile
        t_old, t_new = median_times([old, new], 30 if len(manoeuvres) == 1 else 5)
        gap = np.max(np.abs(old_out - new_out))
        per = f" ({len(manoeuvres)} trials)" if len(manoeuvres) > 1 else ""
        print(
            f"| {name}{per} | {t_old * 1e3:.2f} ms | {t_new * 1e3:.2f} ms | "
            f"{t_new / t_old:.2f} | {gap:.1e} |"
        )
        if len(manoeuvres) == 1 and isinstance(manoeuvres[0], ZigZag):
            direct()
            t_batch, t_direct = median_times([new, direct], 30)
    print(
        f"\none 20/20 zig-zag, table kernel: batch loop of one {t_batch * 1e3:.2f} ms, "
        f"direct {t_direct * 1e3:.2f} ms (ratio {t_direct / t_batch:.2f})"
    )


if __name__ == "__main__":
    main()

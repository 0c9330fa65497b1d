"""Benchmark: shipid's simulation kernel against a minimal scalar numba RK4 of the same model.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_kernel.py [--repeat 30]

The Mariner, 300 s at 2 Hz, step 0.05 s; every row times its callables interleaved in one
process (machine load affects them alike) and gives medians.

* minimal vs shipid, per manoeuvre: ``_kernel_minimal.py`` (the 40-term polynomial written
  out, scalars, fixed step, the zig-zag reversed after the step that passes the target)
  against :func:`shipid.dynamics.integrate_one` (any term table, exact rudder-order and
  reversal times); the last column is their largest heading difference (the zig-zag's is the
  reversal handling, not rounding).
* a batch of 8 zig-zags through one :func:`shipid.simulate.simulate` call (the trials spread
  over numba's threads, ``NUMBA_NUM_THREADS``) against 8 calls of one trial each (the
  calling thread: no parallel loop, no thread pool).
* the forward-sensitivity pass (47 columns, :func:`shipid.simulate.simulate_sensitivities`)
  against a plain simulation of the same trial, both through :mod:`shipid.simulate`.

The cold compile time is in ``bench_compile.py``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import _kernel_minimal as minimal  # this folder is on the path of a script run
from shipid import Turning, ZigZag, load_ship, simulate
from shipid.dynamics import integrate_one, ship_parameters
from shipid.simulate import _encode, simulate_sensitivities

DURATION, RATE, STEP = 300.0, 2.0, 0.05
_FIELDS = (
    "kind",
    "execute_time",
    "zigzag_rudder",
    "zigzag_direction",
    "zigzag_heading",
    "zigzag_reference",
    "knot_time",
    "knot_value",
    "n_knots",
    "interpolation",
)


def kernels(ship, manoeuvre):
    """Callables running the manoeuvre with the minimal kernel and shipid's, and their outputs
    (n_samples, 8)."""
    coef, params = ship.coefficient_vector(), ship_parameters(ship)
    sign = float(np.sign(coef[ship.model.coefficient_names.index("Nd")]))
    enc = _encode([manoeuvre], np.array([sign]))
    one = [getattr(enc, name)[0] for name in _FIELDS]
    n_samples = math.floor(DURATION * RATE - 1e-9) + 1
    stride = round(1 / RATE / STEP)
    outs = np.empty((2, n_samples, 8))
    no_sens = np.empty((n_samples, 7, 0))
    tables = ship.model.kernel_tables()
    zigzag = isinstance(manoeuvre, ZigZag)
    rudder = enc.zigzag_rudder[0] if zigzag else enc.knot_value[0, 0]
    heading = manoeuvre.heading if zigzag else 0.0

    def plain():
        minimal.simulate(coef, params, rudder, heading, STEP, stride, outs[0])

    def direct():
        integrate_one(np.zeros(7), coef, *tables, params, *one, STEP, stride, outs[1], no_sens)

    return plain, direct, outs


def median_times(functions, repeat):
    """Median wall time (s) of each callable, called in turn ``repeat`` times."""
    for function in functions:
        function()  # compile or load from numba's cache
    times = [[] for _ in functions]
    for _ in range(repeat):
        for i, function in enumerate(functions):
            start = time.perf_counter()
            function()
            times[i].append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30, help="timed calls of each callable")
    repeat = parser.parse_args().repeat
    ship = load_ship("mariner")
    cases = {
        "35 deg turn": Turning(math.radians(35), "starboard"),
        "20/20 zig-zag": ZigZag(math.radians(20), math.radians(20)),
    }
    print("| manoeuvre | minimal scalar RK4 | shipid kernel | ratio | max heading difference |")
    print("|---|---|---|---|---|")
    for name, manoeuvre in cases.items():
        plain, direct, outs = kernels(ship, manoeuvre)
        t_plain, t_direct = median_times([plain, direct], repeat)
        gap = math.degrees(np.max(np.abs(outs[0, :, 2] - outs[1, :, 2])))
        print(
            f"| {name} | {t_plain * 1e3:.2f} ms | {t_direct * 1e3:.2f} ms | "
            f"{t_direct / t_plain:.2f} | {gap:.1e} deg |"
        )
    zigzags = [ZigZag(math.radians(a), math.radians(a)) for a in np.linspace(10, 30, 8)]
    t_serial, t_batch = median_times(
        [
            lambda: [simulate(ship, z, duration=DURATION, max_step=STEP) for z in zigzags],
            lambda: simulate(ship, zigzags, duration=DURATION, max_step=STEP),
        ],
        max(3, repeat // 3),
    )
    print(
        f"\n8 zig-zags through shipid.simulate: one at a time {t_serial * 1e3:.1f} ms, one batch "
        f"{t_batch * 1e3:.1f} ms (speed-up {t_serial / t_batch:.2f})"
    )
    manoeuvres = list(cases.values())
    t_sim, t_sens = median_times(
        [
            lambda: simulate(ship, manoeuvres[1], duration=DURATION, max_step=STEP),
            lambda: simulate_sensitivities(ship, manoeuvres[1:], duration=DURATION),
        ],
        max(3, repeat // 3),
    )
    print(
        f"\n20/20 zig-zag through shipid.simulate: plain {t_sim * 1e3:.1f} ms, with "
        f"sensitivities to 47 columns {t_sens * 1e3:.1f} ms (ratio {t_sens / t_sim:.1f})"
    )


if __name__ == "__main__":
    main()

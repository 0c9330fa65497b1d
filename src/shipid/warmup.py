"""Compile every cached numba kernel once, so that later runs load them from numba's cache.

``python -m shipid.warmup`` (the Makefile's install step runs it) simulates a short zig-zag
(the simulation kernel, :func:`shipid.dynamics.integrate_one`, which also runs every trial of a
batch and the sensitivity pass) and smooths it with the ``kalman`` derivative method (the
smoother's kernel).  A new cached kernel belongs in :func:`warm_up`.
"""

from __future__ import annotations

import math
import time


def warm_up() -> float:
    """Run every compiled kernel on a small case; the wall time taken, s."""
    from shipid.identification.regression import build_problem
    from shipid.manoeuvres import ZigZag
    from shipid.ship import load_ship
    from shipid.simulate import simulate
    from shipid.trial import Trial

    started = time.perf_counter()
    ship = load_ship("mariner")
    zigzag = ZigZag(math.radians(20), math.radians(20))
    trial = simulate(ship, zigzag, duration=60.0)
    assert isinstance(trial, Trial)
    build_problem(trial, ship, "kalman")
    return time.perf_counter() - started


if __name__ == "__main__":
    print(f"shipid: numba kernels compiled and cached in {warm_up():.1f} s")

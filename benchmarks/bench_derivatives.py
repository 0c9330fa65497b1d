"""Benchmark: the acceleration estimators on the paper's four training trials.

Times :func:`shipid.identification.build_problem` (derivatives and the regression matrices of
eqs. (9)-(15)) for each derivative method on the 35 deg turn and 10/10, 15/15, 20/20 zig-zags
(300 s at 2 Hz, clean, or with ``--noise`` relative white noise, trial i drawn with seed i),
best of ``--repeat`` runs after one warm-up run (numba's compilation of the ``kalman`` smoother
stays outside the timing), with the 5-point difference ``central4`` as the baseline of the ratio
column.

Run: ``.venv/bin/python benchmarks/bench_derivatives.py [--repeat 3] [--noise 0.01]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from shipid.identification import DERIVATIVES, build_problem
from shipid.manoeuvres import paper_training_set
from shipid.noise import NoiseModel
from shipid.ship import load_ship
from shipid.simulate import simulate


def best_time(function: Callable[[], object], repeat: int) -> float:
    """Smallest wall time (s) of ``repeat`` calls of ``function()``."""
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        function()
        times.append(time.perf_counter() - began)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--noise", type=float, default=0.0, help="relative white noise")
    args = parser.parse_args()
    ship = load_ship("mariner")
    clean = simulate(ship, paper_training_set(), duration=300, rate=2)
    trials = [NoiseModel(relative=args.noise).apply(trial, i) for i, trial in enumerate(clean)]
    timings = {}
    for name in DERIVATIVES:
        build_problem(trials, ship, name)  # warm-up (compilation)
        timings[name] = best_time(lambda name=name: build_problem(trials, ship, name), args.repeat)
    baseline = timings["central4"]
    print("| derivative | build_problem, 4 trials (s) | ratio to central4 |")
    print("|---|---:|---:|")
    for name, seconds in timings.items():
        print(f"| {name} | {seconds:.3f} | {seconds / baseline:.0f} |")


if __name__ == "__main__":
    main()

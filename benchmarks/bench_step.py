"""Benchmark: heading error and time of the RK4 simulation against its largest step.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_step.py

The paper's four training manoeuvres (35 deg turn, 10/10, 15/15, 20/20 zig-zags), 300 s at
2 Hz, simulated at ``max_step`` 0.05 (the default), 0.1, 0.25 and 0.5 s; the error is the
largest heading difference from a run at 0.00625 s, the time the median of one batch call.
"""

from __future__ import annotations

import numpy as np

from bench_simulate import median_time  # this folder is on the path of a script run
from shipid import load_ship, simulate
from shipid.manoeuvres import paper_training_set


def headings(ship, step):
    trials = simulate(ship, paper_training_set(), duration=300, rate=2, max_step=step)
    assert isinstance(trials, list)
    return np.stack([t.psi for t in trials])


def main() -> None:
    ship = load_ship("mariner")
    reference = headings(ship, 0.00625)
    print("| max_step | max heading error | time of the 4 trials |")
    print("|---|---|---|")
    for step in (0.05, 0.1, 0.25, 0.5):
        error = np.degrees(np.max(np.abs(headings(ship, step) - reference)))
        seconds = median_time(lambda step=step: headings(ship, step), 5)
        print(f"| {step:g} s | {error:.1e} deg | {seconds * 1e3:.1f} ms |")


if __name__ == "__main__":
    main()

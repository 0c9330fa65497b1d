"""Benchmark: the CPU time to draw and save one trial figure, fixed margins against matplotlib's
constrained layout.

Draws the reproduction's kind of figure (:func:`shipid.plotting.trial_figure`: a 300 s 20/20
zig-zag of the Mariner against two perturbed predictions, five panels) and saves it as PNG at
the package's resolution into memory, ``--repeat`` times each way, alternately: as
:func:`~shipid.plotting.trial_figure` lays it out (fixed margins) and the same figure with the
constrained layout engine switched on (how figures were laid out before).  Prints the median
CPU seconds per figure of each (:func:`time.process_time`, insensitive to other jobs' load) and
their ratio.

Run: ``.venv/bin/python benchmarks/bench_figures.py [--repeat 7]``.
"""

from __future__ import annotations

import argparse
import io
import statistics
import time

import matplotlib.pyplot as plt
import numpy as np

from shipid.manoeuvres import ZigZag
from shipid.plotting import trial_figure
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.trial import Trial


def compared_trials() -> list[Trial]:
    """The zig-zag and two predictions of it with every coefficient 1 % off."""
    ship = load_ship("mariner")
    zigzag = ZigZag(np.radians(20), np.radians(20))
    trials = [
        simulate(ship, zigzag, duration=300, rate=2, coefficients=ship.coefficient_vector() * f)
        for f in (1.0, 1.01, 0.99)
    ]
    return [t for t in trials if isinstance(t, Trial)]


def cpu_seconds(trials: list[Trial], constrained: bool) -> float:
    """CPU s to build, lay out, draw and save the figure once."""
    started = time.process_time()
    figure = trial_figure(trials, ["PMM (true)", "faithful", "improved"], "a title", None)
    if constrained:
        figure.set_layout_engine("constrained")
    figure.savefig(io.BytesIO(), format="png", dpi=130)
    plt.close(figure)
    return time.process_time() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    trials = compared_trials()
    cpu_seconds(trials, False)  # fonts and caches loaded before timing
    times: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(args.repeat):
        for constrained in (False, True):
            times[constrained].append(cpu_seconds(trials, constrained))
    fixed, laid_out = (statistics.median(times[k]) for k in (False, True))
    print(f"fixed margins:      {fixed:.3f} CPU-s per figure (median of {args.repeat})")
    print(f"constrained layout: {laid_out:.3f} CPU-s per figure")
    print(f"ratio: {laid_out / fixed:.2f}x")


if __name__ == "__main__":
    main()

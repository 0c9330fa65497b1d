"""Benchmark: the CPU time to draw and save one trial figure as the package does, against
Pillow's default PNG compression and against matplotlib's constrained layout.

Draws the reproduction's kind of figure (:func:`shipid.plotting.trial_figure`: a 300 s 20/20
zig-zag of the Mariner against two perturbed predictions, five panels) and saves it as PNG at
the package's resolution into memory, ``--repeat`` times each way, alternately: as the package
saves it (fixed margins, :data:`shipid.plotting.PNG_OPTIONS`), with Pillow's default PNG
compression instead, and with the constrained layout engine switched on as well (how figures
were made before).  Prints the median CPU seconds per figure of each
(:func:`time.process_time`, insensitive to other jobs' load), the PNG size, and the ratios.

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
from shipid.plotting import PNG_OPTIONS, trial_figure
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.trial import Trial

WAYS = {
    "package (fixed margins, PNG level 1)": (False, PNG_OPTIONS),
    "Pillow's default PNG compression": (False, {}),
    "default PNG and constrained layout": (True, {}),
}
"""Each way of saving: (constrained layout, savefig options)."""


def compared_trials() -> list[Trial]:
    """The zig-zag and two predictions of it with every coefficient 1 % off."""
    ship = load_ship("mariner")
    zigzag = ZigZag(np.radians(20), np.radians(20))
    trials = [
        simulate(ship, zigzag, duration=300, rate=2, coefficients=ship.coefficient_vector() * f)
        for f in (1.0, 1.01, 0.99)
    ]
    return [t for t in trials if isinstance(t, Trial)]


def cpu_seconds(trials: list[Trial], constrained: bool, options: dict) -> tuple[float, int]:
    """CPU s to build, lay out, draw and save the figure once, and the PNG's size in bytes."""
    started = time.process_time()
    figure = trial_figure(trials, ["PMM (true)", "faithful", "improved"], "a title", None)
    if constrained:
        figure.set_layout_engine("constrained")
    png = io.BytesIO()
    figure.savefig(png, format="png", dpi=130, **options)
    plt.close(figure)
    return time.process_time() - started, len(png.getvalue())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    trials = compared_trials()
    cpu_seconds(trials, False, {})  # fonts and caches loaded before timing
    times: dict[str, list[float]] = {way: [] for way in WAYS}
    sizes: dict[str, int] = {}
    for _ in range(args.repeat):
        for way, (constrained, options) in WAYS.items():
            seconds, sizes[way] = cpu_seconds(trials, constrained, options)
            times[way].append(seconds)
    medians = {way: statistics.median(values) for way, values in times.items()}
    package = next(iter(WAYS))
    for way, median in medians.items():
        print(
            f"{way:38s} {median:.3f} CPU-s per figure (median of {args.repeat}), "
            f"{sizes[way] / 1024:.0f} KiB, {median / medians[package]:.2f}x the package's"
        )


if __name__ == "__main__":
    main()

"""Benchmark: u, v, r estimated at import from x, y, psi (sources lacking those channels).

Simulated Mariner trials are written as text sources without u, v, r (or without r, or without
u, v) with white noise of 0.05 m on x, y and 0.05 deg on the heading, positions printed to
0.01 m (``tests/support.py``: ``lacking_source``, ``lacking_format``), and imported; printed:

1. the largest RMS error of each estimated channel over ``--seeds`` noise seeds, on the 10/10
   zig-zag at 4 Hz and the 35 deg turn at 2 Hz (``tests/io/test_estimated_channels.py``);
2. OLS with the ``kalman`` derivative on the paper's four training manoeuvres imported without
   u, v, r: the largest relative error of six linear coefficients over the seeds, and the
   largest RMS heading error of a 15/15 zig-zag and a 25 deg turn predicted over 200 s.

Run: ``.venv/bin/python benchmarks/bench_estimated_channels.py [--seeds 10]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from shipid.identification import Pipeline
from shipid.io import import_trial, import_trials
from shipid.manoeuvres import Turning, ZigZag
from shipid.validation import validate
from support import lacking_format, lacking_source, mariner, training_trials, turn, write_source
from support import zigzag as zigzag_10

ROUNDED = {"X": "{:.2f}", "Y": "{:.2f}", "HDG": "{:.5f}"}
LINEAR = ("Yv", "Yr", "Nv", "Nr", "Yd", "Nd")


def channel_errors(seeds: int, folder: Path) -> None:
    """Print the largest RMS error of each estimated channel over the seeds."""
    print("| trial | lacks | u (m/s) | v (m/s) | r (rad/s) |")
    print("|---|---|---:|---:|---:|")
    for label, truth in (("zig-zag 10/10, 4 Hz", zigzag_10()), ("turn 35 deg, 2 Hz", turn())):
        for lacks in ("uvr", "uv", "r"):
            fmt = lacking_format(folder / f"{lacks}.toml", lacks)
            worst = dict.fromkeys(lacks, 0.0)
            for seed in range(1, seeds + 1):
                columns = lacking_source(truth, lacks, noise=1.0, seed=seed)
                path = write_source(folder / "run.txt", columns, numbers=ROUNDED)
                trial = import_trial(path, fmt)
                for c in lacks:
                    rms = float(np.sqrt(np.mean((getattr(trial, c) - getattr(truth, c)) ** 2)))
                    worst[c] = max(worst[c], rms)
            cells = [f"{worst[c]:.2g}" if c in worst else "measured" for c in "uvr"]
            print(f"| {label} | {', '.join(lacks)} | {' | '.join(cells)} |")


def identification(seeds: int, folder: Path) -> None:
    """Print the worst coefficient and prediction errors of OLS on imported trials."""
    reference = mariner().coefficients
    checks = [ZigZag(math.radians(15), math.radians(15)), Turning(math.radians(25))]
    fmt = lacking_format(folder / "uvr.toml", "uvr")
    coefficient, heading = dict.fromkeys(LINEAR, 0.0), [0.0, 0.0]
    for seed in range(seeds):
        paths = [
            write_source(folder / f"{t.name}.txt", lacking_source(t, "uvr", 1.0, 10 * seed + k))
            for k, t in enumerate(training_trials())
        ]
        result = Pipeline("kalman", "ols").fit(import_trials(paths, fmt), mariner())
        for name in LINEAR:
            error = abs(result.values[name] / reference[name] - 1)
            coefficient[name] = max(coefficient[name], error)
        predicted = validate(mariner(), result.vector(), checks, duration=200)
        heading = [max(h, p.heading_rmse_deg) for h, p in zip(heading, predicted, strict=True)]
    print("\n| OLS kalman, 4 trials without u, v, r | largest over seeds |")
    print("|---|---:|")
    for name in LINEAR:
        print(f"| {name} relative error | {100 * coefficient[name]:.0f} % |")
    print(f"| 15/15 zig-zag heading RMS error | {heading[0]:.2f} deg |")
    print(f"| 25 deg turn heading RMS error | {heading[1]:.2f} deg |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        channel_errors(args.seeds, Path(folder))
        identification(args.seeds, Path(folder))


if __name__ == "__main__":
    main()

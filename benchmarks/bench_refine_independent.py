"""Benchmark: refinement on clean Mariner trials not produced by shipid's simulator (issue 11).

The paper's four training manoeuvres (35 deg turn, 10/10, 15/15, 20/20 zig-zags), 300 s at
2 Hz, integrated by scipy's DOP853 with reversals ordered on a 0.025 s grid and first orders
off the 0.5 s sample grid (``tests/independent_trials.py``).  The start is the regression the
CLI would run (``--method`` and ``--derivative``, default ``ols`` on ``central4``); the
leave-one-trial-out check reruns it without each trial.  Printed: the start's and the result's
median and worst coefficient error against the true Mariner, whether the refinement was kept,
and the time of ``refine`` (numba compiled beforehand), for each covariance mode asked for.
Target: kept, median 0.001 %, worst 0.01 %.

Run: ``.venv/bin/python benchmarks/bench_refine_independent.py [--covariance ml fixed]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from independent_trials import independent_trials
from shipid.identification import (
    IdentifiedCoefficients,
    OutputErrorSettings,
    Pipeline,
    refine,
)
from shipid.ship import load_ship
from shipid.trial import Trial


def errors_pct(vector: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Absolute relative errors, per cent."""
    return 100 * np.abs(vector - truth) / np.abs(truth)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default="ols")
    parser.add_argument("--derivative", default="central4")
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--covariance", nargs="+", default=["ml"])
    parser.add_argument("--max-evaluations", type=int, default=60)
    parser.add_argument("--max-step", type=float, default=0.05, help="RK4 step of the fit, s")
    args = parser.parse_args()
    ship = load_ship("mariner")
    began = time.perf_counter()
    trials = independent_trials(ship, args.duration)
    print(f"independent trials ({len(trials)} x {args.duration:g} s, DOP853): "
          f"{time.perf_counter() - began:.1f} s")  # fmt: skip

    def regress(used: list[Trial]) -> IdentifiedCoefficients:
        return Pipeline(args.derivative, args.method).fit(used, ship)

    start = regress(trials)
    truth = ship.coefficient_vector()
    before = errors_pct(start.vector(), truth)
    print(f"start ({args.method} {args.derivative}): median {np.median(before):.3g} %, "
          f"worst {before.max():.3g} %")  # fmt: skip
    for covariance in args.covariance:
        settings = OutputErrorSettings(
            covariance=covariance, max_evaluations=args.max_evaluations, max_step=args.max_step
        )
        refine(start, trials[:2], ship, settings=OutputErrorSettings(max_evaluations=1))  # compile
        began = time.perf_counter()
        refinement = refine(start, trials, ship, regress=regress, settings=settings)
        seconds = time.perf_counter() - began
        after = errors_pct(refinement.fit.coefficients, truth)
        print(f"covariance {covariance}: {seconds:.1f} s; {refinement.message}")
        print(f"  refined fit: median {np.median(after):.3g} %, worst {after.max():.3g} % "
              f"({ship.model.coefficient_names[int(np.argmax(after))]}); "
              f"kept: {refinement.accepted}")  # fmt: skip


if __name__ == "__main__":
    main()

"""Benchmark: output-error refinement on the paper's four training trials (target < 60 s, 2 cores).

The trials: 35 deg turn and 10/10, 15/15, 20/20 zig-zags, 300 s at 2 Hz, clean or with relative
measurement noise on x, y, psi, u, v, r (a distinct seed per trial).  The start is the
regression ``svr`` with eps = 0, C = 1e8 and the chosen acceleration estimator; the leave-one-
trial-out check reruns that regression without each trial.  Printed: the time of ``refine``
(the whole check included; numba compiled beforehand), whether the refinement was kept, and
the coefficient errors of the start and of the result against the Mariner's values.

Run: ``.venv/bin/python benchmarks/bench_refine.py [--noise 0.01 --seed 1 --derivative spline]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shipid.identification import IdentifiedCoefficients, Pipeline
from shipid.identification.output_error import OutputErrorSettings, refine
from shipid.manoeuvres import paper_training_set
from shipid.noise import parse_noise
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.trial import Trial


def relative_errors(result: IdentifiedCoefficients, truth: np.ndarray) -> np.ndarray:
    """Absolute relative errors, per cent, shape (40,)."""
    return 100 * np.abs(result.vector() - truth) / np.abs(truth)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--noise", type=float, default=0.0, help="relative noise level")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--derivative", default="central4")
    parser.add_argument("--segment", type=float, default=60.0)
    parser.add_argument("--covariance", default="ml", help="ml (default) or fixed")
    args = parser.parse_args()
    ship = load_ship("mariner")
    trials = simulate(ship, paper_training_set(), duration=300, rate=2)
    assert isinstance(trials, list)
    if args.noise:
        model = parse_noise(f"relative:{args.noise}")
        trials = [model.apply(t, args.seed * 10 + i) for i, t in enumerate(trials)]

    def regress(used: list[Trial]) -> IdentifiedCoefficients:
        return Pipeline(args.derivative, "svr", C=1e8, epsilon=0.0).fit(used, ship)

    start = regress(trials)
    simulate(ship, paper_training_set()[0], duration=10)  # compile outside the timing
    began = time.perf_counter()
    settings = OutputErrorSettings(segment=args.segment, covariance=args.covariance)
    refinement = refine(start, trials, ship, regress=regress, settings=settings)
    seconds = time.perf_counter() - began
    truth = ship.coefficient_vector()
    before = relative_errors(start, truth)
    fitted = relative_errors(refinement.result, truth)
    print(f"refine on {len(trials)} trials: {seconds:.1f} s; {refinement.message}")
    print(
        f"start  ({args.derivative}): median {np.median(before):.3g} %, worst {before.max():.3g} %"
    )
    print(f"result: median {np.median(fitted):.3g} %, worst {fitted.max():.3g} %, ", end="")
    print(
        f"{int(np.sum(fitted > before))} of 40 coefficients further from the truth than the start"
    )


if __name__ == "__main__":
    main()

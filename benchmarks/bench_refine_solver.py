"""Benchmark: the block Levenberg-Marquardt of the refinement against scipy's dense trf, same run.

One least-squares fit with the weights fixed (``covariance = "fixed"``), from the same start, on
the same problem (:class:`~shipid.identification.output_error.fit._Objective`): the paper's
four training trials of the Mariner (35 deg turn, 10/10, 15/15, 20/20 zig-zags, 300 s at
2 Hz, clean), the 40 coefficients started ``--perturb`` (relative, seeded) off the truth,
segments of ``--segment`` s.  The baseline is :func:`scipy.optimize.least_squares` (``"trf"``,
``x_scale``, tolerances 1e-12) on the dense exact Jacobian, as the refinement used before.
Printed for each: wall time, residual evaluations, final cost, median and worst coefficient
error against the truth; then the time of one iteration's linear algebra alone (the block
normal equations and the damped step, against the dense Jacobian's SVD that trf takes).

Run: ``.venv/bin/python benchmarks/bench_refine_solver.py [--perturb 0.01 --segment 60]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import least_squares
from threadpoolctl import threadpool_limits

from shipid.identification.output_error import OutputErrorProblem, OutputErrorSettings
from shipid.identification.output_error.fit import _Objective
from shipid.identification.output_error.solver import _trust_step, levenberg_marquardt
from shipid.manoeuvres import paper_training_set
from shipid.ship import load_ship
from shipid.simulate import simulate


def report(name: str, seconds: float, nfev: int, cost: float, x: np.ndarray, truth) -> None:
    error = 100 * np.abs(x[: len(truth)] / truth - 1)
    print(
        f"{name}: {seconds:.1f} s, {nfev} evaluations, cost {cost:.3g}, "
        f"median error {np.median(error):.3g} %, worst {error.max():.3g} %"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--perturb", type=float, default=0.01)
    parser.add_argument("--segment", type=float, default=60.0)
    parser.add_argument("--max-evaluations", type=int, default=60)
    args = parser.parse_args()
    ship = load_ship("mariner")
    trials = simulate(ship, paper_training_set(), duration=300, rate=2)
    assert isinstance(trials, list)
    settings = OutputErrorSettings(segment=args.segment, covariance="fixed")
    problem = OutputErrorProblem(trials, ship, settings)
    truth = ship.coefficient_vector()
    rng = np.random.default_rng(0)
    start = truth * (1 + args.perturb * rng.standard_normal(len(truth)))
    theta = np.concatenate([start, problem.measured_states().ravel()])
    scale = np.concatenate([np.abs(start), problem.state_scale().ravel()])
    objective = _Objective(problem, start, np.eye(len(truth)))
    objective.residuals(theta)  # compile outside the timing
    print(f"{len(trials)} trials, {problem.n_segments} segments, {len(theta)} unknowns")
    with threadpool_limits(limits=1, user_api="blas"):
        began = time.perf_counter()
        found = levenberg_marquardt(
            objective.residuals,
            objective.blocks,
            theta,
            scale,
            max_nfev=args.max_evaluations,
        )
        report("block LM", time.perf_counter() - began, found.nfev, found.cost, found.x, truth)
        began = time.perf_counter()
        dense = least_squares(
            objective.residuals,
            theta,
            jac=objective.jacobian,
            method="trf",
            x_scale=scale,
            ftol=1e-12,
            xtol=1e-12,
            gtol=1e-12,
            max_nfev=args.max_evaluations,
        )
        report("dense trf", time.perf_counter() - began, dense.nfev, dense.cost, dense.x, truth)
        blocks = objective.blocks(theta)
        f = objective.residuals(theta)
        began = time.perf_counter()
        _trust_step(blocks.normal(f, scale), 1.0)
        block_time = time.perf_counter() - began
        matrix = blocks.dense() * scale
        began = time.perf_counter()
        np.linalg.svd(matrix, full_matrices=False)
        dense_time = time.perf_counter() - began
    print(
        f"one iteration's linear algebra ({matrix.shape[0]} x {matrix.shape[1]}): block "
        f"{1e3 * block_time:.0f} ms, dense SVD {1e3 * dense_time:.0f} ms"
    )


if __name__ == "__main__":
    main()

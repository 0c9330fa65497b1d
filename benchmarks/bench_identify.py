"""Benchmark: the exact ``svr`` solver against libsvm (``svr-sklearn``) on the paper's problem.

The problem: the paper's training set (35 deg turn, 10/10, 15/15, 20/20 zig-zags; 300 s at
2 Hz; 2400 samples), accelerations by the 5-point difference, each equation's columns and target
standardised as ``svr-sklearn`` does.  Both solvers then minimise the same eq. (20) on the same
standardised data, with an intercept (libsvm always fits one) and epsilon = 0, so their
objectives compare directly.  libsvm runs in a child process that is killed at the time limit
("> limit").  Coefficient errors are against the Mariner's values, with the intercept added to
the constant column (Y0, N0), from which it cannot be told apart.  A last line times the
identification's own setting (no intercept, user's units) for the three equations.

Run: ``.venv/bin/python benchmarks/bench_identify.py [--limit 20] [--C 1 100 1e4 1e8]``.
"""

from __future__ import annotations

import argparse
import multiprocessing
import time

import numpy as np
from numpy.typing import NDArray
from sklearn.svm import SVR

from shipid.identification import (
    LinearEpsilonSVR,
    RegressionProblem,
    build_problem,
    standardise,
    svr_objective,
)
from shipid.manoeuvres import paper_training_set
from shipid.ship import Ship, load_ship
from shipid.simulate import simulate
from shipid.terms import EQUATIONS


def _libsvm_child(connection, X, y, C):  # type: ignore[no-untyped-def]
    started = time.perf_counter()
    model = SVR(kernel="linear", C=C, epsilon=0.0).fit(X, y)
    connection.send(
        (model.coef_.ravel(), float(model.intercept_[0]), time.perf_counter() - started)
    )


def run_libsvm(
    X: NDArray[np.float64], y: NDArray[np.float64], C: float, limit: float
) -> tuple[NDArray[np.float64], float, float] | None:
    """libsvm's (coef, intercept, seconds), or None if it did not finish within ``limit`` s."""
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = multiprocessing.get_context("fork").Process(
        target=_libsvm_child, args=(sender, X, y, C)
    )
    child.start()
    finished = receiver.poll(limit)
    result = receiver.recv() if finished else None
    child.terminate()
    child.join()
    return result


def coefficient_errors(
    problem: RegressionProblem,
    ship: Ship,
    equation: str,
    coef: NDArray[np.float64],
    intercept: float,
) -> NDArray[np.float64]:
    """Absolute relative errors (%) of one equation's coefficients, intercept folded in."""
    names = problem.column_names[equation]
    values = dict(zip(names, coef, strict=True))
    constant = equation + "0"
    if constant in values:
        values[constant] += intercept
    truth = np.array([ship.coefficients[n] for n in names])
    return 100 * np.abs(np.array([values[n] for n in names]) / truth - 1)


def _row(label, C, equation, seconds, objective, errors):  # type: ignore[no-untyped-def]
    shown = "—" if errors is None else f"{np.median(errors):.2g} / {np.max(errors):.2g}"
    return f"| {label} | {C:g} | {equation} | {seconds} | {objective} | {shown} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=float, default=20.0, help="libsvm time limit per fit, s")
    parser.add_argument("--C", type=float, nargs="+", default=[1.0, 1e2, 1e4, 1e8])
    args = parser.parse_args()
    ship = load_ship("mariner")
    problem = build_problem(
        simulate(ship, paper_training_set(), duration=300, rate=2), ship, "central4"
    )
    print(f"{problem.n_samples} samples, central4; libsvm limit {args.limit:g} s\n")
    print(
        "| solver | C | equation | fit time (s) | objective (standardised) | "
        "error median / worst (%) |"
    )
    print("|---|---:|---|---:|---:|---:|")
    for C in args.C:
        for eq in EQUATIONS:
            X, y, column_scale, target_scale = standardise(
                problem.features[eq], problem.targets[eq]
            )
            started = time.perf_counter()
            ours = LinearEpsilonSVR(C=C, epsilon=0.0).fit(X, y)
            elapsed = time.perf_counter() - started
            scale = target_scale / column_scale
            print(
                _row(
                    "svr",
                    C,
                    eq,
                    f"{elapsed:.3f}",
                    f"{ours.objective_:.10g}",
                    coefficient_errors(
                        problem, ship, eq, ours.coef_ * scale, ours.intercept_ * target_scale
                    ),
                )
            )
            libsvm = run_libsvm(X, y, C, args.limit)
            if libsvm is None:
                print(_row("svr-sklearn", C, eq, f"> {args.limit:g}", "—", None))
                continue
            coef, intercept, seconds = libsvm
            print(
                _row(
                    "svr-sklearn",
                    C,
                    eq,
                    f"{seconds:.3f}",
                    f"{svr_objective(X, y, coef, intercept, C, 0.0):.10g}",
                    coefficient_errors(problem, ship, eq, coef * scale, intercept * target_scale),
                )
            )
    started = time.perf_counter()
    for eq in EQUATIONS:
        LinearEpsilonSVR(C=1e8, fit_intercept=False).fit(problem.features[eq], problem.targets[eq])
    print(
        f"\nidentification setting (svr, C = 1e8, eps = 0, no intercept, user's units): "
        f"{time.perf_counter() - started:.3f} s for X, Y and N"
    )


if __name__ == "__main__":
    main()

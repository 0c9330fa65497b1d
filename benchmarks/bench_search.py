"""Benchmark: the reproduction's grid search, one solve per problem against the batched solves.

The problem is the reproduction's (:data:`shipid.jobs.reproduce.settings.PAPER`): the paper's
four training manoeuvres (300 s at 2 Hz), forward-difference accelerations (``euler``), the
grid C in 1e3..1e8 and epsilon in {0, 1e-10}, leave-one-manoeuvre-out scores: 3 equations x 12
grid points x 4 folds = 144 SVR fits, on ``--jobs`` local worker processes.

* one by one: the former dispatch, one task per (equation, grid point) running its four folds,
  each fold one batch-of-one solve (:func:`~shipid.identification.search.fold_scores` with a
  single point);
* batched: :func:`~shipid.identification.search.search_hyperparameters`, one task per
  (equation, fold) solving all grid points as one batch.

Both run in the same process on already started workers (a small search starts them first),
``--repeat`` times each, alternately; the best wall time of each is printed with the ratio, the
chosen (C, epsilon) of both (they must agree) and the largest relative difference of the scores.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_search.py [--repeat 3] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numpy.typing import NDArray

from shipid.executor import Executor
from shipid.identification import RegressionProblem, build_problem, search_hyperparameters
from shipid.identification.search import fold_scores, leave_one_group_out
from shipid.jobs.reproduce.settings import PAPER
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.terms import EQUATIONS


def paper_problem() -> RegressionProblem:
    """The regression problem of the reproduction's *grid* pipeline."""
    ship = load_ship("mariner")
    trials = simulate(ship, list(PAPER.training), duration=PAPER.training_duration, rate=PAPER.rate)
    assert isinstance(trials, list)
    return build_problem(trials, ship, "euler")


def point_scores(
    point: tuple[float, float], X: NDArray[np.float64], y: NDArray[np.float64], groups
) -> NDArray[np.float64]:
    """The four fold scores of one grid point, each fold a batch of one."""
    return np.array(
        [
            fold_scores("svr", [point], X[train], y[train], X[test], y[test])[0]
            for train, test in leave_one_group_out(groups)
        ]
    )


def one_by_one(
    problem: RegressionProblem, executor: Executor
) -> tuple[dict[str, tuple[float, float]], NDArray[np.float64]]:
    """Best (C, epsilon) per equation and the mean scores (equation, point), old dispatch."""
    points = [(C, eps) for C in PAPER.grid_C for eps in PAPER.grid_epsilon]
    tasks = [
        (point, problem.features[eq], problem.targets[eq], problem.trial_index)
        for eq in EQUATIONS
        for point in points
    ]
    scores = np.empty(len(tasks))
    for index, folds in executor.run(point_scores, tasks):
        scores[index] = folds.mean()
    table = scores.reshape(len(EQUATIONS), len(points))
    best = {eq: points[int(np.argmin(row))] for eq, row in zip(EQUATIONS, table, strict=True)}
    return best, table


def batched(
    problem: RegressionProblem, executor: Executor
) -> tuple[dict[str, tuple[float, float]], NDArray[np.float64]]:
    """The same from :func:`search_hyperparameters` (its table is sorted as ``points``)."""
    found = search_hyperparameters(
        problem, "svr", PAPER.grid_C, PAPER.grid_epsilon, executor=executor
    )
    best = {eq: (params["C"], params["epsilon"]) for eq, params in found.best.items()}
    return best, found.table["score"].to_numpy().reshape(len(EQUATIONS), -1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    problem = paper_problem()
    executor = Executor(args.jobs)
    search_hyperparameters(problem, "svr", (1e8,), (0.0,), executor=executor)  # start workers
    times: dict[str, list[float]] = {"one by one": [], "batched": []}
    results = {}
    for _ in range(args.repeat):
        for name, path in (("one by one", one_by_one), ("batched", batched)):
            started = time.perf_counter()
            results[name] = path(problem, executor)
            times[name].append(time.perf_counter() - started)
    for name, values in times.items():
        print(f"{name:>10}: {min(values):.2f} s (best of {len(values)}; all {values})")
    print(f"ratio: {min(times['one by one']) / min(times['batched']):.2f}x")
    (old_best, old_scores), (new_best, new_scores) = results["one by one"], results["batched"]
    print(f"chosen (C, epsilon): {new_best}")
    print(f"same choice: {old_best == new_best}")
    print(f"largest relative score difference: {np.max(np.abs(new_scores / old_scores - 1)):.1e}")


if __name__ == "__main__":
    main()

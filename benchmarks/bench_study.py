"""Benchmark: the noise study at one noise level, and its cells/s on each executor backend.

Runs :func:`shipid.study.run_noise_study` on the paper's training set (300 s at 2 Hz) with the
held-out predictions of :data:`shipid.study.HELD_OUT`, and prints the wall time and the summary.
``--scheduler`` runs it on Dask (``local``: a ``LocalCluster`` of ``--n-jobs`` worker
processes, started inside the timing; or a scheduler address).  ``--compare`` runs the same
study serially, on ``--n-jobs`` local processes and on a Dask ``LocalCluster`` of as many
workers, one after the other in this run, prints cells/s for each and checks that the three
give the same table bit for bit.

Run: ``.venv/bin/python benchmarks/bench_study.py [--level 0.01] [--seeds 20] [--n-jobs 2]
[--methods svr:central4,svr:spline,...] [--scheduler local|tcp://host:8786] [--compare]``.
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from shipid.cli.study import DEFAULT_METHODS
from shipid.executor import Executor
from shipid.study import StudyResult, StudySettings, run_noise_study


def timed_study(
    args: argparse.Namespace, methods: list[str], executor: Executor
) -> tuple[StudyResult, float]:
    """The study and its wall time, s."""
    started = time.perf_counter()
    result = run_noise_study(
        [args.level],
        args.seeds,
        methods,
        settings=StudySettings(n_jobs=args.n_jobs),
        executor=executor,
    )
    return result, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--methods", default=DEFAULT_METHODS)
    parser.add_argument("--scheduler", default=None, help="'local' or a Dask scheduler address")
    parser.add_argument("--compare", action="store_true", help="serial vs processes vs Dask")
    args = parser.parse_args()
    methods = args.methods.split(",")
    cells = args.seeds * len(methods)
    backends = (
        [Executor(1), Executor(args.n_jobs), Executor(args.n_jobs, "local")]
        if args.compare
        else [Executor(args.n_jobs, args.scheduler)]
    )
    runs = []
    for executor in backends:
        result, elapsed = timed_study(args, methods, executor)
        runs.append(result.runs)
        where = executor.scheduler or f"{executor.n_jobs} worker(s)"
        print(
            f"{executor.backend:>9} ({where}): {cells} cells ({args.seeds} seeds x "
            f"{len(methods)} methods at level {args.level:g}) in {elapsed:.1f} s wall, "
            f"{cells / elapsed:.3f} cells/s",
            flush=True,
        )
    print(result.summary.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    for other in runs[1:]:
        pd.testing.assert_frame_equal(other, runs[0], check_exact=True)
    if len(runs) > 1:
        print("the backends' tables are equal bit for bit")


if __name__ == "__main__":
    main()

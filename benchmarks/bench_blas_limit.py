"""Benchmark: the cost of one BLAS-thread limit, threadpoolctl's ``threadpool_limits`` against
the package's :func:`shipid.identification.blas.one_blas_thread` (one reused controller).

Imports what the reproduction imports first (the libraries ``threadpool_limits`` scans at each
call), then enters and leaves each limit ``--repeat`` times, alternately, and prints the median
wall time of one limit of each and their ratio.

Run: ``.venv/bin/python benchmarks/bench_blas_limit.py [--repeat 200]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

from threadpoolctl import threadpool_limits

import shipid.jobs.reproduce  # noqa: F401  (the reproduction's libraries loaded)
from shipid.identification.blas import one_blas_thread


def seconds(limit) -> float:
    """Wall time (s) to enter and leave one limit made by ``limit()``."""
    started = time.perf_counter()
    with limit():
        pass
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=200)
    args = parser.parse_args()
    ways = {
        "threadpool_limits(limits=1, user_api='blas')": lambda: threadpool_limits(
            limits=1, user_api="blas"
        ),
        "one_blas_thread()": one_blas_thread,
    }
    times: dict[str, list[float]] = {name: [] for name in ways}
    for _ in range(args.repeat):
        for name, limit in ways.items():
            times[name].append(seconds(limit))
    medians = {name: statistics.median(values) for name, values in times.items()}
    for name, median in medians.items():
        print(f"{name:46s} {1e3 * median:7.3f} ms per limit (median of {args.repeat})")
    old, new = medians.values()
    print(f"ratio: {old / new:.0f}x")


if __name__ == "__main__":
    main()

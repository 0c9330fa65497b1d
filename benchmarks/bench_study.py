"""Benchmark: the 20-seed noise study at one noise level (issue 5's target: under 10 minutes).

Runs :func:`shipid.study.run_noise_study` on the paper's training set (300 s at 2 Hz) with the
held-out predictions of :data:`shipid.study.HELD_OUT`, and prints the wall time and the summary.

Run: ``.venv/bin/python benchmarks/bench_study.py [--level 0.01] [--seeds 20] [--n-jobs 2]
[--methods svr:central4,svr:spline,...]``.
"""

from __future__ import annotations

import argparse
import time

from shipid.cli.study import DEFAULT_METHODS
from shipid.study import StudySettings, run_noise_study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--methods", default=DEFAULT_METHODS)
    args = parser.parse_args()
    methods = args.methods.split(",")
    started = time.perf_counter()
    result = run_noise_study(
        [args.level], args.seeds, methods, settings=StudySettings(n_jobs=args.n_jobs)
    )
    elapsed = time.perf_counter() - started
    print(result.summary.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(
        f"{args.seeds} seeds x {len(methods)} methods at level {args.level:g}: "
        f"{elapsed:.1f} s wall on {args.n_jobs} worker(s)"
    )


if __name__ == "__main__":
    main()

"""Benchmark: the cold compile of shipid's numba kernels, stage by stage.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_compile.py [--baseline SRC]

Each source tree is timed in a fresh process with an empty numba cache (``NUMBA_CACHE_DIR``
a new temporary folder), what every fresh install pays once (``python -m shipid.warmup``)
and CI pays on every run: one simulation (the single-trial kernel), a sensitivity pass, a
batch of two (the parallel kernel) and the kalman smoother (``build_problem``).  With
``--baseline SRC`` (e.g. the main checkout's ``src``) that tree is timed first in the same run.
Times are the process's CPU time (numba compiles in one thread, so this is the wall time of an
idle machine and varies less with the load of a shared one).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

STAGES = """
import json, math, time
start = time.process_time()
from shipid.identification.regression import build_problem
from shipid.manoeuvres import Turning, ZigZag
from shipid.ship import load_ship
from shipid.simulate import simulate, simulate_sensitivities
ship, zigzag = load_ship("mariner"), ZigZag(math.radians(20), math.radians(20))
times = {"import": time.process_time() - start}
def stage(name, run):
    started = time.process_time()
    run()
    times[name] = time.process_time() - started
stage("one trial", lambda: simulate(ship, zigzag, duration=60.0))
stage("sensitivities", lambda: simulate_sensitivities(ship, [zigzag], duration=60.0))
stage("batch", lambda: simulate(ship, [zigzag, Turning(math.radians(35))], duration=60.0))
stage("kalman", lambda: build_problem(simulate(ship, zigzag, duration=60.0), ship, "kalman"))
print(json.dumps(times))
"""


def cold_stages(src: Path) -> dict[str, float]:
    """Seconds per stage for the source tree ``src`` with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": cache}
        run = subprocess.run(
            [sys.executable, "-c", STAGES], env=env, check=True, capture_output=True, text=True
        )
    return json.loads(run.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="another source tree to time first")
    args = parser.parse_args()
    trees = {"this tree": Path(__file__).resolve().parents[1] / "src"}
    if args.baseline:
        trees = {f"baseline {args.baseline}": args.baseline, **trees}
    for name, src in trees.items():
        times = cold_stages(src)
        stages = ", ".join(f"{stage} {seconds:.1f} s" for stage, seconds in times.items())
        print(f"{name}: cold total {sum(times.values()):.1f} s CPU ({stages})")


if __name__ == "__main__":
    main()

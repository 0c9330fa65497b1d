"""Benchmark: the cold compile of shipid's numba kernels, stage by stage.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_compile.py [--baseline SRC]

Each source tree is timed in a fresh process with an empty numba cache (``NUMBA_CACHE_DIR``
a new temporary folder), what every fresh install pays once (``python -m shipid.warmup``)
and CI pays on every run: one simulation (the single-trial kernel), a sensitivity pass, a
batch of two (the parallel kernel) and the kalman smoother (``build_problem``).  With
``--baseline SRC`` (e.g. the main checkout's ``src``) that tree is timed first in the same run.
Stage times are the process's CPU time (numba compiles in one thread, so this is the wall time
of an idle machine and varies less with the load of a shared one); the wall time of all stages
follows.  The second line names each top-level kernel numba compiled and its compile seconds
(wall, callees included), from numba's ``numba:compile`` event recorder.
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
from numba.core import event
start, wall = time.process_time(), time.perf_counter()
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
with event.install_recorder("numba:compile") as recorder:
    stage("one trial", lambda: simulate(ship, zigzag, duration=60.0))
    stage("sensitivities", lambda: simulate_sensitivities(ship, [zigzag], duration=60.0))
    stage("batch", lambda: simulate(ship, [zigzag, Turning(math.radians(35))], duration=60.0))
    stage("kalman", lambda: build_problem(simulate(ship, zigzag, duration=60.0), ship, "kalman"))
kernels, depth = {}, 0
for stamp, ev in recorder.buffer:
    depth += 1 if ev.is_start else -1
    if ev.is_start and depth == 1:
        opened = stamp
    elif ev.is_end and depth == 0:
        name = ev.data["dispatcher"].py_func.__name__
        kernels[name] = kernels.get(name, 0.0) + stamp - opened
print(json.dumps({"stages": times, "wall": time.perf_counter() - wall, "kernels": kernels}))
"""


def cold_stages(src: Path) -> dict:
    """Seconds per stage, in all (wall) and per compiled top-level kernel for the source tree
    ``src`` with an empty numba cache."""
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
        run = cold_stages(src)
        times, wall = run["stages"], run["wall"]
        stages = ", ".join(f"{stage} {seconds:.1f} s" for stage, seconds in times.items())
        print(f"{name}: cold total {sum(times.values()):.1f} s CPU, {wall:.1f} s wall ({stages})")
        kernels = ", ".join(f"{kernel} {s:.1f} s" for kernel, s in run["kernels"].items())
        print(f"  compiled: {kernels}")


if __name__ == "__main__":
    main()

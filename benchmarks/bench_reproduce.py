"""Benchmark: the wall time of the main job, ``shipid reproduce``, stage by stage.

Runs :func:`shipid.jobs.reproduce.reproduce` with the paper's settings into a temporary folder and
prints the time at which each stage starts (its progress messages) and the total, from before
``import shipid``.  ``--cold`` first deletes numba's cached kernels of the package (the
``*.nbi``/``*.nbc`` files in its ``__pycache__`` folders), so compilation is timed as on a
fresh installation; ``--no-study`` leaves out the small noise study.

Run: ``.venv/bin/python benchmarks/bench_reproduce.py [--cold] [--no-study]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from dataclasses import replace
from pathlib import Path


def clear_numba_cache() -> int:
    """Delete the package's cached numba kernels; the number of files removed."""
    spec = importlib.util.find_spec("shipid")
    assert spec is not None and spec.origin is not None
    files = [
        path
        for pattern in ("*.nbi", "*.nbc")
        for path in Path(spec.origin).parent.rglob(f"__pycache__/{pattern}")
    ]
    for path in files:
        path.unlink()
    return len(files)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold", action="store_true", help="clear numba's cache first")
    parser.add_argument("--no-study", action="store_true", help="leave out the noise study")
    args = parser.parse_args()
    if args.cold:
        print(f"removed {clear_numba_cache()} cached kernel files")
    began = time.perf_counter()
    from shipid.jobs.reproduce import PAPER, reproduce

    settings = replace(PAPER, study_seeds=0) if args.no_study else PAPER
    last = [began]

    def progress(message: str) -> None:
        now = time.perf_counter()
        print(f"{now - began:6.1f} s (+{now - last[0]:5.1f}) {message}", flush=True)
        last[0] = now

    progress("imported shipid")
    with tempfile.TemporaryDirectory() as folder:
        reproduce(Path(folder) / "results", progress=progress, settings=settings)
    progress("done")
    kind = "cold" if args.cold else "warm"
    study = "without" if args.no_study else "with"
    print(f"reproduce ({kind} cache, {study} the noise study): {time.perf_counter() - began:.1f} s")


if __name__ == "__main__":
    main()

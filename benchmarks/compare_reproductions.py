"""Compare two ``shipid reproduce`` folders value by value: how far a change moved the results.

For each ``coefficients/*.json`` present in both, the largest relative difference of the
coefficients (|b - a| / |a|) and the coefficient where it is; for ``noise_study/summary.csv``,
the largest relative difference over its numeric cells, with its row and column.  Run the
reproduction at two commits into two folders first (``shipid reproduce --out A``).

Run: ``.venv/bin/python benchmarks/compare_reproductions.py A B``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd


def relative(a: float, b: float) -> float:
    """|b - a| / |a| (the absolute difference where a is 0)."""
    return abs(b - a) / abs(a) if a else abs(b - a)


def coefficients(first: Path, second: Path) -> None:
    for path in sorted((first / "coefficients").glob("*.json")):
        other = second / "coefficients" / path.name
        if not other.is_file():
            continue
        a = json.loads(path.read_text())["coefficients"]
        b = json.loads(other.read_text())["coefficients"]
        worst = max(a, key=lambda name: relative(a[name], b[name]))
        print(f"{path.stem}: largest relative difference {relative(a[worst], b[worst]):.2g} "
              f"({worst}: {a[worst]:.17g} -> {b[worst]:.17g})")  # fmt: skip


def study(first: Path, second: Path) -> None:
    a = pd.read_csv(first / "noise_study" / "summary.csv")
    b = pd.read_csv(second / "noise_study" / "summary.csv")
    numeric = [c for c in a.columns if c not in ("level", "method")]
    x, y = a[numeric].to_numpy(float), b[numeric].to_numpy(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(x != 0, np.abs(y - x) / np.abs(x), np.abs(y - x))
    rel = np.nan_to_num(rel, nan=0.0)
    i, j = np.unravel_index(np.argmax(rel), rel.shape)
    print(f"noise study summary: largest relative difference {rel[i, j]:.2g} "
          f"({a['method'][i]}, {numeric[j]}: {x[i, j]:.6g} -> {y[i, j]:.6g})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("first", type=Path)
    parser.add_argument("second", type=Path)
    args = parser.parse_args()
    coefficients(args.first, args.second)
    study(args.first, args.second)


if __name__ == "__main__":
    main()

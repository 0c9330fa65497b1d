"""Benchmark: the KVLCC2 case's regression fitted on subsets of its training trials (issue 11).

Runs the case ``kvlcc2`` (``src/shipid/cases/kvlcc2.toml``), then fits the case's model, with
the case's derivative and estimator and each trial about its own approach speed, on each
``--subset`` of the training trials (``LABEL=PART,PART,...``: the trials whose names contain
one of the parts; ``all`` for every one), and prints how each subset's model re-flies the
``--show`` training trials and predicts MARIN's zig-zags (closed loop, as the case does): the
first and second overshoot errors, predicted minus measured, deg.  It shows whether the model
can reproduce a record when fitted on it, and what the other trials do to that fit.

Run: ``.venv/bin/python benchmarks/bench_kvlcc2_subsets.py [--data ../shared/data/kvlcc2]``.
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import replace
from pathlib import Path

from shipid.identification import build_problem, fit_problem
from shipid.identification.pipeline import IdentifiabilityWarning
from shipid.jobs.casestudy import load_case, run_case
from shipid.trial import Trial
from shipid.validation import MeasuredComparison, approach_speed, compare_measured

SUBSETS = ("10_10_S only=10_10_S", "10/10s=10_10", "all=all")
SHOW = "10_10_S,10_10_P"


def overshoots(comparison: MeasuredComparison) -> str:
    """``name os1/os2`` errors of a zig-zag, or why the prediction failed."""
    name = comparison.name.replace("HSVA_CPMC_KVLCC2_Z_", "HSVA ").replace("_m", "")
    name = name.replace("MARIN_FREE_KVLCC2_", "MARIN ")
    if comparison.predicted is None:
        return f"{name} diverged"
    first, second = (
        comparison.errors.get(k, float("nan"))
        for k in ("first_overshoot_deg", "second_overshoot_deg")
    )
    return f"{name} {first:+.2f}/{second:+.2f}"


def chosen(trials: list[Trial], parts: list[str]) -> list[Trial]:
    """The trials whose names contain one of ``parts`` (every trial for ``["all"]``)."""
    return [t for t in trials if parts == ["all"] or any(p in t.name for p in parts)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data/kvlcc2"))
    parser.add_argument("--subset", action="append", help=f"LABEL=PART,... (default: {SUBSETS})")
    parser.add_argument("--show", default=SHOW, help="name parts of the training trials re-flown")
    args = parser.parse_args()
    case = load_case("kvlcc2")
    result = run_case(case, args.data)
    training = result.training
    shown = chosen(training, args.show.split(","))
    marin = [c.measured for c in result.predictions if c.kind == "zigzag"]
    print(f"model {result.identified.model.name}; os1/os2 errors, predicted minus measured, deg")
    for subset in args.subset or SUBSETS:
        label, _, parts = subset.partition("=")
        used = chosen(training, parts.split(","))
        if not used:
            parser.error(f"--subset {subset}: no training trial matches")
        ship = replace(case.ship, model=result.identified.model)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)  # one rudder angle: collinear
            problem = build_problem(used, ship, case.derivative, [approach_speed(t) for t in used])
            fit = fit_problem(problem, ship, case.method)
        fitted = replace(ship, coefficients=fit.values)
        compared = compare_measured(fitted, fit.vector(), shown + marin)
        print(f"fitted on {label} ({len(used)} trials): " + "; ".join(map(overshoots, compared)))


if __name__ == "__main__":
    main()

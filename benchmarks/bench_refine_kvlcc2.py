"""Benchmark: output-error refinement on real trials, the KVLCC2 case (issue 11).

Runs the case ``kvlcc2`` (``src/shipid/cases/kvlcc2.toml``: HSVA's 13 zig-zags train, OLS on
Savitzky-Golay accelerations, each trial about its own approach speed), then refines its
estimate by output error with the maximum-likelihood noise covariance on the training trials
(at their own rate, or resampled to ``--rate`` Hz), every trial about its own approach speed,
with the given segment, RK4 step, evaluations, ML reweightings and budget; ``--fit-only`` runs
the fit on all trials alone, without the leave-one-trial-out check; ``--trials`` keeps the
training trials whose names contain one of the given comma-separated parts; ``--free YN``
refines only the sway and yaw coefficients (the surge ones keep the regression's values, up
to one common factor), ``--free Yv,Nv,...`` only the named coefficients.  Printed: the time, the
refinement's message, and for each MARIN trial not trained on (and with ``--training`` each
training trial) the prediction errors of the regression and of the refined estimate (zig-zag
overshoots in deg; turn advance, transfer, tactical diameter in %, speed loss in percentage
points).

Run: ``.venv/bin/python benchmarks/bench_refine_kvlcc2.py [--data ../shared/data/kvlcc2]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from shipid.identification import (
    IdentifiedCoefficients,
    OutputErrorProblem,
    OutputErrorSettings,
    build_problem,
    fit_output_error,
    fit_problem,
    refine,
)
from shipid.jobs.casestudy import load_case, run_case
from shipid.trial import Trial
from shipid.validation import MeasuredComparison, approach_speed, compare_measured

SHOWN = (
    "first_overshoot_deg",
    "second_overshoot_deg",
    "advance_pct",
    "transfer_pct",
    "tactical_diameter_pct",
)


def errors(comparison: MeasuredComparison) -> str:
    """The comparison's main errors, or why it failed."""
    if comparison.predicted is None:
        return f"diverged ({comparison.problem})"
    shown = [f"{k} {comparison.errors[k]:+.2f}" for k in SHOWN if k in comparison.errors]
    if "speed_loss_pp" in comparison.errors:
        shown.append(f"speed_loss_pp {comparison.errors['speed_loss_pp']:+.2f}")
    return ", ".join(shown)


def free_basis(start: IdentifiedCoefficients, free: list[str]) -> np.ndarray | None:
    """Coefficients ``basis @ z`` with those ``free`` names (coefficient names, or equation
    letters X, Y, N for all of theirs) free and the others at ``start``'s values times one
    common factor; None when every coefficient is free."""
    names = list(start.values)
    fixed = [name not in free and name[0] not in free for name in names]
    if not any(fixed):
        return None
    columns = [np.where(fixed, start.vector(), 0.0)]
    columns += [np.eye(len(names))[:, i] for i, held in enumerate(fixed) if not held]
    return np.column_stack(columns)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data/kvlcc2"))
    parser.add_argument("--rate", type=float, default=0.0, help="Hz (0: the records' rate)")
    parser.add_argument("--segment", type=float, default=200.0)
    parser.add_argument("--budget", type=float, default=None, help="s for the refinement")
    parser.add_argument("--covariance", default="ml")
    parser.add_argument("--max-step", type=float, default=0.05, help="RK4 step, s")
    parser.add_argument("--max-evaluations", type=int, default=60)
    parser.add_argument("--ml-iterations", type=int, default=3)
    parser.add_argument(
        "--fit-only", action="store_true", help="one fit on all trials, no leave-one-out check"
    )
    parser.add_argument("--trials", default="", help="name parts of the trials to train on")
    parser.add_argument(
        "--training", action="store_true", help="also show the training trials re-flown"
    )
    parser.add_argument(
        "--free", default="XYN", help="equations (letters of XYN) or coefficient names, a,b,..."
    )
    args = parser.parse_args()
    case = load_case("kvlcc2")
    free = list(args.free) if set(args.free) <= set("XYN") else args.free.split(",")
    unknown = sorted(set(free) - set("XYN") - set(case.ship.model.coefficient_names))
    if not free or unknown:
        parser.error(f"--free: not an equation or a coefficient of the model: {unknown}")
    began = time.perf_counter()
    result = run_case(case, args.data)
    print(f"case (import, regression, predictions): {time.perf_counter() - began:.1f} s")
    parts = [part for part in args.trials.split(",") if part]
    training = [
        t
        for name in case.train
        for t in result.trials[name]
        if not parts or any(part in t.name for part in parts)
    ]
    by_name = {t.name: t for t in training}

    def regress(used: list[Trial]) -> IdentifiedCoefficients:
        full = [by_name[t.name] for t in used]  # the regression runs on the full-rate records
        speeds = [approach_speed(t) for t in full]
        problem = build_problem(full, case.ship, case.derivative, speeds)
        return fit_problem(problem, case.ship, case.method)

    settings = OutputErrorSettings(
        segment=args.segment,
        covariance=args.covariance,
        approach_speed="trial",
        time_budget=args.budget,
        max_step=args.max_step,
        max_evaluations=args.max_evaluations,
        ml_iterations=args.ml_iterations,
    )
    resampled = [t.resample(args.rate) for t in training] if args.rate else training
    basis = free_basis(result.identified, free)
    began = time.perf_counter()

    def progress(done: int, total: int) -> None:
        print(f"  fit {done} of {total} done at {time.perf_counter() - began:.0f} s", flush=True)

    if args.fit_only:
        problem = OutputErrorProblem(resampled, case.ship, settings)
        fit = fit_output_error(result.identified.vector(), problem, basis=basis)
        print(f"fit on {len(resampled)} trials: {time.perf_counter() - began:.1f} s; "
              f"{fit.status}, {fit.n_fits} fits, {fit.n_evaluations} evaluations")  # fmt: skip
    else:
        refinement = refine(
            result.identified,
            resampled,
            case.ship,
            regress=regress,
            basis=basis,
            settings=settings,
            progress=progress,
        )
        print(f"refinement on {len(resampled)} trials: "
              f"{time.perf_counter() - began:.1f} s; {refinement.message}")  # fmt: skip
        fit = refinement.fit
        print(f"full fit: {fit.status}, {fit.n_fits} fits")
    refined = fit.coefficients
    ship = replace(case.ship, coefficients=dict(zip(fit.names, refined, strict=True)))
    shown = result.predictions + (result.fits if args.training else [])
    after = compare_measured(ship, refined, [c.measured for c in shown], result.envelope)
    for before, now in zip(shown, after, strict=True):
        print(f"{before.name}:\n  regression: {errors(before)}\n  refined:    {errors(now)}")


if __name__ == "__main__":
    main()

"""Benchmark: the refinement's Jacobian by forward sensitivities against central differences.

Run on demand:  PYTHONPATH=src .venv/bin/python benchmarks/bench_jacobian.py [--duration 300]

The problem: the paper's four training trials (35 deg turn, 10/10, 15/15, 20/20 zig-zags) at
2 Hz, cut into 60 s shooting segments, all 40 coefficients and the segment states free, at the
true coefficients.  ``central_differences`` is the Jacobian the refinement used before
(central differences, step 1e-5 of each unknown's scale, all 92 perturbed simulations of every
segment in one batch), kept here as the baseline.  Printed: the median time of each over a few
repeats in this process (both compiled first) and the largest relative difference of a
column, ``max |J_sens - J_cd| / max |J_cd|`` per column.
"""

from __future__ import annotations

import argparse

import numpy as np

from bench_simulate import median_time  # this folder is on the path of a script run
from shipid.identification.output_error import OutputErrorProblem, OutputErrorSettings
from shipid.identification.output_error.fit import _Objective
from shipid.identification.output_error.problem import N_FREE_STATES as _N_FREE_STATES
from shipid.identification.output_error.problem import STATE_OF_CHANNEL as _STATE_OF_CHANNEL
from shipid.manoeuvres import paper_training_set
from shipid.ship import load_ship
from shipid.simulate import simulate

STEP = 1e-5  # in units of each unknown's scale, as the refinement used


def central_differences(objective: _Objective, theta: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The former Jacobian: central differences, every perturbed simulation in one batch."""
    problem = objective.problem
    coefficients, states = objective.split(theta)
    step = STEP * scale
    state_step = step[objective.n_coef :].reshape(states.shape)
    coef_sets, state_sets = [coefficients] * (2 * _N_FREE_STATES), []
    for i in range(_N_FREE_STATES):
        for sign in (1.0, -1.0):
            moved = states.copy()
            moved[:, i] += sign * state_step[:, i]
            state_sets.append(moved)
    for i in range(objective.n_coef):
        for sign in (1.0, -1.0):
            coef_sets.append(coefficients + sign * step[i] * objective.basis[:, i])
            state_sets.append(states)
    simulated = problem.simulate_sets(np.array(coef_sets), np.array(state_sets))
    plus_minus = [problem.residuals(sim, states) for sim in simulated]
    jac = np.zeros((len(plus_minus[0]), len(theta)))
    offset = 2 * _N_FREE_STATES
    for i in range(objective.n_coef):
        jac[:, i] = (plus_minus[offset + 2 * i] - plus_minus[offset + 2 * i + 1]) / (2 * step[i])
    first, rows = 0, []
    for seg in problem.segments:
        count = (seg.stop - seg.start + int(seg.boundary)) * _N_FREE_STATES
        rows.append(slice(first, first + count))
        first += count
    for i in range(_N_FREE_STATES):
        change = plus_minus[2 * i] - plus_minus[2 * i + 1]
        for j, seg in enumerate(problem.segments):
            column = objective.n_coef + j * _N_FREE_STATES + i
            jac[rows[j], column] = change[rows[j]] / (2 * state_step[j, i])
            if j > 0 and problem.segments[j - 1].boundary:
                c = _STATE_OF_CHANNEL.index(i)
                jac[rows[j - 1].stop - _N_FREE_STATES + c, column] = (
                    -problem.continuity / problem.sigma[seg.trial, c]
                )
    return jac


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=300.0, help="trial length, s")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    ship = load_ship("mariner")
    trials = simulate(ship, paper_training_set(), duration=args.duration, rate=2)
    assert isinstance(trials, list)
    problem = OutputErrorProblem(trials, ship, OutputErrorSettings(segment=60.0))
    start = ship.coefficient_vector()
    objective = _Objective(problem, start, np.eye(len(start)))
    theta = np.concatenate([start, problem.measured_states().ravel()])
    scale = np.concatenate([np.maximum(np.abs(start), 1e-6), problem.state_scale().ravel()])
    exact, approx = objective.jacobian(theta), central_differences(objective, theta, scale)
    t_sens = median_time(lambda: objective.jacobian(theta), args.repeat)
    t_cd = median_time(lambda: central_differences(objective, theta, scale), args.repeat)
    column_gap = np.max(np.abs(exact - approx), axis=0) / np.max(np.abs(approx), axis=0)
    print(
        f"{len(trials)} trials of {args.duration:g} s, {problem.n_segments} segments: "
        f"Jacobian {exact.shape[0]} x {exact.shape[1]}"
    )
    print("| method | time | speed-up |")
    print("|---|---|---|")
    print(f"| central differences (92 simulations of each segment) | {t_cd:.2f} s | 1x |")
    print(f"| forward sensitivities (one pass) | {t_sens:.2f} s | {t_cd / t_sens:.1f}x |")
    print(
        "largest relative column difference, sensitivities vs central differences: "
        f"{column_gap.max():.1e} (median {np.median(column_gap):.1e})"
    )


if __name__ == "__main__":
    main()

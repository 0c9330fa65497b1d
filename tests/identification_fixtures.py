"""Shared data for the identification tests: the paper's training set, simulated once."""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache
from pathlib import Path

from shipid.identification import RegressionProblem, build_problem
from shipid.manoeuvres import paper_training_set
from shipid.ship import Ship, load_ship
from shipid.simulate import simulate
from shipid.trial import Trial


@cache
def mariner() -> Ship:
    return load_ship("mariner")


@cache
def training_trials() -> tuple[Trial, ...]:
    """35 deg turn and 10/10, 15/15, 20/20 zig-zags: 300 s at 2 Hz, 2400 samples."""
    trials = simulate(mariner(), paper_training_set(), duration=300, rate=2)
    assert isinstance(trials, list)
    return tuple(trials)


@cache
def training_problem(derivative: str = "central4") -> RegressionProblem:
    return build_problem(training_trials(), mariner(), derivative)


def write_trials(folder: Path, trials: Iterable[Trial]) -> list[Path]:
    """Write trials as ``<name>.csv`` into ``folder``; their paths, in order."""
    paths = []
    for trial in trials:
        path = folder / f"{trial.name}.csv"
        trial.write(path)
        paths.append(path)
    return paths

"""Shared test data and helpers: the Mariner and the paper's training set (simulated once),
and writers of synthetic measured-trial sources and format files for the import tests.

One mechanism: data are built once by the cached functions here; ``conftest.py`` exposes the
ones tests take as fixtures.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Iterable
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from shipid.identification import RegressionProblem, build_problem
from shipid.manoeuvres import Turning, ZigZag, paper_training_set
from shipid.model import ABKOWITZ_ASYMMETRIC, ASYMMETRY_TERMS
from shipid.ship import Ship, load_ship
from shipid.simulate import simulate
from shipid.trial import Trial

REPOSITORY = Path(__file__).resolve().parents[1]
KVLCC2_DATA = (REPOSITORY / ".." / "shared" / "data" / "kvlcc2").resolve()
"""The SIMMAN 2008 KVLCC2 free-running tests, beside the repository when present."""


# -- the Mariner and the paper's training set --------------------------------------------------


@cache
def mariner() -> Ship:
    return load_ship("mariner")


def asymmetric_mariner(**asymmetry: float) -> Ship:
    """The Mariner's coefficients in the ``abkowitz-asymmetric`` model (without Xuuu, its
    constants Y0... N0uu zero): the asymmetry terms zero except those given."""
    values = {k: v for k, v in mariner().coefficients.items() if k != "Xuuu"}
    values.update(dict.fromkeys(("Y0", "Y0u", "Y0uu", "N0", "N0u", "N0uu"), 0.0))
    names = [name for names in ASYMMETRY_TERMS.values() for name in names]
    values.update({**dict.fromkeys(names, 0.0), **asymmetry})
    return replace(mariner(), model=ABKOWITZ_ASYMMETRIC, coefficients=values)


@cache
def training_trials() -> tuple[Trial, ...]:
    """35 deg turn and 10/10, 15/15, 20/20 zig-zags: 300 s at 2 Hz, 2400 samples."""
    trials = simulate(mariner(), paper_training_set(), duration=300, rate=2)
    assert isinstance(trials, list)
    return tuple(trials)


@cache
def training_problem(derivative: str = "central4") -> RegressionProblem:
    return build_problem(training_trials(), mariner(), derivative)


SHORT = [
    ZigZag(math.radians(20), math.radians(20)),
    ZigZag(math.radians(10), math.radians(10), first="port"),
    Turning(math.radians(35)),
]
"""Three short manoeuvres for the refinement tests (both turning directions)."""


COARSE_STEP = 0.25
"""s: an RK4 step five times the default that keeps the heading of the :data:`SHORT` and the
paper's training manoeuvres within 4e-4 deg of it (zig-zags; 4e-7 deg on the turn).  Trials
simulated with it and refined with it (``OutputErrorSettings(max_step=COARSE_STEP)``) agree to
rounding, as at the default step, for a fifth of the integration cost."""


@cache
def short_trials(
    ship_name: str = "mariner", coarse: bool = False, **changes: float
) -> tuple[Trial, ...]:
    """:data:`SHORT`, 120 s at 2 Hz, simulated with the ship's coefficients ``changes`` applied
    (``coarse``: at the RK4 step :data:`COARSE_STEP`)."""
    ship = load_ship(ship_name).with_coefficients(changes)
    step = {"max_step": COARSE_STEP} if coarse else {}
    trials = simulate(ship, SHORT, duration=120, rate=2, **step)
    assert isinstance(trials, list)
    return tuple(trials)


@cache
def short_problem() -> RegressionProblem:
    """The regression problem of :func:`short_trials` (central4 accelerations, 708 samples):
    for fits repeated many times (a linear SVR costs about 4x as much on the 2384 samples of
    :func:`training_problem`)."""
    return build_problem(short_trials(), mariner(), "central4")


def write_trials(folder: Path, trials: Iterable[Trial]) -> list[Path]:
    """Write trials as ``<name>.csv`` into ``folder``; their paths, in order."""
    paths = []
    for trial in trials:
        path = folder / f"{trial.name}.csv"
        trial.write(path)
        paths.append(path)
    return paths


# -- synthetic measured-trial sources (import tests) ---------------------------------------------

SOURCE_NAMES = ["time", "X", "Y", "HDG", "UU", "VV", "R", "RUD", "CMD"]
CHANNEL_OF = dict(
    zip(SOURCE_NAMES, ["t", "x", "y", "psi", "u", "v", "r", "delta", "delta_c"], strict=True)
)

BASE_FORMAT: dict[str, dict[str, Any]] = {
    "source": {"delimiter": "\t", "header_lines": 2, "encoding": "utf-8", "columns": SOURCE_NAMES},
    "columns": {channel: name for name, channel in CHANNEL_OF.items()},
    "units": {
        "t": "s",
        "x": "m",
        "y": "m",
        "psi": "rad",
        "u": "m/s",
        "v": "m/s",
        "r": "rad/s",
        "delta": "rad",
        "delta_c": "rad",
    },
    "frame": {"velocities": "body"},
}


@cache
def zigzag() -> Trial:
    """The Mariner's 10/10 zig-zag, first execute at 10 s, 200 s at 4 Hz."""
    plan = ZigZag(np.radians(10), np.radians(10), execute_time=10.0)
    trial = simulate(mariner(), plan, duration=200, rate=4)
    assert isinstance(trial, Trial)
    return trial


@cache
def turn() -> Trial:
    """The Mariner's 35 deg starboard turn, 200 s at 2 Hz."""
    trial = simulate(mariner(), Turning(math.radians(35)), duration=200, rate=2)
    assert isinstance(trial, Trial)
    return trial


def source_columns(trial: Trial) -> dict[str, np.ndarray]:
    """The trial's channels under the source names of :data:`SOURCE_NAMES` (SI, body-fixed)."""
    return {name: getattr(trial, channel) for name, channel in CHANNEL_OF.items()}


def format_dict(**tables: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """:data:`BASE_FORMAT` with the given tables updated key by key (None deletes a key)."""
    document = copy.deepcopy(BASE_FORMAT)
    for table, values in tables.items():
        target = document.setdefault(table, {})
        for key, value in values.items():
            if value is None:
                target.pop(key, None)
            else:
                target[key] = value
    return document


def toml_text(document: dict[str, dict[str, Any]]) -> str:
    """A TOML text of tables of strings, numbers and lists (JSON literals are valid TOML)."""
    lines = []
    for table, values in document.items():
        lines.append(f"[{table}]")
        lines += [f'"{key}" = {json.dumps(value)}' for key, value in values.items()]
    return "\n".join(lines) + "\n"


def write_format(path: Path, **tables: dict[str, Any]) -> Path:
    path.write_text(toml_text(format_dict(**tables)), encoding="utf-8")
    return path


def write_source(
    path: Path,
    columns: dict[str, np.ndarray],
    *,
    delimiter: str = "\t",
    header: tuple[str, ...] = ("synthetic trial", "written by the tests"),
    number: str = "{:.12g}",
    numbers: dict[str, str] | None = None,
    encoding: str = "utf-8",
    blank_rows: tuple[int, ...] = (),
) -> Path:
    """A text table of ``columns`` (one row per sample) after ``header`` lines.

    ``numbers`` overrides the ``number`` format per column; ``blank_rows``: row indices before
    which a row of empty fields is inserted (the row count: at the end).
    """
    table = np.column_stack(list(columns.values()))
    formats = [(numbers or {}).get(name, number) for name in columns]
    blank = delimiter * (len(columns) - 1) if delimiter != " " else "   "
    lines = list(header)
    for i, row in enumerate(table):
        lines += [blank] * blank_rows.count(i)
        lines.append(delimiter.join(f.format(value) for f, value in zip(formats, row, strict=True)))
    lines += [blank] * blank_rows.count(len(table))
    path.write_bytes(("\n".join(lines) + "\n").encode(encoding))
    return path


ESTIMABLE = {"u": "UU", "v": "VV", "r": "R"}
"""The source columns of the channels the importer can estimate."""


def lacking_source(
    trial: Trial, lacks: str, noise: float = 0.0, seed: int = 0
) -> dict[str, np.ndarray]:
    """:func:`source_columns` without the columns of the channels ``lacks`` (e.g. ``"uvr"``),
    with white noise of ``noise`` times 0.05 m on x, y and 0.05 deg on the heading."""
    rng = np.random.default_rng(seed)
    columns = source_columns(trial)
    for channel in lacks:
        del columns[ESTIMABLE[channel]]
    for name, sigma in (("X", 0.05), ("Y", 0.05), ("HDG", math.radians(0.05))):
        columns[name] = columns[name] + noise * sigma * rng.standard_normal(len(trial))
    return columns


def lacking_format(path: Path, lacks: str, **tables: dict[str, Any]) -> Path:
    """:func:`write_format` for :func:`lacking_source` (no ``[frame] velocities`` without u, v),
    the given tables merged in key by key."""
    dropped = dict.fromkeys(lacks)
    document: dict[str, dict[str, Any]] = {
        "source": {"columns": [n for n in SOURCE_NAMES if CHANNEL_OF[n] not in lacks]},
        "columns": dropped,
        "units": dropped,
        "frame": {"velocities": None} if "u" in lacks else {},
    }
    for table, values in tables.items():
        document[table] = {**document.get(table, {}), **values}
    return write_format(path, **document)

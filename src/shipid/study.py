"""The noise study: identification methods compared over noise levels and seeds.

For every noise level and seed the paper's training set (35 deg turn, 10/10, 15/15, 20/20
zig-zags) gets relative measurement noise on x, y, psi, u, v, r (:mod:`shipid.noise`), and every
method identifies the 40 coefficients from the same noisy trials.  Each result is scored by its
coefficient errors against the ship's own and by predictions of manoeuvres not in the training
set (:data:`HELD_OUT`: 35 deg turns to port and starboard, 20/10 and 30/30 zig-zags), simulated
with the identified and the true coefficients (:func:`shipid.validation.validate`).

A method is a :class:`~shipid.identification.pipeline.Pipeline` named by its spec
``ESTIMATOR:DERIVATIVE[+REMEDY][+refine]`` (:meth:`Pipeline.from_spec
<shipid.identification.pipeline.Pipeline.from_spec>`; the CLI separates methods by commas, so
custom ties are for the Python API): ``+refine`` runs the output-error refinement (10-30 s per
run on the training set), which keeps the ties of a ``structured`` remedy.

Seeds: trial ``i`` of seed ``s`` is perturbed with the seed drawn from
``numpy.random.SeedSequence([s, i])``, the same at every level (common random numbers: the
levels differ only in scale), and noise injection uses ``s``.

Execution: every (level, seed, method) is a *cell*, run through a
:class:`~shipid.executor.Executor` (serial, local processes or Dask) and collected in grid
order, so the same arguments give the same tables, bit for bit, on every backend.  A cell is
named by :func:`cell_key`, a hash of its inputs (method, level, seed, durations and rate, the
ship, the package version); given a cell folder, :func:`run_noise_study` writes each cell there
as it finishes (``<key>.json``: the result's coefficient document plus the cell's inputs and
score row) and takes the cells already there instead of recomputing them, so an interrupted
study resumes where it stopped (:func:`run_study_folder`).
"""

from __future__ import annotations

import json
import math
import shutil
import textwrap
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shipid.errors import InputError, positive
from shipid.executor import Executor, task_key
from shipid.files import atomic_output, staged_directory
from shipid.identification import IdentifiedCoefficients
from shipid.identification.pipeline import Pipeline, RefinementFailed
from shipid.identification.regression import build_problem
from shipid.manoeuvres import Manoeuvre, Turning, ZigZag, paper_training_set
from shipid.model import Model
from shipid.noise import NoiseModel
from shipid.ship import Ship, load_ship
from shipid.simulate import coarsest_step, simulate
from shipid.terms import EQUATIONS
from shipid.trial import Trial
from shipid.validation import Validation, validate

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from shipid.metrics import TrialMetrics

HELD_OUT: tuple[Manoeuvre, ...] = (
    Turning(math.radians(35), side="port"),
    Turning(math.radians(35), side="starboard"),
    ZigZag(math.radians(20), math.radians(10)),
    ZigZag(math.radians(30), math.radians(30)),
)
"""Prediction manoeuvres; the starboard turn differs from the training turn in duration only."""


@dataclass(frozen=True)
class StudySettings:
    """Durations and sampling of the study's simulations (s, Hz), the heading accuracy of the
    refinements' integration (``step_tolerance_deg``: their RK4 step is the largest of
    :data:`shipid.simulate.STEP_CANDIDATES` that keeps the clean training trials' heading
    within it, :func:`~shipid.simulate.coarsest_step`; noisy data need no finer) and the
    parallelism (``n_jobs``: local processes of the default :class:`~shipid.executor.Executor`)."""

    training_duration: float = 300.0
    rate: float = 2.0
    turn_duration: float = 720.0
    zigzag_duration: float = 480.0
    step_tolerance_deg: float = 1e-3
    n_jobs: int = 2

    def __post_init__(self) -> None:
        positive(self.step_tolerance_deg, "step_tolerance_deg")
        Executor(n_jobs=self.n_jobs)  # validates n_jobs

    def simulation(self) -> dict[str, float]:
        """The settings that change a cell's result (all but ``n_jobs``)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "n_jobs"}


@dataclass(frozen=True)
class StudyResult:
    """The study's tables.

    Attributes
    ----------
    runs : DataFrame
        One row per (level, seed, method); columns in :func:`_score`.
    summary : DataFrame
        One row per (level, method): medians over seeds (see :func:`summarise`).
    results : dict
        The identified coefficients of every run, keyed ``(level, seed, method label)``.
    computed : int
        The cells computed by this run (the others were read from the cell folder).
    """

    runs: pd.DataFrame
    summary: pd.DataFrame = field(repr=False)
    results: dict[tuple[float, int, str], IdentifiedCoefficients] = field(
        default_factory=dict, repr=False
    )
    computed: int = 0


def check_levels(levels: Iterable[float]) -> tuple[float, ...]:
    """The levels as floats; :class:`InputError` unless finite, non-negative and not empty."""
    values = tuple(float(level) for level in levels)
    if not values or not all(math.isfinite(v) and v >= 0 for v in values):
        raise InputError(f"noise levels must be finite and non-negative, got {list(values)}")
    return values


def check_seeds(seeds: int | Sequence[int]) -> tuple[int, ...]:
    """Seeds ``0 .. seeds - 1`` for a count, or the given integers; :class:`InputError` else."""
    if isinstance(seeds, bool) or not isinstance(seeds, int | Sequence):
        raise InputError(f"seeds must be a count or a list of integers, got {seeds!r}")
    if isinstance(seeds, int):
        if seeds < 1:
            raise InputError(f"the number of seeds must be at least 1, got {seeds}")
        return tuple(range(seeds))
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise InputError(f"seeds must be integers, got {list(seeds)!r}")
    return tuple(seeds)


MAJOR_SHARE = 0.1
"""A coefficient is *major* when its force contribution is at least this share of the largest
in its equation (see :func:`major_coefficients`)."""


def major_coefficients(
    ship: Ship, clean: Sequence[Trial], share: float = MAJOR_SHARE
) -> tuple[str, ...]:
    """The coefficients with the largest force contributions on the clean training trials.

    The contribution of coefficient ``j`` is ``|c_j| RMS(column j)`` (the RMS of its term of
    eqs. (2)-(4) over the trials), with the ship's own ``c_j``; those at least ``share`` times
    the largest of their equation are returned, in term order.
    """
    problem = build_problem(clean, ship, "central4")
    major: list[str] = []
    for eq in EQUATIONS:
        names = problem.column_names[eq]
        rms = np.sqrt(np.mean(problem.features[eq] ** 2, axis=0))
        contribution = np.abs([ship.coefficients[name] for name in names]) * rms
        largest = float(contribution.max())
        major += [n for n, c in zip(names, contribution, strict=True) if c >= share * largest]
    return tuple(major)


def trial_seed(seed: int, index: int) -> int:
    """The noise seed of training trial ``index`` under study seed ``seed``."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def run_noise_study(
    levels: Iterable[float],
    seeds: int | Sequence[int],
    methods: Sequence[str],
    ship: Ship | None = None,
    settings: StudySettings = StudySettings(),
    executor: Executor | None = None,
    cells: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> StudyResult:
    """Identify with every method at every noise level and seed, and score the results.

    Parameters
    ----------
    levels : iterable of float
        Relative noise levels (0.01: sigma = 1 % of each channel's standard deviation).
    seeds : int or sequence of int
        A number of seeds (0, 1, ...) or the seeds themselves.
    methods : sequence of str
        Method specs (:meth:`Pipeline.from_spec`).
    ship : Ship, optional
        The true ship (default the Mariner).
    settings : StudySettings
    executor : Executor, optional
        Where the cells run (default: ``settings.n_jobs`` local processes).
    cells : path, optional
        A folder (made when the first cell finishes): each cell is written there as it
        finishes, and cells already there (same key) are read instead of computed; the tables
        are assembled from it.
    progress : callable, optional
        Called as ``progress(done, total)`` (cells) at the start and after each cell.

    Raises
    ------
    InputError
        On a bad level, seed or method, before any work is done.
    """
    grid = _cell_grid(levels, seeds, methods)
    ship = ship or load_ship("mariner")
    keys = [cell_key(ship, *cell, settings) for cell in grid]
    folder = None if cells is None else Path(cells)
    done = _stored_cells(folder, keys)
    todo = [i for i in range(len(grid)) if i not in done]
    report = progress or (lambda done, total: None)
    report(len(done), len(grid))
    executor = executor or Executor(settings.n_jobs)
    for index, cell in _computed_cells(executor, ship, grid, todo, settings):
        if folder is not None:
            _write_cell(folder, keys[index], cell_inputs(ship, *grid[index], settings), *cell)
        done[index] = cell
        report(len(done), len(grid))
    if folder is not None:  # the same tables whether cells were computed now or before
        done = _stored_cells(folder, keys)
    import pandas as pd

    parts = [done[i] for i in range(len(grid))]
    runs = pd.DataFrame([row for row, _ in parts])
    results = {(row["level"], row["seed"], row["method"]): result for row, result in parts}
    return StudyResult(runs, summarise(runs), results, computed=len(todo))


Cell = tuple[dict[str, Any], IdentifiedCoefficients]
"""A finished cell: its score row and its result."""


def _computed_cells(
    executor: Executor,
    ship: Ship,
    grid: Sequence[tuple[float, int, Pipeline]],
    todo: Sequence[int],
    settings: StudySettings,
) -> Iterator[tuple[int, Cell]]:
    """(grid index, cell) of the ``todo`` cells, as each finishes on ``executor``.

    The refining cells, several times slower than the others, are sent first, so that none of
    them starts last and leaves the other workers idle (longest first)."""
    if not todo:
        return
    order = sorted(todo, key=lambda i: grid[i][2].refine is None)
    shared = _shared_inputs(ship, settings)
    for j, cell in executor.run(_run_cell, [grid[i] for i in order], shared):
        yield order[j], cell


def _stored_cells(folder: Path | None, keys: Sequence[str]) -> dict[int, Cell]:
    """The cells of ``keys`` (by position) that ``folder`` holds; none without a folder."""
    if folder is None:
        return {}
    return {i: cell for i, key in enumerate(keys) if (cell := _read_cell(folder, key))}


def _cell_grid(
    levels: Iterable[float], seeds: int | Sequence[int], methods: Sequence[str]
) -> list[tuple[float, int, Pipeline]]:
    """Every (level, seed, method) of the study, checked, in table order."""
    pipelines = [Pipeline.from_spec(spec) for spec in methods]
    if not pipelines:
        raise InputError("no methods given")
    return [
        (level, seed, pipeline)
        for level in check_levels(levels)
        for seed in check_seeds(seeds)
        for pipeline in pipelines
    ]


def _shared_inputs(ship: Ship, settings: StudySettings) -> tuple[Any, ...]:
    """The arguments every cell shares: ship, clean training trials, major coefficients,
    settings and the refinements' RK4 step (s)."""
    training = paper_training_set()
    duration, rate = settings.training_duration, settings.rate
    clean = simulate(ship, training, duration=duration, rate=rate)
    assert isinstance(clean, list)
    tolerance = math.radians(settings.step_tolerance_deg)
    step = coarsest_step(ship, training, duration=duration, rate=rate, tolerance=tolerance)
    return ship, clean, major_coefficients(ship, clean), settings, step


def cell_inputs(
    ship: Ship, level: float, seed: int, pipeline: Pipeline, settings: StudySettings
) -> dict[str, Any]:
    """Everything a cell's result depends on, as plain JSON types."""
    return {
        "method": pipeline.label,
        "level": level,
        "seed": seed,
        "settings": settings.simulation(),
        "ship": _ship_document(ship),
        "version": _version(),
    }


def cell_key(
    ship: Ship, level: float, seed: int, pipeline: Pipeline, settings: StudySettings
) -> str:
    """The cell's name: :func:`~shipid.executor.task_key` of :func:`cell_inputs`."""
    return task_key(cell_inputs(ship, level, seed, pipeline, settings))


def _ship_document(ship: Ship) -> dict[str, Any]:
    """The ship's fields as plain JSON types (mappings and the rudder limits as dicts, the
    model as its spec)."""
    document: dict[str, Any] = {}
    for item in fields(ship):
        value = getattr(ship, item.name)
        if isinstance(value, Model):
            value = value.to_spec()
        elif isinstance(value, Mapping):
            value = dict(value)
        elif hasattr(value, "__dataclass_fields__"):
            value = {f.name: getattr(value, f.name) for f in fields(value)}
        document[item.name] = value
    return document


def _version() -> str:
    try:
        return metadata.version("shipid")
    except metadata.PackageNotFoundError:
        return "unknown"


def _write_cell(
    folder: Path,
    key: str,
    inputs: Mapping[str, Any],
    row: Mapping[str, Any],
    result: IdentifiedCoefficients,
) -> None:
    """``folder/<key>.json``: the result's coefficient document (:meth:`IdentifiedCoefficients
    .to_json`) with a member ``cell`` holding the inputs and the score row."""
    document = {**json.loads(result.to_json()), "cell": {"inputs": inputs, "row": row}}
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_output(folder / f"{key}.json") as tmp:
        Path(tmp).write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")


def _read_cell(folder: Path, key: str) -> Cell | None:
    """The (score row, result) stored under ``key``, or None if there is none."""
    path = folder / f"{key}.json"
    if not path.is_file():
        return None
    row = json.loads(path.read_text(encoding="utf-8"))["cell"]["row"]
    return row, IdentifiedCoefficients.read_json(path)


def run_study_folder(
    out: str | Path,
    levels: Iterable[float],
    seeds: int | Sequence[int],
    methods: Sequence[str],
    ship: Ship | None = None,
    settings: StudySettings = StudySettings(),
    executor: Executor | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> StudyResult:
    """:func:`run_noise_study` with its cells in ``out/cells``, then ``runs.csv``,
    ``summary.csv`` and ``noise_study.png`` written into ``out``.

    An existing ``out`` is continued with ``resume`` (its finished cells are kept) or started
    again with ``force`` (its cells are dropped); otherwise it is an :class:`InputError`, as is
    bad input, both before anything is written.
    """
    _cell_grid(levels, seeds, methods)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {str(out)!r} is a file, not a folder")
    if out.exists() and not (resume or force):
        raise InputError(
            f"output folder {str(out)!r} exists; use --resume to continue it "
            "or --force to start again"
        )
    if force and not resume and (out / "cells").exists():
        shutil.rmtree(out / "cells")
    result = run_noise_study(
        levels, seeds, methods, ship, settings, executor, out / "cells", progress
    )
    write_study_files(result, out, out / "noise_study.png")
    return result


def _run_cell(
    ship: Ship,
    clean: Sequence[Trial],
    major: Sequence[str],
    settings: StudySettings,
    step: float,
    level: float,
    seed: int,
    pipeline: Pipeline,
) -> tuple[dict[str, Any], IdentifiedCoefficients]:
    """One method on one noisy copy of the training set: its score row and its result (a
    refinement integrating at ``step`` s).  A refinement whose simulation diverges does not
    end the study: the row scores the regression estimate it started from, with
    ``refinement_failed`` true.  The pipeline's warnings about its input (noisy accelerations)
    are not shown: the study feeds every method noisy data on purpose and scores the result."""
    noise = NoiseModel(relative=level)
    noisy = [noise.apply(trial, trial_seed(seed, i)) for i, trial in enumerate(clean)]
    if pipeline.refine is not None:
        pipeline = replace(pipeline, refine=replace(pipeline.refine, max_step=step))
    try:
        result, failed = pipeline.fit(noisy, ship, seed=seed, warn=False), False
    except RefinementFailed as error:  # a refinement simulation diverged: score its start
        result, failed = error.start, True
    row = {"level": level, "seed": seed, "method": pipeline.label, "refinement_failed": failed}
    return {**row, **_score(ship, result, major, settings)}, result


def _score(
    ship: Ship, result: IdentifiedCoefficients, major: Sequence[str], settings: StudySettings
) -> dict[str, Any]:
    """Coefficient errors and held-out prediction errors of one result.

    Columns: ``coef_median_pct``, ``coef_worst_pct``, ``coef_worst``, ``coef_major_worst_pct``
    and ``coef_major_worst`` (the largest error among the ``major`` coefficients, and whose);
    ``undetermined`` (the coefficients flagged undetermined by an attached uncertainty,
    comma-separated; ``None`` without one); per held-out manoeuvre
    ``heading_rmse_deg:<label>``; per turn ``td_error_pct:<label>`` (tactical diameter,
    100 (predicted - true) / true); per zig-zag ``overshoot1_error_deg:<label>`` and
    ``overshoot2_error_deg:<label>`` (predicted - true); ``diverged`` (a prediction blew up:
    its columns are NaN).
    """
    summary = result.summary()
    errors = result.relative_errors_pct()
    major_worst = max(major, key=lambda name: abs(errors[name]))
    uncertainty = result.uncertainty
    row: dict[str, Any] = {
        "coef_median_pct": summary["median_error_pct"],
        "coef_worst_pct": summary["worst_error_pct"],
        "coef_worst": summary["worst"],
        "coef_major_worst_pct": abs(errors[major_worst]),
        "coef_major_worst": major_worst,
        "undetermined": ",".join(uncertainty.undetermined) if uncertainty else None,
    }
    try:
        compared = _predict(ship, result.vector(), settings)
    except InputError:  # validate's message for a simulation that diverged
        return {**row, **{key: math.nan for key in _prediction_keys()}, "diverged": True}
    for check in compared:
        row.update(_prediction_errors(check))
    return {**row, "diverged": False}


def _predict(ship: Ship, vector: np.ndarray, settings: StudySettings) -> list[Validation]:
    turns = [m for m in HELD_OUT if isinstance(m, Turning)]
    zigzags = [m for m in HELD_OUT if isinstance(m, ZigZag)]
    return [
        *validate(ship, vector, turns, duration=settings.turn_duration, rate=settings.rate),
        *validate(ship, vector, zigzags, duration=settings.zigzag_duration, rate=settings.rate),
    ]


def _metric(metrics: TrialMetrics | None, key: str) -> float:
    value = None if metrics is None else metrics.value(key)
    return math.nan if value is None else value


def _prediction_errors(check: Validation) -> dict[str, float]:
    ref, pred = check.reference_metrics, check.predicted_metrics
    errors = {f"heading_rmse_deg:{check.name}": check.heading_rmse_deg}
    if ref is not None and ref.kind == "turning":
        true = _metric(ref, "tactical_diameter_m")
        errors[f"td_error_pct:{check.name}"] = (
            100 * (_metric(pred, "tactical_diameter_m") - true) / true
        )
    else:
        for which in ("first", "second"):
            key = f"{which}_overshoot_deg"
            number = "1" if which == "first" else "2"
            errors[f"overshoot{number}_error_deg:{check.name}"] = _metric(pred, key) - _metric(
                ref, key
            )
    return errors


def _prediction_keys() -> list[str]:
    keys = []
    for manoeuvre in HELD_OUT:
        keys.append(f"heading_rmse_deg:{manoeuvre.label}")
        if isinstance(manoeuvre, Turning):
            keys.append(f"td_error_pct:{manoeuvre.label}")
        else:
            keys += [f"overshoot{n}_error_deg:{manoeuvre.label}" for n in ("1", "2")]
    return keys


SUMMARY_COLUMNS: dict[str, str] = {
    "coef_median_pct": "median over coefficients of |relative error|, %",
    "coef_worst_pct": "largest |relative error| over coefficients, %",
    "coef_major_worst_pct": "largest |relative error| of the major coefficients, %",
    "td_error_pct": "largest |tactical diameter error| of the two turns, %",
    "overshoot_error_deg": "largest |overshoot error| of the held-out zig-zags, deg",
    "heading_rmse_deg": "largest heading RMSE of the held-out manoeuvres, deg",
}
"""The summary's figures; each is the median over seeds of the per-run value described."""


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """Median over seeds, per (level, method), of the :data:`SUMMARY_COLUMNS` figures.

    A diverged run counts as NaN (left out of the median) and is counted in ``n_diverged``;
    ``n_seeds`` is the number of runs; ``n_refinement_failed`` counts the runs whose
    refinement diverged, scored with the regression estimate it started from.
    """
    import pandas as pd

    per_run = pd.DataFrame(
        {
            "level": runs["level"],
            "method": runs["method"],
            "coef_median_pct": runs["coef_median_pct"],
            "coef_worst_pct": runs["coef_worst_pct"],
            "coef_major_worst_pct": runs["coef_major_worst_pct"],
            "td_error_pct": _largest(runs, "td_error_pct:"),
            "overshoot_error_deg": _largest(runs, "overshoot"),
            "heading_rmse_deg": _largest(runs, "heading_rmse_deg:"),
            "diverged": runs["diverged"].astype(int),
            "refinement_failed": runs["refinement_failed"].astype(int),
        }
    )
    grouped = per_run.groupby(["level", "method"], sort=False)
    summary = grouped[list(SUMMARY_COLUMNS)].median()
    summary["n_seeds"] = grouped.size()
    summary["n_diverged"] = grouped["diverged"].sum()
    summary["n_refinement_failed"] = grouped["refinement_failed"].sum()
    return summary.reset_index()


def _largest(runs: pd.DataFrame, prefix: str) -> pd.Series:
    columns = [c for c in runs.columns if c.startswith(prefix)]
    return runs[columns].abs().max(axis=1, skipna=False)


def study_figure(summary: pd.DataFrame) -> Figure:
    """One panel per :data:`SUMMARY_COLUMNS` figure: a line per method against noise level (%),
    or a bar per method when the study has one level; sized to be read at a page's width
    (11 in wide, text 8-11 pt)."""
    from matplotlib.figure import Figure

    levels = summary["level"].unique()
    bars = len(levels) == 1
    figure = Figure(figsize=(11, 7.5 if bars else 8.5), layout="constrained")
    axes = figure.subplots(2, 3).ravel()
    for i, (ax, (column, title)) in enumerate(zip(axes, SUMMARY_COLUMNS.items(), strict=True)):
        if bars:
            _bar_panel(ax, summary, column)
            ax.tick_params(labelleft=i % 3 == 0)  # the same methods in every row
        else:
            _line_panel(ax, summary, column)
            ax.set_xlabel("noise level (%)")
        ax.set_title(textwrap.fill(title, 34), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    if bars:
        figure.suptitle(f"Medians over seeds at {100 * levels[0]:g} % noise (log scales)")
    else:
        figure.suptitle("Medians over seeds; noise level in % of each channel's standard deviation")
        handles, labels = axes[0].get_legend_handles_labels()
        figure.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=9)
    return figure


_MARKERS = "osD^v<>ph*"


def _style(index: int) -> dict[str, Any]:
    """A colour and marker per method that stay distinct for up to 20 methods."""
    from matplotlib import colormaps

    return {"color": colormaps["tab20"](index % 20), "marker": _MARKERS[index % len(_MARKERS)]}


def _line_panel(ax: Axes, summary: pd.DataFrame, column: str) -> None:
    for i, (method, rows) in enumerate(summary.groupby("method", sort=False)):
        ax.plot(100 * rows["level"], rows[column], label=str(method), **_style(i))
    if _shows_values(ax, summary[column].to_numpy(dtype=float)):
        ax.set_yscale("log")
    ax.set_xlabel("noise level, % of each channel's standard deviation")


def _bar_panel(ax: Axes, summary: pd.DataFrame, column: str) -> None:
    """Bars on a log axis from a decade below the smallest value, each labelled with its value
    (on a log axis a bar's length alone does not read as a number)."""
    from matplotlib.ticker import NullFormatter

    values = summary[column].to_numpy(dtype=float)
    positions = np.arange(len(summary))
    bars = ax.barh(positions, values, color=[_style(i)["color"] for i in positions.tolist()])
    ax.bar_label(bars, labels=[f"{v:.3g}" for v in values], padding=3, fontsize=8)
    ax.set_yticks(positions, labels=list(summary["method"]), fontsize=8)
    ax.invert_yaxis()
    if _shows_values(ax, values):
        shown = values[np.isfinite(values) & (values > 0)]
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlim(10 ** (math.floor(math.log10(shown.min())) - 1), 10 * shown.max())


def _shows_values(ax: Axes, values: np.ndarray) -> bool:
    """Whether any value is finite and positive (a log axis can show it); if none is, the
    panel says so instead (every run diverged, or no prediction reached the metric)."""
    if np.any(np.isfinite(values) & (values > 0)):
        return True
    ax.text(0.5, 0.5, "no finite value", ha="center", va="center", transform=ax.transAxes)
    return False


def write_study(result: StudyResult, out: str | Path, force: bool = False) -> Path:
    """Write ``runs.csv``, ``summary.csv`` and ``noise_study.png`` into the folder ``out``.

    The folder is written in full or not at all (:func:`shipid.files.staged_directory`).
    """
    out = Path(out)
    with staged_directory(out, force) as stage:
        write_study_files(result, stage, stage / "noise_study.png")
    return out


def write_study_files(result: StudyResult, tables: Path, figure: Path) -> None:
    """``runs.csv`` and ``summary.csv`` into the existing folder ``tables``; the figure (PNG)
    to the path ``figure``."""
    from shipid.plotting import save_figure

    for name, frame in (("runs", result.runs), ("summary", result.summary)):
        with atomic_output(tables / f"{name}.csv") as tmp:
            frame.to_csv(tmp, index=False, float_format="%.17g")
    save_figure(study_figure(result.summary), figure)

"""The main job: the seed paper's section IV regenerated, with our own results beside it.

Output layout under the chosen folder::

    report.md, report.html          the report (the HTML embeds its figures)
    tables/table{3,4,5}.{md,csv}    the paper's Tables III-V with our identifications
    figures/fig{1,2,3}.png          10/10, 15/15, 20/20 zig-zags: PMM vs identified (as the paper)
    figures/fig4.png                the training turning circle
    figures/generalisation_*.png    manoeuvres the identification never saw
    figures/noise_study.png         the small noise study
    noise_study/{runs,summary}.csv  its tables (see :mod:`shipid.study`)
    coefficients/{faithful,grid,improved}.json
    coefficients/noisy_improved.json  the improved method on one noisy copy, with uncertainty
    trials/*.csv                    the training trials

Figures are PNG unless :attr:`Settings.figure_formats` asks for more (SVG, PDF).  The folder
is written in full or not at all (see :func:`shipid.files.staged_directory`).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shipid.document import Document
from shipid.executor import Executor
from shipid.files import staged_directory
from shipid.identification import IdentifiedCoefficients, Pipeline, SearchSettings
from shipid.imo import assess
from shipid.jobs.reproduce.report import manoeuvre_name, write_report
from shipid.jobs.reproduce.settings import IMPROVED_METHOD, PAPER, Settings
from shipid.jobs.reproduce.tables import TABLES, comparison_table, summary
from shipid.manoeuvres import Turning, ZigZag
from shipid.plotting import TrialFigure, save_trial_figures
from shipid.ship import Ship, load_ship
from shipid.simulate import simulate
from shipid.study import (
    StudyResult,
    StudySettings,
    run_noise_study,
    write_study_files,
)
from shipid.trial import Trial
from shipid.validation import Validation, validate

Progress = Callable[[str], None]


def identify_all(
    training: list[Trial], ship: Ship, settings: Settings, progress: Progress
) -> dict[str, IdentifiedCoefficients]:
    """The three identifications on the same training trials.

    * faithful: the paper's pipeline, forward-difference accelerations (eq. 12) and exact
      linear eps-SVR with eps = 0, C = 1e8;
    * grid: forward differences, eps and C chosen by the paper's grid search, scored by
      leave-one-manoeuvre-out validation (in this process: the worker processes run the
      noise study meanwhile, see :func:`reproduce`);
    * improved: :data:`IMPROVED_METHOD`.
    """
    progress("identifying: faithful (forward differences, C = 1e8, eps = 0)")
    faithful = Pipeline("euler", "svr", C=1e8, epsilon=0.0).fit(training, ship)
    progress("identifying: grid search over eps and C (leave one manoeuvre out)")
    search = SearchSettings(C_grid=settings.grid_C, epsilon_grid=settings.grid_epsilon, n_jobs=1)
    grid = Pipeline("euler", "svr", search=search).fit(training, ship)
    progress(f"identifying: improved ({IMPROVED_METHOD}, output-error refinement)")
    improved = Pipeline.from_spec(IMPROVED_METHOD).fit(training, ship)
    return {"faithful": faithful, "grid": grid, "improved": improved}


def noise_study(ship: Ship, settings: Settings, progress: Progress) -> StudyResult | None:
    """The small noise study of ``settings`` (None when it has no seeds)."""
    if not settings.study_seeds:
        return None
    study_settings = StudySettings(
        training_duration=settings.training_duration,
        rate=settings.rate,
        turn_duration=settings.turn_duration,
        zigzag_duration=settings.zigzag_duration,
        n_jobs=settings.n_jobs,
    )
    progress(
        f"noise study: {len(settings.study_methods)} methods x {settings.study_seeds} seeds"
        f" ({study_settings.n_jobs} workers, beside the identification)"
    )
    study = run_noise_study(
        settings.study_levels,
        settings.study_seeds,
        list(settings.study_methods),
        ship,
        study_settings,
    )
    progress("noise study: done")
    return study


def _write_study(
    stage: Path, study: StudyResult, settings: Settings
) -> IdentifiedCoefficients | None:
    """The study's tables and figure; returns (and writes) the improved method's result on
    seed 0 at the first level, if the study ran that method."""
    (stage / "noise_study").mkdir()
    write_study_files(study, stage / "noise_study", stage / "figures" / "noise_study.png")
    example = study.results.get(
        (settings.study_levels[0], 0, Pipeline.from_spec(IMPROVED_METHOD).label)
    )
    if example is not None:
        example.write_json(stage / "coefficients" / "noisy_improved.json")
    return example


def _study_files(
    stage: Path, study_run: Future[StudyResult | None], settings: Settings
) -> tuple[StudyResult | None, IdentifiedCoefficients | None]:
    """The finished study of ``study_run`` with its files written (:func:`_write_study`), and
    its example."""
    study = study_run.result()
    return study, _write_study(stage, study, settings) if study else None


Captioned = tuple[TrialFigure, str]
"""A figure to draw, with the words the report's caption uses for it."""


def _training_figures(
    folder: Path, ship: Ship, settings: Settings, compared: dict[str, list[Validation]]
) -> list[Captioned]:
    """fig1-3 (the zig-zags, as the paper) and fig4 (the turn): PMM against each pipeline;
    captioned by the manoeuvre's label."""
    zigzags = [m.label for m in settings.training if isinstance(m, ZigZag)]
    turns = [m.label for m in settings.training if isinstance(m, Turning)]
    figures = []
    for number, label in enumerate(zigzags + turns, start=1):
        runs = {
            name: next(v for v in results if v.name == label) for name, results in compared.items()
        }
        title = f"{ship.name}: the {manoeuvre_name(label)} (training set)"
        figures.append((_against_pmm(runs, title, ship, folder / f"fig{number}", settings), label))
    return figures


def _unseen_figures(
    folder: Path, ship: Ship, unseen: dict[str, list[Validation]], settings: Settings
) -> list[Captioned]:
    """One figure per manoeuvre never trained on: PMM against each pipeline; captioned by the
    manoeuvre in words."""
    figures = []
    for i, reference in enumerate(next(iter(unseen.values()))):
        runs = {name: results[i] for name, results in unseen.items()}
        words = manoeuvre_name(reference.name)
        title = f"{ship.name}: {words} (not in the training set)"
        stem = folder / f"generalisation_{reference.name}"
        figures.append((_against_pmm(runs, title, ship, stem, settings), words))
    return figures


def _against_pmm(
    runs: dict[str, Validation], title: str, ship: Ship, stem: Path, settings: Settings
) -> TrialFigure:
    """The true (PMM) trial of one manoeuvre and each pipeline's prediction of it."""
    trials = [next(iter(runs.values())).reference, *(v.predicted for v in runs.values())]
    return TrialFigure(trials, ["PMM (true)", *runs], title, ship, stem, settings.figure_formats)


def _saved(figures: list[Captioned], executor: Executor) -> list[tuple[str, str]]:
    """Draw and save the figures on ``executor``: (path relative to the report, caption)."""
    paths = save_trial_figures([figure for figure, _ in figures], executor)
    return [(f"figures/{p.name}", words) for p, (_, words) in zip(paths, figures, strict=True)]


def _validate_unseen(
    ship: Ship, vector: NDArray[np.float64], settings: Settings
) -> list[Validation]:
    """Predictions of :attr:`Settings.unseen` in its order: turns over ``turn_duration``, the
    rest over ``zigzag_duration`` (one batched simulation each)."""
    turns = [m for m in settings.unseen if isinstance(m, Turning)]
    others = [m for m in settings.unseen if not isinstance(m, Turning)]
    groups = ((turns, settings.turn_duration), (others, settings.zigzag_duration))
    by_label = {
        check.name: check
        for group, duration in groups
        if group
        for check in validate(ship, vector, group, duration=duration)
    }
    return [by_label[m.label] for m in settings.unseen]


def reproduce(
    out: str | Path,
    force: bool = False,
    progress: Progress = lambda message: None,
    settings: Settings = PAPER,
) -> Path:
    """Regenerate the paper's section IV and our results into ``out`` (see the module doc).

    The noise study runs on a background thread, its cells on the worker processes, while
    this process identifies, validates and draws the trial figures (on the workers once the
    study's cells are done, else here); the study's files and figure are written on the
    background thread.  The two share no state, and the results are the same as run one
    after the other.
    """
    out = Path(out)
    with staged_directory(out, force) as stage, ThreadPoolExecutor(1) as background:
        for sub in ("tables", "figures", "coefficients", "trials"):
            (stage / sub).mkdir()
        ship = load_ship("mariner")
        progress("simulating the training manoeuvres")
        manoeuvres = list(settings.training)
        training = simulate(
            ship, manoeuvres, duration=settings.training_duration, rate=settings.rate
        )
        assert isinstance(training, list)
        # after this process's first simulation: on a cold start the workers then load the
        # simulation kernel from numba's cache instead of compiling it beside this process
        study_run = background.submit(noise_study, ship, settings, progress)
        for trial in training:
            trial.write(stage / "trials" / f"{trial.name}.csv")
        results = identify_all(training, ship, settings, progress)
        for name, result in results.items():
            result.write_json(stage / "coefficients" / f"{name}.json")
        vectors = {name: r.vector() for name, r in results.items()}
        shown = {name: vectors[name] for name in ("faithful", "improved")}
        progress("validating on the training and the unseen manoeuvres")
        on_training = {
            n: validate(
                ship, v, manoeuvres, duration=settings.training_duration, rate=settings.rate
            )
            for n, v in shown.items()
        }
        on_unseen = {n: _validate_unseen(ship, v, settings) for n, v in shown.items()}
        progress("drawing the figures")
        figures = _training_figures(stage / "figures", ship, settings, on_training)
        unseen_figures = _unseen_figures(stage / "figures", ship, on_unseen, settings)
        # in this process while the study's cells still occupy the workers, else on them;
        # the study's own files and figure follow its cells on the background thread
        drawer = Executor(settings.n_jobs) if study_run.done() else Executor(1)
        study_files = background.submit(_study_files, stage, study_run, settings)
        saved = _saved(figures + unseen_figures, drawer)
        study, noisy_example = study_files.result()
        progress("writing tables and the report")
        tables = {t: comparison_table(t, ship, shown) for t in TABLES}
        summaries = {t: summary(tables[t], list(shown)) for t in TABLES}
        document = Document("shipid: the seed paper's section IV reproduced, and beyond")
        write_report(
            document,
            stage,
            ship=ship,
            settings=settings,
            results=results,
            tables=tables,
            summaries=summaries,
            training_figures=saved[: len(figures)],
            unseen=on_unseen,
            unseen_figures=saved[len(figures) :],
            assessments={"PMM (true)": assess(ship), "improved": assess(ship, vectors["improved"])},
            study=study,
            noisy_example=noisy_example,
        )
    return out

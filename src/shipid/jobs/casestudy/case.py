"""Case studies on measured trials: import, identify on some, predict the others, report.

A case file (TOML) describes one study once; ``shipid casestudy NAME|CASE.toml --data DIR``
runs it.  The packaged ``kvlcc2`` case is the SIMMAN 2008 KVLCC2 free-running tests::

    name = "kvlcc2"                      # short name, used in file names
    title = "..."                        # the report's title
    ship = "kvlcc2"                      # built-in ship or a ship file (relative to the case)
    data = "../shared/data/kvlcc2"       # default data folder (relative to the case file;
                                         #   a built-in case's to the working directory)

    [sources.hsva]                       # one table per group of files
    format = "hsva"                      # built-in format or a format file (relative to case)
    files = ["hsva/*.dat"]               # globs relative to the data folder
    description = "..."

    [identify]
    train = ["hsva"]                     # the sources the model is identified from
    derivative = "savgol"                # acceleration estimator
    method = "ols"                       # regression estimator
    models = ["abkowitz-reference", "abkowitz-asymmetric"]  # candidate term sets (optional)
    bootstrap = 20                       # resamples for the predictions' spread (optional)
    ignore_ends = 0.0                    # s at each trial's ends the regression leaves out
    why = "..."                          # the reason for this choice, for the report

    [refine]                             # output-error refinement of the regression (optional)
    segment = 400.0                      # any OutputErrorSettings field (SI units), and
    why = "..."                          # the reason for these settings, for the report

    [anchor]                             # a published result to compare with (optional)
    source = "..."
    advance_pct = [1.8, 2.0]             # |error| range, % of measured
    tactical_diameter_pct = [3.1, 6.2]

``models`` lists registered model names (:data:`shipid.model.MODELS`; default: the ship's own
model).  With more than one, the term set is chosen by leave-one-training-trial-out prediction
(:mod:`shipid.jobs.casestudy.selection`) and the chosen one is identified on all training trials.
Every source not trained on is predicted: each trial from its measured initial state with its
measured rudder (:func:`shipid.validation.compare_measured`); with a refinement, by the
regression estimate and by the final one.  The training trials are re-simulated in the same
way (the fit: how well the model reproduces what it was identified from).  ``bootstrap``
refits the regression on that many resamples of the training trials and reports the spread of
every prediction (:mod:`shipid.jobs.casestudy.spread`).
"""

from __future__ import annotations

import tomllib
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from shipid.errors import InputError, non_negative
from shipid.identification.checks import PhysicalCheck, physical_checks
from shipid.identification.output_error.settings import OutputErrorSettings
from shipid.identification.pipeline import IdentifiabilityWarning, Pipeline
from shipid.identification.results import IdentifiedCoefficients
from shipid.io.formats import Format, load_format
from shipid.io.importer import import_trials
from shipid.jobs.casestudy.selection import Selection, select_model
from shipid.jobs.casestudy.spread import MIN_RESAMPLES, Spread, prediction_spread
from shipid.model import MODELS, Model
from shipid.ship import Ship, load_ship
from shipid.trial import Trial
from shipid.validation import (
    MeasuredComparison,
    Repeat,
    StateEnvelope,
    compare_measured,
    find_repeats,
)

Progress = Callable[[str], None]
BUILTIN_CASES: tuple[str, ...] = ("kvlcc2",)
_KEYS = {"name", "title", "ship", "data", "sources", "identify", "refine", "anchor", "description"}
_SOURCE_KEYS = {"format", "files", "description"}
_IDENTIFY_KEYS = {"train", "derivative", "method", "models", "why", "bootstrap", "ignore_ends"}
_REFINE_KEYS = {
    "segment",
    "continuity",
    "max_evaluations",
    "noise",
    "covariance",
    "ml_iterations",
    "ml_tolerance",
    "max_step",
    "time_budget",
    "why",
}


@dataclass(frozen=True)
class Source:
    """A group of measured files read with one format."""

    name: str
    format: Format
    files: tuple[str, ...]
    description: str


@dataclass(frozen=True)
class Case:
    """A case study as its file describes it (see the module docstring)."""

    name: str
    title: str
    description: str
    ship: Ship
    data: Path
    sources: tuple[Source, ...]
    train: tuple[str, ...]
    derivative: str
    method: str
    models: tuple[Model, ...]
    why: str
    anchor: Mapping[str, Any]
    refine: OutputErrorSettings | None = None
    refine_why: str = ""
    bootstrap: int = 0
    ignore_ends: float = 0.0


@dataclass(frozen=True)
class CaseResult:
    """What :func:`run_case` found.

    Attributes
    ----------
    case : Case
    trials : Mapping[str, list of Trial]
        The imported trials of each source.
    identified : IdentifiedCoefficients
        The final estimate: the refined one if the case refines and the refinement was kept,
        else the regression's (its ``refinement`` tells what the refinement did).
    checks : list of PhysicalCheck
    envelope : StateEnvelope
        The primed states the training trials covered.
    predictions : list of MeasuredComparison
        Every trial not trained on, predicted by :attr:`identified` and compared.
    fits : list of MeasuredComparison
        Every training trial, re-simulated by :attr:`identified` in the same way.
    regression_predictions : list of MeasuredComparison or None
        The same by the regression estimate, when the case refines it.
    selection : Selection or None
        The term-set selection, when the case lists more than one model; :attr:`case`'s ship
        then has the chosen model.
    spread : Spread or None
        The predictions' spread over bootstrap resamples of the training trials
        (:mod:`~shipid.jobs.casestudy.spread`), when the case asks for it.
    repeats : list of Repeat
        Each predicted trial paired with every training trial of the same manoeuvre
        (:func:`~shipid.validation.find_repeats`): how far two records of it lie apart.
    """

    case: Case
    trials: Mapping[str, list[Trial]]
    identified: IdentifiedCoefficients
    checks: list[PhysicalCheck]
    envelope: StateEnvelope
    predictions: list[MeasuredComparison]
    fits: list[MeasuredComparison]
    regression_predictions: list[MeasuredComparison] | None = None
    selection: Selection | None = None
    spread: Spread | None = None
    repeats: list[Repeat] = field(default_factory=list)

    @property
    def training(self) -> list[Trial]:
        return [t for name in self.case.train for t in self.trials[name]]


def load_case(case: str | Path) -> Case:
    """A packaged case by name (``"kvlcc2"``) or a case file by path."""
    if isinstance(case, str) and case in BUILTIN_CASES:
        resource = resources.files("shipid.cases") / f"{case}.toml"
        return parse_case(resource.read_text(encoding="utf-8"), f"built-in case {case!r}", None)
    path = Path(case)
    if not path.is_file():
        raise InputError(
            f"case {str(case)!r} is neither a built-in case ({', '.join(BUILTIN_CASES)}) "
            "nor an existing case file"
        )
    return parse_case(path.read_text(encoding="utf-8"), str(path), path.parent)


def parse_case(text: str, origin: str, folder: Path | None) -> Case:
    """Parse a case file; ``folder`` resolves its relative ship and format paths."""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{origin}: invalid TOML: {err}") from None
    _only(document, _KEYS, origin)
    sources = document.get("sources")
    if not isinstance(sources, dict) or not sources:
        raise InputError(f"{origin}: needs at least one [sources.NAME] table")
    parsed = tuple(_source(name, table, origin, folder) for name, table in sources.items())
    identify = document.get("identify", {})
    _only(identify, _IDENTIFY_KEYS, f"{origin} [identify]")
    train = tuple(identify.get("train", ()))
    unknown = sorted(set(train) - {s.name for s in parsed})
    if not train or unknown:
        raise InputError(
            f"{origin}: [identify] train must name sources of the case "
            f"({', '.join(s.name for s in parsed)}), got {list(train)}"
        )
    ship = load_ship(_relative(str(document.get("ship", "")), folder))
    return Case(
        name=str(document.get("name", "case")),
        title=str(document.get("title", document.get("name", "case study"))),
        description=str(document.get("description", "")),
        ship=ship,
        data=(folder or Path()) / str(document.get("data", ".")),
        sources=parsed,
        train=train,
        derivative=str(identify.get("derivative", "savgol")),
        method=str(identify.get("method", "ols")),
        models=_models(identify.get("models"), ship, f"{origin} [identify]"),
        why=str(identify.get("why", "")),
        bootstrap=_bootstrap(identify.get("bootstrap", 0), f"{origin} [identify]"),
        ignore_ends=non_negative(
            identify.get("ignore_ends", 0.0), f"{origin} [identify] ignore_ends"
        ),
        anchor=dict(document.get("anchor", {})),
        **_refine(document.get("refine"), origin),
    )


def _bootstrap(value: object, where: str) -> int:
    """Resamples of the prediction spread: 0 (none) or at least :data:`MIN_RESAMPLES`."""
    if (
        not isinstance(value, int)
        or isinstance(value, bool)
        or (value != 0 and value < MIN_RESAMPLES)
    ):
        raise InputError(
            f"{where}: bootstrap must be 0 (no prediction spread) or a whole number of at "
            f"least {MIN_RESAMPLES} resamples, got {value!r}"
        )
    return value


def _models(value: object, ship: Ship, where: str) -> tuple[Model, ...]:
    """The candidate models a case's ``models`` names (default: the ship's own)."""
    if value is None:
        return (ship.model,)
    known = ", ".join(MODELS)
    if not isinstance(value, list) or not value or not all(isinstance(n, str) for n in value):
        raise InputError(f"{where}: models must be a non-empty list of model names ({known})")
    unknown = [name for name in value if name not in MODELS]
    if unknown:
        raise InputError(
            f"{where}: models names unknown model(s) {', '.join(map(repr, unknown))}; "
            f"known models: {known}"
        )
    if len(set(value)) != len(value):
        raise InputError(f"{where}: models repeats a name: {value}")
    return tuple(MODELS[name] for name in value)


def _refine(table: object, origin: str) -> dict[str, Any]:
    """The ``refine`` and ``refine_why`` fields of a case from its [refine] table, if any."""
    if table is None:
        return {}
    where = f"{origin} [refine]"
    _only(table, _REFINE_KEYS, where)
    assert isinstance(table, dict)
    settings = {key: value for key, value in table.items() if key != "why"}
    try:
        refine = OutputErrorSettings(**settings, approach_speed="trial")
    except InputError as error:
        raise InputError(f"{where}: {error}") from None
    return {"refine": refine, "refine_why": str(table.get("why", ""))}


def _only(table: object, allowed: set[str], where: str) -> None:
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}")


def _relative(name: str, folder: Path | None) -> str:
    """A built-in name as it is; a path relative to the case file's folder."""
    if folder is None or not name.endswith(".toml"):
        return name
    return str(folder / name)


def _source(name: str, table: object, origin: str, folder: Path | None) -> Source:
    where = f"{origin} [sources.{name}]"
    _only(table, _SOURCE_KEYS, where)
    assert isinstance(table, dict)
    files = table.get("files")
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise InputError(f"{where}: files must be a list of glob patterns")
    absolute = [f for f in files if Path(f).is_absolute()]
    if absolute:
        raise InputError(
            f"{where}: files {absolute[0]!r} is an absolute path; the patterns are relative to "
            "the data folder (the case's data, or --data)"
        )
    return Source(
        name=name,
        format=load_format(_relative(str(table.get("format", "")), folder)),
        files=tuple(files),
        description=str(table.get("description", "")),
    )


def _import_source(source: Source, data: Path, ship: Ship) -> list[Trial]:
    paths = sorted({p for pattern in source.files for p in data.glob(pattern)})
    if not paths:
        raise InputError(
            f"source {source.name!r}: no file matches {', '.join(source.files)} in {data}/ "
            "(give the data folder with --data)"
        )
    return import_trials(paths, source.format, ship)


def _check_sources_distinct(trials: dict[str, list[Trial]]) -> None:
    """Refuse a file that two sources match: it would be trained on and predicted, or
    counted twice."""
    owner: dict[str, str] = {}
    for name, found in trials.items():
        for trial in found:
            if trial.name in owner:
                raise InputError(
                    f"trial {trial.name!r} is in sources {owner[trial.name]!r} and {name!r}: "
                    "each file may belong to one source (a trained trial is not a prediction)"
                )
            owner[trial.name] = name


def run_case(
    case: Case, data: Path | None = None, progress: Progress = lambda message: None
) -> CaseResult:
    """Import every source, identify on the training sources, predict every other trial and
    re-simulate the training trials.

    With more than one candidate model, the term set is first chosen on the training trials
    (:func:`~shipid.jobs.casestudy.selection.select_model`, by the regression without refinement).

    Raises :class:`InputError` when the training trials cannot determine the coefficients
    (:meth:`~shipid.identification.Pipeline.fit`), naming those they do not excite.
    """
    folder = case.data if data is None else Path(data)
    if not folder.is_dir():
        raise InputError(f"data folder {str(folder)!r} does not exist (give it with --data)")
    trials = {}
    for source in case.sources:
        progress(f"importing {source.name}")
        trials[source.name] = _import_source(source, folder, case.ship)
    _check_sources_distinct(trials)
    training = [t for name in case.train for t in trials[name]]
    pipeline = Pipeline(
        case.derivative, case.method, approach="trial", ignore_ends=case.ignore_ends
    )
    case, selection = _choose_model(case, training, pipeline, progress)
    progress(f"identifying from {len(training)} trials ({case.derivative}, {case.method})")
    regression = _identify(pipeline, case.ship, training, progress)
    identified = regression
    if case.refine is not None:
        refiner = replace(pipeline, refine=case.refine)
        identified = _identify(refiner, case.ship, training, progress)
        assert identified.refinement is not None
        progress(identified.refinement.message)
    for line in identified.flag_summary():
        progress(f"poorly determined by the training trials: {line}")
    envelope = StateEnvelope.of(replace(case.ship, coefficients=identified.values), training)
    held_out = [t for s in case.sources if s.name not in case.train for t in trials[s.name]]
    progress(f"predicting {len(held_out)} trials not trained on")
    before = None if case.refine is None else _predict(case, regression, held_out, envelope)
    predictions = _predict(case, identified, held_out, envelope)
    spread = None
    if case.bootstrap and held_out:
        spread = prediction_spread(
            training,
            lambda drawn: pipeline.fit(drawn, case.ship, warn=False),
            lambda estimate: _predict(case, estimate, held_out, envelope),
            case.bootstrap,
            progress=progress,
        )
    progress(f"re-simulating the {len(training)} training trials")
    fits = _predict(case, identified, training, envelope)
    return CaseResult(
        case=case,
        trials=trials,
        identified=identified,
        checks=physical_checks(identified.values, case.ship.starboard_rudder_sign()),
        envelope=envelope,
        predictions=predictions,
        fits=fits,
        regression_predictions=before,
        selection=selection,
        spread=spread,
        repeats=find_repeats(predictions, fits, case.ship.L),
    )


def _choose_model(
    case: Case, training: list[Trial], pipeline: Pipeline, progress: Progress
) -> tuple[Case, Selection | None]:
    """The case with its ship's model the chosen candidate, and the selection if there was one."""
    selection = None
    if len(case.models) > 1:
        selection = select_model(
            case.ship,
            case.models,
            training,
            lambda ship, rest: pipeline.fit(rest, ship, warn=False),  # warned once, on all
            progress,
        )
        scores = ", ".join(f"{c.model.name} {c.score:.2f}" for c in selection.candidates)
        progress(
            f"term set chosen on the training trials: {selection.model.name} "
            f"(median held-out heading RMSE, deg: {scores})"
        )
    model = case.models[0] if selection is None else selection.model
    return replace(case, ship=case.ship.with_model(model)), selection


def _predict(
    case: Case, estimate: IdentifiedCoefficients, trials: list[Trial], envelope: StateEnvelope
) -> list[MeasuredComparison]:
    ship = replace(case.ship, coefficients=estimate.values)
    return compare_measured(ship, estimate.vector(), trials, envelope)


def _identify(
    pipeline: Pipeline, ship: Ship, training: list[Trial], progress: Progress
) -> IdentifiedCoefficients:
    """``pipeline`` fitted on ``training``, its warnings and refinement fits told."""

    def told(stage: str, done: int, total: int) -> None:
        progress(f"{stage}: {done} of {total}")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IdentifiabilityWarning)
        identified = pipeline.fit(training, ship, progress=told)
    for warning in caught:
        progress(f"warning: {warning.message}")
    return identified

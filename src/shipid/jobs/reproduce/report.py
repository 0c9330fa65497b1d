"""The reproduction report: tables, generalisation figures and the text that walks through them.

Every number in the text is computed from the results passed in; nothing is typed in by hand.
Tables and figures are numbered in order (:class:`~shipid.document.Document`); each
table column has one number format, and near-zero errors read "< 0.01" in tables and "below
1e-k %" in the text rather than as digits of floating-point noise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from shipid.document import Document, fixed, markdown_table
from shipid.identification import IdentifiedCoefficients
from shipid.identification.results import EQUATION_TITLES, TABLE_UNIT
from shipid.imo import Assessment
from shipid.io.formats import UNITS
from shipid.jobs.reproduce.settings import Settings
from shipid.jobs.reproduce.tables import TABLES, published_error_consistent
from shipid.manoeuvres import Manoeuvre
from shipid.ship import Ship
from shipid.validation import Validation

if TYPE_CHECKING:
    from shipid.study import StudyResult
_TABLE_FILES = {"III": "table3", "IV": "table4", "V": "table5"}
_KEY_METRICS = {
    "turning": (
        ("advance_m", "advance (m)"),
        ("tactical_diameter_m", "tactical diameter (m)"),
        ("steady_turning_diameter_m", "steady diameter (m)"),
    ),
    "zigzag": (
        ("first_overshoot_deg", "1st overshoot (deg)"),
        ("second_overshoot_deg", "2nd overshoot (deg)"),
    ),
}
UNCERTAIN_PCT = 50.0
"""Relative standard error (%) above which the report marks a coefficient *uncertain*; above
the identification's own threshold (``undetermined_above_pct``, 100 %) it is *undetermined*."""

_SIGNS = (
    "Errors are signed, 100 (identified − true) / |true| %: positive when the identified value "
    "is algebraically larger than the true one; “< 0.01” is an error below 0.01 % in magnitude."
)


def manoeuvre_name(label: str) -> str:
    """Words for a manoeuvre label of :mod:`shipid.manoeuvres`: ``turning_35_port`` -> "35 deg
    turning circle to port", ``zigzag_20_10_starboard`` -> "20/10 zig-zag, first execute to
    starboard"; any other label is returned unchanged."""
    parts = label.split("_")
    if parts[0] == "turning" and len(parts) == 3:
        return f"{parts[1]} deg turning circle to {parts[2]}"
    if parts[0] == "zigzag" and len(parts) == 4:
        return f"{parts[1]}/{parts[2]} zig-zag, first execute to {parts[3]}"
    return label


def percent_text(value: float) -> str:
    """An error in per cent for the text: three significant digits (whole numbers from 100 up),
    or "below 1e-k %" under 1e-6 % (digits there are floating-point noise, not a measurement)."""
    if not math.isfinite(value):
        return "—"
    if 0 < abs(value) < 1e-6:
        return f"below 1e{math.floor(math.log10(abs(value))) + 1} %"
    return f"{value:.0f} %" if abs(value) >= 100 else f"{value:.3g} %"


def displayed_table(frame: pd.DataFrame, pipelines: Sequence[str]) -> pd.DataFrame:
    """A comparison table formatted for reading: values in 1e-5, the paper's misprinted PMM
    values marked †, its printed errors that follow from no formula on its values marked ‡."""
    consistent = published_error_consistent(frame)
    shown = pd.DataFrame(
        {
            "coefficient": frame["coefficient"],
            "PMM (paper)": [
                f"{v:.0f}{' †' if bad else ''}"
                for v, bad in zip(frame["pmm_paper"], frame["misprint"], strict=True)
            ],
            "PMM (true)": [f"{v:.0f}" for v in frame["pmm_true"]],
            "paper SVR": [f"{v:.0f}" for v in frame["paper_svr"]],
            "paper error % (printed)": [
                f"{v:.2f}{'' if ok else ' ‡'}"
                for v, ok in zip(frame["paper_error_pct"], consistent, strict=True)
            ],
            "paper error % (recomputed)": [fixed(v, 2) for v in frame["paper_recomputed_pct"]],
        }
    )
    for name in pipelines:
        shown[name] = [f"{v:.2f}" for v in frame[name]]
        shown[f"{name} error %"] = [fixed(v, 2) for v in frame[f"{name}_error_pct"]]
    return shown


def _summary_lines(summary: pd.DataFrame) -> str:
    return "; ".join(
        f"**{row.source}** median {percent_text(row.median_error_pct)}, worst "
        f"{percent_text(row.worst_error_pct)} ({row.worst_coefficient}), "
        f"{row.above_10_pct} above 10 %"
        for row in summary.itertuples()
    )


def write_tables(folder: Path, tables: Mapping[str, pd.DataFrame]) -> None:
    """tables/table{3,4,5}.csv (numeric) and .md (formatted)."""
    for table, frame in tables.items():
        stem = folder / _TABLE_FILES[table]
        frame.to_csv(stem.with_suffix(".csv"), index=False, float_format="%.10g")
        stem.with_suffix(".md").write_text(
            markdown_table(displayed_table(frame, _pipelines(frame))) + "\n", encoding="utf-8"
        )


def _pipelines(frame: pd.DataFrame) -> list[str]:
    """The pipelines of a comparison table: the columns that have an ``_error_pct`` partner."""
    return [c for c in frame.columns if f"{c}_error_pct" in frame.columns]


def overall_summary(
    tables: Mapping[str, pd.DataFrame], results: Mapping[str, IdentifiedCoefficients]
) -> pd.DataFrame:
    """Median and worst absolute error (%) over all 40 coefficients: the paper (printed and
    recomputed from its printed values) and every pipeline."""
    frame = pd.concat(tables.values(), ignore_index=True)
    rows = []
    for source, column in (
        ("paper (printed)", "paper_error_pct"),
        ("paper (recomputed)", "paper_recomputed_pct"),
    ):
        errors = frame[column].abs()
        rows.append(
            {
                "source": source,
                "median error %": errors.median(),
                "worst error %": errors.max(),
                "worst coefficient": frame["coefficient"].iloc[int(errors.to_numpy().argmax())],
                "coefficients above 10 %": int((errors > 10).sum()),
            }
        )
    for name, result in results.items():
        s = result.summary()
        rows.append(
            {
                "source": name,
                "median error %": s["median_error_pct"],
                "worst error %": s["worst_error_pct"],
                "worst coefficient": s["worst"],
                "coefficients above 10 %": s["n_above_10pct"],
            }
        )
    return pd.DataFrame(rows)


def _overall_cells(overall: pd.DataFrame) -> pd.DataFrame:
    shown = overall.copy()
    for column in ("median error %", "worst error %"):
        shown[column] = [fixed(v, 2) for v in overall[column]]
    return shown


def _unseen_rows(unseen: Mapping[str, list[Validation]]) -> pd.DataFrame:
    rows = []
    for pipeline, validations in unseen.items():
        for v in validations:
            row = {
                "manoeuvre": manoeuvre_name(v.name),
                "model": pipeline,
                "heading RMSE (deg)": fixed(v.heading_rmse_deg, 3),
                "final position error (m)": fixed(v.final_position_error_m, 1),
            }
            reference, predicted = v.reference_metrics, v.predicted_metrics
            if reference is None or predicted is None:
                continue
            for key, label in _KEY_METRICS[reference.kind]:
                decimals = 1 if label.endswith("(m)") else 2
                row[label] = (
                    f"{fixed(reference.value(key), decimals)} → "
                    f"{fixed(predicted.value(key), decimals)}"
                )
            rows.append(row)
    return pd.DataFrame(rows).fillna("")


def _criterion_name(name: str) -> str:
    """``first_overshoot_10_10`` -> "first overshoot (10/10)"."""
    for code, words in (("_10_10", " (10/10)"), ("_20_20", " (20/20)")):
        name = name.replace(code, words)
    return name.replace("_", " ")


def _criterion_value(value: float | None, unit: str, length: float) -> str:
    """A length as a multiple of L with metres beside it; an angle in degrees."""
    if value is None:
        return "—"
    if unit == "m":
        return f"{value / length:.2f} L ({value:.0f} m)"
    return f"{value:.2f} {unit}"


def _assessment_table(assessments: Mapping[str, list[Assessment]], length: float) -> pd.DataFrame:
    rows = []
    for items in zip(*assessments.values(), strict=True):
        first = items[0].criterion
        row = {
            "manoeuvre": manoeuvre_name(items[0].manoeuvre),
            "criterion": _criterion_name(first.name),
            "limit": "≤ " + _criterion_value(first.limit, first.unit, length),
        }
        for model, item in zip(assessments, items, strict=True):
            verdict = {True: "pass", False: "**FAIL**", None: "not reached"}[item.criterion.passed]
            row[model] = f"{_criterion_value(item.criterion.value, first.unit, length)}, {verdict}"
        rows.append(row)
    return pd.DataFrame(rows)


def _setting(value: Any) -> str:
    """A hyperparameter for display: one number, or one per equation; powers of ten from 1e3
    (and below 1e-3) as 1e8."""
    if isinstance(value, Mapping):
        return ", ".join(f"{eq}: {_setting(v)}" for eq, v in value.items())
    exponent = math.log10(value) if value > 0 else 0.0
    if exponent.is_integer() and abs(exponent) >= 3:
        return f"1e{exponent:.0f}"
    return f"{value:g}"


def _failures(assessments: Mapping[str, list[Assessment]]) -> str:
    """One sentence per model naming the criteria it fails."""
    sentences = []
    for model, items in assessments.items():
        failed = [
            f"{_criterion_name(a.criterion.name)} ({manoeuvre_name(a.manoeuvre)})"
            for a in items
            if a.criterion.passed is False
        ]
        sentences.append(
            f"With {model} the ship fails: {', '.join(failed)}."
            if failed
            else f"With {model} the ship passes every criterion judged."
        )
    return " ".join(sentences)


def _derivative_name(setting: Any) -> str:
    """The derivative estimator's name without its parameters (``kalman(...)`` -> kalman)."""
    return str(setting).split("(")[0]


def _pipeline_table(results: Mapping[str, IdentifiedCoefficients]) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "pipeline": name,
                "method": r.method,
                "derivative": _derivative_name(r.settings["derivative"]),
                "C": _setting(r.settings["C"]),
                "epsilon": _setting(r.settings["epsilon"]),
            }
            for name, r in results.items()
        ]
    )


def write_report(
    document: Document,
    folder: Path,
    *,
    ship: Ship,
    settings: Settings,
    results: Mapping[str, IdentifiedCoefficients],
    tables: Mapping[str, pd.DataFrame],
    summaries: Mapping[str, pd.DataFrame],
    training_figures: list[tuple[str, str]],
    unseen: Mapping[str, list[Validation]],
    unseen_figures: list[tuple[str, str]],
    assessments: Mapping[str, list[Assessment]],
    study: StudyResult | None = None,
    noisy_example: IdentifiedCoefficients | None = None,
) -> None:
    """Write the tables, the generalisation figures, report.md and report.html into ``folder``.

    ``training_figures`` holds (path, manoeuvre label) of the paper's Figs. 1-3 and the turn,
    ``unseen_figures`` (path, manoeuvre in words) of each manoeuvre of ``unseen``.
    ``study`` (the small noise study, its figure already in ``figures/noise_study.png``) and
    ``noisy_example`` (the improved method on one noisy copy) add a section when given.
    """
    write_tables(folder / "tables", tables)
    overall = overall_summary(tables, results)
    _introduction(document, ship, settings, results, overall)
    _paper_tables(document, tables, summaries)
    _training(document, ship, training_figures)
    _generalisation(document, settings, unseen, unseen_figures)
    document.heading("IMO criteria check (MSC.137(76)) of the Mariner")
    document.paragraph(
        "Standard manoeuvres from a straight approach at the nominal speed, simulated with "
        f"each model ({', '.join(assessments)}); lengths in ship lengths L = {ship.L:g} m, "
        f"with metres beside them. {_failures(assessments)}"
    )
    document.table(
        _assessment_table(assessments, ship.L), "IMO criteria: measured value and verdict"
    )
    if study is not None:
        _noise_study(document, settings, study, noisy_example)
    _gap(document, overall, results["improved"])
    (folder / "report.md").write_text(document.markdown(), encoding="utf-8")
    (folder / "report.html").write_text(document.html(folder), encoding="utf-8")


def _introduction(
    document: Document,
    ship: Ship,
    settings: Settings,
    results: Mapping[str, IdentifiedCoefficients],
    overall: pd.DataFrame,
) -> None:
    samples = len(settings.training) * round(settings.training_duration * settings.rate)
    executes = sorted({m.execute_time for m in settings.training})
    document.heading("What was run")
    document.paragraph(
        f"Training data: the {ship.name} (L = {ship.L} m) at {ship.U0} m/s "
        f"({ship.U0 / UNITS['knots'][1]:.3g} knots); {_listed(settings.training)}, "
        f"{settings.training_duration:g} s each sampled at {settings.rate:g} Hz ({samples} "
        "samples); RK4 integration (step at most 0.05 s, rudder orders and reversals at their "
        "exact times); no noise; first execute at t = "
        f"{', '.join(f'{t:g}' for t in executes)} s. The paper does not say which way its "
        "manoeuvres go. The masses and added masses (the paper's Table II) are known beforehand."
    )
    document.table(_pipeline_table(results), "the three identifications, on the same data")
    document.table(
        _overall_cells(overall),
        "absolute relative errors over all 40 coefficients (the paper's from its printed "
        "error column and recomputed from its printed values, see Tables 3-5)",
    )


def _paper_tables(
    document: Document, tables: Mapping[str, pd.DataFrame], summaries: Mapping[str, pd.DataFrame]
) -> None:
    document.heading("The paper's Tables III-V, with our identifications beside them")
    document.paragraph(
        f"Values in units of 1e-5. {_SIGNS} {_published_column(tables)} † the paper misprints "
        "this PMM value; the true value of the model it simulated is shown beside it and used "
        "for every error of ours."
    )
    for table in TABLES:
        document.table(
            displayed_table(tables[table], _pipelines(tables[table])),
            f"the paper's Table {table}, {EQUATION_TITLES[TABLES[table]]} (units of 1e-5)",
        )
        document.paragraph(_summary_lines(summaries[table]))


def _published_column(tables: Mapping[str, pd.DataFrame]) -> str:
    """What the paper's printed error column is, computed from its printed values."""
    frame = pd.concat(tables.values(), ignore_index=True)
    odd = frame[~published_error_consistent(frame)]
    text = (
        "The paper prints 100 (PMM − SVR) / PMM (in our convention that is the opposite sign "
        "where PMM > 0, and sometimes with the true PMM value where the printed one is a "
        "misprint); “paper error % (recomputed)” is its printed SVR value against its printed "
        "PMM value in our convention."
    )
    if odd.empty:
        return text
    example = odd.iloc[0]
    return text + (
        f" ‡ {len(odd)} of the {len(frame)} printed errors ({', '.join(odd['coefficient'])}) "
        "follow from no formula on the paper's printed values: e.g. "
        f"{example['coefficient']}, PMM {example['pmm_paper']:.0f} and SVR "
        f"{example['paper_svr']:.0f} give {abs(example['paper_recomputed_pct']):.2f} % in "
        f"magnitude, printed {example['paper_error_pct']:g} %. The summaries quote both."
    )


def _training(document: Document, ship: Ship, figures: list[tuple[str, str]]) -> None:
    document.heading(
        "The training manoeuvres re-simulated: the paper's Figs. 1-3 and the turning circle"
    )
    sign = "opposite to" if ship.starboard_rudder_sign() < 0 else "the same as"
    document.paragraph(
        "Each figure: (a) the track, north (the initial heading) up and east to the right; "
        "(b) heading; (c) rudder angle, drawn starboard positive (for this ship "
        f"{sign} the sign of the model's δ, the Trial's delta column); (d) heading and (e) "
        "position differences from the PMM (true) run, which zoom on what the tracks cannot "
        "show. The PMM (true) line is wide and pale so that the identified models stay "
        "visible on top of it."
    )
    for number, (path, label) in enumerate(figures, start=1):
        source = f"the paper's Fig. {number}" if label.startswith("zigzag") else "no paper figure"
        document.figure(
            path,
            f"the {manoeuvre_name(label)} (training set; {source}): PMM (true) coefficients "
            "against the faithful and improved identifications",
        )


def _listed(manoeuvres: Sequence[Manoeuvre]) -> str:
    """The manoeuvres in words, joined: "the 35 deg turning circle to port and the ..."."""
    words = [f"the {manoeuvre_name(m.label)}" for m in manoeuvres]
    return words[0] if len(words) == 1 else f"{'; '.join(words[:-1])} and {words[-1]}"


def _generalisation(
    document: Document,
    settings: Settings,
    unseen: Mapping[str, list[Validation]],
    figures: list[tuple[str, str]],
) -> None:
    document.heading("Generalisation: manoeuvres the identification never saw")
    document.paragraph(
        "The paper validates only on its training manoeuvres. Here each model also predicts "
        f"{_listed(settings.unseen)}. Metric columns read PMM (true) → model."
    )
    document.table(_unseen_rows(unseen), "predictions of manoeuvres outside the training set")
    for path, words in figures:
        document.figure(
            path, f"the {words}, not in the training set: PMM (true) against the identified models"
        )


def _gap(document: Document, overall: pd.DataFrame, improved: IdentifiedCoefficients) -> None:
    rows = {row["source"]: row for _, row in overall.iterrows()}
    paper, faithful = rows["paper (printed)"], rows["faithful"]
    document.heading("The gap between the paper and us")
    document.paragraph(
        f"The faithful pipeline lands where the paper did (median error "
        f"{percent_text(faithful['median error %'])} against the paper's "
        f"{percent_text(paper['median error %'])}; worst "
        f"{percent_text(faithful['worst error %'])} for {faithful['worst coefficient']}, the "
        f"paper's worst {percent_text(paper['worst error %'])} for {paper['worst coefficient']}). "
        "On clean data that error is not unavoidable 'parameter drift': it is the O(h) "
        "truncation error of the forward-difference accelerations at h = 0.5 s. "
        + _improved_sentence(improved)
    )


def _improved_sentence(improved: IdentifiedCoefficients) -> str:
    """What the improved pipeline's regression gave and what its refinement made of it."""
    refinement = improved.refinement
    start = improved.summary() if refinement is None else refinement.start_summary
    end = improved.summary()
    text = (
        "With the same exact eps-SVR on smoothed accelerations (the improved pipeline's "
        f"regression, {_derivative_name(improved.settings['derivative'])}) the median error is "
        f"{percent_text(start['median_error_pct'])} and the worst "
        f"{percent_text(start['worst_error_pct'])} ({start['worst']}). "
    )
    if refinement is not None and refinement.accepted:
        return text + (
            "The output-error refinement then takes the median to "
            f"{percent_text(end['median_error_pct'])} and the worst to "
            f"{percent_text(end['worst_error_pct'])} ({end['worst']})."
        )
    reason = "" if refinement is None else refinement.message
    return text + f"The output-error refinement was not kept: {reason}."


_STUDY_COLUMNS = {
    "coef_median_pct": ("coefficient median error (%)", 2),
    "coef_major_worst_pct": ("worst major coefficient (%)", 2),
    "td_error_pct": ("tactical diameter error (%)", 3),
    "overshoot_error_deg": ("overshoot error (deg)", 3),
    "heading_rmse_deg": ("heading RMSE (deg)", 3),
}


def _study_table(summary: pd.DataFrame) -> pd.DataFrame:
    """The study's summary for reading: one number format per column."""
    shown = pd.DataFrame(
        {"noise (%)": [fixed(100 * v, 1) for v in summary["level"]], "method": summary["method"]}
    )
    for column, (label, decimals) in _STUDY_COLUMNS.items():
        shown[label] = [fixed(v, decimals) for v in summary[column]]
    shown["diverged runs"] = [
        f"{d} of {n}" for d, n in zip(summary["n_diverged"], summary["n_seeds"], strict=True)
    ]
    if summary["n_refinement_failed"].any():
        shown["refinements diverged (run scored at its start)"] = [
            f"{f} of {n}"
            for f, n in zip(summary["n_refinement_failed"], summary["n_seeds"], strict=True)
        ]
    return shown


def _noise_study(
    document: Document,
    settings: Settings,
    study: StudyResult,
    example: IdentifiedCoefficients | None,
) -> None:
    levels = ", ".join(f"{100 * level:g} %" for level in settings.study_levels)
    document.heading("Noisy trials: a small noise study")
    document.paragraph(
        f"The same training manoeuvres with relative measurement noise ({levels} of each "
        "channel's standard deviation on x, y, psi, u, v, r), "
        f"{settings.study_seeds} seed(s), identified by each method and scored by its "
        "coefficient errors and its predictions of manoeuvres not trained on (35 deg turns "
        "both ways, 20/10 and 30/30 zig-zags). Medians over seeds; each prediction error is "
        "the largest over the held-out manoeuvres, and runs whose predictions diverged are "
        "left out of it (counted in the last column); 'major' coefficients are those whose "
        "force contribution is at least 10 % of the largest in their equation. The README "
        "quotes the 20-seed study over 0.5-2 % noise that chose the improved method."
    )
    document.table(_study_table(study.summary), "the small noise study (medians over seeds)")
    document.figure(
        "figures/noise_study.png",
        "the small noise study: each panel one error measure, one bar per method "
        "(medians over seeds, log scale)",
    )
    if example is not None:
        _noisy_identification(document, settings, example)


def _flag(relative: float, undetermined_above: float) -> str:
    if relative > undetermined_above:
        return "**undetermined**"
    return "*uncertain*" if relative > UNCERTAIN_PCT else ""


def _noisy_identification(
    document: Document, settings: Settings, example: IdentifiedCoefficients
) -> None:
    document.heading("How far to trust each coefficient: one noisy identification", level=3)
    where = (
        f"The improved method on seed 0 at {100 * settings.study_levels[0]:g} % noise "
        "(coefficients/noisy_improved.json)."
    )
    frame = example.to_frame()
    uncertainty = None if example.uncertainty is None else example.uncertainty.to_dict()
    if not uncertainty:
        reason = "" if example.refinement is None else example.refinement.message
        document.paragraph(
            f"{where} Its refinement was not kept, so it carries no standard errors: {reason}"
        )
    else:
        above = float(uncertainty["undetermined_above_pct"])
        document.paragraph(f"{where} {_trust_text(frame, above)}")
    for equation in TABLES.values():
        document.table(
            _noisy_cells(frame[frame["equation"] == equation], uncertainty),
            f"the noisy identification, {EQUATION_TITLES[equation]} (units of 1e-5)",
        )


def _noisy_cells(frame: pd.DataFrame, uncertainty: Mapping[str, Any] | None) -> pd.DataFrame:
    """One equation of the noisy identification: values, true error and, with an uncertainty,
    the standard error, the true error in standard errors (absolute) and the graded flag."""
    unit = TABLE_UNIT
    shown = pd.DataFrame(
        {
            "coefficient": frame.index,
            "true": [f"{v / unit:.0f}" for v in frame["reference"]],
            "identified": [f"{v / unit:.2f}" for v in frame["identified"]],
            "error %": [fixed(v, 2) for v in frame["rel_error_pct"]],
        }
    )
    if uncertainty:
        above = float(uncertainty["undetermined_above_pct"])
        ratio = frame["abs_error"].abs() / frame["std_error"]
        shown["std. error"] = [fixed(v / unit, 2) for v in frame["std_error"]]
        shown["std. error %"] = [fixed(v, 1) for v in frame["rel_std_error_pct"]]
        shown["error in std. errors"] = [fixed(v, 2) for v in ratio]
        shown["flag"] = [_flag(v, above) for v in frame["rel_std_error_pct"]]
    return shown


def _trust_text(frame: pd.DataFrame, undetermined_above: float) -> str:
    """The graded flags and how the standard errors compare with the true errors."""
    relative = frame["rel_std_error_pct"]
    undetermined = list(frame.index[relative > undetermined_above])
    uncertain = list(frame.index[(relative > UNCERTAIN_PCT) & (relative <= undetermined_above)])
    within = int((frame["abs_error"].abs() <= 2 * frame["std_error"]).sum())
    worst = frame["rel_error_pct"].abs().sort_values(ascending=False).index[:3]
    largest = ", ".join(
        f"{name} {percent_text(abs(frame.at[name, 'rel_error_pct']))} "
        f"(standard error {percent_text(frame.at[name, 'rel_std_error_pct'])})"
        for name in worst
    )
    expected = round(0.954 * len(frame))
    return (
        "Standard errors are Gauss-Newton errors of the output-error fit, relative to the "
        f"identified value. A coefficient whose relative standard error exceeds "
        f"{undetermined_above:g} % is **undetermined**: {_names(undetermined)}; above "
        f"{UNCERTAIN_PCT:g} % *uncertain*: {_names(uncertain)}. Neither should be read as a "
        "result. The true coefficients are known here, so the standard errors can be checked: "
        f"the true error lies within two standard errors for {within} of the {len(frame)} "
        f"coefficients (about {expected} if the standard errors are right and the errors "
        f"normal); “error in std. errors” is |identified − true| / standard error. The largest "
        f"true errors: {largest}. {_SIGNS}"
    )


def _names(names: Sequence[str]) -> str:
    return ", ".join(names) if names else "none"

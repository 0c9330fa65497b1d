"""The reproduction report: tables, generalisation figures and the text that walks through them.

Every number in the text is computed from the results passed in; nothing is typed in by hand.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from shipid.identification import IdentifiedCoefficients
from shipid.imo import Assessment
from shipid.plotting import save_figure, trial_figure
from shipid.report.document import Document, markdown_table
from shipid.report.paper import TABLES, published_tables
from shipid.ship import Ship
from shipid.validation import Validation

if TYPE_CHECKING:
    from shipid.reproduce import Settings
    from shipid.study import StudyResult

_TITLES = {
    "III": "Table III: surge (X) coefficients",
    "IV": "Table IV: sway (Y) coefficients",
    "V": "Table V: yaw (N) coefficients",
}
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


def _number(value: Any, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return format(value, spec)


def displayed_table(frame: pd.DataFrame, pipelines: Sequence[str]) -> pd.DataFrame:
    """A comparison table formatted for reading: values in 1e-5, misprints marked with †."""
    shown = pd.DataFrame(
        {
            "coefficient": frame["coefficient"],
            "PMM (paper)": [
                f"{v:g}{' †' if bad else ''}"
                for v, bad in zip(frame["pmm_paper"], frame["misprint"], strict=True)
            ],
            "PMM (true)": [f"{v:g}" for v in frame["pmm_true"]],
            "paper SVR": [f"{v:g}" for v in frame["paper_svr"]],
            "paper error %": [f"{v:g}" for v in frame["paper_error_pct"]],
        }
    )
    for name in pipelines:
        shown[name] = [f"{v:.2f}" for v in frame[name]]
        shown[f"{name} error %"] = [f"{v:.3g}" for v in frame[f"{name}_error_pct"]]
    return shown


def _summary_lines(summary: pd.DataFrame) -> str:
    return "; ".join(
        f"**{row.source}** median {row.median_error_pct:.3g} %, worst {row.worst_error_pct:.3g} % "
        f"({row.worst_coefficient}), {row.above_10_pct} above 10 %"
        for row in summary.itertuples()
    )


def write_tables(folder: Path, tables: Mapping[str, pd.DataFrame]) -> None:
    """tables/table{3,4,5}.csv (numeric) and .md (formatted)."""
    for table, frame in tables.items():
        stem = folder / _TABLE_FILES[table]
        frame.to_csv(stem.with_suffix(".csv"), index=False, float_format="%.10g")
        pipelines = [c for c in frame.columns if f"{c}_error_pct" in frame.columns]
        stem.with_suffix(".md").write_text(
            markdown_table(displayed_table(frame, pipelines)) + "\n", encoding="utf-8"
        )


def overall_summary(
    tables: Mapping[str, pd.DataFrame], results: Mapping[str, IdentifiedCoefficients]
) -> pd.DataFrame:
    """Median and worst error over all 40 coefficients: the paper and every pipeline."""
    paper = pd.concat(tables.values())["paper_error_pct"].abs()
    worst = published_tables().iloc[int(paper.to_numpy().argmax())]["coefficient"]
    rows = [
        {
            "source": "paper (published)",
            "median error %": paper.median(),
            "worst error %": paper.max(),
            "worst coefficient": worst,
            "coefficients above 10 %": int((paper > 10).sum()),
        }
    ]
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


def _unseen_rows(unseen: Mapping[str, list[Validation]]) -> pd.DataFrame:
    rows = []
    for pipeline, validations in unseen.items():
        for v in validations:
            row = {
                "manoeuvre": v.name,
                "model": pipeline,
                "heading RMSE (deg)": _number(v.heading_rmse_deg, ".3g"),
                "final position error (m)": _number(v.final_position_error_m, ".3g"),
            }
            for key, label in _KEY_METRICS[str(v.reference_metrics["kind"])]:
                row[label] = (
                    f"{_number(v.reference_metrics[key], '.2f')} → "
                    f"{_number(v.predicted_metrics[key], '.2f')}"
                )
            rows.append(row)
    return pd.DataFrame(rows).fillna("")


def _unseen_figures(
    folder: Path, ship: Ship, unseen: Mapping[str, list[Validation]]
) -> list[tuple[str, str]]:
    figures = []
    first = next(iter(unseen.values()))
    for i, reference in enumerate(first):
        trials = [reference.reference, *(runs[i].predicted for runs in unseen.values())]
        figure = trial_figure(
            trials,
            ["PMM (true)", *unseen],
            ship_length=ship.L,
            title=f"{ship.name}: {reference.name} (not in the training set)",
        )
        path = folder / f"generalisation_{reference.name}.png"
        save_figure(figure, path)
        figures.append((f"figures/{path.name}", reference.name))
    return figures


def _assessment_table(assessments: Mapping[str, list[Assessment]]) -> pd.DataFrame:
    models = list(assessments)
    rows = []
    for items in zip(*assessments.values(), strict=True):
        first = items[0].criterion
        row = {
            "manoeuvre": items[0].manoeuvre,
            "criterion": first.name,
            "limit": f"{first.limit:.2f} {first.unit}",
        }
        for model, item in zip(models, items, strict=True):
            verdict = {True: "pass", False: "**FAIL**", None: "not reached"}[item.criterion.passed]
            row[model] = f"{_number(item.criterion.value, '.2f')} ({verdict})"
        rows.append(row)
    return pd.DataFrame(rows)


def _setting(value: Any) -> str:
    """A hyperparameter for display: one number, or one per equation."""
    if isinstance(value, Mapping):
        return ", ".join(f"{eq}: {v:g}" for eq, v in value.items())
    return f"{value:g}"


def _failures(assessments: Mapping[str, list[Assessment]]) -> str:
    """One sentence per model naming the criteria it fails."""
    sentences = []
    for model, items in assessments.items():
        failed = [
            f"{a.criterion.name} ({a.manoeuvre})" for a in items if a.criterion.passed is False
        ]
        sentences.append(
            f"With {model} the ship fails: {', '.join(failed)}."
            if failed
            else f"With {model} the ship passes every criterion judged."
        )
    return " ".join(sentences)


def _pipeline_table(results: Mapping[str, IdentifiedCoefficients]) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "pipeline": name,
                "method": r.method,
                "derivative": r.settings["derivative"],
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
    assessments: Mapping[str, list[Assessment]],
    study: StudyResult | None = None,
    noisy_example: IdentifiedCoefficients | None = None,
) -> None:
    """Write the tables, the generalisation figures, report.md and report.html into ``folder``.

    ``study`` (the small noise study, its figure already in ``figures/noise_study.png``) and
    ``noisy_example`` (the improved method on one noisy copy) add a section when given.
    """
    write_tables(folder / "tables", tables)
    overall = overall_summary(tables, results)
    _introduction(document, ship, settings, results, overall)
    for table in TABLES:
        document.heading(_TITLES[table] + " (values in units of 1e-5)")
        document.paragraph(_summary_lines(summaries[table]))
        pipelines = [c for c in tables[table].columns if f"{c}_error_pct" in tables[table].columns]
        document.table(displayed_table(tables[table], pipelines))
    document.paragraph(
        "† the paper misprints this PMM value; the true value of the model it "
        "simulated is shown beside it and used for every error of ours. The "
        "paper's own error column is quoted as printed."
    )
    document.heading("Figures 1-3: the training zig-zags re-simulated, and the turning circle")
    for path, label in training_figures:
        document.figure(path, f"{label}: PMM (true) coefficients against the identified ones")
    _generalisation(document, folder, ship, unseen)
    document.heading("IMO criteria check (MSC.137(76)) of the Mariner")
    document.paragraph(
        "Standard manoeuvres from a straight approach at the nominal speed, simulated with "
        f"each model ({', '.join(assessments)}). {_failures(assessments)}"
    )
    document.table(_assessment_table(assessments))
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
    samples = 4 * round(settings.training_duration * settings.rate)
    document.heading("What was run")
    document.paragraph(
        f"Training data as the paper describes it: the {ship.name} (L = {ship.L} m) at "
        f"{ship.U0} m/s (15 knots); a 35 deg turning circle and 10/10, 15/15, 20/20 zig-zags, "
        f"{settings.training_duration:g} s each sampled at {settings.rate:g} Hz ({samples} "
        "samples); RK4 integration (step at most 0.05 s, rudder orders and reversals at their "
        "exact times); no noise. The paper does not say which way its manoeuvres go: here the "
        "turn is to starboard and every zig-zag's first execute is to starboard, at t = 0. The "
        "masses and added masses (the paper's Table II) are known beforehand."
    )
    document.paragraph("Three identifications on the same data:")
    document.table(_pipeline_table(results))
    document.paragraph("Errors over all 40 coefficients:")
    document.table(overall, floatfmt=".3g")


def _generalisation(
    document: Document, folder: Path, ship: Ship, unseen: Mapping[str, list[Validation]]
) -> None:
    document.heading("Generalisation: manoeuvres the identification never saw")
    document.paragraph(
        "The paper validates only on its training manoeuvres. Here each model "
        "also predicts a 35 deg turn to the other side, a 25 deg turn, a 20/10 and "
        "a 30/30 zig-zag. Metric columns read PMM (true) → model."
    )
    document.table(_unseen_rows(unseen))
    for path, label in _unseen_figures(folder / "figures", ship, unseen):
        document.figure(path, f"{label}: PMM (true) against the identified models")


def _gap(document: Document, overall: pd.DataFrame, improved: IdentifiedCoefficients) -> None:
    rows = {row["source"]: row for _, row in overall.iterrows()}
    paper, faithful = rows["paper (published)"], rows["faithful"]
    document.heading("The gap between the paper and us")
    document.paragraph(
        f"The faithful pipeline lands where the paper did (median error "
        f"{faithful['median error %']:.3g} % against the paper's {paper['median error %']:.3g} %; "
        f"worst {faithful['worst error %']:.3g} % for {faithful['worst coefficient']}, the paper's "
        f"worst {paper['worst error %']:.3g} % for {paper['worst coefficient']}). On clean data "
        "that error is not unavoidable 'parameter drift': it is the O(h) truncation error of the "
        "forward-difference accelerations at h = 0.5 s. " + _improved_sentence(improved)
    )


def _improved_sentence(improved: IdentifiedCoefficients) -> str:
    """What the improved pipeline's regression gave and what its refinement made of it."""
    refinement = improved.diagnostics.get("refinement", {})
    start = refinement.get("start_summary", improved.summary())
    end = improved.summary()
    text = (
        "With the same exact eps-SVR on smoothed accelerations (the improved pipeline's "
        f"regression, {improved.settings['derivative']}) the median error is "
        f"{start['median_error_pct']:.3g} % and the worst {start['worst_error_pct']:.3g} % "
        f"({start['worst']}). "
    )
    if refinement.get("accepted"):
        return text + (
            "The output-error refinement then takes the median to "
            f"{end['median_error_pct']:.3g} % and the worst to {end['worst_error_pct']:.3g} % "
            f"({end['worst']})."
        )
    return text + f"The output-error refinement was not kept: {refinement.get('message', '')}."


def _largest_errors(uncertainty: Mapping[str, Any], count: int = 5) -> str:
    """The ``count`` largest relative standard errors of an uncertainty document, as text."""
    relative = uncertainty["relative_error_pct"]
    ranked = sorted(relative, key=lambda name: -relative[name])[:count]
    return ", ".join(f"{name} {relative[name]:.3g} %" for name in ranked)


_STUDY_LABELS = {
    "coef_median_pct": "coefficient median error (%)",
    "coef_major_worst_pct": "worst major coefficient (%)",
    "td_error_pct": "tactical diameter error (%)",
    "overshoot_error_deg": "overshoot error (deg)",
    "heading_rmse_deg": "heading RMSE (deg)",
}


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
    table = study.summary.rename(columns=_STUDY_LABELS)
    table["noise (%)"] = 100 * table["level"]
    table["diverged runs"] = [
        f"{d} of {n}" for d, n in zip(table["n_diverged"], table["n_seeds"], strict=True)
    ]
    columns = ["noise (%)", "method", *_STUDY_LABELS.values(), "diverged runs"]
    document.table(table[columns], floatfmt=".3g")
    document.figure("figures/noise_study.png", "The small noise study (medians over seeds)")
    if example is None:
        return
    uncertainty = example.diagnostics.get("uncertainty")
    document.heading("How far to trust each coefficient: one noisy identification", level=3)
    flagged = ", ".join(uncertainty["undetermined"]) if uncertainty else ""
    document.paragraph(
        f"The improved method on seed 0 at {100 * settings.study_levels[0]:g} % noise "
        "(coefficients/noisy_improved.json). "
        + (
            "Standard errors are Gauss-Newton errors of the output-error fit; a coefficient "
            "whose relative standard error exceeds 100 % is marked **undetermined** and should "
            f"not be read as a result: {flagged or 'none here'}. The largest relative "
            f"standard errors: {_largest_errors(uncertainty)}."
            if uncertainty
            else "Its refinement was not kept, so it carries no standard errors: "
            + example.diagnostics.get("refinement", {}).get("message", "")
        )
    )
    document.paragraph(example.to_markdown())

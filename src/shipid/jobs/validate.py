"""Identified coefficients validated on measured trials (``shipid validate``).

Each trial is predicted from its measured initial state (:func:`shipid.validation.
compare_measured`: turns with their measured rudder, zig-zags closed loop) and compared with
the record.  Writes, under the chosen folder::

    report.md, report.html      every metric measured and predicted, the errors, one figure each
    tables/predictions.csv      the same as numbers
    figures/<trial>.png         measured against predicted

The folder is written in full or not at all (:func:`shipid.files.staged_directory`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from shipid.document import Document
from shipid.errors import InputError
from shipid.files import staged_directory
from shipid.jobs.casestudy.report import (
    PREDICTION_RULES,
    comparison_figure,
    comparisons_table,
    extrapolation_text,
    summary_table,
)
from shipid.plotting import save_figure
from shipid.ship import (
    Ship,
    file_model,
    identified_for_another,
    load_ship,
    read_coefficient_document,
)
from shipid.trial import Trial
from shipid.validation import (
    MeasuredComparison,
    StateEnvelope,
    check_approach,
    compare_measured,
)


def fitted_ship(ship: str | Path, coefficients: str | Path) -> tuple[Ship, str]:
    """The ship with the coefficient file's model and coefficients (its masses and rudder
    stay), and the speed they were identified about (``settings.approach_speed``, one of
    :data:`shipid.identification.names.APPROACHES`; ``"trial"`` when the file does not say).
    A file that names no model is for the ship file's; one that names another ship (its
    member ``ship``) is refused: its coefficients are another hull's."""
    loaded = load_ship(ship)
    document, values = read_coefficient_document(coefficients, model=loaded.model, adopt=True)
    identified_for = identified_for_another(document, loaded)
    if identified_for is not None:
        raise InputError(
            f"{coefficients}: identified for ship {identified_for!r} (member 'ship'), not "
            f"{loaded.name!r} of --ship {ship}: give that ship's file (or, if the ship was "
            "only renamed, edit the member)"
        )
    model = file_model(document, coefficients) or loaded.model
    fitted = loaded.with_model(model).with_coefficients(values)
    settings = document.get("settings")
    approach = settings.get("approach_speed", "trial") if isinstance(settings, dict) else "trial"
    try:
        check_approach(approach)
    except InputError as err:
        raise InputError(f"{coefficients}: settings.approach_speed: {err}") from None
    return fitted, approach


def validate_measured(
    ship: Ship,
    trials: Sequence[Trial],
    training: Sequence[Trial] = (),
    progress: Callable[[int, int], None] = lambda done, total: None,
    approach: str = "trial",
) -> list[MeasuredComparison]:
    """Predict every trial with the ship's coefficients, expanded about ``approach`` as they
    were identified (:func:`shipid.validation.expanded_about`), and compare it with the
    record; a prediction that leaves the states the ``training`` trials covered (if given) is
    flagged (:attr:`MeasuredComparison.outside_training`)."""
    envelope = StateEnvelope.of(ship, training, approach) if training else None
    return compare_measured(
        ship, ship.coefficient_vector(), trials, envelope, progress, approach=approach
    )


def write_validation(
    comparisons: list[MeasuredComparison], ship: Ship, out: str | Path, force: bool = False
) -> Path:
    """Write the validation folder (see the module docstring); returns its path."""
    with staged_directory(out, force) as folder:
        (folder / "tables").mkdir()
        comparisons_table(comparisons, ship.L).to_csv(
            folder / "tables" / "predictions.csv", index=False
        )
        (folder / "figures").mkdir()
        for c in comparisons:
            save_figure(comparison_figure(c, ship.L), folder / "figures" / f"{c.name}.png")
        document = _document(comparisons, ship)
        (folder / "report.md").write_text(document.markdown(), encoding="utf-8")
        (folder / "report.html").write_text(document.html(folder), encoding="utf-8")
    return Path(out)


def _document(comparisons: list[MeasuredComparison], ship: Ship) -> Document:
    doc = Document(f"{ship.name}: identified model against {len(comparisons)} measured trials")
    doc.paragraph(f"Model {ship.model.describe()}.  " + PREDICTION_RULES)
    doc.table(summary_table(comparisons), "every trial: measured, predicted and the error")
    extrapolation = extrapolation_text(comparisons)
    if extrapolation:
        doc.paragraph(extrapolation)
    for c in comparisons:
        doc.figure(f"figures/{c.name}.png", f"{c.name} ({c.kind}): measured and predicted")
    return doc

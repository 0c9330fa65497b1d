"""The seed paper's published Tables III-V, and our results in their layout.

``data/paper_tables.csv`` holds the paper's values as printed (units of 1e-5): the PMM value,
its SVR value and its error column.  Where the printed PMM value differs from the true
coefficient of the ship (the paper misprints Yvvv, Yvvr and Nvvv), the true value is shown
beside it and the row is marked.  Our errors are signed relative errors against the true
value, 100 (identified - true) / |true|, in per cent.

The paper's own error column is not computed one way: in most rows it is 100 (PMM - SVR) /
PMM of its printed values (the printed or the true PMM value), but some rows follow from no
formula on the printed values; :func:`published_error_consistent` tells which.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from shipid.identification.results import PAPER_TABLES, TABLE_UNIT
from shipid.ship import Ship
from shipid.terms import COEFFICIENT_NAMES

TABLES: dict[str, str] = {number: equation for equation, number in PAPER_TABLES.items()}
"""Paper table number -> equation whose coefficients it lists."""


def published_tables() -> pd.DataFrame:
    """The paper's Tables III-V as printed, one row per coefficient (40 rows)."""
    with (resources.files("shipid.data") / "paper_tables.csv").open() as handle:
        return pd.read_csv(handle)


def relative_errors(values: NDArray[np.float64], truth: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed relative errors 100 (values - truth) / |truth|, %, elementwise."""
    return 100.0 * (values - truth) / np.abs(truth)


PUBLISHED_TOLERANCE_PCT = 0.1
"""Slack (percentage points, plus 0.5 % of the value) allowed to the paper's printed error for
the rounding and truncation of its printed values."""


def published_error_consistent(frame: pd.DataFrame) -> NDArray[np.bool_]:
    """Whether each printed paper error is 100 (PMM - SVR) / PMM of the printed SVR value and
    the printed or the true PMM value, to within :data:`PUBLISHED_TOLERANCE_PCT`.

    ``frame`` has the columns ``pmm_paper, pmm_true, paper_svr, paper_error_pct`` of
    :func:`comparison_table`; returns shape (rows,).
    """
    printed = frame["paper_error_pct"].to_numpy()
    svr = frame["paper_svr"].to_numpy()
    match = np.zeros(len(frame), dtype=bool)
    for column in ("pmm_paper", "pmm_true"):
        pmm = frame[column].to_numpy()
        implied = 100.0 * (pmm - svr) / pmm
        match |= np.abs(printed - implied) <= PUBLISHED_TOLERANCE_PCT + 0.005 * np.abs(implied)
    return match


def comparison_table(
    table: str, ship: Ship, identified: Mapping[str, NDArray[np.float64]]
) -> pd.DataFrame:
    """One of the paper's tables with our identifications beside it.

    Parameters
    ----------
    table : {"III", "IV", "V"}
    ship : Ship
        Supplies the true coefficients.
    identified : mapping of str to ndarray, shape (40,)
        Pipeline name (e.g. ``"faithful"``) -> identified coefficients in term order.

    Returns
    -------
    DataFrame
        Columns ``coefficient, pmm_paper, pmm_true, misprint, paper_svr, paper_error_pct``,
        ``paper_recomputed_pct`` (the paper's printed SVR value against its printed PMM value
        in our sign convention, %) and ``<name>, <name>_error_pct`` per pipeline; values in
        units of 1e-5.
    """
    rows = published_tables().query("table == @table").reset_index(drop=True)
    names = list(rows["coefficient"])
    index = [COEFFICIENT_NAMES.index(n) for n in names]
    truth = ship.coefficient_vector()[index]
    frame = pd.DataFrame(
        {
            "coefficient": names,
            "pmm_paper": rows["pmm_1e-5"],
            "pmm_true": truth / TABLE_UNIT,
            "misprint": ~np.isclose(rows["pmm_1e-5"], truth / TABLE_UNIT, rtol=0, atol=0.5),
            "paper_svr": rows["paper_svr_1e-5"],
            "paper_error_pct": rows["paper_error_pct"],
            "paper_recomputed_pct": relative_errors(
                rows["paper_svr_1e-5"].to_numpy(float), rows["pmm_1e-5"].to_numpy(float)
            ),
        }
    )
    for name, values in identified.items():
        frame[name] = values[index] / TABLE_UNIT
        frame[f"{name}_error_pct"] = relative_errors(values[index], truth)
    return frame


def summary(frame: pd.DataFrame, pipelines: list[str]) -> pd.DataFrame:
    """Median and worst absolute error (%) and count above 10 %, for the paper (its printed
    error column, and the error recomputed from its printed values) and each pipeline."""
    columns = {
        "paper (printed)": "paper_error_pct",
        "paper (recomputed)": "paper_recomputed_pct",
        **{p: f"{p}_error_pct" for p in pipelines},
    }
    rows = []
    for label, column in columns.items():
        errors = frame[column].abs()
        worst = int(errors.to_numpy().argmax())
        rows.append(
            {
                "source": label,
                "median_error_pct": errors.median(),
                "worst_error_pct": errors.iloc[worst],
                "worst_coefficient": frame["coefficient"].iloc[worst],
                "above_10_pct": int((errors > 10).sum()),
            }
        )
    return pd.DataFrame(rows)

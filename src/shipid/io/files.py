"""shipid's own files: trials as CSV or Parquet, and rudder-order sequences as CSV.

A trial file holds the columns of :data:`shipid.trial.COLUMNS` (and ``n`` when measured) under
exactly those names, SI units and radians; CSV keeps full float precision.  A rudder sequence
file holds ``t`` (s, from the execute time) and ``delta_c_deg`` (deg, model sign).  Measured
files of other layouts come in through :mod:`shipid.io.importer` instead.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from shipid.errors import InputError
from shipid.files import atomic_output
from shipid.manoeuvres import RudderSequence
from shipid.trial import Trial

if TYPE_CHECKING:
    import pandas as pd

TRIAL_SUFFIXES: tuple[str, ...] = (".csv", ".parquet")
"""File types a trial is read from and written to."""


def read_trial(path: str | Path) -> Trial:
    """Read and validate a trial from ``.csv`` or ``.parquet`` (by the extension); named
    after the file.  Raises :class:`InputError` naming the file on any problem."""
    import pandas as pd

    path = Path(path)
    reader = {".csv": pd.read_csv, ".parquet": pd.read_parquet}.get(_suffix(path))
    assert reader is not None
    frame = _read_table(path, reader)
    return Trial.from_dataframe(frame, name=path.stem, source=str(path))


def write_trial(trial: Trial, path: str | Path) -> None:
    """Write a trial to ``.csv`` (full float precision) or ``.parquet``, atomically."""
    path = Path(path)
    suffix = _suffix(path)
    frame = trial.to_dataframe()
    with atomic_output(path) as tmp:
        if suffix == ".csv":
            frame.to_csv(tmp, index=False, float_format="%.17g")
        else:
            frame.to_parquet(tmp, index=False)


def read_rudder_sequence(path: str | Path, execute_time: float = 0.0) -> RudderSequence:
    """Rudder orders from a CSV file with columns ``t`` (s, counted from ``execute_time``)
    and ``delta_c_deg`` (deg, model sign), held between samples; named after the file.

    Raises
    ------
    InputError
        If the file cannot be read or lacks a column, naming the file.
    """
    import pandas as pd

    path = Path(path)
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as err:
        raise InputError(f"{path}: cannot be read ({err})") from None
    missing = [c for c in ("t", "delta_c_deg") if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    return RudderSequence(
        frame["t"].to_numpy(float),
        np.radians(frame["delta_c_deg"].to_numpy(float)),
        execute_time=execute_time,
        name=path.stem,
    )


def _suffix(path: Path) -> str:
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a trial file (.csv or .parquet)")
    suffix = path.suffix.lower()
    if suffix not in TRIAL_SUFFIXES:
        raise InputError(f"{path}: unknown trial file type {suffix!r}; use .csv or .parquet")
    return suffix


def _read_table(path: Path, reader: Callable[[Path], pd.DataFrame]) -> pd.DataFrame:
    if not path.is_file():
        raise InputError(f"trial file {str(path)!r} does not exist")
    try:
        return reader(path)
    except Exception as err:  # pandas/pyarrow raise many types for unreadable files
        raise InputError(f"{path}: cannot be read as a trial table ({err})") from None

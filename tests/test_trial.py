import re

import numpy as np
import pandas as pd
import pytest

from shipid import COLUMNS, InputError, Trial, Turning, simulate


@pytest.fixture(scope="module")
def trial(mariner):
    return simulate(mariner, Turning(np.radians(20), "port"), duration=60, rate=2)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_round_trip_is_exact(tmp_path, trial, suffix):
    path = tmp_path / f"turn{suffix}"
    trial.write(path)
    back = Trial.read(path)
    np.testing.assert_array_equal(back.data, trial.data)
    assert back.name == "turn"


def test_csv_header_is_exactly_the_columns(tmp_path, trial):
    path = tmp_path / "t.csv"
    trial.write(path)
    assert path.read_text().splitlines()[0] == ",".join(COLUMNS)
    assert list(trial.to_dataframe().columns) == list(COLUMNS)


def _write_frame(tmp_path, frame):
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        (lambda f: f.drop(columns="delta_c"), "missing column(s) delta_c"),
        (
            lambda f: f.assign(r=f.r.where(f.index != 7)),
            "column 'r' has 1 NaN or infinite value(s), first at row 7",
        ),
        (
            lambda f: f.assign(t=f.t.where(f.index != 5, 1.0)),
            "column 't' is not strictly increasing at row 5",
        ),
        (lambda f: f.assign(v="fast"), "non-numeric values"),
    ],
)
def test_bad_trial_files_are_rejected_with_the_file_and_column(tmp_path, trial, corrupt, message):
    path = _write_frame(tmp_path, corrupt(trial.to_dataframe()))
    with pytest.raises(InputError) as err:
        Trial.read(path)
    assert message in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize(
    ("scale", "message"),
    [
        (2.5, "beyond 45 deg (the ship's rudder limit is 40 deg)"),  # 50 deg: below 90
        (-1.0, "the ship turns away from its rudder"),  # needs its length and starboard sign
    ],
)
def test_a_ship_checks_the_trial_against_its_own_bounds(trial, mariner, scale, message):
    columns = {c: getattr(trial, c) for c in COLUMNS}
    columns |= {c: scale * columns[c] for c in ("delta", "delta_c")}
    Trial.from_columns(columns, source="turn.csv")  # plausible for some ship
    with pytest.raises(InputError, match=rf"^turn\.csv: .*{re.escape(message)}"):
        Trial.from_columns(columns, source="turn.csv", ship=mariner)


def test_missing_file_and_unknown_extension(tmp_path, trial):
    with pytest.raises(InputError, match="does not exist"):
        Trial.read(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="unknown trial file type"):
        trial.write(tmp_path / "t.xlsx")


def test_failed_write_leaves_nothing(tmp_path, trial, monkeypatch):
    def broken(self, *args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_csv", broken)
    with pytest.raises(OSError):
        trial.write(tmp_path / "t.csv")
    assert list(tmp_path.iterdir()) == []


def test_trial_data_is_read_only(trial):
    with pytest.raises(ValueError):
        trial.x[0] = 1.0


def test_written_files_get_ordinary_permissions(tmp_path, trial):
    import os
    import stat

    mask = os.umask(0o022)
    try:
        trial.write(tmp_path / "t.csv")
    finally:
        os.umask(mask)
    assert stat.S_IMODE((tmp_path / "t.csv").stat().st_mode) == 0o644

"""The :class:`Trial`: a sampled manoeuvre record, simulated or measured, and its file formats.

Columns (SI units and radians, earth-fixed x along the initial heading, y to starboard):

=========  ======  ==========================================================================
``t``      s       sample time, strictly increasing
``x, y``   m       earth-frame position
``psi``    rad     heading (increasing when turning to starboard)
``u``      m/s     *total* surge speed (not the perturbation)
``v``      m/s     sway speed, positive to starboard
``r``      rad/s   yaw rate
``delta``  rad     actual rudder angle, the model's sign convention
``delta_c`` rad    commanded rudder angle, the model's sign convention
``U``      m/s     total speed sqrt(u^2 + v^2)
=========  ======  ==========================================================================

An optional channel ``n`` (rev/s, propeller speed; :data:`OPTIONAL_COLUMNS`) is kept beside the
data when a trial has it.  CSV files carry exactly these column names as their header (and ``n``
last when present); Parquet files the same columns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.plausibility import check_angle_channels

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from shipid.ship import Ship

COLUMNS: tuple[str, ...] = ("t", "x", "y", "psi", "u", "v", "r", "delta", "delta_c", "U")
OPTIONAL_COLUMNS: tuple[str, ...] = ("n",)
MAX_GAP = 3.0
"""Median sample intervals between two samples beyond which a trial is not resampled."""
MAX_UPSAMPLING = 10.0
"""Largest ratio of a resampling rate to the trial's own."""


@dataclass(frozen=True, eq=False)
class Trial:
    """A manoeuvre record: one array per column of :data:`COLUMNS`, each of shape (n,), in SI
    units and radians (t s; x, y m; psi rad; u, v, U m/s; r rad/s; delta, delta_c rad, the
    model's rudder sign; axes and signs as in the README's *Conventions*).

    Build one with :meth:`from_columns` (validated), :func:`shipid.simulate` or :meth:`read`
    (files: :mod:`shipid.io.files`).  ``name`` labels the trial (e.g. the manoeuvre);
    ``n`` is the optional propeller speed, rev/s, shape (n,) (None when not measured).
    """

    data: NDArray[np.float64]
    name: str = ""
    n: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        data = np.array(self.data, dtype=float)
        if data.ndim != 2 or data.shape[1] != len(COLUMNS):
            raise InputError(f"trial data must have shape (n, {len(COLUMNS)}), got {data.shape}")
        data.setflags(write=False)
        object.__setattr__(self, "data", data)
        if self.n is not None:
            n = np.array(self.n, dtype=float)
            if n.shape != (len(data),):
                raise InputError(f"trial channel 'n' must have shape ({len(data)},), got {n.shape}")
            n.setflags(write=False)
            object.__setattr__(self, "n", n)

    def __getattr__(self, column: str) -> NDArray[np.float64]:
        if column in COLUMNS:
            return self.data[:, COLUMNS.index(column)]
        raise AttributeError(column)

    def __len__(self) -> int:
        return self.data.shape[0]

    @property
    def sample_interval(self) -> float:
        """Median time between samples, s."""
        return float(np.median(np.diff(self.data[:, 0])))

    @classmethod
    def from_columns(
        cls,
        columns: dict[str, NDArray[np.float64]],
        name: str = "",
        source: str = "trial",
        ship: Ship | None = None,
    ) -> Trial:
        """Build a validated trial (:func:`check_trial_data`) from a mapping of column name to
        array; with ``ship``, its angle channels are checked against the ship's bounds.

        Raises
        ------
        InputError
            On a missing column, NaN or infinite values, time not strictly increasing or
            implausible angle channels; the message names ``source`` and the column.
        """
        missing = [c for c in COLUMNS if c not in columns]
        if missing:
            raise InputError(f"{source}: missing column(s) {', '.join(missing)}")
        names = COLUMNS + tuple(c for c in OPTIONAL_COLUMNS if c in columns)
        try:
            data = np.column_stack([np.asarray(columns[c], dtype=float) for c in names])
        except (ValueError, TypeError) as err:
            raise InputError(f"{source}: non-numeric values ({err})") from None
        check_trial_data(data, source, names, ship)
        k = len(COLUMNS)
        return cls(data[:, :k], name=name, n=data[:, k] if len(names) > k else None)

    def resample(self, rate: float) -> Trial:
        """The trial sampled uniformly at ``rate`` Hz from its first time stamp to its last.

        Every column is interpolated linearly in time (the heading unwrapped first, so it stays
        unwrapped), except the commanded rudder ``delta_c``, which is held from the latest
        sample (a command is piecewise constant).  Downsampling does not low-pass filter:
        it keeps the samples' values, noise included.

        Raises
        ------
        InputError
            If ``rate`` is not a positive number, over :data:`MAX_UPSAMPLING` times the
            trial's own or gives fewer than two samples, or if two
            samples are more than :data:`MAX_GAP` median intervals apart (samples are missing
            there, and resampling would invent them).
        """
        if not (math.isfinite(rate) and rate > 0):
            raise InputError(f"resampling rate must be a positive number of Hz, got {rate!r}")
        own = 1.0 / self.sample_interval
        if rate > MAX_UPSAMPLING * own:
            raise InputError(
                f"trial {self.name!r}: resampling at {rate:g} Hz is over {MAX_UPSAMPLING:g} times "
                f"its own {own:.4g} Hz: interpolated samples carry nothing new"
            )
        t = self.t
        steps = np.diff(t)
        gap = int(np.argmax(steps))
        if steps[gap] > MAX_GAP * self.sample_interval:
            raise InputError(
                f"trial {self.name!r}: {steps[gap]:.3g} s between the samples at t = {t[gap]:g} "
                f"and {t[gap + 1]:g} s, over {MAX_GAP:g} median intervals: samples are missing "
                "there, and resampling would invent them; cut the trial there instead"
            )
        times = t[0] + np.arange(math.floor((t[-1] - t[0]) * rate + 1e-9) + 1) / rate
        if len(times) < 2:
            raise InputError(
                f"trial {self.name!r}: {t[-1] - t[0]:g} s at {rate:g} Hz gives fewer than two "
                "samples"
            )
        return self.at(times)

    def at(self, times: NDArray[np.float64]) -> Trial:
        """The trial at ``times`` (s, increasing, within its span), shape (m,): every column
        interpolated linearly (the heading unwrapped first), the command ``delta_c`` held
        from the latest sample."""
        t = self.t
        columns = {c: np.interp(times, t, getattr(self, c)) for c in COLUMNS}
        columns["psi"] = np.interp(times, t, np.unwrap(self.psi))
        held = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
        columns["delta_c"] = self.delta_c[held]
        return Trial.from_columns(columns, name=self.name, source=f"trial {self.name!r}")

    def to_dataframe(self) -> pd.DataFrame:
        """The trial as a DataFrame with columns :data:`COLUMNS` (and ``n`` if present)."""
        import pandas as pd

        frame = pd.DataFrame(self.data, columns=list(COLUMNS))
        if self.n is not None:
            frame["n"] = self.n
        return frame

    @classmethod
    def from_dataframe(cls, frame: pd.DataFrame, name: str = "", source: str = "trial") -> Trial:
        """Build a validated trial (:func:`check_trial_data`) from a DataFrame holding (at
        least) :data:`COLUMNS`, in SI units and radians (see :class:`Trial`)."""
        return cls.from_columns(
            {c: frame[c].to_numpy() for c in frame.columns if c in COLUMNS + OPTIONAL_COLUMNS},
            name=name,
            source=source,
        )

    @classmethod
    def read(cls, path: str | Path) -> Trial:
        """Read and validate a trial from ``.csv`` or ``.parquet``
        (:func:`shipid.io.files.read_trial`)."""
        from shipid.io.files import read_trial

        return read_trial(path)

    def write(self, path: str | Path) -> None:
        """Write to ``.csv`` or ``.parquet`` by the extension
        (:func:`shipid.io.files.write_trial`)."""
        from shipid.io.files import write_trial

        write_trial(self, path)


class Trials(list[Trial]):
    """Several trials, as :func:`shipid.simulate.simulate` returns a batch: a list of
    :class:`Trial` with a table of all of them and a comparison figure."""

    def to_dataframe(self) -> pd.DataFrame:
        """All trials stacked: a ``trial`` column (each trial's name), then :data:`COLUMNS`
        (and ``n`` where present)."""
        import pandas as pd

        frames = [trial.to_dataframe() for trial in self]
        for trial, frame in zip(self, frames, strict=True):
            frame.insert(0, "trial", trial.name)
        return pd.concat(frames, ignore_index=True)

    def plot(
        self, labels: Sequence[str] | None = None, title: str = "", ship: Ship | None = None
    ) -> Figure:
        """The trials compared in one figure, the first the reference
        (:func:`shipid.plotting.trial_figure`): meant for one manoeuvre run several ways."""
        from shipid.plotting import trial_figure

        return trial_figure(self, labels, title=title, ship=ship)


def read_distinct(paths: Sequence[str | Path]) -> list[Trial]:
    """The trials of ``paths`` (:meth:`Trial.read`), refusing two of one name (their outputs,
    figures and table rows, would be confused) or of the same records under two names (a
    fit would count them twice, halving its standard errors)."""
    trials = [Trial.read(path) for path in paths]
    seen: dict[str, str | Path] = {}
    for path, trial in zip(paths, trials, strict=True):
        if trial.name in seen:
            raise InputError(
                f"{path}: a trial named {trial.name!r} is given already ({seen[trial.name]}); "
                "give each trial once, under its own file name"
            )
        seen[trial.name] = path
    for i, trial in enumerate(trials):
        for other, path in zip(trials[:i], paths[:i], strict=False):
            if trial.data.shape == other.data.shape and np.array_equal(trial.data, other.data):
                raise InputError(
                    f"{paths[i]}: the same records as {path}: a trial given twice would be "
                    "counted twice"
                )
    return trials


def check_trial_data(
    data: NDArray[np.float64],
    source: str,
    columns: tuple[str, ...] = COLUMNS,
    ship: Ship | None = None,
) -> None:
    """Reject trial data (shape (n, len(columns)), ``t`` first) that no trial may hold, or,
    with ``ship``, that this ship cannot have recorded.

    The angle channels are checked once (:func:`shipid.plausibility.check_angle_channels`),
    with the ship's bounds when it is given: its length L, rudder limit and known starboard
    rudder sign (:meth:`~shipid.ship.Ship.known_starboard_rudder_sign`).

    Raises
    ------
    InputError
        On NaN or infinite values (naming ``source``, the column, the count and the first
        bad row), fewer than two samples, time not strictly increasing (naming the row), or
        implausible angle channels.
    """
    for j, column in enumerate(columns):
        bad = np.flatnonzero(~np.isfinite(data[:, j]))
        if bad.size:
            raise InputError(
                f"{source}: column {column!r} has {bad.size} NaN or infinite value(s), "
                f"first at row {bad[0]}"
            )
    if len(data) < 2:
        raise InputError(f"{source}: a trial needs at least two samples, got {len(data)}")
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise InputError(f"{source}: column 't' is not strictly increasing at row {row}")
    if ship is None:
        check_angle_channels(data, source)
    else:
        check_angle_channels(
            data, source, ship.L, ship.rudder.max_angle, ship.known_starboard_rudder_sign()
        )

"""Figures of trials: the track with the ship's heading marked, heading and rudder in time.

Plots follow the paper's figures: (a) the track, x (north, the initial heading) up and y (east,
to starboard) to the right, (b) heading psi and (c) rudder angle against time; when trials are
compared, also (d) each trial's heading minus the first's and (e) its distance from the first.
Distances in metres, angles in degrees; the rudder is drawn in the physical sign (starboard
positive) when the ship is known.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from shipid.files import atomic_output
from shipid.ship import Ship
from shipid.trial import Trial

if TYPE_CHECKING:
    from shipid.executor import Executor

_HULL = np.array([[1.0, 0.0], [0.6, 0.5], [-1.0, 0.5], [-1.0, -0.5], [0.6, -0.5], [1.0, 0.0]])
"""Outline of a ship in body axes (x forward, y starboard), scaled by half the length."""

_STYLES: tuple[dict[str, Any], ...] = (
    {"color": "0.15", "linestyle": "-", "linewidth": 4.0, "alpha": 0.35},
    {"color": "tab:blue", "linestyle": "--", "linewidth": 1.6},
    {"color": "tab:red", "linestyle": ":", "linewidth": 2.0},
    {"color": "tab:green", "linestyle": "-.", "linewidth": 1.4},
    {"color": "tab:purple", "linestyle": (0, (5, 1, 1, 1)), "linewidth": 1.4},
)
"""Line styles of compared trials: the first (the reference) wide and pale so that the others
stay visible on top of it; the others in distinct colours and dash patterns."""
_SINGLE: dict[str, Any] = {"color": "tab:blue", "linestyle": "-", "linewidth": 1.8}
"""Line style of a trial drawn alone."""

TO_SCALE_RATIO = 3.0
"""A track is drawn to scale when its east and north extents differ by at most this factor;
longer, thinner tracks (zig-zags) fill the panel with the axes not to the same scale."""


def _style(index: int) -> dict[str, Any]:
    return dict(_STYLES[index % len(_STYLES)])


def _hull_outlines(trial: Trial, length: float, count: int) -> list[np.ndarray]:
    """Ship outlines as (east, north) columns at ``count`` evenly spaced samples, ``length`` m."""
    half = 0.5 * length
    outlines = []
    for k in np.linspace(0, len(trial) - 1, count).astype(int):
        c, s = np.cos(trial.psi[k]), np.sin(trial.psi[k])
        body = _HULL * [half, 0.15 * half]
        north = trial.x[k] + c * body[:, 0] - s * body[:, 1]
        east = trial.y[k] + s * body[:, 0] + c * body[:, 1]
        outlines.append(np.column_stack([east, north]))
    return outlines


def _to_scale(trials: Sequence[Trial]) -> bool:
    """Whether the tracks' east and north extents differ by at most :data:`TO_SCALE_RATIO`."""
    spans = [max(float(np.ptp(np.concatenate(c))), 1.0) for c in _tracks(trials)]
    return max(spans) / min(spans) <= TO_SCALE_RATIO


def _tracks(trials: Sequence[Trial]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """East (y) and north (x) coordinates of every trial, m."""
    return [t.y for t in trials], [t.x for t in trials]


def _limits(coordinates: list[np.ndarray]) -> tuple[float, float]:
    """The range of the coordinates (m) with a 5 % margin each side."""
    values = np.concatenate(coordinates)
    margin = 0.05 * max(float(np.ptp(values)), 1.0)
    return float(values.min()) - margin, float(values.max()) + margin


def _fit_track(ax: Axes, trials: Sequence[Trial], ship: Ship | None, to_scale: bool) -> None:
    """Limits fitted to the tracks with a 5 % margin; drawn to scale, with ship outlines, when
    ``to_scale``."""
    east, north = _tracks(trials)
    if to_scale:
        ax.set_aspect("equal", adjustable="box")
        ax.set_title("(a) Track (to scale)")
        for outline in _hull_outlines(trials[0], ship.L, count=9) if ship else []:
            ax.fill(*outline.T, facecolor="none", edgecolor="0.35", linewidth=0.8)
            east, north = [*east, outline[:, 0]], [*north, outline[:, 1]]
    else:
        ax.set_title("(a) Track (east and north not to the same scale)")
    ax.set_xlim(*_limits(east))
    ax.set_ylim(*_limits(north))


def _rudder_label(ship: Ship | None) -> tuple[float, str]:
    """Factor from the model's delta to the plotted rudder angle, and the panel's title."""
    if ship is None:
        return 1.0, "(c) Rudder angle δ (model sign)"
    sign = ship.starboard_rudder_sign()
    return sign, f"(c) Rudder angle, starboard positive (= {'−' if sign < 0 else ''}model δ)"


def trial_figure(
    trials: Sequence[Trial],
    labels: Sequence[str] | None = None,
    title: str = "",
    ship: Ship | None = None,
) -> Figure:
    """A figure of one trial, or of several trials of the same manoeuvre compared.

    Panels: (a) the track, north (x) up and east (y, starboard) to the right, (b) heading psi
    and (c) rudder angle against time and, when several trials are given, (d) each trial's
    heading minus the first's and (e) its distance from the first's position.

    Parameters
    ----------
    trials : sequence of Trial
        The first is the reference, drawn wide and pale; the others on top of it.
    labels : sequence of str, optional
        Legend entries (default: the trials' names).
    title : str
    ship : Ship, optional
        When given, the rudder is drawn starboard positive (:meth:`Ship.starboard_rudder_sign`)
        and ship outlines to scale mark the heading along a track drawn to scale.
    """
    labels = (
        list(labels)
        if labels is not None
        else [t.name or f"trial {i + 1}" for i, t in enumerate(trials)]
    )
    compare = len(trials) > 1
    rows = 4 if compare else 2
    height = 8.5 if compare else 5.5
    fig = plt.figure(figsize=(12, height))
    to_scale = _to_scale(trials)
    grid = fig.add_gridspec(
        rows,
        2,
        width_ratios=(1.2, 1) if to_scale else (1, 1.25),
        **_margins(height, bool(title)),
    )
    track_ax = fig.add_subplot(grid[:, 0])
    time_axes = [fig.add_subplot(grid[0, 1])]
    time_axes += [fig.add_subplot(grid[i, 1], sharex=time_axes[0]) for i in range(1, rows)]
    sign, rudder_title = _rudder_label(ship)
    for i, (trial, label) in enumerate(zip(trials, labels, strict=True)):
        style = _style(i) if compare else _SINGLE
        track_ax.plot(trial.y, trial.x, label=label, **style)
        time_axes[0].plot(trial.t, np.degrees(trial.psi), **style)
        time_axes[1].plot(trial.t, np.degrees(sign * trial.delta), **style)
    _fit_track(track_ax, trials, ship, to_scale)
    track_ax.set(xlabel="y, east (to starboard) (m)", ylabel="x, north (initial heading) (m)")
    time_axes[0].set(ylabel="ψ (deg)", title="(b) Heading ψ")
    time_axes[1].set(ylabel="rudder (deg)", title=rudder_title)
    if compare:
        _difference_panels(time_axes[2], time_axes[3], trials, labels)
    for ax in time_axes[:-1]:
        ax.tick_params(labelbottom=False)
    time_axes[-1].set_xlabel("time (s)")
    time_axes[0].set_xlim(min(t.t[0] for t in trials), max(t.t[-1] for t in trials))
    for ax in (track_ax, *time_axes):
        ax.grid(True, alpha=0.3)
    track_ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def _margins(height: float, titled: bool) -> dict[str, float]:
    """Fixed subplot margins (figure fractions) for a figure ``height`` inches tall: room for
    the axis labels, the panel titles and the suptitle.  Fixed rather than matplotlib's
    constrained layout, which measured a third of the time to draw a figure."""
    inch = 1.0 / height
    return {
        "left": 0.075,
        "right": 0.985,
        "bottom": 0.6 * inch,
        "top": 1 - (0.75 if titled else 0.4) * inch,
        "wspace": 0.22,
        "hspace": 0.55 if height > 6 else 0.45,
    }


def _difference_panels(
    heading_ax: Axes, position_ax: Axes, trials: Sequence[Trial], labels: Sequence[str]
) -> None:
    """(d) heading and (e) position of each trial after the first, minus the first's."""
    reference = trials[0]
    for i, trial in enumerate(trials[1:], start=1):
        n = min(len(trial), len(reference))
        style = _style(i)
        heading_ax.plot(trial.t[:n], np.degrees(trial.psi[:n] - reference.psi[:n]), **style)
        distance = np.hypot(trial.x[:n] - reference.x[:n], trial.y[:n] - reference.y[:n])
        position_ax.plot(trial.t[:n], distance, **style)
    heading_ax.set(ylabel="Δψ (deg)", title=f"(d) Heading minus that of {labels[0]}")
    position_ax.set(ylabel="distance (m)", title=f"(e) Distance from the track of {labels[0]}")


@dataclass(frozen=True)
class TrialFigure:
    """A :func:`trial_figure` to be saved as ``stem.FORMAT`` for each of ``formats``."""

    trials: Sequence[Trial]
    labels: Sequence[str]
    title: str
    ship: Ship | None
    stem: Path
    formats: Sequence[str] = ("png",)

    def save(self) -> Path:
        """Draw and save the figure; the first path (:func:`save_figures`)."""
        figure = trial_figure(self.trials, self.labels, title=self.title, ship=self.ship)
        return save_figures(figure, self.stem, self.formats)


def save_trial_figures(figures: Sequence[TrialFigure], executor: Executor) -> list[Path]:
    """Save every figure, drawn in parallel on ``executor`` (matplotlib draws on one core;
    a figure of five panels takes about a second); the first path of each, in order."""
    paths: dict[int, Path] = dict(executor.run(TrialFigure.save, [(f,) for f in figures]))
    return [paths[i] for i in range(len(figures))]


def save_figures(fig: Figure, stem: str | Path, formats: Sequence[str] = ("png",)) -> Path:
    """Save a figure as ``stem.FORMAT`` for each of ``formats`` and close it; the first path."""
    paths = [Path(stem).with_suffix(f".{fmt}") for fmt in formats]
    try:
        for path in paths:
            save_figure(fig, path, close=False)
    finally:
        plt.close(fig)
    return paths[0]


PNG_OPTIONS: dict[str, Any] = {"pil_kwargs": {"compress_level": 1}}
"""PNG at zlib level 1 rather than Pillow's 6: a trial figure takes 8-9 % less CPU time to save,
for a file about 12 % larger (``benchmarks/bench_figures.py``)."""


def save_figure(fig: Figure, path: str | Path, close: bool = True) -> None:
    """Save a figure (format from the extension: .png, .svg, .pdf) atomically.

    The figure is closed afterwards (also on failure) unless ``close`` is false.  PNG is
    compressed at zlib level 1 (:data:`PNG_OPTIONS`).
    """
    options = PNG_OPTIONS if Path(path).suffix.lower() == ".png" else {}
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=130, **options)
    finally:
        if close:
            plt.close(fig)

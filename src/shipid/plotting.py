"""Figures of trials: the track with the ship's heading marked, and heading and rudder in time.

Plots follow the paper's figures: (a) the trajectory, (b) heading psi and rudder angle delta
against time.  The track is drawn with east (y) to the right and north (x, the initial heading)
up, in metres; angles are shown in degrees.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from shipid.files import atomic_output
from shipid.trial import Trial

_HULL = np.array([[1.0, 0.0], [0.6, 0.5], [-1.0, 0.5], [-1.0, -0.5], [0.6, -0.5], [1.0, 0.0]])
"""Outline of a ship in body axes (x forward, y starboard), scaled by half the length."""


def _hull_outlines(trial: Trial, length: float, count: int) -> list[np.ndarray]:
    """Ship outlines (north, east) at ``count`` evenly spaced samples, ``length`` m long."""
    half = 0.5 * length
    outlines = []
    for k in np.linspace(0, len(trial) - 1, count).astype(int):
        c, s = np.cos(trial.psi[k]), np.sin(trial.psi[k])
        body = _HULL * [half, 0.15 * half]
        north = trial.x[k] + c * body[:, 0] - s * body[:, 1]
        east = trial.y[k] + s * body[:, 0] + c * body[:, 1]
        outlines.append(np.column_stack([east, north]))
    return outlines


def trial_figure(
    trials: Sequence[Trial],
    labels: Sequence[str] | None = None,
    title: str = "",
    ship_length: float | None = None,
) -> Figure:
    """A two-panel figure comparing one or more trials of the same manoeuvre.

    Parameters
    ----------
    trials : sequence of Trial
        Drawn in order; the first is drawn solid, the others dashed.
    labels : sequence of str, optional
        Legend entries (default: the trials' names).
    title : str
    ship_length : float, optional
        Ship length L, m; if given, ship outlines to scale mark the heading along the
        first trial's track.
    """
    labels = (
        list(labels)
        if labels is not None
        else [t.name or f"trial {i + 1}" for i, t in enumerate(trials)]
    )
    fig, (track_ax, time_ax) = plt.subplots(1, 2, figsize=(12, 5.2), layout="constrained")
    styles = ["-", "--", ":", "-."]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (trial, label) in enumerate(zip(trials, labels, strict=True)):
        style, color = styles[i % len(styles)], colors[i % len(colors)]
        track_ax.plot(trial.y, trial.x, style, color=color, label=label)
        time_ax.plot(trial.t, np.degrees(trial.psi), style, color=color, label=f"ψ, {label}")
        time_ax.plot(
            trial.t,
            np.degrees(trial.delta),
            style,
            color=color,
            alpha=0.55,
            linewidth=1.0,
            label=f"δ, {label}",
        )
    if ship_length is not None and trials:
        for outline in _hull_outlines(trials[0], ship_length, count=9):
            track_ax.fill(
                outline[:, 0], outline[:, 1], facecolor="none", edgecolor="0.35", linewidth=0.8
            )
    track_ax.set(xlabel="y, east (m)", ylabel="x, north (m)", title="(a) Trajectory")
    track_ax.set_aspect("equal", adjustable="datalim")
    track_ax.grid(True, alpha=0.3)
    track_ax.legend(loc="best", fontsize="small")
    time_ax.set(
        xlabel="time (s)",
        ylabel="angle (deg)",
        title="(b) Heading ψ and rudder angle δ (model sign)",
    )
    time_ax.grid(True, alpha=0.3)
    time_ax.legend(loc="best", fontsize="small", ncol=2)
    if title:
        fig.suptitle(title)
    return fig


def save_figure(fig: Figure, path: str | Path) -> None:
    """Save a figure (format from the extension: .png, .svg, .pdf) atomically, then close it."""
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=130)
    finally:
        plt.close(fig)

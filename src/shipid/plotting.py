"""Figures of trials: the track with the ship's heading marked, and heading and rudder in time.

Plots follow the paper's figures: (a) the trajectory, (b) heading psi and rudder angle delta
against time, plus (c) heading differences when trials are compared.  Distances in metres,
angles in degrees.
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
    """Ship outlines as (y, x) columns at ``count`` evenly spaced samples, ``length`` m long."""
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
    """A figure of one trial, or of several trials of the same manoeuvre compared.

    Panels: (a) the track, x along the initial heading to the right and y to starboard
    downwards (a plan view), (b) heading psi (thick) and rudder angle delta (thin) against
    time and, when several trials are given, (c) each trial's heading minus the first's.

    Parameters
    ----------
    trials : sequence of Trial
        The first is the reference, drawn solid; the others dashed or dotted.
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
    compare = len(trials) > 1
    fig = plt.figure(figsize=(13, 6.5 if compare else 5.2), layout="constrained")
    grid = fig.add_gridspec(2 if compare else 1, 2)
    track_ax = fig.add_subplot(grid[:, 0])
    time_ax = fig.add_subplot(grid[0, 1])
    styles = ["-", "--", ":", "-."]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (trial, label) in enumerate(zip(trials, labels, strict=True)):
        style, color = styles[i % len(styles)], colors[i % len(colors)]
        track_ax.plot(trial.x, trial.y, style, color=color, label=label)
        time_ax.plot(trial.t, np.degrees(trial.psi), style, color=color, linewidth=2.0)
        time_ax.plot(trial.t, np.degrees(trial.delta), style, color=color, linewidth=0.9)
    if ship_length is not None and trials:
        for outline in _hull_outlines(trials[0], ship_length, count=9):
            track_ax.fill(
                outline[:, 1], outline[:, 0], facecolor="none", edgecolor="0.35", linewidth=0.8
            )
    track_ax.set(
        xlabel="x, along the initial heading (m)",
        ylabel="y, to starboard (m)",
        title="(a) Trajectory",
    )
    track_ax.set_aspect("equal", adjustable="datalim")
    track_ax.invert_yaxis()
    time_ax.set(
        xlabel="time (s)",
        ylabel="angle (deg)",
        title="(b) Heading ψ (thick) and rudder angle δ (thin, model sign)",
    )
    if compare:
        error_ax = fig.add_subplot(grid[1, 1], sharex=time_ax)
        for i, trial in enumerate(trials[1:], start=1):
            n = min(len(trial), len(trials[0]))
            error_ax.plot(
                trial.t[:n],
                np.degrees(trial.psi[:n] - trials[0].psi[:n]),
                styles[i % len(styles)],
                color=colors[i % len(colors)],
            )
        error_ax.set(
            xlabel="time (s)", ylabel="Δψ (deg)", title=f"(c) Heading difference from {labels[0]}"
        )
        error_ax.grid(True, alpha=0.3)
    for ax in (track_ax, time_ax):
        ax.grid(True, alpha=0.3)
    track_ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def save_figure(fig: Figure, path: str | Path, close: bool = True) -> None:
    """Save a figure (format from the extension: .png, .svg, .pdf) atomically.

    The figure is closed afterwards (also on failure) unless ``close`` is false.
    """
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=130)
    finally:
        if close:
            plt.close(fig)

"""Trial figures: north up, axes fitted to the tracks, every model visible, rudder starboard
positive."""

import numpy as np
import pytest

from shipid import Turning, ZigZag, simulate
from shipid.executor import Executor
from shipid.plotting import TrialFigure, save_figures, save_trial_figures, trial_figure


@pytest.fixture(scope="module")
def zigzags(mariner):
    manoeuvre = ZigZag(np.radians(20), np.radians(20), first="starboard")
    vector = mariner.coefficient_vector()
    return [
        simulate(mariner, manoeuvre, duration=200, coefficients=vector * scale)
        for scale in (1.0, 1.02, 1.0 + 1e-9)
    ]


def test_zigzag_comparison_north_up_fitted_every_model_distinct(mariner, zigzags):
    figure = trial_figure(zigzags, ["PMM (true)", "a", "b"], ship=mariner)
    track, _, rudder, heading_diff, position_diff = figure.axes
    assert "east" in track.get_xlabel() and "north" in track.get_ylabel()
    east = np.concatenate([t.y for t in zigzags])
    north = np.concatenate([t.x for t in zigzags])
    for limits, values in ((track.get_xlim(), east), (track.get_ylim(), north)):
        span = np.ptp(values)
        assert limits[0] <= values.min() and limits[1] >= values.max()
        assert limits[1] - limits[0] <= 1.15 * span  # fitted, not padded to a square
    styles = {(str(line.get_color()), str(line.get_linestyle())) for line in track.lines}
    assert len(styles) == 3
    widths = [line.get_linewidth() for line in track.lines]
    assert widths[0] == max(widths) and widths.count(widths[0]) == 1  # reference underneath
    assert len(heading_diff.lines) == len(position_diff.lines) == 2
    first_order = next(v for v in rudder.lines[0].get_ydata() if abs(v) > 1)
    assert first_order > 0  # first execute to starboard, drawn starboard positive
    assert "starboard positive" in rudder.get_title()


def test_turning_circle_is_drawn_to_scale(mariner):
    trial = simulate(mariner, Turning(np.radians(35), "starboard"), duration=400)
    figure = trial_figure([trial], ship=mariner)
    assert len(figure.axes) == 3  # track, heading, rudder
    track = figure.axes[0]
    assert track.get_aspect() == 1.0 and "to scale" in track.get_title()
    assert "(model sign)" in trial_figure([trial]).axes[2].get_title()  # without the ship


def test_save_figures_writes_each_format_and_returns_the_first(mariner, zigzags, tmp_path):
    figure = trial_figure(zigzags[:1], ["PMM (true)"], ship=mariner)
    first = save_figures(figure, tmp_path / "zigzag", ("png", "svg"))
    assert first == tmp_path / "zigzag.png"
    assert first.read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in (tmp_path / "zigzag.svg").read_bytes()[:1000]


def test_trial_figures_saved_in_parallel_come_back_in_order(mariner, zigzags, tmp_path):
    figures = [
        TrialFigure(zigzags[:k], [f"run {i}" for i in range(k)], f"{k} runs", mariner, stem)
        for k, stem in ((2, tmp_path / "b"), (1, tmp_path / "a"), (3, tmp_path / "c"))
    ]
    paths = save_trial_figures(figures, Executor(n_jobs=2))
    assert paths == [tmp_path / "b.png", tmp_path / "a.png", tmp_path / "c.png"]
    assert all(path.read_bytes().startswith(b"\x89PNG") for path in paths)

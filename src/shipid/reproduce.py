"""The main job: the seed paper's training data, simulated and written with figures and metrics.

Output layout under the chosen folder::

    trials/<manoeuvre>.csv      the four training trials (35 deg turn, 10/10, 15/15, 20/20)
    figures/<manoeuvre>.png     track and heading/rudder plots of each
    metrics.json                IMO metrics and criteria of each trial
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from shipid.files import staged_directory
from shipid.manoeuvres import paper_training_set
from shipid.metrics import trial_metrics
from shipid.plotting import save_figure, trial_figure
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.trial import Trial

TRAINING_DURATION = 300.0  # s, per manoeuvre, as in the paper
TRAINING_RATE = 2.0  # Hz


def reproduce(
    out: str | Path, force: bool = False, progress: Callable[[str], None] = lambda message: None
) -> Path:
    """Simulate the paper's training set and write trials, figures and metrics into ``out``.

    The folder is written in full or not at all; an existing one is replaced only if ``force``.
    """
    out = Path(out)
    with staged_directory(out, force) as stage:
        ship = load_ship("mariner")
        progress("simulating the four training manoeuvres")
        trials = simulate(
            ship, paper_training_set(), duration=TRAINING_DURATION, rate=TRAINING_RATE
        )
        assert isinstance(trials, list)
        (stage / "trials").mkdir()
        (stage / "figures").mkdir()
        summary = {}
        for trial in trials:
            progress(f"writing {trial.name}")
            _write_trial(stage, trial, ship.L, title=f"{ship.name}: {trial.name}")
            summary[trial.name] = trial_metrics(trial, ship.L)
        (stage / "metrics.json").write_text(json.dumps(summary, indent=2))
    return out


def _write_trial(folder: Path, trial: Trial, length: float, title: str) -> None:
    trial.to_csv(folder / "trials" / f"{trial.name}.csv")
    save_figure(
        trial_figure([trial], title=title, ship_length=length),
        folder / "figures" / f"{trial.name}.png",
    )

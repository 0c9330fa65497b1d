import json

import pytest

from shipid import InputError, Trial
from shipid import reproduce as reproduce_module
from shipid.reproduce import reproduce

TRAINING = [
    "turning_35_starboard",
    "zigzag_10_10_starboard",
    "zigzag_15_15_starboard",
    "zigzag_20_20_starboard",
]


def test_reproduce_writes_the_training_set(tmp_path):
    out = reproduce(tmp_path / "results")
    trials = [Trial.read_csv(out / "trials" / f"{name}.csv") for name in TRAINING]
    assert sum(len(t) for t in trials) == 2400  # the paper's 2400 samples
    assert all((out / "figures" / f"{name}.png").stat().st_size > 10_000 for name in TRAINING)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["zigzag_20_20_starboard"]["first_overshoot_deg"] > 0


def test_existing_folder_needs_force_and_failures_keep_it(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(InputError, match="use --force"):
        reproduce(out)

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(reproduce_module, "trial_metrics", broken)
    with pytest.raises(RuntimeError):
        reproduce(out, force=True)
    assert [p.name for p in tmp_path.iterdir()] == ["results"]
    assert (out / "keep.txt").read_text() == "mine"
    monkeypatch.undo()
    reproduce(out, force=True)
    assert not (out / "keep.txt").exists() and (out / "metrics.json").exists()

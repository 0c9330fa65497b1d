"""``shipid import``: one CSV per input, all or nothing, exit 2 and nothing written on bad input."""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

from shipid.cli import app
from shipid.trial import Trial
from support import (
    lacking_format,
    lacking_source,
    source_columns,
    write_format,
    write_source,
    zigzag,
)

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def said(result) -> str:
    """The command's output with line wrapping undone."""
    return " ".join(result.output.split())


def _sources(tmp_path):
    columns = source_columns(zigzag())
    first = write_source(tmp_path / "run1.txt", columns)
    second = write_source(tmp_path / "run2.txt", columns, blank_rows=(len(zigzag()),) * 3)
    return first, second, write_format(tmp_path / "lab.toml")


def test_import_writes_one_trial_per_input(tmp_path):
    first, second, fmt = _sources(tmp_path)
    out = tmp_path / "out"
    result = run("import", first, second, "--format", fmt, "--ship", "mariner", "--out", out)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["run1.csv", "run2.csv"]
    np.testing.assert_allclose(Trial.read(out / "run2.csv").data, zigzag().data, atol=1e-9)
    assert "run1: 800 samples, 199.8 s at 4 Hz, approach speed 7.72 m/s" in said(result)
    again = run("import", first, "--format", fmt, "--ship", "mariner", "--out", out)
    assert again.exit_code == 2 and "exists; use --force" in said(again)
    forced = run("import", first, "--format", fmt, "--ship", "mariner", "--out", out, "--force")
    assert forced.exit_code == 0 and [p.name for p in out.iterdir()] == ["run1.csv"]


def test_reconstruction_is_reported(tmp_path):
    columns = source_columns(zigzag())
    del columns["CMD"]
    path = write_source(tmp_path / "run1.txt", columns)
    fmt = write_format(
        tmp_path / "lab.toml",
        source={"columns": list(columns)},
        columns={"delta_c": None},
        units={"delta_c": None},
    )
    result = run("import", path, "--format", fmt, "--ship", "mariner", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "delta_c reconstructed from delta" in said(result)


def test_one_bad_input_writes_nothing(tmp_path):
    first, second, fmt = _sources(tmp_path)
    lines = second.read_text().splitlines()
    lines[20] += "\t1.0"
    second.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    result = run("import", first, second, "--format", fmt, "--ship", "mariner", "--out", out)
    assert result.exit_code == 2
    assert "run2.txt, line 21: 10 fields, expected 9" in said(result)
    assert "Traceback" not in result.output and not out.exists()


def test_bad_format_and_warning(tmp_path):
    first, _, _ = _sources(tmp_path)
    bad = write_format(tmp_path / "bad.toml", units={"psi": "grad"})
    result = run("import", first, "--format", bad, "--ship", "mariner", "--out", tmp_path / "out")
    assert result.exit_code == 2 and "unknown unit 'grad' for channel 'psi'" in said(result)
    assert not (tmp_path / "out").exists()
    earth = write_format(tmp_path / "earth.toml", frame={"velocities": "earth"})
    warned = run("import", first, "--format", earth, "--ship", "mariner", "--out", tmp_path / "out")
    assert warned.exit_code == 0 and "warning: " in warned.output and "[bold" not in warned.output
    assert "channels u, v are declared earth-fixed" in said(warned)


def test_estimated_channels_are_reported_and_bad_axes_write_nothing(tmp_path):
    path = write_source(tmp_path / "run1.txt", lacking_source(zigzag(), "uvr"))
    fmt = lacking_format(tmp_path / "lab.toml", "uvr")
    result = run("import", path, "--format", fmt, "--ship", "mariner", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "u, v, r estimated from x, y, psi (kinematic smoother)" in said(result)
    written = Trial.read(tmp_path / "out" / "run1.csv")
    np.testing.assert_allclose(written.v, zigzag().v, atol=1e-4)  # measured: RMS 1.5e-6 m/s
    bad = lacking_format(tmp_path / "bad.toml", "uvr", frame={"axes": "z-sideways"})
    refused = run("import", path, "--format", bad, "--ship", "mariner", "--out", tmp_path / "bad")
    assert refused.exit_code == 2 and "frame.axes must be one of z-down, z-up" in said(refused)
    assert "Traceback" not in refused.output and not (tmp_path / "bad").exists()

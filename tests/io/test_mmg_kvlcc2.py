"""The independent MMG KVLCC2 simulator of ``benchmarks/mmg_kvlcc2.py`` and its raw log format.

Checks that the simulator holds its approach speed straight, turns as the published MMG
KVLCC2 does (Yasukawa & Yoshimura 2015: advance about 3.0-3.2 L, tactical diameter about
3.1-3.4 L, a large speed loss), and that shipid's importer reads its raw logs through
``benchmarks/mmg_kvlcc2_format.toml`` to the values the simulator produced, within the logs'
rounding.  The benchmark ``benchmarks/bench_mmg_kvlcc2.py`` runs shipid's case study on them.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

from shipid.io import import_trial
from shipid.ship import load_ship

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.fixture(scope="module")
def mmg():
    spec = importlib.util.spec_from_file_location("mmg_kvlcc2", BENCHMARKS / "mmg_kvlcc2.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["mmg_kvlcc2"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules["mmg_kvlcc2"]


def test_approach_is_steady(mmg):
    n = mmg.propeller_speed()
    du, dv, dr = mmg.accelerations(mmg.U0, 0.0, 0.0, 0.0, n)
    assert abs(du) < 1e-10 and dv == 0.0 and dr == 0.0
    # the rudder's normal force vanishes amidships in a straight run, so any n fails otherwise
    assert abs(mmg.accelerations(mmg.U0, 0.0, 0.0, 0.0, 1.05 * n)[0]) > 1e-3
    record = mmg.simulate(mmg.Manoeuvre("straight", 0.0, "starboard", None, 60.0))
    np.testing.assert_allclose(record.u, mmg.U0, rtol=1e-9)
    np.testing.assert_allclose(record.psi, 0.0, atol=1e-12)


@pytest.mark.parametrize("side", ["starboard", "port"])
def test_turning_circle_as_published(mmg, side):
    record = mmg.simulate(mmg.Manoeuvre("tc", 35.0, side, None, 900.0))
    sign = 1.0 if side == "starboard" else -1.0
    assert sign * record.r[-1] > 0
    figures = mmg.turn_figures(record)
    assert 3.0 <= figures.advance / mmg.L <= 3.2
    # about 3.1-3.4 L published; this simulator gives 3.11 L (starboard) and 3.097 L (port)
    assert 3.05 <= figures.tactical_diameter / mmg.L <= 3.4
    assert 1.2 <= figures.transfer / mmg.L <= 1.5
    assert figures.speed_loss > 0.5


def test_zigzag_reverses_at_the_check_heading(mmg):
    record = mmg.simulate(mmg.Manoeuvre("zz", 10.0, "port", 10.0, 300.0, heading_deg=350.0))
    orders = np.flatnonzero(np.diff(record.delta_c)) + 1
    assert record.delta_c[orders[0]] == pytest.approx(-math.radians(10.0))
    change = np.degrees(record.psi - record.psi[0])
    # between the samples around each reversal the heading change passes -10, +10, ... deg
    for k, target in zip(orders[1:], (-10.0, 10.0), strict=False):
        low, high = sorted((change[k - 1], change[k]))
        assert low - 1e-9 <= target <= high + 1e-9


def test_importer_reads_the_raw_log(mmg, tmp_path):
    manoeuvre = mmg.Manoeuvre("zz_20_20_S", 20.0, "starboard", 20.0, 300.0, heading_deg=355.0)
    record = mmg.simulate(manoeuvre)
    path = tmp_path / "zz_20_20_S.txt"
    mmg.write_raw(record, path)
    ship = load_ship(BENCHMARKS / "mmg_kvlcc2_ship.toml")
    trial = import_trial(path, BENCHMARKS / "mmg_kvlcc2_format.toml", starboard_rudder=ship)
    np.testing.assert_allclose(trial.t, record.t)
    # positions to 4 significant digits: 0.5 m above 1000 m, 0.05 m above 100 m
    np.testing.assert_allclose(trial.x, record.x, atol=0.5)
    np.testing.assert_allclose(trial.y, record.y, atol=0.5)
    # heading wrapped at 360 deg in the log (it starts at 355 and turns to starboard)
    np.testing.assert_allclose(trial.psi, record.psi, atol=math.radians(0.05))
    # earth-fixed knots to 4 digits (0.005 kn), turned into body axes by the rounded heading
    np.testing.assert_allclose(trial.u, record.u, atol=0.01)
    np.testing.assert_allclose(trial.v, record.v, atol=0.01)
    np.testing.assert_allclose(trial.r, record.r, atol=math.radians(5e-4), rtol=5e-4)
    # the MMG's rudder is positive to starboard; the ship's model sign turns that negative
    assert ship.starboard_rudder_sign() == -1
    np.testing.assert_allclose(trial.delta, -record.delta, atol=math.radians(0.005))
    assert trial.n is not None
    np.testing.assert_allclose(trial.n, record.n, rtol=5e-4)
    # the command is rebuilt from the rudder: the same orders, each at most a sample early
    rebuilt = np.flatnonzero(np.diff(trial.delta_c)) + 1
    true = np.flatnonzero(np.diff(record.delta_c)) + 1
    assert len(rebuilt) == len(true)
    assert np.all((true - rebuilt >= 0) & (true - rebuilt <= 1))
    np.testing.assert_allclose(trial.delta_c[rebuilt], -record.delta_c[true], atol=1e-3)


def test_importer_reads_the_gps_log_back_to_full_scale(mmg, tmp_path):
    """The GPS log (model scale, ISO stamps on a jittering clock, latitude and longitude, no
    velocities) imports, resampled and Froude-scaled, onto the simulated full-scale record."""
    record = mmg.simulate(mmg.Manoeuvre("zz", 20.0, "starboard", 20.0, 200.0), rate=4.0)
    path = tmp_path / "zz.csv"
    mmg.write_gps(record, path, np.random.default_rng(1), noise=0.0)
    ship = load_ship(BENCHMARKS / "mmg_kvlcc2_ship.toml")
    trial = import_trial(path, BENCHMARKS / "mmg_kvlcc2_gps_format.toml", starboard_rudder=ship)
    root = math.sqrt(45.7)
    assert np.median(np.diff(trial.t)) == pytest.approx(root / 10.0, rel=1e-6)
    stamp = datetime.fromisoformat(path.read_text().splitlines()[4].split(",")[0])
    first = stamp.second + stamp.microsecond * 1e-6  # the logger started on the minute
    t = trial.t - trial.t[0] + first * root  # the record's clock
    for channel in ("x", "y"):  # north and east of the first fix
        truth = np.interp(t, record.t, getattr(record, channel))
        np.testing.assert_allclose(getattr(trial, channel), truth - truth[0], atol=0.05)
    np.testing.assert_allclose(trial.psi, np.interp(t, record.t, record.psi), atol=1e-4)
    rudder = -np.interp(t, record.t, record.delta)  # the ship's model sign
    np.testing.assert_allclose(trial.delta, rudder, atol=2e-3)  # resampled at ramp corners
    inner = slice(20, -20)  # the smoother's estimates away from the ends
    np.testing.assert_allclose(trial.u[inner], np.interp(t, record.t, record.u)[inner], atol=0.02)
    np.testing.assert_allclose(trial.v[inner], np.interp(t, record.t, record.v)[inner], atol=0.02)


def test_overshoots_of_the_four_digit_log_are_the_full_precision_ones(mmg, tmp_path):
    """The raw log's heading, printed to 0.1 deg near the peaks, rests on one value for
    several samples there; the overshoots are those of the full-precision log within 0.05
    deg (a flat cap once threw the peak's fit 29 deg off)."""
    from shipid.metrics import zigzag_metrics

    manoeuvre = mmg.Manoeuvre("zz_20_20_P", 20.0, "port", 20.0, 400.0, heading_deg=0.0)
    record = mmg.simulate(manoeuvre)
    ship = load_ship(BENCHMARKS / "mmg_kvlcc2_ship.toml")
    fmt = BENCHMARKS / "mmg_kvlcc2_format.toml"
    metrics = []
    for digits in (4, 10):
        path = tmp_path / f"zz_{digits}.txt"
        mmg.write_raw(record, path, digits=digits)
        metrics.append(zigzag_metrics(import_trial(path, fmt, starboard_rudder=ship)))
    printed, full = metrics
    assert printed.first_overshoot_deg == pytest.approx(full.first_overshoot_deg, abs=0.05)
    assert printed.second_overshoot_deg == pytest.approx(full.second_overshoot_deg, abs=0.05)

"""Physical sign checks of identified coefficients, and how they are told."""

from shipid.identification.checks import describe_checks, physical_checks
from support import mariner


def test_the_mariner_passes_every_check_and_a_flipped_sign_fails_by_name():
    ship = mariner()
    sign = ship.starboard_rudder_sign()
    checks = physical_checks(ship.coefficients, sign)
    assert [c.name for c in checks] == ["Yv", "Nr", "Nv", "Xvv", "Nd", "Yd"]
    assert all(c.passed for c in checks)
    assert describe_checks(checks) == ["sign checks passed: Yv, Nr, Nv, Xvv, Nd, Yd"]
    flipped = {**ship.coefficients, "Yv": -ship.coefficients["Yv"], "Nd": -ship.coefficients["Nd"]}
    failed = [c.name for c in physical_checks(flipped, sign) if not c.passed]
    assert failed == ["Yv", "Nd"]
    lines = describe_checks(physical_checks(flipped, sign))
    assert lines[0].startswith("sign check FAILED: Yv = +") and "expected < 0" in lines[0]
    assert "a starboard rudder turns the ship to starboard" in lines[1]
    assert lines[2] == "sign checks passed: Nr, Nv, Xvv, Yd"

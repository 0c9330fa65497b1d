"""Shared fixtures: the Mariner and its simulated reference manoeuvres."""

from __future__ import annotations

import pytest

from shipid import Ship, load_ship


@pytest.fixture(scope="session")
def mariner() -> Ship:
    return load_ship("mariner")


@pytest.fixture(scope="session")
def symmetric_mariner(mariner: Ship) -> Ship:
    """The Mariner without its asymmetry terms (Y0, Y0u, Y0uu, N0, N0u, N0uu set to zero)."""
    return mariner.with_coefficients(
        {name: 0.0 for name in ("Y0", "Y0u", "Y0uu", "N0", "N0u", "N0uu")}
    )

"""Shared fixtures (built by the cached functions of ``support.py``): the Mariner, its
variants, and a headless Chromium for the report."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

import support
from shipid import Ship


@pytest.fixture(scope="session")
def mariner() -> Ship:
    """The Mariner of ``ships/mariner.toml`` (the same object as :func:`support.mariner`)."""
    return support.mariner()


@pytest.fixture(scope="session")
def symmetric_mariner(mariner: Ship) -> Ship:
    """The Mariner without its asymmetry terms (Y0, Y0u, Y0uu, N0, N0u, N0uu set to zero)."""
    return mariner.with_coefficients(
        {name: 0.0 for name in ("Y0", "Y0u", "Y0uu", "N0", "N0u", "N0uu")}
    )


def _apt_get(*arguments: str) -> bool:
    """Run apt-get non-interactively; whether it succeeded."""
    environment = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    done = subprocess.run(
        ["apt-get", *arguments], capture_output=True, env=environment, timeout=900
    )
    return done.returncode == 0


@pytest.fixture(scope="session")
def chromium() -> str:
    """Path of Debian's headless Chromium, installed with apt-get when missing (only as root
    with a working apt; the package lists are updated if the first attempt fails); the test
    is skipped, saying why, when it cannot be had."""
    install = ("install", "-y", "-q", "chromium")
    can_install = os.geteuid() == 0 and shutil.which("apt-get") is not None
    if shutil.which("chromium") is None and can_install and not _apt_get(*install):
        _apt_get("update") and _apt_get(*install)
    found = shutil.which("chromium")
    if found is None:
        pytest.skip("chromium is missing and could not be installed (apt-get needs root)")
    return found

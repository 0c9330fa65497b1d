"""Reconstruction of the rudder command ``delta_c`` from the measured rudder angle.

Free-running trials often record only the actual rudder angle.  A helmsman's (or autopilot's)
orders show in it as *ramps* (the steering gear moving at its rate limit) between *plateaus*.
The command is taken piecewise constant: before the first ramp it is the neutral angle the
rudder held (which need not be zero), and at the start of each ramp it steps to the plateau that
ramp reaches (the measured one, e.g. 10.7 deg for a nominal 10).  The method uses only the
shape of the signal (rates relative to the largest one, tolerances from its noise), so it works
at model and full scale alike.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import uniform_filter1d

from shipid.errors import InputError

_SMOOTHING = 5  # samples in the moving average of the rudder rate
_CORE = 0.3  # a ramp's core: rate above this fraction of the largest rate
_NOISE_FACTOR = 6.0  # ... and above this many robust standard deviations of the rate
_GAP = 3  # same-sign cores separated by at most this many samples are one ramp


@dataclass(frozen=True)
class Ramp:
    """One rudder order: sample ``start`` where the ramp leaves ``before`` (rad) for ``after``."""

    start: int
    before: float
    after: float


def reconstruct_command(
    t: NDArray[np.float64],
    delta: NDArray[np.float64],
    min_step: float = math.radians(1.0),
    source: str = "trial",
) -> NDArray[np.float64]:
    """The piecewise-constant command ``delta_c`` (rad, shape (n,)) behind a measured rudder.

    Parameters
    ----------
    t, delta : arrays, shape (n,)
        Sample times (s, increasing) and the measured rudder angle (rad).
    min_step : float
        Smallest order, rad: ramps changing the rudder by less are treated as noise.
    source : str
        Names the trial in errors.

    Raises
    ------
    InputError
        When the rudder shows no order of at least ``min_step`` (no rudder activity).
    """
    ramps = find_ramps(t, delta, min_step)
    if not ramps:
        span = math.degrees(float(np.ptp(delta)))
        raise InputError(
            f"{source}: no rudder activity (no ramp of at least {math.degrees(min_step):g} deg "
            f"in 'delta', whose range is {span:.3g} deg), so delta_c cannot be reconstructed"
        )
    command = np.full(len(delta), ramps[0].before)
    for ramp in ramps:
        command[ramp.start :] = ramp.after
    return command


def find_ramps(t: NDArray[np.float64], delta: NDArray[np.float64], min_step: float) -> list[Ramp]:
    """The rudder orders in ``delta`` (rad) sampled at ``t`` (s), in time order."""
    rate = uniform_filter1d(np.gradient(delta, t), _SMOOTHING, mode="nearest")
    rate_sigma = _robust_sigma(rate)
    threshold = max(_CORE * float(np.max(np.abs(rate))), _NOISE_FACTOR * rate_sigma)
    cores = _cores(rate, threshold)
    quiet = np.abs(rate) <= max(0.05 * float(np.max(np.abs(rate))), 3.0 * rate_sigma)
    while cores:
        levels = _levels(delta, cores, quiet)
        steps = np.abs(np.diff(levels))
        weakest = int(np.argmin(steps))
        if steps[weakest] >= min_step:
            break
        cores.pop(weakest)
    if not cores:
        return []
    noise = _robust_sigma(np.diff(delta)) / math.sqrt(2.0)
    return [
        Ramp(
            _start(delta, first, before, max(4.0 * noise, 0.005 * abs(after - before))),
            before,
            after,
        )
        for (first, _), before, after in zip(cores, levels[:-1], levels[1:], strict=True)
    ]


def _robust_sigma(values: NDArray[np.float64]) -> float:
    """Standard deviation from the median absolute deviation (robust to ramps and outliers)."""
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def _cores(rate: NDArray[np.float64], threshold: float) -> list[tuple[int, int]]:
    """Runs [first, last] of samples whose rate exceeds ``threshold`` with one sign."""
    sign = np.where(np.abs(rate) > threshold, np.sign(rate), 0.0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0.0], sign, [0.0]])))
    runs = [(int(a), int(b) - 1) for a, b in itertools.pairwise(edges) if sign[a]]
    merged: list[tuple[int, int]] = []
    for first, last in runs:
        if merged and sign[first] == sign[merged[-1][0]] and first - merged[-1][1] <= _GAP:
            merged[-1] = (merged[-1][0], last)
        else:
            merged.append((first, last))
    return merged


def _levels(
    delta: NDArray[np.float64], cores: list[tuple[int, int]], quiet: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Median rudder angle of the plateau before each core and after the last, rad."""
    bounds = [0, *[b for core in cores for b in (core[0], core[1] + 1)], len(delta)]
    levels = []
    for lo, hi in zip(bounds[::2], bounds[1::2], strict=True):
        segment = delta[lo:hi][quiet[lo:hi]] if np.any(quiet[lo:hi]) else delta[lo:hi]
        levels.append(
            float(np.median(segment)) if segment.size else float(delta[min(lo, len(delta) - 1)])
        )
    return np.array(levels)


def _start(delta: NDArray[np.float64], first: int, before: float, tolerance: float) -> int:
    """The last sample still within ``tolerance`` of ``before`` before the rudder leaves it
    for the ramp whose core starts at ``first``: the smoothed rate may start the core a
    sample or two early (while the rudder still rests), or late."""
    i = first
    while i + 1 < len(delta) and abs(delta[i + 1] - before) <= tolerance:
        i += 1
    while i > 0 and abs(delta[i] - before) > tolerance:
        i -= 1
    return i

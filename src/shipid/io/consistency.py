"""Consistency checks of imported channels against each other (positions, heading, rates).

Measured files are easy to describe wrongly (earth-fixed velocities declared body-fixed, deg/s
declared rad/s).  These checks compare channels that must agree and report what does not:
a suspected frame mix-up is a :class:`TrialConsistencyWarning` (``warnings.warn``, which the
CLI prints); velocities that follow the track in neither frame (a wrong speed or course unit),
or a yaw rate off from dpsi/dt by the degree factor, are an :class:`InputError`.  With the
ship known, the straight approach before the first rudder order is checked too: its speed
against the ship's U0 (a wrong length unit or Froude factor) and its drift angle (a wrong
velocity frame, or swapped positions).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.metrics import execute_index
from shipid.plausibility import (
    MIN_TURN,
    frame_looks_wrong,
    frame_track_errors,
    heading_and_rate_integral,
    rate_ratio,
)
from shipid.trial import Trial
from shipid.validation import APPROACH_SPEED_TOLERANCE

YAW_MISMATCH = 0.25  # relative RMS difference of r and dpsi/dt that warrants a warning
TRACK_MISFIT = 0.25  # largest track error, in track lengths, of velocities in either frame
TRACK_WARN = 0.1  # ... beyond which, in the declared frame, the import warns
GROUND_MISFIT = 0.05  # the same for speed and course over ground, which no current offsets
# (measured: under 0.016 for the KVLCC2 and MMG trials; half the track for knots read as m/s,
# 0.07 for a zig-zag's course over ground in rad read as deg)
APPROACH_SPEED_RANGE = (0.5, 2.0)  # approach speed over U0 beyond which the trial is refused
MAX_APPROACH_DRIFT = math.radians(15)  # rad: mean drift angle of a plausible straight approach
MIN_APPROACH_SAMPLES = 5


class TrialConsistencyWarning(UserWarning):
    """Imported channels disagree with each other (e.g. the velocity frame looks wrong)."""


def check_approach(trial: Trial, U0: float, source: str) -> None:
    """Check the straight approach before the trial's first rudder order (at least
    :data:`MIN_APPROACH_SAMPLES` samples, else nothing is checked) against the ship.

    Its mean drift angle atan2(v, u) beyond :data:`MAX_APPROACH_DRIFT` (a straight run drifts
    a few degrees at most, in a current too) is an :class:`InputError`: the velocity frame,
    the heading or the positions' mapping is wrong.  Its mean speed U against the ship's
    ``U0`` (m/s): a ratio outside :data:`APPROACH_SPEED_RANGE` is an :class:`InputError` (a
    length or speed unit, or the Froude factor, is wrong); off by more than
    :data:`APPROACH_SPEED_TOLERANCE`, a :class:`TrialConsistencyWarning` (trials may be run at
    other speeds; a Froude factor off by a factor k scales the speeds by sqrt(k)).
    """
    k = execute_index(trial)
    if k < MIN_APPROACH_SAMPLES:
        return
    u, v = float(np.mean(trial.u[:k])), float(np.mean(trial.v[:k]))
    drift = math.atan2(v, u)
    duration = float(trial.t[k] - trial.t[0])
    if abs(drift) > MAX_APPROACH_DRIFT:
        raise InputError(
            f"{source}: the approach (the {duration:.3g} s before the first rudder order) "
            f"drifts at {math.degrees(drift):.3g} deg (mean u {u:.3g}, v {v:.3g} m/s), a "
            f"straight run at most a few: check [frame] velocities, the heading's unit and "
            "zero, and the positions' columns (x, y or lat, lon swapped?)"
        )
    ratio = float(np.mean(trial.U[:k])) / U0
    told = (
        f"{source}: the approach speed is {ratio * U0:.4g} m/s, {ratio:.3g} times the ship's "
        f"U0 of {U0:.4g} m/s"
    )
    low, high = APPROACH_SPEED_RANGE
    if not low <= ratio <= high:
        raise InputError(
            f"{told}: check the units of the positions and velocities and [scale] "
            "froude_factor (model tests must be scaled to the ship file's full scale)"
        )
    if abs(ratio - 1.0) > APPROACH_SPEED_TOLERANCE:
        warnings.warn(
            f"{told}: if the trial was not run at another speed (or in a current, over "
            "ground), check [scale] "
            "froude_factor (off by a factor k, it scales the speeds by sqrt(k)) and the units",
            TrialConsistencyWarning,
            stacklevel=3,
        )


def check_velocity_frame(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    psi: NDArray[np.float64],
    u: NDArray[np.float64],
    v: NDArray[np.float64],
    declared: str,
    source: str,
) -> None:
    """Warn when velocities u, v (m/s, as read) fit the track better in the other frame
    (:func:`shipid.plausibility.frame_looks_wrong`), or else miss it by more than
    :data:`TRACK_WARN` of its length; refuse them when they miss it by more
    than :data:`TRACK_MISFIT` of its length in both frames, or, over ground, by more than
    :data:`GROUND_MISFIT` as the north and east velocities they are.

    ``declared`` is ``"body"``, ``"earth"`` or ``"ground"`` (north and east velocities from
    sog, cog); t (s), x, y (m), psi (rad), shape (n,).
    """
    errors, length = frame_track_errors(t, x, y, psi, u, v)
    if declared == "ground":
        if errors["earth"] > GROUND_MISFIT * length:
            raise InputError(_misfit(source, "sog, cog", errors["earth"], length))
        return
    other = "earth" if declared == "body" else "body"
    if min(errors.values()) > TRACK_MISFIT * length:
        raise InputError(_misfit(source, "u, v", errors[declared], length))
    if frame_looks_wrong(errors, length, declared) and errors[declared] > TRACK_WARN * length:
        raise InputError(
            f"{source}: channels u, v are declared {declared}-fixed, but integrated as "
            f"{other}-fixed they reproduce x, y (within {errors[other]:.3g} m) and as declared "
            f"miss them by {errors[declared]:.3g} m over {length:.3g} m: set [frame] "
            f'velocities = "{other}"'
        )
    if frame_looks_wrong(errors, length, declared):
        warnings.warn(
            f"{source}: channels u, v are declared {declared}-fixed, but integrated as "
            f"{other}-fixed they reproduce x, y much better (largest track error "
            f"{errors[other]:.3g} m against {errors[declared]:.3g} m over {length:.3g} m); "
            "check [frame] velocities",
            TrialConsistencyWarning,
            stacklevel=3,
        )
    elif errors[declared] > TRACK_WARN * length:
        duration = float(t[-1] - t[0])
        warnings.warn(
            f"{source}: channels u, v integrate to a track up to {errors[declared]:.3g} m from "
            f"x, y over its {length:.3g} m ({100 * errors[declared] / length:.0f} %): a current of "
            f"about {errors[declared] / duration:.2g} m/s, or the positions' columns or units "
            "(x, y swapped?) or the heading are wrong",
            TrialConsistencyWarning,
            stacklevel=3,
        )


def _misfit(source: str, channels: str, error: float, length: float) -> str:
    return (
        f"{source}: channels {channels} integrate to a track up to {error:.3g} m from x, y "
        f"over its {length:.3g} m: check the units of {channels} and of the heading"
    )


def check_yaw_rate(
    t: NDArray[np.float64], psi: NDArray[np.float64], r: NDArray[np.float64], source: str
) -> None:
    """Reject r (rad/s) that is dpsi/dt off by the degree factor, naming the format keys to
    check; warn when they disagree by more than :data:`YAW_MISMATCH` (relative RMS of the
    integral of r against the heading change, as in :mod:`shipid.plausibility`).

    t (s), psi (rad), r (rad/s), shape (n,).
    """
    change, integral = heading_and_rate_integral(t, psi, r)
    if max(np.max(np.abs(change)), np.max(np.abs(integral))) < MIN_TURN:
        return  # too little turning to compare
    ratio = 1.0 / rate_ratio(change, integral)  # r over dpsi/dt
    misfit = float(np.linalg.norm(integral - change)) / max(float(np.linalg.norm(change)), 1e-300)
    for factor, hint in (
        (180 / math.pi, "deg/s declared rad/s, or psi in rad declared deg"),
        (math.pi / 180, "rad/s declared deg/s, or psi in deg declared rad"),
    ):
        if abs(ratio / factor - 1.0) < 0.2:
            raise InputError(
                f"{source}: channel 'r' is {ratio:.3g} times dpsi/dt of channel 'psi' "
                f"({hint}?); check [units] r and psi"
            )
    if misfit > YAW_MISMATCH:
        warnings.warn(
            f"{source}: channel 'r' disagrees with dpsi/dt of channel 'psi' (ratio "
            f"{ratio:.3g}, relative misfit {misfit:.2g})",
            TrialConsistencyWarning,
            stacklevel=3,
        )

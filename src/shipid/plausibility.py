"""One plausibility check of a trial's angle channels: degrees where radians belong, and worse.

Criteria (they hold for any ship, model to full scale):

* **Heading against yaw rate.**  psi' = r exactly in the 3-DOF model, so the unwrapped heading
  change ``D(t) = psi(t) - psi(0)`` must match the integral of r, ``P(t)`` (trapezoidal).  When
  either reaches :data:`MIN_TURN` (5.7 deg), the least-squares ratio ``k = <D, P> / <P, P>``
  must lie in [1/2, 2].  ``k`` near 180/pi (57.3) means psi is in degrees; near pi/180 that r
  is in deg/s; anything else outside [1/2, 2] with both channels turning that psi and r
  disagree.  Wrapped headings (in [-pi, pi] or [0, 2 pi)) are legitimate: psi is unwrapped
  first.
* **Heading jumps.**  One sample's heading step may not differ from ``r dt`` by more than
  :data:`MAX_JUMP` (20 deg) after unwrapping.
* **Rudder.**  |delta| and |delta_c| stay below pi/2 (no rudder turns beyond 90 deg) when the
  ship is unknown, and below max(45 deg, the ship's limit + 5 deg) when it is known; beyond
  2 pi the column is certainly in degrees.
* **Rudder against its command.**  The rudder follows its command through the steering gear
  and lags it only while it moves: where the rudder is steady (turning slower than
  :data:`STEADY_RUDDER_RATE`, 0.5 deg/s, for :data:`STEADY_SPAN` either side), it must be
  within :data:`COMMAND_GAP` (2 deg) of
  ``delta_c``.  When it is not on more than half of at least :data:`MIN_STEADY` such samples,
  the command does not describe this rudder (an empty or zeroed command channel, or one of
  the other sign).
* **Velocity frame.**  u, v are body-fixed: rotated by psi and integrated they must follow the
  track x, y.  When integrated as they are (earth-fixed) they reproduce it :data:`MUCH_BETTER`
  times better and the body-fixed reading misses by more than :data:`MATTERS` of the track
  length, the columns hold earth-fixed velocities.
* **Turn against rudder.**  With the ship length and its starboard rudder sign known, every
  rudder order of at least :data:`MIN_ORDER` (4 deg) must change the yaw rate towards its
  side: the rate one ship-length time L/U after the rudder has (nearly) reached the new
  order, compared with the rate just before the order (the rudder's moment acts at once, so
  this holds for course-unstable ships too).  When more orders turn the ship the other way
  than its own, the rudder's sign or the axes are reversed.  A trial whose rudder never moves
  (less than :data:`STILL_RUDDER`) while the ship turns at r' above :data:`RUDDERLESS_R_PRIME`
  or its yaw rate swings to both sides has lost its rudder channel: a ship does that only
  with its rudder.
* **Yaw rate.**  With the ship length known, the nondimensional rate r' = |r| L / U stays
  below :data:`MAX_R_PRIME` (3: a turning radius of L/3; ships turn with radii above L/2), U
  floored at a tenth of the trial's median speed.

Every refusal is an :class:`~shipid.errors.InputError` naming the source, the column and the
evidence.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import maximum_filter1d

from shipid.errors import InputError

MIN_TURN = 0.1
"""rad: heading change (or integral of r) from which the heading and yaw rate are compared."""
RATIO_RANGE = (0.5, 2.0)
"""Accepted range of the ratio of the heading change to the integral of r."""
MAX_JUMP = math.radians(20)
"""rad: largest heading step beyond ``r dt`` between two samples."""
MAX_R_PRIME = 3.0
"""Largest plausible nondimensional yaw rate r' = |r| L / U."""
UNKNOWN_SHIP_RUDDER = math.pi / 2
"""rad: rudder bound when the ship is not known."""
SHIP_RUDDER_FLOOR = math.radians(45)
"""rad: the rudder bound with a ship is max(this, its limit + :data:`SHIP_RUDDER_MARGIN`)."""
SHIP_RUDDER_MARGIN = math.radians(5)

STEADY_RUDDER_RATE = math.radians(0.5)
"""rad/s: a rudder turning slower than this is steady, no longer lagging its command ..."""
STEADY_SPAN = 1.0
"""s: ... for this long either side of a sample (a rudder reversed mid-ramp stops for an
instant, still far from its new order)."""
COMMAND_GAP = math.radians(2)
"""... and must then be within this of it (rad)."""
MIN_STEADY = 10
"""Steady samples needed to judge the command."""

MIN_ORDER = math.radians(4)
"""rad: a command step judged by the turn-against-rudder check."""
REACHED = 0.2
"""The rudder has reached an order when within this share of the step from it."""
STILL_RUDDER = math.radians(0.5)
"""rad: a rudder whose range stays below this never moved ..."""
RUDDERLESS_R_PRIME = 0.3
"""... and the ship cannot turn at this r' (a radius of 3.3 L) without it, ..."""
RUDDERLESS_SWING = 0.05
"""... nor swing to both sides beyond this r' (2nd and 98th percentiles): a hull has no yaw
restoring moment, so a yaw rate reverses only under rudder."""

_SPEED_WHY = (
    "no ship sails so fast (a unit of u, v, or of the x, y and t they were estimated from, is "
    "wrong)"
)
MAGNITUDES: dict[str, tuple[float, str, str]] = {
    "t": (1e9, "s", "over 30 years (is its unit s?)"),
    "x": (1e8, "m", "beyond the Earth (is its unit m?)"),
    "y": (1e8, "m", "beyond the Earth (is its unit m?)"),
    "u": (100.0, "m/s", _SPEED_WHY),
    "v": (100.0, "m/s", _SPEED_WHY),
    "U": (100.0, "m/s", _SPEED_WHY),
    "r": (10.0, "rad/s", "no ship turns so fast (is its unit rad/s?)"),
}
"""Bound, unit and what is wrong beyond it, per trial column (the channels' garbage, or a
unit off by far more than the other checks look for); angles are bounded by their own checks."""
SPEED_TOLERANCE = 0.01
"""Relative difference allowed between the column U and sqrt(u^2 + v^2) (with 1 mm/s: files
printing their speeds to three digits, resampling)."""
TRACK_MISS = 0.25
"""u, v integrated in both frames miss the track x, y by more than this share of its length ...
"""
TRACK_MISS_EXTENT = 0.25
"""... or, once a constant current is allowed for (:func:`_miss_beyond_a_current`), by more
than this share of its extent (the farthest point from its start; a turning circle's path is
long, its extent not): a unit of u, v, x, y or t, or the heading, is wrong (the KVLCC2
records miss by 1.5 % of their length, 5.5 % of their extent before the allowance)."""

MUCH_BETTER = 3.0
"""The other velocity frame fits the track this many times better ..."""
MATTERS = 0.01
"""... and the declared one misses by this fraction of the track length: the frame is wrong."""

_DEG = 180 / math.pi
_T, _X, _Y, _PSI, _VU, _VV, _R, _DELTA, _DELTA_C, _U = range(10)  # shipid.trial.COLUMNS
Gaps = dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
COLUMN_INDEX = {"t": _T, "x": _X, "y": _Y, "u": _VU, "v": _VV, "r": _R, "U": _U}


def check_angle_channels(
    data: NDArray[np.float64],
    source: str,
    length: float | None = None,
    rudder_limit: float | None = None,
    starboard_sign: float | None = None,
) -> None:
    """Refuse trial data (shape (n, 10), the trial columns) whose angles are implausible.

    Parameters
    ----------
    data : ndarray, shape (n, 10)
        Finite values, time strictly increasing (checked before).
    source : str
        Names the trial in messages.
    length : float, optional
        Ship length L, m: enables the r' check.
    rudder_limit : float, optional
        The ship's rudder limit, rad: tightens the rudder bound (see the module docstring).
    starboard_sign : float, optional
        The sign (+1 or -1) of the rudder angle that turns the ship to starboard: with
        ``length``, enables the turn-against-rudder check.

    Raises
    ------
    InputError
        Naming the column and the evidence, e.g. "column 'psi' looks like degrees".
    """
    _check_speed_column(data, source)
    _check_rudder(data, source, rudder_limit)
    _check_rudder_follows_command(data, source)
    _check_heading(data, source)
    gaps = _frame_gaps(*(data[:, j] for j in (_T, _X, _Y, _PSI, _VU, _VV)))
    _check_velocity_frame(data, source, gaps)
    if length is not None:
        _check_yaw_rate(data, source, length)
        _check_rudderless_turn(data, source, length)
        if starboard_sign is not None:
            _check_turn_follows_rudder(data, source, length, starboard_sign)
    _check_velocities_follow_track(data, source, gaps)


def _check_rudder(data: NDArray[np.float64], source: str, rudder_limit: float | None) -> None:
    if rudder_limit is None:
        bound, why = UNKNOWN_SHIP_RUDDER, "no rudder turns beyond 90 deg"
    else:
        bound = max(SHIP_RUDDER_FLOOR, rudder_limit + SHIP_RUDDER_MARGIN)
        why = f"the ship's rudder limit is {math.degrees(rudder_limit):.3g} deg"
    for column, j in (("delta", _DELTA), ("delta_c", _DELTA_C)):
        largest = float(np.max(np.abs(data[:, j])))
        if largest > bound:
            verdict = "it looks like degrees" + (" (beyond 2 pi)" if largest > 2 * math.pi else "")
            raise InputError(
                f"{source}: column {column!r} reaches {largest:.4g} rad ({largest * _DEG:.4g} "
                f"deg), beyond {bound * _DEG:.3g} deg ({why}): {verdict}, but trials carry "
                "radians"
            )


def _check_rudder_follows_command(data: NDArray[np.float64], source: str) -> None:
    if len(data) < 2:
        return
    rate = np.abs(np.gradient(data[:, _DELTA], data[:, _T]))
    span = max(3, 2 * round(STEADY_SPAN / float(np.median(np.diff(data[:, _T])))) + 1)
    steady = maximum_filter1d(rate, span, mode="nearest") < STEADY_RUDDER_RATE
    if steady.sum() < MIN_STEADY:
        return
    gap = np.abs(data[steady, _DELTA] - data[steady, _DELTA_C])
    share = float(np.mean(gap > COMMAND_GAP))
    if share > 0.5:
        raise InputError(
            f"{source}: column 'delta' is more than {math.degrees(COMMAND_GAP):g} deg from "
            f"'delta_c' on {100 * share:.0f} % of the samples where the rudder is steady "
            f"(median {math.degrees(float(np.median(gap))):.3g} deg): the command does not "
            "describe this rudder (an empty or zeroed command channel, or one of the other sign?); "
            "give the measured command, or import without delta_c to have it reconstructed "
            "from the rudder (shipid import)"
        )


def _check_rudderless_turn(data: NDArray[np.float64], source: str, length: float) -> None:
    speed = float(np.median(np.abs(data[:, _U])))
    span = float(np.ptp(data[:, _DELTA]))
    if speed <= 0 or span >= STILL_RUDDER:
        return
    low, high = np.percentile(data[:, _R] * length / speed, [2, 98])
    turns = max(-low, high) > RUDDERLESS_R_PRIME
    swings = min(-low, high) > RUDDERLESS_SWING
    if turns or swings:
        motion = f"turns at r' = {max(-low, high):.2g}" if turns else "swings to both sides"
        raise InputError(
            f"{source}: column 'delta' never moves (range {math.degrees(span):.2g} deg) while "
            f"the ship {motion} (r' from {low:.2g} to {high:.2g}): a ship does that only with "
            "its rudder; is the rudder channel empty or zeroed, or does the record start after "
            "its rudder order?"
        )


def _check_turn_follows_rudder(
    data: NDArray[np.float64], source: str, length: float, starboard_sign: float
) -> None:
    speed = float(np.median(np.abs(data[:, _U])))
    if speed <= 0:
        return
    judged = [
        starboard_sign * order * change
        for order, change in (_yaw_change(data, *o, length / speed) for o in _orders(data))
        if change is not None
    ]
    wrong = sum(1 for product in judged if product < 0)
    side = "positive" if starboard_sign > 0 else "negative"
    if judged and wrong > len(judged) - wrong:
        raise InputError(
            f"{source}: the ship turns away from its rudder: after {wrong} of {len(judged)} "
            "rudder orders the yaw rate changes towards the side opposite the order (with the "
            f"ship's starboard_sign {starboard_sign:+g}, a {side} delta orders starboard); "
            "the rudder's sign is reversed ([rudder] sign of the format, or the trial's delta "
            "and delta_c), or "
            "the axes are z-up (y, psi and r positive to port)"
        )


def _orders(data: NDArray[np.float64]) -> list[tuple[int, int, float]]:
    """(first sample of each order of at least :data:`MIN_ORDER`, first sample of the next
    order or the end, the step, rad).  A record that starts on its first order, the rudder
    still away from it (a simulated manoeuvre), has that order at sample 0."""
    command, delta = data[:, _DELTA_C], data[:, _DELTA]
    starts = np.flatnonzero(np.abs(np.diff(command)) >= MIN_ORDER) + 1
    steps = list(np.diff(command)[starts - 1])
    if abs(command[0] - delta[0]) >= MIN_ORDER:
        starts, steps = np.concatenate([[0], starts]), [command[0] - delta[0], *steps]
    ends = [*starts[1:], len(command)][: len(starts)]
    return [(int(i), int(j), float(d)) for i, j, d in zip(starts, ends, steps, strict=True)]


def _yaw_change(
    data: NDArray[np.float64], start: int, end: int, step: float, ship_time: float
) -> tuple[float, float | None]:
    """``step`` and the yaw rate change (rad/s) from just before sample ``start`` to
    ``ship_time`` (L/U, s) after the rudder reached the new order; None when the next order
    (sample ``end``) comes first."""
    t, r, delta, command = data[:, _T], data[:, _R], data[:, _DELTA], data[:, _DELTA_C]
    near = np.flatnonzero(np.abs(delta[start:end] - command[start]) <= REACHED * abs(step))
    if not near.size:
        return step, None
    after = int(np.searchsorted(t, t[start + near[0]] + ship_time))
    if after >= end:
        return step, None
    return step, float(r[after] - r[max(start - 1, 0)])


def frame_track_errors(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    psi: NDArray[np.float64],
    u: NDArray[np.float64],
    v: NDArray[np.float64],
) -> tuple[dict[str, float], float]:
    """Largest distance (m) between the track x, y (m) and u, v (m/s) integrated
    (trapezoidal) as ``"earth"``-fixed and as ``"body"``-fixed velocities (rotated by psi,
    rad), and the track's length (m); all arrays shape (n,)."""
    return _largest(_frame_gaps(t, x, y, psi, u, v)), _path_length(x, y)


def _frame_gaps(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    psi: NDArray[np.float64],
    u: NDArray[np.float64],
    v: NDArray[np.float64],
) -> Gaps:
    """:func:`_track_gap` of u, v integrated as ``"earth"``-fixed and as ``"body"``-fixed
    velocities (rotated by psi), per frame."""
    cos, sin = np.cos(psi), np.sin(psi)
    return {
        "earth": _track_gap(t, x, y, u, v),
        "body": _track_gap(t, x, y, u * cos - v * sin, u * sin + v * cos),
    }


def _path_length(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    """Length (m) of the track x, y (m)."""
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def _largest(gaps: Gaps) -> dict[str, float]:
    """The largest distance (m) of each frame's gap."""
    return {frame: float(np.max(np.hypot(*gap))) for frame, gap in gaps.items()}


def _track_gap(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    x_dot: NDArray[np.float64],
    y_dot: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The trapezoidal integral of the rates (m/s) from the first position, minus the track
    x, y (m), at every sample: the x and y gaps, shape (n,) each."""
    dt = np.diff(t)
    x_int = x[0] + np.concatenate([[0.0], np.cumsum(0.5 * (x_dot[1:] + x_dot[:-1]) * dt)])
    y_int = y[0] + np.concatenate([[0.0], np.cumsum(0.5 * (y_dot[1:] + y_dot[:-1]) * dt)])
    return x_int - x, y_int - y


def frame_looks_wrong(errors: dict[str, float], length: float, declared: str) -> bool:
    """Whether the ``declared`` velocity frame misses the track by more than :data:`MATTERS`
    of its ``length`` and the other frame fits it :data:`MUCH_BETTER` times better."""
    other = "earth" if declared == "body" else "body"
    return errors[declared] > MUCH_BETTER * errors[other] and errors[declared] > MATTERS * length


def _check_speed_column(data: NDArray[np.float64], source: str) -> None:
    """Every column within its :data:`MAGNITUDES` bound, and U = sqrt(u^2 + v^2)."""
    for column, (bound, unit, why) in MAGNITUDES.items():
        j = COLUMN_INDEX[column]
        row = int(np.argmax(np.abs(data[:, j])))
        if abs(data[row, j]) > bound:
            raise InputError(
                f"{source}: column {column!r} is {data[row, j]:.4g} {unit} at row {row}, beyond "
                f"{bound:g} {unit}: {why}"
            )
    speed = np.hypot(data[:, _VU], data[:, _VV])
    gap = np.abs(data[:, _U] - speed)
    row = int(np.argmax(gap - SPEED_TOLERANCE * speed))  # the worst beyond its tolerance
    if gap[row] > SPEED_TOLERANCE * speed[row] + 1e-3:
        raise InputError(
            f"{source}: column 'U' is {data[row, _U]:.6g} m/s at row {row}, but sqrt(u^2 + v^2) "
            f"is {speed[row]:.6g} m/s: U must be the speed of u and v"
        )


def _check_velocities_follow_track(data: NDArray[np.float64], source: str, gaps: Gaps) -> None:
    t, x, y = data[:, _T], data[:, _X], data[:, _Y]
    errors, length = _largest(gaps), _path_length(x, y)
    extent = float(np.max(np.hypot(x - x[0], y - y[0])))
    steady_current = min(_miss_beyond_a_current(t, gap) for gap in gaps.values())
    miss = min(errors.values())
    if length > 0 and (miss > TRACK_MISS * length or steady_current > TRACK_MISS_EXTENT * extent):
        raise InputError(
            f"{source}: columns 'u', 'v' integrate to a track up to {errors['body']:.3g} m from "
            f"x, y, whose length is {length:.3g} m and extent {extent:.3g} m (rotated by psi; "
            f"{errors['earth']:.3g} m as they are): "
            "a unit of u, v (m/s), x, y (m) or t (s), or the heading psi, is wrong (or a strong "
            "current sets positions over ground apart from velocities through the water)"
        )


def _miss_beyond_a_current(
    t: NDArray[np.float64], gap: tuple[NDArray[np.float64], NDArray[np.float64]]
) -> float:
    """Largest distance (m) of a track's ``gap`` (:func:`_track_gap`, at times ``t``) once a
    constant drift (a current: the best straight line in t through each gap) is taken out."""
    design = np.column_stack([np.ones_like(t), t - t[0]])
    left = [part - design @ np.linalg.lstsq(design, part, rcond=None)[0] for part in gap]
    return float(np.max(np.hypot(*left)))


def _check_velocity_frame(data: NDArray[np.float64], source: str, gaps: Gaps) -> None:
    x, y = data[:, _X], data[:, _Y]
    errors, length = _largest(gaps), _path_length(x, y)
    if frame_looks_wrong(errors, length, "body"):
        raise InputError(
            f"{source}: columns 'u', 'v' look earth-fixed: integrated as they are they follow "
            f"x, y within {errors['earth']:.3g} m, rotated from body axes within "
            f"{errors['body']:.3g} m, over a {length:.3g} m track; trials carry body-fixed u "
            "(forward) and v (to starboard), m/s (if imported as earth-fixed, they may have been "
            "body-fixed already)"
        )


def heading_and_rate_integral(
    t: NDArray[np.float64], psi: NDArray[np.float64], r: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The unwrapped heading change since the first sample, ``D``, and the trapezoidal
    integral of r, ``P``, at every later sample: shape (n - 1,) each, rad (t in s, psi in rad,
    r in rad/s, shape (n,))."""
    steps, turned = _steps(t, psi, r)
    return np.cumsum(steps), np.cumsum(turned)


def _steps(
    t: NDArray[np.float64], psi: NDArray[np.float64], r: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each sample's unwrapped heading step and its trapezoidal ``r dt``, rad, shape (n - 1,)."""
    return np.diff(np.unwrap(psi)), 0.5 * (r[1:] + r[:-1]) * np.diff(t)


def rate_ratio(change: NDArray[np.float64], integral: NDArray[np.float64]) -> float:
    """Least-squares ratio ``k = <D, P> / <P, P>`` of the heading change to the integral of r
    (1 when they agree; inf when r never turns)."""
    power = float(integral @ integral)
    return float(change @ integral) / power if power > 0 else math.inf


def _check_heading(data: NDArray[np.float64], source: str) -> None:
    t, psi, r = data[:, _T], data[:, _PSI], data[:, _R]
    steps, turned = _steps(t, psi, r)
    change, integral = np.cumsum(steps), np.cumsum(turned)
    largest_change, largest_integral = np.max(np.abs(change)), np.max(np.abs(integral))
    turning = max(largest_change, largest_integral) >= MIN_TURN  # else too little to compare
    ratio = rate_ratio(change, integral)
    low, high = RATIO_RANGE if turning else (-math.inf, math.inf)
    evidence = (
        f"largest heading change {largest_change:.4g}, largest integral of r "
        f"{largest_integral:.4g}, in the file's units"
    )
    if turning and low * _DEG <= ratio <= high * _DEG:
        raise InputError(
            f"{source}: column 'psi' looks like degrees: dpsi/dt is {ratio:.3g} x r "
            f"({evidence}); trials carry radians"
        )
    if turning and low / _DEG <= ratio <= high / _DEG:
        raise InputError(
            f"{source}: column 'r' looks like deg/s: r is {1 / ratio:.3g} x dpsi/dt "
            f"({evidence}); trials carry rad/s"
        )
    misfit = np.abs(steps - turned)
    if misfit.size and misfit.max() > MAX_JUMP:
        row = int(np.argmax(misfit)) + 1
        raise InputError(
            f"{source}: column 'psi' jumps by {math.degrees(steps[row - 1]):.4g} deg at row "
            f"{row} while r dt gives {math.degrees(turned[row - 1]):.4g} deg: psi, r or t is "
            "in another unit than declared (a heading wrapped at 2 pi read as degrees, time in "
            "ms read as s, say), or samples are missing there"
        )
    if not low <= ratio <= high:  # either channel turns (``turning``), the other not alike
        raise InputError(
            f"{source}: columns 'psi' and 'r' disagree: dpsi/dt is {ratio:.3g} x r "
            f"({evidence}); dpsi/dt must equal r"
        )


def _check_yaw_rate(data: NDArray[np.float64], source: str, length: float) -> None:
    speed = np.abs(data[:, _U])
    typical = float(np.median(speed))
    if typical <= 0:
        return  # a ship at rest: r' is not defined
    r_prime = np.abs(data[:, _R]) * length / np.maximum(speed, 0.1 * typical)
    row = int(np.argmax(r_prime))
    if r_prime[row] > MAX_R_PRIME:
        raise InputError(
            f"{source}: column 'r' reaches {data[row, _R]:.4g} rad/s at row {row}, "
            f"r' = |r| L / U = {r_prime[row]:.3g} > {MAX_R_PRIME:g} (a turning radius under "
            "L/3): r looks like deg/s (trials carry rad/s), or U is too low for this ship "
            "(a speed unit, or a model test not Froude-scaled to the ship's length)"
        )

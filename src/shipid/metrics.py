"""IMO manoeuvring metrics and criteria (IMO Resolution MSC.137(76), explained in MSC/Circ.1053).

All distances are measured from the position at the first rudder execute, in the frame of the
heading at that moment (the approach course): *advance* along it, *transfer* across it,
positive towards the side of the turn.  The execute is the first sample whose commanded rudder
``delta_c`` is an order: more than 0.25 deg away from the resting rudder (the angle at the
start of the record if within 2 deg of amidships: a measured neutral helm is not an order).  Heading
changes are measured from the heading at the execute and crossings are interpolated linearly
between samples.  Angles are radians inside; the
dataclasses below report degrees and metres (the names say which).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import cumulative_trapezoid

from shipid.errors import InputError
from shipid.noise import noise_sigma
from shipid.plausibility import check_angle_channels
from shipid.trial import Trial

Kind = Literal["turning", "zigzag"]
KINDS: tuple[str, ...] = ("turning", "zigzag")
_ORDER_TOLERANCE = math.radians(0.25)  # rad: a command this far from the resting rudder is an order
_NEUTRAL_OFFSET = math.radians(2.0)  # rad: largest initial rudder angle taken as a neutral helm
_NOMINAL_TOLERANCE = 1.5  # deg: a rudder or check angle this close to a standard one is it
_HELD = math.radians(0.5)  # rad: a rudder this close to its first command holds it (noise)
_TURNING_AT_START = 0.1  # share of the largest yaw rate: a record turning from its start
_STRAIGHT_HELM = math.radians(5.0)  # rad: a larger neutral helm if the ship goes straight on it
_NEGATIVE_OVERSHOOT = 1.0  # deg: an "overshoot" this far below zero is no zig-zag's
_STEADY_WINDOW = 60.0  # s: the yaw rate must be settled over this last part of a turn
_STEADY_TOLERANCE = 0.01  # relative change (trend, twice the scatter) of a settled yaw rate
_STEADY_BLOCK = 10.0  # s: the scatter is that of the yaw rate's means over such blocks, which
# a rate-of-turn sensor's white noise hardly moves, but an unsettled (swinging) rate does
MIN_SAMPLES_AFTER_EXECUTE = 10
"""A trial with fewer samples from the first rudder execute on is refused as too short."""


@dataclass(frozen=True)
class _Reference:
    """The state at the first rudder execute and the motion relative to it."""

    index: int
    time: float  # s
    speed: float  # m/s, approach speed U at the execute
    heading_change: NDArray[np.float64]  # rad, psi - psi(execute), unwrapped
    advance: NDArray[np.float64]  # m, along the approach course
    transfer: NDArray[np.float64]  # m, to starboard of the approach course


def _reference(trial: Trial) -> _Reference:
    e = execute_index(trial)
    order = float(trial.delta_c[e])
    rudder = float(trial.delta[0])
    under_way = abs(rudder) > _STRAIGHT_HELM or (  # the rudder well over, or at its order
        abs(rudder - order) <= _NEUTRAL_OFFSET and _turning_at_start(trial)  # in a turn
    )
    if e == 0 and abs(order) > _NEUTRAL_OFFSET and under_way:
        raise InputError(
            f"trial {trial.name!r}: ordered {math.degrees(order):.3g} deg from the first sample "
            f"on, its rudder already at {math.degrees(rudder):.3g} deg: the record starts "
            "after its first execute, and manoeuvre metrics "
            "are measured from the execute on a straight approach"
        )
    if len(trial) - e < MIN_SAMPLES_AFTER_EXECUTE:
        raise InputError(
            f"trial {trial.name!r}: {len(trial) - e} sample(s) from the first rudder execute "
            f"(t = {trial.t[e]:g} s) on; metrics need at least {MIN_SAMPLES_AFTER_EXECUTE}"
        )
    psi = np.unwrap(trial.psi)
    dx, dy = trial.x - trial.x[e], trial.y - trial.y[e]
    c, s = math.cos(psi[e]), math.sin(psi[e])
    return _Reference(
        e, float(trial.t[e]), float(trial.U[e]), psi - psi[e], dx * c + dy * s, -dx * s + dy * c
    )


def _turning_at_start(trial: Trial) -> bool:
    """Whether the yaw rate of the first samples is beyond :data:`_TURNING_AT_START` of the
    record's largest (a straight approach has none)."""
    yaw = np.abs(trial.r)
    return float(np.mean(yaw[:3])) > _TURNING_AT_START * float(np.max(yaw))


def execute_index(trial: Trial) -> int:
    """The first sample whose command is an order: ``delta_c`` away from the resting rudder.

    The resting rudder is the first command if that is a neutral helm the rudder holds (within
    2 deg of amidships, or 5 deg if the ship goes straight on it; the rudder within 0.5 deg of
    it), else amidships; so a measured record that holds a neutral
    offset (say -0.8 deg) before its first order, or whose first rudder sample is off its
    command by noise, is not executed at t = 0, while a simulated one commanded at t = 0 is.
    """
    first = float(trial.delta_c[0])
    neutral = abs(first) <= _NEUTRAL_OFFSET or (
        abs(first) <= _STRAIGHT_HELM and not _turning_at_start(trial)
    )
    holds = neutral and abs(float(trial.delta[0]) - first) <= _HELD
    rest = first if holds else 0.0
    ordered = np.flatnonzero(np.abs(trial.delta_c - rest) > _ORDER_TOLERANCE)
    if ordered.size == 0:
        raise InputError(f"trial {trial.name!r}: the rudder is never ordered away from rest")
    return int(ordered[0])


def _first_crossing(values: NDArray[np.float64], level: float, start: int) -> float | None:
    """Fractional sample index where ``values`` first reaches ``level`` from below, after start."""
    above = np.flatnonzero(values[start:] >= level)
    if above.size == 0:
        return None
    k = start + int(above[0])
    if k == 0 or values[k] == level:
        return float(k)
    return k - 1 + (level - values[k - 1]) / (values[k] - values[k - 1])


def _at(values: NDArray[np.float64], fractional_index: float) -> float:
    k = math.floor(fractional_index)
    if k >= len(values) - 1:
        return float(values[-1])
    f = fractional_index - k
    return float((1 - f) * values[k] + f * values[k + 1])


def infer_kind(trial: Trial) -> Kind:
    """``"zigzag"`` if the commanded rudder changes sign after the execute, else ``"turning"``."""
    ref = _reference(trial)
    signs = np.sign(trial.delta_c[ref.index :])
    signs = signs[signs != 0]
    return "zigzag" if np.any(signs != signs[0]) else "turning"


@dataclass(frozen=True)
class TurningMetrics:
    """Turning-circle results; ``None`` where the trial is too short to reach the event.

    Attributes
    ----------
    side : {"port", "starboard"}
    rudder_deg : float
        Largest commanded rudder magnitude, deg.
    execute_time_s, approach_speed_m_s : float
    advance_m, transfer_m : float or None
        At 90 deg heading change.
    tactical_diameter_m : float or None
        Transfer at 180 deg heading change.
    steady_turning_diameter_m : float or None
        2 U / |r| over the end of the turn (the last 60 s or third), if the yaw rate has
        settled there (within 1 %, its noise allowed for).
    speed_loss : float or None
        1 - U_steady / U_approach (fraction) in the steady turn.
    speed_loss_m_s : float or None
        U_approach - U_steady, m/s.
    reasons : dict of str to str
        Why each ``None`` metric is not defined (metric name -> reason).
    """

    side: str
    rudder_deg: float
    execute_time_s: float
    approach_speed_m_s: float
    advance_m: float | None
    transfer_m: float | None
    tactical_diameter_m: float | None
    steady_turning_diameter_m: float | None
    speed_loss: float | None
    speed_loss_m_s: float | None
    reasons: dict[str, str] = field(default_factory=dict)


def turning_metrics(trial: Trial) -> TurningMetrics:
    """Advance, transfer, tactical diameter, steady turning diameter and speed loss of a turn
    (a :class:`~shipid.trial.Trial` in SI units and radians; distances in m, speeds in m/s,
    angles in the result in deg).

    A metric that is not defined is ``None`` with its reason in ``reasons``: a heading change
    never reached, a turn not settled, or a distance that is not positive (no turning circle).
    """
    ref = _reference(trial)
    side_sign = 1.0 if ref.heading_change[-1] >= 0 else -1.0
    change = side_sign * ref.heading_change
    reached = math.degrees(float(np.max(change[ref.index :])))
    reasons: dict[str, str] = {}

    def at_change(name: str, degrees: float, values: NDArray[np.float64]) -> float | None:
        crossing = _first_crossing(change, math.radians(degrees), ref.index)
        if crossing is None:
            reasons[name] = f"the heading change never reaches {degrees:g} deg ({reached:.3g} deg)"
            return None
        value = _at(values, crossing)
        if value <= 0:
            reasons[name] = (
                f"{value:.3g} m at {degrees:g} deg heading change, not positive: not a turning "
                "circle"
            )
            return None
        return value

    steady = _steady_turn(trial, ref.index)
    if steady is None:
        for name in ("steady_turning_diameter_m", "speed_loss", "speed_loss_m_s"):
            reasons[name] = (
                f"the yaw rate is not shown settled (within {_STEADY_TOLERANCE:.0%}, its "
                f"trend's uncertainty included, over the last {_STEADY_WINDOW:g} s or third of "
                "the turn): the turn may be too short, or its yaw rate too noisy"
            )
    return TurningMetrics(
        side="starboard" if side_sign > 0 else "port",
        rudder_deg=math.degrees(float(np.max(np.abs(trial.delta_c)))),
        execute_time_s=ref.time,
        approach_speed_m_s=ref.speed,
        advance_m=at_change("advance_m", 90, ref.advance),
        transfer_m=at_change("transfer_m", 90, side_sign * ref.transfer),
        tactical_diameter_m=at_change("tactical_diameter_m", 180, side_sign * ref.transfer),
        steady_turning_diameter_m=None if steady is None else 2.0 * steady[0] / steady[1],
        speed_loss=None if steady is None else 1.0 - steady[0] / ref.speed,
        speed_loss_m_s=None if steady is None else ref.speed - steady[0],
        reasons=reasons,
    )


def _steady_turn(trial: Trial, execute: int) -> tuple[float, float] | None:
    """(U, |r|) averaged over the end of the turn if it has settled there, else None.

    The end is the last 60 s, or the last third of the time since the execute if longer (the
    more samples, the better a noisy yaw rate shows whether it is steady).  Settled: the
    trend of the yaw rate over it, plus twice the trend's standard error, changes it by less
    than 1 % of its mean, and twice the scatter of its 10 s block means about the trend,
    beyond what white noise of the samples' own size gives them, is below 1 % too.
    """
    elapsed = float(trial.t[-1] - trial.t[execute])
    span = max(_STEADY_WINDOW, elapsed / 3.0)
    window = trial.t >= trial.t[-1] - span
    if elapsed < _STEADY_WINDOW or window.sum() < 3:
        return None
    yaw_rate = np.abs(trial.r[window])
    mean_rate = float(np.mean(yaw_rate))
    if mean_rate == 0:
        return None
    tau = trial.t[window] - float(np.mean(trial.t[window]))
    slope = float(tau @ (yaw_rate - mean_rate) / (tau @ tau))
    residual = yaw_rate - mean_rate - slope * tau
    white = float(np.std(np.diff(residual))) / math.sqrt(2.0)  # the sensor's noise, per sample
    drift = (abs(slope) + 2.0 * white / math.sqrt(float(tau @ tau))) * span
    block = np.floor((tau - tau[0]) / _STEADY_BLOCK)
    blocks = [residual[block == b] for b in np.unique(block)]
    means = np.array([float(np.mean(part)) for part in blocks])
    expected = white**2 * float(np.mean([1.0 / len(part) for part in blocks]))
    scatter = math.sqrt(max(float(np.mean(means**2)) - expected, 0.0))
    if max(drift, 2.0 * scatter) > _STEADY_TOLERANCE * mean_rate:
        return None
    return float(np.mean(trial.U[window])), mean_rate


@dataclass(frozen=True)
class ZigZagMetrics:
    """Zig-zag results; ``None`` where the trial ends before the event.

    Attributes
    ----------
    first_execute : {"port", "starboard"}
    rudder_deg, heading_deg : float
        The zig-zag's rudder angle and the heading change that reverses it, deg.
    execute_time_s : float
    time_to_second_execute_s : float or None
        From the first execute to the heading change reaching ``heading_deg``.
    initial_turning_distance_m : float or None
        Distance sailed over that time, m: the integral of the speed U.
    first_overshoot_deg, second_overshoot_deg : float or None
        Largest heading change beyond ``heading_deg`` after the second and third execute.
    reversal_headings_deg : tuple of float
        |Heading change| from the first execute at each rudder reversal (the 2nd, 3rd, ...
        execute), deg, at the time the rudder started to move (:func:`order_time`, between
        samples): ``heading_deg`` for a simulated :class:`~shipid.manoeuvres.ZigZag` (its
        check angle counted from the execute), wherever the helmsman reversed for a record.
    reasons : dict of str to str
        Why each ``None`` metric is not defined (metric name -> reason).
    """

    first_execute: str
    rudder_deg: float
    heading_deg: float
    execute_time_s: float
    time_to_second_execute_s: float | None
    initial_turning_distance_m: float | None
    first_overshoot_deg: float | None
    second_overshoot_deg: float | None
    reversal_headings_deg: tuple[float, ...]
    reasons: dict[str, str] = field(default_factory=dict)


def zigzag_metrics(trial: Trial, heading: float | None = None) -> ZigZagMetrics:
    """Overshoot angles, time to second execute and initial turning distance of a zig-zag.

    Parameters
    ----------
    trial : Trial
    heading : float, optional
        The zig-zag heading angle, rad.  If omitted it is inferred as the whole degree nearest
        the heading change at the first rudder reversal (dated by :func:`order_time`).  With it, a
        record whose rudder is never reversed (a model that never reaches the heading) gets
        ``None`` for every event.
    """
    ref = _reference(trial)
    reversals = rudder_reversals(trial.delta_c, ref.index)
    if not reversals and heading is None:
        raise InputError(f"trial {trial.name!r}: the rudder is never reversed; not a zig-zag")
    decisive = reversals[0] if reversals else int(np.argmax(np.abs(ref.heading_change)))
    sign = 1.0 if ref.heading_change[decisive] >= 0 else -1.0
    change = sign * ref.heading_change
    if heading is None:
        heading = _infer_heading(trial, change, reversals[0])
    at_switch = _first_crossing(change, heading, ref.index)
    distance = cumulative_trapezoid(trial.U, trial.t, initial=0.0)  # sailed, not noisy fixes
    sigma = noise_sigma(np.unwrap(trial.psi)) if len(trial) >= 4 else 0.0
    overshoots = {
        "first_overshoot_deg": (_overshoot(change, reversals, 0, heading, sigma), "second"),
        "second_overshoot_deg": (_overshoot(-change, reversals, 1, heading, sigma), "third"),
    }
    reasons = {}
    if at_switch is None:
        never = f"the heading change never reaches {math.degrees(heading):g} deg"
        reasons = {"time_to_second_execute_s": never, "initial_turning_distance_m": never}
    for name, (value, which) in overshoots.items():
        if value is None:
            reasons[name] = f"the record ends before the heading peak after the {which} execute"
        elif value < -_NEGATIVE_OVERSHOOT:
            reasons[name] = (
                f"the heading stays {-value:.3g} deg short of the check angle after the {which} "
                "execute: the rudder was not reversed at a check heading (not a zig-zag; a "
                "PRBS or other sequence?)"
            )
    first, second = (None if name in reasons else value for name, (value, _) in overshoots.items())
    return ZigZagMetrics(
        first_execute="starboard" if sign > 0 else "port",
        rudder_deg=math.degrees(float(np.max(np.abs(trial.delta_c)))),
        heading_deg=math.degrees(heading),
        execute_time_s=ref.time,
        time_to_second_execute_s=None if at_switch is None else _at(trial.t, at_switch) - ref.time,
        initial_turning_distance_m=(
            None if at_switch is None else _at(distance, at_switch) - float(distance[ref.index])
        ),
        first_overshoot_deg=first,
        second_overshoot_deg=second,
        reversal_headings_deg=tuple(
            math.degrees(abs(float(np.interp(order_time(trial, k), trial.t, ref.heading_change))))
            for k in reversals
        ),
        reasons=reasons,
    )


def order_time(trial: Trial, k: int) -> float:
    """Time (s) of the rudder order whose command first shows at sample ``k``, between samples.

    The command of a sampled record changes at a sample, up to one interval after the order
    (a simulation sampled after its event), before it (a command rebuilt from the rudder's
    ramp, :func:`shipid.io.command.reconstruct_command`) or samples after it (a logged command
    held from a slower logger).  The rudder itself dates the order: the straight line through
    the middle half of its ramp, back to the old command's level (exact for a rate-limited
    ramp; without two samples there, the two around its midpoint), or the first sample
    clearly off that level if it is earlier (a steering gear that accelerates into its ramp,
    whose line starts late): off by more than four times the rudder's noise
    (:func:`shipid.noise.noise_sigma`) and 0.5 % of the step.  Without a ramp, ``t[k]``.
    """
    times, progress, tolerance = _ramp(trial, k)
    departed = np.flatnonzero(progress > tolerance)
    if not departed.size:
        return float(trial.t[k])
    first_off = float(times[departed[0]])
    middle = np.flatnonzero((progress >= 0.25) & (progress <= 0.75))
    if middle.size < 2:
        past = np.flatnonzero(progress > 0.5)
        if not past.size or past[0] == 0:
            return first_off
        middle = past[0] - 1 + np.arange(2)
    slope, offset = np.polyfit(times[middle], progress[middle], 1)
    if slope <= 0:
        return first_off
    return float(np.clip(-offset / slope, times[0], first_off))


def _ramp(trial: Trial, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Times (s) and progress (0 at the old command, 1 at the new) of the rudder's ramp to the
    command first shown at sample ``k``, from the last sample at the old level before it to
    90 % of the step, and the tolerance of "off the old level" as a fraction of the step."""
    before, after = float(trial.delta_c[k - 1]), float(trial.delta_c[k])
    step = after - before
    progress = (trial.delta - before) / step
    tolerance = max(4.0 * noise_sigma(trial.delta), 0.005 * abs(step)) / abs(step)
    held = np.flatnonzero(trial.delta_c[:k] != before)
    start, first_held = k - 1, int(held[-1]) + 1 if held.size else 0
    while (
        start > first_held
        and progress[start] > tolerance
        and progress[start] - progress[start - 1] > tolerance
    ):
        start -= 1  # a late command's ramp began before it (back while the rudder moves)
    changes = np.flatnonzero(trial.delta_c[k:] != after)
    stop = k + int(changes[0]) if changes.size else len(trial)
    reached = np.flatnonzero(progress[start:stop] >= 0.9)
    if reached.size:
        stop = start + int(reached[0]) + 1
    return trial.t[start:stop], progress[start:stop], tolerance


def rudder_reversals(command: NDArray[np.float64], start: int) -> list[int]:
    """Sample indices at which the commanded rudder has changed sign (after ``start``)."""
    signs = np.sign(command[start:])
    nonzero = np.flatnonzero(signs)
    changes = nonzero[1:][signs[nonzero[1:]] != signs[nonzero[:-1]]]
    return [start + int(k) for k in changes]


def _infer_heading(trial: Trial, change: NDArray[np.float64], reversal: int) -> float:
    """The whole degree nearest the heading change at the first reversal (:func:`order_time`),
    rad: a zig-zag's nominal check angle."""
    at_reversal = float(np.interp(order_time(trial, reversal), trial.t, change))
    return math.radians(max(round(math.degrees(at_reversal)), 1))


def _overshoot(
    change: NDArray[np.float64], reversals: list[int], which: int, heading: float, sigma: float
) -> float | None:
    """Peak of ``change`` between reversal ``which`` and the next, beyond ``heading``, deg
    (:func:`_peak`, ``sigma`` the heading's noise, rad)."""
    if len(reversals) <= which:
        return None
    start = reversals[which]
    stop = reversals[which + 1] if len(reversals) > which + 1 else len(change)
    segment = change[start:stop]
    k = int(np.argmax(segment))
    if k == len(segment) - 1 and stop == len(change):
        return None  # still rising when the record ends
    return math.degrees(_peak(change, start + k, sigma) - heading)


def _peak(values: NDArray[np.float64], k: int, sigma: float) -> float:
    """The peak of ``values`` at its largest sample ``k``: the vertex of a parabola fitted by
    least squares over the cap where it lies within ``4 sigma`` of its vertex (noise lifts
    the largest sample of a noisy peak by about sigma; averaging over the cap removes that).
    The cap is found twice: first as the samples within 4 sigma of sample ``k``, then,
    symmetric in time about that fit's vertex, where its parabola is (so that no sample is
    chosen by its own noise), no wider than the first cap on either side, its vertex kept if
    within 4 sigma of sample ``k``.  Through samples k-1, k, k+1 when the cap has fewer than 5
    samples (a clean record)."""
    low, high = k, k
    while low > 0 and values[low - 1] >= values[k] - 4.0 * sigma:
        low -= 1
    while high < len(values) - 1 and values[high + 1] >= values[k] - 4.0 * sigma:
        high += 1
    vertex = _cap_vertex(values, low, high)
    if vertex is None:
        return _parabolic_peak(values, k)
    centre, curvature = vertex[0], vertex[2]
    half = min(math.sqrt(4.0 * sigma / -curvature), float(high - low))  # a flat (quantised)
    low = max(math.ceil(centre - half), 0)  # cap: no wider than the first
    high = min(math.floor(centre + half), len(values) - 1)
    refined = _cap_vertex(values, low, high)
    if refined is None or abs(refined[1] - values[k]) > 4.0 * sigma:
        return vertex[1]
    return refined[1]


def _cap_vertex(
    values: NDArray[np.float64], low: int, high: int
) -> tuple[float, float, float] | None:
    """(sample position, value, curvature a of a tau^2) of the vertex of the least-squares
    parabola through samples low..high; None for fewer than 5 samples, or a vertex that is
    no maximum within them."""
    if high - low + 1 < 5:
        return None
    tau = np.arange(low, high + 1, dtype=float)
    centre = 0.5 * (low + high)
    c, b, a = np.polynomial.polynomial.polyfit(tau - centre, values[low : high + 1], 2)
    if a >= 0 or not low <= centre - b / (2 * a) <= high:
        return None
    return centre - b / (2 * a), float(c - b**2 / (4 * a)), float(a)


def _parabolic_peak(values: NDArray[np.float64], k: int) -> float:
    """Vertex of the parabola through samples k-1, k, k+1 (the sample itself at the ends)."""
    if k == 0 or k == len(values) - 1:
        return float(values[k])
    a, b, c = values[k - 1], values[k], values[k + 1]
    curvature = a - 2 * b + c
    return float(b) if curvature >= 0 else float(b - 0.125 * (a - c) ** 2 / curvature)


@dataclass(frozen=True)
class Criterion:
    """One IMO criterion: the measured value against its limit (``passed`` None: not reached)."""

    name: str
    value: float | None
    limit: float
    unit: str
    passed: bool | None


def overshoot_limits(length_over_speed: float) -> tuple[float, float]:
    """10/10 zig-zag first and second overshoot limits, deg, for L/V in s (MSC.137(76) 5.4)."""
    if length_over_speed < 10:
        return 10.0, 25.0
    if length_over_speed < 30:
        return 5.0 + 0.5 * length_over_speed, 17.5 + 0.75 * length_over_speed
    return 20.0, 40.0


def criteria(
    metrics: TurningMetrics | ZigZagMetrics, length: float, speed: float
) -> list[Criterion]:
    """The MSC.137(76) criteria a trial's metrics can be judged on.

    Turning circles with 35 deg of rudder or more: advance <= 4.5 L, tactical diameter
    <= 5 L.  10/10 zig-zags: initial turning distance <= 2.5 L and the L/V-dependent
    overshoot limits of :func:`overshoot_limits`; 20/20 zig-zags: first overshoot <= 25 deg.
    A measured rudder or check angle within 1.5 deg of the nominal one counts as it (a
    record's plateau of 10.7 deg for 10, 34.2 for 35; a check angle read as 21 for 20).
    The stopping criterion needs a propulsion model and is not judged here.

    Parameters
    ----------
    metrics : TurningMetrics or ZigZagMetrics
    length : float
        Ship length L, m.
    speed : float
        Approach speed V, m/s.
    """

    def judge(name: str, value: float | None, limit: float, unit: str) -> Criterion:
        return Criterion(name, value, limit, unit, None if value is None else bool(value <= limit))

    if isinstance(metrics, TurningMetrics):
        if metrics.rudder_deg < 35 - _NOMINAL_TOLERANCE:
            return []
        return [
            judge("advance", metrics.advance_m, 4.5 * length, "m"),
            judge("tactical_diameter", metrics.tactical_diameter_m, 5.0 * length, "m"),
        ]

    def nominal(angle: float) -> bool:
        return all(abs(value - angle) <= _NOMINAL_TOLERANCE for value in (rudder, heading))

    rudder, heading = metrics.rudder_deg, metrics.heading_deg
    if nominal(10):
        first, second = overshoot_limits(length / speed)
        return [
            judge(
                "initial_turning_distance", metrics.initial_turning_distance_m, 2.5 * length, "m"
            ),
            judge("first_overshoot_10_10", metrics.first_overshoot_deg, first, "deg"),
            judge("second_overshoot_10_10", metrics.second_overshoot_deg, second, "deg"),
        ]
    if nominal(20):
        return [judge("first_overshoot_20_20", metrics.first_overshoot_deg, 25.0, "deg")]
    return []


@dataclass(frozen=True)
class TrialMetrics:
    """The metrics of one trial with its applicable criteria (what :func:`trial_metrics` gives).

    Attributes
    ----------
    kind : {"turning", "zigzag"}
    metrics : TurningMetrics or ZigZagMetrics
        Distances in m, angles in deg; an undefined metric is None with its reason.
    length : float
        Ship length L, m (distances are also given in multiples of it, :meth:`value`).
    length_over_speed_s : float
        L / V with V the approach speed, s.
    criteria : tuple of Criterion
    """

    kind: str
    metrics: TurningMetrics | ZigZagMetrics
    length: float
    length_over_speed_s: float
    criteria: tuple[Criterion, ...]

    @property
    def reasons(self) -> dict[str, str]:
        """Why each undefined metric is undefined, by field name."""
        return self.metrics.reasons

    def value(self, name: str) -> float | None:
        """A metric by field name (``tactical_diameter_m``), or a distance in ship lengths
        (``tactical_diameter_L``); None where undefined.  Raises KeyError on an unknown name."""
        if name.endswith("_L"):
            metres = self.value(f"{name[:-2]}_m")
            return None if metres is None else metres / self.length
        if name == "reasons" or name not in {f.name for f in fields(self.metrics)}:
            raise KeyError(f"no metric {name!r} for a {self.kind} trial")
        value = getattr(self.metrics, name)
        return None if value is None else float(value)

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dictionary: the kind, every metric (distances also in ``*_L``), L/V
        and the criteria."""
        values = asdict(self.metrics)
        in_lengths = {
            f"{name[:-2]}_L": self.value(f"{name[:-2]}_L") for name in values if name.endswith("_m")
        }
        return {
            "kind": self.kind,
            **values,
            **in_lengths,
            "length_over_speed_s": self.length_over_speed_s,
            "criteria": [asdict(c) for c in self.criteria],
        }


def trial_metrics(
    trial: Trial,
    length: float,
    kind: Kind | None = None,
    heading: float | None = None,
    rudder_limit: float | None = None,
    check: bool = True,
    starboard_sign: float | None = None,
) -> TrialMetrics:
    """All metrics and applicable criteria of one trial.

    Parameters
    ----------
    trial : Trial
    length : float
        Ship length L, m (for the criteria and L/V).
    kind : {"turning", "zigzag"}, optional
        Inferred from ``delta_c`` if omitted (see :func:`infer_kind`).
    heading : float, optional
        Zig-zag heading angle, rad (inferred if omitted).
    rudder_limit : float, optional
        The ship's rudder limit, rad, for the plausibility check.
    check : bool
        Check the angle channels first (:func:`shipid.plausibility.check_angle_channels`);
        false for simulated records, which are consistent by construction.
    starboard_sign : float, optional
        The sign of a rudder angle that turns the ship to starboard: the check then refuses a
        trial that turns away from its rudder.
    """
    if check:
        check_angle_channels(
            trial.data, f"trial {trial.name!r}", length, rudder_limit, starboard_sign
        )
    kind = kind or infer_kind(trial)
    if kind not in KINDS:
        raise InputError(f"kind must be one of {KINDS}, got {kind!r}")
    metrics = turning_metrics(trial) if kind == "turning" else zigzag_metrics(trial, heading)
    speed = _reference(trial).speed
    if speed <= 0:
        raise InputError(f"trial {trial.name!r}: the ship is at rest at its first execute")
    return TrialMetrics(
        kind, metrics, length, length / speed, tuple(criteria(metrics, length, speed))
    )

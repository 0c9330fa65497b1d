"""Validation by re-simulation: the identified model against the reference on chosen manoeuvres.

Each manoeuvre is simulated twice in one batched call, with the ship's own (reference)
coefficients and with the identified ones, and compared sample by sample (heading RMSE, final
position error) and by the IMO metrics of :mod:`shipid.metrics`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.names import APPROACHES
from shipid.manoeuvres import Manoeuvre, RudderSequence, Turning, ZigZag
from shipid.metrics import (
    TrialMetrics,
    execute_index,
    trial_metrics,
    turning_metrics,
    zigzag_metrics,
)
from shipid.ship import Ship
from shipid.simulate import SimulationDiverged, initial_state, simulate
from shipid.trial import Trial


@dataclass(frozen=True)
class Validation:
    """One manoeuvre simulated with the reference and the identified coefficients.

    Attributes
    ----------
    name : str
        The manoeuvre's label.
    reference, predicted : Trial
    heading_rmse_deg : float
        Root-mean-square heading difference over the whole record, deg.
    final_position_error_m : float
        Distance between the two final positions, m.
    reference_metrics, predicted_metrics : TrialMetrics or None
        :func:`shipid.metrics.trial_metrics` of each trial (None for a rudder sequence).
    """

    name: str
    reference: Trial
    predicted: Trial
    heading_rmse_deg: float
    final_position_error_m: float
    reference_metrics: TrialMetrics | None
    predicted_metrics: TrialMetrics | None


def validate(
    ship: Ship,
    identified: NDArray[np.float64],
    manoeuvres: Sequence[Manoeuvre],
    *,
    duration: float,
    rate: float = 2.0,
) -> list[Validation]:
    """Compare the identified coefficients (shape (n_coefficients,), in the order of the ship's
    model) with the ship's own.

    Parameters
    ----------
    ship : Ship
        Supplies the reference coefficients, the masses and the rudder.
    identified : ndarray, shape (n_coefficients,)
        In the order of the ship's model (:attr:`Ship.model`).
    manoeuvres : sequence of manoeuvres
    duration, rate : float
        Record length (s) and sampling rate (Hz) of every simulation.
    """
    count = len(manoeuvres)
    sets = np.vstack(
        [np.tile(ship.coefficient_vector(), (count, 1)), np.tile(identified, (count, 1))]
    )
    trials = simulate(ship, list(manoeuvres) * 2, coefficients=sets, duration=duration, rate=rate)
    assert isinstance(trials, list)
    return [
        _compare(m, ref, pred, ship.L)
        for m, ref, pred in zip(manoeuvres, trials[:count], trials[count:], strict=True)
    ]


def _metrics(manoeuvre: Manoeuvre, trial: Trial, length: float) -> TrialMetrics | None:
    """IMO metrics with the manoeuvre's own kind and heading (not inferred from the record)."""
    if isinstance(manoeuvre, Turning):
        return trial_metrics(trial, length, kind="turning", check=False)
    if isinstance(manoeuvre, ZigZag):
        return trial_metrics(trial, length, kind="zigzag", heading=manoeuvre.heading, check=False)
    return None


def _compare(manoeuvre: Manoeuvre, reference: Trial, predicted: Trial, length: float) -> Validation:
    heading_error = np.unwrap(predicted.psi) - np.unwrap(reference.psi)
    return Validation(
        name=manoeuvre.label,
        reference=reference,
        predicted=predicted,
        heading_rmse_deg=math.degrees(float(np.sqrt(np.mean(heading_error**2)))),
        final_position_error_m=float(
            np.hypot(predicted.x[-1] - reference.x[-1], predicted.y[-1] - reference.y[-1])
        ),
        reference_metrics=_metrics(manoeuvre, reference, length),
        predicted_metrics=_metrics(manoeuvre, predicted, length),
    )


# --- validation against measured trials ------------------------------------------------------


@dataclass(frozen=True)
class MeasuredComparison:
    """A measured trial and its prediction from the measured initial state and rudder.

    Attributes
    ----------
    name : str
    kind : {"turning", "zigzag"}
    measured : Trial
    predicted : Trial or None
        None when the simulation diverged (``problem`` says why).
    problem : str or None
    heading_rmse_deg : float or None
        Over the first 360 deg of heading change for a turn, the whole record for a zig-zag.
    metrics : dict
        ``{name: (measured, predicted)}`` of the IMO metrics (m, deg, fraction); a diverged
        prediction has those it reached before it diverged.
    errors : dict
        ``advance_pct``, ``advance_L``, ... for a turn (predicted minus measured, in % of the
        measured value and in ship lengths), ``speed_loss_pp`` (percentage points), and
        ``first_overshoot_deg``, ``second_overshoot_deg`` for a zig-zag, with
        ``second_execute_heading_deg``, ``third_execute_heading_deg``: the heading change at
        which the rudder was reversed (:attr:`~shipid.metrics.ZigZagMetrics.
        reversal_headings_deg`); a closed-loop replay reverses at its check angle, a record
        where its helmsman did, so their difference shows how differently the two were
        steered (a late reversal, or a check angle counted from another course than the
        heading at the execute), which moves the overshoots; ``time_to_second_execute_s`` (s).
    outside_training : tuple of str
        Where the prediction left the range of states the training trials covered.
    """

    name: str
    kind: str
    measured: Trial
    predicted: Trial | None
    problem: str | None
    heading_rmse_deg: float | None
    metrics: dict[str, tuple[float | None, float | None]]
    errors: dict[str, float]
    outside_training: tuple[str, ...]

    def summary(self) -> str:
        """One line: the errors (%, pp, deg), after the problem if there is one."""
        errors = ", ".join(f"{k} {v:+.2f}" for k, v in self.errors.items() if not k.endswith("_L"))
        if self.problem is None:
            return errors
        return self.problem + (f"; before it: {errors}" if errors else "")


PROPELLER_VARIATION = 0.05
"""Relative range of a trial's propeller speed n beyond which :func:`propeller_varies` tells."""


class PropellerWarning(UserWarning):
    """A trial's propeller speed varies, which no model of shipid takes as an input."""


def propeller_varies(trial: Trial) -> str | None:
    """Why ``trial``'s record is beyond the models, if its propeller speed ``n`` (when
    recorded) ranges over more than :data:`PROPELLER_VARIATION` of its median: the models
    have no propeller input, so they hold for the constant propeller speed of their trials."""
    if trial.n is None or not np.any(trial.n):
        return None
    median = float(np.median(np.abs(trial.n)))
    spread = float(np.ptp(trial.n)) / median if median > 0 else math.inf
    if spread <= PROPELLER_VARIATION:
        return None
    return (
        f"trial {trial.name!r}: the propeller speed n varies by {100 * spread:.0f} % of its median "
        f"({float(np.min(trial.n)):.3g} to {float(np.max(trial.n)):.3g} rev/s); the model has "
        "no propeller input and holds at the constant speed of its trials"
    )


APPROACH_SPEED_TOLERANCE = 0.05
"""Relative difference of a trial's approach speed from the ship's U0 worth a warning (at
import, and when a fit expands the trials about U0)."""


def approach_speed(trial: Trial) -> float:
    """Mean surge speed u (m/s) before the first order (the first sample if it is at t0)."""
    k = execute_index(trial)
    return float(np.mean(trial.u[: max(k, 1)]))


def check_approach(approach: str, name: str = "approach") -> None:
    """Raise :class:`InputError` naming ``name`` unless ``approach`` is one of
    :data:`~shipid.identification.names.APPROACHES` (the speed a model is expanded about: the
    ship's U0, or the trial's own :func:`approach_speed`)."""
    if approach not in APPROACHES:
        raise InputError(f"{name} must be one of {', '.join(APPROACHES)}, got {approach!r}")


def expanded_about(ship: Ship, trial: Trial, approach: str = "trial") -> Ship:
    """``ship`` with U0 the speed its model is expanded about for ``trial``
    (:func:`check_approach`)."""
    check_approach(approach)
    return replace(ship, U0=approach_speed(trial)) if approach == "trial" else ship


def measured_rudder(trial: Trial, max_angle: float) -> RudderSequence:
    """The trial's commanded rudder as a rudder sequence on its own time axis (from 0).

    Commands beyond the ship's limit ``max_angle`` (rad), as a measured plateau may be by a
    fraction of a degree, are saturated there, as the steering gear would.
    """
    changes = np.flatnonzero(np.diff(trial.delta_c)) + 1
    knots = np.concatenate([[0], changes])
    return RudderSequence(
        time=trial.t[knots] - trial.t[0],
        command=np.clip(trial.delta_c[knots], -max_angle, max_angle),
        name=trial.name or "measured",
    )


def predict_measured(
    ship: Ship,
    coefficients: NDArray[np.float64],
    trial: Trial,
    *,
    closed_loop: bool = False,
    max_step: float = 0.05,
    approach: str = "trial",
) -> Trial:
    """Simulate a measured trial from its measured initial state.

    The ship is expanded about the trial's own approach speed (:func:`approach_speed`), or
    about its U0 with ``approach="ship"`` (:func:`expanded_about`: as the coefficients were
    identified), and the record starts from the measured first sample (position, heading,
    u, v, r, rudder angle).  Open loop (default), the rudder follows the trial's ``delta_c``
    through the ship's actuator (:func:`measured_rudder`).  ``closed_loop`` replays a zig-zag
    as the manoeuvre it was (:func:`measured_zigzag`): the rudder is reversed when the
    *predicted* heading reaches the check angle, so overshoots compare like with like.
    Samples at the trial's own times, from t = 0 (a record with gaps, a logger's dropouts,
    gets the prediction interpolated there, :meth:`Trial.at`); raises :class:`InputError` if
    the simulation diverges.
    """
    own = expanded_about(ship, trial, approach)
    interval = trial.sample_interval
    times = trial.t - trial.t[0]
    manoeuvre: Manoeuvre = (
        measured_zigzag(trial, ship)
        if closed_loop
        else measured_rudder(trial, ship.rudder.max_angle)
    )
    predicted = simulate(
        own,
        manoeuvre,
        duration=float(times[-1]) + interval,
        rate=1.0 / interval,
        coefficients=coefficients,
        initial=initial_state(trial, own),
        max_step=max_step,
    )
    assert isinstance(predicted, Trial)
    uniform = len(predicted) == len(trial) and np.allclose(predicted.t, times, atol=1e-6 * interval)
    return predicted if uniform else predicted.at(times)


def measured_zigzag(trial: Trial, ship: Ship) -> ZigZag:
    """The zig-zag a measured record performs: its first order's rudder angle and side, the
    check heading of :func:`shipid.metrics.zigzag_metrics`, the measured execute time."""
    start = execute_index(trial)
    metrics = zigzag_metrics(trial)
    order = float(trial.delta_c[start])
    rudder = min(abs(order), ship.rudder.max_angle)
    return ZigZag(
        rudder,
        math.radians(metrics.heading_deg),
        first="starboard" if order * ship.starboard_rudder_sign() > 0 else "port",
        execute_time=float(trial.t[start] - trial.t[0]),
    )


def compare_measured(
    ship: Ship,
    coefficients: NDArray[np.float64],
    trials: Sequence[Trial],
    envelope: StateEnvelope | None = None,
    progress: Callable[[int, int], None] = lambda done, total: None,
    approach: str = "trial",
) -> list[MeasuredComparison]:
    """Predict each measured trial (:func:`predict_measured`, expanded about ``approach``)
    and compare it with the record.

    A turn is replayed with its measured rudder and judged up to its second order (the
    pull-out that ends it); a zig-zag is flown closed loop (:func:`measured_zigzag`) over its
    whole record.  A divergent prediction is reported, not raised.  ``progress(done, total)``
    is called after each trial.  A trial whose propeller speed varies
    (:func:`propeller_varies`) is compared with a :class:`PropellerWarning`.
    """
    check_approach(approach)
    comparisons = []
    for trial in trials:
        if (note := propeller_varies(trial)) is not None:
            warnings.warn(note, PropellerWarning, stacklevel=2)
        comparisons.append(_compare_measured(ship, coefficients, trial, envelope, approach))
        progress(len(comparisons), len(trials))
    return comparisons


def _compare_measured(
    ship: Ship,
    coefficients: NDArray[np.float64],
    trial: Trial,
    envelope: StateEnvelope | None,
    approach: str,
) -> MeasuredComparison:
    stop = _turn_end(trial)
    kind = "turning" if stop is not None else "zigzag"
    reached: Trial | None = None  # what a diverged prediction predicted until it diverged
    try:
        predicted: Trial | None = predict_measured(
            ship, coefficients, trial, closed_loop=kind == "zigzag", approach=approach
        )
        problem = None
    except SimulationDiverged as err:
        predicted, problem, reached = None, str(err), err.head
    except InputError as err:
        predicted, problem = None, str(err)
    measured_part, predicted_part = trial, predicted
    if stop is not None:
        measured_part = _head(trial, stop)
        predicted_part = None if predicted is None else _head(predicted, stop)
    measured_metrics = _measured_metrics(measured_part, kind)
    if reached is not None:
        predicted_metrics = _reached_metrics(reached, stop, kind)
    else:
        predicted_metrics = (
            {} if predicted_part is None else _measured_metrics(predicted_part, kind)
        )
    metrics = {key: (value, predicted_metrics.get(key)) for key, value in measured_metrics.items()}
    return MeasuredComparison(
        name=trial.name,
        kind=kind,
        measured=trial,
        predicted=predicted,
        problem=problem,
        heading_rmse_deg=(
            None if predicted_part is None else _heading_rmse(measured_part, predicted_part, kind)
        ),
        metrics=metrics,
        errors=_errors(metrics, kind, ship.L),
        outside_training=_outside(envelope, reached if predicted is None else predicted, ship),
    )


def _outside(
    envelope: StateEnvelope | None, predicted: Trial | None, ship: Ship
) -> tuple[str, ...]:
    """Where ``predicted`` (up to its divergence, if it diverged) left the training states."""
    return () if envelope is None or predicted is None else envelope.outside(predicted, ship)


def _reached_metrics(reached: Trial, stop: int | None, kind: str) -> dict[str, float | None]:
    """The metrics a diverged prediction reached before it diverged (and before the measured
    turn's end ``stop``): events after the divergence are None; {} if it has none."""
    part = reached if stop is None or stop >= len(reached) else _head(reached, stop)
    try:
        return _measured_metrics(part, kind)
    except InputError:  # too short, or diverged before its first reversal
        return {}


def _turn_end(trial: Trial) -> int | None:
    """End of the turn (the next order, e.g. a pull-out) of a turning trial; None: a zig-zag.

    A trial is a turn if its first order is held until the heading has changed by 180 deg.
    """
    start = execute_index(trial)
    later = np.flatnonzero(np.diff(trial.delta_c[start:])) + start + 1
    change = np.abs(np.unwrap(trial.psi) - trial.psi[start])
    if later.size == 0:
        return len(trial)
    return int(later[0]) if change[later[0]] >= math.pi else None


def _head(trial: Trial, stop: int) -> Trial:
    return Trial(trial.data[:stop], name=trial.name)


def _measured_metrics(trial: Trial, kind: str) -> dict[str, float | None]:
    """The IMO metrics compared for a measured trial (m, deg, fraction)."""
    if kind == "zigzag":
        zz = zigzag_metrics(trial)
        reversals: list[float | None] = [*zz.reversal_headings_deg, None, None]
        return {
            "first_overshoot_deg": zz.first_overshoot_deg,
            "second_overshoot_deg": zz.second_overshoot_deg,
            "time_to_second_execute_s": zz.time_to_second_execute_s,
            "second_execute_heading_deg": reversals[0],
            "third_execute_heading_deg": reversals[1],
        }
    turn = turning_metrics(trial)
    return {
        "advance_m": turn.advance_m,
        "transfer_m": turn.transfer_m,
        "tactical_diameter_m": turn.tactical_diameter_m,
        "speed_loss": _speed_loss_after_full_circle(trial),
    }


def _speed_loss_after_full_circle(trial: Trial) -> float | None:
    """1 - U / U_approach when the heading has changed by 360 deg (fraction); None if never."""
    start = execute_index(trial)
    change = np.abs(np.unwrap(trial.psi) - trial.psi[start])
    full = np.flatnonzero(change >= 2 * math.pi)
    if full.size == 0:
        return None
    return 1.0 - float(trial.U[full[0]]) / float(trial.U[start])


def _heading_rmse(measured: Trial, predicted: Trial, kind: str) -> float:
    """RMS heading difference, deg: over the first 360 deg of a turn, else the whole record."""
    error = np.unwrap(predicted.psi) - np.unwrap(measured.psi)
    if kind == "turning":
        start = execute_index(measured)
        change = np.abs(np.unwrap(measured.psi) - measured.psi[start])
        beyond = np.flatnonzero(change >= 2 * math.pi)
        error = error[: beyond[0] if beyond.size else len(error)]
    return math.degrees(float(np.sqrt(np.mean(error**2))))


def _errors(
    metrics: dict[str, tuple[float | None, float | None]], kind: str, length: float
) -> dict[str, float]:
    """Predicted minus measured: % and ship lengths for distances, pp for speed loss, deg."""
    errors: dict[str, float] = {}
    for key, (measured, predicted) in metrics.items():
        if measured is None or predicted is None:
            continue
        if key.endswith("_m"):
            name = key.removesuffix("_m")
            errors[f"{name}_pct"] = 100.0 * (predicted - measured) / abs(measured)
            errors[f"{name}_L"] = (predicted - measured) / length
        elif key == "speed_loss":
            errors["speed_loss_pp"] = 100.0 * (predicted - measured)
        elif key.endswith(("_deg", "_s")):
            errors[key] = predicted - measured
    return errors


REPEAT_ANGLE_TOLERANCE = 0.1
"""Relative tolerance (at least 1 deg) on the rudder and check angles of two records of one
manoeuvre: helmsmen and the reconstruction of a command channel round them differently."""

REPEAT_SPEED_TOLERANCE = 0.05
"""Relative tolerance on the approach speeds of two records of one manoeuvre."""


@dataclass(frozen=True)
class Repeat:
    """A predicted record and a training record of the same manoeuvre (:func:`find_repeats`).

    Attributes
    ----------
    record, repeat : MeasuredComparison
        The trial predicted and the training trial of the same manoeuvre, each with its
        prediction (re-simulation) by the identified model.
    differences : dict
        The repeat's measured metrics minus the record's, keyed and in the units of
        :attr:`MeasuredComparison.errors`: the error of a model that reproduced the repeat
        exactly, when it predicts the record.
    """

    record: MeasuredComparison
    repeat: MeasuredComparison
    differences: dict[str, float]


def find_repeats(
    records: Sequence[MeasuredComparison],
    candidates: Sequence[MeasuredComparison],
    length: float,
) -> list[Repeat]:
    """Every pair of a record and a candidate of the same manoeuvre: the same kind, first side,
    rudder and check angle (within :data:`REPEAT_ANGLE_TOLERANCE`) and approach speed (within
    :data:`REPEAT_SPEED_TOLERANCE`).  ``length`` is the ship's L, m.

    Two facilities' (or two runs') records of one manoeuvre differ; their difference is the
    floor below which no model fitted to one record can predict the other.
    """
    nominal = {id(c): _nominal(c) for c in [*records, *candidates]}
    return [
        Repeat(record, repeat, _errors(_paired(record, repeat), record.kind, length))
        for record in records
        for repeat in candidates
        if _same_nominal(nominal[id(record)], nominal[id(repeat)])
    ]


def _nominal(c: MeasuredComparison) -> tuple[str, str, float, float, float]:
    """(kind, first side, rudder angle deg, check angle deg (0 for a turn), approach m/s)."""
    speed = approach_speed(c.measured)
    if c.kind == "zigzag":
        zz = zigzag_metrics(c.measured)
        return (c.kind, zz.first_execute, zz.rudder_deg, zz.heading_deg, speed)
    stop = _turn_end(c.measured)
    turn = turning_metrics(_head(c.measured, len(c.measured) if stop is None else stop))
    return (c.kind, turn.side, turn.rudder_deg, 0.0, speed)


def _same_nominal(
    a: tuple[str, str, float, float, float], b: tuple[str, str, float, float, float]
) -> bool:
    def close(x: float, y: float, tolerance: float, floor: float) -> bool:
        return abs(x - y) <= max(floor, tolerance * max(abs(x), abs(y)))

    return (
        a[:2] == b[:2]
        and close(a[2], b[2], REPEAT_ANGLE_TOLERANCE, 1.0)
        and close(a[3], b[3], REPEAT_ANGLE_TOLERANCE, 1.0)
        and close(a[4], b[4], REPEAT_SPEED_TOLERANCE, 0.0)
    )


def _paired(
    record: MeasuredComparison, repeat: MeasuredComparison
) -> dict[str, tuple[float | None, float | None]]:
    """``{metric: (record's measured, repeat's measured)}`` of the metrics both have."""
    return {
        key: (value, repeat.metrics[key][0])
        for key, (value, _) in record.metrics.items()
        if key in repeat.metrics
    }


@dataclass(frozen=True)
class StateEnvelope:
    """The range of primed states (u', v', r', delta) the training trials covered.

    Attributes
    ----------
    low, high : ndarray, shape (4,)
        Smallest and largest u', v', r' and delta (rad) over the training samples.
    approach : str
        The speed the states are primed about (:func:`expanded_about`).
    """

    low: NDArray[np.float64]
    high: NDArray[np.float64]
    approach: str = "trial"

    @classmethod
    def of(cls, ship: Ship, trials: Sequence[Trial], approach: str = "trial") -> StateEnvelope:
        """The envelope of ``trials``, each primed about the speed of ``approach``
        (:func:`expanded_about`)."""
        primed = np.vstack([_primed(ship, trial, approach) for trial in trials])
        return cls(primed.min(axis=0), primed.max(axis=0), approach)

    def outside(self, trial: Trial, ship: Ship, margin: float = 0.1) -> tuple[str, ...]:
        """One message per variable that leaves the envelope by more than ``margin`` of its span."""
        primed = _primed(ship, trial, self.approach)
        span = self.high - self.low
        messages = []
        for k, name in enumerate(("u'", "v'", "r'", "delta")):
            low, high = float(primed[:, k].min()), float(primed[:, k].max())
            if low < self.low[k] - margin * span[k] or high > self.high[k] + margin * span[k]:
                messages.append(
                    f"{name} spans [{low:.3g}, {high:.3g}] where the training trials covered "
                    f"[{self.low[k]:.3g}, {self.high[k]:.3g}]"
                )
        return tuple(messages)


def _primed(ship: Ship, trial: Trial, approach: str) -> NDArray[np.float64]:
    """Samples of (u', v', r', delta) of a trial, expanded about ``approach``, shape (n, 4)."""
    speed = expanded_about(ship, trial, approach).U0
    up, vp, rp, _ = ship.model.primes(trial.u, trial.v, trial.r, speed, ship.L)
    return np.column_stack([up, vp, rp, trial.delta])

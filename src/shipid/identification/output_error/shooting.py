"""Multiple-shooting segments of a trial, each replaying the reconstructed rudder from its start.

Each trial is cut into segments of about ``segment`` seconds; every segment is simulated from
its own initial state (an unknown of the fit), so a long trial cannot drift away from its
record.  The input is the commanded rudder with each order at its solved exact time
(:func:`shipid.identification.rudder.reconstruct_rudder`), seen from the segment's start, and
the actuator angle there comes from replaying that command through the actuator alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.rudder import reconstruct_rudder
from shipid.manoeuvres import RudderSequence
from shipid.ship import Ship
from shipid.simulate import initial_state, simulate
from shipid.trial import Trial


@dataclass(frozen=True)
class Segment:
    """One shooting segment: samples ``[start, stop)`` of trial ``trial`` (index).

    ``rudder`` is the reconstructed command from the segment's start (time 0), ``delta0`` the
    actuator angle there (rad), ``boundary`` whether the next segment follows (then the
    simulation runs one sample further, to ``stop``, for the continuity residual).
    """

    trial: int
    start: int
    stop: int
    rudder: RudderSequence
    delta0: float
    boundary: bool

    @property
    def n_simulated(self) -> int:
        """Samples simulated, the boundary sample included."""
        return self.stop - self.start + int(self.boundary)


def make_segments(
    trial: Trial, index: int, ship: Ship, segment: float, max_step: float = 0.05
) -> list[Segment]:
    """Cut ``trial`` into shooting segments of about ``segment`` s (the last up to 1.5x);
    ``max_step`` (s) is the integration step of the actuator replay."""
    if not (math.isfinite(segment) and segment > 0):
        raise InputError(f"segment length must be a positive number of seconds, got {segment!r}")
    rudder = reconstruct_rudder(trial, ship.rudder)
    length = max(2, round(segment / trial.sample_interval))
    starts = list(range(0, len(trial), length))
    if len(starts) > 1 and len(trial) - starts[-1] < length / 2:
        starts.pop()
    stops = [*starts[1:], len(trial)]
    delta = _actuator_angles(trial, ship, rudder, max_step)
    return [
        Segment(
            trial=index,
            start=start,
            stop=stop,
            rudder=_shifted(rudder, trial.t[start] - trial.t[0], f"{trial.name} from {start}"),
            delta0=float(delta[start]),
            boundary=stop < len(trial),
        )
        for start, stop in zip(starts, stops, strict=True)
    ]


def _actuator_angles(
    trial: Trial, ship: Ship, rudder: RudderSequence, max_step: float
) -> NDArray[np.float64]:
    """The rudder angle of the reconstructed input at every sample, shape (n,) rad.

    The actuator does not depend on the hull, so the replay runs without hydrodynamic forces
    (all coefficients zero): it needs none of the ship's, which may be unknown.
    """
    replay = simulate(
        ship,
        rudder,
        duration=len(trial) * trial.sample_interval,
        rate=1.0 / trial.sample_interval,
        coefficients=np.zeros(ship.model.n_coefficients),
        initial=initial_state(trial, ship, 0),
        max_step=max_step,
    )
    assert isinstance(replay, Trial)
    return replay.delta[: len(trial)]


def _shifted(rudder: RudderSequence, start: float, name: str) -> RudderSequence:
    """``rudder`` seen from ``start`` (s): the command then at time 0, later orders shifted."""
    times = rudder.execute_time + rudder.time
    active = rudder.command[times <= start]
    later = times > start
    return RudderSequence(
        np.concatenate([[0.0], times[later] - start]),
        np.concatenate([[active[-1] if active.size else 0.0], rudder.command[later]]),
        name=name,
    )

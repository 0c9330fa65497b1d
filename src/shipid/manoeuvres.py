"""Manoeuvre definitions: turning circles, zig-zags and arbitrary rudder command sequences.

Angles are in radians.  Directions are physical: *starboard* means the heading increasing
(r > 0), *port* the heading decreasing.  Which sign of the model's rudder angle delta that takes
depends on the ship (``Ship.starboard_rudder_sign``: delta < 0 for the Mariner, whose Nd < 0);
:class:`Turning` and :class:`ZigZag` resolve it when simulated.  :class:`RudderSequence` takes
commands in the model's own sign convention, exactly as the ``delta_c`` column of a trial.

Every manoeuvre starts from the straight initial state; the command is zero until the first
rudder order at ``execute_time`` (s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError, positive

Side = Literal["port", "starboard"]
SIDES: tuple[str, ...] = ("port", "starboard")


def side_sign(side: str) -> float:
    """+1 for starboard (heading increasing), -1 for port."""
    if side not in SIDES:
        raise InputError(f"side must be 'port' or 'starboard', got {side!r}")
    return 1.0 if side == "starboard" else -1.0


def _check_execute_time(value: float) -> None:
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"execute_time must be a non-negative number of seconds, got {value!r}")


@dataclass(frozen=True)
class Turning:
    """A turning circle: the rudder put over to ``rudder`` (rad) at ``execute_time`` (s) and held.

    Examples
    --------
    >>> import numpy as np
    >>> Turning(np.radians(35), side="port").label
    'turning_35_port'
    """

    rudder: float
    side: Side = "starboard"
    execute_time: float = 0.0

    def __post_init__(self) -> None:
        positive(self.rudder, "turning rudder angle", "angle (rad)")
        side_sign(self.side)
        _check_execute_time(self.execute_time)

    @property
    def label(self) -> str:
        """A file-name friendly name, e.g. ``turning_35_port``."""
        return f"turning_{math.degrees(self.rudder):g}_{self.side}"


@dataclass(frozen=True)
class ZigZag:
    """A zig-zag: rudder ``rudder`` (rad) reversed each time the heading change reaches ``heading``.

    The first rudder order (towards ``first``) happens at ``execute_time`` (s).  The heading
    change is measured from the heading at that moment (the IMO definition), or from the
    absolute heading ``reference_heading`` (rad) when given (Fossen's MSS uses 0).

    Examples
    --------
    >>> import numpy as np
    >>> ZigZag(np.radians(20), np.radians(10), first="port").label
    'zigzag_20_10_port'
    """

    rudder: float
    heading: float
    first: Side = "starboard"
    execute_time: float = 0.0
    reference_heading: float | None = None

    def __post_init__(self) -> None:
        positive(self.rudder, "zig-zag rudder angle", "angle (rad)")
        positive(self.heading, "zig-zag heading angle", "angle (rad)")
        side_sign(self.first)
        _check_execute_time(self.execute_time)

    @property
    def label(self) -> str:
        """A file-name friendly name, e.g. ``zigzag_20_20_starboard``."""
        return f"zigzag_{math.degrees(self.rudder):g}_{math.degrees(self.heading):g}_{self.first}"


INTERPOLATIONS: tuple[str, ...] = ("previous", "linear")


@dataclass(frozen=True, eq=False)
class RudderSequence:
    """An arbitrary rudder command time series, in the model's sign convention.

    Parameters
    ----------
    time : array_like, shape (n,)
        Strictly increasing times of the command samples, s, counted from ``execute_time``.
    command : array_like, shape (n,)
        Commanded rudder angle at those times, rad (model sign, as the ``delta_c`` column).
    interpolation : {"previous", "linear"}
        Between samples, hold the previous value (rudder orders) or interpolate linearly
        (a sampled command signal).  After the last sample its value is held.
    execute_time : float
        Time of the first sample, s; the command is zero before it.
    name : str
        Label used for file names.
    """

    time: NDArray[np.float64]
    command: NDArray[np.float64]
    interpolation: str = "previous"
    execute_time: float = 0.0
    name: str = "sequence"

    def __post_init__(self) -> None:
        time = np.array(self.time, dtype=float)
        command = np.array(self.command, dtype=float)
        if time.ndim != 1 or command.shape != time.shape or time.size == 0:
            raise InputError("rudder sequence time and command must be 1-D arrays of one length")
        if not (np.all(np.isfinite(time)) and np.all(np.isfinite(command))):
            raise InputError("rudder sequence contains NaN or infinite values")
        if np.any(np.diff(time) <= 0):
            raise InputError("rudder sequence time must be strictly increasing")
        if self.interpolation not in INTERPOLATIONS:
            raise InputError(
                f"interpolation must be one of {INTERPOLATIONS}, got {self.interpolation!r}"
            )
        _check_execute_time(self.execute_time)
        time.setflags(write=False)
        command.setflags(write=False)
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "command", command)

    @property
    def label(self) -> str:
        return self.name

    @classmethod
    def prbs(
        cls,
        amplitude: float,
        hold_time: float,
        duration: float,
        seed: int,
        execute_time: float = 0.0,
    ) -> RudderSequence:
        """A pseudo-random binary sequence of rudder orders +/- ``amplitude`` (rad).

        The sign is redrawn every ``hold_time`` seconds (kept with probability 1/2) over
        ``duration`` seconds, from ``numpy.random.default_rng(seed)``.
        """
        positive(amplitude, "PRBS amplitude", "angle (rad)")
        if not (hold_time > 0 and duration >= hold_time):
            raise InputError("PRBS needs hold_time > 0 and duration >= hold_time")
        rng = np.random.default_rng(seed)
        n = int(duration // hold_time)
        signs = np.where(rng.random(n) < 0.5, -1.0, 1.0)
        return cls(
            time=np.asarray(np.arange(n) * hold_time, dtype=np.float64),
            command=np.asarray(amplitude * signs, dtype=np.float64),
            execute_time=execute_time,
            name=f"prbs_{math.degrees(amplitude):g}_seed{seed}",
        )


Manoeuvre = Turning | ZigZag | RudderSequence


def paper_training_set(execute_time: float = 0.0) -> list[Manoeuvre]:
    """The seed paper's four training manoeuvres: 35 deg turn and 10/10, 15/15, 20/20 zig-zags.

    The paper does not say which way they go; here the turn is to starboard and every
    zig-zag's first execute is to starboard.
    """
    rad = math.radians
    return [
        Turning(rad(35), side="starboard", execute_time=execute_time),
        ZigZag(rad(10), rad(10), first="starboard", execute_time=execute_time),
        ZigZag(rad(15), rad(15), first="starboard", execute_time=execute_time),
        ZigZag(rad(20), rad(20), first="starboard", execute_time=execute_time),
    ]


def largest_rudder_command(manoeuvre: Manoeuvre) -> float:
    """The largest commanded rudder magnitude of a manoeuvre, rad."""
    if isinstance(manoeuvre, RudderSequence):
        return float(np.max(np.abs(manoeuvre.command)))
    return manoeuvre.rudder


def validate_against_limit(manoeuvre: Manoeuvre, max_angle: float) -> None:
    """Reject a manoeuvre whose rudder command exceeds the ship's limit ``max_angle`` (rad)."""
    largest = largest_rudder_command(manoeuvre)
    if largest > max_angle * (1 + 1e-12):
        raise InputError(
            f"rudder angle {math.degrees(largest):g} deg exceeds the ship's limit of "
            f"{math.degrees(max_angle):g} deg"
        )

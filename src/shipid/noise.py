"""Measurement noise for simulated trials: what a trial's sensors would have recorded.

Each measured channel (``x, y, psi, u, v, r, delta``) gets independent zero-mean Gaussian noise,
and optionally a constant bias and a linear drift drawn once per trial.  The commanded rudder
``delta_c`` and the time stamps stay exact, and ``U`` is recomputed from the noisy ``u, v``.

Two families:

* ``relative:K`` - the noise standard deviation of each motion channel (x, y, psi, u, v, r) is
  K times that channel's standard deviation over the trial (``relative:0.01`` is 1 %);
* ``sensor`` - absolute figures typical of full-scale trial instrumentation (:data:`SENSOR`);
  ``sensor+drift`` adds the constant biases and drift rates of :data:`SENSOR_DRIFT`.

Every draw comes from ``numpy.random.default_rng(seed)``: the same seed gives the same record,
bit for bit.

The other direction, the noise level *of* a record, is :func:`noise_sigma` (one signal) and
:func:`estimate_noise` (the motion channels of a trial): the one estimator shared by the
smoother (:mod:`shipid.identification.state_estimation`) and the output-error refinement.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.trial import COLUMNS, Trial

MEASURED: tuple[str, ...] = ("x", "y", "psi", "u", "v", "r", "delta")
MOTION: tuple[str, ...] = ("x", "y", "psi", "u", "v", "r")
"""The motion channels of a trial, in the order used by the smoother and the refinement."""

_MAD_TO_SIGMA = 1.4826 / math.sqrt(20.0)
"""Normalises the MAD of third differences of white noise (variance 20 sigma^2) to sigma."""

SENSOR: Mapping[str, float] = {
    "x": 0.5,  # m: marine DGPS, about 1 m (95 %); IMO MSC.114(73) requires 10 m (95 %)
    "y": 0.5,  # m
    "psi": math.radians(0.1),  # rad: fibre-optic gyro or GNSS compass, ~0.1 deg rms
    "u": 0.05,  # m/s: GNSS Doppler velocity, 0.02-0.1 m/s rms in receiver data sheets
    "v": 0.05,  # m/s
    "r": math.radians(0.02),  # rad/s: rate gyro of a motion reference unit
    "delta": math.radians(0.1),  # rad: rudder angle encoder resolution
}
"""Standard deviations of the white measurement noise of the ``sensor`` preset (SI units)."""

SENSOR_DRIFT: Mapping[str, tuple[float, float]] = {
    "psi": (math.radians(0.2), math.radians(0.001)),  # gyro settle error; drift rad/s
    "u": (0.02, 0.0),  # speed bias, m/s
    "v": (0.02, 0.0),
    "r": (math.radians(0.005), 0.0),  # rate gyro bias, rad/s
    "delta": (math.radians(0.5), 0.0),  # rudder zero offset, rad
}
"""(bias standard deviation, drift-rate standard deviation per second) of ``sensor+drift``."""


@dataclass(frozen=True)
class NoiseModel:
    """Per-channel noise: white noise, and a bias and linear drift drawn once per trial.

    Attributes
    ----------
    sigma : Mapping[str, float]
        Absolute white-noise standard deviation per channel (SI units), or ...
    relative : float or None
        ... if given, the white noise of each :data:`MOTION` channel is this fraction of the
        channel's standard deviation over the trial (``sigma`` is then ignored).
    drift : Mapping[str, tuple[float, float]]
        Per channel, standard deviations of a constant bias and of a drift rate (per s).
    """

    sigma: Mapping[str, float] = field(default_factory=dict)
    relative: float | None = None
    drift: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = sorted((set(self.sigma) | set(self.drift)) - set(MEASURED))
        if unknown:
            raise InputError(
                f"noise on unknown channel(s) {', '.join(unknown)}; "
                f"measured channels are {', '.join(MEASURED)}"
            )
        values = [*self.sigma.values(), *(v for pair in self.drift.values() for v in pair)]
        if self.relative is not None:
            values.append(self.relative)
        if not all(math.isfinite(v) and v >= 0 for v in values):
            raise InputError("noise levels must be finite and non-negative")

    def white_sigma(self, trial: Trial) -> dict[str, float]:
        """The white-noise standard deviation of each channel for this trial (SI units)."""
        if self.relative is None:
            return dict(self.sigma)
        return {c: self.relative * float(np.std(getattr(trial, c))) for c in MOTION}

    def apply(self, trial: Trial, seed: int) -> Trial:
        """A noisy copy of ``trial``; draws from ``numpy.random.default_rng(seed)``."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise InputError(f"noise seed must be an integer, got {seed!r}")
        rng = np.random.default_rng(seed)
        data = trial.data.copy()
        sigma = self.white_sigma(trial)
        elapsed = trial.t - trial.t[0]
        for channel in MEASURED:  # fixed order: the same seed gives the same record
            j = COLUMNS.index(channel)
            data[:, j] += rng.normal(0.0, sigma.get(channel, 0.0), len(trial))
            bias, rate = self.drift.get(channel, (0.0, 0.0))
            data[:, j] += rng.normal(0.0, bias) + rng.normal(0.0, rate) * elapsed
        u, v = data[:, COLUMNS.index("u")], data[:, COLUMNS.index("v")]
        data[:, COLUMNS.index("U")] = np.hypot(u, v)
        return Trial(data, name=trial.name)


def parse_noise(spec: str) -> NoiseModel:
    """A noise model from ``relative:K``, ``sensor`` or ``sensor+drift``.

    Raises
    ------
    InputError
        On an unknown spec or a level that is negative or not a number.
    """
    name, _, argument = spec.strip().partition(":")
    if name == "relative":
        try:
            level = float(argument)
        except ValueError:
            raise InputError(f"noise spec {spec!r}: 'relative:K' needs a number K") from None
        if not (math.isfinite(level) and level >= 0):
            raise InputError(f"noise spec {spec!r}: the level must be non-negative")
        return NoiseModel(relative=level)
    if name in ("sensor", "sensor+drift") and not argument:
        return NoiseModel(sigma=SENSOR, drift=SENSOR_DRIFT if name == "sensor+drift" else {})
    raise InputError(f"unknown noise spec {spec!r}; use relative:K, sensor or sensor+drift")


_SIGMA_UNITS: dict[str, dict[str, float]] = {
    "x": {"m": 1.0},
    "y": {"m": 1.0},
    "u": {"m/s": 1.0},
    "v": {"m/s": 1.0},
    "psi": {"rad": 1.0, "deg": math.pi / 180},
    "r": {"rad/s": 1.0, "deg/s": math.pi / 180},
}
"""Channels whose noise level can be given, and the units each accepts (factor to SI)."""


def parse_noise_sigma(spec: str) -> dict[str, float]:
    """Per-channel noise standard deviations from ``psi=0.1deg,r=0.02deg/s,x=0.5m`` (SI out).

    A number without a unit is SI (m, m/s, rad, rad/s).  Channels: x, y, u, v, psi, r.

    >>> parse_noise_sigma("psi=0.1deg, x=0.5")["x"]
    0.5
    """
    sigma: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in spec.split(","))):
        channel, equals, text = item.partition("=")
        channel = channel.strip()
        if not equals or channel not in _SIGMA_UNITS:
            raise InputError(
                f"noise sigma {item!r}: expected CHANNEL=VALUE[UNIT] with a channel of "
                f"{', '.join(_SIGMA_UNITS)}"
            )
        number = text.strip()
        unit = next(
            (u for u in sorted(_SIGMA_UNITS[channel], key=len, reverse=True) if number.endswith(u)),
            "",
        )
        try:
            value = float(number.removesuffix(unit)) * _SIGMA_UNITS[channel].get(unit, 1.0)
        except ValueError:
            units = ", ".join(_SIGMA_UNITS[channel])
            raise InputError(
                f"noise sigma {item!r}: not a number with a unit of {units} (or none: SI)"
            ) from None
        if not (math.isfinite(value) and value > 0) or channel in sigma:
            raise InputError(f"noise sigma {item!r}: give each channel once, a positive value")
        sigma[channel] = value
    if not sigma:
        raise InputError("noise sigma: give at least one CHANNEL=VALUE")
    return sigma


def noise_sigma(signal: NDArray[np.float64]) -> float:
    """White-noise standard deviation of a sampled signal from its third differences.

    Parameters
    ----------
    signal : ndarray, shape (n,), n >= 4

    Returns
    -------
    float
        ``1.4826 median|D^3 z - median D^3 z| / sqrt(20)``, units of the signal; floored at
        1e-12 times the signal's RMS so that a clean record still gives a proper filter.  A
        quantised record (values printed to a few digits: more than half of the third
        differences exactly zero, so their median says nothing) gives the RMS of the third
        differences over sqrt(20) instead: the level of its rounding error.
    """
    third = np.diff(signal, n=3)
    if np.mean(third == 0.0) > 0.5:
        spread = float(np.sqrt(np.mean(third * third)) / math.sqrt(20.0))
    else:
        spread = _MAD_TO_SIGMA * float(np.median(np.abs(third - np.median(third))))
    floor = 1e-12 * float(np.sqrt(np.mean(signal * signal))) + 1e-300
    return max(spread, floor)


def estimate_noise(trial: Trial) -> dict[str, float]:
    """:func:`noise_sigma` of each :data:`MOTION` channel of ``trial`` (SI units; psi unwrapped).

    Raises
    ------
    InputError
        If the trial has fewer than 8 samples.
    """
    if len(trial) < 8:
        raise InputError(f"trial {trial.name!r}: too short to estimate its noise")
    return {
        c: noise_sigma(np.unwrap(trial.psi) if c == "psi" else getattr(trial, c)) for c in MOTION
    }

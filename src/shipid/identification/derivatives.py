"""Acceleration estimators: time derivatives of sampled signals, selectable by name.

Every estimator takes the signals of one trial, shape (n, k), sampled uniformly every ``dt``
seconds, and returns a :class:`DerivativeEstimate`: the indices of the samples it keeps, the
signal values there and their time derivatives (units of the signal per second).  Estimators
never reach across the ends of a trial; a sample whose stencil would, is dropped:

============  ==========================================  ==============================
name          estimate at sample k                        samples dropped
============  ==========================================  ==============================
``euler``     (x[k+1] - x[k]) / dt, the paper's eq. (12)  the last one
``central``   (x[k+1] - x[k-1]) / (2 dt), 2nd order       the first and the last
``central4``  5-point stencil, 4th order                  two at each end
``savgol``    Savitzky-Golay: derivative of the           (window - 1) / 2 at each end
              least-squares polynomial of ``order``
              over a centred ``window``
``spline``    derivative of a cubic smoothing spline      ``trim`` at each end (default 3)
              with its penalty chosen by generalised
              cross-validation
============  ==========================================  ==============================

``kalman`` (:mod:`shipid.identification.state_estimation`, imported on first use) smooths the
kinematics with a Rauch-Tung-Striebel smoother.  An estimator reads the trial columns named by
its ``channels`` attribute (default ``("u", "v", "r")``) and returns values and rates of u, v, r.

The finite differences return the measured values at the kept samples.  ``savgol`` and
``spline`` return their own smoothed values when ``smooth_states`` is true (the default), so
that states and derivatives come from the same fit; this matters for noisy data, where the
regressors are noisy too.  The spline's natural end conditions bias the derivative in the last
few samples of a trial, hence its ``trim`` (on the paper's clean training set, least squares
after the spline has a worst coefficient error of 216 % with ``trim=0``, 62 % with 1, 11 % with 3).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.noise import noise_sigma


@dataclass(frozen=True)
class DerivativeEstimate:
    """Signals and their time derivatives at the samples an estimator keeps.

    Attributes
    ----------
    kept : ndarray of int, shape (m,)
        Indices of the kept samples in the trial, increasing.
    values : ndarray, shape (m, k)
        The signals there (measured, or the estimator's smoothed values).
    rates : ndarray, shape (m, k)
        Their time derivatives, signal units per second.
    """

    kept: NDArray[np.int64]
    values: NDArray[np.float64]
    rates: NDArray[np.float64]


class DerivativeEstimator(Protocol):
    """What :func:`shipid.identification.build_problem` needs from an estimator."""

    @property
    def min_samples(self) -> int:
        """Fewest samples a trial must have."""

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        """Derivatives of ``signals`` (shape (n, k)) sampled every ``dt`` seconds."""


def _stencil(
    signals: NDArray[np.float64], dt: float, offsets: tuple[int, ...], weights: tuple[float, ...]
) -> DerivativeEstimate:
    """Finite difference ``sum_j weights[j] x[k + offsets[j]] / dt`` at every sample it fits."""
    n = len(signals)
    first, last = -min(offsets), n - 1 - max(offsets)
    kept = np.arange(first, last + 1)
    rates = sum(w * signals[kept + o] for o, w in zip(offsets, weights, strict=True)) / dt
    return DerivativeEstimate(kept, signals[kept], np.asarray(rates))


@dataclass(frozen=True)
class ForwardDifference:
    """The paper's eq. (12): first order, O(dt) error."""

    min_samples: ClassVar[int] = 2

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        return _stencil(signals, dt, (0, 1), (-1.0, 1.0))


@dataclass(frozen=True)
class CentralDifference:
    """Second-order central difference, O(dt^2) error."""

    min_samples: ClassVar[int] = 3

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        return _stencil(signals, dt, (-1, 1), (-0.5, 0.5))


@dataclass(frozen=True)
class FivePointDifference:
    """Fourth-order central difference ``(x[k-2] - 8 x[k-1] + 8 x[k+1] - x[k+2]) / (12 dt)``."""

    min_samples: ClassVar[int] = 5

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        return _stencil(signals, dt, (-2, -1, 1, 2), (1 / 12, -8 / 12, 8 / 12, -1 / 12))


@dataclass(frozen=True)
class SavitzkyGolay:
    """Savitzky-Golay differentiation over a centred ``window`` (odd, samples) with a
    polynomial of ``order`` (``1 <= order < window``)."""

    window: int = 7
    order: int = 3
    smooth_states: bool = True

    def __post_init__(self) -> None:
        if not (self.window >= 3 and self.window % 2 == 1):
            raise InputError(f"savgol window must be an odd number >= 3, got {self.window}")
        if not 1 <= self.order < self.window:
            raise InputError(
                f"savgol order must be at least 1 and below the window {self.window}, "
                f"got {self.order}"
            )

    @property
    def min_samples(self) -> int:
        return self.window

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        from scipy.signal import savgol_filter

        half = self.window // 2
        kept = np.arange(half, len(signals) - half)
        rates = savgol_filter(signals, self.window, self.order, deriv=1, delta=dt, axis=0)
        values = (
            savgol_filter(signals, self.window, self.order, axis=0)
            if self.smooth_states
            else signals
        )
        return DerivativeEstimate(kept, values[kept], rates[kept])


LINEAR_FILTERS: tuple[type, ...] = (
    ForwardDifference,
    CentralDifference,
    FivePointDifference,
    SavitzkyGolay,
)
"""The estimators whose derivative is a fixed linear filter of the samples."""


def noise_share(
    estimator: DerivativeEstimator,
    signals: Sequence[NDArray[np.float64]],
    intervals: Sequence[float],
) -> NDArray[np.float64] | None:
    """The share of the estimated derivatives' variance that white measurement noise explains,
    per signal column, pooled over trials; None for an estimator that is not a fixed linear
    filter (:data:`LINEAR_FILTERS`).

    A trial's signals, shape (n, k), sampled every ``dt`` (s), carry white noise of standard
    deviation sigma (:func:`shipid.noise.noise_sigma`, per column), which the filter passes as
    ``sigma g / dt``, g its white-noise gain (the standard deviation of its derivative of unit
    white noise at dt = 1); the share is the summed noise variance over the summed variance
    of the estimated derivatives, shape (k,).
    """
    if not isinstance(estimator, LINEAR_FILTERS):
        return None
    white = np.random.default_rng(0).standard_normal((4096, 1))
    gain = float(np.std(estimator(white, 1.0).rates))
    noise = np.zeros(signals[0].shape[1])
    total = np.zeros_like(noise)
    for trial_signals, dt in zip(signals, intervals, strict=True):
        rates = estimator(trial_signals, dt).rates
        sigma = np.array([noise_sigma(column) for column in trial_signals.T])
        noise += len(rates) * (sigma * gain / dt) ** 2
        total += np.sum((rates - rates.mean(axis=0)) ** 2, axis=0)
    return noise / np.maximum(total, 1e-300)


@dataclass(frozen=True)
class SmoothingSpline:
    """Cubic smoothing spline per signal (``scipy.interpolate.make_smoothing_spline``);
    ``lam`` is its penalty (None: chosen by generalised cross-validation)."""

    lam: float | None = None
    trim: int = 3
    smooth_states: bool = True

    def __post_init__(self) -> None:
        if self.lam is not None and not (np.isfinite(self.lam) and self.lam >= 0):
            raise InputError(f"spline lam must be a non-negative number, got {self.lam!r}")
        if self.trim < 0:
            raise InputError(f"spline trim must be >= 0, got {self.trim}")

    @property
    def min_samples(self) -> int:
        return 2 * self.trim + 5

    def __call__(self, signals: NDArray[np.float64], dt: float) -> DerivativeEstimate:
        from scipy.interpolate import make_smoothing_spline

        t = dt * np.arange(len(signals))
        splines = [make_smoothing_spline(t, column, lam=self.lam) for column in signals.T]
        kept = np.arange(self.trim, len(signals) - self.trim)
        rates = np.column_stack([s.derivative()(t[kept]) for s in splines])
        values = (
            np.column_stack([s(t[kept]) for s in splines]) if self.smooth_states else signals[kept]
        )
        return DerivativeEstimate(kept, values, rates)


class Registry(Mapping[str, Callable[..., DerivativeEstimator]]):
    """Estimator classes by name.  An entry given as ``"module:Class"`` is imported on first
    lookup (the ``kalman`` smoother brings numba), so the registry lists every name without
    importing every estimator, and no module adds itself at import time."""

    def __init__(self, entries: Mapping[str, Callable[..., DerivativeEstimator] | str]) -> None:
        self._entries = dict(entries)

    def __getitem__(self, name: str) -> Callable[..., DerivativeEstimator]:
        entry = self._entries[name]
        if isinstance(entry, str):
            module, _, attribute = entry.partition(":")
            entry = getattr(importlib.import_module(module), attribute)
        return entry

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def name_of(self, kind: type) -> str | None:
        """The name ``kind`` is registered under (without importing any entry), or None."""
        path = f"{kind.__module__}:{kind.__qualname__}"
        return next((k for k, e in self._entries.items() if e is kind or e == path), None)


DERIVATIVES = Registry(
    {
        "euler": ForwardDifference,
        "central": CentralDifference,
        "central4": FivePointDifference,
        "savgol": SavitzkyGolay,
        "spline": SmoothingSpline,
        "kalman": "shipid.identification.state_estimation:KinematicSmoother",
    }
)
"""Estimator classes by the name the CLI and :func:`derivative_estimator` accept."""


def describe(estimator: DerivativeEstimator) -> str:
    """The estimator's registry name with its settings, e.g. ``"savgol(window=7, order=3)"``."""
    name = DERIVATIVES.name_of(type(estimator)) or type(estimator).__name__
    settings = repr(estimator).partition("(")[2].rstrip(")")
    return f"{name}({settings})" if settings else name


def derivative_estimator(name: str, **options: Any) -> DerivativeEstimator:
    """The estimator called ``name`` (a key of :data:`DERIVATIVES`), built with ``options``.

    Raises
    ------
    InputError
        For an unknown name (the message lists the valid ones) or an option it does not take.
    """
    if name not in DERIVATIVES:
        raise InputError(f"unknown derivative {name!r}; choose one of {', '.join(DERIVATIVES)}")
    try:
        return DERIVATIVES[name](**options)
    except TypeError as err:
        raise InputError(f"derivative {name!r}: {err}") from None

"""The regression problem of the paper's eqs. (9)-(15), built from trials and a ship.

For each equation the feature matrix has one column per term of the ship's model
(:mod:`shipid.model`; column ``u'^a v'^b r'^c delta^d`` for the exponents ``Term.powers``),
named after its coefficient, and the targets are the left-hand sides of eqs. (9)-(11)::

    X:  m11 u'dot                      u'dot = (du/dt) L / U_nd^2
    Y:  m22 v'dot + m23 r'dot          v'dot = (dv/dt) L / U_nd^2
    N:  m32 v'dot + m33 r'dot          r'dot = (dr/dt) L^2 / U_nd^2

with the mass matrix ``m`` of :attr:`shipid.ship.Ship.mass_matrix` (the "known beforehand"
masses and added masses) and everything nondimensionalised by the model's speed U_nd: the
instantaneous ``U = sqrt(u^2 + v^2)`` (computed from the same measured or smoothed ``u`` and
``v`` as the features; the trial's ``U`` column is not used) or the approach speed U0.
``u'`` is the perturbation ``(u - U0) / U_nd``.  Accelerations are estimated trial by trial
(:mod:`shipid.identification.derivatives`), so no difference ever spans two trials; the rows of
all trials are then stacked, and :attr:`RegressionProblem.trial_index` says which trial each
row came from.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError, non_negative
from shipid.identification.blas import one_blas_thread
from shipid.identification.derivatives import (
    DerivativeEstimator,
    derivative_estimator,
    describe,
    noise_share,
)
from shipid.model import ABKOWITZ_40, Model
from shipid.ship import Ship
from shipid.terms import EQUATIONS, Term
from shipid.trial import Trial, check_trial_data

SAMPLING_TOLERANCE = 1e-6
"""Largest relative deviation of a time step from the trial's median step."""

_DIFFERENTIATED = ("u", "v", "r")


def feature_matrix(
    terms: Sequence[Term],
    up: NDArray[np.float64],
    vp: NDArray[np.float64],
    rp: NDArray[np.float64],
    delta: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The columns of eq. (13), (14) or (15): one monomial per term of one equation.

    Parameters
    ----------
    terms : sequence of Term
        One equation's terms (:meth:`shipid.model.Model.terms_of`).
    up, vp, rp : ndarray, shape (n,)
        u', v', r' (:meth:`shipid.model.Model.primes`).
    delta : ndarray, shape (n,)
        Rudder angle, rad.

    Returns
    -------
    ndarray, shape (n, len(terms))
    """
    variables = (up, vp, rp, delta)
    return np.column_stack(
        [
            math.prod(
                (x**p for x, p in zip(variables, term.powers, strict=True) if p),
                start=np.ones_like(up),
            )
            for term in terms
        ]
    )


@dataclass(frozen=True, eq=False)
class RegressionProblem:
    """Feature matrices and targets of eqs. (9)-(15), stacked over trials.

    Attributes
    ----------
    features : Mapping[str, ndarray]
        Per equation ``"X"``, ``"Y"``, ``"N"``: shape (n, p) with p = 10, 15, 15.
    targets : Mapping[str, ndarray]
        Per equation: shape (n,), the left-hand sides of eqs. (9)-(11) (nondimensional).
    column_names : Mapping[str, tuple of str]
        Per equation: the coefficient each column multiplies.
    trial_index : ndarray of int, shape (n,)
        Position (in the list given to :func:`build_problem`) of the trial of each row.
    trial_names : tuple of str
        Name of each trial.
    derivative : str
        Description of the acceleration estimator used.
    model : Model
        The ship's model the columns belong to.
    """

    features: Mapping[str, NDArray[np.float64]]
    targets: Mapping[str, NDArray[np.float64]]
    column_names: Mapping[str, tuple[str, ...]]
    trial_index: NDArray[np.int64]
    trial_names: tuple[str, ...]
    derivative: str
    model: Model = ABKOWITZ_40
    _decompositions: dict[tuple[str, bool], tuple[NDArray, NDArray]] = field(
        init=False, default_factory=dict, repr=False
    )

    def select(self, trials: Sequence[int]) -> RegressionProblem:
        """The problem of some of its trials only (positions in :attr:`trial_names`), renumbered
        in the order given: the rows of those trials, as :func:`build_problem` would build them
        from those trials alone (every derivative estimator works trial by trial)."""
        parts = [np.flatnonzero(self.trial_index == i) for i in trials]
        rows = np.concatenate(parts)
        return replace(
            self,
            features={eq: matrix[rows] for eq, matrix in self.features.items()},
            targets={eq: target[rows] for eq, target in self.targets.items()},
            trial_index=np.concatenate([np.full(len(p), k) for k, p in enumerate(parts)]),
            trial_names=tuple(self.trial_names[i] for i in trials),
        )

    @property
    def n_samples(self) -> int:
        """Number of stacked rows."""
        return len(self.trial_index)

    def condition_number(self, equation: str, scaled: bool = True) -> float:
        """2-norm condition number of one equation's matrix, its columns scaled to unit norm
        (``scaled``) or as they are."""
        singular, _ = self._decomposition(equation, scaled)
        return float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf

    def _decomposition(
        self, equation: str, scaled: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Singular values and right singular vectors (``vt``) of one equation's matrix, its
        columns scaled to unit norm (``scaled``) or as they are; computed once per problem
        (every diagnostic uses them), on one BLAS thread (these thin SVDs run many times
        slower when their threads compete with others on a busy machine)."""
        key = (equation, scaled)
        if key not in self._decompositions:
            matrix = self.features[equation]
            if scaled:
                matrix = matrix / _column_norms(matrix)
            with one_blas_thread():
                _, singular, vt = np.linalg.svd(matrix, full_matrices=False)
            self._decompositions[key] = (singular, vt)
        return self._decompositions[key]

    def variance_inflation(self, equation: str) -> dict[str, float]:
        """Each column's variance inflation factor, ``1 / (1 - R_j^2)``.

        ``R_j^2`` is the uncentred coefficient of determination of column ``j`` regressed on the
        equation's other columns as they are (no intercept is added: the Y and N matrices carry
        their own constant column).  It is the factor by which collinearity inflates the
        variance of coefficient ``j``'s least-squares estimate, ``||x_j||^2 [(A'A)^-1]_jj``;
        ``inf`` for a column in the span of the others.
        """
        singular, vt = self._decomposition(equation, scaled=True)
        with np.errstate(divide="ignore"):
            inverse_squares = np.where(singular > 0, 1 / singular**2, np.inf)
        vif = (vt**2 * inverse_squares[:, None]).sum(axis=0)
        return dict(zip(self.column_names[equation], map(float, vif), strict=True))

    def diagnostics(self) -> dict[str, dict[str, Any]]:
        """Per equation: ``condition_number`` (unit-norm columns), ``condition_number_raw``
        and ``vif`` (column name -> variance inflation factor)."""
        return {
            eq: {
                "condition_number": self.condition_number(eq),
                "condition_number_raw": self.condition_number(eq, scaled=False),
                "vif": self.variance_inflation(eq),
            }
            for eq in EQUATIONS
        }

    def weak_columns(self, equation: str) -> tuple[str, ...]:
        """Coefficients of one equation the data cannot determine, most affected first.

        A column that is zero throughout, and the columns that carry (component of magnitude
        at least 0.3) a right singular vector of the unit-norm-column matrix whose singular
        value is below 1 / :data:`MAX_CONDITION` of the largest.
        """
        matrix = self.features[equation]
        norms = np.linalg.norm(matrix, axis=0)
        names = self.column_names[equation]
        zero = [name for name, norm in zip(names, norms, strict=True) if norm == 0]
        singular, vt = self._decomposition(equation, scaled=True)
        weak = vt[singular < singular[0] / MAX_CONDITION]
        weight = np.max(np.abs(weak), axis=0) if len(weak) else np.zeros(len(names))
        order = np.argsort(-weight)
        carried = [names[j] for j in order if weight[j] >= 0.3 and names[j] not in zero]
        return (*zero, *carried)

    def standard_errors(self, equation: str, values: Mapping[str, float]) -> dict[str, float]:
        """Least-squares standard errors of one equation's coefficients at ``values``.

        ``sigma^2 [(A'A)^-1]_jj`` with the residual variance ``sigma^2 = |b - A c|^2 / (n - p)``
        of the fit ``c`` (nondimensional, like the coefficients); ``inf`` for a coefficient
        the data cannot determine (rank-deficient ``A``).
        """
        matrix, target = self.features[equation], self.targets[equation]
        names = self.column_names[equation]
        residual = target - matrix @ np.array([values[name] for name in names])
        dof = max(len(target) - len(names), 1)
        variance = float(residual @ residual) / dof
        singular, vt = self._decomposition(equation, scaled=False)
        tiny = singular <= singular[0] * np.finfo(float).eps * max(matrix.shape)
        inverse = np.where(tiny, np.inf, 1 / np.where(tiny, 1.0, singular) ** 2)
        with np.errstate(invalid="ignore"):  # 0 * inf for columns outside a null direction
            spread = np.nansum(vt**2 * inverse[:, None], axis=0)
        return dict(zip(names, map(float, np.sqrt(variance * spread)), strict=True))


MAX_CONDITION = 1e6
"""Largest condition number (unit-norm columns) of an equation's matrix taken as determined:
beyond it a relative change of 1e-6 in the data (derivative errors alone are larger) can move
the estimate along the weak direction by its own size."""


def _column_norms(matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    norms = np.linalg.norm(matrix, axis=0)
    return np.where(norms > 0, norms, 1.0)


def build_problem(
    trials: Trial | Sequence[Trial],
    ship: Ship,
    derivative: str | DerivativeEstimator = "central4",
    approach_speeds: Sequence[float] | None = None,
    ignore_ends: float = 0.0,
) -> RegressionProblem:
    """Build the regression problem of eqs. (9)-(15) from one or more trials.

    Parameters
    ----------
    trials : Trial or sequence of Trial
        Uniformly sampled records, SI units and radians (``u`` the total surge speed).
    ship : Ship
        Supplies L (m), U0 (m/s), the mass matrix and the model (terms, speed scaling); its
        coefficients are not used.
    derivative : str or DerivativeEstimator
        A name of :data:`~shipid.identification.derivatives.DERIVATIVES` or an estimator.
    approach_speeds : sequence of float, optional
        Each trial's approach speed U0 (m/s) about which u' is taken (and which primes the
        variables under the reference scaling); default ``ship.U0`` for every trial.  Measured
        trials that start at slightly different speeds pass their own
        (:func:`shipid.validation.approach_speed`).
    ignore_ends : float
        Leave out the samples within this many seconds of either end of each trial: where
        velocities a smoother estimated from positions (:func:`shipid.io.import_trial`) rest
        on one side's samples only, and are least certain.

    Raises
    ------
    InputError
        On NaN or infinite values, time not strictly increasing or not uniformly sampled,
        implausible angle channels (:mod:`shipid.plausibility`), a trial too short for the
        estimator, fewer rows than coefficients, or a ship without usable masses; the message
        names the trial and column.
    """
    trials = [trials] if isinstance(trials, Trial) else list(trials)
    if not trials:
        raise InputError("no trials given")
    speeds = [ship.U0] * len(trials) if approach_speeds is None else list(approach_speeds)
    if len(speeds) != len(trials) or not all(math.isfinite(s) and s > 0 for s in speeds):
        raise InputError(f"need one positive approach speed per trial, got {speeds}")
    estimator = derivative_estimator(derivative) if isinstance(derivative, str) else derivative
    mass = _mass_matrix(ship)
    labels = tuple(trial.name or f"trial {i}" for i, trial in enumerate(trials))
    for trial, label in zip(trials, labels, strict=True):
        _check_trial(trial, label, estimator.min_samples, ship)
    ignore_ends = non_negative(ignore_ends, "ignore_ends (s)")
    parts = [
        _without_ends(_trial_rows(trial, ship, speed, mass, estimator), trial, ignore_ends, label)
        for trial, speed, label in zip(trials, speeds, labels, strict=True)
    ]
    n_rows = sum(len(part[2]) for part in parts)
    model = ship.model
    widest = max(len(model.terms_of(eq)) for eq in EQUATIONS)
    if n_rows < widest:
        raise InputError(
            f"{n_rows} usable samples for {widest} coefficients per equation: too few to identify"
        )
    return RegressionProblem(
        features={eq: np.vstack([part[0][eq] for part in parts]) for eq in EQUATIONS},
        targets={eq: np.concatenate([part[1][eq] for part in parts]) for eq in EQUATIONS},
        column_names={eq: tuple(t.name for t in model.terms_of(eq)) for eq in EQUATIONS},
        trial_index=np.concatenate([np.full(len(part[2]), i) for i, part in enumerate(parts)]),
        trial_names=labels,
        derivative=describe(estimator),
        model=model,
    )


def _trial_rows(
    trial: Trial,
    ship: Ship,
    approach_speed: float,
    mass: NDArray[np.float64],
    estimator: DerivativeEstimator,
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]], NDArray[np.int64]]:
    """Features and targets (per equation) of one trial, and the kept sample indices."""
    channels = getattr(estimator, "channels", _DIFFERENTIATED)
    signals = np.column_stack([getattr(trial, c) for c in channels])
    estimate = estimator(signals, _time_step(trial))
    u, v, r = estimate.values.T
    du, dv, dr = estimate.rates.T
    length, model = ship.L, ship.model
    up, vp, rp, speed = model.primes(u, v, r, approach_speed, length)
    delta = trial.delta[estimate.kept]
    speed_squared = speed * speed
    udot = du * length / speed_squared
    vdot = dv * length / speed_squared
    rdot = dr * length**2 / speed_squared
    targets = {
        "X": mass[0, 0] * udot,
        "Y": mass[1, 1] * vdot + mass[1, 2] * rdot,
        "N": mass[2, 1] * vdot + mass[2, 2] * rdot,
    }
    features = {eq: feature_matrix(model.terms_of(eq), up, vp, rp, delta) for eq in EQUATIONS}
    return features, targets, estimate.kept


def _without_ends(
    rows: tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]], NDArray[np.int64]],
    trial: Trial,
    seconds: float,
    label: str,
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]], NDArray[np.int64]]:
    """:func:`_trial_rows` without the samples within ``seconds`` of the trial's ends."""
    if seconds == 0:
        return rows
    features, targets, kept = rows
    t = trial.t[kept]
    inside = (t >= trial.t[0] + seconds) & (t <= trial.t[-1] - seconds)
    if not inside.any():
        span = float(trial.t[-1] - trial.t[0])
        raise InputError(
            f"{label}: ignoring {seconds:g} s at each end leaves none of its {span:g} s"
        )
    return (
        {eq: f[inside] for eq, f in features.items()},
        {eq: y[inside] for eq, y in targets.items()},
        kept[inside],
    )


def _time_step(trial: Trial) -> float:
    return float(np.mean(np.diff(trial.t)))


def _check_trial(trial: Trial, label: str, min_samples: int, ship: Ship) -> None:
    check_trial_data(trial.data, label, ship=ship)
    if len(trial) < min_samples:
        raise InputError(
            f"{label}: {len(trial)} samples, but the derivative estimator needs at least "
            f"{min_samples}"
        )
    steps = np.diff(trial.t)
    median = float(np.median(steps))
    deviation = np.abs(steps - median) / median
    if deviation.max() > SAMPLING_TOLERANCE:
        row = int(np.argmax(deviation)) + 1
        raise InputError(
            f"{label}: column 't' is not uniformly sampled (step {steps[row - 1]:.9g} s at row "
            f"{row}, median {median:.9g} s); resample the trial first (shipid resample), or "
            "import it with [time] rebuild = RATE (stamps printed rounded) or resample = RATE "
            "(a logger's uneven clock)"
        )


def _mass_matrix(ship: Ship) -> NDArray[np.float64]:
    """The ship's mass matrix, checked: finite, positive diagonal, invertible sway-yaw block."""
    try:
        mass = np.asarray(ship.mass_matrix, dtype=float)
    except (AttributeError, KeyError, TypeError) as err:
        raise InputError(
            f"ship {getattr(ship, 'name', '?')!r} lacks the masses and added masses the "
            f"regression needs ({err})"
        ) from None
    block = mass[1:, 1:]
    if not np.all(np.isfinite(mass)) or np.any(np.diag(mass) <= 0) or np.linalg.det(block) <= 0:
        raise InputError(
            f"ship {ship.name!r}: mass matrix {mass.tolist()} is not usable (needs finite "
            "values, a positive diagonal and an invertible sway-yaw block)"
        )
    return mass


MIN_RUDDER_SPAN = math.radians(1)
"""rad: the rudder must move over at least this range in the trials."""
MIN_YAW_RATE = 0.01
"""Nondimensional r' = r L / U the trials must exceed (99th percentile of |r'|) to count as
turning to a side."""


def check_identifiable(problem: RegressionProblem) -> list[str]:
    """Refuse a problem whose trials cannot determine the coefficients; return its warnings.

    Refused: a rudder that never moves (less than :data:`MIN_RUDDER_SPAN`), a ship that never
    turns (|r'| below :data:`MIN_YAW_RATE`), or an equation whose matrix is rank-deficient or
    worse conditioned than :data:`MAX_CONDITION` (:meth:`RegressionProblem.weak_columns`).
    Warned (returned): trials turning to one side only.

    Raises
    ------
    InputError
        Naming the coefficients that no trial excites and what the trials lack.
    """
    delta = _variable(problem, 3)
    yaw = _variable(problem, 2)
    span = float(np.ptp(delta))
    port, starboard = np.percentile(yaw, 1) < -MIN_YAW_RATE, np.percentile(yaw, 99) > MIN_YAW_RATE
    reasons = []
    if span < MIN_RUDDER_SPAN:
        reasons.append(
            f"the rudder never moves (delta spans {math.degrees(span):.2g} deg): "
            f"{_names_with(problem.model, 3)} cannot be identified"
        )
    if not (port or starboard):
        reasons.append(
            f"the ship never turns (|r'| stays below {MIN_YAW_RATE:g}): "
            f"{_names_with(problem.model, 1, 2)} cannot be identified"
        )
    sided = (
        [] if port == starboard else [f"no trial turns to {'port' if starboard else 'starboard'}"]
    )
    if not reasons:
        for equation in EQUATIONS:
            weak = problem.weak_columns(equation)
            if weak:
                condition = problem.condition_number(equation)
                reasons.append(
                    f"the {equation} equation is rank-deficient or nearly (condition number "
                    f"{condition:.3g} > {MAX_CONDITION:.0e}): the trials do not separate "
                    f"{', '.join(weak)}"
                )
    if reasons:
        raise InputError(
            "cannot identify the coefficients: "
            + "; ".join(reasons + sided)
            + ". Add trials that excite them: zig-zags and turns to both sides, several "
            "rudder angles, long enough to settle"
        )
    return [f"{side}: the terms even in v', r' and delta rest on one side only" for side in sided]


MAX_NOISE_SHARE = 0.1
"""Share of an estimated acceleration's variance that measurement noise may explain before
the regression is warned: the noise enters the regressors and the targets together."""


def check_noise(trials: Sequence[Trial], derivative: str | DerivativeEstimator) -> list[str]:
    """A warning when measurement noise makes up more than :data:`MAX_NOISE_SHARE` of an
    acceleration a differencing estimator gives (:func:`~shipid.identification.derivatives.
    noise_share`); for the estimators that model the noise (``kalman``, ``spline``), when it
    would for 5-point differences.  Either ends with :data:`UNCERTAINTY_CAVEAT`: the flags of
    such a fit understate how far off its coefficients may be.

    It differences the trials again rather than have every :class:`RegressionProblem` keep
    its trials' rates for it: 45 ms on the KVLCC2 case's 13 trials, once per warned fit."""
    estimator = derivative_estimator(derivative) if isinstance(derivative, str) else derivative
    channels = getattr(estimator, "channels", _DIFFERENTIATED)
    signals = [np.column_stack([getattr(trial, c) for c in channels]) for trial in trials]
    intervals = [trial.sample_interval for trial in trials]
    share = noise_share(estimator, signals, intervals)
    if share is None:  # a smoother that models the noise: what differencing would have seen
        raw = noise_share(derivative_estimator("central4"), signals, intervals)
        noisy = [] if raw is None else _noisy(channels, raw)
        if not noisy:
            return []
        return [
            f"the trials are noisy (measurement noise would make up {_listed(noisy)} of the "
            f"variance of 5-point differences); {describe(estimator)} smooths it, but "
            + UNCERTAINTY_CAVEAT
        ]
    noisy = _noisy(channels, share)
    if not noisy:
        return []
    return [
        f"measurement noise makes up much of the accelerations {describe(estimator)} estimates "
        f"({_listed(noisy)} of their variance; noise levels from the trials' third "
        "differences): the regression's coefficients are unreliable; use a derivative that "
        "models the noise (kalman) and the output-error refinement; and " + UNCERTAINTY_CAVEAT
    ]


UNCERTAINTY_CAVEAT = (
    "the standard errors and their flags measure the regression's scatter, not the bias that "
    "noise in its regressors (and any drift) leaves: a coefficient may be far off without a "
    "flag; judge the model by predicting trials it was not trained on (shipid validate)"
)
"""What the standard errors of a fit on noisy trials do not say (the noise warnings end with it)."""


def _noisy(channels: Sequence[str], share: NDArray[np.float64]) -> list[tuple[str, float]]:
    """The channels whose noise share exceeds :data:`MAX_NOISE_SHARE`, with their shares."""
    return [(c, float(v)) for c, v in zip(channels, share, strict=True) if v > MAX_NOISE_SHARE]


def _listed(noisy: list[tuple[str, float]]) -> str:
    return ", ".join(f"d{c}/dt {100 * value:.0f} %" for c, value in noisy)


def _variable(problem: RegressionProblem, position: int) -> NDArray[np.float64]:
    """The stacked values of u', v', r' or delta (``position`` 0-3), from the Y matrix."""
    powers = tuple(int(k == position) for k in range(4))
    for equation in EQUATIONS:
        terms = problem.model.terms_of(equation)
        column = next((j for j, term in enumerate(terms) if term.powers == powers), None)
        if column is not None:
            return problem.features[equation][:, column]
    raise InputError(f"model {problem.model.name!r} has no linear term in variable {position}")


def _names_with(model: Model, *positions: int) -> str:
    """The coefficients whose monomials contain one of the variables at ``positions``."""
    return ", ".join(term.name for term in model.terms if any(term.powers[k] for k in positions))

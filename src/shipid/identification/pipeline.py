"""One identification pipeline, from trials to coefficients, in one call.

:meth:`Pipeline.fit` runs, in this order: the approach speeds (the ship's U0 or each trial's
own), the regression problem with the chosen acceleration estimator, the identifiability check
(refusal, or an :class:`IdentifiabilityWarning` per doubtful input), the search of C and epsilon
or the fit with the given ones (and the drift remedy), the regression's standard errors, and
optionally the output-error refinement (kept only if it predicts left-out trials better) with
its Gauss-Newton uncertainty and a bootstrap over trials.  ``shipid identify``, the noise study
and the paper reproduction all run it.

The study's spec language, ``ESTIMATOR:DERIVATIVE[+REMEDY][+refine]``, names a pipeline
(:meth:`Pipeline.from_spec`, :attr:`Pipeline.label`): an estimator of
:data:`~shipid.identification.fit.METHODS`, a derivative of
:data:`~shipid.identification.derivatives.DERIVATIVES`, at most one remedy
(:func:`~shipid.identification.remedies.parse_remedy`) and ``refine`` for the refinement with
the default :class:`~shipid.identification.output_error.OutputErrorSettings`.

>>> import numpy as np, shipid
>>> ship = shipid.load_ship("mariner")
>>> manoeuvres = [shipid.ZigZag(np.radians(20), np.radians(20)), shipid.Turning(np.radians(35))]
>>> trials = shipid.simulate(ship, manoeuvres, duration=200, rate=2)
>>> pipeline = shipid.Pipeline.from_spec("ols:central4")
>>> pipeline.label
'ols:central4'
>>> result = pipeline.fit(trials, ship)
>>> summary = result.summary()  # errors against the ship's own coefficients, %
>>> bool(summary["median_error_pct"] < 0.5), summary["worst"]
(True, 'Y0uu')
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from shipid.errors import InputError, non_negative, positive
from shipid.executor import Executor
from shipid.identification.derivatives import DERIVATIVES, DerivativeEstimator, describe
from shipid.identification.fit import (
    METHODS,
    SVR_METHODS,
    Hyperparameter,
    check_settings,
    fit_problem,
    subset_regression,
)
from shipid.identification.output_error import OutputErrorSettings
from shipid.identification.regression import (
    RegressionProblem,
    build_problem,
    check_identifiable,
    check_noise,
)
from shipid.identification.remedies import Remedy, parse_remedy, refinement_basis
from shipid.identification.results import IdentifiedCoefficients
from shipid.identification.search import C_GRID, EPSILON_GRID, search_hyperparameters
from shipid.ship import Ship
from shipid.terms import EQUATIONS
from shipid.trial import Trial
from shipid.validation import (
    APPROACH_SPEED_TOLERANCE,
    approach_speed,
    check_approach,
    propeller_varies,
)

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from shipid.identification.output_error import Refinement

Progress = Callable[[str, int, int], None]
"""``progress(stage, done, total)``: a stage's description and its work done so far."""

SEARCH_STAGE = "leave-one-manoeuvre-out search"
REFINE_STAGE = "output-error refinement, fits done (all trials, then each left out)"
BOOTSTRAP_STAGE = "bootstrap over trials"


class IdentifiabilityWarning(UserWarning):
    """The trials determine the coefficients, but doubtfully (e.g. turns to one side only)."""


class RefinementFailed(InputError):
    """The output-error refinement stopped (a simulation diverged).

    Attributes
    ----------
    start : IdentifiedCoefficients
        The regression estimate the refinement started from, with its standard errors.
    """

    def __init__(self, message: str, start: IdentifiedCoefficients) -> None:
        super().__init__(message)
        self.start = start


@dataclass(frozen=True)
class SearchSettings:
    """The leave-one-manoeuvre-out search of C and epsilon per equation
    (:func:`~shipid.identification.search.search_hyperparameters`): its grids (user's units,
    C > 0, epsilon >= 0) and its local worker processes."""

    C_grid: tuple[float, ...] = C_GRID
    epsilon_grid: tuple[float, ...] = EPSILON_GRID
    n_jobs: int = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "C_grid", tuple(map(float, self.C_grid)))
        object.__setattr__(self, "epsilon_grid", tuple(map(float, self.epsilon_grid)))
        if not self.C_grid or not self.epsilon_grid:
            raise InputError("the search's C and epsilon grids must not be empty")
        for C in self.C_grid:
            positive(C, "search C")
        for epsilon in self.epsilon_grid:
            non_negative(epsilon, "search epsilon")
        Executor(n_jobs=self.n_jobs)  # validates n_jobs


@dataclass(frozen=True)
class BootstrapSettings:
    """A bootstrap over trials of the refinement: ``n_resamples`` (>= 2) output-error refits on
    trials drawn with replacement by ``numpy.random.default_rng(seed)``, on ``n_jobs`` workers."""

    n_resamples: int
    seed: int = 0
    n_jobs: int = 2

    def __post_init__(self) -> None:
        for name, least in (("n_resamples", 2), ("seed", 0), ("n_jobs", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise InputError(f"bootstrap {name} must be an integer >= {least}, got {value!r}")


@dataclass(frozen=True)
class Pipeline:
    """An identification method, from trials to coefficients (see the module docstring).

    Attributes
    ----------
    derivative : str or DerivativeEstimator
        A name of :data:`~shipid.identification.derivatives.DERIVATIVES` or an estimator.
    estimator : str
        A key of :data:`~shipid.identification.fit.METHODS`.
    remedy : str or Remedy, optional
        A drift remedy or its spec (``"none"`` for none); a spec's noise injection is seeded by
        :meth:`fit`'s ``seed``.
    search : SearchSettings, optional
        Choose C and epsilon per equation by search (SVR estimators, no remedy).
    refine : OutputErrorSettings, optional
        Refine by output error; a structured remedy's ties are kept.
    uncertainty : BootstrapSettings, optional
        Add bootstrap intervals to a kept refinement's uncertainty (needs ``refine``).
    C, epsilon : float or mapping of equation to float
        SVR hyperparameters when there is no search (user's units).
    approach : {"ship", "trial"}
        Expand every trial about the ship's U0, or about its own approach speed
        (:func:`shipid.validation.approach_speed`: measured trials, whose speeds differ).
    ignore_ends : float
        Seconds at either end of each trial the regression leaves out
        (:func:`~shipid.identification.regression.build_problem`).

    Raises
    ------
    InputError
        On an unknown name, a bad setting or settings that do not go together.
    """

    derivative: str | DerivativeEstimator = "central4"
    estimator: str = "svr"
    remedy: str | Remedy | None = None
    search: SearchSettings | None = None
    refine: OutputErrorSettings | None = None
    uncertainty: BootstrapSettings | None = None
    C: Hyperparameter = field(default=1e8, kw_only=True)
    epsilon: Hyperparameter = field(default=0.0, kw_only=True)
    approach: str = field(default="ship", kw_only=True)
    ignore_ends: float = field(default=0.0, kw_only=True)

    def __post_init__(self) -> None:
        if isinstance(self.derivative, str) and self.derivative not in DERIVATIVES:
            raise InputError(
                f"unknown derivative {self.derivative!r}; choose one of {', '.join(DERIVATIVES)}"
            )
        check_settings(self.estimator, self.C, self.epsilon)
        if isinstance(self.remedy, str) and parse_remedy(self.remedy) is None:
            object.__setattr__(self, "remedy", None)
        if self.search is not None and self.remedy is not None:
            raise InputError("the search tunes C and epsilon without a remedy: drop one of them")
        if self.search is not None and self.estimator not in SVR_METHODS:
            raise InputError(
                f"the search tunes C and epsilon of {' or '.join(SVR_METHODS)}, "
                f"not of {self.estimator!r}"
            )
        if self.uncertainty is not None and self.refine is None:
            raise InputError("the bootstrap resamples the refinement: give refine settings too")
        check_approach(self.approach)
        non_negative(self.ignore_ends, "ignore_ends")

    @classmethod
    def from_spec(cls, spec: str) -> Pipeline:
        """The pipeline of ``ESTIMATOR:DERIVATIVE[+REMEDY][+refine]`` (module docstring).

        Raises
        ------
        InputError
            On an unknown estimator, derivative or remedy, two remedies or two ``refine``.
        """
        head, *extras = spec.strip().split("+")
        estimator, _, derivative = head.partition(":")
        if estimator not in METHODS:
            raise InputError(
                f"method {spec!r}: unknown estimator {estimator!r}; use {list(METHODS)}"
            )
        if derivative not in DERIVATIVES:
            raise InputError(
                f"method {spec!r}: unknown derivative {derivative!r}; use {list(DERIVATIVES)}"
            )
        remedies = [extra for extra in extras if extra != "refine"]
        if len(remedies) > 1:
            raise InputError(f"method {spec!r}: at most one remedy, got {remedies}")
        if extras.count("refine") > 1:
            raise InputError(f"method {spec!r}: refine given twice")
        refine = OutputErrorSettings() if "refine" in extras else None
        return cls(derivative, estimator, remedies[0] if remedies else None, refine=refine)

    @property
    def label(self) -> str:
        """The spec of this pipeline, e.g. ``"svr:spline+structured+refine"`` (C, epsilon, the
        search, the approach speeds and the settings of the derivative, the refinement and the
        bootstrap are not part of it)."""
        derivative = self.derivative
        if not isinstance(derivative, str):
            derivative = describe(derivative).partition("(")[0]
        remedy = self.remedy if isinstance(self.remedy, str | None) else self.remedy.describe()
        extras = ([remedy] if remedy else []) + (["refine"] if self.refine else [])
        return "+".join([f"{self.estimator}:{derivative}", *extras])

    def fit(
        self,
        trials: Trial | Sequence[Trial],
        ship: Ship,
        *,
        seed: int = 0,
        progress: Progress | None = None,
        warn: bool = True,
    ) -> IdentifiedCoefficients:
        """Identify the ship model's coefficients from ``trials`` (SI units, radians).

        Parameters
        ----------
        trials : Trial or sequence of Trial
            At least two with ``refine``.
        ship : Ship
            Masses, rudder and model; its coefficients are the reference of the errors.
        seed : int
            Seed of a noise-injection remedy given by spec.
        progress : callable(stage, done, total), optional
            Told the work done in the search, the refinement and the bootstrap.
        warn : bool
            Warn (:class:`IdentifiabilityWarning`) about trials that determine the coefficients
            poorly; False for a caller that feeds such trials on purpose and scores the result
            (the noise study), without touching the process-wide warning filters, which other
            threads share.

        Raises
        ------
        InputError
            On bad trials, trials that cannot determine the coefficients (naming them), or too
            few trials to refine; :class:`RefinementFailed` (carrying the regression estimate)
            when a refinement simulation diverges.
        """
        trials = [trials] if isinstance(trials, Trial) else list(trials)
        if self.refine is not None and len(trials) < 2:
            raise InputError("refinement needs at least two trials (it is validated leave-one-out)")
        report = progress or _silent
        remedy = self._remedy(seed)
        speeds = self._speeds(trials)
        problem = build_problem(trials, ship, self.derivative, speeds, self.ignore_ends)
        if warn:
            notes = [note for trial in trials if (note := propeller_varies(trial)) is not None]
            notes += self._off_approach(trials, ship)
            for message in (
                check_identifiable(problem) + check_noise(trials, self.derivative) + notes
            ):
                warnings.warn(message, IdentifiabilityWarning, stacklevel=2)
        result, C, epsilon = self._regression(problem, ship, remedy, report)
        settings = {"approach_speed": self.approach, "ignore_ends_s": self.ignore_ends}
        result = replace(result, settings={**result.settings, **settings})
        result = result.with_regression_errors(
            {
                name: error
                for equation in EQUATIONS
                for name, error in problem.standard_errors(equation, result.values).items()
            }
        )
        if self.refine is None:
            return result
        regress = subset_regression(problem, trials, ship, self.estimator, C, epsilon, remedy)
        return self._refined(result, trials, ship, regress, refinement_basis(remedy), report)

    def _remedy(self, seed: int) -> Remedy | None:
        """The remedy object; a spec's noise injection seeded by ``seed``."""
        return parse_remedy(self.remedy, seed=seed) if isinstance(self.remedy, str) else self.remedy

    def _off_approach(self, trials: list[Trial], ship: Ship) -> list[str]:
        """Why expanding about the ship's U0 misleads: trials approaching at another speed
        (beyond :data:`shipid.validation.APPROACH_SPEED_TOLERANCE`); none for ``"trial"``."""
        if self.approach != "ship":
            return []
        notes = []
        for trial in trials:
            try:
                speed = approach_speed(trial)
            except InputError:  # never ordered: no approach (the fit says what is wrong)
                continue
            if abs(speed / ship.U0 - 1.0) > APPROACH_SPEED_TOLERANCE:
                notes.append(
                    f"trial {trial.name!r} approaches at {speed:.4g} m/s, but the model is "
                    f"expanded about the ship's U0 of {ship.U0:.4g} m/s: check U0 (m/s) or "
                    "expand each trial about its own (--approach-speed trial)"
                )
        return notes

    def _speeds(self, trials: list[Trial]) -> list[float] | None:
        if self.approach == "ship":
            return None
        return [approach_speed(trial) for trial in trials]

    def _regression(
        self, problem: RegressionProblem, ship: Ship, remedy: Remedy | None, report: Progress
    ) -> tuple[IdentifiedCoefficients, Hyperparameter, Hyperparameter]:
        """The regression estimate with the C and epsilon it used (searched or given)."""
        if self.search is None:
            result = fit_problem(problem, ship, self.estimator, self.C, self.epsilon, remedy=remedy)
            return result, self.C, self.epsilon
        found = search_hyperparameters(
            problem,
            self.estimator,
            self.search.C_grid,
            self.search.epsilon_grid,
            n_jobs=self.search.n_jobs,
            progress=lambda done, total: report(SEARCH_STAGE, done, total),
        )
        result = fit_problem(
            problem,
            ship,
            self.estimator,
            found.C,
            found.epsilon,
            settings={"search": "leave-one-manoeuvre-out"},
        )
        return result, found.C, found.epsilon

    def _refined(
        self,
        start: IdentifiedCoefficients,
        trials: list[Trial],
        ship: Ship,
        regress: Callable[[list[Trial]], IdentifiedCoefficients],
        basis: NDArray[np.float64] | None,
        report: Progress,
    ) -> IdentifiedCoefficients:
        """The kept refinement with its uncertainty, or the start it was rejected for."""
        from shipid.identification.uncertainty import attach, gauss_newton, with_bootstrap

        assert self.refine is not None
        settings = replace(self.refine, approach_speed=self.approach)  # as the regression's
        try:
            refinement = _refine(
                start,
                trials,
                ship,
                regress,
                basis,
                settings,
                lambda done, total: report(REFINE_STAGE, done, total),
            )
        except InputError as error:
            raise RefinementFailed(str(error), start) from error
        if not refinement.accepted:
            return refinement.result
        uncertainty = gauss_newton(refinement.fit)
        if self.uncertainty is not None:
            stage = f"{BOOTSTRAP_STAGE} ({self.uncertainty.n_resamples} resamples)"
            report(stage, 0, 1)
            samples = _bootstrap(start, trials, ship, basis, settings, self.uncertainty)
            report(stage, 1, 1)
            uncertainty = with_bootstrap(uncertainty, samples)
        return attach(refinement.result, uncertainty)


def _silent(stage: str, done: int, total: int) -> None:
    """The progress callback that reports nothing."""


def _refine(
    start: IdentifiedCoefficients,
    trials: list[Trial],
    ship: Ship,
    regress: Callable[[list[Trial]], IdentifiedCoefficients],
    basis: NDArray[np.float64] | None,
    settings: OutputErrorSettings,
    progress: Callable[[int, int], None],
) -> Refinement:
    """The output-error refinement of ``start`` with ``settings``."""
    from shipid.identification.output_error import refine

    return refine(
        start, trials, ship, regress=regress, basis=basis, settings=settings, progress=progress
    )


def _bootstrap(
    start: IdentifiedCoefficients,
    trials: list[Trial],
    ship: Ship,
    basis: NDArray[np.float64] | None,
    settings: OutputErrorSettings,
    resampling: BootstrapSettings,
) -> NDArray[np.float64]:
    """Refits from ``start`` on resampled trials, shape (n_resamples, n_coefficients)."""
    from shipid.identification.uncertainty import bootstrap

    return bootstrap(
        start.vector(),
        trials,
        ship,
        n_resamples=resampling.n_resamples,
        seed=resampling.seed,
        settings=settings,
        n_jobs=resampling.n_jobs,
        basis=basis,
    )

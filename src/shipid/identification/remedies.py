"""The literature's remedies for parameter drift, as transforms of the regression problem.

A remedy takes the :class:`~shipid.identification.regression.RegressionProblem` of eqs. (9)-(15)
and returns the problem the estimator is fitted to, together with a function that turns the
coefficients fitted on it back into all 40 named coefficients.  :func:`fit_problem
<shipid.identification.fit.fit_problem>` applies it (``remedy=``), so every estimator and
derivative estimator combines with every remedy.  Specs (:func:`parse_remedy`, the CLI's
``--remedy``):

==========================  =====================================================================
spec                        transform
==========================  =====================================================================
``noise-injection[:K]``     :class:`NoiseInjection`: Gaussian noise of K (default 0.01) times each
                            non-constant feature column's RMS added to the features; seeded.
                            Zhang & Zou (2011), J. Hydrodynamics 23:353-360.
``difference``              :class:`Difference`: regress differences of successive samples within
                            each trial.  Luo, Guedes Soares & Zou (2016), J. Offshore Mech.
                            Arct. Eng. 138:031101.
``structured[:TIES]``       :class:`Structured`: a reduced parameter vector with the ties
                            ``name = factor * other`` (comma-separated, e.g.
                            ``structured:Yvu=Yv,Yud=2*Yd``), or the :data:`MARINER_PMM_TIES`
                            preset when no ties are given.
==========================  =====================================================================

Ridge regression with cross-validated strength (Xu, Hassani & Guedes Soares 2019), the fourth
remedy of the literature, is the estimator ``method="ridge"`` (sklearn ``RidgeCV``, strength by
efficient leave-one-out cross-validation): it is a change of estimator, not of the problem.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.identification.regression import RegressionProblem
from shipid.terms import COEFFICIENT_NAMES, EQUATIONS, TERMS

Expand = Callable[[Mapping[str, float]], dict[str, float]]
"""Maps the coefficients fitted on a transformed problem to all 40 named coefficients."""


class Remedy(Protocol):
    """A transform of the regression problem (see the module docstring)."""

    def apply(self, problem: RegressionProblem) -> tuple[RegressionProblem, Expand]:
        """The problem to fit, and the map from its fitted coefficients to all 40."""

    def describe(self) -> str:
        """The remedy's spec with its settings, for the result's ``settings``."""


def _identity(values: Mapping[str, float]) -> dict[str, float]:
    return dict(values)


@dataclass(frozen=True)
class NoiseInjection:
    """Noise injection into the training features (Zhang & Zou 2011).

    Every feature column that is not constant gets independent Gaussian noise of standard
    deviation ``level`` times the column's root mean square; the targets and the constant
    columns (Y0, N0) stay as they are.  In expectation the normal matrix becomes
    ``A'A + n diag(level^2 rms_j^2)``: a ridge penalty in standardised columns, which lowers the
    collinearity and biases the coefficients towards zero.

    Attributes
    ----------
    level : float
        Noise standard deviation relative to each column's RMS, >= 0.
    seed : int
        Seed of ``numpy.random.default_rng``; equations are drawn in the order X, Y, N.
    """

    level: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.level) and 0 <= self.level <= 1):
            raise InputError(
                f"noise-injection level must be a fraction of the features' RMS in [0, 1] "
                f"(0.01: 1 %), got {self.level!r}"
            )

    def apply(self, problem: RegressionProblem) -> tuple[RegressionProblem, Expand]:
        """Features plus seeded noise; coefficients map back unchanged."""
        rng = np.random.default_rng(self.seed)
        features = {eq: self._noisy(problem.features[eq], rng) for eq in EQUATIONS}
        return replace(problem, features=features), _identity

    def _noisy(self, matrix: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.float64]:
        rms = np.sqrt(np.mean(matrix * matrix, axis=0))
        varying = np.ptp(matrix, axis=0) > 0
        sigma = np.where(varying, self.level * rms, 0.0)
        return matrix + rng.normal(size=matrix.shape) * sigma

    def describe(self) -> str:
        return f"noise-injection(level={self.level:g}, seed={self.seed})"


@dataclass(frozen=True)
class Difference:
    """The difference method (Luo, Guedes Soares & Zou 2016).

    Each row ``k`` of features and targets is replaced by row ``k + 1`` minus row ``k`` of the
    same trial (no difference spans two trials; each trial loses one row).  A constant bias of
    the targets (e.g. a sensor offset in the accelerations) cancels, and the differenced
    columns of v and r are far less correlated than v and r themselves.  The constant
    columns (Y0, N0) would difference to zero and are left out of the fit; their coefficients are
    recovered afterwards as the mean residual of the *undifferenced* equation given the other
    fitted coefficients.
    """

    def apply(self, problem: RegressionProblem) -> tuple[RegressionProblem, Expand]:
        """Differenced problem without the constant columns; the expand step restores them."""
        index = problem.trial_index
        later = np.flatnonzero(index[1:] == index[:-1]) + 1
        features, names = {}, {}
        for eq in EQUATIONS:
            varying = [
                j for j in range(len(problem.column_names[eq])) if j not in _constant(problem, eq)
            ]
            matrix = problem.features[eq][:, varying]
            features[eq] = matrix[later] - matrix[later - 1]
            names[eq] = tuple(problem.column_names[eq][j] for j in varying)
        differenced = replace(
            problem,
            features=features,
            targets={
                eq: problem.targets[eq][later] - problem.targets[eq][later - 1] for eq in EQUATIONS
            },
            column_names=names,
            trial_index=index[later],
        )
        return differenced, lambda values: _restore_constants(problem, values)

    def describe(self) -> str:
        return "difference"


def _constant(problem: RegressionProblem, equation: str) -> list[int]:
    """Indices of the columns of ``equation`` that are constant (Y0, N0)."""
    matrix = problem.features[equation]
    return [j for j in range(matrix.shape[1]) if np.ptp(matrix[:, j]) == 0]


def _restore_constants(problem: RegressionProblem, values: Mapping[str, float]) -> dict[str, float]:
    """Set the coefficient of each constant column to the mean undifferenced residual."""
    restored = dict(values)
    for eq in EQUATIONS:
        matrix, names = problem.features[eq], problem.column_names[eq]
        constant = _constant(problem, eq)
        others = [j for j in range(matrix.shape[1]) if j not in constant]
        residual = problem.targets[eq] - matrix[:, others] @ [values[names[j]] for j in others]
        for j in constant:
            restored[names[j]] = float(np.mean(residual) / matrix[0, j])
    return restored


@dataclass(frozen=True)
class Tie:
    """``name = factor * other``: ``name`` is not fitted, its column is folded into ``other``."""

    name: str
    factor: float
    other: str


def _sway_yaw_ties(equation: str) -> tuple[Tie, ...]:
    e = equation
    return (
        Tie(f"{e}vu", 1.0, f"{e}v"),
        Tie(f"{e}ru", 1.0, f"{e}r"),
        Tie(f"{e}ud", 2.0, f"{e}d"),
        Tie(f"{e}uud", 1.0, f"{e}d"),
        Tie(f"{e}0u", 2.0, f"{e}0"),
        Tie(f"{e}0uu", 1.0, f"{e}0"),
    )


MARINER_PMM_TIES: tuple[Tie, ...] = _sway_yaw_ties("Y") + _sway_yaw_ties("N")
"""The ``structured`` preset: Yvu = Yv, Yru = Yr, Yud = 2 Yd, Yuud = Yd, Y0u = 2 Y0,
Y0uu = Y0, and the same in N (12 ties, 28 free coefficients).

These ties hold *exactly* for the Mariner's PMM coefficient set (Chislett & Strom-Tejsen 1965,
``mariner.toml``), because that set was itself built with them; they follow from writing the
sway-yaw forces in terms of the total speed.  For another ship they are an assumption, and a
wrong tie biases every coefficient it touches: give your own ties instead.
"""


@dataclass(frozen=True)
class Structured:
    """A structured (reduced) parameter vector: coefficients tied as ``name = factor * other``.

    For each tie the column of ``name`` times ``factor`` is added to the column of ``other``
    and the column of ``name`` is removed, so the regression fits fewer, better-conditioned
    columns; afterwards ``name`` is set to ``factor`` times the fitted ``other``.  Parameter
    vector restructuring as reviewed by the drift literature (see the notes); the
    Mariner preset is :data:`MARINER_PMM_TIES`.

    Attributes
    ----------
    ties : tuple of Tie
        Both names of a tie in one equation; no name tied twice, and no tied name used as
        the ``other`` of a tie.
    """

    ties: tuple[Tie, ...] = MARINER_PMM_TIES

    def __post_init__(self) -> None:
        equation = {term.name: term.equation for term in TERMS}
        tied = [tie.name for tie in self.ties]
        for tie in self.ties:
            for name in (tie.name, tie.other):
                if name not in equation:
                    raise InputError(f"tie {_show(tie)}: unknown coefficient {name!r}")
            if equation[tie.name] != equation[tie.other] or tie.name == tie.other:
                raise InputError(f"tie {_show(tie)}: needs two coefficients of one equation")
            if not np.isfinite(tie.factor):
                raise InputError(f"tie {_show(tie)}: the factor must be a finite number")
            if tied.count(tie.name) > 1 or tie.other in tied:
                raise InputError(
                    f"tie {_show(tie)}: a coefficient may be tied once, and not to a tied one"
                )

    def apply(self, problem: RegressionProblem) -> tuple[RegressionProblem, Expand]:
        """Folded columns; the expand step sets every tied coefficient from its partner."""
        features, names = {}, {}
        for eq in EQUATIONS:
            columns = dict(zip(problem.column_names[eq], problem.features[eq].T, strict=True))
            for tie in self.ties:
                if tie.name in columns:
                    columns[tie.other] = columns[tie.other] + tie.factor * columns.pop(tie.name)
            names[eq] = tuple(columns)
            features[eq] = np.column_stack(list(columns.values()))
        reduced = replace(problem, features=features, column_names=names)
        return reduced, self._expand

    def _expand(self, values: Mapping[str, float]) -> dict[str, float]:
        expanded = dict(values)
        for tie in self.ties:
            expanded[tie.name] = tie.factor * values[tie.other]
        return expanded

    def basis(self) -> NDArray[np.float64]:
        """The map from the free coefficients to all 40, shape (40, n_free), term order.

        Column ``k`` is the unit vector of the ``k``-th untied coefficient plus ``factor``
        times the unit vector of every coefficient tied to it, so ``basis @ free`` satisfies
        every tie (used by the output-error refinement to stay in the reduced space).
        """
        index = {name: i for i, name in enumerate(COEFFICIENT_NAMES)}
        tied = {tie.name for tie in self.ties}
        free = [name for name in COEFFICIENT_NAMES if name not in tied]
        basis = np.zeros((len(COEFFICIENT_NAMES), len(free)))
        for k, name in enumerate(free):
            basis[index[name], k] = 1.0
        for tie in self.ties:
            basis[index[tie.name], free.index(tie.other)] = tie.factor
        return basis

    def describe(self) -> str:
        if self.ties == MARINER_PMM_TIES:
            return "structured(mariner-pmm)"
        return "structured(" + ", ".join(map(_show, self.ties)) + ")"


def refinement_basis(remedy: Remedy | None) -> NDArray[np.float64] | None:
    """The coefficient basis an output-error refinement of ``remedy``'s estimate keeps:
    :meth:`Structured.basis` for a structured remedy, else ``None`` (all 40 free)."""
    return remedy.basis() if isinstance(remedy, Structured) else None


def _show(tie: Tie) -> str:
    return f"{tie.name} = {tie.factor:g} * {tie.other}"


_TIE = re.compile(r"^\s*(\w+)\s*=\s*(?:([-+0-9.eE]+)\s*\*\s*)?(\w+)\s*$")


def parse_ties(text: str) -> tuple[Tie, ...]:
    """Ties from ``"Yvu = Yv, Yud = 2 * Yd"`` (comma-separated; the factor defaults to 1).

    Raises
    ------
    InputError
        On a tie that does not read ``name = [factor *] other``.
    """
    ties = []
    for part in text.split(","):
        match = _TIE.match(part)
        if match is None:
            raise InputError(f"tie {part.strip()!r}: write it as 'name = factor * other'")
        name, factor, other = match.groups()
        try:
            ties.append(Tie(name, float(factor) if factor else 1.0, other))
        except ValueError:
            raise InputError(f"tie {part.strip()!r}: {factor!r} is not a number") from None
    return tuple(ties)


REMEDIES: tuple[str, ...] = ("noise-injection", "difference", "structured")
"""Names :func:`parse_remedy` accepts (``none`` stands for no remedy)."""


def parse_remedy(spec: str, seed: int = 0) -> Remedy | None:
    """The remedy of a spec (see the module docstring); ``None`` for ``"none"``.

    Parameters
    ----------
    spec : str
        ``none``, ``noise-injection[:K]``, ``difference`` or ``structured[:TIES]``.
    seed : int
        Seed of the noise injection.

    Raises
    ------
    InputError
        On an unknown name or a bad argument.
    """
    name, _, argument = spec.strip().partition(":")
    if name == "none" and not argument:
        return None
    if name == "noise-injection":
        try:
            level = float(argument) if argument else NoiseInjection.level
        except ValueError:
            raise InputError(f"remedy {spec!r}: 'noise-injection:K' needs a number K") from None
        return NoiseInjection(level=level, seed=seed)
    if name == "difference" and not argument:
        return Difference()
    if name == "structured":
        return Structured(parse_ties(argument)) if argument else Structured()
    raise InputError(f"unknown remedy {spec!r}; choose none or one of {', '.join(REMEDIES)}")

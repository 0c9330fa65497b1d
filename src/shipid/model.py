"""Manoeuvring models: a term set and the speed that nondimensionalises it.

A :class:`Model` is what a ship's hydrodynamic coefficients mean: which monomials of the primed
motion variables each of the X, Y, N equations holds (:class:`shipid.terms.Term`), and which
speed ``U_nd`` makes them primed.  The simulator, the regression, the results and the remedies
take the coefficient names, their order and the scaling from the ship's model, never from a
global table.

Speed scaling (``speed_scaling``):

* ``"instantaneous"``: U_nd = U = sqrt(u^2 + v^2), the paper's and the Mariner's choice;
  u' = (u - U0)/U, v' = v/U, r' = r L/U, forces X = X' (0.5 rho L^2 U^2).  Singular as U -> 0,
  and u' runs away (u' -> -inf) when a tight turn loses most of its speed.
* ``"reference"``: U_nd = U0, the approach speed: u' = (u - U0)/U0, v' = v/U0, r' = r L/U0,
  X = X' (0.5 rho L^2 U0^2).  The polynomial is then Abkowitz's original Taylor expansion in the
  dimensional velocities: the U^2 scaling of a lift force is carried by its u-terms
  (Yv U v = Yv U0 v + Yv du v), a constant-rpm propeller's thrust minus resistance is a quadratic
  in u, and nothing is singular at low speed.  Use it for ships whose turns lose much speed.

Term names encode their monomial: the equation letter, then one letter per factor
(``u``, ``v``, ``r``, ``d`` for delta), so ``"Yvvr"`` is v'^2 r' in the sway equation; a ``0``
after the equation letter marks the asymmetry terms (``"N0"`` constant, ``"N0u"`` u').
:func:`term_from_name` reads any such name, so a ship file can list its own term set.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from shipid.errors import InputError
from shipid.terms import EQUATIONS, TERMS, VARIABLES, Term, kernel_tables

SpeedScaling = Literal["instantaneous", "reference"]
SPEED_SCALINGS: tuple[str, ...] = ("instantaneous", "reference")

_FACTOR_LETTERS = {"u": 0, "v": 1, "r": 2, "d": 3}


def term_from_name(name: str) -> Term:
    """The :class:`~shipid.terms.Term` a coefficient name stands for (see the module docstring).

    >>> term_from_name("Nvvr").powers
    (0, 2, 1, 0)
    """
    if len(name) < 2 or name[0] not in EQUATIONS:
        raise InputError(
            f"coefficient name {name!r} must start with X, Y or N and name at least one factor"
        )
    known = {term.name: term for term in TERMS}
    if name in known:
        return known[name]
    factors = name[1:].removeprefix("0")
    powers = [0, 0, 0, 0]
    for letter in factors:
        if letter not in _FACTOR_LETTERS:
            raise InputError(
                f"coefficient name {name!r}: unknown factor {letter!r} "
                "(use u, v, r, d for delta, and a leading 0 for asymmetry terms)"
            )
        powers[_FACTOR_LETTERS[letter]] += 1
    if not any(powers) and not name[1:].startswith("0"):
        raise InputError(f"coefficient name {name!r}: a constant term is written {name[0]}0")
    monomial = " ".join(
        f"{var}'^{p}" if p > 1 else f"{var}'" for var, p in zip(VARIABLES, powers, strict=True) if p
    )
    p0, p1, p2, p3 = powers
    return Term(name, name[0], (p0, p1, p2, p3), f"coefficient of {monomial or 'a constant'}")


@dataclass(frozen=True)
class Model:
    """A term set with its speed scaling.

    Attributes
    ----------
    name : str
        Registry name (``"abkowitz-40"``) or ``"custom"``.
    terms : tuple of Term
        X terms, then Y, then N; each equation's terms in their column order.
    speed_scaling : {"instantaneous", "reference"}
        The speed that nondimensionalises the motion variables and forces.
    description : str
        One line for people.
    """

    name: str
    terms: tuple[Term, ...]
    speed_scaling: SpeedScaling
    description: str = ""

    def __post_init__(self) -> None:
        if self.speed_scaling not in SPEED_SCALINGS:
            raise InputError(
                f"model {self.name!r}: speed_scaling {self.speed_scaling!r} is not one of "
                f"{', '.join(SPEED_SCALINGS)}"
            )
        order = [EQUATIONS.index(term.equation) for term in self.terms]
        if order != sorted(order):
            raise InputError(f"model {self.name!r}: terms must be ordered X, then Y, then N")
        seen: dict[tuple[str, tuple[int, ...]], str] = {}
        for term in self.terms:
            key = (term.equation, term.powers)
            if key in seen:
                raise InputError(
                    f"model {self.name!r}: {term.name} and {seen[key]} are the same monomial"
                )
            seen[key] = term.name
        for equation in EQUATIONS:
            if not self.terms_of(equation):
                raise InputError(f"model {self.name!r} has no term in the {equation} equation")

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        """The coefficient names in vector order."""
        return tuple(term.name for term in self.terms)

    @property
    def n_coefficients(self) -> int:
        return len(self.terms)

    def terms_of(self, equation: str) -> tuple[Term, ...]:
        """The terms of one equation (``"X"``, ``"Y"`` or ``"N"``) in column order."""
        if equation not in EQUATIONS:
            raise ValueError(f"unknown equation {equation!r}; expected one of {EQUATIONS}")
        return tuple(term for term in self.terms if term.equation == equation)

    def vector(self, values: Mapping[str, float], what: str = "coefficients") -> NDArray:
        """The values of every coefficient name as a vector, shape (n_coefficients,).

        Raises :class:`InputError` naming the missing and the unknown names.
        """
        names = self.coefficient_names
        missing = [name for name in names if name not in values]
        unknown = sorted(set(values) - set(names))
        if missing or unknown:
            parts = [f"missing {', '.join(missing)}"] if missing else []
            parts += [f"not in the model: {', '.join(unknown)}"] if unknown else []
            raise InputError(f"{what} do not match model {self.name!r}: {'; '.join(parts)}")
        return np.array([float(values[name]) for name in names])

    def speed_nd(
        self, u: NDArray[np.float64], v: NDArray[np.float64], U0: float
    ) -> NDArray[np.float64]:
        """The nondimensionalising speed U_nd (m/s) at each sample, shape of ``u``."""
        if self.speed_scaling == "reference":
            return np.full(np.shape(u), float(U0))
        return np.hypot(u, v)

    def primes(
        self,
        u: NDArray[np.float64],
        v: NDArray[np.float64],
        r: NDArray[np.float64],
        U0: float,
        L: float,
    ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """``(u', v', r', U_nd)`` of total surge speed u, sway v (m/s) and yaw rate r (rad/s)."""
        speed = self.speed_nd(u, v, U0)
        return (u - U0) / speed, v / speed, r * L / speed, speed

    def kernel_tables(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Exponents, shape (n, 4), and equation index 0/1/2, shape (n,), for the kernels."""
        return kernel_tables(self.terms)

    def to_spec(self) -> dict[str, Any]:
        """``{name, speed_scaling, terms}``: what :func:`model_from_spec` reads back."""
        return {
            "name": self.name,
            "speed_scaling": self.speed_scaling,
            "terms": list(self.coefficient_names),
        }

    def describe(self) -> str:
        counts = ", ".join(f"{len(self.terms_of(eq))} {eq}" for eq in EQUATIONS)
        return f"{self.name} ({counts} terms, {self.speed_scaling} speed scaling)"


ABKOWITZ_40 = Model(
    "abkowitz-40",
    TERMS,
    "instantaneous",
    "the paper's 40-term Abkowitz model, primed by the instantaneous speed (the Mariner's)",
)

ABKOWITZ_REFERENCE = Model(
    "abkowitz-reference",
    tuple(term for term in TERMS if term.name != "Xuuu"),
    "reference",
    "the Abkowitz terms primed by the approach speed U0, with the surge resistance quadratic "
    "in u (a constant-rpm propeller's thrust minus resistance): for turns that lose much speed",
)

ASYMMETRY_TERMS: Mapping[str, tuple[str, ...]] = {
    "X": ("Xv", "Xr", "Xd"),
    "Y": ("Yvv", "Yrr", "Ydd", "Yvr", "Yvd", "Yrd"),
    "N": ("Nvv", "Nrr", "Ndd", "Nvr", "Nvd", "Nrd"),
}
"""The terms port-starboard symmetry removes up to second order: odd in (v, r, delta) in X,
even in Y and N.  Zero for a symmetric hull; not for a single-screw ship."""


def _with_asymmetry(base: Model) -> tuple[Term, ...]:
    """``base``'s terms with :data:`ASYMMETRY_TERMS` appended to each equation."""
    return tuple(
        term
        for equation in EQUATIONS
        for term in (
            *base.terms_of(equation),
            *(term_from_name(name) for name in ASYMMETRY_TERMS[equation]),
        )
    )


ABKOWITZ_ASYMMETRIC = Model(
    "abkowitz-asymmetric",
    _with_asymmetry(ABKOWITZ_REFERENCE),
    "reference",
    "abkowitz-reference with the second-order terms port-starboard symmetry removes "
    "(X: v, r, delta; Y and N: v^2, r^2, delta^2, vr, v delta, r delta): a single-screw "
    "propeller's rotation makes the hull-propeller-rudder flow differ between turns to port "
    "and to starboard; the terms are zero for a symmetric ship",
)

MODELS: Mapping[str, Model] = {
    model.name: model for model in (ABKOWITZ_40, ABKOWITZ_REFERENCE, ABKOWITZ_ASYMMETRIC)
}
"""The named models a ship file can select with ``model = "NAME"``."""


def get_model(name: str) -> Model:
    """A registered model by name."""
    try:
        return MODELS[name]
    except KeyError:
        raise InputError(
            f"unknown model {name!r}; known models: {', '.join(MODELS)} "
            "(or give a [model] table with terms and speed_scaling)"
        ) from None


def model_from_spec(spec: str | Mapping[str, Any], origin: str = "ship file") -> Model:
    """A model from a ship file's ``model`` value: a registered name or a table.

    The table form is ``{base = NAME, terms = [...], drop = [...], speed_scaling = ...}``:
    ``terms`` lists the coefficient names (replacing the base's), ``drop`` removes names from
    the base, ``speed_scaling`` overrides it; every key is optional.  The form
    :meth:`Model.to_spec` writes (``name`` with the registered terms) gives the registered model.
    """
    if isinstance(spec, str):
        try:
            return get_model(spec)
        except InputError as err:
            raise InputError(f"{origin}: {err}") from None
    if isinstance(spec, Mapping) and spec.get("name") in MODELS:
        registered = MODELS[str(spec["name"])]
        if registered.to_spec() == {**registered.to_spec(), **spec}:
            return registered
    if not isinstance(spec, Mapping):
        raise InputError(f"{origin}: model must be a name or a table, got {spec!r}")
    allowed = {"name", "base", "terms", "drop", "speed_scaling", "description"}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise InputError(
            f"{origin}: unknown key(s) {', '.join(unknown)} in [model]; "
            f"allowed: {', '.join(sorted(allowed))}"
        )
    base = get_model(str(spec.get("base", ABKOWITZ_40.name)))
    terms: Iterable[Term] = base.terms
    if "terms" in spec:
        terms = _terms_from_names(spec["terms"], origin)
    drop = _names(spec.get("drop", []), f"{origin}: [model] drop")
    not_there = sorted(set(drop) - {term.name for term in terms})
    if not_there:
        raise InputError(f"{origin}: [model] drop names {', '.join(not_there)}, not in the model")
    kept = tuple(term for term in terms if term.name not in drop)
    scaling = str(spec.get("speed_scaling", base.speed_scaling))
    try:
        return Model("custom", kept, scaling, str(spec.get("description", "")))  # type: ignore[arg-type]
    except InputError as err:
        raise InputError(f"{origin}: {err}") from None


def _names(value: object, where: str) -> list[str]:
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise InputError(f"{where} must be a list of coefficient names")
    if not all(isinstance(name, str) for name in value):
        raise InputError(f"{where} must hold strings")
    return list(value)


def _terms_from_names(value: object, origin: str) -> tuple[Term, ...]:
    names = _names(value, f"{origin}: [model] terms")
    if len(set(names)) != len(names):
        raise InputError(f"{origin}: [model] terms repeats a name")
    terms = [term_from_name(name) for name in names]
    return tuple(sorted(terms, key=lambda term: EQUATIONS.index(term.equation)))

"""The force-term table of the 3-DOF Abkowitz model: the one place each term is defined.

Each hydrodynamic coefficient multiplies one monomial of the primed (nondimensional) motion
variables u', v', r' and the rudder angle delta (rad).  A :class:`Term` records the coefficient
name (exactly as in the Mariner reference, e.g. ``"Yvvr"``), the equation it belongs to, the
exponents of its monomial and its physical meaning.  The simulator evaluates the forces of the
paper's eqs. (2)-(4) from this table (:func:`kernel_tables`), and the identification builds
the regression columns of the paper's eqs. (13)-(15) from it, so the two can never drift
apart.

Variables (instantaneous-speed nondimensionalisation, U = sqrt((U0 + du)^2 + v^2)):

* u' = du / U, the *perturbation* surge speed (zero on the straight approach),
* v' = v / U, r' = r L / U, delta in radians (positive delta gives a negative yaw moment for
  the Mariner, Nd < 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

EQUATIONS: tuple[str, str, str] = ("X", "Y", "N")
"""Surge force, sway force and yaw moment, in that order."""

VARIABLES: tuple[str, str, str, str] = ("u", "v", "r", "delta")
"""Order of the exponents in :attr:`Term.powers`."""


@dataclass(frozen=True)
class Term:
    """One term of the Abkowitz force expansion.

    Attributes
    ----------
    name : str
        Coefficient key, e.g. ``"Xvd"`` (``d`` stands for delta).
    equation : str
        ``"X"``, ``"Y"`` or ``"N"``.
    powers : tuple of int
        Exponents of (u', v', r', delta) in the monomial.
    meaning : str
        Short physical description.
    """

    name: str
    equation: str
    powers: tuple[int, int, int, int]
    meaning: str

    @property
    def column(self) -> str:
        """The regression column as a monomial, e.g. ``"u*v*delta"`` (``"1"`` if constant)."""
        factors = [
            var if p == 1 else f"{var}^{p}"
            for var, p in zip(VARIABLES, self.powers, strict=True)
            if p
        ]
        return "*".join(factors) or "1"


def _terms(equation: str, rows: list[tuple[str, tuple[int, int, int, int], str]]) -> list[Term]:
    return [Term(equation + suffix, equation, powers, meaning) for suffix, powers, meaning in rows]


_X_ROWS = [  # paper eq. (13), in its order
    ("u", (1, 0, 0, 0), "linear surge resistance change with speed"),
    ("uu", (2, 0, 0, 0), "quadratic surge resistance"),
    ("uuu", (3, 0, 0, 0), "cubic surge resistance"),
    ("vv", (0, 2, 0, 0), "drift-induced resistance"),
    ("rr", (0, 0, 2, 0), "yaw-induced resistance"),
    ("rv", (0, 1, 1, 0), "sway-yaw coupling (centripetal) force"),
    ("dd", (0, 0, 0, 2), "rudder drag"),
    ("udd", (1, 0, 0, 2), "speed dependence of rudder drag"),
    ("vd", (0, 1, 0, 1), "drift-rudder interaction"),
    ("uvd", (1, 1, 0, 1), "speed dependence of drift-rudder interaction"),
]

_SWAY_YAW_ROWS = [  # paper eqs. (14) and (15), in their order; the same monomials for Y and N
    ("v", (0, 1, 0, 0), "linear drift (sway velocity) derivative"),
    ("r", (0, 0, 1, 0), "linear yaw-rate derivative"),
    ("vvv", (0, 3, 0, 0), "cubic drift derivative"),
    ("vvr", (0, 2, 1, 0), "drift-yaw cross derivative"),
    ("vu", (1, 1, 0, 0), "speed dependence of the drift derivative"),
    ("ru", (1, 0, 1, 0), "speed dependence of the yaw-rate derivative"),
    ("d", (0, 0, 0, 1), "linear rudder derivative"),
    ("ddd", (0, 0, 0, 3), "cubic rudder derivative"),
    ("ud", (1, 0, 0, 1), "speed dependence of the rudder derivative"),
    ("uud", (2, 0, 0, 1), "quadratic speed dependence of the rudder derivative"),
    ("vdd", (0, 1, 0, 2), "drift-rudder cross derivative (v delta^2)"),
    ("vvd", (0, 2, 0, 1), "drift-rudder cross derivative (v^2 delta)"),
    ("0", (0, 0, 0, 0), "asymmetry (propeller) force at zero rudder"),
    ("0u", (1, 0, 0, 0), "speed dependence of the asymmetry force"),
    ("0uu", (2, 0, 0, 0), "quadratic speed dependence of the asymmetry force"),
]

TERMS: tuple[Term, ...] = tuple(
    _terms("X", _X_ROWS) + _terms("Y", _SWAY_YAW_ROWS) + _terms("N", _SWAY_YAW_ROWS)
)
"""All 40 terms: X (10), Y (15) and N (15), each in the paper's column order."""

COEFFICIENT_NAMES: tuple[str, ...] = tuple(term.name for term in TERMS)

ADDED_MASS_NAMES: tuple[str, ...] = ("Xudot", "Yvdot", "Yrdot", "Nvdot", "Nrdot")


def terms_of(equation: str) -> tuple[Term, ...]:
    """The terms of one equation (``"X"``, ``"Y"`` or ``"N"``) in column order."""
    if equation not in EQUATIONS:
        raise ValueError(f"unknown equation {equation!r}; expected one of {EQUATIONS}")
    return tuple(term for term in TERMS if term.equation == equation)


def kernel_tables(terms: Sequence[Term]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The term set as the compiled kernel's tables (:mod:`shipid.dynamics`).

    Returns ``powers``, int64 shape (n_terms, 4), the exponents of (u', v', r', delta), and
    ``equation``, int64 shape (n_terms,), 0/1/2 for X/Y/N.
    """
    powers = np.array([term.powers for term in terms], dtype=np.int64).reshape(-1, 4)
    equation = np.array([EQUATIONS.index(term.equation) for term in terms], dtype=np.int64)
    return powers, equation

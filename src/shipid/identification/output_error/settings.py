"""Settings of the output-error refinement, in one frozen object used everywhere."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from shipid.errors import InputError


@dataclass(frozen=True)
class OutputErrorSettings:
    """How the output-error refinement runs.

    Attributes
    ----------
    segment : float
        Shooting segment length, s.
    continuity : float
        Weight of the segment continuity defects relative to a one-sigma measurement residual.
    max_evaluations : int
        Residual evaluations allowed per fit.
    noise : mapping of channel to sigma (SI units), optional
        Known noise levels of some channels (x, y, psi, u, v, r); the others are estimated.
    """

    segment: float = 60.0
    continuity: float = 1e3
    max_evaluations: int = 60
    noise: Mapping[str, float] | None = None

    def __post_init__(self) -> None:
        for name in ("segment", "continuity"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InputError(f"refinement {name} must be a positive number, got {value!r}")
        if isinstance(self.max_evaluations, bool) or not (
            isinstance(self.max_evaluations, int) and self.max_evaluations >= 1
        ):
            raise InputError(
                f"refinement max_evaluations must be a positive integer, got {self.max_evaluations!r}"
            )
        if self.noise is not None:
            object.__setattr__(self, "noise", MappingProxyType(dict(self.noise)))

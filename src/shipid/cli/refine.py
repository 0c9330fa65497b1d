"""``shipid identify --refine``: output-error refinement and uncertainty, with a progress bar."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from shipid.cli._app import console, progress, stages
from shipid.errors import InputError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from shipid.identification.results import IdentifiedCoefficients
    from shipid.ship import Ship
    from shipid.trial import Trial


@dataclass(frozen=True)
class RefineOptions:
    """``--segment`` (s), ``--bootstrap`` (resamples), ``--seed``, ``--n-jobs``, the noise
    levels of ``--noise-sigma`` (SI, by channel; the rest estimated from the trials) and
    ``--approach-speed`` (``ship`` or ``trial``)."""

    segment: float
    n_bootstrap: int
    seed: int
    n_jobs: int
    noise: Mapping[str, float] = field(default_factory=dict)
    approach_speed: str = "ship"

    def check(self, n_trials: int) -> None:
        """Raise :class:`InputError` on a bad option, before any work is done."""
        if not (math.isfinite(self.segment) and self.segment > 0):
            raise InputError(f"--segment must be a positive number of seconds, got {self.segment}")
        if self.n_bootstrap < 0 or self.n_bootstrap == 1:
            raise InputError(f"--bootstrap must be 0 or at least 2, got {self.n_bootstrap}")
        if n_trials < 2:
            raise InputError("--refine needs at least two trials (it is validated leave-one-out)")


def refine_and_report(
    start: IdentifiedCoefficients,
    trials: list[Trial],
    ship: Ship,
    regress: Callable[[list[Trial]], IdentifiedCoefficients],
    options: RefineOptions,
    out: Path,
    basis: NDArray[np.float64] | None = None,
) -> IdentifiedCoefficients:
    """The refined estimate with its uncertainty attached, or the start if it was rejected.

    ``basis`` (40, p): refine only ``basis @ z`` (the structured remedy's ties), else all 40.

    A diverging refinement writes the regression estimate to ``out`` and stops with an
    :class:`InputError` saying so.
    """
    from shipid.identification.output_error import OutputErrorSettings, refine
    from shipid.identification.uncertainty import attach, bootstrap, gauss_newton, with_bootstrap

    options.check(len(trials))
    settings = OutputErrorSettings(
        segment=options.segment,
        noise=options.noise or None,
        approach_speed=options.approach_speed,
    )
    with progress("output-error refinement, fits done (all trials, then each left out)") as report:
        try:
            refinement = refine(
                start,
                trials,
                ship,
                regress=regress,
                basis=basis,
                settings=settings,
                progress=report,
            )
        except InputError as error:
            start.write_json(out)
            raise InputError(f"{error}; the regression estimate was written to {out}") from None
    if not refinement.accepted:
        console.print(refinement.message)
        return refinement.result
    uncertainty = gauss_newton(refinement.fit)
    if options.n_bootstrap:
        with stages(f"bootstrap over trials ({options.n_bootstrap} resamples)"):
            samples = bootstrap(
                start.vector(),
                trials,
                ship,
                n_resamples=options.n_bootstrap,
                seed=options.seed,
                settings=settings,
                n_jobs=options.n_jobs,
                basis=basis,
            )
        uncertainty = with_bootstrap(uncertainty, samples)
    console.print(refinement.message)
    if uncertainty.undetermined:
        console.print(
            f"undetermined (standard error above 100 %): {', '.join(uncertainty.undetermined)}"
        )
    return attach(refinement.result, uncertainty)

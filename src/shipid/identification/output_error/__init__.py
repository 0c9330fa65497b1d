"""Output-error refinement: ``settings`` (one frozen object), ``noise`` (the maximum-likelihood
weights), ``shooting`` (segments), ``problem`` (residuals, exact Jacobian), ``solver`` (the
block Levenberg-Marquardt), ``fit`` (the fit with its noise weights), ``acceptance``
(:func:`refine` and its leave-one-trial-out check).

Names are imported on first use (:mod:`shipid._lazy`), so that taking the settings does not
load the optimiser.
"""

from typing import TYPE_CHECKING

from shipid._lazy import lazy_exports

_EXPORTS = {
    "shipid.identification.output_error.acceptance": ("Refinement", "held_out_cost", "refine"),
    "shipid.identification.output_error.fit": ("OutputErrorFit", "fit_output_error"),
    "shipid.identification.output_error.problem": ("OutputErrorProblem",),
    "shipid.identification.output_error.settings": ("OutputErrorSettings",),
}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
    from shipid.identification.output_error.acceptance import Refinement, held_out_cost, refine
    from shipid.identification.output_error.fit import OutputErrorFit, fit_output_error
    from shipid.identification.output_error.problem import OutputErrorProblem
    from shipid.identification.output_error.settings import OutputErrorSettings

__all__ = [
    "OutputErrorFit",
    "OutputErrorProblem",
    "OutputErrorSettings",
    "Refinement",
    "fit_output_error",
    "held_out_cost",
    "refine",
]

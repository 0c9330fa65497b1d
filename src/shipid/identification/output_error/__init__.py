"""Output-error refinement."""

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

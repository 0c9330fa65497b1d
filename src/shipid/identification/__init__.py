"""Identification of the Abkowitz coefficients from trials (the paper's sections II-B to IV).

The data flow, one module per box::

    trials ──► derivatives (accelerations; state_estimation: the kalman smoother)
           ──► regression (features and targets, eqs. 9-15) ──► remedies (drift remedies)
           ──► linear (svr, ols, lad in numpy) and estimators (their scikit-learn
               estimators, svr-sklearn, ridge; search for C, epsilon)
           ──► results (coefficients, errors, tables, JSON)
           ──► output_error (refinement by output error, leave-one-out) ──► uncertainty

:class:`Pipeline` runs the whole identification (regression, search, remedy, output-error
refinement, uncertainty; :meth:`Pipeline.from_spec` names one as the study does; without
``refine`` it is the regression alone); the pieces are public for finer control, each imported
on first use (:mod:`shipid._lazy`).
"""

from typing import TYPE_CHECKING

from shipid._lazy import lazy_exports

_EXPORTS = {
    "shipid.identification.derivatives": (
        "DERIVATIVES",
        "CentralDifference",
        "DerivativeEstimate",
        "DerivativeEstimator",
        "FivePointDifference",
        "ForwardDifference",
        "SavitzkyGolay",
        "SmoothingSpline",
        "derivative_estimator",
    ),
    "shipid.identification.estimators": (
        "CrossValidatedRidge",
        "LeastAbsoluteDeviation",
        "LeastSquares",
        "LinearEpsilonSVR",
        "SklearnSVR",
    ),
    "shipid.identification.fit": (
        "METHODS",
        "fit_equation",
        "fit_problem",
        "make_estimator",
    ),
    "shipid.identification.linear": (
        "LinearFit",
        "fit_least_absolute_deviation",
        "fit_least_squares",
        "fit_svr",
        "standardise",
        "svr_objective",
    ),
    "shipid.identification.output_error": (
        "OutputErrorFit",
        "OutputErrorProblem",
        "OutputErrorSettings",
        "Refinement",
        "fit_output_error",
        "held_out_cost",
        "refine",
    ),
    "shipid.identification.pipeline": (
        "BootstrapSettings",
        "IdentifiabilityWarning",
        "Pipeline",
        "RefinementFailed",
        "SearchSettings",
    ),
    "shipid.identification.regression": ("RegressionProblem", "build_problem", "feature_matrix"),
    "shipid.identification.remedies": (
        "REMEDIES",
        "Difference",
        "NoiseInjection",
        "Structured",
        "Tie",
        "parse_remedy",
        "refinement_basis",
    ),
    "shipid.identification.results": ("IdentifiedCoefficients",),
    "shipid.identification.search": (
        "C_GRID",
        "EPSILON_GRID",
        "SearchResult",
        "search_hyperparameters",
    ),
    "shipid.identification.state_estimation": ("KinematicSmoother",),
    "shipid.identification.svr_solver": ("SVRSolution", "solve_svr"),
}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
    from shipid.identification.derivatives import (
        DERIVATIVES,
        CentralDifference,
        DerivativeEstimate,
        DerivativeEstimator,
        FivePointDifference,
        ForwardDifference,
        SavitzkyGolay,
        SmoothingSpline,
        derivative_estimator,
    )
    from shipid.identification.estimators import (
        CrossValidatedRidge,
        LeastAbsoluteDeviation,
        LeastSquares,
        LinearEpsilonSVR,
        SklearnSVR,
    )
    from shipid.identification.fit import (
        METHODS,
        fit_equation,
        fit_problem,
        make_estimator,
    )
    from shipid.identification.linear import (
        LinearFit,
        fit_least_absolute_deviation,
        fit_least_squares,
        fit_svr,
        standardise,
        svr_objective,
    )
    from shipid.identification.output_error import (
        OutputErrorFit,
        OutputErrorProblem,
        OutputErrorSettings,
        Refinement,
        fit_output_error,
        held_out_cost,
        refine,
    )
    from shipid.identification.pipeline import (
        BootstrapSettings,
        IdentifiabilityWarning,
        Pipeline,
        RefinementFailed,
        SearchSettings,
    )
    from shipid.identification.regression import RegressionProblem, build_problem, feature_matrix
    from shipid.identification.remedies import (
        REMEDIES,
        Difference,
        NoiseInjection,
        Structured,
        Tie,
        parse_remedy,
        refinement_basis,
    )
    from shipid.identification.results import IdentifiedCoefficients
    from shipid.identification.search import (
        C_GRID,
        EPSILON_GRID,
        SearchResult,
        search_hyperparameters,
    )
    from shipid.identification.state_estimation import KinematicSmoother
    from shipid.identification.svr_solver import SVRSolution, solve_svr

__all__ = [
    "C_GRID",
    "DERIVATIVES",
    "EPSILON_GRID",
    "METHODS",
    "REMEDIES",
    "BootstrapSettings",
    "CentralDifference",
    "CrossValidatedRidge",
    "DerivativeEstimate",
    "DerivativeEstimator",
    "Difference",
    "FivePointDifference",
    "ForwardDifference",
    "IdentifiabilityWarning",
    "IdentifiedCoefficients",
    "KinematicSmoother",
    "LeastAbsoluteDeviation",
    "LeastSquares",
    "LinearEpsilonSVR",
    "LinearFit",
    "NoiseInjection",
    "OutputErrorFit",
    "OutputErrorProblem",
    "OutputErrorSettings",
    "Pipeline",
    "Refinement",
    "RefinementFailed",
    "RegressionProblem",
    "SVRSolution",
    "SavitzkyGolay",
    "SearchResult",
    "SearchSettings",
    "SklearnSVR",
    "SmoothingSpline",
    "Structured",
    "Tie",
    "build_problem",
    "derivative_estimator",
    "feature_matrix",
    "fit_equation",
    "fit_least_absolute_deviation",
    "fit_least_squares",
    "fit_output_error",
    "fit_problem",
    "fit_svr",
    "held_out_cost",
    "make_estimator",
    "parse_remedy",
    "refine",
    "refinement_basis",
    "search_hyperparameters",
    "solve_svr",
    "standardise",
    "svr_objective",
]

"""Designed experiments, response surfaces and desirability (Subhas et al., 2000).

- :mod:`~honed.doe.designs` — 2^k and 2^(k-p) factorials (generators, defining relation,
  resolution, aliases), central composite and Box-Behnken designs, coding (Table 4).
- :mod:`~honed.doe.rsm` — least-squares response surfaces with a correct ANOVA (per-term F
  against pure error and residual, lack of fit, R², PRESS), model reduction, Lenth's PSE,
  prediction intervals, correlation between responses.
- :mod:`~honed.doe.desirability` — Derringer-Suich desirability functions, Eqs. (9)-(13).
- :mod:`~honed.doe.optimize` — the global maximum of the composite desirability.
- :mod:`~honed.doe.machining` — metal removal rate and its limits, Eqs. (1), (14), (15).
- :mod:`~honed.doe.expressions` — whitelist equation parser and exact polynomials.
- :mod:`~honed.doe.paper` — the paper's printed numbers and their reproduction.
"""

from honed.doe.designs import (
    Design,
    code_factors,
    decode_factors,
    design_box_behnken,
    design_central_composite,
    design_fractional_factorial,
    design_full_factorial,
)
from honed.doe.desirability import (
    DesirabilityGoal,
    desirability_maximize,
    desirability_minimize,
    desirability_target,
    overall_desirability,
)
from honed.doe.expressions import Expression, Polynomial, parse_expression
from honed.doe.machining import maximum_removal_rate, metal_removal_rate, minimum_removal_rate
from honed.doe.optimize import (
    DesirabilityOptimum,
    DesirabilityPoint,
    evaluate_desirability,
    optimize_desirability,
)
from honed.doe.rsm import (
    LenthResult,
    ResponseCorrelation,
    ResponsePrediction,
    ResponseSurfaceFit,
    correlate_responses,
    fit_response_surface,
    lenth_pse,
    predict_response,
    reduce_response_surface,
)

__all__ = [
    "Design",
    "DesirabilityGoal",
    "DesirabilityOptimum",
    "DesirabilityPoint",
    "Expression",
    "LenthResult",
    "Polynomial",
    "ResponseCorrelation",
    "ResponsePrediction",
    "ResponseSurfaceFit",
    "code_factors",
    "correlate_responses",
    "decode_factors",
    "design_box_behnken",
    "design_central_composite",
    "design_fractional_factorial",
    "design_full_factorial",
    "desirability_maximize",
    "desirability_minimize",
    "desirability_target",
    "evaluate_desirability",
    "fit_response_surface",
    "lenth_pse",
    "maximum_removal_rate",
    "metal_removal_rate",
    "minimum_removal_rate",
    "optimize_desirability",
    "overall_desirability",
    "parse_expression",
    "predict_response",
    "reduce_response_surface",
]

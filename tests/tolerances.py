"""Named test tolerances, each with its reason.

A published table is matched to half a unit of its last printed digit unless an erratum is
documented in docs/reproduction.md.  Keep one section per area.
"""

from __future__ import annotations

# --- geometry -------------------------------------------------------------------------------

# --- probe ----------------------------------------------------------------------------------

# --- doe ------------------------------------------------------------------------------------

# --- edge -----------------------------------------------------------------------------------
# edge statistics (variability, forces, study)
# Closed-form sums of squares and F ratios against hand-computed values: only rounding of the
# hand-computed 7-8 digit constants.
EDGE_EXACT_RTOL = 1e-6
# Our REML against statsmodels MixedLM (and against ANOVA estimates on balanced data): both
# optimizers stop at a relative gradient of ~1e-5..1e-6 of the restricted likelihood.
EDGE_REML_RTOL = 2e-3

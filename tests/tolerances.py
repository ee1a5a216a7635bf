"""Named test tolerances, each with its reason.

A published table is matched to half a unit of its last printed digit unless an erratum is
documented in docs/reproduction.md.  Keep one section per area.
"""

from __future__ import annotations

# --- geometry -------------------------------------------------------------------------------

# --- probe ----------------------------------------------------------------------------------

# --- doe ------------------------------------------------------------------------------------

# --- edge -----------------------------------------------------------------------------------

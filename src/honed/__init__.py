"""honed: precision-manufacturing and metrology toolkit.

Implements, validates and extends the three methods of J. Manuf. Sci. Eng. 122 (2000):
laser-probe calibration on a CMM (Smith & Zheng), machining-parameter optimization
(Subhas et al.) and edge-radius variability (Schimmel et al.).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from honed.errors import DegenerateError, HonedError, HonedWarning, InputError

# The curated API is imported on first use (PEP 562), so that `import honed.geometry`, the
# command line and Dask workers do not pay for every area at start-up.
_LAZY = {
    "CircleFit": "honed.geometry",
    "DesirabilityGoal": "honed.doe",
    "EdgeRadius": "honed.edge.radius",
    "LineFit": "honed.geometry",
    "PlaneFit": "honed.geometry",
    "Profile": "honed.edge.profile",
    "ResponseSurfaceFit": "honed.doe",
    "SphereFit": "honed.geometry",
    "analyze_forces": "honed.edge.forces",
    "analyze_nested_variance": "honed.edge.variability",
    "design_fractional_factorial": "honed.doe",
    "fit_along_edge": "honed.edge.variability",
    "fit_circle": "honed.geometry",
    "fit_corner_model": "honed.edge.variability",
    "fit_line": "honed.geometry",
    "fit_plane": "honed.geometry",
    "fit_response_surface": "honed.doe",
    "fit_sphere": "honed.geometry",
    "make_profile": "honed.edge.profile",
    "measure_edge_radii": "honed.edge.radius",
    "measure_edge_radius": "honed.edge.radius",
    "optimize_desirability": "honed.doe",
}

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from honed.doe import (
        DesirabilityGoal,
        ResponseSurfaceFit,
        design_fractional_factorial,
        fit_response_surface,
        optimize_desirability,
    )
    from honed.edge.forces import analyze_forces
    from honed.edge.profile import Profile, make_profile
    from honed.edge.radius import EdgeRadius, measure_edge_radii, measure_edge_radius
    from honed.edge.variability import analyze_nested_variance, fit_along_edge, fit_corner_model
    from honed.geometry import (
        CircleFit,
        LineFit,
        PlaneFit,
        SphereFit,
        fit_circle,
        fit_line,
        fit_plane,
        fit_sphere,
    )


__version__ = "0.1.0"

__all__ = [
    "CircleFit",
    "DegenerateError",
    "DesirabilityGoal",
    "EdgeRadius",
    "HonedError",
    "HonedWarning",
    "InputError",
    "LineFit",
    "PlaneFit",
    "Profile",
    "ResponseSurfaceFit",
    "SphereFit",
    "__version__",
    "analyze_forces",
    "analyze_nested_variance",
    "design_fractional_factorial",
    "fit_along_edge",
    "fit_circle",
    "fit_corner_model",
    "fit_line",
    "fit_plane",
    "fit_response_surface",
    "fit_sphere",
    "make_profile",
    "measure_edge_radii",
    "measure_edge_radius",
    "optimize_desirability",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'honed' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)

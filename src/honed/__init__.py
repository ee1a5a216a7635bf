"""honed: precision-manufacturing and metrology toolkit.

Implements, validates and extends the three methods of J. Manuf. Sci. Eng. 122 (2000):
laser-probe calibration on a CMM (Smith & Zheng), machining-parameter optimization
(Subhas et al.) and edge-radius variability (Schimmel et al.).
"""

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
from honed.errors import DegenerateError, HonedError, HonedWarning, InputError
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

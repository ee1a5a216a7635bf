"""Gaussian (least-squares, orthogonal-distance) fits of planes, lines, circles and spheres.

All fits take an ``(n, d)`` array of points [mm] and return frozen result dataclasses with
estimates, standard errors, covariance, residuals and diagnostics (``summary()``,
``to_dict()``).  Degenerate geometry raises :class:`honed.errors.DegenerateError`.

- :func:`fit_plane` -> :class:`PlaneFit`
- :func:`fit_line` (2-D or 3-D) -> :class:`LineFit`
- :func:`fit_circle` (2-D; ``method="geometric" | "kasa" | "pratt" | "taubin" | "hyper"``,
  ``residual="orthogonal" | "vertical"``) -> :class:`CircleFit`
- :func:`fit_sphere` -> :class:`SphereFit`

:mod:`honed.geometry.reference` builds ISO 10360-6-style reference data sets whose
least-squares solution is known by construction.
"""

from honed.geometry.circle import CIRCLE_METHODS, CircleFit, fit_circle
from honed.geometry.line import LineFit, fit_line
from honed.geometry.plane import PlaneFit, fit_plane
from honed.geometry.sphere import SphereFit, fit_sphere

__all__ = [
    "CIRCLE_METHODS",
    "CircleFit",
    "LineFit",
    "PlaneFit",
    "SphereFit",
    "fit_circle",
    "fit_line",
    "fit_plane",
    "fit_sphere",
]

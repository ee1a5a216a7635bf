"""Cutting-edge hone radius and its variability (Schimmel, Manjunathaiah & Endres, 2000).

Profiles and the hone-radius fit live in :mod:`honed.edge.profile`, :mod:`honed.edge.radius`
and :mod:`honed.edge.synthetic`; the statistics of radius tables (nested ANOVA of any depth,
variance components with profile-likelihood intervals, gauge rows from repeat scans, along-edge
and corner studies) in :mod:`honed.edge.variability` (engine: :mod:`honed.edge._nested`; coverage
study: ``python -m honed.edge.coverage``); the inspection sheet with Cp/Cpk in
:mod:`honed.edge.sheet`; force analysis in :mod:`honed.edge.forces`; the simulated reproduction
of the paper's study in :mod:`honed.edge.study`.

The names below are imported on first use (PEP 562): ``import honed.edge.radius`` (``honed
edge radius`` and the Dask workers of a batch) does not load the statistics of
:mod:`honed.edge.variability`, :mod:`honed.edge.forces` or :mod:`honed.edge.sheet`.

References
----------
Schimmel, R. J., Manjunathaiah, J., Endres, W. J., 2000, "Edge Radius Variability and Force
Measurement Considerations", J. Manuf. Sci. Eng. 122.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_LAZY = {
    "ForceAnalysis": "honed.edge.forces",
    "ZoneSelectionStudy": "honed.edge.forces",
    "analyze_forces": "honed.edge.forces",
    "simulate_zone_selection": "honed.edge.forces",
    "Profile": "honed.edge.profile",
    "Surface": "honed.edge.profile",
    "extract_edge_profiles": "honed.edge.profile",
    "make_profile": "honed.edge.profile",
    "make_surface": "honed.edge.profile",
    "EdgeRadius": "honed.edge.radius",
    "iter_edge_radii": "honed.edge.radius",
    "measure_edge_radii": "honed.edge.radius",
    "measure_edge_radius": "honed.edge.radius",
    "EdgeSheet": "honed.edge.sheet",
    "build_edge_sheet": "honed.edge.sheet",
    "EdgeTruth": "honed.edge.synthetic",
    "synthesize_edge_profile": "honed.edge.synthetic",
    "AlongEdge": "honed.edge.variability",
    "CornerModel": "honed.edge.variability",
    "GaugeStudy": "honed.edge.variability",
    "NestedAnova": "honed.edge.variability",
    "analyze_nested_design": "honed.edge.variability",
    "analyze_nested_variance": "honed.edge.variability",
    "fit_along_edge": "honed.edge.variability",
    "fit_corner_model": "honed.edge.variability",
}

#: Submodules reachable as attributes (``honed.edge.variability``) before they are imported.
_SUBMODULES = frozenset(
    {"coverage", "forces", "profile", "radius", "sheet", "study", "synthetic", "variability"}
)

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from honed.edge.forces import (
        ForceAnalysis,
        ZoneSelectionStudy,
        analyze_forces,
        simulate_zone_selection,
    )
    from honed.edge.profile import (
        Profile,
        Surface,
        extract_edge_profiles,
        make_profile,
        make_surface,
    )
    from honed.edge.radius import (
        EdgeRadius,
        iter_edge_radii,
        measure_edge_radii,
        measure_edge_radius,
    )
    from honed.edge.sheet import EdgeSheet, build_edge_sheet
    from honed.edge.synthetic import EdgeTruth, synthesize_edge_profile
    from honed.edge.variability import (
        AlongEdge,
        CornerModel,
        GaugeStudy,
        NestedAnova,
        analyze_nested_design,
        analyze_nested_variance,
        fit_along_edge,
        fit_corner_model,
    )

__all__ = [
    "AlongEdge",
    "CornerModel",
    "EdgeRadius",
    "EdgeSheet",
    "EdgeTruth",
    "ForceAnalysis",
    "GaugeStudy",
    "NestedAnova",
    "Profile",
    "Surface",
    "ZoneSelectionStudy",
    "analyze_forces",
    "analyze_nested_design",
    "analyze_nested_variance",
    "build_edge_sheet",
    "extract_edge_profiles",
    "fit_along_edge",
    "fit_corner_model",
    "iter_edge_radii",
    "make_profile",
    "make_surface",
    "measure_edge_radii",
    "measure_edge_radius",
    "simulate_zone_selection",
    "synthesize_edge_profile",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        if name in _SUBMODULES:
            return importlib.import_module(f"honed.edge.{name}")
        raise AttributeError(f"module 'honed.edge' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)

"""Laser-probe (PLT) calibration on a CMM after Smith & Zheng (J. Manuf. Sci. Eng. 122, 2000).

The numerical core: the measurement model (:mod:`honed.probe.model`), calibration and
solvability (:mod:`honed.probe.calibrate`), artifact localization from touch-probe points
(:mod:`honed.probe.localize`), validation against reference planes (:mod:`honed.probe.validate`),
the angle-block performance test (:mod:`honed.probe.performance`) and a simulator of the paper's
experiment (:mod:`honed.probe.simulate`).  Beyond the paper: calibration on a reference sphere
(:mod:`honed.probe.sphere`) and on facets whose planes are unknown (:mod:`honed.probe.planes`),
robust losses and outlier tests (:mod:`honed.probe.robust`), known-answer data sets
(:mod:`honed.probe.reference`) and coverage/outlier simulation studies
(:mod:`honed.probe.studies`).

One entry point per artifact, each returning a :class:`ProbeCalibration` (or a subclass) with
the same keys: :func:`calibrate_probe` (localized polyhedron), :func:`calibrate_probe_sphere`
(reference sphere), :func:`calibrate_probe_unknown_planes` (planes estimated with the probe).
"""

from honed.probe.calibrate import (
    NOISE_AMPLIFICATION_LIMIT,
    FacetStats,
    ProbeCalibration,
    ResidualData,
    calibrate_probe,
    check_solvability,
    condition_numbers,
    point_uncertainty,
)
from honed.probe.localize import (
    FacetPlane,
    Localization,
    TouchPoints,
    localize_artifact,
    make_touch_points,
)
from honed.probe.model import (
    Artifact,
    Measurements,
    design_matrix,
    facet_rows,
    make_artifact,
    make_measurements,
    predict_points,
)
from honed.probe.performance import PerformanceTest, evaluate_angle_block, simulate_angle_block
from honed.probe.planes import (
    EstimatedPlane,
    GaugeBlock,
    PlanesCalibration,
    calibrate_probe_unknown_planes,
    make_gauge_block,
)
from honed.probe.robust import DEFAULT_OUTLIER_ALPHA, LOSSES, Outlier
from honed.probe.simulate import (
    PROBE_NOISE,
    TABLE1,
    Experiment,
    Polyhedron,
    TableSummary,
    make_polyhedron,
    plant_outliers,
    rotation_matrix,
    simulate_experiment,
    simulate_measurements,
    simulate_sphere_measurements,
    simulate_sphere_touch_points,
    simulate_tables,
    simulate_touch_points,
)
from honed.probe.sphere import (
    SphereArtifact,
    SphereCalibration,
    SphereLocalization,
    SpherePlan,
    calibrate_probe_sphere,
    check_sphere_solvability,
    localize_sphere,
    make_sphere_artifact,
    plan_sphere_calibration,
    sphere_directions,
)
from honed.probe.validate import (
    PlaneComparison,
    Validation,
    fit_plane_lambda,
    validate_calibration,
)

__all__ = [
    "DEFAULT_OUTLIER_ALPHA",
    "LOSSES",
    "NOISE_AMPLIFICATION_LIMIT",
    "PROBE_NOISE",
    "TABLE1",
    "Artifact",
    "EstimatedPlane",
    "Experiment",
    "FacetPlane",
    "FacetStats",
    "GaugeBlock",
    "Localization",
    "Measurements",
    "Outlier",
    "PerformanceTest",
    "PlaneComparison",
    "PlanesCalibration",
    "Polyhedron",
    "ProbeCalibration",
    "ResidualData",
    "SphereArtifact",
    "SphereCalibration",
    "SphereLocalization",
    "SpherePlan",
    "TableSummary",
    "TouchPoints",
    "Validation",
    "calibrate_probe",
    "calibrate_probe_sphere",
    "calibrate_probe_unknown_planes",
    "check_solvability",
    "check_sphere_solvability",
    "condition_numbers",
    "design_matrix",
    "evaluate_angle_block",
    "facet_rows",
    "fit_plane_lambda",
    "localize_artifact",
    "localize_sphere",
    "make_artifact",
    "make_gauge_block",
    "make_measurements",
    "make_polyhedron",
    "make_sphere_artifact",
    "make_touch_points",
    "plan_sphere_calibration",
    "plant_outliers",
    "point_uncertainty",
    "predict_points",
    "rotation_matrix",
    "simulate_angle_block",
    "simulate_experiment",
    "simulate_measurements",
    "simulate_sphere_measurements",
    "simulate_sphere_touch_points",
    "simulate_tables",
    "simulate_touch_points",
    "sphere_directions",
    "validate_calibration",
]

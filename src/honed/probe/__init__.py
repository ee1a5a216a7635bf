"""Laser-probe (PLT) calibration on a CMM after Smith & Zheng (J. Manuf. Sci. Eng. 122, 2000).

The numerical core: the measurement model (:mod:`honed.probe.model`), calibration and
solvability (:mod:`honed.probe.calibrate`), artifact localization from touch-probe points
(:mod:`honed.probe.localize`), validation against reference planes (:mod:`honed.probe.validate`),
the angle-block performance test (:mod:`honed.probe.performance`) and a simulator of the paper's
experiment (:mod:`honed.probe.simulate`).
"""

from honed.probe.model import (
    Artifact,
    Measurements,
    design_matrix,
    facet_rows,
    make_artifact,
    make_measurements,
    predict_points,
)

__all__ = [
    "Artifact",
    "Measurements",
    "design_matrix",
    "facet_rows",
    "make_artifact",
    "make_measurements",
    "predict_points",
]

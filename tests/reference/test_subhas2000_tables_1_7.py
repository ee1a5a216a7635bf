"""Subhas et al. (2000): Table 1 (factor ranges) and Table 7 (validation specimen).

Table 1 gives the maximum and minimum of each cutting parameter; they must be the factor boxes
of the embedded Table 3, of the coding (Table 4) and of the shipped optimization specs.

Table 7 lists the specimen's mean diameters and roundness immediately after machining and after
360 h, and the "actual change".  The change is a difference of two printed numbers, so it can be
recomputed exactly; five of the ten printed changes are misprints (a shifted decimal place or a
wrong digit, docs/reproduction.md §2 erratum 8).  The paper's claim, "the changes in dimensions
are less than 10 microns, which are well within the predicted value", is checked against the
DIMI that Eq. (7) (with the corrected 0.0216 v) predicts at the validation setting.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from honed.doe.paper import paper_responses
from honed.io.doe import load_optimization_spec, paper_spec_path

# Table 1: (maximum, minimum) of each process variable.
TABLE_1 = {
    "v": (38.0, 10.0),
    "f": (0.22, 0.04),
    "d": (1.0, 0.25),
    "alpha": (6.0, -6.0),
    "r": (1.2, 0.4),
}

# Table 7: location, mean diameter and roundness after machining and after 360 h [mm], and the
# printed actual change (None = "no change").
TABLE_7 = [
    ("ID at 5mm", 60.5569, 0.0145, 60.5569, 0.0137, None, 0.008),
    ("ID at 15mm", 60.5634, 0.02157, 60.5630, 0.0186, 0.001, 0.0029),
    ("OD at 5mm", 66.3993, 0.0151, 66.3982, 0.0136, 0.0011, 0.0015),
    ("OD at 15mm", 66.3948, 0.0125, 66.3939, 0.0118, 0.009, 0.007),
    ("OD at 25mm", 66.3931, 0.0117, 66.3924, 0.0094, 0.007, 0.0023),
]
# The printed changes that do not equal the difference of the printed values (location, column).
MISPRINTS = {
    ("ID at 5mm", "roundness"),  # 0.0145 - 0.0137 = 0.0008, printed 0.008
    ("ID at 15mm", "diameter"),  # 60.5634 - 60.5630 = 0.0004, printed 0.001
    ("OD at 15mm", "diameter"),  # 0.0009, printed 0.009
    ("OD at 15mm", "roundness"),  # 0.0007, printed 0.007
    ("OD at 25mm", "diameter"),  # 0.0007, printed 0.007
}
# One unit of the fourth decimal, the finest digit of the printed changes: the paper truncates
# rather than rounds (0.02157 - 0.0186 = 0.00297 is printed 0.0029).  Every misprint is off by
# at least 4e-4 mm, so this tolerance still tells them apart.
LAST_DIGIT_MM = 1e-4


def test_table1_is_the_box_of_table3_and_of_the_specs() -> None:
    from importlib import resources

    with resources.as_file(
        resources.files("honed") / "data" / "doe" / "subhas2000_table3.csv"
    ) as p:
        table3 = pd.read_csv(p, comment="#")
    for name, (high, low) in TABLE_1.items():
        assert table3[name].max() == high
        assert table3[name].min() == low
    for group in ("II", "III", "IV"):
        spec = load_optimization_spec(paper_spec_path(group))
        assert {k: (hi, lo) for k, (lo, hi) in spec.factors.items()} == TABLE_1


@pytest.mark.parametrize("row", TABLE_7, ids=[r[0] for r in TABLE_7])
def test_table7_changes(row: tuple) -> None:
    location, dia0, rnd0, dia1, rnd1, dia_printed, rnd_printed = row
    for column, change, printed in (
        ("diameter", dia0 - dia1, 0.0 if dia_printed is None else dia_printed),
        ("roundness", rnd0 - rnd1, rnd_printed),
    ):
        matches = abs(change - printed) <= LAST_DIGIT_MM + 1e-12
        assert matches != ((location, column) in MISPRINTS), (location, column, change, printed)


def test_table7_changes_are_below_10_um_and_the_prediction() -> None:
    rows = np.array([r[1:5] for r in TABLE_7])
    changes = np.abs(np.concatenate([rows[:, 0] - rows[:, 2], rows[:, 1] - rows[:, 3]]))
    assert changes.max() < 0.010  # "less than 10 microns"
    # Validation setting of Sec. 3.1 (Table 6, group II): v 10, f 0.04, d 0.5, alpha 6, r 1.2.
    dimi = paper_responses()["DIMI"]
    point = np.array([[10.0, 0.04, 0.5, 6.0, 1.2]])
    predicted_um = float(np.ravel(dimi(point))[0])
    # Table 6 prints DIMI = 15.75 µm for group II; Eq. (7) with 0.0216 v gives 16.25 µm
    # (docs/reproduction.md); either is above every measured change (at most 3 µm).
    assert 15.0 < predicted_um < 17.0
    assert changes.max() * 1000 < predicted_um

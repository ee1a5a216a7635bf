"""Known behaviour of circle fits on short arcs (issue 2, "Done when").

Published behaviour: the Kasa fit is biased towards small radii on short arcs; the geometric
(orthogonal least-squares) fit is not (N. Chernov, *Circular and Linear Regression*, CRC 2010,
Ch. 5 and 7; K. Al-Sharadqah & N. Chernov, Electron. J. Statist. 3 (2009) 886-911,
doi:10.1214/09-EJS419).  Measured here on a 60° arc, r = 50 mm, σ = 0.5 mm per coordinate,
30 equally spaced points, seeded Monte Carlo.  The documented numbers (20 000 trials) come from
``python -m honed.geometry.reference arc-bias``; the test uses 2000 trials (a few seconds).
"""

from __future__ import annotations

import pytest

from honed.geometry.reference import simulate_arc_bias
from tests.tolerances import GEOMETRY_BIAS_OF_STD, GEOMETRY_BIAS_SE


@pytest.fixture(scope="module")
def rows():
    found = simulate_arc_bias(
        methods=("kasa", "geometric"),
        radius=50.0,
        arc_deg=60.0,
        sigma=0.5,
        n_points=30,
        n_trials=2000,
        rng=0,
    )
    return {row.method: row for row in found}


def test_kasa_is_biased_low(rows):
    kasa = rows["kasa"]
    # Measured: -2.06 mm ± 0.04 mm (2000 trials); 20 000 trials: -2.058 ± 0.013 mm.
    assert kasa.mean_bias_mm + GEOMETRY_BIAS_SE * kasa.bias_stderr_mm < 0.0
    # ... and the bias is not small: more than half of Kasa's own scatter.
    assert kasa.mean_bias_mm < -0.5 * kasa.std_radius_mm


def test_geometric_is_not_biased(rows):
    geometric = rows["geometric"]
    # Measured: +0.085 mm ± 0.044 mm with a 1.99 mm scatter (2000 trials).
    assert abs(geometric.mean_bias_mm) <= GEOMETRY_BIAS_OF_STD * geometric.std_radius_mm
    # The criterion separates the two fits: Kasa would fail it by a factor of ten.
    kasa = rows["kasa"]
    assert abs(kasa.mean_bias_mm) > 10 * GEOMETRY_BIAS_OF_STD * kasa.std_radius_mm


def test_geometric_bias_is_far_smaller_than_kasas(rows):
    assert abs(rows["geometric"].mean_bias_mm) < 0.1 * abs(rows["kasa"].mean_bias_mm)

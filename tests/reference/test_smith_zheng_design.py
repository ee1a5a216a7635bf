"""Smith & Zheng (2000), Secs. 7–8: sensitivity, condition number and α_min.

Each test names the statement or value of the paper it checks, its source and the tolerance's
reason.  See docs/reproduction.md §1.4 for the α_min table.
"""

from __future__ import annotations

import numpy as np
import pytest

from honed.probe.design import (
    alpha_min_closed_form,
    alpha_min_formula,
    artifact_normals,
    compare_alpha_min,
    find_alpha_min,
    minimax_approach,
    sweep_design,
)
from honed.probe.model import make_artifact, make_measurements
from honed.probe.uncertainty import propagate_uncertainty
from tests.tolerances import PROBE_ALPHA_FORMULA_DEG, PROBE_ALPHA_MIN_DEG


def test_alpha_min_formula_as_printed_matches_quoted_values():
    # Sec. 8, α_min = atan(tan φ/√2), φ = acos(−cos θ_max/√2) − θ_max + π/2; quoted values
    # (reference README): ≈ 26° at θ_max = 10°, 5.5° at 30°. Tolerance: half a unit of the last
    # quoted digit.
    values = alpha_min_formula([10.0, 30.0])
    assert values[0] == pytest.approx(26.0, abs=2 * PROBE_ALPHA_FORMULA_DEG)  # "about 26"
    assert values[1] == pytest.approx(5.5, abs=0.05)
    # it turns negative at θ_max = atan(1/√2) = 35.26° (the README's "about 37°" is a bit high)
    assert float(alpha_min_formula(35.26)) > 0 > float(alpha_min_formula(35.27))
    assert float(alpha_min_formula(0.0)) == pytest.approx(np.degrees(np.arctan(1 / np.sqrt(2))))


@pytest.mark.parametrize("geometry", ["corner", "pyramid"])
def test_alpha_min_formula_gives_infeasible_artifacts(geometry):
    # Sec. 8: "the smallest block angle possible under this constraint" — an artifact built with
    # the formula's α cannot be oriented with every approach angle ≤ θ_max in either geometry.
    cmp = compare_alpha_min([5.0, 10.0, 20.0, 30.0], geometry=geometry)
    assert np.all(cmp.formula_worst_approach_deg > cmp.theta_max_deg + 5.0)
    assert np.all(cmp.numerical_deg > cmp.formula_deg + 30.0)


def test_paper_artifact_alpha_60_is_minimal_for_theta_30_as_a_pyramid():
    # Sec. 9: α = 60°. Read as a pyramid (α between facet and axis), a 60° artifact is exactly the
    # smallest one a θ_max = 30° probe can calibrate on, with all approach angles equal (Sec. 8).
    assert find_alpha_min(30.0, geometry="pyramid") == pytest.approx(60.0, abs=PROBE_ALPHA_MIN_DEG)
    a, theta = minimax_approach(artifact_normals(60.0, geometry="pyramid"))
    assert theta == pytest.approx(30.0, abs=1e-9)
    np.testing.assert_allclose(a, [0.0, 0.0, -1.0], atol=1e-12)


def test_corner_closed_form_has_the_papers_sqrt2_structure():
    # Our derivation for the block corner: α_min = 90° − 2·atan(tan θ_max/√2); the numerical
    # minimum (Brent, 1e-10 deg) agrees to PROBE_ALPHA_MIN_DEG.
    for theta in (5.0, 15.0, 25.0, 35.0, 45.0):
        assert find_alpha_min(theta) == pytest.approx(
            float(alpha_min_closed_form(theta)), abs=PROBE_ALPHA_MIN_DEG
        )
    # at θ_max = 54.74° the block's own corner (α = 0, orthogonal normals) becomes feasible
    assert find_alpha_min(54.7357) == 0.0


def test_eq16_sensitivity_of_residual_to_reading():
    # Eq. (16): |∂δ/∂γ| = |n_j·a| ≤ 1.  Checked on the residual of Eq. (4) by a central
    # difference (exact for a linear function: only rounding, 1e-9).
    n = np.array([0.0, 0.6, 0.8])
    a = np.array([0.1, -0.2, -0.97])
    a /= np.linalg.norm(a)
    art = make_artifact([1], [n], [3.0])

    def residual(gamma):
        from honed.probe.model import design_matrix

        meas = make_measurements([1], [[1.0, 2.0, 3.0]], [gamma])
        A, b = design_matrix(meas, art)
        return float(A[0] @ np.concatenate([a, [0.5, 0.5, 0.5]]) - b[0])

    slope = (residual(1.0 + 1e-3) - residual(1.0 - 1e-3)) / 2e-3
    assert slope == pytest.approx(n @ a, abs=1e-9)
    assert abs(slope) <= 1.0


def test_eqs17_19_sensitivity_to_quill_is_the_normal():
    # Eqs. (17)–(19): ∂δ/∂P_q = n.  With isotropic quill noise σ_q its contribution to the
    # covariance is therefore σ_q² G⁻¹ (all residuals equally sensitive).
    from honed.probe.uncertainty import solve_calibration

    normals = artifact_normals(60.0)
    a, _ = minimax_approach(normals)
    gamma = np.tile(np.linspace(0, 4, 5), 3)
    facet = np.repeat([1, 2, 3], 5)
    quill = np.random.default_rng(0).normal(size=(15, 3))
    x = quill + gamma[:, None] * a
    art = make_artifact([1, 2, 3], normals, [float(normals[0] @ x[0]), 0.0, 0.0])
    meas = make_measurements(facet, quill, gamma)
    lin = propagate_uncertainty(meas, art, sigma_gamma=0.0, sigma_quill=0.002)
    _, _, ginv = solve_calibration(meas, art)
    np.testing.assert_allclose(lin.contributions["quill"], 4e-6 * ginv, rtol=1e-12)


def test_sec8_condition_number_claims():
    # Sec. 8: (2) a large threshold gives a large κ(G); (3) the facet angle should be close to
    # zero (block-corner reading: κ grows with α).  Monotonic trends: no tolerance needed.
    offset = sweep_design("gamma_offset", [0.0, 10.0, 100.0])
    assert np.all(np.diff(offset.condition_number) > 0)
    alpha = sweep_design("alpha", [10.0, 30.0, 50.0, 70.0])
    assert np.all(np.diff(alpha.condition_number) > 0)
    # (1) "the number of measurements ... as large as realistically possible": right for the
    # uncertainty (falls with k) but κ(G), a ratio, does not fall with k.
    k = sweep_design("points_per_facet", [4, 16, 64])
    assert np.all(np.diff(k.point_uncertainty) < 0)
    assert not np.all(np.diff(k.condition_number) < 0)

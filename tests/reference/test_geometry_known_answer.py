"""Known-answer tests of the geometry fits in the style of ISO 10360-6 / ASME B89.4.10.

Published value: none -- the truth is known by construction (null-space method, see
honed.geometry.reference): each set's least-squares feature is the exact feature it was built
from.  Requirement (issue 2): recover it to GEOMETRY_KNOWN_LENGTH_MM = 1e-9 mm in position and
size and GEOMETRY_KNOWN_ANGLE_RAD = 1e-9 rad in orientation, with the data placed 1000-5000 mm
from the origin and arbitrarily rotated.  Tolerance reason: see tests/tolerances.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from honed.geometry import fit_circle, fit_line, fit_plane, fit_sphere
from honed.geometry.reference import (
    REFERENCE_FEATURES,
    make_reference_circle,
    make_reference_line,
    make_reference_plane,
    make_reference_sphere,
    measure_deviation,
    run_known_answer_suite,
)
from tests.tolerances import GEOMETRY_KNOWN_ANGLE_RAD, GEOMETRY_KNOWN_LENGTH_MM

N_SETS = 150  # per feature; the documented table uses 1000 (python -m honed.geometry.reference)


@pytest.fixture(scope="module")
def suite():
    return {row.feature: row for row in run_known_answer_suite(n_sets=N_SETS, rng=2026)}


@pytest.mark.parametrize("feature", REFERENCE_FEATURES)
def test_random_sets_recovered(suite, feature):
    row = suite[feature]
    assert row.min_distance_mm >= 1000.0 - 500.0  # centres ≥ 1000 mm, sizes ≤ 500 mm
    assert row.worst_position_mm <= GEOMETRY_KNOWN_LENGTH_MM
    if feature in ("circle", "circle-vertical", "sphere"):
        assert row.worst_size_mm <= GEOMETRY_KNOWN_LENGTH_MM
    else:
        assert row.worst_angle_rad <= GEOMETRY_KNOWN_ANGLE_RAD


def _check(ref):
    deviation = measure_deviation(ref)
    assert deviation["position_mm"] <= GEOMETRY_KNOWN_LENGTH_MM
    if ref.size is not None:
        assert deviation["size_mm"] <= GEOMETRY_KNOWN_LENGTH_MM
    if ref.orientation is not None:
        assert deviation["angle_rad"] <= GEOMETRY_KNOWN_ANGLE_RAD


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("arc_deg", [15.0, 30.0, 90.0, 180.0, 360.0])
def test_circle_arcs_far_from_origin(seed, arc_deg):
    # Short arcs are the ill-conditioned case (ISO 10360-6 tests arcs down to small spans).
    _check(
        make_reference_circle(
            n_points=25, radius=40.0, arc_deg=arc_deg, residual_rms=0.02, distance=3000.0, rng=seed
        )
    )


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("arc_deg", [30.0, 90.0, 160.0])
def test_vertical_height_maps(seed, arc_deg):
    # An edge-radius-like profile: r = 40 µm, z noise 0.2 µm, 1000 mm from the origin.
    _check(
        make_reference_circle(
            n_points=60,
            radius=0.04,
            arc_deg=arc_deg,
            residual_rms=2e-4,
            residual="vertical",
            distance=1000.0,
            rng=seed,
        )
    )


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("cap_deg", [40.0, 90.0, 180.0])
def test_sphere_caps(seed, cap_deg):
    _check(
        make_reference_sphere(
            radius=10.0, cap_deg=cap_deg, residual_rms=0.005, distance=2000.0, rng=seed
        )
    )


@pytest.mark.parametrize("seed", range(5))
def test_plane_and_lines_at_5000_mm(seed):
    _check(make_reference_plane(size=20.0, residual_rms=0.002, distance=5000.0, rng=seed))
    _check(make_reference_line(dim=2, length=20.0, residual_rms=0.002, distance=5000.0, rng=seed))
    _check(make_reference_line(dim=3, length=20.0, residual_rms=0.002, distance=5000.0, rng=seed))


def test_fit_residuals_equal_the_constructed_residuals():
    # Not only the feature: the residuals the fit reports are the ones built into the data.
    ref = make_reference_circle(arc_deg=120.0, residual_rms=0.05, rng=9)
    np.testing.assert_allclose(fit_circle(ref.points).residuals, ref.residuals, rtol=0, atol=1e-9)
    ref = make_reference_plane(rng=9)
    fit = fit_plane(ref.points)
    sign = np.sign(fit.normal @ ref.orientation)
    np.testing.assert_allclose(sign * fit.residuals, ref.residuals, rtol=0, atol=1e-9)
    ref = make_reference_sphere(rng=9)
    np.testing.assert_allclose(fit_sphere(ref.points).residuals, ref.residuals, rtol=0, atol=1e-9)
    ref = make_reference_line(dim=3, rng=9)
    np.testing.assert_allclose(
        fit_line(ref.points).residuals, np.linalg.norm(ref.residuals, axis=1), rtol=0, atol=1e-9
    )
    ref = make_reference_circle(arc_deg=100.0, residual="vertical", rng=9)
    np.testing.assert_allclose(
        fit_circle(ref.points, residual="vertical").residuals, ref.residuals, rtol=0, atol=1e-9
    )


def test_a_wrong_fit_would_fail():
    # The suite can fail: Kasa's algebraic circle is not the least-squares one on a short noisy
    # arc, and it misses the known answer by far more than the tolerance.
    ref = make_reference_circle(arc_deg=60.0, residual_rms=0.5, rng=1)
    kasa = fit_circle(ref.points, method="kasa")
    assert ref.size is not None
    assert abs(kasa.radius - ref.size) > 1e3 * GEOMETRY_KNOWN_LENGTH_MM

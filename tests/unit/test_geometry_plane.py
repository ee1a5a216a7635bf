"""Unit tests of honed.geometry.plane: results, conventions, covariance and every error path."""

from __future__ import annotations

import json

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.geometry import PlaneFit, fit_plane


def _tilted_points(n: int = 20, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-50, 50, size=(n, 2))
    z = 0.01 * xy[:, 0] - 0.02 * xy[:, 1] + rng.normal(0, 0.01, n)
    return np.column_stack([xy, z]) + [1200.0, -800.0, 300.0]


def test_fields_and_definitions():
    pts = _tilted_points()
    fit = fit_plane(pts)
    assert isinstance(fit, PlaneFit)
    np.testing.assert_allclose(np.linalg.norm(fit.normal), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fit.centroid, pts.mean(axis=0), rtol=1e-15)
    np.testing.assert_allclose(fit.offset, fit.normal @ fit.centroid, rtol=1e-14)
    np.testing.assert_allclose(fit.residuals, pts @ fit.normal - fit.offset, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fit.rms, np.sqrt(np.mean(fit.residuals**2)), rtol=1e-14)
    assert fit.flatness == pytest.approx(fit.residuals.max() - fit.residuals.min())
    assert fit.n_points == 20
    assert fit.sigma == pytest.approx(np.sqrt(np.sum(fit.residuals**2) / 17))
    np.testing.assert_allclose(fit.tangents @ fit.normal, 0.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fit.distance(pts[:3]), fit.residuals[:3], rtol=0, atol=1e-12)


def test_sign_convention_largest_component_positive():
    pts = _tilted_points()
    fit = fit_plane(pts)
    assert fit.normal[np.argmax(np.abs(fit.normal))] > 0
    assert fit_plane(pts[::-1]).normal @ fit.normal > 0


def test_normal_hint_sets_the_sign():
    pts = _tilted_points()
    down = fit_plane(pts, normal_hint=[0, 0, -1])
    assert down.normal[2] < 0
    np.testing.assert_allclose(down.normal, -fit_plane(pts).normal, rtol=0, atol=1e-15)
    np.testing.assert_allclose(down.offset, -fit_plane(pts).offset, rtol=1e-14)
    assert np.all(np.sign(down.residuals) == -np.sign(fit_plane(pts).residuals))


def test_covariance_is_rank_three_and_singular_along_the_normal():
    fit = fit_plane(_tilted_points())
    cov = fit.covariance
    np.testing.assert_allclose(cov, cov.T, rtol=0, atol=1e-20)
    eig = np.linalg.eigvalsh(cov)
    assert eig[0] <= 1e-12 * eig[-1]
    assert eig[1] > 0
    null = np.concatenate([fit.normal, [0.0]])
    np.testing.assert_allclose(cov @ null, 0.0, rtol=0, atol=1e-14 * eig[-1])
    np.testing.assert_allclose(fit.normal_stderr, np.sqrt(np.diag(cov)[:3]), rtol=1e-14)
    assert fit.offset_stderr == pytest.approx(np.sqrt(cov[3, 3]), rel=1e-14)


def test_three_points_are_exact_and_have_no_uncertainty():
    fit = fit_plane([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    np.testing.assert_allclose(fit.normal, [0, 0, 1], atol=1e-15)
    assert np.isnan(fit.sigma)
    assert np.all(np.isnan(fit.covariance))
    assert "no residual degrees of freedom" in fit.warnings[0]


def test_to_dict_is_json_safe_with_units_and_summary():
    fit = fit_plane(_tilted_points())
    data = fit.to_dict()
    json.dumps(data)
    assert data["units"]["offset"] == "mm"
    assert len(data["covariance"]) == 4
    text = fit.summary()
    assert "PlaneFit: 20 points" in text and "flatness" in text


def test_rejects_wrong_columns():
    with pytest.raises(InputError, match="must have 3 columns"):
        fit_plane(np.zeros((5, 2)))


def test_rejects_one_dimensional_input():
    with pytest.raises(InputError, match=r"must be an \(n, d\) array"):
        fit_plane([1.0, 2.0, 3.0])


def test_rejects_non_finite():
    pts = _tilted_points()
    pts[3, 1] = np.nan
    with pytest.raises(
        InputError, match=r"non-finite value\(s\), the first \(NaN\) at index \(3, 1\)"
    ):
        fit_plane(pts)


def test_rejects_non_numeric():
    with pytest.raises(InputError, match="must be numeric"):
        fit_plane([["a", "b", "c"]] * 3)


def test_too_few_points():
    with pytest.raises(DegenerateError, match="need at least 3 points for a plane fit; got 2"):
        fit_plane([[0, 0, 0], [1, 0, 0.0]])


def test_identical_points():
    with pytest.raises(DegenerateError, match="all 4 points for a plane fit are identical"):
        fit_plane([[1000.0, 2000.0, 3.0]] * 4)


def test_collinear_points():
    t = np.linspace(0, 1, 5)[:, None]
    with pytest.raises(DegenerateError, match="are collinear.*a plane needs points off one"):
        fit_plane(1000.0 + t * [1.0, 2.0, 3.0])


@pytest.mark.parametrize("hint", [[0, 0], [0, 0, 0], [[0, 0, 1]]])
def test_bad_normal_hint(hint):
    with pytest.raises(InputError, match="normal_hint must be a"):
        fit_plane(_tilted_points(), normal_hint=hint)


def test_non_finite_normal_hint():
    with pytest.raises(InputError, match="normal_hint has 1 non-finite"):
        fit_plane(_tilted_points(), normal_hint=[0, np.inf, 1])

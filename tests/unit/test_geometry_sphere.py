"""Unit tests of honed.geometry.sphere: against scipy, covariance and every error path."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import least_squares

import honed.geometry.sphere as sphere_module
from honed.errors import DegenerateError, HonedWarning, InputError
from honed.geometry import SphereFit, fit_sphere
from honed.geometry._common import levenberg_marquardt


def _cap(n=40, radius=12.5, cap_deg=70.0, sigma=0.02, seed=5):
    rng = np.random.default_rng(seed)
    cos_polar = rng.uniform(np.cos(np.radians(cap_deg)), 1.0, n)
    azimuth = rng.uniform(0, 2 * np.pi, n)
    sin_polar = np.sqrt(1 - cos_polar**2)
    u = np.column_stack([sin_polar * np.cos(azimuth), sin_polar * np.sin(azimuth), cos_polar])
    return np.array([250.0, -400.0, 90.0]) + radius * u + rng.normal(0, sigma, (n, 3))


def _jac(pts, p):
    d = pts - p[:3]
    dist = np.linalg.norm(d, axis=1)
    return np.column_stack([-d / dist[:, None], -np.ones(len(pts))])


def test_matches_scipy_and_is_stationary():
    pts = _cap()

    def resid(p):
        return np.linalg.norm(pts - p[:3], axis=1) - p[3]

    ref = least_squares(
        resid,
        [250.0, -400.0, 80.0, 10.0],
        jac=lambda p: _jac(pts, p),
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    fit = fit_sphere(pts)
    assert isinstance(fit, SphereFit) and fit.converged
    p = np.array([*fit.center, fit.radius])
    # MINPACK stops when the cost stops decreasing beyond rounding: agreement to ~1e-9 mm.
    np.testing.assert_allclose(p, ref.x, rtol=0, atol=1e-8)
    gradient = _jac(pts, p).T @ resid(p)
    ref_gradient = _jac(pts, ref.x).T @ resid(ref.x)
    assert np.linalg.norm(gradient) <= max(np.linalg.norm(ref_gradient), 1e-12)
    np.testing.assert_allclose(fit.residuals, resid(p), rtol=0, atol=1e-12)


def test_covariance_is_sigma2_inverse_jtj():
    pts = _cap()
    fit = fit_sphere(pts)
    jac = _jac(pts, np.array([*fit.center, fit.radius]))
    sigma2 = np.sum(fit.residuals**2) / (len(pts) - 4)
    np.testing.assert_allclose(fit.covariance, sigma2 * np.linalg.inv(jac.T @ jac), rtol=1e-8)
    np.testing.assert_allclose(fit.center_stderr, np.sqrt(np.diag(fit.covariance)[:3]))
    assert fit.radius_stderr == pytest.approx(np.sqrt(fit.covariance[3, 3]))
    assert fit.sigma == pytest.approx(np.sqrt(sigma2))


def test_four_points_exact_without_uncertainty():
    pts = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, 0, 1.0]]
    fit = fit_sphere(pts)
    np.testing.assert_allclose(fit.center, 0.0, atol=1e-14)
    assert fit.radius == pytest.approx(1.0, abs=1e-14)
    assert np.isnan(fit.sigma) and np.all(np.isnan(fit.covariance))
    assert "no residual degrees of freedom" in fit.warnings[0]


def test_to_dict_and_summary():
    fit = fit_sphere(_cap())
    data = fit.to_dict()
    json.dumps(data)
    assert data["units"]["radius"] == "mm" and len(data["center"]) == 3
    assert "SphereFit: 40 points" in fit.summary()


def test_rejects_two_columns():
    with pytest.raises(InputError, match="must have 3 columns"):
        fit_sphere(np.ones((6, 2)))


def test_rejects_nan():
    pts = _cap()
    pts[2, 2] = np.nan
    with pytest.raises(InputError, match=r"points has 1 non-finite value\(s\)"):
        fit_sphere(pts)


def test_too_few_points():
    with pytest.raises(DegenerateError, match="need at least 4 points for a sphere fit; got 3"):
        fit_sphere(np.eye(3))


def test_identical_points():
    with pytest.raises(DegenerateError, match="all 6 points for a sphere fit are identical"):
        fit_sphere([[10.0, 20.0, 30.0]] * 6)


def test_collinear_points():
    t = np.linspace(0, 1, 6)[:, None]
    with pytest.raises(DegenerateError, match="sphere fit are collinear"):
        fit_sphere(t * [1.0, 1.0, 1.0])


def test_coplanar_points():
    t = np.radians(np.arange(0, 360, 30))
    circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)]) * 10 + 1000.0
    with pytest.raises(DegenerateError, match="coplanar.*a sphere needs points off one plane"):
        fit_sphere(circle)


def test_non_convergence_warns_and_is_recorded(monkeypatch):
    def stuck(fun, start, **kwargs):
        p, r, jac, _, _ = levenberg_marquardt(fun, start, **kwargs)
        return p, r, jac, False, 200

    monkeypatch.setattr(sphere_module, "levenberg_marquardt", stuck)
    with pytest.warns(HonedWarning, match="sphere fit did not converge in 200 iterations"):
        fit = fit_sphere(_cap())
    assert not fit.converged and "NOT converged" in fit.summary()


def test_algebraic_plane_solution_is_degenerate(monkeypatch):
    def plane_svd(a, full_matrices=False):
        return None, None, np.eye(4)  # last singular vector (0, 0, 0, 1): A = 0

    monkeypatch.setattr(sphere_module.np.linalg, "svd", plane_svd)
    with pytest.raises(DegenerateError, match="returned a plane"):
        sphere_module._taubin_sphere(np.eye(4)[:, :3])

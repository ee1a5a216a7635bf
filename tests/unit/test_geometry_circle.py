"""Unit tests of honed.geometry.circle: every method against an independent implementation,
vertical residuals, arc span, uncertainties and every error path."""

from __future__ import annotations

import json

import circle_fit
import numpy as np
import pytest
from scipy.optimize import least_squares

import honed.geometry.circle as circle_module
from honed.errors import DegenerateError, HonedWarning, InputError
from honed.geometry import CIRCLE_METHODS, CircleFit, fit_circle
from honed.geometry._common import levenberg_marquardt


def _arc(n=25, radius=20.0, arc_deg=120.0, sigma=0.3, center=(3.0, -5.0), seed=3):
    rng = np.random.default_rng(seed)
    t = np.radians(rng.uniform(0, arc_deg, n))
    exact = np.asarray(center) + radius * np.column_stack([np.cos(t), np.sin(t)])
    return exact + rng.normal(0, sigma, (n, 2))


def _height_map(n=40, radius=0.05, half_deg=50.0, sigma=2e-4, seed=4, sign=1.0):
    rng = np.random.default_rng(seed)
    x = np.linspace(
        -radius * np.sin(np.radians(half_deg)), radius * np.sin(np.radians(half_deg)), n
    )
    z = sign * np.sqrt(radius**2 - x**2) + rng.normal(0, sigma, n)
    return np.column_stack([x + 12.0, z - 3.0])


# --- every method against an independent implementation ------------------------------------


@pytest.mark.parametrize(
    ("method", "peer"),
    [
        ("pratt", circle_fit.prattSVD),
        ("taubin", circle_fit.taubinSVD),
        ("hyper", circle_fit.hyperSVD),
    ],
)
def test_algebraic_methods_match_chernov_reference_code(method, peer):
    # circle-fit ports N. Chernov's MATLAB code (PrattSVD.m, TaubinSVD.m, HyperSVD.m).
    pts = _arc()
    fit = fit_circle(pts, method=method)
    xc, yc, r, _ = peer(pts)
    np.testing.assert_allclose(fit.center, [xc, yc], rtol=0, atol=1e-10)
    assert fit.radius == pytest.approx(r, abs=1e-10)


def test_kasa_matches_the_linear_least_squares_definition():
    # Kasa (1976): x² + y² + B x + C y + D = 0 by ordinary least squares in raw coordinates.
    pts = _arc()
    x, y = pts.T
    b, c, d = np.linalg.lstsq(np.column_stack([x, y, np.ones_like(x)]), -(x**2 + y**2), rcond=None)[
        0
    ]
    fit = fit_circle(pts, method="kasa")
    np.testing.assert_allclose(fit.center, [-b / 2, -c / 2], rtol=0, atol=1e-10)
    assert fit.radius == pytest.approx(np.sqrt(b * b / 4 + c * c / 4 - d), abs=1e-10)


def _circle_jacobian(pts, p):
    d = pts - p[:2]
    dist = np.linalg.norm(d, axis=1)
    return np.column_stack([-d / dist[:, None], -np.ones(len(pts))])


def test_geometric_matches_scipy_least_squares_and_is_stationary():
    pts = _arc()

    def resid(p):
        return np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]) - p[2]

    def jac(p):
        return _circle_jacobian(pts, p)

    ref = least_squares(
        resid, [0.0, 0.0, 10.0], jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    fit = fit_circle(pts)
    p = np.array([*fit.center, fit.radius])
    # MINPACK stops once the cost stops decreasing beyond its rounding (gradient ~1e-10 here),
    # so agreement is to ~1e-9 mm; honed's end game goes on to a gradient at rounding level.
    np.testing.assert_allclose(p, ref.x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(fit.residuals, resid(p), rtol=0, atol=1e-12)
    gradient = jac(p).T @ resid(p)
    assert np.linalg.norm(gradient) <= max(np.linalg.norm(jac(ref.x).T @ resid(ref.x)), 1e-12)
    assert fit.converged and fit.n_iterations > 0


def test_geometric_covariance_is_sigma2_inverse_jtj():
    pts = _arc()
    fit = fit_circle(pts)
    jac = _circle_jacobian(pts, np.array([*fit.center, fit.radius]))
    sigma2 = np.sum(fit.residuals**2) / (len(pts) - 3)
    np.testing.assert_allclose(fit.covariance, sigma2 * np.linalg.inv(jac.T @ jac), rtol=1e-8)
    np.testing.assert_allclose(fit.center_stderr, np.sqrt(np.diag(fit.covariance)[:2]))
    assert fit.radius_stderr == pytest.approx(np.sqrt(fit.covariance[2, 2]))
    assert fit.sigma == pytest.approx(np.sqrt(sigma2))


@pytest.mark.parametrize("method", CIRCLE_METHODS)
def test_every_method_reports_orthogonal_residuals_at_its_estimate(method):
    pts = _arc()
    fit = fit_circle(pts, method=method)
    np.testing.assert_allclose(
        fit.residuals, np.linalg.norm(pts - fit.center, axis=1) - fit.radius, rtol=0, atol=1e-10
    )
    assert fit.method == method and fit.residual == "orthogonal" and fit.branch is None
    assert fit.converged
    assert np.all(np.isfinite(fit.covariance))


# --- vertical residuals ---------------------------------------------------------------------


@pytest.mark.parametrize(("sign", "branch"), [(1.0, "upper"), (-1.0, "lower")])
def test_vertical_matches_scipy_on_both_branches(sign, branch):
    pts = _height_map(sign=sign)
    x, z = pts.T

    def resid(p):
        return sign * (z - p[1]) - np.sqrt(p[2] ** 2 - (x - p[0]) ** 2)

    def jac(p):
        u = x - p[0]
        h = np.sqrt(p[2] ** 2 - u**2)
        return np.column_stack([-u / h, -sign * np.ones_like(x), -p[2] / h])

    ref = least_squares(
        resid, [12.0, -3.0, 0.05], jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    fit = fit_circle(pts, residual="vertical")
    assert fit.branch == branch and fit.residual == "vertical" and fit.converged
    p = np.array([*fit.center, fit.radius])
    # As above: MINPACK's stopping point is good to ~1e-10 of the 50 µm radius's coordinates.
    np.testing.assert_allclose(p, ref.x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fit.residuals, resid(p), rtol=0, atol=1e-14)
    gradient = jac(p).T @ resid(p)
    assert np.linalg.norm(gradient) <= max(np.linalg.norm(jac(ref.x).T @ resid(ref.x)), 1e-13)
    # Covariance from the vertical Jacobian.
    sigma2 = np.sum(fit.residuals**2) / (len(x) - 3)
    np.testing.assert_allclose(fit.covariance, sigma2 * np.linalg.inv(jac(p).T @ jac(p)), rtol=1e-7)


def test_vertical_start_is_widened_to_cover_every_x():
    # Points reaching to within 0.01° of the circle's sides: the Taubin start's radius may be
    # too small for every |x − cx| < r; the fit must still succeed and stay in the domain.
    radius = 10.0
    x = radius * np.sin(np.radians(np.linspace(-89.99, 89.99, 61)))
    rng = np.random.default_rng(2)
    z = np.sqrt(radius**2 - x**2) + rng.normal(0, 0.002, x.size)
    fit = fit_circle(np.column_stack([x, z]), residual="vertical")
    assert fit.converged
    assert np.all(np.abs(x - fit.center[0]) < fit.radius)
    assert fit.radius == pytest.approx(radius, abs=0.01)


def test_vertical_differs_from_orthogonal_on_the_same_data():
    pts = _height_map(sigma=1e-3)
    vertical = fit_circle(pts, residual="vertical")
    orthogonal = fit_circle(pts)
    assert abs(vertical.radius - orthogonal.radius) > 1e-7


# --- arc span and exact data -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("angles", "span"), [([0, 30, 60], 60), ([350, 10, 20], 30), ([0, 90, 180, 270], 270)]
)
def test_arc_span(angles, span):
    t = np.radians(angles)
    pts = np.column_stack([np.cos(t), np.sin(t)]) * 7.0 + [100.0, 200.0]
    assert fit_circle(pts).arc_span_deg == pytest.approx(span, abs=1e-9)


@pytest.mark.parametrize("method", CIRCLE_METHODS)
def test_three_points_are_exact_without_uncertainty(method):
    fit = fit_circle([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]], method=method)
    np.testing.assert_allclose(fit.center, [0, 0], atol=1e-14)
    assert fit.radius == pytest.approx(1.0, abs=1e-14)
    assert np.isnan(fit.sigma) and np.all(np.isnan(fit.covariance))
    assert any("no residual degrees of freedom" in w for w in fit.warnings)


def test_to_dict_and_summary():
    fit = fit_circle(_arc(), method="hyper")
    data = fit.to_dict()
    json.dumps(data)
    assert data["method"] == "hyper" and data["units"]["arc_span_deg"] == "deg"
    text = fit.summary()
    assert "CircleFit (hyper, orthogonal residuals): 25 points" in text and "converged" in text
    assert isinstance(fit, CircleFit)


# --- errors and warnings ---------------------------------------------------------------------


def test_unknown_method():
    with pytest.raises(
        InputError, match=r"method='lsq' is not supported; choose one of 'geometric'"
    ):
        fit_circle(_arc(), method="lsq")


def test_unknown_residual():
    with pytest.raises(InputError, match=r"residual='normal' is not supported; choose one of"):
        fit_circle(_arc(), residual="normal")


@pytest.mark.parametrize("method", ["kasa", "pratt", "taubin", "hyper"])
def test_vertical_needs_geometric(method):
    with pytest.raises(InputError, match="residual='vertical' needs method='geometric'"):
        fit_circle(_height_map(), method=method, residual="vertical")


def test_rejects_three_columns():
    with pytest.raises(InputError, match="must have 2 columns"):
        fit_circle(np.ones((5, 3)))


def test_rejects_nan():
    pts = _arc()
    pts[7, 0] = np.nan
    with pytest.raises(InputError, match=r"points has 1 non-finite value\(s\)"):
        fit_circle(pts)


def test_too_few_points():
    with pytest.raises(DegenerateError, match="need at least 3 points for a circle fit; got 2"):
        fit_circle([[0, 0], [1, 1.0]])


def test_identical_points():
    with pytest.raises(DegenerateError, match="all 5 points for a circle fit are identical"):
        fit_circle([[1234.5, -987.6]] * 5)


@pytest.mark.parametrize("method", CIRCLE_METHODS)
def test_collinear_points(method):
    t = np.linspace(-1, 1, 7)[:, None]
    with pytest.raises(DegenerateError, match="are collinear.*a circle needs points off one"):
        fit_circle(1000.0 + t * [3.0, 4.0], method=method)


def test_algebraic_line_solution_is_degenerate():
    with pytest.raises(DegenerateError, match="returned a straight line"):
        circle_module._from_coefficients(np.array([0.0, 1.0, 0.0, 0.0]))


def test_non_convergence_warns_and_is_recorded(monkeypatch):
    def stuck(fun, start, **kwargs):
        p, r, jac, _, _ = levenberg_marquardt(fun, start, **kwargs)
        return p, r, jac, False, 200

    monkeypatch.setattr(circle_module, "levenberg_marquardt", stuck)
    with pytest.warns(HonedWarning, match="did not converge in 200 iterations"):
        fit = fit_circle(_arc())
    assert not fit.converged and "did not converge" in fit.warnings[0]
    assert "NOT converged" in fit.summary()


def test_non_finite_algebraic_start_is_degenerate(monkeypatch):
    monkeypatch.setattr(
        circle_module, "_algebraic", lambda x, y, method: (np.array([np.nan, 0.0]), 1.0)
    )
    with pytest.raises(DegenerateError, match="found no finite circle"):
        fit_circle(_arc())

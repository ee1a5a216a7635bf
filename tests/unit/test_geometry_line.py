"""Unit tests of honed.geometry.line: 2-D and 3-D results, conventions and error paths."""

from __future__ import annotations

import json

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.geometry import LineFit, fit_line


def _points(dim: int, n: int = 25, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = rng.uniform(-40, 40, n)
    direction = np.array([3.0, -4.0, 12.0][:dim])
    direction /= np.linalg.norm(direction)
    return 1500.0 + t[:, None] * direction + rng.normal(0, 0.01, (n, dim))


def test_2d_fields_and_signed_residuals():
    pts = _points(2)
    fit = fit_line(pts)
    assert isinstance(fit, LineFit)
    np.testing.assert_allclose(fit.point, pts.mean(axis=0), rtol=1e-15)
    assert fit.direction[np.argmax(np.abs(fit.direction))] > 0
    assert fit.normal is not None
    np.testing.assert_allclose(fit.normal, [-fit.direction[1], fit.direction[0]], rtol=0)
    np.testing.assert_allclose(fit.residuals, (pts - fit.point) @ fit.normal, atol=1e-12)
    assert np.any(fit.residuals < 0) and np.any(fit.residuals > 0)
    assert fit.straightness == pytest.approx(fit.residuals.max() - fit.residuals.min())
    assert fit.sigma == pytest.approx(np.sqrt(np.sum(fit.residuals**2) / 23))
    # Tilt uncertainty sigma / sqrt(sum t^2) with t the along-line coordinates.
    t = (pts - fit.point) @ fit.direction
    assert fit.direction_stderr_rad == pytest.approx(fit.sigma / np.sqrt(np.sum(t**2)))
    assert fit.point_stderr == pytest.approx(fit.sigma / 5.0)


def test_3d_unsigned_residuals_and_straightness():
    pts = _points(3)
    fit = fit_line(pts)
    assert fit.normal is None
    d = pts - fit.point
    dist = np.linalg.norm(d - np.outer(d @ fit.direction, fit.direction), axis=1)
    np.testing.assert_allclose(fit.residuals, dist, rtol=1e-12)
    assert np.all(fit.residuals >= 0)
    assert fit.straightness == pytest.approx(2 * dist.max())
    assert fit.sigma == pytest.approx(np.sqrt(np.sum(dist**2) / (2 * 25 - 4)))


def test_two_points_exact_without_uncertainty():
    fit = fit_line([[0, 0], [3, 4.0]])
    np.testing.assert_allclose(fit.direction, [0.6, 0.8], rtol=1e-15)
    assert np.isnan(fit.sigma) and np.isnan(fit.direction_stderr_rad)
    assert "no residual degrees of freedom" in fit.warnings[0]


def test_to_dict_and_summary():
    fit = fit_line(_points(3))
    data = fit.to_dict()
    json.dumps(data)
    assert data["normal"] is None and data["units"]["straightness"] == "mm"
    assert "LineFit (3-D): 25 points" in fit.summary()


def test_rejects_wrong_columns():
    with pytest.raises(InputError, match="must have 2 or 3 columns"):
        fit_line(np.zeros((4, 4)))


def test_rejects_infinite():
    pts = _points(2)
    pts[0, 0] = np.inf
    with pytest.raises(InputError, match=r"the first \(infinite\) at index \(0, 0\)"):
        fit_line(pts)


def test_too_few_points():
    with pytest.raises(DegenerateError, match="need at least 2 points for a line fit; got 1"):
        fit_line([[1.0, 2.0, 3.0]])


def test_identical_points():
    with pytest.raises(DegenerateError, match="all 3 points for a line fit are identical"):
        fit_line([[5.0, 5.0]] * 3)

"""The reported standard errors against seeded Monte Carlo scatter (simulation with known
parameters).

Truth: data simulated from a known feature with independent Gaussian noise of known σ.  For
each fit the sample standard deviation of the estimates over 400 trials must match the RMS of
the reported standard errors within GEOMETRY_STDERR_RTOL (reason in tests/tolerances.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from honed.geometry import fit_circle, fit_plane, fit_sphere
from tests.tolerances import GEOMETRY_STDERR_RTOL

TRIALS = 400


def _compare(estimates, stderrs):
    estimates, stderrs = np.asarray(estimates), np.asarray(stderrs)
    scatter = estimates.std(axis=0, ddof=1)
    reported = np.sqrt(np.mean(stderrs**2, axis=0))
    np.testing.assert_allclose(reported, scatter, rtol=GEOMETRY_STDERR_RTOL)


def test_plane_normal_and_offset_stderr():
    rng = np.random.default_rng(10)
    xy = rng.uniform(-30, 30, (25, 2))
    base = np.column_stack([xy, 0.02 * xy[:, 0]]) + [1500.0, 200.0, -700.0]
    normal = np.array([-0.02, 0.0, 1.0]) / np.sqrt(1.0004)
    est, err = [], []
    for _ in range(TRIALS):
        fit = fit_plane(base + rng.normal(0, 0.01, 25)[:, None] * normal)
        est.append([*fit.normal[:2], fit.offset])
        err.append([*fit.normal_stderr[:2], fit.offset_stderr])
    _compare(est, err)


def test_circle_geometric_stderr():
    rng = np.random.default_rng(11)
    t = np.radians(np.linspace(0, 120, 30))
    exact = np.array([2000.0, -1000.0]) + 40.0 * np.column_stack([np.cos(t), np.sin(t)])
    est, err = [], []
    for _ in range(TRIALS):
        fit = fit_circle(exact + rng.normal(0, 0.05, exact.shape))
        est.append([*fit.center, fit.radius])
        err.append([*fit.center_stderr, fit.radius_stderr])
    _compare(est, err)


def test_circle_vertical_stderr():
    rng = np.random.default_rng(12)
    x = np.linspace(-0.03, 0.03, 50)
    exact_z = np.sqrt(0.04**2 - x**2)
    est, err = [], []
    for _ in range(TRIALS):
        fit = fit_circle(
            np.column_stack([x, exact_z + rng.normal(0, 2e-4, x.size)]), residual="vertical"
        )
        est.append([*fit.center, fit.radius])
        err.append([*fit.center_stderr, fit.radius_stderr])
    _compare(est, err)


def test_sphere_stderr():
    rng = np.random.default_rng(13)
    u = rng.normal(size=(30, 3))
    u[:, 2] = np.abs(u[:, 2])  # a hemisphere
    u /= np.linalg.norm(u, axis=1)[:, None]
    exact = np.array([-800.0, 1200.0, 300.0]) + 12.5 * u
    est, err = [], []
    for _ in range(TRIALS):
        fit = fit_sphere(exact + rng.normal(0, 0.01, exact.shape))
        est.append([*fit.center, fit.radius])
        err.append([*fit.center_stderr, fit.radius_stderr])
    _compare(est, err)


def test_a_wrong_stderr_would_fail():
    # Guard that the comparison can fail: halving the reported errors is caught.
    with pytest.raises(AssertionError):
        _compare(np.random.default_rng(0).normal(size=(TRIALS, 2)), np.full((TRIALS, 2), 0.5))

"""Coverage of the reported 95 % intervals over seeded simulated calibrations (issue 3, item 8).

Each simulation draws a localized artifact around the true one (from the covariance that the
evaluation is then told), noisy readings γ and noisy quill positions; the true t and a must lie
inside the reported interval about 95 % of the time.
"""

from __future__ import annotations

import numpy as np
import pytest

from honed.probe.design import artifact_normals, layout_gamma, minimax_approach
from honed.probe.model import make_artifact, make_measurements
from honed.probe.uncertainty import (
    artifact_covariance_from_sigmas,
    plan_monte_carlo,
    propagate_uncertainty,
    run_monte_carlo,
)
from tests.tolerances import PROBE_COVERAGE_ATOL

SIGMA_GAMMA = 0.00218  # PLT_B SDR, Table 1
SIGMA_QUILL = 0.00053  # touch-probe SDR, Table 1, as CMM noise
SIGMA_NORMAL = 3e-5
SIGMA_POSITION = 2e-4
T_TRUE = np.array([12.0, -35.0, 160.0])


def _truth(k=16):
    normals = artifact_normals(60.0)
    a, _ = minimax_approach(normals)
    a = a / 1.001  # readings 0.1 % long
    offsets = normals @ np.array([250.0, 300.0, -420.0]) + 5.0
    centers = normals * offsets[:, None]
    gamma = np.tile(layout_gamma(k, gamma_min=0.0, gamma_max=4.0), (3, 1))
    rng = np.random.default_rng(0)
    points = []
    for j, n in enumerate(normals):
        e1 = np.cross(n, [0.3, 0.5, 0.7])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        uv = rng.uniform(-8, 8, size=(k, 2))
        points.append(centers[j] + uv[:, :1] * e1 + uv[:, 1:] * e2)
    x = np.vstack(points)
    quill = x - T_TRUE - gamma.ravel()[:, None] * a
    art = make_artifact([1, 2, 3], normals, offsets)
    cov = artifact_covariance_from_sigmas(
        art, sigma_normal=SIGMA_NORMAL, sigma_position=SIGMA_POSITION, centers=centers
    )
    return art, cov, centers, np.repeat([1, 2, 3], k), quill, gamma.ravel(), a


def _simulate(rng, truth):
    art, cov, centers, facet, quill, gamma, _ = truth
    normals, offsets = art.normal.copy(), art.offset.copy()
    for j in range(3):
        w, v = np.linalg.eigh(cov[j])
        dz = v @ (np.sqrt(np.clip(w, 0, None)) * rng.standard_normal(4))
        n = normals[j] + dz[:3]
        normals[j] = n / np.linalg.norm(n)
        offsets[j] = (offsets[j] + dz[3]) / np.linalg.norm(n)
    located = make_artifact([1, 2, 3], normals, offsets)
    meas = make_measurements(
        facet,
        quill + SIGMA_QUILL * rng.standard_normal(quill.shape),
        gamma + SIGMA_GAMMA * rng.standard_normal(gamma.shape),
    )
    # the evaluation is told the localization's covariance, computed at the located planes
    cov_loc = artifact_covariance_from_sigmas(
        located, sigma_normal=SIGMA_NORMAL, sigma_position=SIGMA_POSITION, centers=centers
    )
    return meas, located, cov_loc


@pytest.mark.slow
def test_linear_95_percent_interval_covers_truth_95_percent_of_the_time():
    truth = _truth()
    h_true = np.concatenate([truth[-1], T_TRUE])
    rng = np.random.default_rng(2024)
    n_sim = 400
    inside = np.zeros((n_sim, 6), dtype=bool)
    for s in range(n_sim):
        meas, located, cov_loc = _simulate(rng, truth)
        lin = propagate_uncertainty(
            meas,
            located,
            sigma_gamma=SIGMA_GAMMA,
            sigma_quill=SIGMA_QUILL,
            artifact_covariance=cov_loc,
        )
        lo, hi = lin.interval(0.95)
        inside[s] = (lo <= h_true) & (h_true <= hi)
    coverage = inside.mean()
    assert abs(coverage - 0.95) < PROBE_COVERAGE_ATOL
    # each parameter on its own, with a wider band (N = 400: s.e. 1.1 %)
    assert np.all(np.abs(inside.mean(axis=0) - 0.95) < 2 * PROBE_COVERAGE_ATOL)


@pytest.mark.slow
def test_monte_carlo_95_percent_interval_covers_truth_95_percent_of_the_time():
    truth = _truth()
    h_true = np.concatenate([truth[-1], T_TRUE])
    rng = np.random.default_rng(7)
    n_sim = 200
    inside = np.zeros((n_sim, 6), dtype=bool)
    for s in range(n_sim):
        meas, located, cov_loc = _simulate(rng, truth)
        plan = plan_monte_carlo(
            meas,
            located,
            sigma_gamma=SIGMA_GAMMA,
            sigma_quill=SIGMA_QUILL,
            artifact_covariance=cov_loc,
        )
        mc = run_monte_carlo(plan, trials=4000, rng=s)
        # input PDFs centred on the observed values (GUM S1): the 2.5 / 97.5 % quantiles of
        # the trials are the reported coverage interval of the measurand
        inside[s] = (mc.interval_low <= h_true) & (h_true <= mc.interval_high)
    coverage = inside.mean()
    assert abs(coverage - 0.95) < PROBE_COVERAGE_ATOL * np.sqrt(2)

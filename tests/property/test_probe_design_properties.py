"""Property tests of honed.probe.design / uncertainty (hypothesis, bounded)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from honed.probe.design import approach_angles, minimax_approach
from honed.probe.model import make_artifact, make_measurements
from honed.probe.uncertainty import (
    plan_monte_carlo,
    propagate_uncertainty,
    simulate_trials,
    solve_calibration,
)
from tests.tolerances import PROBE_EXACT_MM

seeds = st.integers(min_value=0, max_value=2**31 - 1)


def _random_calibration(seed, *, offset=0.0):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 6))
    normals = rng.normal(size=(m, 3))
    normals[:, 2] = np.abs(normals[:, 2]) + 0.5
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    a = -normals.mean(axis=0)
    a = a / np.linalg.norm(a) * rng.uniform(0.99, 1.01)
    t = rng.uniform(-200, 200, size=3)
    offsets = rng.uniform(-300, 300, size=m)
    facet, quill, gamma = [], [], []
    for j in range(m):
        k = int(rng.integers(3, 9))
        e1 = np.cross(normals[j], [0.3, 0.5, 0.7])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(normals[j], e1)
        g = rng.uniform(-3, 3, size=k)
        for gi in g:
            x = normals[j] * offsets[j] + e1 * rng.uniform(-10, 10) + e2 * rng.uniform(-10, 10)
            quill.append(x - t - gi * a)
            gamma.append(gi + offset)
            facet.append(j + 1)
    meas = make_measurements(facet, np.array(quill), np.array(gamma))
    art = make_artifact(np.arange(1, m + 1), normals, offsets)
    return meas, art, t - offset * a, a


@given(seeds)
def test_noise_free_data_are_recovered_exactly_and_by_the_monte_carlo(seed):
    meas, art, t, a = _random_calibration(seed)
    h, _, _ = solve_calibration(meas, art)
    np.testing.assert_allclose(h, np.concatenate([a, t]), rtol=0, atol=PROBE_EXACT_MM)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.0, sigma_quill=0.0)
    trials = simulate_trials(plan, 3, np.random.SeedSequence(seed))
    np.testing.assert_allclose(trials, np.tile(h, (3, 1)), rtol=0, atol=PROBE_EXACT_MM)


@given(seeds, st.floats(min_value=-50.0, max_value=50.0))
def test_point_covariance_does_not_depend_on_the_reading_offset(seed, offset):
    # the same physical readings with the probe's zero moved by `offset`: t changes, the
    # covariance of every measured point does not
    meas0, art, _, _ = _random_calibration(seed)
    meas1, _, _, _ = _random_calibration(seed, offset=offset)
    kw = {"sigma_gamma": 0.002, "sigma_quill": 0.001}
    lin0 = propagate_uncertainty(meas0, art, **kw)
    lin1 = propagate_uncertainty(meas1, art, **kw)
    for g in (-3.0, 0.0, 2.5):
        J0 = np.hstack([g * np.eye(3), np.eye(3)])
        J1 = np.hstack([(g + offset) * np.eye(3), np.eye(3)])
        c0 = J0 @ lin0.covariance @ J0.T
        c1 = J1 @ lin1.covariance @ J1.T
        np.testing.assert_allclose(c1, c0, rtol=1e-6, atol=1e-15)


@given(seeds)
def test_minimax_beam_is_no_worse_than_the_mean_direction(seed):
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(int(rng.integers(1, 7)), 3))
    n[:, 2] = np.abs(n[:, 2]) + 0.2
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    a, theta = minimax_approach(n)
    # acos near 0° resolves only ~1e-6° (its derivative is infinite there)
    assert np.all(approach_angles(n, a) <= theta + 1e-5)
    assert theta <= approach_angles(n, -n.mean(axis=0)).max() + 1e-5

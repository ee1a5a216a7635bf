"""Property tests for the hone-radius fit: exact recovery and invariance, bounded."""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from honed.edge.profile import make_profile
from honed.edge.radius import measure_edge_radius
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import HonedWarning

radii = st.floats(min_value=5.0, max_value=300.0)
wedges = st.floats(min_value=45.0, max_value=110.0)


@settings(max_examples=25)
@given(
    r=radii,
    beta=wedges,
    tilt=st.floats(min_value=-15.0, max_value=15.0),
    k=st.floats(min_value=0.7, max_value=1.4),
)
def test_noise_free_recovery(r: float, beta: float, tilt: float, k: float) -> None:
    prof, truth = synthesize_edge_profile(
        radius_um=r, wedge_angle_deg=beta, tilt_deg=tilt, k_factor=k
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        est = measure_edge_radius(prof)
    np.testing.assert_allclose(est.wedge_angle_deg, beta, atol=0.05)
    np.testing.assert_allclose(est.k_factor, k, rtol=0.03)
    np.testing.assert_allclose(est.delta_r_um, truth.delta_r_um, rtol=0.03)
    if k == 1.0:
        np.testing.assert_allclose(est.radius_um, r, rtol=1e-5)


@settings(max_examples=20)
@given(
    dx=st.floats(min_value=-500.0, max_value=500.0),
    dz=st.floats(min_value=-500.0, max_value=500.0),
    seed=st.integers(min_value=0, max_value=10_000),
)
def test_translation_invariance(dx: float, dz: float, seed: int) -> None:
    prof, _ = synthesize_edge_profile(radius_um=30.0, noise_um=0.05, spike_fraction=0.02, rng=seed)
    moved = make_profile(prof.x + dx, prof.z + dz)
    a = measure_edge_radius(prof)
    b = measure_edge_radius(moved)
    np.testing.assert_allclose(b.radius_um, a.radius_um, rtol=1e-6)
    np.testing.assert_allclose(b.center_um, a.center_um + [dx, dz], atol=1e-5)

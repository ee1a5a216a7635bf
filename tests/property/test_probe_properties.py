"""Property tests of the probe calibration: exact recovery and frame invariance."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from honed.probe.calibrate import calibrate_probe
from honed.probe.simulate import make_polyhedron, rotation_matrix, simulate_measurements

coord = st.floats(-500.0, 500.0, allow_nan=False)
angle = st.floats(0.0, 25.0)


@given(
    apex=st.tuples(coord, coord, coord),
    t=st.tuples(coord, coord, coord),
    tilt=angle,
    azimuth=st.floats(0.0, 360.0),
    alpha=st.floats(40.0, 75.0),
    scale=st.floats(0.99, 1.01),
)
def test_exact_recovery(apex, t, tilt, azimuth, alpha, scale):
    beam = rotation_matrix([np.cos(np.radians(azimuth)), np.sin(np.radians(azimuth)), 0], tilt) @ [
        0.0,
        0.0,
        -1.0,
    ]
    body = make_polyhedron(facet_angle_deg=alpha, apex=apex)
    a = scale * beam
    m = simulate_measurements(body, t=t, a=a, gamma=np.linspace(-2.0, 2.0, 8))
    cal = calibrate_probe(m, body.artifact)
    np.testing.assert_allclose(cal.t, t, rtol=0, atol=1e-8)
    np.testing.assert_allclose(cal.a, a, rtol=0, atol=1e-9)


@given(shift=st.tuples(coord, coord, coord), seed=st.integers(0, 1000))
def test_translating_the_cmm_frame_moves_only_t(shift, seed):
    # Shifting the CMM origin changes d_j and P_q but not the probe: a is invariant and t too
    # (both P_q and the planes move), so the fit must return the same a and t.
    body = make_polyhedron(apex=(100.0, -50.0, -200.0))
    t0, a0 = np.array([5.0, 6.0, -70.0]), np.array([0.0, 0.0, -1.0])
    m = simulate_measurements(
        body, t=t0, a=a0, gamma=np.linspace(-1, 1, 8), noise_gamma=1e-3, rng=seed
    )
    cal = calibrate_probe(m, body.artifact)
    s = np.asarray(shift)
    moved = body.moved(np.eye(3), s)
    from honed.probe.model import make_measurements

    m2 = make_measurements(m.facet, m.quill + s, m.gamma)
    cal2 = calibrate_probe(m2, moved.artifact)
    np.testing.assert_allclose(cal2.a, cal.a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cal2.t, cal.t, rtol=0, atol=1e-7)

"""Unit tests of honed.probe.validate: Eqs. (20)–(28), λ method and its failure near the origin."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.probe.model import make_artifact
from honed.probe.simulate import make_polyhedron, simulate_measurements
from honed.probe.validate import fit_plane_lambda, validate_calibration
from tests.tolerances import PROBE_EXACT_PLANE

T = np.array([1.0, 2.0, -80.0])
A = np.array([0.0, 0.0, -1.0])


def _grid(normal, d, spread=10.0, k=16, noise=0.0, rng=0):
    n = np.asarray(normal, dtype=float)
    n /= np.linalg.norm(n)
    e1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    side = int(np.sqrt(k))
    u = np.linspace(-spread, spread, side)
    uu, vv = np.meshgrid(u, u)
    pts = d * n + uu.reshape(-1, 1) * e1 + vv.reshape(-1, 1) * e2
    if noise:
        pts = pts + noise * np.random.default_rng(rng).standard_normal(pts.shape)
    return pts, n


def test_lambda_method_exact_plane():
    pts, n = _grid([0.2, -0.3, 0.9], 123.4)
    n_fit, d_fit = fit_plane_lambda(pts)
    np.testing.assert_allclose(n_fit, n, atol=PROBE_EXACT_PLANE)
    assert d_fit == pytest.approx(123.4, abs=PROBE_EXACT_PLANE * 1e3)


def test_lambda_method_returns_positive_d():
    pts, n = _grid([0.2, -0.3, 0.9], -50.0)
    n_fit, d_fit = fit_plane_lambda(pts)
    assert d_fit > 0
    np.testing.assert_allclose(n_fit, -n, atol=PROBE_EXACT_PLANE)


def test_lambda_method_fails_through_origin():
    pts, _ = _grid([0.2, -0.3, 0.9], 0.0)
    with pytest.raises(DegenerateError, match="cannot fit these points: Z is rank deficient"):
        fit_plane_lambda(pts)


def test_lambda_method_breaks_down_near_origin_where_orthogonal_does_not():
    # A plane 0.1 µm from the origin measured with 2 µm noise: the λ method's offset scatters
    # a hundred times more than the orthogonal fit's and its normal orientation is decided by
    # the noise.
    from honed.geometry import fit_plane

    flips = 0
    d_lam, d_orth = [], []
    for seed in range(100):
        pts, n = _grid([0.2, -0.3, 0.9], 1e-4, noise=0.002, rng=seed)
        n_lam, dl = fit_plane_lambda(pts)
        if n_lam @ n < 0:
            flips += 1
            dl = -dl
        d_lam.append(dl)
        d_orth.append(fit_plane(pts, normal_hint=n).offset)
    assert 20 < flips < 80
    assert np.std(d_lam) > 100 * np.std(d_orth)


def test_validation_exact_data():
    body = make_polyhedron(apex=[100.0, 50.0, -200.0])
    m = simulate_measurements(body, t=T, a=A, gamma=np.linspace(-2, 2, 16))
    v = validate_calibration(m, body.artifact, t=T, a=A)
    for comp in (v.orthogonal, v.lambda_method):
        assert comp is not None
        np.testing.assert_allclose(comp.eps_n_rad, 0.0, atol=1e-10)
        np.testing.assert_allclose(comp.eps_d, 0.0, atol=1e-9)
        np.testing.assert_allclose(comp.eps_r, 0.0, atol=1e-9)
    np.testing.assert_allclose(v.reference_rms, 0.0, atol=1e-9)
    assert "ε_n" in v.summary()
    assert "points" not in v.to_dict()


def test_validation_sees_a_wrong_offset():
    body = make_polyhedron(apex=[100.0, 50.0, -200.0])
    m = simulate_measurements(body, t=T, a=A, gamma=np.linspace(-2, 2, 16))
    shift = np.array([0.0, 0.0, 0.01])
    v = validate_calibration(m, body.artifact, t=T + shift, a=A)
    expected = -body.artifact.normal @ shift  # Eq. (27): d_ideal − d_p
    np.testing.assert_allclose(v.orthogonal.eps_d, expected, atol=1e-10)
    np.testing.assert_allclose(v.orthogonal.eps_n_rad, 0.0, atol=1e-10)


def test_validation_flags_lambda_flip_and_skips_origin_plane():
    pts, n = _grid([0.0, 0.0, 1.0], 0.0, k=16)
    pts2, n2 = _grid([1.0, 0.0, 0.2], 30.0, k=16)
    from honed.probe.model import make_measurements

    quill = np.vstack([pts, pts2]) - T
    m = make_measurements(np.repeat([1, 2], 16), quill, np.zeros(32))
    ref = make_artifact([1, 2], [n, n2], [0.0, 30.0])
    with pytest.warns(HonedWarning, match="λ method skipped: facet 1"):
        v = validate_calibration(m, ref, t=T, a=A)
    assert v.lambda_method is None
    np.testing.assert_allclose(v.orthogonal.eps_d, 0.0, atol=1e-9)


def test_validation_errors():
    body = make_polyhedron()
    m = simulate_measurements(body, t=T, a=A, gamma=[0.0, 1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="t and a must be 3-vectors"):
        validate_calibration(m, body.artifact, t=[0, 0], a=A)
    with pytest.raises(InputError, match="method='pca' is not supported"):
        validate_calibration(m, body.artifact, t=T, a=A, methods=("pca",))


def test_lambda_method_depends_on_the_origin_orthogonal_does_not():
    from honed.geometry import fit_plane

    pts, n = _grid([0.2, -0.3, 0.9], 5.0, noise=0.01, rng=3)
    shift = np.array([300.0, -200.0, 100.0])
    n_a, _ = fit_plane_lambda(pts)
    n_b, _ = fit_plane_lambda(pts + shift)
    o_a = fit_plane(pts, normal_hint=n).normal
    o_b = fit_plane(pts + shift, normal_hint=n).normal
    assert np.linalg.norm(n_a - n_b) > 1e-7
    assert np.linalg.norm(o_a - o_b) < 1e-12

"""Calibration with unknown facet planes: recovery, gauge, references, solvability, errors."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.probe.calibrate import calibrate_probe
from honed.probe.model import make_artifact, make_measurements
from honed.probe.planes import calibrate_probe_unknown_planes, make_gauge_block
from honed.probe.simulate import PROBE_NOISE, _patch_points, make_polyhedron, simulate_measurements
from tests.tolerances import PROBE_KNOWN_A, PROBE_KNOWN_T_MM

T = np.array([32.0, -18.5, -95.0])
A = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
BODY = make_polyhedron(apex=(250.0, 180.0, -320.0), n_facets=4, facet_angle_deg=55.0)
ART = BODY.artifact
KNOWN1 = make_artifact(ART.facet[:1], ART.normal[:1], ART.offset[:1])
RNG = np.random.default_rng(0)
GAMMA = np.array([RNG.permutation(np.linspace(-2.0, 2.0, 16)) for _ in range(4)])


def _data(noise=0.0, rng=0, a=A, gamma=GAMMA):
    return simulate_measurements(BODY, t=T, a=a, gamma=gamma, noise_gamma=noise, rng=rng)


@pytest.mark.parametrize("method", ["linear", "unit"])
@pytest.mark.parametrize("n_known", [0, 1, 3])
def test_noise_free_recovery_and_gauge(method, n_known):
    a = A * (1.001 if method == "linear" else 1.0)
    known = (
        make_artifact(ART.facet[:n_known], ART.normal[:n_known], ART.offset[:n_known])
        if n_known
        else None
    )
    cal = calibrate_probe_unknown_planes(_data(a=a), known=known, t_nominal=T, method=method)
    np.testing.assert_allclose(cal.a, a, rtol=0, atol=PROBE_KNOWN_A)
    np.testing.assert_allclose(cal.t, T, rtol=0, atol=PROBE_KNOWN_T_MM)
    assert cal.gauge_directions.shape == (3 - n_known, 3)
    assert cal.determined_directions.shape == (n_known, 3)
    for p, n, d in zip(cal.planes, ART.normal, ART.offset, strict=True):
        np.testing.assert_allclose(p.normal, n, rtol=0, atol=1e-10)
        assert abs(p.offset - d) < 1e-8
    if n_known < 3:
        assert np.all(np.isnan(cal.t_stderr))  # the gauge touches every CMM axis here
        assert "not determined" in cal.gauge_freedoms[0]
    else:
        assert np.all(np.isfinite(cal.t_stderr))
        assert cal.gauge_freedoms[0].startswith("none")


def test_t_is_reported_in_the_gauge_of_t_nominal():
    cal = calibrate_probe_unknown_planes(_data(), known=KNOWN1)  # t_nominal = 0
    # Along the known normal t is determined; across it, t is t_nominal's (zero) component.
    n = ART.normal[0]
    assert abs(float(n @ cal.t) - float(n @ T)) < PROBE_KNOWN_T_MM
    np.testing.assert_allclose(cal.gauge_directions @ cal.t, 0.0, atol=1e-12)
    # The planes moved with it: d_j − n_j·t is invariant.
    for p, nj, dj in zip(cal.planes, ART.normal, ART.offset, strict=True):
        assert abs((p.offset - p.normal @ cal.t) - (dj - nj @ T)) < 1e-8


def test_all_facets_known_reproduces_the_polyhedron_calibration():
    m = _data(PROBE_NOISE["plt-b"], 1)
    poly = calibrate_probe(m, ART)
    planes = calibrate_probe_unknown_planes(m, known=ART)
    np.testing.assert_allclose(planes.t, poly.t, rtol=0, atol=1e-10)
    np.testing.assert_allclose(planes.a, poly.a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(planes.covariance, poly.covariance, rtol=1e-8, atol=1e-20)


def test_gauge_block_ties_two_facets():
    # A fifth facet: the top of a 10 mm gauge block wrung to facet 1.
    L = 10.0
    X = _patch_points(BODY, 16, 6.0)
    top = X[0] + L * ART.normal[0] + 3.0 * BODY.along[0]
    targets = np.vstack([X.reshape(-1, 3), top])
    facet = np.concatenate([np.repeat(ART.facet, 16), np.full(16, 5)])
    g = np.concatenate([GAMMA.ravel(), RNG.permutation(np.linspace(-2, 2, 16))])
    m = make_measurements(facet, targets - T - g[:, None] * A, g)
    cal = calibrate_probe_unknown_planes(
        m, known=KNOWN1, gauge_blocks=[make_gauge_block(5, 1, L)], t_nominal=T
    )
    planes = {p.facet: p for p in cal.planes}
    np.testing.assert_allclose(planes[5].normal, ART.normal[0], atol=1e-12)
    assert abs(planes[5].offset - (ART.offset[0] + L)) < 1e-9
    assert planes[5].role == "tied to known facet 1"
    free = calibrate_probe_unknown_planes(m, gauge_blocks=[make_gauge_block(5, 1, L)], t_nominal=T)
    roles = {p.facet: p.role for p in free.planes}
    assert roles[1] == "gauge block base" and roles[5] == "gauge block top"
    assert free.n_parameters == 3 + 4 * 3  # a, four free planes (facet 5 shares facet 1's)


def test_standard_errors_match_the_scatter():
    z = []
    for seed in range(60):
        cal = calibrate_probe_unknown_planes(_data(PROBE_NOISE["plt-b"], seed), known=KNOWN1)
        z.append((cal.a - A) / cal.a_stderr)
    assert 0.75 < float(np.std(z)) < 1.3  # 180 standardized errors: s.e. of the sd ~5 %


# --- solvability --------------------------------------------------------------------------


def _scan_at_one_height(height=-200.0, facets=(0, 1, 2, 3)):
    X = _patch_points(BODY, 16, 6.0)
    g = GAMMA.copy()
    for j in facets:
        g[j] = (X[j, :, 2] - T[2] - height) / A[2]  # quill z fixed: γ affine in the position
    Q = X - T - g[..., None] * A
    return make_measurements(np.repeat(ART.facet, 16), Q.reshape(-1, 3), g.ravel())


def test_scan_at_one_quill_height_does_not_determine_a():
    with pytest.raises(
        DegenerateError,
        match=r"facet\(s\) 1\) do not have normals spanning 3-D space.*on facet\(s\) 2, 3, 4 the "
        r"stand-off varies in step with the position",
    ):
        calibrate_probe_unknown_planes(_scan_at_one_height(), known=KNOWN1)


def test_scan_on_two_facets_is_solvable_but_weaker():
    m = _scan_at_one_height(facets=(0, 1))
    with pytest.warns(HonedWarning, match="ill-conditioned"):
        cal = calibrate_probe_unknown_planes(m, known=KNOWN1, t_nominal=T)
    np.testing.assert_allclose(cal.a, A, atol=PROBE_KNOWN_A)


def test_constant_readings_on_facets():
    g = GAMMA.copy()
    g[:2] = 0.5
    with pytest.raises(DegenerateError, match=r"on facet\(s\) 1, 2 all readings are equal"):
        calibrate_probe_unknown_planes(_data(gamma=g), known=KNOWN1)


def test_facet_with_too_few_readings():
    m = _data()
    keep = np.ones(m.n_points, dtype=bool)
    keep[np.flatnonzero(m.facet == 3)[2:]] = False
    with pytest.raises(DegenerateError, match=r"facet 3 has 2 reading\(s\); an unknown plane"):
        calibrate_probe_unknown_planes(m.subset(keep), known=KNOWN1)


def test_normals_not_spanning():
    # Two opposite facets and one between them: normals in one plane.
    body = make_polyhedron(apex=(0.0, 0.0, 0.0), n_facets=4, facet_angle_deg=55.0)
    m = simulate_measurements(body, t=T, a=A, gamma=GAMMA)
    keep = np.isin(m.facet, [1, 3])
    with pytest.raises(DegenerateError, match="do not have normals spanning 3-D space"):
        calibrate_probe_unknown_planes(m.subset(keep))


# --- input errors -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"known": make_artifact([9], [[0, 0, 1.0]], [0.0])},
            "known facet 9 has no readings",
        ),
        ({"gauge_blocks": [make_gauge_block(9, 1, 5.0)]}, "gauge block facet 9 has no readings"),
        (
            {"gauge_blocks": [make_gauge_block(2, 1, 5.0), make_gauge_block(1, 2, 5.0)]},
            "form a loop",
        ),
        (
            {"known": ART, "gauge_blocks": [make_gauge_block(2, 1, 5.0)]},
            "facets 1 and 2 are both known and tied by gauge blocks",
        ),
        ({"gauge_blocks": [(2, 1, 5.0)]}, "gauge_blocks must hold GaugeBlock objects"),
        ({"t_nominal": [0, 0]}, "t_nominal must have 3 components"),
        ({"a_start": [0, 0, 0]}, "a_start must be a nonzero 3-vector"),
        ({"loss": "l1"}, r"loss='l1' is not supported"),
        ({"method": "free"}, r"method='free' is not supported"),
    ],
)
def test_option_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        calibrate_probe_unknown_planes(_data(), **kwargs)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((1, 1, 5.0), "needs two different facets"),
        ((1.5, 2, 5.0), "must be a whole-number facet id"),
        ((1, 2, -5.0), "gauge block length must be a positive"),
        (("a", 2, 5.0), "gauge block top must be a facet id"),
    ],
)
def test_gauge_block_errors(args, message):
    with pytest.raises(InputError, match=message):
        make_gauge_block(*args)


def test_summary_and_artifact_estimate():
    cal = calibrate_probe_unknown_planes(_data(PROBE_NOISE["plt-b"], 3), known=KNOWN1)
    text = cal.summary()
    assert "gauge: translation of t" in text and "unknown" in text
    est = cal.artifact_estimate()
    assert est.n_facets == 4 and est.covariance is not None
    d = cal.to_dict()
    assert d["artifact"] == "unknown-planes" and d["t_stderr"][0] is None  # NaN -> null

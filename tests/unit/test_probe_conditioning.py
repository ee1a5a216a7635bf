"""Issue 10 item 7: warn from the predicted uncertainty of the result, not only from κ."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from honed.errors import HonedWarning, InputError
from honed.probe.calibrate import (
    ILL_CONDITIONED,
    NOISE_AMPLIFICATION_LIMIT,
    calibrate_probe,
    point_uncertainty,
)
from honed.probe.model import make_artifact, make_measurements
from honed.probe.simulate import (
    PROBE_NOISE,
    make_polyhedron,
    rotation_matrix,
    simulate_measurements,
)

T = np.array([32.0, -18.5, -95.0])
A = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
CENTRE = np.array([250.0, 180.0, -320.0])


def _nearly_parallel(angle_deg, seed=1):
    """Three facets, two of them ``angle_deg`` from parallel (the issue's case at 0.01°)."""
    n1 = np.array([0.5, 0.0, 0.866025403784])
    n3 = np.array([-0.25, -0.433012701892, 0.866025403784])
    n2 = rotation_matrix([0, 0, 1], angle_deg) @ n1
    N = np.array([n1, n2, n3])
    art = make_artifact([1, 2, 3], N, N @ CENTRE)
    rng = np.random.default_rng(seed)
    facet, quill, gamma = [], [], []
    for j in range(3):
        n = N[j]
        e1 = np.cross(n, [0, 0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        for g in np.linspace(-2, 2, 16):
            x = CENTRE + rng.uniform(-6, 6) * e1 + rng.uniform(-6, 6) * e2
            quill.append(x - T - g * A)
            gamma.append(g + PROBE_NOISE["plt-b"] * rng.standard_normal())
            facet.append(j + 1)
    return make_measurements(facet, quill, gamma), art


def test_issue_case_nearly_parallel_facets_below_the_kappa_threshold():
    # Reported (issue 10): nearly parallel facets, κ = 8.9e7 below the 1e8 threshold, no
    # warning, t off by 1.5 mm with an honest uncertainty.  The issue's geometry is not given;
    # here two facets 0.04° from parallel give κ ≈ 9e7 and millimetre errors the same way.
    m, art = _nearly_parallel(0.04)
    with pytest.warns(
        HonedWarning,
        match=r"ill-conditioned: the calibration alone gives a measured point a standard "
        r"uncertainty of up to \d+\.\d+ mm .* above the default tolerance 10 × the reading noise",
    ):
        cal = calibrate_probe(m, art)
    assert cal.condition_number_mid < ILL_CONDITIONED  # the κ rule alone stays silent
    assert cal.point_uncertainty > 1.0  # mm: the estimate may be off by millimetres ...
    z = (cal.t - T) / cal.t_stderr
    assert np.all(np.abs(z) < 4)  # ... and its stated uncertainty says so
    assert cal.noise_amplification > 1e3


@pytest.mark.parametrize(("angle", "warned"), [(1.0, True), (10.0, False), (60.0, False)])
def test_default_tolerance_is_ten_times_the_reading_noise(angle, warned):
    m, art = _nearly_parallel(angle)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cal = calibrate_probe(m, art)
    texts = [str(w.message) for w in caught if issubclass(w.category, HonedWarning)]
    assert any("ill-conditioned" in t for t in texts) == warned
    assert (cal.noise_amplification > NOISE_AMPLIFICATION_LIMIT) == warned
    assert cal.tolerance == pytest.approx(NOISE_AMPLIFICATION_LIMIT * cal.residual_stderr)
    # κ alone would have missed all of them.
    assert cal.condition_number_mid < ILL_CONDITIONED


def test_user_tolerance():
    body = make_polyhedron(facet_angle_deg=60.0, apex=CENTRE)
    m = simulate_measurements(
        body, t=T, a=A, gamma=np.linspace(-2, 2, 16), noise_gamma=PROBE_NOISE["plt-a"], rng=2
    )
    quiet = calibrate_probe(m, body.artifact)  # a good design: amplification < 1
    assert quiet.warnings == () and quiet.noise_amplification < 1.0
    with pytest.warns(HonedWarning, match=r"above the tolerance 0\.01 mm"):
        tight = calibrate_probe(m, body.artifact, tolerance=0.01)
    assert tight.tolerance == 0.01 and tight.point_uncertainty > 0.01
    assert calibrate_probe(m, body.artifact, tolerance=1.0).warnings == ()
    with pytest.raises(InputError, match=r"tolerance must be a positive finite number mm; got -1"):
        calibrate_probe(m, body.artifact, tolerance=-1)


def test_point_uncertainty_is_the_worst_end_of_the_range():
    rng = np.random.default_rng(3)
    L = rng.normal(size=(6, 6))
    cov = L @ L.T * 1e-6
    u, d = point_uncertainty(cov, -2.0, 3.0)
    worst = 0.0
    for g in np.linspace(-2.0, 3.0, 201):  # brute force over the range
        M = np.hstack([g * np.eye(3), np.eye(3)])
        worst = max(worst, float(np.linalg.eigvalsh(M @ cov @ M.T)[-1]))
    assert u == pytest.approx(np.sqrt(worst), rel=1e-12)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    nan_u, _ = point_uncertainty(np.full((6, 6), np.nan), 0.0, 1.0)
    assert np.isnan(nan_u)

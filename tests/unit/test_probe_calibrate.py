"""Unit tests of honed.probe.calibrate: both methods, result fields, solvability, warnings."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.probe.calibrate import (
    ILL_CONDITIONED,
    calibrate_probe,
    check_solvability,
    condition_numbers,
)
from honed.probe.model import make_artifact, make_measurements
from honed.probe.simulate import PROBE_NOISE, make_polyhedron, simulate_measurements
from tests.tolerances import PROBE_KNOWN_A, PROBE_KNOWN_T_MM, PROBE_ZSCORE_STD_ATOL

T_TRUE = np.array([32.0, -18.5, -95.0])
A_TRUE = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
GAMMA = np.linspace(-2.0, 2.0, 16)


def _body():
    return make_polyhedron(facet_angle_deg=60.0, apex=(250.0, 180.0, -320.0))


def _data(noise=0.0, rng=0, a=A_TRUE, gamma=GAMMA):
    body = _body()
    m = simulate_measurements(body, t=T_TRUE, a=a, gamma=gamma, noise_gamma=noise, rng=rng)
    return m, body.artifact


@pytest.mark.parametrize("method", ["linear", "unit"])
def test_noise_free_known_answer(method):
    m, art = _data()
    cal = calibrate_probe(m, art, method=method)
    np.testing.assert_allclose(cal.t, T_TRUE, rtol=0, atol=PROBE_KNOWN_T_MM)
    np.testing.assert_allclose(cal.a, A_TRUE, rtol=0, atol=PROBE_KNOWN_A)
    assert cal.rank == 6
    assert cal.residual_rms < 1e-10
    assert cal.method == method


def test_unit_method_enforces_unit_length_on_noisy_data():
    m, art = _data(noise=PROBE_NOISE["plt-a"], rng=3)
    lin = calibrate_probe(m, art)
    unit = calibrate_probe(m, art, method="unit")
    assert abs(np.linalg.norm(unit.a) - 1.0) < 1e-14
    assert unit.scale_stderr == 0.0
    assert unit.iterations >= 1
    # Constrained optimum: no worse than the normalized linear solution and no better than the
    # unconstrained one.
    ss_unit = float(unit.residuals @ unit.residuals)
    ss_lin = float(lin.residuals @ lin.residuals)
    assert ss_lin <= ss_unit
    a0 = lin.a / lin.scale
    from honed.probe.model import design_matrix

    A, b = design_matrix(m, art)
    t0 = np.linalg.lstsq(A[:, 3:], b - A[:, :3] @ a0, rcond=None)[0]
    r0 = A @ np.concatenate([a0, t0]) - b
    assert ss_unit <= float(r0 @ r0) * (1 + 1e-12)
    # The covariance is singular along a (|a| fixed).
    assert abs(unit.a @ unit.covariance[:3, :3] @ unit.a) < 1e-20


def test_short_readings_give_scale_resolved_by_its_uncertainty():
    # γ_read = γ_true / 1.001: the fitted a has |a| = 1.001 (issue 3, item 1).
    body = _body()
    gamma_true = np.linspace(-5.0, 5.0, 16)
    m_true = simulate_measurements(
        body, t=T_TRUE, a=A_TRUE, gamma=gamma_true, noise_gamma=PROBE_NOISE["plt-b"], rng=11
    )
    m = make_measurements(m_true.facet, m_true.quill, m_true.gamma / 1.001)
    cal = calibrate_probe(m, body.artifact)
    assert abs(cal.scale - 1.001) < 4 * cal.scale_stderr
    assert (cal.scale - 1.0) / cal.scale_stderr > 5.0
    # Noise-free: exact.
    m0 = simulate_measurements(body, t=T_TRUE, a=A_TRUE, gamma=gamma_true)
    cal0 = calibrate_probe(make_measurements(m0.facet, m0.quill, m0.gamma / 1.001), body.artifact)
    assert abs(cal0.scale - 1.001) < 1e-12


# 300 clean calibrations at a 1 % family-wise false-alarm rate: about three flag a reading.
@pytest.mark.filterwarnings("ignore:.*look like outliers:honed.errors.HonedWarning")
def test_standard_errors_match_the_scatter_over_simulations():
    body = _body()
    z = []
    for seed in range(300):
        m = simulate_measurements(
            body, t=T_TRUE, a=A_TRUE, gamma=GAMMA, noise_gamma=PROBE_NOISE["plt-b"], rng=seed
        )
        cal = calibrate_probe(m, body.artifact)
        h = np.concatenate([cal.a, cal.t])
        stderr = np.sqrt(np.diag(cal.covariance))
        z.append((h - np.concatenate([A_TRUE, T_TRUE])) / stderr)
    zs = np.array(z)
    np.testing.assert_allclose(zs.std(axis=0), 1.0, rtol=0, atol=PROBE_ZSCORE_STD_ATOL)
    # 95 % intervals (Student t, 42 dof): binomial 3-sigma band for 300 trials is ±0.038.
    coverage = np.mean(np.abs(zs) <= 2.018, axis=0)
    assert np.all((coverage > 0.95 - 0.038) & (coverage < 0.95 + 0.038)), coverage


def test_result_fields_and_paper_gram_matrix():
    m, art = _data(noise=1e-3, rng=5)
    cal = calibrate_probe(m, art)
    # G assembled literally from Eqs. (6)-(9): g_ij = M V [1] V M, b_ij = M [n; n] (d - n·P_q).
    G = np.zeros((6, 6))
    B = np.zeros(6)
    for f, q, g in zip(m.facet, m.quill, m.gamma, strict=True):
        j = int(np.flatnonzero(art.facet == f)[0])
        n, d = art.normal[j], art.offset[j]
        M = np.diag([g, g, g, 1, 1, 1])
        V = np.diag(np.concatenate([n, n]))
        G += M @ V @ np.ones((6, 6)) @ V @ M.T
        B += M @ np.concatenate([n, n]) * (d - n @ q)
    np.testing.assert_allclose(cal.gram, G, rtol=1e-12, atol=1e-12)
    h = np.linalg.solve(G, B)
    np.testing.assert_allclose(np.concatenate([cal.a, cal.t]), h, rtol=0, atol=1e-8)
    assert cal.condition_number == pytest.approx(np.linalg.cond(G), rel=1e-6)
    assert cal.n_points == 48 and cal.dof == 42
    assert len(cal.facets) == 3
    for stats in cal.facets:
        assert stats.n_points == 16
        assert stats.approach_angle_deg == pytest.approx(30.0, abs=2.0)
        assert stats.sensitivity == pytest.approx(np.cos(np.radians(30.0)), abs=0.03)
        assert stats.gamma_min == pytest.approx(-2.0, abs=0.01)
    d = cal.to_dict()
    for key in (
        "method t a scale scale_stderr t_stderr a_stderr covariance rank condition_number "
        "residual_rms n_points facets units"
    ).split():
        assert key in d
    assert set(d["facets"][0]) >= {
        "facet",
        "n_points",
        "residual_rms",
        "approach_angle_deg",
        "gamma_min",
        "gamma_max",
    }
    assert "κ(G)" in cal.summary()


def test_t_reference_mid_gives_same_points():
    m, art = _data(noise=1e-3, rng=2, gamma=GAMMA + 40.0)
    q = calibrate_probe(m, art)
    mid = calibrate_probe(m, art, t_reference="mid")
    np.testing.assert_allclose(q.points(m.quill, m.gamma), mid.points(m.quill, m.gamma), atol=1e-9)
    np.testing.assert_allclose(mid.t, q.t + q.a * np.mean(m.gamma), atol=1e-9)
    np.testing.assert_allclose(mid.t_stderr, q.t_mid_stderr, rtol=1e-9)
    # The offset γ range makes the quill-referenced t poorly conditioned, not the data.
    assert q.condition_number > 100 * q.condition_number_mid
    assert mid.t_stderr.max() < q.t_stderr.max() / 5


def test_condition_numbers_grow_with_threshold():
    body = _body()
    kappas = []
    for offset in (0.0, 10.0, 50.0):
        m = simulate_measurements(body, t=T_TRUE, a=A_TRUE, gamma=GAMMA + offset)
        kappas.append(condition_numbers(m, body.artifact))
    assert kappas[0][0] < kappas[1][0] < kappas[2][0]  # Sec. 8: a large threshold, large κ
    np.testing.assert_allclose([k[1] for k in kappas], kappas[0][1], rtol=1e-6)


# --- warnings -----------------------------------------------------------------------------


def test_theta_max_warning():
    m, art = _data()
    with pytest.warns(HonedWarning, match=r"exceeds θ_max = 20 deg \(largest 3\d\.\d\d deg"):
        cal = calibrate_probe(m, art, theta_max_deg=20.0)
    assert any("θ_max" in w for w in cal.warnings)
    cal = calibrate_probe(m, art, theta_max_deg=45.0)
    assert cal.warnings == ()


def test_ill_conditioning_warning():
    m, art = _data(gamma=np.linspace(-1e-5, 1e-5, 16), noise=1e-9)
    with pytest.warns(HonedWarning, match="ill-conditioned"):
        cal = calibrate_probe(m, art)
    assert cal.condition_number_mid > ILL_CONDITIONED


def test_back_facing_facet_warning():
    m, art = _data()
    flipped = make_artifact(art.facet, -art.normal, -art.offset)
    with pytest.warns(HonedWarning, match="face away from the beam"):
        calibrate_probe(m, flipped)


def test_no_degrees_of_freedom_warning():
    m, art = _data(gamma=[-1.0, 1.0])
    with pytest.warns(HonedWarning, match="no residual degrees of freedom"):
        cal = calibrate_probe(m, art)
    assert np.all(np.isnan(cal.t_stderr))


# --- input errors ------------------------------------------------------------------------


def test_bad_method_and_reference():
    m, art = _data()
    with pytest.raises(InputError, match="method='svd' is not supported; choose one of"):
        calibrate_probe(m, art, method="svd")
    with pytest.raises(InputError, match="t_reference='tip' is not supported"):
        calibrate_probe(m, art, t_reference="tip")
    with pytest.raises(InputError, match="theta_max_deg must be a positive finite number"):
        calibrate_probe(m, art, theta_max_deg=-5)


def test_artifact_facet_without_readings():
    m, art = _data()
    bigger = make_artifact([*art.facet, 9], [*art.normal, [1.0, 0.0, 0.0]], [*art.offset, 0.0])
    with pytest.raises(InputError, match=r"artifact facet\(s\) 9 have no readings"):
        calibrate_probe(m, bigger)


def test_reading_on_unknown_facet():
    m, art = _data()
    m2 = make_measurements(np.where(m.facet == 3, 7, m.facet), m.quill, m.gamma)
    with pytest.raises(InputError, match=r"facet\(s\) 7 that the artifact does not define"):
        calibrate_probe(m2, art)


# --- solvability (Sec. 6) -------------------------------------------------------------------


def _random_normals(m, seed=0):
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(m, 3))
    n[:, 2] = np.abs(n[:, 2]) + 1.0  # all facing +z roughly
    return n / np.linalg.norm(n, axis=1)[:, None]


def _measure(normals, gammas, seed=1):
    """Exact readings on planes through the origin with t = 0, a = -z: one list per facet."""
    rng = np.random.default_rng(seed)
    art = make_artifact(np.arange(1, len(normals) + 1), normals, np.full(len(normals), 5.0))
    facet, quill, gamma = [], [], []
    a = np.array([0.0, 0.0, -1.0])
    for j, gs in enumerate(gammas):
        n, d = art.normal[j], art.offset[j]
        for g in gs:
            x = rng.normal(size=3) * 5
            x += (d - n @ x) * n
            facet.append(j + 1)
            quill.append(x - g * a)
            gamma.append(g)
    return make_measurements(facet, quill, gamma), art


def test_fewer_than_three_facets():
    m, art = _measure(_random_normals(2), [[0, 1, 2], [0, 1, 2]])
    with pytest.raises(
        DegenerateError, match=r"readings on 2 facet\(s\) \(1, 2\) cannot determine"
    ):
        check_solvability(m, art)


def test_normals_not_spanning():
    normals = np.array([[1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 0] / np.sqrt(2)])
    m, art = _measure(normals, [[0, 1, 2]] * 3)
    with pytest.raises(DegenerateError, match=r"do not span 3-D space \(rank 2 < 3\)"):
        check_solvability(m, art)


def test_facet_with_single_reading():
    m, art = _measure(_random_normals(3), [[0, 1, 2], [0.5], [0, 1, 2]])
    with pytest.raises(
        DegenerateError, match="facet 2 has a single reading, so the data give only 5"
    ):
        calibrate_probe(m, art)


def test_facet_with_equal_readings():
    m, art = _measure(_random_normals(3), [[0, 1, 2], [0, 1, 2], [1.25, 1.25, 1.25]])
    with pytest.raises(
        DegenerateError, match=r"facet 3 has all displacement readings equal \(γ = 1.250 mm\)"
    ):
        calibrate_probe(m, art)


@pytest.mark.parametrize("n_facets", [3, 4, 5])
def test_constant_readings_need_six_facets(n_facets):
    # Paper, Sec. 6: with k_j τ_j = ρ_j² on every facet, m >= 6 facets are required.
    gammas = [[0.3 * j] * 4 for j in range(n_facets)]
    m, art = _measure(_random_normals(n_facets), gammas)
    with pytest.raises(DegenerateError, match="at least six facets are needed"):
        check_solvability(m, art)


def test_six_facets_with_constant_readings_are_solvable():
    gammas = [[0.3 * j + 0.1] * 4 for j in range(6)]
    m, art = _measure(_random_normals(6, seed=4), gammas)
    check_solvability(m, art)
    cal = calibrate_probe(m, art)
    np.testing.assert_allclose(cal.t, 0.0, atol=1e-8)
    np.testing.assert_allclose(cal.a, [0, 0, -1.0], atol=1e-8)


def test_single_reading_facets_allowed_with_enough_constraints():
    # Six facets, one reading each: every D_j has rank 1 but G can still be full rank.
    gammas = [[0.37 * j - 0.5] for j in range(6)]
    m, art = _measure(_random_normals(6, seed=5), gammas)
    with pytest.warns(HonedWarning, match="no residual degrees of freedom"):
        cal = calibrate_probe(m, art)
    np.testing.assert_allclose(cal.a, [0, 0, -1.0], atol=1e-8)


def test_numerical_rank_deficiency():
    # Sum of rank(D_j) is 6 but facets 3 and 4 repeat the same constraint [c n, n].
    normals = np.vstack([np.eye(3), [[0, 0, 1.0]]])
    m, art = _measure(normals, [[0, 1, 2], [0, 1, 2], [0.7, 0.7], [0.7, 0.7]])
    with pytest.raises(DegenerateError, match="numerically rank deficient"):
        check_solvability(m, art)

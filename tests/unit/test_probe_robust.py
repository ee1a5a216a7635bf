"""Robust calibration: losses, IRLS against statsmodels, the outlier test, warnings, to_dict."""

from __future__ import annotations

import numpy as np
import pytest
import statsmodels.api as sm

from honed.errors import HonedWarning, InputError
from honed.probe.calibrate import calibrate_probe
from honed.probe.localize import localize_artifact, make_touch_points
from honed.probe.model import design_matrix, make_measurements
from honed.probe.robust import (
    MAD_CONSISTENCY,
    diagnose_residuals,
    loss_functions,
    robust_scale,
)
from honed.probe.simulate import (
    PROBE_NOISE,
    make_polyhedron,
    plant_outliers,
    simulate_measurements,
    simulate_touch_points,
)

T = np.array([32.0, -18.5, -95.0])
A = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
BODY = make_polyhedron(facet_angle_deg=60.0, apex=(250.0, 180.0, -320.0))
NOISE = PROBE_NOISE["plt-b"]


def _data(seed=1):
    return simulate_measurements(
        BODY, t=T, a=A, gamma=np.linspace(-2, 2, 16), noise_gamma=NOISE, rng=seed
    )


def _with_outliers(seed=1, rows=(3, 20, 40), size=0.05):
    m = _data(seed)
    g = m.gamma.copy()
    g[list(rows)] += size
    return make_measurements(m.facet, m.quill, g)


def test_loss_functions_match_their_definitions():
    u = np.array([-6.0, -1.0, 0.0, 0.5, 2.0, 5.0])
    w, psi, dpsi = loss_functions(u, "huber")
    np.testing.assert_allclose(psi, np.clip(u, -1.345, 1.345))
    w, psi, _ = loss_functions(u, "soft_l1")
    np.testing.assert_allclose(psi, u / np.sqrt(1 + (u / 1.345) ** 2))
    w, psi, dpsi = loss_functions(u, "tukey")
    z = (u / 4.685) ** 2
    np.testing.assert_allclose(psi, np.where(z < 1, u * (1 - z) ** 2, 0.0))
    # ψ' by central differences.
    h = 1e-6
    for loss in ("huber", "soft_l1", "tukey"):
        v = np.array([-3.0, -0.7, 0.3, 2.2])
        fd = (loss_functions(v + h, loss)[1] - loss_functions(v - h, loss)[1]) / (2 * h)
        np.testing.assert_allclose(loss_functions(v, loss)[2], fd, rtol=1e-6, atol=1e-8)
    assert MAD_CONSISTENCY == pytest.approx(1.482602218505602, rel=1e-12)
    assert robust_scale(np.array([1.0, -2.0, 3.0])) == pytest.approx(2 * MAD_CONSISTENCY)


def test_huber_estimate_equals_statsmodels_rlm():
    # Independent implementation: statsmodels RLM with Huber's t (1.345) and the MAD scale
    # re-estimated every iteration, on the same linear model (design matrix of Eq. 4).
    m = _with_outliers()
    with pytest.warns(HonedWarning, match="down-weighted 3 outlying"):
        ours = calibrate_probe(m, BODY.artifact, loss="huber")
    A_, b = design_matrix(m, BODY.artifact)
    ref = sm.RLM(b, A_, M=sm.robust.norms.HuberT(1.345)).fit(
        scale_est="mad", conv="coefs", tol=1e-14, maxiter=500
    )
    np.testing.assert_allclose(np.concatenate([ours.a, ours.t]), ref.params, rtol=0, atol=1e-8)
    assert ours.robust_scale == pytest.approx(ref.scale, rel=1e-8)


@pytest.mark.parametrize("loss", ["huber", "soft_l1", "tukey"])
def test_robust_losses_shrug_off_outliers_and_name_them(loss):
    m = _with_outliers()
    clean = calibrate_probe(_data(), BODY.artifact)
    verb = "rejected" if loss == "tukey" else "down-weighted"
    with pytest.warns(
        HonedWarning,
        match=rf"loss='{loss}' {verb} 3 outlying reading\(s\): data "
        r"row\(s\) 4, 21, 41 \(studentized residuals",
    ):
        cal = calibrate_probe(m, BODY.artifact, loss=loss)
    assert [o.index for o in cal.outliers] == [4, 21, 41]
    assert [o.facet for o in cal.outliers] == [1, 2, 3]
    # Within its own uncertainty of the clean least-squares estimate.
    assert np.all(np.abs(cal.t - clean.t) < 2 * cal.t_stderr)
    assert cal.covariance_type == "sandwich" and cal.loss == loss
    if loss == "tukey":
        assert np.all(cal.weights[[3, 20, 40]] == 0.0)
    d = cal.to_dict()
    assert d["outliers"][0]["index"] == 4 and set(d["outliers"][0]) >= {
        "index",
        "residual",
        "studentized",
        "leverage",
        "weight",
    }


def test_least_squares_flags_outliers_but_keeps_them():
    m = _with_outliers(rows=(20,), size=0.05)
    with pytest.warns(
        HonedWarning,
        match=r"1 reading\(s\) look like outliers: data row\(s\) 21 "
        r"have externally studentized residuals .* refit with loss='huber'",
    ):
        cal = calibrate_probe(m, BODY.artifact)
    assert cal.outliers[0].index == 21 and cal.outliers[0].weight == 1.0


def test_externally_studentized_residuals_by_deletion():
    # t_i equals the prediction residual of reading i from the fit without it, divided by
    # its standard error (exact for the linear model).
    m = _data(4)
    cal = calibrate_probe(m, BODY.artifact)
    A_, b = design_matrix(m, BODY.artifact)
    for i in (0, 17, 33):
        keep = np.arange(m.n_points) != i
        h = np.linalg.lstsq(A_[keep], b[keep], rcond=None)[0]
        r = A_[keep] @ h - b[keep]
        s2 = float(r @ r) / (keep.sum() - 6)
        x = A_[i]
        pred = x @ h - b[i]
        se = np.sqrt(s2 * (1 + x @ np.linalg.solve(A_[keep].T @ A_[keep], x)))
        assert cal.studentized_residuals[i] == pytest.approx(pred / se, rel=1e-9)
    assert cal.leverage.sum() == pytest.approx(6.0, rel=1e-12)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::honed.errors.HonedWarning")
def test_false_alarm_rate_of_the_test_on_clean_data():
    # α = 0.01 family-wise: over 200 clean calibrations about 2 flag a reading.
    flagged = sum(
        bool(calibrate_probe(_data(seed), BODY.artifact, loss="tukey").outliers)
        for seed in range(200)
    )
    assert flagged <= 6  # binomial(200, 0.01): P(X > 6) = 0.5 %


def test_residual_data_for_plots():
    m = _with_outliers()
    with pytest.warns(HonedWarning):
        cal = calibrate_probe(m, BODY.artifact, loss="tukey")
    rd = cal.residual_data()
    assert rd.index[0] == 1 and rd.index[-1] == m.n_points
    np.testing.assert_array_equal(np.flatnonzero(rd.flagged), [3, 20, 40])
    np.testing.assert_array_equal(rd.group, m.facet)
    assert rd.critical == cal.outlier_critical and "Bonferroni" in rd.statistic
    assert "units" in rd.to_dict()


def test_exact_data_with_gross_errors():
    m0 = simulate_measurements(BODY, t=T, a=A, gamma=np.linspace(-2, 2, 16))
    m, where = plant_outliers(m0, fraction=0.1, size=0.05, rng=3)
    with pytest.warns(HonedWarning, match="rejected 5 outlying reading"):
        cal = calibrate_probe(m, BODY.artifact, loss="tukey")
    np.testing.assert_allclose(cal.t, T, atol=1e-9)
    assert sorted(o.index - 1 for o in cal.outliers) == sorted(where.tolist())


def test_options_are_checked():
    m = _data()
    with pytest.raises(InputError, match=r"loss='cauchy' is not supported; choose one of"):
        calibrate_probe(m, BODY.artifact, loss="cauchy")
    with pytest.raises(InputError, match=r"outlier_alpha must be a false-alarm rate in \(0, 1\)"):
        calibrate_probe(m, BODY.artifact, outlier_alpha=0.0)
    with pytest.raises(InputError, match="outlier_alpha must be a number"):
        calibrate_probe(m, BODY.artifact, outlier_alpha="x")
    with pytest.raises(InputError, match=r"fraction must be in \[0, 0\.5\)"):
        plant_outliers(m, fraction=0.6, size=1.0)


def test_no_test_without_degrees_of_freedom():
    r = np.array([0.1, -0.2, 0.3])
    J = np.eye(3)
    d = diagnose_residuals(r, J, loss="linear", scale=1.0, alpha=0.01, dof=0)
    assert np.isnan(d.critical) and d.flagged.size == 0


# --- localization -------------------------------------------------------------------------


def test_localization_flags_and_rejects_a_bad_touch_point():
    off = np.array([0.0, 0.0, -120.0])
    touch = simulate_touch_points(BODY, tip_offset=off, tip_radius=0.5, noise=0.5e-3, rng=2)
    q = touch.quill.copy()
    q[21] += 0.02 * BODY.artifact.normal[1]  # 20 µm off facet 2 (data row 22)
    bad = make_touch_points(touch.facet, q)
    with pytest.warns(
        HonedWarning,
        match=r"1 touch point\(s\) look like outliers \(data rows 22 "
        r"\(facet 2\); Bonferroni test, family-wise false-alarm rate 0\.01\)",
    ):
        ls = localize_artifact(bad, tip_radius=0.5, tip_offset=off)
    assert [(o.index, o.facet) for o in ls.outliers] == [(22, 2)]
    with pytest.warns(HonedWarning, match=r"1 touch point\(s\) were rejected \(data rows 22"):
        robust = localize_artifact(bad, tip_radius=0.5, tip_offset=off, loss="tukey")
    assert robust.weights[21] == 0.0
    # The planes at the centre of facet 2's patch (the offset at the CMM origin, 500 mm away,
    # mostly reflects the normal's tilt): the outlier moved the least-squares plane by ~1 µm,
    # the robust plane stays within its uncertainty of the truth.
    k, centre = 1, BODY.centers[1]

    def height(loc):
        return float(loc.artifact.normal[k] @ centre - loc.artifact.offset[k])

    assert abs(height(robust)) < 3 * robust.facets[k].offset_stderr + 1e-4
    assert abs(height(ls)) > 5 * abs(height(robust))


def test_localization_least_squares_is_unchanged():
    off = [0.0, 0.0, -120.0]
    touch = simulate_touch_points(BODY, tip_offset=off, tip_radius=0.5, noise=0.5e-3, rng=9)
    loc = localize_artifact(touch, tip_radius=0.5, tip_offset=off)
    assert loc.loss == "linear" and loc.leverage.shape == (touch.quill.shape[0],)
    with pytest.raises(InputError, match=r"loss='x' is not supported"):
        localize_artifact(touch, tip_radius=0.5, tip_offset=off, loss="x")

"""Calibration on a reference sphere: exact recovery, solvability patterns, uncertainty, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.probe.model import make_measurements
from honed.probe.simulate import (
    PROBE_NOISE,
    simulate_sphere_measurements,
    simulate_sphere_touch_points,
)
from honed.probe.sphere import (
    calibrate_probe_sphere,
    check_sphere_solvability,
    localize_sphere,
    make_sphere_artifact,
    plan_sphere_calibration,
    sphere_directions,
)
from tests.tolerances import (
    PROBE_JOINT_COV_RTOL,
    PROBE_JOINT_T_MM,
    PROBE_KNOWN_A,
    PROBE_KNOWN_T_MM,
    PROBE_PLAN_STDERR_RTOL,
)

T = np.array([32.0, -18.5, -95.0])
A = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
SPHERE = make_sphere_artifact([250.0, 180.0, -320.0], 12.5)
DIRS = sphere_directions(A, theta_max_deg=40.0)
NOISE = PROBE_NOISE["plt-b"]


def _readings(noise=0.0, rng=0, a=A, directions=DIRS, gamma=(-2.0, 2.0), sphere=SPHERE):
    return simulate_sphere_measurements(
        sphere, t=T, a=a, directions=directions, gamma=gamma, noise_gamma=noise, rng=rng
    )


@pytest.mark.parametrize("method", ["linear", "unit"])
@pytest.mark.parametrize("radius", ["certified", "fitted"])
def test_noise_free_recovery(method, radius):
    a = A * (1.0005 if method == "linear" else 1.0)  # a reading scale for "linear"
    cal = calibrate_probe_sphere(_readings(a=a), SPHERE, method=method, radius=radius)
    np.testing.assert_allclose(cal.t, T, rtol=0, atol=PROBE_KNOWN_T_MM)
    np.testing.assert_allclose(cal.a, a, rtol=0, atol=PROBE_KNOWN_A)
    assert abs(cal.radius - 12.5) < PROBE_KNOWN_T_MM
    assert cal.artifact == "sphere" and cal.radius_mode == radius
    assert cal.warnings == ()
    assert cal.outlier_critical != cal.outlier_critical  # exact data: no test (NaN)


def test_start_values_can_be_given():
    cal = calibrate_probe_sphere(_readings(), SPHERE, start=(T + 3.0, [0.1, 0.0, -1.0]))
    np.testing.assert_allclose(cal.t, T, rtol=0, atol=PROBE_KNOWN_T_MM)


def test_json_keys_of_the_contract():
    d = calibrate_probe_sphere(_readings(NOISE, 1), SPHERE).to_dict()
    for key in (
        "t",
        "a",
        "t_stderr",
        "a_stderr",
        "scale",
        "scale_stderr",
        "covariance",
        "rank",
        "condition_number",
        "residual_rms",
        "n_points",
        "facets",
        "outliers",
        "units",
    ):
        assert key in d
    assert d["artifact"] == "sphere" and d["facets"] == []
    assert d["units"]["t"] == "mm"


def test_t_reference_mid_gives_the_same_points():
    m = _readings(NOISE, 2)
    q = calibrate_probe_sphere(m, SPHERE)
    mid = calibrate_probe_sphere(m, SPHERE, t_reference="mid")
    np.testing.assert_allclose(
        q.points(m.quill, m.gamma), mid.points(m.quill, m.gamma), rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(mid.t, q.t_mid, rtol=0, atol=1e-12)


# --- uncertainty --------------------------------------------------------------------------


def test_centre_uncertainty_adds_to_t_exactly():
    m = _readings(NOISE, 3)
    exact = calibrate_probe_sphere(m, SPHERE)
    u_c = 0.002
    uncertain = calibrate_probe_sphere(
        m, make_sphere_artifact(SPHERE.center, 12.5, center_stderr=u_c)
    )
    # ∂t̂/∂c = I: the centre's variance adds to t's, a is untouched.
    np.testing.assert_allclose(
        uncertain.t_stderr**2, exact.t_stderr**2 + u_c**2, rtol=1e-12, atol=0
    )
    np.testing.assert_allclose(uncertain.a_stderr, exact.a_stderr, rtol=1e-12, atol=0)
    np.testing.assert_allclose(uncertain.covariance_readings, exact.covariance, rtol=1e-12)


def test_radius_uncertainty_is_propagated_by_its_sensitivity():
    m = _readings(NOISE, 4)
    base = calibrate_probe_sphere(m, SPHERE)
    u_r = 0.001
    cal = calibrate_probe_sphere(m, make_sphere_artifact(SPHERE.center, 12.5, radius_stderr=u_r))
    # Finite difference of the estimate in R against the analytic sensitivity.
    step = 1e-4
    hi = calibrate_probe_sphere(m, make_sphere_artifact(SPHERE.center, 12.5 + step))
    lo = calibrate_probe_sphere(m, make_sphere_artifact(SPHERE.center, 12.5 - step))
    g = np.concatenate([hi.a - lo.a, hi.t - lo.t]) / (2 * step)
    # g = J⁺1 is the Gauss–Newton sensitivity; the exact one differs by the residual-curvature
    # terms, O(r/R) ~ 1e-4 of the largest entry (t along the beam moves 1.15 δR).
    expected = u_r**2 * np.outer(g, g)
    np.testing.assert_allclose(
        cal.covariance - base.covariance, expected, rtol=0, atol=1e-3 * np.max(np.abs(expected))
    )


def test_joint_adjustment_with_touch_points_equals_the_sequential_one():
    # Independent code: one scipy least_squares over (a, t, c) with the touch points and the
    # readings weighted by their noise estimates; it must give the sequential estimate and
    # covariance (readings part + centre part, ∂t̂/∂c = I).
    rng = np.random.default_rng(5)
    tip_off, r_t = np.array([0.0, 0.0, -120.0]), 0.5
    touch = simulate_sphere_touch_points(
        SPHERE, tip_offset=tip_off, tip_radius=r_t, n_points=25, noise=0.5e-3, rng=rng
    )
    loc = localize_sphere(touch, tip_radius=r_t, tip_offset=tip_off, radius=12.5)
    m = _readings(NOISE, rng)
    seq = calibrate_probe_sphere(m, loc.artifact)
    s_read, s_touch = seq.residual_stderr, loc.sigma
    C = touch.quill + tip_off

    def residuals(p):
        a, t, c = p[:3], p[3:6], p[6:]
        r1 = np.linalg.norm(m.quill + t + m.gamma[:, None] * a - c, axis=1) - 12.5
        r2 = np.linalg.norm(C - c, axis=1) - (12.5 + r_t)
        return np.concatenate([r1 / s_read, r2 / s_touch])

    p0 = np.concatenate([A, T + 0.1, SPHERE.center + 0.1])
    sol = least_squares(residuals, p0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    np.testing.assert_allclose(sol.x[3:6], seq.t, rtol=0, atol=PROBE_JOINT_T_MM)
    np.testing.assert_allclose(sol.x[:3], seq.a, rtol=0, atol=PROBE_JOINT_T_MM)
    joint_cov = np.linalg.inv(sol.jac.T @ sol.jac)[:6, :6]
    # The sequential covariance uses s² from n − 6 readings and the plane-fit's own s²; the
    # joint one the same scales (fixed weights), so they agree to linearization.
    scale = np.sqrt(np.outer(np.diag(joint_cov), np.diag(joint_cov)))
    np.testing.assert_allclose(
        seq.covariance / scale, joint_cov / scale, rtol=0, atol=PROBE_JOINT_COV_RTOL
    )


def test_localize_sphere_recovers_centre_and_radius():
    tip_off, r_t = [0.0, 0.0, -120.0], 0.5
    touch = simulate_sphere_touch_points(SPHERE, tip_offset=tip_off, tip_radius=r_t)
    fixed = localize_sphere(touch, tip_radius=r_t, tip_offset=tip_off, radius=12.5)
    free = localize_sphere(touch, tip_radius=r_t, tip_offset=tip_off)
    np.testing.assert_allclose(fixed.artifact.center, SPHERE.center, rtol=0, atol=1e-9)
    np.testing.assert_allclose(free.artifact.center, SPHERE.center, rtol=0, atol=1e-9)
    assert abs(free.fitted_radius - 12.5) < 1e-9
    assert fixed.radius_mode == "certified" and free.radius_mode == "fitted"


def test_localize_sphere_flags_a_bad_touch_point():
    tip_off, r_t = np.array([0.0, 0.0, -120.0]), 0.5
    touch = simulate_sphere_touch_points(
        SPHERE, tip_offset=tip_off, tip_radius=r_t, noise=0.5e-3, rng=6
    )
    q = touch.quill.copy()
    q[7] += 0.02 * (q[7] + tip_off - SPHERE.center) / 13.0  # 20 µm outward
    from honed.probe.localize import make_touch_points

    bad = make_touch_points(touch.facet, q)
    with pytest.warns(
        HonedWarning, match=r"1 touch point\(s\) look like outliers: data row\(s\) 8 "
    ):
        loc = localize_sphere(bad, tip_radius=r_t, tip_offset=tip_off, radius=12.5)
    assert [o.index for o in loc.outliers] == [8]
    with pytest.warns(HonedWarning, match=r"loss='tukey' rejected 1 outlying touch point\(s\)"):
        robust = localize_sphere(bad, tip_radius=r_t, tip_offset=tip_off, radius=12.5, loss="tukey")
    assert robust.weights[7] == 0.0
    assert np.max(np.abs(robust.artifact.center - SPHERE.center)) < 3 * np.max(
        robust.artifact.center_stderr
    )


# --- solvability: each pattern of the module docstring --------------------------------------


def _great_circle(n=7, span_deg=40.0):
    e = np.cross(A, [1.0, 0.0, 0.0])
    e /= np.linalg.norm(e)
    th = np.radians(np.linspace(-span_deg, span_deg, n))
    return np.array([np.cos(x) * (-A) + np.sin(x) * e for x in th])


def test_too_few_readings():
    with pytest.raises(
        DegenerateError, match=r"4 readings cannot determine the 6 probe parameters"
    ):
        calibrate_probe_sphere(_readings(directions=DIRS[:2]), SPHERE)


def test_one_stand_off():
    with pytest.raises(
        DegenerateError, match=r"same stand-off \(γ = 1\.000 mm\), so only t \+ γ a"
    ):
        calibrate_probe_sphere(_readings(gamma=[1.0]), SPHERE)


def test_one_contact_point():
    m = _readings(directions=DIRS[:1], gamma=np.linspace(-2, 2, 8))
    with pytest.raises(DegenerateError, match="all readings hit the sphere at one point"):
        calibrate_probe_sphere(m, SPHERE)


def test_contact_points_on_a_great_circle():
    with pytest.raises(DegenerateError, match="lie on one great circle of the sphere"):
        calibrate_probe_sphere(_readings(directions=_great_circle()), SPHERE)


@pytest.mark.parametrize("method", ["linear", "unit"])
def test_stand_off_varied_only_on_a_great_circle(method):
    m1 = _readings(directions=_great_circle())
    m2 = _readings(directions=DIRS[[2, 5, 9, 12]], gamma=[0.5])
    m = make_measurements(
        np.zeros(m1.n_points + m2.n_points),
        np.vstack([m1.quill, m2.quill]),
        np.concatenate([m1.gamma, m2.gamma]),
    )
    with pytest.raises(
        DegenerateError,
        match=r"varies only at contact points on the great circle"
        r".*all at γ = 0\.500 mm",
    ):
        calibrate_probe_sphere(m, SPHERE, method=method)


def test_one_ring_with_a_fitted_radius():
    ring = sphere_directions(A, theta_max_deg=30.0, n_rings=1, n_azimuth=8, pole=False)
    m = _readings(directions=ring)
    with pytest.raises(DegenerateError, match="lie on one circle of the sphere .* radius and t"):
        calibrate_probe_sphere(m, SPHERE, radius="fitted")
    calibrate_probe_sphere(m, SPHERE)  # solvable with the certified radius


def test_check_is_public_and_evaluated_at_a_given_probe():
    check_sphere_solvability(_readings(), SPHERE, t=T, a=A)
    with pytest.raises(DegenerateError, match="great circle"):
        check_sphere_solvability(_readings(directions=_great_circle()), SPHERE, t=T, a=A)


def test_nearly_degenerate_design_warns_with_an_honest_uncertainty():
    # Contact points within 0.5° of one great circle, with noise: solvable, but the
    # calibration's point uncertainty is far above 10 × the noise.
    gc = _great_circle(9)
    tilt = np.cross(gc[0], gc[-1])
    tilt /= np.linalg.norm(tilt)
    dirs = gc + np.sin(np.radians(0.5)) * np.outer([1, -1, 1, -1, 1, -1, 1, -1, 1], tilt)
    with pytest.warns(HonedWarning, match="ill-conditioned"):
        cal = calibrate_probe_sphere(_readings(NOISE, 7, directions=dirs), SPHERE)
    assert cal.noise_amplification > 10
    z = (cal.t - T) / cal.t_stderr
    assert np.all(np.abs(z) < 4)


# --- warnings and design ------------------------------------------------------------------


def test_fitted_radius_that_disagrees_with_the_certificate():
    wrong = make_sphere_artifact(SPHERE.center, 12.52, radius_stderr=0.001)
    with pytest.warns(HonedWarning, match=r"differs from the certified 12\.52000 mm"):
        calibrate_probe_sphere(_readings(NOISE, 8), wrong, radius="fitted")


def test_theta_max_and_back_side_warnings():
    with pytest.warns(
        HonedWarning, match=r"\d+ reading\(s\) \(data rows .*\) exceed θ_max = 30 deg"
    ):
        calibrate_probe_sphere(_readings(), SPHERE, theta_max_deg=30.0)
    back = sphere_directions(-A, theta_max_deg=40.0)  # the far side of the sphere
    with pytest.warns(HonedWarning, match="would hit the sphere from behind"):
        calibrate_probe_sphere(_readings(directions=back), SPHERE, start=(T, A))


# 300 clean calibrations at a 1 % family-wise false-alarm rate: a few flag a reading.
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*look like outliers:honed.errors.HonedWarning")
def test_plan_predicts_the_scatter_of_simulated_calibrations():
    plan = plan_sphere_calibration(theta_max_deg=40.0, gamma_range=(-2.0, 2.0), noise_gamma=NOISE)
    assert plan.n_readings == DIRS.shape[0] * 2
    t_hat = []
    for seed in range(300):
        m = _readings(NOISE, seed, directions=plan.directions, gamma=plan.gamma)
        t_hat.append(calibrate_probe_sphere(m, SPHERE).t)
    np.testing.assert_allclose(
        np.std(t_hat, axis=0, ddof=1), plan.t_stderr, rtol=PROBE_PLAN_STDERR_RTOL
    )


def test_plan_meets_a_target_with_the_fewest_readings():
    plan = plan_sphere_calibration(
        theta_max_deg=40.0, gamma_range=(-2.0, 2.0), noise_gamma=NOISE, target=0.0005
    )
    assert plan.point_uncertainty <= 0.0005
    q, g = plan.quill_positions(SPHERE, t=T, a=A)
    assert q.shape == (plan.n_readings, 3) and g.shape == (plan.n_readings,)
    with pytest.raises(InputError, match=r"needs about \d+ readings \(more than max_readings"):
        plan_sphere_calibration(
            theta_max_deg=40.0, gamma_range=(-2.0, 2.0), noise_gamma=NOISE, target=1e-6
        )


# --- input errors -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"center": [1, 2], "radius": 1.0}, "must have 3 coordinates"),
        ({"center": [1, 2, 3], "radius": -1.0}, "sphere radius must be a positive"),
        ({"center": [1, 2, 3], "radius": 1.0, "radius_stderr": -1}, "u_radius must be a finite"),
        ({"center": [1, 2, 3], "radius": 1.0, "center_stderr": -1}, "u_center must be >= 0"),
        ({"center": [1, 2, 3], "radius": 1.0, "center_covariance": np.ones((2, 2))}, "must be 3x3"),
        (
            {"center": [1, 2, 3], "radius": 1.0, "center_covariance": -np.eye(3)},
            "symmetric positive semi-definite",
        ),
    ],
)
def test_make_sphere_artifact_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        make_sphere_artifact(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "quadratic"}, r"method='quadratic' is not supported"),
        ({"radius": "guess"}, r"radius='guess' is not supported"),
        ({"loss": "cauchy"}, r"loss='cauchy' is not supported"),
        ({"outlier_alpha": 1.5}, r"outlier_alpha must be a false-alarm rate in \(0, 1\)"),
        ({"tolerance": -1.0}, "tolerance must be a positive finite number"),
        ({"start": ([0, 0], [0, 0, 1])}, r"start must be \(t, a\)"),
    ],
)
def test_calibrate_sphere_option_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        calibrate_probe_sphere(_readings(), SPHERE, **kwargs)


def test_sphere_directions_errors():
    with pytest.raises(InputError, match="theta_max_deg must be below 90 deg"):
        sphere_directions(A, theta_max_deg=95.0)
    with pytest.raises(InputError, match="n_azimuth must be an integer >= 3"):
        sphere_directions(A, theta_max_deg=30.0, n_azimuth=2)
    with pytest.raises(InputError, match="a must be a nonzero 3-vector"):
        sphere_directions([0, 0, 0], theta_max_deg=30.0)


def test_localize_sphere_errors():
    touch = simulate_sphere_touch_points(SPHERE, tip_offset=[0, 0, -1.0], tip_radius=0.5)
    with pytest.raises(InputError, match="tip_radius must be a finite number >= 0"):
        localize_sphere(touch, tip_radius=-1, tip_offset=[0, 0, -1.0])
    with pytest.raises(InputError, match="tip_offset must have 3 components"):
        localize_sphere(touch, tip_radius=0.5, tip_offset=[0, 0])
    from honed.probe.localize import make_touch_points

    few = make_touch_points(np.zeros(4), touch.quill[:4])
    with pytest.raises(DegenerateError, match="4 touch points cannot locate a sphere"):
        localize_sphere(few, tip_radius=0.5, tip_offset=[0, 0, -1.0])

"""Unit tests of honed.probe.design: geometry, minimax approach, α_min, evaluation, optimizer."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.probe.design import (
    alpha_min_closed_form,
    approach_angles,
    artifact_normals,
    compare_alpha_min,
    evaluate_design,
    find_alpha_min,
    layout_gamma,
    minimax_approach,
    optimize_design,
    sweep_design,
)
from tests.tolerances import PROBE_ALPHA_MIN_DEG


def _random_unit(rng, size):
    v = rng.normal(size=(size, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# ------------------------------------------------------------------------- geometry


@pytest.mark.parametrize("geometry", ["corner", "pyramid"])
def test_artifact_normals_are_unit_and_symmetric(geometry):
    n = artifact_normals(50.0, geometry=geometry)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=0, atol=1e-15)
    a, theta = minimax_approach(n)
    np.testing.assert_allclose(approach_angles(n, a), theta, atol=1e-9)  # equal angles


def test_pyramid_facet_angle_is_angle_to_axis():
    n = artifact_normals(35.2643896828, geometry="pyramid")  # the cube corner
    np.testing.assert_allclose(n @ n.T, np.eye(3), atol=1e-9)


@pytest.mark.parametrize(
    ("alpha", "geometry", "match"),
    [
        (90.0, "corner", r"alpha_deg must satisfy 0 ≤ alpha_deg < 90 \[deg\]"),
        (0.0, "pyramid", r"alpha_deg must satisfy 0 < alpha_deg < 90"),
        ("x", "corner", "alpha_deg must be an angle in degrees"),
        (30.0, "cube", "geometry='cube' is not supported; choose one of 'corner', 'pyramid'"),
    ],
)
def test_artifact_normals_errors(alpha, geometry, match):
    with pytest.raises(InputError, match=match):
        artifact_normals(alpha, geometry=geometry)


# ------------------------------------------------------------------------- minimax approach


def test_minimax_approach_is_optimal_against_random_directions():
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = _random_unit(rng, 4)
        n[:, 2] = np.abs(n[:, 2]) + 0.3  # within a hemisphere
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        a, theta = minimax_approach(n)
        assert approach_angles(n, a).max() == pytest.approx(theta, abs=1e-9)
        trial = _random_unit(rng, 20_000)
        worst = np.degrees(np.arccos(np.clip(trial @ n.T, -1, 1))).max(axis=1)
        assert worst.min() >= theta - 1e-9


def test_minimax_single_and_opposite_normals():
    a, theta = minimax_approach([[0.0, 0.0, 1.0]])
    np.testing.assert_allclose(a, [0, 0, -1])
    assert theta == pytest.approx(0.0, abs=1e-7)
    with pytest.raises(DegenerateError, match="no beam direction sees every facet"):
        minimax_approach([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    with pytest.raises(InputError, match=r"normals must be an \(m, 3\) array"):
        minimax_approach(np.zeros((2, 2)))


# ------------------------------------------------------------------------- α_min


@pytest.mark.parametrize("geometry", ["corner", "pyramid"])
@pytest.mark.parametrize("theta", [3.0, 10.0, 22.5, 30.0, 41.0])
def test_numerical_alpha_min_equals_closed_form(geometry, theta):
    numerical = find_alpha_min(theta, geometry=geometry)
    closed = float(alpha_min_closed_form(theta, geometry=geometry))
    assert numerical == pytest.approx(closed, abs=PROBE_ALPHA_MIN_DEG)
    # feasible at α_min, infeasible just below
    assert minimax_approach(artifact_normals(numerical, geometry=geometry))[1] <= theta + 1e-6
    below = artifact_normals(numerical - 0.01, geometry=geometry)
    assert minimax_approach(below)[1] > theta


def test_alpha_min_zero_when_cube_corner_is_allowed():
    assert find_alpha_min(60.0) == 0.0
    assert float(alpha_min_closed_form(54.7356103172)) == pytest.approx(0.0, abs=1e-6)


def test_find_alpha_min_errors():
    with pytest.raises(InputError, match="theta_max_deg must satisfy 0 < theta_max_deg < 90"):
        find_alpha_min(0.0)
    with pytest.raises(InputError, match="geometry='x' is not supported"):
        find_alpha_min(10.0, geometry="x")


def test_compare_alpha_min_table_and_dict():
    cmp = compare_alpha_min([10.0, 40.0])
    assert np.isnan(cmp.formula_worst_approach_deg[1])  # formula negative at 40°
    assert cmp.formula_worst_approach_deg[0] > 10.0  # the formula's artifact is infeasible
    text = cmp.table()
    assert "| 10.00 | 25.61 | 75.79 | 75.79 |" in text and "—" in text
    assert cmp.to_dict()["units"] == {"angles": "deg"}


# ------------------------------------------------------------------------- evaluation


def test_layout_gamma_spread_and_errors():
    np.testing.assert_allclose(layout_gamma(3, gamma_min=0, gamma_max=2), [0, 1, 2])
    ends = layout_gamma(6, gamma_min=0, gamma_max=2, spread=0.01)
    assert np.all((ends < 0.05) | (ends > 1.95))
    with pytest.raises(InputError, match=r"points_per_facet must be at least 2 \(Sec. 6\)"):
        layout_gamma(1, gamma_min=0, gamma_max=1)
    with pytest.raises(InputError, match="the γ range must satisfy gamma_min < gamma_max"):
        layout_gamma(4, gamma_min=1, gamma_max=1)
    with pytest.raises(InputError, match="spread must be a positive finite number"):
        layout_gamma(4, gamma_min=0, gamma_max=1, spread=0)


def _base(offset=0.0, k=16, alpha=60.0):
    n = artifact_normals(alpha)
    a, _ = minimax_approach(n)
    g = np.tile(layout_gamma(k, gamma_min=offset, gamma_max=offset + 4.0), (3, 1))
    return n, a, g


def test_point_uncertainty_is_invariant_to_the_gamma_offset_but_kappa_is_not():
    ev0 = evaluate_design(*_base(0.0))
    ev1 = evaluate_design(*_base(80.0))
    assert ev1.condition_number > 1e4 * ev0.condition_number  # Sec. 8: "threshold ... small"
    assert ev1.condition_number_mid == pytest.approx(ev0.condition_number_mid, rel=1e-9)
    assert ev1.point_uncertainty == pytest.approx(ev0.point_uncertainty, rel=1e-9)
    assert ev1.t_mid_uncertainty == pytest.approx(ev0.t_mid_uncertainty, rel=1e-9)


def test_point_uncertainty_matches_direct_average_over_the_range():
    ev = evaluate_design(*_base())
    gs = np.linspace(ev.gamma_min, ev.gamma_max, 2001)
    var = []
    for g in gs:
        J = np.hstack([g * np.eye(3), np.eye(3)])
        var.append(np.trace(J @ ev.covariance @ J.T))
    mean = np.trapezoid(var, gs) / (ev.gamma_max - ev.gamma_min)
    assert ev.point_uncertainty == pytest.approx(np.sqrt(mean), rel=1e-6)
    assert ev.point_uncertainty_max == pytest.approx(np.sqrt(max(var)), rel=1e-9)


def test_uncertainty_falls_as_one_over_root_k_but_kappa_does_not():
    # the paper (Sec. 8) says more points reduce κ; κ is a ratio and barely moves
    ev16 = evaluate_design(*_base(k=16))
    ev64 = evaluate_design(*_base(k=64))
    assert ev64.condition_number == pytest.approx(ev16.condition_number, rel=0.1)
    # quill and γ terms scale as 1/k, the artifact term does not: between 1/2 and 1
    ratio = ev64.point_uncertainty / ev16.point_uncertainty
    assert 0.5 <= ratio < 0.8


def test_evaluate_design_errors():
    n, a, g = _base()
    with pytest.raises(InputError, match=r"gamma must be an \(m, k\) array"):
        evaluate_design(n, a, g[:2])
    with pytest.raises(InputError, match="a must be a non-zero 3-vector"):
        evaluate_design(n, [0.0, 0.0, 0.0], g)
    with pytest.raises(InputError, match=r"normals must be an \(m, 3\) array"):
        evaluate_design(n[:, :2], a, g)


def test_sweep_design_trends_of_sec8():
    alpha = sweep_design("alpha", [20.0, 40.0, 60.0, 80.0])
    assert np.all(np.diff(alpha.condition_number) > 0)  # κ grows with α (corner)
    assert np.all(np.diff(alpha.max_approach_deg) < 0)  # ... while θ falls
    rng_ = sweep_design("gamma_range", [0.5, 1.0, 2.0, 4.0])
    assert np.all(np.diff(rng_.point_uncertainty) < 0)  # narrow ranges extrapolate
    k = sweep_design("points_per_facet", [4, 16])
    assert k.point_uncertainty[1] < k.point_uncertainty[0]
    assert k.to_dict()["units"]["values"] == "1"
    with pytest.raises(InputError, match="parameter='k' is not supported"):
        sweep_design("k", [1.0])


# ------------------------------------------------------------------------- optimizer


@pytest.mark.parametrize("criterion", ["point", "t-mid", "kappa"])
def test_optimizer_respects_theta_max_and_does_not_worsen(criterion):
    opt = optimize_design(theta_max_deg=30.0, alpha_deg=60.0, criterion=criterion)
    assert opt.design.approach_angles_deg.max() <= 30.0 + 1e-6
    assert opt.design.criterion(criterion) <= opt.baseline.criterion(criterion) * (1 + 1e-12)
    assert opt.improvement >= 1.0
    assert "improvement" in opt.summary()


def test_optimizer_point_criterion_uses_the_angle_budget_and_the_range_ends():
    opt = optimize_design(theta_max_deg=30.0, alpha_deg=60.0)
    assert opt.improvement > 1.1
    assert opt.design.approach_angles_deg.max() == pytest.approx(30.0, abs=1e-3)
    assert np.all(opt.spread < 0.2)  # readings pushed to the ends of the range


def test_optimizer_custom_normals_and_default_alpha():
    n = artifact_normals(55.0, geometry="pyramid")
    opt = optimize_design(theta_max_deg=40.0, normals=n)
    assert opt.geometry == "custom" and np.isnan(opt.alpha_deg)
    opt2 = optimize_design(theta_max_deg=30.0)
    assert opt2.alpha_deg >= opt2.alpha_min_deg


def test_optimizer_errors():
    with pytest.raises(DegenerateError, match=r"use a facet angle α ≥ α_min = 45.58°"):
        optimize_design(theta_max_deg=30.0, alpha_deg=20.0)
    with pytest.raises(InputError, match="criterion='kappa2' is not supported"):
        optimize_design(theta_max_deg=30.0, criterion="kappa2")
    with pytest.raises(InputError, match=r"normals must be an \(m, 3\) array with m ≥ 3"):
        optimize_design(theta_max_deg=30.0, normals=np.eye(3)[:2])

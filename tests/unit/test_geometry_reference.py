"""Unit tests of honed.geometry.reference (the null-space generator) and the LM helper."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.geometry import reference
from honed.geometry._common import levenberg_marquardt
from honed.geometry.reference import (
    make_reference_circle,
    make_reference_line,
    make_reference_plane,
    make_reference_sphere,
)


def test_plane_set_is_built_as_documented():
    ref = make_reference_plane(n_points=12, size=80.0, residual_rms=0.02, distance=1500.0, rng=3)
    assert ref.points.shape == (12, 3) and ref.feature == "plane"
    assert ref.orientation is not None
    np.testing.assert_allclose(np.linalg.norm(ref.orientation), 1.0, rtol=1e-15)
    np.testing.assert_allclose(np.sqrt(np.mean(ref.residuals**2)), 0.02, rtol=1e-12)
    # The points lie at their residuals from the plane through `position`.
    np.testing.assert_allclose(
        (ref.points - ref.position) @ ref.orientation, ref.residuals, rtol=0, atol=1e-11
    )
    np.testing.assert_allclose(ref.position, ref.points.mean(axis=0), rtol=0, atol=1e-11)
    # Null-space condition: residuals orthogonal to the Jacobian columns (1, t_u, t_v).
    centred = ref.points - ref.position
    assert abs(ref.residuals.sum()) < 1e-12
    tangents = np.linalg.svd(centred - np.outer(centred @ ref.orientation, ref.orientation))[2][:2]
    np.testing.assert_allclose((centred @ tangents.T).T @ ref.residuals, 0.0, rtol=0, atol=1e-9)
    assert np.min(np.linalg.norm(ref.points, axis=1)) > 1400.0


@pytest.mark.parametrize("dim", [2, 3])
def test_line_set_is_built_as_documented(dim):
    ref = make_reference_line(dim=dim, n_points=15, residual_rms=0.05, rng=4)
    assert ref.points.shape == (15, dim) and ref.feature == f"line-{dim}d"
    assert ref.orientation is not None
    centred = ref.points - ref.position
    t = centred @ ref.orientation
    perpendicular = centred - np.outer(t, ref.orientation)
    # Σ r_i = 0 and Σ t_i r_i = 0 (vector residuals): the normal equations of the line.
    np.testing.assert_allclose(perpendicular.sum(axis=0), 0.0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(t @ perpendicular, 0.0, rtol=0, atol=1e-8)


def test_circle_set_is_built_as_documented():
    ref = make_reference_circle(n_points=20, radius=30.0, arc_deg=90.0, residual_rms=0.1, rng=5)
    assert ref.size == 30.0
    d = ref.points - ref.position
    dist = np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(dist - 30.0, ref.residuals, rtol=0, atol=1e-11)
    jac = np.column_stack([d / dist[:, None], np.ones(20)])
    np.testing.assert_allclose(jac.T @ ref.residuals, 0.0, rtol=0, atol=1e-11)


def test_vertical_circle_set_is_a_height_map_on_the_upper_branch():
    ref = make_reference_circle(n_points=20, radius=2.0, arc_deg=120.0, residual="vertical", rng=6)
    assert ref.feature == "circle-vertical"
    u = ref.points[:, 0] - ref.position[0]
    model = ref.position[1] + np.sqrt(4.0 - u**2)
    np.testing.assert_allclose(ref.points[:, 1] - model, ref.residuals, rtol=0, atol=1e-11)
    assert np.all(np.abs(u) <= 2.0 * np.sin(np.radians(60.0)) + 1e-12)


def test_sphere_set_is_built_as_documented():
    ref = make_reference_sphere(n_points=30, radius=10.0, cap_deg=90.0, residual_rms=0.01, rng=7)
    d = ref.points - ref.position
    dist = np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(dist - 10.0, ref.residuals, rtol=0, atol=1e-11)
    jac = np.column_stack([d / dist[:, None], np.ones(30)])
    np.testing.assert_allclose(jac.T @ ref.residuals, 0.0, rtol=0, atol=1e-11)
    # A hemisphere about some axis: all points within 90° of the cap's pole.
    pole = np.linalg.svd(d - d.mean(axis=0))[2][2]
    angles = np.degrees(np.arccos(np.clip(d @ pole / dist, -1, 1)))
    assert angles.max() - angles.min() <= 90.0 + 1.0


def test_seeded_sets_are_reproducible():
    a = make_reference_sphere(rng=11)
    b = make_reference_sphere(rng=11)
    np.testing.assert_array_equal(a.points, b.points)


@pytest.mark.parametrize(
    ("make", "minimum"),
    [
        (make_reference_plane, 4),
        (make_reference_line, 3),
        (make_reference_circle, 4),
        (make_reference_sphere, 5),
    ],
)
def test_too_few_points(make, minimum):
    with pytest.raises(InputError, match=f"n_points must be an integer ≥ {minimum}"):
        make(n_points=minimum - 1)


def test_fractional_point_count():
    with pytest.raises(InputError, match="n_points must be an integer"):
        make_reference_plane(n_points=10.5)


def test_bad_line_dimension():
    with pytest.raises(InputError, match="dim must be 2 or 3 for a reference line; got 4"):
        make_reference_line(dim=4)


def test_vertical_arc_too_wide():
    with pytest.raises(InputError, match="arc_deg must be at most 170 for a vertical-residual"):
        make_reference_circle(arc_deg=180.0, residual="vertical")


def test_bad_residual_kind():
    with pytest.raises(InputError, match="residual='radial' is not supported"):
        make_reference_circle(residual="radial")


@pytest.mark.parametrize(
    ("make", "kwargs", "name"),
    [
        (make_reference_plane, {"size": 0.0}, "size"),
        (make_reference_line, {"length": -1.0}, "length"),
        (make_reference_circle, {"radius": np.nan}, "radius"),
        (make_reference_circle, {"arc_deg": 0.0}, "arc_deg"),
        (make_reference_sphere, {"cap_deg": -5.0}, "cap_deg"),
    ],
)
def test_non_positive_sizes(make, kwargs, name):
    with pytest.raises(InputError, match=f"{name} must be a positive finite number"):
        make(**kwargs)


def test_suite_table_and_arc_bias_table_format():
    rows = reference.run_known_answer_suite(n_sets=2, rng=1)
    assert [row.feature for row in rows] == list(reference.REFERENCE_FEATURES)
    table = reference.format_known_answer_table(rows)
    assert table.count("\n") == len(rows) + 1 and "| plane | 2 |" in table
    bias = reference.simulate_arc_bias(methods=("kasa",), n_trials=3, rng=1)
    assert "| kasa |" in reference.format_arc_bias_table(bias)


def test_arc_bias_rejects_unknown_method():
    with pytest.raises(InputError, match="method='ls' is not supported"):
        reference.simulate_arc_bias(methods=("ls",), n_trials=2)


def test_command_line(capsys):
    assert reference.main(["known-answer", "--sets", "2"]) == 0
    assert "| sphere | 2 |" in capsys.readouterr().out
    assert reference.main(["arc-bias", "--trials", "3", "--arc-deg", "90"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("90° arc, r = 50 mm") and "| geometric |" in out


def test_lm_start_outside_the_domain():
    with pytest.raises(DegenerateError, match="starting values are outside the model's domain"):
        levenberg_marquardt(lambda p: None, np.zeros(2))


def test_lm_reports_an_exhausted_iteration_budget():
    # Rosenbrock's valley: 3 iterations cannot reach the minimum at (1, 1).
    def fun(p):
        r = np.array([10 * (p[1] - p[0] ** 2), 1 - p[0]])
        jac = np.array([[-20 * p[0], 10.0], [-1.0, 0.0]])
        return r, jac

    p, _, _, converged, iterations = levenberg_marquardt(
        fun, np.array([-1.2, 1.0]), max_iterations=3
    )
    assert not converged and iterations == 3
    p, _, _, converged, _ = levenberg_marquardt(fun, np.array([-1.2, 1.0]))
    assert converged
    np.testing.assert_allclose(p, [1.0, 1.0], rtol=0, atol=1e-12)

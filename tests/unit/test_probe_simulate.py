"""Unit tests of honed.probe.simulate: artifact geometry, exact data, the experiment."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import InputError
from honed.probe.model import facet_rows, predict_points
from honed.probe.simulate import (
    make_polyhedron,
    rotation_matrix,
    simulate_experiment,
    simulate_measurements,
    simulate_tables,
    simulate_touch_points,
)


def test_polyhedron_geometry():
    body = make_polyhedron(facet_angle_deg=60.0, apex=(1.0, 2.0, 3.0))
    art = body.artifact
    # Normals tilted 90° − α = 30° from the axis; the apex is on every plane.
    np.testing.assert_allclose(art.normal @ body.axis, np.cos(np.radians(30.0)), atol=1e-14)
    np.testing.assert_allclose(art.normal @ body.apex, art.offset, atol=1e-12)
    np.testing.assert_allclose(
        np.einsum("ij,ij->i", art.normal, body.centers), art.offset, atol=1e-12
    )
    np.testing.assert_allclose(np.einsum("ij,ij->i", art.normal, body.along), 0.0, atol=1e-14)
    assert np.linalg.matrix_rank(art.normal) == 3


def test_moved_keeps_planes_through_moved_points():
    body = make_polyhedron(apex=(10.0, 0.0, 0.0))
    R = rotation_matrix([0.0, 1.0, 1.0], 40.0)
    c = np.array([5.0, -3.0, 2.0])
    moved = body.moved(R, c)
    np.testing.assert_allclose(
        np.einsum("ij,ij->i", moved.artifact.normal, moved.centers),
        moved.artifact.offset,
        atol=1e-12,
    )
    np.testing.assert_allclose(moved.apex, R @ body.apex + c, atol=1e-12)


def test_simulated_readings_satisfy_eq2():
    body = make_polyhedron(apex=(100.0, 50.0, -200.0))
    t, a = np.array([1.0, 2.0, -80.0]), np.array([0.0, 0.6, -0.8])
    m = simulate_measurements(body, t=t, a=a, gamma=np.linspace(-2, 2, 9))
    rows = facet_rows(m, body.artifact)
    pts = predict_points(m.quill, m.gamma, t=t, a=a)
    res = np.einsum("ij,ij->i", body.artifact.normal[rows], pts) - body.artifact.offset[rows]
    np.testing.assert_allclose(res, 0.0, atol=1e-12)


def test_touch_points_are_one_radius_out():
    body = make_polyhedron()
    off = np.array([0.0, 0.0, -100.0])
    touch = simulate_touch_points(body, tip_offset=off, tip_radius=0.5, n_points=9)
    rows = facet_rows(touch, body.artifact)  # type: ignore[arg-type]
    centre = touch.quill + off
    dist = np.einsum("ij,ij->i", body.artifact.normal[rows], centre) - body.artifact.offset[rows]
    np.testing.assert_allclose(dist, 0.5, atol=1e-12)


def test_experiment_is_deterministic_and_noise_free_case_exact():
    a = simulate_experiment(probe="plt-b", seed=4)
    b = simulate_experiment(probe="plt-b", seed=4)
    np.testing.assert_array_equal(a.calibration.t, b.calibration.t)
    exact = simulate_experiment(noise_gamma=0.0, noise_touch=0.0, method="unit")
    np.testing.assert_allclose(exact.calibration.t, exact.t_true, atol=1e-9)
    np.testing.assert_allclose(exact.validation.orthogonal.eps_n_rad, 0.0, atol=1e-9)
    np.testing.assert_allclose(exact.validation.orthogonal.eps_d, 0.0, atol=1e-8)
    assert "units" in exact.to_dict()


def test_tables_summary():
    s = simulate_tables(probe="touch", runs=2)
    assert s.runs == 2 and s.facet.tolist() == [1, 2, 3]
    assert "medians over 2" in s.summary()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: make_polyhedron(facet_angle_deg=95.0), "facet_angle_deg must be below 90"),
        (lambda: make_polyhedron(facet_angle_deg=0.0), "facet_angle_deg must be a positive"),
        (lambda: make_polyhedron(n_facets=2), "n_facets must be an integer >= 3"),
        (lambda: rotation_matrix([0, 0, 0], 10.0), "axis must be a nonzero 3-vector"),
        (lambda: simulate_experiment(probe="plt-c"), "probe='plt-c' is not supported"),
        (lambda: simulate_tables(runs=0), "runs must be a positive integer"),
        (
            lambda: simulate_measurements(
                make_polyhedron(), t=[0, 0, 0], a=[0, 0, -1], gamma=np.zeros((2, 4))
            ),
            r"gamma must have shape \(k,\) or \(3, k\)",
        ),
    ],
)
def test_errors(call, message):
    with pytest.raises(InputError, match=message):
        call()

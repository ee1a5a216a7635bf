"""Unit tests of honed.probe.model: containers, validation, Eq. (2) and the design matrix."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import HonedWarning, InputError
from honed.probe.model import (
    design_matrix,
    facet_rows,
    make_artifact,
    make_measurements,
    predict_points,
)


def _artifact():
    return make_artifact([3, 1, 2], np.eye(3), [3.0, 1.0, 2.0])


def test_design_matrix_residual_is_eq4():
    rng = np.random.default_rng(1)
    normals = rng.normal(size=(3, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    art = make_artifact([7, 8, 9], normals, [1.0, -2.0, 3.0])
    facet = np.array([7, 8, 9, 9])
    quill = rng.normal(size=(4, 3))
    gamma = rng.normal(size=4)
    m = make_measurements(facet, quill, gamma)
    t = np.array([0.1, 0.2, 0.3])
    a = np.array([0.0, 0.6, -0.8])
    A, b = design_matrix(m, art)
    h = np.concatenate([a, t])
    rows = facet_rows(m, art)
    points = predict_points(quill, gamma, t=t, a=a)
    delta = np.einsum("ij,ij->i", normals[rows], points) - art.offset[rows]  # Eq. (3)
    np.testing.assert_allclose(A @ h - b, delta, rtol=0, atol=1e-12)


def test_facet_rows_maps_unsorted_ids():
    art = _artifact()
    m = make_measurements([1, 2, 3], np.zeros((3, 3)), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(art.facet[facet_rows(m, art)], [1, 2, 3])


def test_unknown_facet_is_named():
    m = make_measurements([1, 5], np.zeros((2, 3)), [0.0, 0.0])
    with pytest.raises(InputError, match=r"facet\(s\) 5 that the artifact does not define"):
        design_matrix(m, _artifact())


def test_normal_near_unit_is_renormalized_with_warning():
    normals = np.eye(3) * 1.0005
    with pytest.warns(HonedWarning, match="re-normalized artifact normals"):
        art = make_artifact([1, 2, 3], normals, [1.0005, 2.001, 3.0015])
    np.testing.assert_allclose(np.linalg.norm(art.normal, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(art.offset, [1.0, 2.0, 3.0], rtol=0, atol=1e-12)


def test_normal_far_from_unit_is_an_error():
    with pytest.raises(InputError, match="the normal of facet 2 has length 2"):
        make_artifact([1, 2, 3], np.diag([1.0, 2.0, 1.0]), [0.0, 0.0, 0.0])


def test_duplicate_facet_ids():
    with pytest.raises(InputError, match="facet id 1 appears 2 times"):
        make_artifact([1, 1, 2], np.eye(3), [0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"facet": [1, 2], "quill": np.zeros((2, 2)), "gamma": [0, 0]}, r"\(n, 3\) array"),
        ({"facet": [1], "quill": np.zeros((2, 3)), "gamma": [0, 0]}, "one entry per reading"),
        ({"facet": [1.5], "quill": np.zeros((1, 3)), "gamma": [0]}, "whole-number facet ids"),
        ({"facet": [1], "quill": [[0, 0, np.nan]], "gamma": [0]}, "quill has 1 non-finite"),
        ({"facet": [], "quill": np.zeros((0, 3)), "gamma": []}, "measurements are empty"),
    ],
)
def test_make_measurements_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        make_measurements(**kwargs)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([1, 2], np.eye(3), [0, 0, 0]), "one entry per facet"),
        (([1, 2, 3], np.eye(3)[:, :2], [0, 0, 0]), r"\(m, 3\) array"),
        (([], np.zeros((0, 3)), []), "no facets"),
        (([1, 2, 3], np.eye(3), [0, np.inf, 0]), "offset has 1 non-finite"),
    ],
)
def test_make_artifact_errors(args, message):
    with pytest.raises(InputError, match=message):
        make_artifact(*args)


def test_artifact_covariance_shape_checked():
    with pytest.raises(InputError, match=r"covariance must have shape \(3, 4, 4\)"):
        make_artifact([1, 2, 3], np.eye(3), [0, 0, 0], covariance=np.zeros((3, 3, 3)))

"""Unit tests of honed.probe.localize: tip-radius compensation, orientation, covariance."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.probe.localize import localize_artifact, make_touch_points
from honed.probe.simulate import make_polyhedron, rotation_matrix, simulate_touch_points
from tests.tolerances import PROBE_EXACT_PLANE

OFFSET = np.array([1.5, -2.0, -120.0])


def _body():
    return make_polyhedron(
        apex=(250.0, 180.0, -320.0), rotation=rotation_matrix([1.0, 1.0, 0.0], 20.0)
    )


@pytest.mark.parametrize("radius", [0.0, 0.5, 2.0])
def test_exact_planes_recovered(radius):
    body = _body()
    touch = simulate_touch_points(body, tip_offset=OFFSET, tip_radius=radius)
    loc = localize_artifact(touch, tip_radius=radius, tip_offset=OFFSET)
    np.testing.assert_allclose(loc.artifact.normal, body.artifact.normal, atol=PROBE_EXACT_PLANE)
    np.testing.assert_allclose(loc.artifact.offset, body.artifact.offset, atol=PROBE_EXACT_PLANE)
    assert loc.artifact.covariance is not None
    assert loc.artifact.covariance.shape == (3, 4, 4)
    assert all(f.residual_range < 1e-9 for f in loc.facets)


def test_radius_compensated_along_the_normal():
    # Ignoring the tip radius moves every plane out by exactly r_T.
    body = _body()
    touch = simulate_touch_points(body, tip_offset=OFFSET, tip_radius=0.5)
    wrong = localize_artifact(touch, tip_radius=0.0, tip_offset=OFFSET)
    np.testing.assert_allclose(wrong.artifact.offset - body.artifact.offset, 0.5, atol=1e-9)


# Many clean localizations at a 1 % family-wise false-alarm rate: a few flag a point.
@pytest.mark.filterwarnings("ignore:.*look like outliers:honed.errors.HonedWarning")
def test_covariance_matches_scatter():
    body = _body()
    sd = 0.53e-3
    d = []
    stderr = []
    for seed in range(200):
        touch = simulate_touch_points(body, tip_offset=OFFSET, tip_radius=0.5, noise=sd, rng=seed)
        loc = localize_artifact(touch, tip_radius=0.5, tip_offset=OFFSET)
        d.append(loc.artifact.offset - body.artifact.offset)
        stderr.append(np.sqrt(loc.artifact.covariance[:, 3, 3]))
    ratio = np.std(d, axis=0) / np.mean(stderr, axis=0)
    np.testing.assert_allclose(ratio, 1.0, atol=0.2)


def test_normal_hint_orients_a_single_facet():
    pts = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0.0]])
    touch = make_touch_points([4] * 4, pts - [0, 0, 0.5])  # tip centres below z = 0
    loc = localize_artifact(
        touch, tip_radius=0.5, tip_offset=[0, 0, 0], normal_hints={4: [0, 0, -1]}
    )
    np.testing.assert_allclose(loc.artifact.normal[0], [0, 0, -1.0], atol=1e-12)
    np.testing.assert_allclose(loc.artifact.offset, [0.0], atol=1e-12)


def test_single_facet_without_hint():
    touch = make_touch_points([1] * 4, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    with pytest.raises(DegenerateError, match="cannot tell the outward side of facet 1"):
        localize_artifact(touch, tip_radius=0.5, tip_offset=[0, 0, 0])


def test_too_few_points_on_a_facet():
    body = _body()
    touch = simulate_touch_points(body, tip_offset=OFFSET, tip_radius=0.5, n_points=4)
    keep = ~((touch.facet == 2) & (np.arange(touch.facet.shape[0]) % 4 > 1))
    short = make_touch_points(touch.facet[keep], touch.quill[keep])
    with pytest.raises(DegenerateError, match="facet 2 has 2 touch point"):
        localize_artifact(short, tip_radius=0.5, tip_offset=OFFSET)


def test_collinear_facet_points():
    q = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 5], [1, 0, 5], [0, 1, 5.0]])
    touch = make_touch_points([1, 1, 1, 2, 2, 2], q)
    with pytest.raises(DegenerateError, match="facet 1: "):
        localize_artifact(touch, tip_radius=0.5, tip_offset=[0, 0, 0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tip_radius": -1.0, "tip_offset": [0, 0, 0]}, "tip_radius must be a finite number >= 0"),
        ({"tip_radius": "x", "tip_offset": [0, 0, 0]}, "tip_radius must be a number"),
        ({"tip_radius": 0.5, "tip_offset": [0, 0]}, "tip_offset must have 3 components"),
    ],
)
def test_bad_arguments(kwargs, message):
    touch = simulate_touch_points(_body(), tip_offset=OFFSET, tip_radius=0.5)
    with pytest.raises(InputError, match=message):
        localize_artifact(touch, **kwargs)


def test_make_touch_points_errors():
    with pytest.raises(InputError, match=r"\(n, 3\) array"):
        make_touch_points([1], [[0, 0]])
    with pytest.raises(InputError, match="one entry per touch point"):
        make_touch_points([1, 2], [[0, 0, 0]])
    with pytest.raises(InputError, match="touch points are empty"):
        make_touch_points([], np.zeros((0, 3)))


def test_summary_and_dict():
    touch = simulate_touch_points(_body(), tip_offset=OFFSET, tip_radius=0.5, noise=1e-3, rng=1)
    loc = localize_artifact(touch, tip_radius=0.5, tip_offset=OFFSET)
    assert "tip radius 0.5 mm" in loc.summary()
    d = loc.to_dict()
    assert d["units"]["offset"] == "mm"
    assert len(d["facets"]) == 3

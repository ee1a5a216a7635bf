"""Unit tests for honed.edge.profile: Profile / Surface construction and edge cross-sections."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from honed.edge.profile import extract_edge_profiles, make_profile, make_surface
from honed.edge.radius import measure_edge_radius
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import HonedWarning, InputError


def test_make_profile_converts_mm_and_keeps_dropouts() -> None:
    p = make_profile([0.0, 0.001, 0.002], [0.0, np.nan, 0.001], units="mm", source="s")
    np.testing.assert_allclose(p.x, [0.0, 1.0, 2.0], rtol=0, atol=1e-12)
    assert p.n_valid == 2 and p.n_points == 3 and p.source == "s"
    assert p.to_dict()["units"] == {"x": "um", "z": "um"}


def test_decreasing_profile_is_reversed() -> None:
    p = make_profile([2.0, 1.0, 0.0], [5.0, 6.0, 7.0])
    np.testing.assert_array_equal(p.x, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(p.z, [7.0, 6.0, 5.0])


@pytest.mark.parametrize(
    ("x", "z", "match"),
    [
        ([], [], "is empty"),
        ([0.0, 1.0], [0.0], "different lengths"),
        ([0.0, 1.0], [np.inf, 0.0], "infinite at point 0"),
        ([0.0, 1.0], [np.nan, np.nan], "no valid heights"),
        ([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 2.0, 3.0], "duplicated value 1 µm"),
        ([0.0, 2.0, 1.0, 3.0], [0.0, 1.0, 2.0, 3.0], "not sorted"),
        ([0.0, np.nan], [0.0, 1.0], "profile x has 1 non-finite"),
    ],
)
def test_make_profile_errors(x: list[float], z: list[float], match: str) -> None:
    with pytest.raises(InputError, match=match):
        make_profile(x, z)


def test_make_profile_rejects_unknown_units() -> None:
    with pytest.raises(InputError, match="units='in' is not supported"):
        make_profile([0.0, 1.0], [0.0, 1.0], units="in")


@pytest.mark.parametrize(
    ("heights", "match"),
    [
        (np.zeros((0, 3)), "is empty"),
        (np.full((2, 2), np.nan), "no valid heights"),
        (np.array([[0.0, np.inf]]), "infinite"),
    ],
)
def test_make_surface_errors(heights: np.ndarray, match: str) -> None:
    with pytest.raises(InputError, match=match):
        make_surface(heights, dx=1.0, dy=1.0)


def test_make_surface_rejects_bad_spacing() -> None:
    with pytest.raises(InputError, match="dx must be a positive finite number"):
        make_surface(np.zeros((2, 2)), dx=0.0, dy=1.0)


def _areal_edge(angle_deg: float, radius: float) -> tuple[object, float]:
    """An extruded synthetic edge whose line runs at ``angle_deg`` to the y axis."""
    prof, truth = synthesize_edge_profile(radius_um=radius, wedge_angle_deg=80.0, rng=0)
    step = 1.0
    xs = np.arange(-120.0, 120.0 + step, step)
    ys = np.arange(-100.0, 100.0 + step, step)
    xx, yy = np.meshgrid(xs, ys)
    a = np.radians(angle_deg)
    # Distance across the edge line (direction (sin a, cos a)) is the profile coordinate.
    across = xx * np.cos(a) - yy * np.sin(a)
    heights = np.interp(across, prof.x, prof.z, left=np.nan, right=np.nan)
    surf = make_surface(heights, dx=step, dy=step, x0=xs[0], y0=ys[0], source="areal")
    return surf, truth.radius_um


@pytest.mark.parametrize("angle", [0.0, 12.0, -20.0])
def test_extracted_cross_sections_give_the_true_radius(angle: float) -> None:
    surf, radius = _areal_edge(angle, 30.0)
    cuts = extract_edge_profiles(surf, positions_um=[-40.0, 0.0, 40.0], half_length_um=80.0)
    assert len(cuts) == 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        radii = [measure_edge_radius(c).radius_um for c in cuts]
    # Bilinear interpolation of a 1 µm grid: the chord error on a 30 µm arc is ~ step²/(8 r).
    np.testing.assert_allclose(radii, radius, rtol=5e-3)


def test_extract_with_given_edge_line() -> None:
    surf, radius = _areal_edge(0.0, 30.0)
    cut = extract_edge_profiles(
        surf,
        positions_um=[0.0],
        half_length_um=80.0,
        edge_point_um=[0.0, 0.0],
        edge_direction=[0.0, 1.0],
    )[0]
    assert abs(cut.x[np.nanargmax(cut.z)]) <= 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"positions_um": []}, "non-empty list"),
        ({"positions_um": [0.0], "edge_direction": [0.0, 0.0]}, "non-zero 2-vector"),
        ({"positions_um": [0.0], "edge_direction": [0.0, 1.0]}, "give edge_point_um"),
        ({"positions_um": [0.0], "half_length_um": -1.0}, "half_length_um must be"),
    ],
)
def test_extract_errors(kwargs: dict[str, object], match: str) -> None:
    surf, _ = _areal_edge(0.0, 30.0)
    with pytest.raises(InputError, match=match):
        extract_edge_profiles(surf, **kwargs)  # type: ignore[arg-type]

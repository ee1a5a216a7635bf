"""Unit tests for honed.edge.synthetic: the generator's truth, its errors, the accuracy guard."""

from __future__ import annotations

import math

import numpy as np
import pytest

from honed.edge.synthetic import (
    edge_model_curve,
    simulate_accuracy,
    synthesize_edge_profile,
    synthesize_notched_profile,
)
from honed.errors import InputError
from tests.tolerances import EDGE_RADIUS_BIAS_PCT, EDGE_STDERR_RATIO_RANGE


@pytest.mark.parametrize("beta", [60.0, 90.0, 120.0])
def test_k1_bezier_is_exactly_the_circle(beta: float) -> None:
    r = 10.0
    s = r / math.tan(math.radians(beta) / 2)
    curve = edge_model_curve(
        wedge_angle_deg=beta, s_gamma_um=s, s_alpha_um=s, flank_length_um=50.0, n_hone=41
    )
    centre = np.array([0.0, -r / math.sin(math.radians(beta) / 2)])
    np.testing.assert_allclose(np.hypot(*(curve[1:-1] - centre).T), r, rtol=1e-12)


def test_asymmetric_conic_is_tangent_to_both_faces() -> None:
    curve = edge_model_curve(
        wedge_angle_deg=80.0, s_gamma_um=30.0, s_alpha_um=15.0, flank_length_um=100.0, n_hone=2001
    )
    hone = curve[1:-1]
    half = math.radians(40.0)
    np.testing.assert_allclose(hone[0], 30.0 * np.array([-math.sin(half), -math.cos(half)]))
    np.testing.assert_allclose(hone[-1], 15.0 * np.array([math.sin(half), -math.cos(half)]))
    # Tangent continuity: the first hone segment is along the rake face.
    d = hone[1] - hone[0]
    # (the chord of the first of 2000 segments turns by half its angle, ~1e-4 rad)
    assert abs(d[0] * math.cos(half) - d[1] * math.sin(half)) < 1e-3 * np.hypot(*d)


def test_truth_fields() -> None:
    prof, truth = synthesize_edge_profile(
        radius_um=20.0,
        wedge_angle_deg=90.0,
        k_factor=2.0,
        tilt_deg=5.0,
        offset_um=(3.0, 4.0),
        noise_um=0.1,
        spike_fraction=0.02,
        rng=0,
    )
    assert truth.k_factor == 2.0
    np.testing.assert_allclose(truth.s_gamma_um / truth.s_alpha_um, 2.0, rtol=1e-12)
    np.testing.assert_allclose(truth.s_bar_um, 20.0, rtol=1e-12)  # cot(45°) = 1
    assert truth.n_spikes == 10 and truth.bisector_deg == 95.0
    assert prof.n_points == 501 and truth.to_dict()["units"]["length"] == "um"


def test_circular_delta_r() -> None:
    _, truth = synthesize_edge_profile(radius_um=50.0, wedge_angle_deg=60.0)
    np.testing.assert_allclose(
        truth.delta_r_um, 50.0 / math.sin(math.radians(30)) - 50.0, rtol=1e-6
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius_um": -1.0}, r"radius_um must be a finite radius ≥ 0 µm \(0: a sharp wedge\)"),
        ({"radius_um": float("nan")}, "radius_um must be a finite radius"),
        ({"radius_um": 10.0, "wedge_angle_deg": 5.0}, "between 10 and 170"),
        ({"radius_um": 10.0, "wedge_angle_deg": 90.0, "tilt_deg": 50.0}, "hides a face"),
        ({"radius_um": 10.0, "noise_um": -0.1}, "zero or positive"),
        ({"radius_um": 10.0, "spike_fraction": 0.7}, "spike_fraction must be in"),
        ({"radius_um": 10.0, "sampling": "grid"}, "sampling='grid' is not supported"),
    ],
)
def test_generator_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InputError, match=match):
        synthesize_edge_profile(**kwargs)  # type: ignore[arg-type]


def test_accuracy_guard() -> None:
    """Would fail if the global fit's bias or stderr coverage drifted out of the targets."""
    rows = simulate_accuracy(
        radii_um=[10.0, 80.0],
        wedge_angles_deg=[70.0],
        noises_um=[0.25],
        n_trials=80,
        methods=["global", "kasa"],
        rng=3,
    )
    ours = [r for r in rows if r.method == "global"]
    assert len(ours) == 2
    lo, hi = EDGE_STDERR_RATIO_RANGE
    for row in ours:
        assert row.n_failed == 0
        assert abs(row.bias_pct) <= EDGE_RADIUS_BIAS_PCT
        assert lo <= row.stderr_ratio <= hi
        assert 0.88 <= row.coverage_95 <= 1.0
    kasa_small = next(r for r in rows if r.method == "kasa" and r.radius_um == 10.0)
    assert kasa_small.bias_pct < -EDGE_RADIUS_BIAS_PCT  # the peer is biased low there


def test_radius_zero_is_a_sharp_wedge() -> None:
    prof, truth = synthesize_edge_profile(radius_um=0.0, wedge_angle_deg=80.0, step_um=0.5)
    assert truth.delta_r_um == 0.0 and truth.radius_um == 0.0
    np.testing.assert_allclose(prof.z, -np.abs(prof.x) / math.tan(math.radians(40.0)), atol=1e-9)


def test_notched_profile_geometry() -> None:
    """Faces z = -|x| cot(β/2) meeting a notch circle of radius R centred R - depth above the
    apex; at β = 90° the corners solve (R - d + x)² + x² = R²."""
    big_r, depth = 20.0, 10.0
    prof, truth = synthesize_notched_profile(
        notch_radius_um=big_r, notch_depth_um=depth, step_um=0.01, length_um=60.0
    )
    assert truth.radius_um == -big_r and truth.delta_r_um == -depth
    assert math.isnan(truth.k_factor)
    # β = 90°: corner at x with (R - d + x)² + x² = R², here x² + 10 x - 150 = 0.
    corner = (-10.0 + math.sqrt(100.0 + 600.0)) / 2.0
    np.testing.assert_allclose(prof.z.max(), -corner, atol=0.01)  # the 0.01 µm sampling step
    np.testing.assert_allclose(prof.z[np.argmin(np.abs(prof.x))], -depth, atol=1e-6)
    inside = np.abs(prof.x) < corner - 0.5
    circle = (big_r - depth) - np.sqrt(big_r**2 - prof.x[inside] ** 2)
    np.testing.assert_allclose(prof.z[inside], circle, atol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"notch_radius_um": -1.0}, "notch_radius_um"),
        ({"notch_radius_um": 10.0, "notch_depth_um": 12.0}, "between 0 and the notch radius"),
        ({"notch_radius_um": 10.0, "wedge_angle_deg": 175.0}, "between 10 and 170"),
        ({"notch_radius_um": 10.0, "tilt_deg": 60.0}, "hides a face"),
        ({"notch_radius_um": 10.0, "noise_um": -1.0}, "zero or positive"),
    ],
)
def test_notched_generator_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InputError, match=match):
        synthesize_notched_profile(**kwargs)  # type: ignore[arg-type]

"""Unit tests for honed.edge.radius: known answers by construction and every error path."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from honed.edge.profile import Profile, make_profile
from honed.edge.radius import measure_edge_radii, measure_edge_radius, segment_hone
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import DegenerateError, HonedWarning, InputError
from tests.tolerances import EDGE_FORM_FACTOR_RTOL, EDGE_RADIUS_EXACT_RTOL

DESIGN_KEYS = {
    "radius_um",
    "radius_stderr_um",
    "wedge_angle_deg",
    "delta_r_um",
    "s_gamma_um",
    "s_alpha_um",
    "k_factor",
    "fit_rms_um",
    "n_points",
    "converged",
    "warnings",
    "units",
}


def _quiet(func, *args, **kwargs):  # type: ignore[no-untyped-def]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        return func(*args, **kwargs)


@pytest.mark.parametrize(
    ("radius", "beta", "tilt", "offset"),
    [(5.0, 60.0, 0.0, (0.0, 0.0)), (40.0, 75.0, 8.0, (120.0, -30.0)), (150.0, 90.0, -20.0, (0, 5))],
)
def test_noise_free_profile_is_recovered_exactly(
    radius: float, beta: float, tilt: float, offset: tuple[float, float]
) -> None:
    prof, truth = synthesize_edge_profile(
        radius_um=radius, wedge_angle_deg=beta, tilt_deg=tilt, offset_um=offset
    )
    est = measure_edge_radius(prof)
    assert est.converged
    np.testing.assert_allclose(est.radius_um, radius, rtol=EDGE_RADIUS_EXACT_RTOL)
    np.testing.assert_allclose(est.wedge_angle_deg, beta, rtol=EDGE_RADIUS_EXACT_RTOL)
    np.testing.assert_allclose(est.bisector_deg, 90.0 + tilt, atol=1e-3)
    np.testing.assert_allclose(est.center_um, truth.center_um, atol=1e-4 * radius)
    np.testing.assert_allclose(est.apex_um, truth.apex_um, atol=1e-4 * radius)
    np.testing.assert_allclose(est.delta_r_um, truth.delta_r_um, rtol=1e-4)
    np.testing.assert_allclose(est.k_factor, 1.0, rtol=1e-3)
    np.testing.assert_allclose(est.s_gamma_um, truth.s_gamma_um, rtol=1e-3)
    assert est.fit_rms_um < 1e-4 * radius


def test_orthogonal_residuals_for_contours() -> None:
    prof, truth = synthesize_edge_profile(
        radius_um=50.0, wedge_angle_deg=70.0, noise_um=0.05, sampling="contour", rng=3
    )
    est = measure_edge_radius(prof, residual="orthogonal")
    assert est.residual == "orthogonal" and est.converged
    assert abs(est.radius_um - truth.radius_um) < 4 * est.radius_stderr_um


@pytest.mark.parametrize("k", [0.6, 1.5, 2.0])
def test_asymmetric_hone_form_factors(k: float) -> None:
    prof, truth = synthesize_edge_profile(radius_um=60.0, wedge_angle_deg=80.0, k_factor=k)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", HonedWarning)
        est = measure_edge_radius(prof)
    # (the circle stage also warns that it rejected the part of the hone a circle misses)
    assert any("asymmetric hone" in str(w.message) for w in caught)
    np.testing.assert_allclose(est.k_factor, k, rtol=EDGE_FORM_FACTOR_RTOL)
    np.testing.assert_allclose(est.s_gamma_um, truth.s_gamma_um, rtol=EDGE_FORM_FACTOR_RTOL)
    np.testing.assert_allclose(est.s_alpha_um, truth.s_alpha_um, rtol=EDGE_FORM_FACTOR_RTOL)
    np.testing.assert_allclose(est.delta_r_um, truth.delta_r_um, rtol=EDGE_FORM_FACTOR_RTOL)
    assert "best-fitting circular arc" in " ".join(est.warnings)


def test_rake_side_swaps_the_form_factors() -> None:
    prof, _ = synthesize_edge_profile(radius_um=60.0, wedge_angle_deg=80.0, k_factor=1.5)
    left = _quiet(measure_edge_radius, prof)
    right = _quiet(measure_edge_radius, prof, rake_side="right")
    np.testing.assert_allclose(right.s_gamma_um, left.s_alpha_um, rtol=1e-12)
    np.testing.assert_allclose(right.k_factor, 1.0 / left.k_factor, rtol=1e-12)


def test_spikes_get_zero_weight_and_do_not_bias() -> None:
    prof, _ = synthesize_edge_profile(
        radius_um=30.0, noise_um=0.05, spike_fraction=0.05, spike_um=5.0, rng=11
    )
    est = measure_edge_radius(prof)
    assert est.n_outliers >= 0.04 * prof.n_points
    assert abs(est.radius_um - 30.0) < 4 * est.radius_stderr_um


def test_dropouts_on_steep_slopes_are_tolerated_and_reported() -> None:
    prof, truth = synthesize_edge_profile(
        radius_um=30.0,
        wedge_angle_deg=60.0,
        noise_um=0.05,
        dropout_slope_deg=50.0,
        dropout_probability=0.8,
        rng=2,
    )
    assert truth.n_dropouts > 0.2 * prof.n_points
    with pytest.warns(HonedWarning, match="dropouts; slopes this steep"):
        est = measure_edge_radius(prof)
    assert est.n_dropouts == truth.n_dropouts
    assert abs(est.radius_um - 30.0) < 4 * est.radius_stderr_um


def test_short_arc_warns() -> None:
    prof, _ = synthesize_edge_profile(radius_um=40.0, wedge_angle_deg=130.0, noise_um=0.01, rng=1)
    with pytest.warns(HonedWarning, match="spans only 50.0°"):
        measure_edge_radius(prof)


def test_batch_equals_single_and_keeps_order() -> None:
    profs = [
        synthesize_edge_profile(radius_um=r, noise_um=0.05, rng=i)[0]
        for i, r in enumerate([15.0, 45.0, 90.0])
    ]
    batch = measure_edge_radii(profs, chunk_size=2)
    single = [measure_edge_radius(p) for p in profs]
    for a, b in zip(batch, single, strict=True):
        np.testing.assert_allclose(a.radius_um, b.radius_um, rtol=1e-9)


def test_batch_of_different_lengths() -> None:
    a, _ = synthesize_edge_profile(radius_um=20.0, noise_um=0.02, rng=1)
    b, _ = synthesize_edge_profile(radius_um=20.0, noise_um=0.02, step_um=0.05, rng=2)
    ra, rb = measure_edge_radii([a, b])
    assert ra.n_points != rb.n_points
    assert abs(ra.radius_um - 20.0) < 0.1 and abs(rb.radius_um - 20.0) < 0.1


def test_segmented_method() -> None:
    prof, _ = synthesize_edge_profile(radius_um=50.0, wedge_angle_deg=80.0, noise_um=0.02, rng=4)
    est = measure_edge_radius(prof, method="segmented")
    assert est.method == "segmented"
    np.testing.assert_allclose(est.radius_um, 50.0, rtol=0.01)
    np.testing.assert_allclose(est.wedge_angle_deg, 80.0, atol=0.05)
    assert "separation points" in est.form_factor_method
    seg = segment_hone(prof)
    assert 10 < seg.hone_mask.sum() < prof.n_points / 2


def test_result_json_has_design_keys_and_summary() -> None:
    prof, _ = synthesize_edge_profile(radius_um=25.0, noise_um=0.05, rng=5)
    est = measure_edge_radius(prof)
    data = est.to_dict()
    assert DESIGN_KEYS <= set(data)
    assert "residuals" not in data
    json.dumps(data, allow_nan=False)
    assert "r = 24.9" in est.summary() or "r = 25.0" in est.summary()
    curve = est.model_curve()
    assert curve.shape[1] == 2
    # The model curve passes through both tangent points and stays at distance r on the arc.
    arc = curve[1:-1]
    np.testing.assert_allclose(np.hypot(*(arc - est.center_um).T), est.radius_um, rtol=1e-9)


def test_reported_stderr_is_honest_on_one_condition() -> None:
    """Many small fits: the spread of r̂ matches the mean reported stderr within 25 %."""
    profs = [
        synthesize_edge_profile(
            radius_um=20.0, wedge_angle_deg=75.0, noise_um=0.1, spike_fraction=0.02, rng=100 + i
        )[0]
        for i in range(120)
    ]
    fits = _quiet(measure_edge_radii, profs)
    r = np.array([f.radius_um for f in fits])
    se = np.array([f.radius_stderr_um for f in fits])
    assert abs(r.mean() - 20.0) < 0.01 * 20.0
    assert 0.75 < se.mean() / r.std(ddof=1) < 1.25


# ---- bad input ----------------------------------------------------------------------------


def test_too_short_profile() -> None:
    prof = make_profile(np.arange(8.0), -np.abs(np.arange(8.0) - 4))
    with pytest.raises(InputError, match="too short for a radius fit: 8 valid point"):
        measure_edge_radius(prof)


def test_empty_and_all_dropout_profiles() -> None:
    with pytest.raises(InputError, match="is empty"):
        measure_edge_radius(Profile(x=np.zeros(0), z=np.zeros(0)))
    with pytest.raises(InputError, match="all 20 points are dropouts"):
        measure_edge_radius(Profile(x=np.arange(20.0), z=np.full(20, np.nan)))


def test_not_a_profile() -> None:
    with pytest.raises(InputError, match="expected a honed.edge.Profile"):
        measure_edge_radius(np.zeros((10, 2)))  # type: ignore[arg-type]


def test_single_line_has_no_edge() -> None:
    x = np.linspace(0.0, 100.0, 200)
    prof = make_profile(x, 0.3 * x + np.random.default_rng(0).normal(0, 0.01, x.size))
    with pytest.raises(DegenerateError, match="no edge is visible"):
        measure_edge_radius(prof)


def test_groove_is_not_an_edge() -> None:
    prof, _ = synthesize_edge_profile(radius_um=30.0)
    groove = make_profile(prof.x, -prof.z)
    with pytest.raises(DegenerateError, match="no edge is visible"):
        measure_edge_radius(groove)


def test_wrong_units_mm_read_as_um() -> None:
    prof, _ = synthesize_edge_profile(radius_um=30.0, noise_um=0.05, rng=0)
    in_mm = make_profile(prof.x / 1000.0, prof.z / 1000.0)  # mm numbers read as µm
    with pytest.raises(InputError, match=r"outside the plausible 0.1-2000 µm range.*units='mm'"):
        measure_edge_radius(in_mm)


def test_wrong_units_nm_read_as_um() -> None:
    prof, _ = synthesize_edge_profile(radius_um=30.0, noise_um=0.05, rng=0)
    in_nm = make_profile(prof.x * 1000.0, prof.z * 1000.0)
    with pytest.raises(InputError, match="probably in nm"):
        measure_edge_radius(in_nm)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "spline"}, "method='spline' is not supported"),
        ({"residual": "radial"}, "residual='radial' is not supported"),
        ({"rake_side": "up"}, "rake_side='up' is not supported"),
    ],
)
def test_bad_options(kwargs: dict[str, str], match: str) -> None:
    prof, _ = synthesize_edge_profile(radius_um=30.0)
    with pytest.raises(InputError, match=match):
        measure_edge_radius(prof, **kwargs)  # type: ignore[arg-type]


def test_batch_reports_the_profile_without_an_edge() -> None:
    good, _ = synthesize_edge_profile(radius_um=30.0)
    x = np.linspace(0.0, 100.0, 100)
    bad = make_profile(x, 0.1 * x, source="flat.csv")
    with pytest.raises(DegenerateError, match="profile flat.csv"):
        measure_edge_radii([good, bad])
    assert math.isfinite(measure_edge_radii([good])[0].radius_um)


def test_spikes_at_the_apex_do_not_collapse_the_radius() -> None:
    """Upward spikes next to the sharp apex once gave a near-zero start radius (regression)."""
    prof, _ = synthesize_edge_profile(radius_um=10.0, wedge_angle_deg=75.0, noise_um=0.25, rng=9)
    z = prof.z.copy()
    top = int(np.argmax(z))
    z[[top - 3, top, top + 3]] += 5.0
    est = _quiet(measure_edge_radius, make_profile(prof.x, z))
    assert est.converged
    assert abs(est.radius_um - 10.0) < 4 * est.radius_stderr_um


def test_false_minimum_regression() -> None:
    """Profile 759 of this stream once converged to r ≈ 0.006 µm (a sharp wedge with the hone
    rejected as outliers); the spike-proof start and the restart rule must recover r."""
    gen = np.random.default_rng(5)
    for _ in range(760):
        prof, _ = synthesize_edge_profile(
            radius_um=10.0,
            wedge_angle_deg=75.0,
            tilt_deg=float(gen.uniform(-5, 5)),
            offset_um=(float(gen.uniform(-1, 1)), float(gen.uniform(-1, 1))),
            noise_um=0.25,
            spike_fraction=0.02,
            rng=gen,
        )
    est = _quiet(measure_edge_radius, prof)
    assert abs(est.radius_um - 10.0) < 4 * est.radius_stderr_um


def test_form_factor_stderr_is_honest() -> None:
    """K of an asymmetric hone: unbiased within 1 % and its stderr within ±25 % of the spread."""
    gen = np.random.default_rng(4)
    sims = [
        synthesize_edge_profile(
            radius_um=50.0,
            wedge_angle_deg=80.0,
            k_factor=1.5,
            noise_um=0.1,
            spike_fraction=0.02,
            rng=gen,
        )[0]
        for _ in range(80)
    ]
    fits = _quiet(measure_edge_radii, sims)
    k = np.array([f.k_factor for f in fits])
    se = np.array([f.k_factor_stderr for f in fits])
    assert abs(k.mean() - 1.5) < 0.01 * 1.5
    assert 0.75 < se.mean() / k.std(ddof=1) < 1.25

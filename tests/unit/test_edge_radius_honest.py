"""No radius where the profile cannot support one (issue 10 item 6), by simulation.

The three cases of the issue -- a sharp wedge with no hone (once r = 9.56 µm), a concave notch
of R = 20 µm (once +20.000 µm), r = 0.1 µm at σz = 0.05 µm (once 0.299 ± 0.011 µm) -- and the
rules behind them (``honed.edge.radius.NO_RADIUS_REASONS``; thresholds justified by
``benchmarks/edge_honesty.py``, recorded in docs/edge-radius.md).
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from honed.edge.profile import Profile, make_profile
from honed.edge.radius import (
    HONE_SNR_MIN,
    N_ARC_MIN,
    NO_RADIUS_REASONS,
    EdgeRadius,
    measure_edge_radii,
    measure_edge_radius,
)
from honed.edge.synthetic import synthesize_edge_profile, synthesize_notched_profile
from honed.errors import HonedWarning


def _quiet(prof: Profile) -> EdgeRadius:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        return measure_edge_radius(prof)


def _warned(prof: Profile) -> tuple[EdgeRadius, str]:
    """The fit and all its warnings as one text (none leaks out of the test)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", HonedWarning)
        est = measure_edge_radius(prof)
    return est, " | ".join(str(w.message) for w in caught if w.category is HonedWarning)


def _no_radius(est: EdgeRadius, reason: str) -> None:
    assert est.reason == reason
    assert reason in NO_RADIUS_REASONS
    assert math.isnan(est.radius_um) and math.isnan(est.radius_stderr_um)
    assert not est.converged
    for name in ("delta_r_um", "s_gamma_um", "s_alpha_um", "k_factor", "arc_span_deg"):
        assert math.isnan(getattr(est, name)), name
    assert np.isnan(est.center_um).all() and np.isnan(est.tangent_points_um).all()
    assert np.isnan(est.covariance[:3]).all() and np.isnan(est.covariance[:, :3]).all()
    assert math.isfinite(est.wedge_angle_deg) and np.isfinite(est.apex_um).all()
    assert est.warnings and est.warnings[0].startswith("no radius:")
    data = est.to_dict()
    text = json.dumps(data, allow_nan=False)  # NaN becomes null
    assert data["radius_um"] is None and data["converged"] is False and data["reason"] == reason
    assert '"radius_um": null' in text
    assert "no radius" in est.summary()
    assert est.model_curve().shape == (3, 2)  # the sharp wedge of the fitted faces


def test_sharp_wedge_has_no_radius() -> None:
    """Issue: a sharp wedge (no hone) reported r = 9.56 µm."""
    prof, truth = synthesize_edge_profile(radius_um=0.0, step_um=0.2, length_um=200.0)
    est, text = _warned(prof)
    assert "no radius: only 0 point(s) of the profile synthetic lie on the hone arc" in text
    _no_radius(est, "no_hone_points")
    assert abs(est.wedge_angle_deg - truth.wedge_angle_deg) < 1e-6
    np.testing.assert_allclose(est.apex_um, truth.apex_um, atol=1e-6)


@pytest.mark.parametrize("noise", [0.01, 0.25, 1.0])
def test_noisy_sharp_wedge_has_no_radius(noise: float) -> None:
    prof, _ = synthesize_edge_profile(
        radius_um=0.0, noise_um=noise, spike_fraction=0.02, step_um=0.02, length_um=40.0, rng=3
    )
    est = _quiet(prof)
    assert est.reason in ("no_hone_points", "unresolved_radius")
    assert math.isnan(est.radius_um)


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_concave_notch_has_no_radius(noise: float) -> None:
    """Issue: a concave notch of r = -20 µm reported +20.000 µm."""
    prof, _ = synthesize_notched_profile(notch_radius_um=20.0, noise_um=noise, rng=4)
    est, text = _warned(prof)
    assert "curves upward where the hone should be (concave or notched edge" in text
    _no_radius(est, "concave_hone")


def test_radius_below_the_noise_is_not_reported() -> None:
    """Issue: r = 0.1 µm at σz = 0.05 µm reported 0.299 ± 0.011 µm."""
    prof, _ = synthesize_edge_profile(radius_um=0.1, noise_um=0.05, rng=1)
    est, text = _warned(prof)
    assert f"lie on the hone arc (at least {N_ARC_MIN} needed)" in text
    _no_radius(est, "no_hone_points")


def test_unresolved_radius_by_signal_to_noise() -> None:
    """A hone with enough points that does not rise above the noise (finely sampled)."""
    prof, _ = synthesize_edge_profile(
        radius_um=0.3, noise_um=1.0, step_um=0.005, length_um=12.0, rng=8
    )
    est, text = _warned(prof)
    assert f"(signal-to-noise {est.hone_snr:.1f}, at least {HONE_SNR_MIN:g} needed)" in text
    assert est.n_arc >= N_ARC_MIN and est.hone_snr < HONE_SNR_MIN
    _no_radius(est, "unresolved_radius")


def test_small_resolved_hone_keeps_its_radius() -> None:
    """r = 1 µm at σz = 0.05 µm with 0.08 µm steps: 17 points on the hone, a radius."""
    prof, _ = synthesize_edge_profile(radius_um=1.0, noise_um=0.05, rng=1)
    est = _quiet(prof)
    assert est.reason is None and est.converged
    assert est.n_arc >= N_ARC_MIN and est.hone_snr >= HONE_SNR_MIN
    assert abs(est.radius_um - 1.0) < 3 * est.radius_stderr_um


def test_a_batch_with_edges_without_radius_goes_on() -> None:
    sharp, _ = synthesize_edge_profile(radius_um=0.0, step_um=0.2, length_um=200.0)
    good = [synthesize_edge_profile(radius_um=30.0, noise_um=0.05, rng=i)[0] for i in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        fits = measure_edge_radii(
            [good[0], sharp, good[1], make_profile(sharp.x, sharp.z), good[2]]
        )
    assert [f.reason for f in fits] == [None, "no_hone_points", None, "no_hone_points", None]
    assert all(abs(f.radius_um - 30.0) < 0.1 for f in fits[::2])


@pytest.mark.slow
def test_no_false_radius_in_a_small_simulation() -> None:
    """Reduced benchmarks/edge_honesty.py: no radius for 30 sharp wedges and 12 deep notches;
    every resolvable hone (r = 10 µm, σz ≤ 0.25 µm) keeps its radius, honestly."""
    gen = np.random.default_rng(11)
    false = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        for _ in range(30):
            step = float(gen.choice([0.02, 0.1, 0.5]))
            prof, _ = synthesize_edge_profile(
                radius_um=0.0,
                wedge_angle_deg=float(gen.choice([60.0, 90.0, 110.0])),
                noise_um=float(gen.choice([0.0, 0.05, 0.25, 1.0])),
                spike_fraction=0.02,
                step_um=step,
                length_um=800 * step,
                tilt_deg=float(gen.uniform(-5, 5)),
                rng=gen,
            )
            false.append(measure_edge_radius(prof).radius_um)
        for _ in range(12):
            prof, _ = synthesize_notched_profile(
                notch_radius_um=float(gen.choice([5.0, 20.0, 50.0])),  # depth R/2
                noise_um=float(gen.choice([0.0, 0.05])),
                step_um=0.1,
                tilt_deg=float(gen.uniform(-5, 5)),
                rng=gen,
            )
            false.append(measure_edge_radius(prof).radius_um)
        hones = [
            synthesize_edge_profile(
                radius_um=10.0,
                noise_um=float(gen.choice([0.01, 0.05, 0.25])),
                spike_fraction=0.02,
                tilt_deg=float(gen.uniform(-5, 5)),
                rng=gen,
            )[0]
            for _ in range(40)
        ]
        fits = measure_edge_radii(hones)
    assert np.isnan(false).all(), f"{np.sum(~np.isnan(false))} false radii"
    assert all(f.reason is None for f in fits)
    z = np.array([abs(f.radius_um - 10.0) / f.radius_stderr_um for f in fits])
    assert np.mean(z <= 1.96) >= 0.85  # 95 % nominal; 40 fits: 85 % is 3 binomial sd below

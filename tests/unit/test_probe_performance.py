"""Unit tests of honed.probe.performance (Table 1: ROR, SDR, ABL)."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.probe.performance import evaluate_angle_block, simulate_angle_block


def test_exact_block():
    x, z = simulate_angle_block(noise=0.0)
    r = evaluate_angle_block(x, z)
    assert r.abl_arcmin == pytest.approx(0.0, abs=1e-9)
    assert r.ror_um == pytest.approx(0.0, abs=1e-9)
    assert r.fitted_angle_arcmin == pytest.approx(5.0, abs=1e-9)
    assert r.n_points == 100


def test_scale_error_gives_abl():
    # A probe reading 1 % long sees a 5.05-arcmin block: ABL = +0.05 arcmin.
    x, z = simulate_angle_block(noise=0.0, scale=1.01)
    r = evaluate_angle_block(x, z)
    assert r.abl_arcmin == pytest.approx(0.05, rel=1e-3)


def test_noise_gives_sdr():
    sdr = [
        evaluate_angle_block(*simulate_angle_block(noise=2.18e-3, rng=s)).sdr_um for s in range(50)
    ]
    assert np.mean(sdr) == pytest.approx(2.18, rel=0.05)


def test_line_fit_residuals_and_range():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    z = np.array([0.0, 0.001, -0.001, 0.0])
    r = evaluate_angle_block(x, z, block_angle_arcmin=0.0)
    assert r.ror_um == pytest.approx(np.ptp(r.residuals) * 1e3)
    assert "ROR" in r.summary()
    assert r.to_dict()["units"]["sdr_um"] == "µm"


def test_errors():
    with pytest.raises(InputError, match="same length; got 3 and 2"):
        evaluate_angle_block([0, 1, 2], [0, 1])
    with pytest.raises(DegenerateError, match="at least 3 points; got 2"):
        evaluate_angle_block([0, 1], [0, 1])
    with pytest.raises(InputError, match="noise must be a finite number >= 0"):
        simulate_angle_block(noise=-1.0)

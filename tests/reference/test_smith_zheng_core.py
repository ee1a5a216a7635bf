"""Smith & Zheng (J. Manuf. Sci. Eng. 122, 2000): Tables 1–4 and the model equations.

The paper's Tables 2–4 come from one physical experiment whose artifact size and position are
not given, so they are reproduced "in kind" by the simulator (issue 3, item 7): the facet-mean
magnitudes of ε_n, ε_d, ε_r must be within a factor PROBE_TABLE_FACTOR of the paper's and PLT_A
must be an order of magnitude worse than PLT_B.  The numbers are tabulated next to the paper's
in docs/reproduction.md, section 1 (``honed probe simulate --probe plt-b --runs 50 --out DIR``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from honed.errors import HonedWarning
from honed.probe.calibrate import calibrate_probe
from honed.probe.performance import evaluate_angle_block, simulate_angle_block
from honed.probe.simulate import (
    PROBE_NOISE,
    TABLE1,
    make_polyhedron,
    simulate_measurements,
    simulate_tables,
)
from tests.tolerances import PROBE_KNOWN_A, PROBE_KNOWN_T_MM, PROBE_TABLE_FACTOR

# Tables 2–4 as printed (facets 1–3).
PAPER_EPS_N_MRAD = {"plt-a": (0.76, 3.21, 1.07), "plt-b": (0.37, 0.34, 0.41)}  # Table 2
PAPER_EPS_D_MM = {"plt-a": (3.328, -0.203, 3.296), "plt-b": (-0.006, -0.013, -0.021)}  # Table 3
PAPER_EPS_R_MM = {  # Table 4
    "plt-a": (0.119, 0.401, 0.133),
    "plt-b": (0.019, 0.010, 0.018),
    "touch": (0.005, 0.006, 0.007),
}


@pytest.fixture(scope="module")
def tables():
    # 60 simulated experiments, each with two localizations and a calibration tested for
    # outliers at a 1 % false-alarm rate: an occasional (false) outlier warning is expected.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "(.*look like outliers)", HonedWarning)
        return {p: simulate_tables(probe=p, runs=30) for p in ("plt-a", "plt-b")}


@pytest.mark.parametrize("probe", ["touch", "plt-a", "plt-b"])
def test_table1_sdr_is_the_simulated_noise(probe):
    # Table 1: SDR 0.53 / 80 / 2.18 µm.  Simulated 100-point scans over 20 mm of a 5-arcmin block
    # with that reading noise give it back (sample scatter of the median over 41 scans < 3 %).
    sdr = [
        evaluate_angle_block(*simulate_angle_block(noise=PROBE_NOISE[probe], rng=s)).sdr_um
        for s in range(41)
    ]
    assert np.median(sdr) == pytest.approx(TABLE1[probe]["sdr_um"], rel=0.05)


@pytest.mark.parametrize("probe", ["plt-a", "plt-b"])
@pytest.mark.parametrize(
    ("attr", "paper", "scale"),
    [
        ("eps_n_rad", PAPER_EPS_N_MRAD, 1e3),
        ("eps_d", PAPER_EPS_D_MM, 1.0),
        ("eps_r", PAPER_EPS_R_MM, 1.0),
    ],
)
def test_tables_2_to_4_in_kind(tables, probe, attr, paper, scale):
    ours = float(np.mean(getattr(tables[probe], attr))) * scale
    theirs = float(np.mean(np.abs(paper[probe])))
    assert theirs / PROBE_TABLE_FACTOR < ours < theirs * PROBE_TABLE_FACTOR


def test_plt_a_an_order_of_magnitude_worse(tables):
    for attr in ("eps_n_rad", "eps_d", "eps_r"):
        ratio = np.mean(getattr(tables["plt-a"], attr)) / np.mean(getattr(tables["plt-b"], attr))
        assert ratio > 10.0, attr


def test_plt_b_orders_of_magnitude(tables):
    # Issue 3, item 7: for PLT_B ε_n of order 1e-4 rad, ε_d and ε_r of order 10 µm.
    b = tables["plt-b"]
    assert np.all((3e-5 < b.eps_n_rad) & (b.eps_n_rad < 1e-3))
    assert np.all((1e-3 < b.eps_d) & (b.eps_d < 0.1))
    assert np.all((1e-3 < b.eps_r) & (b.eps_r < 0.1))


def test_lambda_and_orthogonal_fits_agree_away_from_origin(tables):
    # The artifact is ~500 mm from the CMM origin: Eqs. (21)-(25) and the orthogonal fit agree
    # to well within the scatter.
    b = tables["plt-b"]
    np.testing.assert_allclose(b.eps_n_rad_lambda, b.eps_n_rad, rtol=0.05)
    np.testing.assert_allclose(b.eps_r_lambda, b.eps_r, rtol=0.05)


@pytest.mark.parametrize("method", ["linear", "unit"])
def test_known_answer_eq2_model(method):
    # Eq. (2) data exact by construction on the paper's artifact (three facets, α = 60°).
    body = make_polyhedron(facet_angle_deg=60.0, apex=(-310.0, 420.0, -150.0))
    t = np.array([-12.0, 44.0, -130.0])
    a = np.array([0.1, 0.05, -1.0]) / np.linalg.norm([0.1, 0.05, -1.0])
    m = simulate_measurements(body, t=t, a=a, gamma=np.linspace(-3, 3, 16))
    cal = calibrate_probe(m, body.artifact, method=method)
    np.testing.assert_allclose(cal.t, t, rtol=0, atol=PROBE_KNOWN_T_MM)
    np.testing.assert_allclose(cal.a, a, rtol=0, atol=PROBE_KNOWN_A)

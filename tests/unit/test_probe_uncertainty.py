"""Unit tests of honed.probe.uncertainty: least squares, linear propagation, Monte Carlo."""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import DegenerateError, InputError
from honed.probe.design import artifact_normals, evaluate_design, layout_gamma, minimax_approach
from honed.probe.model import make_artifact, make_measurements
from honed.probe.uncertainty import (
    artifact_covariance_from_sigmas,
    evaluate_uncertainty,
    plan_monte_carlo,
    propagate_uncertainty,
    run_monte_carlo,
    simulate_trials,
    solve_calibration,
    summarize_trials,
)
from tests.tolerances import (
    PROBE_EXACT_MM,
    PROBE_JACOBIAN_RTOL,
    PROBE_MC_STORAGE_MM,
    PROBE_MC_VS_LINEAR_RTOL,
)

T_TRUE = np.array([12.0, -35.0, 160.0])


def experiment(*, k=16, residual_noise=0.0, seed=0, alpha=60.0):
    """Noise-free (or form-error) readings of the corner artifact with t = T_TRUE."""
    rng = np.random.default_rng(seed)
    normals = artifact_normals(alpha)
    a, _ = minimax_approach(normals)
    a = a * 1.001  # a probe reading 0.1 % short
    gamma = np.tile(layout_gamma(k, gamma_min=1.0, gamma_max=5.0), (3, 1))
    offsets = normals @ np.array([250.0, 300.0, -420.0]) + 5.0
    quill, facet = [], []
    for j, n in enumerate(normals):
        e1 = np.cross(n, [0.3, 0.5, 0.7])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        for g in gamma[j]:
            x = n * offsets[j] + e1 * rng.uniform(-8, 8) + e2 * rng.uniform(-8, 8)
            x = x + n * residual_noise * rng.standard_normal()
            quill.append(x - T_TRUE - g * a)
            facet.append(j + 1)
    meas = make_measurements(facet, np.array(quill), gamma.ravel())
    art = make_artifact([1, 2, 3], normals, offsets)
    return meas, art, a


def artifact_cov(art, meas, a):
    h, _, _ = solve_calibration(meas, art)
    return artifact_covariance_from_sigmas(art, sigma_normal=3e-5, sigma_position=2e-4)


# ------------------------------------------------------------------------- least squares


def test_solve_recovers_known_answer_exactly():
    meas, art, a = experiment()
    h, r, _ = solve_calibration(meas, art)
    np.testing.assert_allclose(h[3:], T_TRUE, rtol=0, atol=PROBE_EXACT_MM)
    np.testing.assert_allclose(h[:3], a, rtol=0, atol=PROBE_EXACT_MM)
    np.testing.assert_allclose(r, 0.0, rtol=0, atol=PROBE_EXACT_MM)
    assert np.linalg.norm(h[:3]) == pytest.approx(1.001, abs=1e-12)


def test_solve_rejects_rank_deficient_design():
    art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    meas = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [1.0] * 6)
    with pytest.raises(DegenerateError, match="rank-deficient.*Sec. 6"):
        solve_calibration(meas, art)


# ------------------------------------------------------------------------- linear propagation


def _numerical_jacobian_cov(meas, art, sg, sq, cov_art):
    """Covariance by central finite differences of the estimator, input by input."""
    h0, _, _ = solve_calibration(meas, art)

    def solve(gamma, quill, normal, offset):
        m2 = make_measurements(meas.facet, quill, gamma)
        a2 = make_artifact(art.facet, normal, offset)
        return solve_calibration(m2, a2)[0]

    cov = np.zeros((6, 6))
    step = 1e-4
    for i in range(meas.n_points):
        dg = np.zeros(meas.n_points)
        dg[i] = step
        j = (solve(meas.gamma + dg, meas.quill, art.normal, art.offset) - h0) / step
        cov += sg**2 * np.outer(j, j)
        for c in range(3):
            dq = np.zeros_like(meas.quill)
            dq[i, c] = step
            j = (solve(meas.gamma, meas.quill + dq, art.normal, art.offset) - h0) / step
            cov += sq**2 * np.outer(j, j)
    for f in range(art.n_facets):
        jac = np.zeros((6, 4))
        for c in range(4):
            n2, d2 = art.normal.copy(), art.offset.copy()
            if c < 3:
                n2[f, c] += step
            else:
                d2[f] += step
            # keep |n| = 1 out of the picture: re-normalization is second order here
            jac[:, c] = (
                solve_calibration(meas, make_artifact_raw(art.facet, n2, d2))[0] - h0
            ) / step
        cov += jac @ cov_art[f] @ jac.T
    return cov


def make_artifact_raw(facet, normal, offset):
    from honed.probe.model import Artifact

    return Artifact(facet=np.asarray(facet), normal=normal, offset=offset)


def test_linear_propagation_matches_finite_difference_jacobian():
    # form errors make the residual term of the Jacobian matter
    meas, art, a = experiment(k=5, residual_noise=0.01, seed=3)
    cov_art = artifact_cov(art, meas, a)
    lin = propagate_uncertainty(
        meas, art, sigma_gamma=0.002, sigma_quill=0.001, artifact_covariance=cov_art
    )
    ref = _numerical_jacobian_cov(meas, art, 0.002, 0.001, cov_art)
    np.testing.assert_allclose(lin.covariance, ref, rtol=PROBE_JACOBIAN_RTOL, atol=1e-14)


def test_linear_contributions_add_up_and_quill_term_is_sigma2_ginv():
    meas, art, a = experiment()
    cov_art = artifact_cov(art, meas, a)
    lin = propagate_uncertainty(
        meas, art, sigma_gamma=0.002, sigma_quill=0.001, artifact_covariance=cov_art
    )
    total = sum(lin.contributions.values())
    np.testing.assert_allclose(lin.covariance, total, rtol=1e-12, atol=0)
    _, _, ginv = solve_calibration(meas, art)
    np.testing.assert_allclose(lin.contributions["quill"], 1e-6 * ginv, rtol=1e-12)
    assert lin.scale == pytest.approx(1.001, abs=1e-12)


def test_artifact_covariance_used_from_artifact_object():
    meas, art, a = experiment()
    cov_art = artifact_cov(art, meas, a)
    art2 = make_artifact(art.facet, art.normal, art.offset, covariance=cov_art)
    lin1 = propagate_uncertainty(meas, art, sigma_gamma=0.0, artifact_covariance=cov_art)
    lin2 = propagate_uncertainty(meas, art2, sigma_gamma=0.0)
    np.testing.assert_allclose(lin1.covariance, lin2.covariance, rtol=1e-12)
    assert np.all(np.diag(lin2.covariance) > 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sigma_gamma": -1.0}, r"sigma_gamma must be a finite number ≥ 0 \[mm\]"),
        ({"sigma_gamma": "x"}, r"sigma_gamma must be a number \[mm\]"),
        ({"sigma_gamma": 0.0, "sigma_quill": np.nan}, r"sigma_quill must be a finite"),
        (
            {"sigma_gamma": 0.0, "artifact_covariance": np.zeros((2, 4, 4))},
            r"artifact_covariance must have shape \(3, 4, 4\)",
        ),
        (
            {"sigma_gamma": 0.0, "artifact_covariance": -np.ones((3, 4, 4))},
            r"artifact_covariance of facet 1 is not positive semi-definite",
        ),
    ],
)
def test_propagate_rejects_bad_inputs(kwargs, match):
    meas, art, _ = experiment(k=3)
    with pytest.raises(InputError, match=match):
        propagate_uncertainty(meas, art, **kwargs)


def test_covariance_from_sigmas_errors():
    _, art, _ = experiment(k=3)
    with pytest.raises(InputError, match=r"sigma_normal must be a finite number ≥ 0 \[rad\]"):
        artifact_covariance_from_sigmas(art, sigma_normal=-1, sigma_position=0)
    with pytest.raises(InputError, match=r"centers must have shape \(3, 3\)"):
        artifact_covariance_from_sigmas(
            art, sigma_normal=0, sigma_position=0, centers=np.zeros((2, 3))
        )


def test_covariance_from_sigmas_moves_d_with_tilt_about_centre():
    art = make_artifact([1], [[0.0, 0.0, 1.0]], [5.0])
    c = np.array([[10.0, 0.0, 5.0]])
    cov = artifact_covariance_from_sigmas(art, sigma_normal=1e-3, sigma_position=0.0, centers=c)
    # δd = δn·c: a tilt about the centre leaves the plane's height at c unchanged
    grad = np.array([c[0, 0], c[0, 1], c[0, 2], -1.0])  # δ(n·c − d)
    assert grad @ cov[0] @ grad == pytest.approx(0.0, abs=1e-18)
    assert cov[0, 3, 3] == pytest.approx(1e-6 * 100.0)


# ------------------------------------------------------------------------- Monte Carlo


def test_monte_carlo_reduced_matches_linear_on_well_conditioned_case():
    meas, art, a = experiment()
    cov_art = artifact_cov(art, meas, a)
    kw = {"sigma_gamma": 0.002, "sigma_quill": 0.001, "artifact_covariance": cov_art}
    lin = propagate_uncertainty(meas, art, **kw)
    mc = run_monte_carlo(plan_monte_carlo(meas, art, **kw), trials=40_000, rng=5)
    u = np.sqrt(np.diag(lin.covariance))
    np.testing.assert_allclose(mc.stderr, u, rtol=PROBE_MC_VS_LINEAR_RTOL)
    h = np.concatenate([lin.a, lin.t])
    assert np.all(np.abs(mc.mean - h) < 4 * u / np.sqrt(mc.trials))
    # 95 % interval ≈ ± 1.96 u for a near-Gaussian output
    np.testing.assert_allclose(mc.interval_high - mc.interval_low, 2 * 1.96 * u, rtol=0.05)
    corr_mc = mc.covariance / np.outer(mc.stderr, mc.stderr)
    corr_lin = lin.covariance / np.outer(u, u)
    np.testing.assert_allclose(corr_mc, corr_lin, atol=0.03)


def test_reduced_and_direct_agree_in_distribution_even_when_nonlinear():
    # large γ noise relative to the γ range: errors-in-variables bias in a
    meas, art, a = experiment(k=6, residual_noise=0.005, seed=2)
    kw = {"sigma_gamma": 0.3, "sigma_quill": 0.05}
    red = run_monte_carlo(plan_monte_carlo(meas, art, **kw), trials=30_000, rng=1)
    plan_d = plan_monte_carlo(meas, art, method="direct", **kw)
    dire = run_monte_carlo(plan_d, trials=30_000, rng=2, chunk_size=5000)
    se = np.sqrt(red.stderr**2 + dire.stderr**2) / np.sqrt(30_000)
    assert np.all(np.abs(red.mean - dire.mean) < 5 * se)
    np.testing.assert_allclose(red.stderr, dire.stderr, rtol=0.05)
    assert red.deviates_per_trial == 3 * (5 + 1 + 5 + 1)  # rank 5: the data do not fit exactly
    assert dire.deviates_per_trial == 4 * 18


def test_deviate_count_per_trial():
    meas, art, a = experiment(k=16)
    cov_art = artifact_cov(art, meas, a)
    plan = plan_monte_carlo(
        meas, art, sigma_gamma=0.002, sigma_quill=0.001, artifact_covariance=cov_art
    )
    # per facet: 4 (γ in span{1, γ, in-plane coords}) + 1 χ² + 4 (quill) + 1 cross + 3 (plane)
    assert plan.deviates_per_trial == 3 * (4 + 1 + 4 + 1 + 3)
    direct = plan_monte_carlo(
        meas, art, sigma_gamma=0.002, sigma_quill=0.001, artifact_covariance=cov_art,
        method="direct",
    )  # fmt: skip
    assert direct.deviates_per_trial == 4 * 48 + 3 * 3
    only_gamma = plan_monte_carlo(meas, art, sigma_gamma=0.002)
    assert only_gamma.deviates_per_trial == 3 * (4 + 1)


def test_noise_free_monte_carlo_reproduces_the_estimate():
    meas, art, a = experiment()
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.0, sigma_quill=0.0)
    h = simulate_trials(plan, 10, np.random.SeedSequence(0))
    np.testing.assert_allclose(h[:, 3:], np.tile(T_TRUE, (10, 1)), atol=PROBE_EXACT_MM)
    np.testing.assert_allclose(h[:, :3], np.tile(a, (10, 1)), atol=PROBE_EXACT_MM)


def test_monte_carlo_is_reproducible_and_chunked_by_seed_sequence():
    meas, art, _ = experiment(k=4)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.002, sigma_quill=0.001)
    r1 = run_monte_carlo(plan, trials=1000, rng=9, chunk_size=300)
    r2 = run_monte_carlo(plan, trials=1000, rng=9, chunk_size=300)
    np.testing.assert_array_equal(r1.samples, r2.samples)
    # chunk i is simulate_trials(plan, size_i, SeedSequence(9).spawn(n)[i])
    children = np.random.SeedSequence(9).spawn(4)
    np.testing.assert_allclose(
        r1.samples[600:900],
        simulate_trials(plan, 300, children[2]),
        rtol=0,
        atol=PROBE_MC_STORAGE_MM,
    )
    r3 = run_monte_carlo(plan, trials=1000, rng=10, chunk_size=300)
    assert not np.array_equal(r1.samples, r3.samples)
    done = []
    run_monte_carlo(plan, trials=1000, rng=9, chunk_size=300, progress=done.append)
    assert sum(done) == 1000


def test_run_monte_carlo_rejects_bad_arguments():
    meas, art, _ = experiment(k=3)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.001)
    with pytest.raises(InputError, match="trials must be at least 2"):
        run_monte_carlo(plan, trials=1)
    with pytest.raises(InputError, match="level must be a coverage probability between 0 and 1"):
        run_monte_carlo(plan, trials=10, level=1.5)
    with pytest.raises(InputError, match="level must be a coverage probability"):
        with pytest.deprecated_call():
            run_monte_carlo(plan, trials=10, coverage=1.5)  # the older name
    # issue 10: size-like options are bounded before any work, with the memory they would need
    with pytest.raises(InputError, match=r"trials=20000001 is above the bound of 20000000 .*GiB"):
        run_monte_carlo(plan, trials=20_000_001)
    with pytest.raises(InputError, match="chunk_size must be between 1 and 262144 trials"):
        run_monte_carlo(plan, trials=10, chunk_size=10**7)
    with pytest.raises(InputError, match="trials must be a whole number"):
        run_monte_carlo(plan, trials=2.5)
    with pytest.raises(InputError, match=r"got both rng= and its older name seed=; give only rng="):
        run_monte_carlo(plan, trials=10, rng=1, seed=1)
    with pytest.raises(InputError, match="method='qr' is not supported"):
        plan_monte_carlo(meas, art, sigma_gamma=0.001, method="qr")


def test_summarize_trials_quantiles():
    x = np.tile(np.arange(1001.0)[:, None], (1, 6))
    res = summarize_trials(x, level=0.9)
    np.testing.assert_allclose(res.interval_low, 50.0)
    np.testing.assert_allclose(res.interval_high, 950.0)
    assert "samples" not in res.to_dict()


def test_older_keyword_names_still_work_with_a_deprecation_warning():
    # issue 9 item 3: randomness is rng=, the level level=; seed=/coverage= keep working for
    # one release, each with a DeprecationWarning, and give the same numbers
    meas, art, _ = experiment(k=3)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.001)
    new = run_monte_carlo(plan, trials=600, rng=9, chunk_size=300, level=0.9)
    with pytest.deprecated_call(match=r"run_monte_carlo\(seed=\.\.\.\) is deprecated.*rng="):
        old = run_monte_carlo(plan, trials=600, seed=9, chunk_size=300, level=0.9)
    assert old.deviations.tobytes() == new.deviations.tobytes() and old.seed == 9
    with pytest.deprecated_call(match=r"run_monte_carlo\(coverage=\.\.\.\).*level="):
        cov = run_monte_carlo(plan, trials=600, rng=9, chunk_size=300, coverage=0.9)
    assert cov.level == 0.9 and np.array_equal(cov.interval_low, new.interval_low)
    with pytest.deprecated_call(match=r"evaluate_uncertainty\(seed=\.\.\.\)"):
        ev = evaluate_uncertainty(meas, art, sigma_gamma=0.001, trials=600, seed=9)
    assert ev.monte_carlo is not None and ev.monte_carlo.seed == 9
    x = np.tile(np.arange(11.0)[:, None], (1, 6))
    assert summarize_trials(x, rng=5).seed == 5
    assert summarize_trials(x, rng=np.random.default_rng(5)).seed is None
    with pytest.deprecated_call(match=r"summarize_trials\(seed=\.\.\.\)"):
        assert summarize_trials(x, seed=5).seed == 5
    with pytest.raises(InputError, match="rng must be a numpy Generator, an integer seed or None"):
        summarize_trials(x, rng="five")


# ------------------------------------------------------------------------- evaluate_uncertainty


def test_evaluate_uncertainty_estimates_sigma_gamma_from_residuals():
    meas, art, a = experiment(k=16, residual_noise=0.002, seed=4)
    ev = evaluate_uncertainty(meas, art, trials=4000, rng=1)
    assert ev.sigma_gamma_source == "estimated from residuals"
    # residual rms 2 µm along n, sensitivity |n·a| ≈ 0.93 (Eq. 16)
    assert 0.0014 < ev.sigma_gamma < 0.003
    assert ev.monte_carlo is not None and ev.agreement is not None
    assert ev.agreement < 0.1
    d = ev.to_dict()
    assert d["units"]["t"] == "mm" and "samples" not in d["monte_carlo"]
    assert "u linear" in ev.summary()


def test_evaluate_uncertainty_errors_and_skipping_monte_carlo():
    meas, art, _ = experiment(k=2)
    with pytest.raises(InputError, match="cannot estimate sigma_gamma from the residuals"):
        evaluate_uncertainty(make_measurements(meas.facet[:6], meas.quill[:6], meas.gamma[:6]), art)
    ev = evaluate_uncertainty(meas, art, sigma_gamma=0.001, trials=0)
    assert ev.monte_carlo is None and ev.agreement is None


def test_nonlinear_case_warns_in_result():
    meas, art, _ = experiment(k=3)
    ev = evaluate_uncertainty(meas, art, sigma_gamma=1.5, trials=4000, rng=2)
    assert any("non-linear" in w for w in ev.warnings)


def test_design_evaluation_feeds_uncertainty():
    n = artifact_normals(60.0)
    a, _ = minimax_approach(n)
    ev = evaluate_design(n, a, np.tile(layout_gamma(8, gamma_min=0, gamma_max=4), (3, 1)))
    lin = propagate_uncertainty(
        ev.measurements, ev.artifact, sigma_gamma=0.00218, sigma_quill=0.00053
    )
    assert np.all(np.diag(ev.covariance) >= np.diag(lin.covariance))


def test_monte_carlo_reports_singular_trials(monkeypatch):
    # a trial whose 6x6 system is not positive definite comes back as NaN (Cholesky); it is
    # reported, not averaged.  Such trials are numerically rare, so one is injected.
    import honed.probe.uncertainty as unc

    meas, art, _ = experiment(k=3)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.001)

    def broken(plan, size, seed):
        out = np.ones((6, size))
        out[2, 0] = np.nan
        return out

    monkeypatch.setattr(unc, "_simulate_rows", broken)
    with pytest.raises(DegenerateError, match="1 of 20 Monte Carlo trials gave a singular"):
        unc.run_monte_carlo(plan, trials=20, rng=0, chunk_size=30)


def test_chunk_function_pickles_for_a_cluster():
    import functools
    import pickle

    meas, art, _ = experiment(k=4)
    plan = plan_monte_carlo(meas, art, sigma_gamma=0.002, sigma_quill=0.001)
    func = pickle.loads(pickle.dumps(functools.partial(simulate_trials, plan)))
    seed = np.random.SeedSequence(3)
    np.testing.assert_array_equal(func(7, seed), simulate_trials(plan, 7, seed))


def test_blocked_arithmetic_changes_no_value(monkeypatch):
    # the chunk's deviates are drawn first and the arithmetic runs in blocks of _BLOCK trials:
    # a chunk of 5000 (one full block and a partial one) gives what one unblocked pass gives
    import honed.probe.uncertainty as unc

    meas, art, a = experiment(k=6)
    cov = artifact_cov(art, meas, a)
    plan = plan_monte_carlo(
        meas, art, sigma_gamma=0.002, sigma_quill=0.001, artifact_covariance=cov
    )
    blocked = simulate_trials(plan, 5000, np.random.SeedSequence(4))
    monkeypatch.setattr(unc, "_BLOCK", 1 << 20)
    whole = simulate_trials(plan, 5000, np.random.SeedSequence(4))
    np.testing.assert_allclose(blocked, whole, rtol=0, atol=1e-12)

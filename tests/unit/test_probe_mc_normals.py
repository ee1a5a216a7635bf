"""The Monte Carlo's standard normals (Box–Muller, JCGM 101:2008 Annex C.4) against N(0, 1).

Known answers: E z = 0, E z² = 1, E z⁴ = 3, P(|z| > 1.959964) = 0.05 and, for the two normals of
one Box–Muller pair, E z₁z₂ = 0 and E z₁²z₂² = 1 (independent), each within
``MC_NORMAL_STDERRS`` standard errors of the statistic at 10⁶ deviates; the largest radius the
53-bit uniform allows, √(106 ln 2) = 8.5716 standard deviations.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from honed.probe.uncertainty import _fill_standard_normal
from tests.tolerances import MC_NORMAL_STDERRS

N = 1_000_000


def _draw(n: int = N, seed: int = 20261215) -> np.ndarray:
    out = np.full(n, np.nan, dtype=np.float32)
    return _fill_standard_normal(np.random.default_rng(seed), out).astype(np.float64)


def test_moments_and_tail_are_those_of_a_standard_normal():
    z = _draw()
    k = MC_NORMAL_STDERRS
    assert abs(z.mean()) < k / math.sqrt(N)
    assert abs(np.mean(z**2) - 1.0) < k * math.sqrt(2.0 / N)  # Var z² = 2
    assert abs(np.mean(z**4) - 3.0) < k * math.sqrt(96.0 / N)  # Var z⁴ = 105 − 9
    p = 0.05
    assert abs(np.mean(np.abs(z) > 1.959963985) - p) < k * math.sqrt(p * (1 - p) / N)
    assert stats.kstest(z, "norm").pvalue > 1e-4


def test_the_two_normals_of_a_pair_are_independent():
    z = _draw()
    z1, z2 = z[: N // 2], z[N // 2 :]  # cosines and sines of the same (R, Θ)
    half = N // 2
    k = MC_NORMAL_STDERRS
    assert abs(np.mean(z1 * z2)) < k / math.sqrt(half)  # Var z₁z₂ = 1
    assert abs(np.mean(z1**2 * z2**2) - 1.0) < k * math.sqrt(8.0 / half)  # Var z₁²z₂² = 9 − 1


class _Extreme:
    """A generator stub: the largest double below 1 for the radius, 0 for the angle."""

    def random(self, *, out, dtype=np.float64):
        out[...] = 1.0 - 2.0**-53 if out.dtype == np.float64 else 0.0
        return out


def test_the_tail_reaches_the_largest_radius_of_a_53_bit_uniform():
    out = _fill_standard_normal(_Extreme(), np.empty(3, np.float32))  # type: ignore[arg-type]
    assert math.isclose(float(out[0]), math.sqrt(106.0 * math.log(2.0)), rel_tol=1e-6)
    assert out[2] == 0.0  # sin 0: the odd last entry is a sine of its own pair


def test_every_entry_of_an_odd_or_multidimensional_array_is_filled():
    for shape in ((7,), (3, 5, 4), (1,)):
        out = np.full(shape, np.nan, dtype=np.float32)
        _fill_standard_normal(np.random.default_rng(1), out)
        assert np.all(np.isfinite(out))


def test_a_seed_gives_the_same_deviates():
    assert np.array_equal(_draw(1001, seed=3), _draw(1001, seed=3))
    assert not np.array_equal(_draw(1001, seed=3), _draw(1001, seed=4))


# --- the interval's ends gathered from the tails of the arriving chunks ----------------------


def _rows(seed: int, n: int, shift: float = 0.0) -> np.ndarray:
    return (np.random.default_rng(seed).standard_normal((6, n)) + shift).astype(np.float32)


def test_quantiles_from_the_tails_are_those_of_all_trials_in_any_arrival_order():
    from honed.probe.uncertainty import _quantiles, _TailCollector

    chunks = [_rows(i, 16_384) for i in range(12)] + [_rows(99, 1_000)]
    rows = np.concatenate(chunks, axis=1)
    probs = [0.025, 0.975]
    exact = np.array([_quantiles(rows[i], probs) for i in range(6)])
    assert np.allclose(exact, [np.quantile(r, probs) for r in rows], rtol=0, atol=1e-12)
    for order in (range(13), [12, *range(12)], np.random.default_rng(0).permutation(13)):
        tails = _TailCollector(rows.shape[1], 16_384, probs)
        for k in order:
            tails.add(chunks[k])
        got = tails.quantiles()
        assert got is not None
        assert np.array_equal(got, exact)


def test_tails_that_cannot_hold_the_ranks_give_way_to_the_full_pass():
    from honed.probe.uncertainty import _TailCollector

    # the first chunk sets thresholds near ±2; the rest lie far above: the low tail is short
    chunks = [_rows(0, 16_384)] + [_rows(i, 16_384, shift=8.0) for i in range(1, 8)]
    tails = _TailCollector(8 * 16_384, 16_384, [0.025, 0.975])
    for chunk in chunks:
        tails.add(chunk)
    assert tails.quantiles() is None
    small = _TailCollector(50_000, 16_384, [0.025, 0.975])  # too few trials: not used
    small.add(_rows(0, 16_384))
    assert small.quantiles() is None


def test_the_result_does_not_depend_on_the_order_the_chunks_arrive(monkeypatch):
    """Chunks arriving last-first (as a cluster may deliver them) give the same result, bit for
    bit: each is placed by its index, the moments are summed in chunk order, the tails
    thresholds come from whichever full chunk arrives first and the ends are exact."""
    import honed.probe.uncertainty as unc
    from honed.parallel import iter_chunks
    from honed.probe.model import make_artifact, make_measurements

    art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    gamma = np.tile(np.linspace(0.0, 3.0, 8), 3)
    meas = make_measurements(np.repeat([1, 2, 3], 8), np.zeros((24, 3)), gamma)
    plan = unc.plan_monte_carlo(meas, art, sigma_gamma=0.001, sigma_quill=0.0005)
    kw = {"trials": 70_001, "rng": 4, "chunk_size": 8_192}
    forward = unc.run_monte_carlo(plan, **kw)

    def reversed_chunks(*args, **kwargs):
        return reversed(list(iter_chunks(*args, **kwargs)))

    monkeypatch.setattr(unc, "iter_chunks", reversed_chunks)
    backward = unc.run_monte_carlo(plan, **kw)
    assert np.array_equal(forward.deviations, backward.deviations)
    for name in ("mean", "covariance", "interval_low", "interval_high"):
        assert np.array_equal(getattr(forward, name), getattr(backward, name)), name
    assert forward.scale_stderr == backward.scale_stderr

"""Desirability optimization on the paper's 5-factor / 4-response problem (Subhas et al.).

Time to the global optimum and success rate over 20 seeds, side by side:

- honed ``optimize_desirability`` (continuous; Sobol screening + feasibility projection +
  batched gradient projection + SLSQP),
- ``scipy.optimize.differential_evolution`` on -D (the best general-purpose peer; polish on),
- the paper's discrete grid search (steps v 2, f 0.01, d 0.05, alpha 1, r 0.1: 533 520 points),
  as honed's exact lattice enumeration and as a naive Python loop over a 1 % sample.

The global optimum is the best of every method's answers and a dense 3-D grid on the
alpha = 6, r = 1.2 face; "success" means D within 1e-4 of it (relative).  Times are CPU
seconds (``time.process_time``), which the shared CI machine disturbs least.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy import optimize

from honed.doe import paper
from honed.doe.optimize import optimize_desirability

SEEDS = range(20)
TOL = 1e-4


def _problem(group: str):
    responses = paper.paper_responses()
    goals = paper.paper_goals(group)
    names = list(paper.FACTORS)
    low = np.array([paper.FACTORS[n][0] for n in names])
    high = np.array([paper.FACTORS[n][1] for n in names])

    def overall(x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        ds = [goals[n].evaluate(responses[n](x)) for n in goals]
        return np.prod(ds, axis=0) ** (1.0 / len(ds))

    return responses, goals, low, high, overall


def _dense_reference(overall) -> float:
    v, f, d = np.meshgrid(
        np.linspace(10, 38, 113),
        np.linspace(0.04, 0.22, 73),
        np.linspace(0.25, 1.0, 151),
        indexing="ij",
    )
    pts = np.column_stack(
        [v.ravel(), f.ravel(), d.ravel(), np.full(v.size, 6.0), np.full(v.size, 1.2)]
    )
    return float(overall(pts).max())


def _timed(fn):
    start = time.process_time()
    value = fn()
    return value, time.process_time() - start


def main() -> None:
    warnings.simplefilter("ignore")
    print(f"{'group':<6}{'method':<34}{'success':>9}{'median s':>10}{'max s':>9}{'best D':>9}")
    for group in ("II", "III", "IV"):
        _run_group(group)


def _run_group(group: str) -> None:
    responses, goals, low, high, overall = _problem(group)
    rows = {}
    honed_runs = [
        _timed(lambda s=s: optimize_desirability(paper.FACTORS, responses, goals, rng=s).overall)
        for s in SEEDS
    ]

    def de(seed: int) -> float:
        res = optimize.differential_evolution(
            lambda x: -overall(x)[0],
            list(zip(low, high, strict=True)),
            seed=seed,
            tol=1e-10,
            maxiter=300,
            polish=True,
        )
        return float(-res.fun)

    de_runs = [_timed(lambda s=s: de(s)) for s in SEEDS]
    lattice, lattice_t = _timed(
        lambda: (
            optimize_desirability(paper.FACTORS, responses, goals, steps=paper.PAPER_STEPS).overall
        )
    )

    def naive_loop() -> float:
        axes = [
            np.arange(lo, hi + 1e-9, paper.PAPER_STEPS[n]) for n, (lo, hi) in paper.FACTORS.items()
        ]
        best = 0.0
        count = 0
        for i, v in enumerate(axes[0]):
            if i % 5:  # 1 speed in 5 (3 of 15), time scaled to the full grid
                continue
            for f in axes[1]:
                for d in axes[2]:
                    for a in axes[3]:
                        for r in axes[4]:
                            best = max(best, float(overall(np.array([v, f, d, a, r]))[0]))
                            count += 1
        return best, count

    (naive_best, naive_count), naive_t = _timed(naive_loop)
    total = int(
        np.prod(
            [
                len(np.arange(lo, hi + 1e-9, paper.PAPER_STEPS[n]))
                for n, (lo, hi) in paper.FACTORS.items()
            ]
        )
    )
    reference = max(
        [_dense_reference(overall), *(v for v, _ in honed_runs), *(v for v, _ in de_runs)]
    )
    rows["honed optimize_desirability"] = honed_runs
    rows["scipy differential_evolution"] = de_runs
    for name, runs in rows.items():
        values = np.array([v for v, _ in runs])
        times = np.array([t for _, t in runs])
        success = np.mean(values >= reference * (1 - TOL))
        print(
            f"{group:<6}{name:<34}{success:>8.0%}{np.median(times):>10.4f}{times.max():>9.4f}{values.max():>9.4f}"
        )
    print(
        f"{group:<6}{'paper grid (honed enumeration)':<34}{'—':>9}{lattice_t:>10.4f}{lattice_t:>9.4f}{lattice:>9.4f}"
    )
    scaled = naive_t * total / naive_count
    print(
        f"{group:<6}{'paper grid (Python loop, est. s)':<34}{'—':>9}{scaled:>10.1f}{scaled:>9.1f}{naive_best:>9.4f}"
    )
    med_h = np.median([t for _, t in honed_runs])
    de_ok = [t for v, t in de_runs if v >= reference * (1 - TOL)]
    de_ratio = f"{np.median(de_ok) / med_h:.1f}" if de_ok else "n/a (no DE run succeeded)"
    print(
        f"{group:<6}global D = {reference:.6f}; successful-DE median time / honed = {de_ratio}; "
        f"grid enumeration / honed = {lattice_t / med_h:.1f}; Python grid loop / honed = "
        f"{scaled / med_h:.0f} (the loop's D is over the 1-in-5 speed sample it ran)"
    )


if __name__ == "__main__":
    main()

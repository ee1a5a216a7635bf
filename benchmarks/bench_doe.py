"""Desirability optimization on the paper's 5-factor / 4-response problem (issue 18, target 2).

For each tolerance group (II, III, IV: the equations and goals of the shipped specs
``src/honed/data/doe/subhas2000_group{2,3,4}.toml``) and each region (the Table 1 box; a sphere
of radius 1.8 in coded units inside it; the box cut by the linear constraint v + 100 f <= 30):

- **honed** ``optimize_desirability`` over 20 seeds (defaults),
- the **naive baseline**, ``scipy.optimize.differential_evolution`` on -D (D = 0 outside the
  region, polish on),
- the **peer**, multistart Nelder-Mead from 125 starts on D (D = 0 outside the region): the
  method of R's desirability vignette (Kuhn), here in Python with scipy,

and, for the box, the paper's discrete search (steps v 2, f 0.01, d 0.05, alpha 1, r 0.1:
533 520 points) as honed's exact lattice enumeration.

The reference optimum of each case is the best of every method's answers and of a grid of the
region (11^5 points, and for the box also the dense 113 x 73 x 151 grid of the alpha = 6,
r = 1.2 face where every box optimum lies); "success" means D within 1e-4 (relative) of it.
Times are CPU seconds (``time.process_time``), which a shared machine disturbs least; the load
average is printed before and after.  Targets (issue 18): honed median <= 20 ms and max <= 60 ms
with 100 % success in every case.  The peers (seconds per run) run on 3 seeds for the box and 1 for the other regions;
``HONED_BENCH_QUICK=1`` runs them on one seed everywhere.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable

import numpy as np
from scipy import optimize, stats

from honed.doe import paper
from honed.doe.optimize import Region, optimize_desirability

SEEDS = range(20)
#: Peers take seconds per run: 3 seeds on the box, 1 on the other regions (1 everywhere quick).
PEER_SEEDS = range(1 if os.environ.get("HONED_BENCH_QUICK") else 3)
TOL = 1e-4
TARGET_MEDIAN_S = 0.020
TARGET_MAX_S = 0.060
REGIONS = {
    "box": Region(),
    "sphere 1.8": Region(sphere=1.8),
    "v+100f<=30": Region(constraints=["v + 100*f <= 30"]),
}
NAMES = list(paper.FACTORS)
LOW = np.array([paper.FACTORS[n][0] for n in NAMES])
HIGH = np.array([paper.FACTORS[n][1] for n in NAMES])


def _problem(group: str, region: Region) -> tuple[dict, dict, Callable[[np.ndarray], np.ndarray]]:
    responses = paper.paper_responses()
    goals = paper.paper_goals(group)

    def overall(x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        ds = [goals[n].evaluate(responses[n](x)) for n in goals]
        D = np.prod(ds, axis=0) ** (1.0 / len(ds))
        coded = (2 * x - (HIGH + LOW)) / (HIGH - LOW)
        inside = np.all(np.abs(coded) <= 1 + 1e-12, axis=1)
        if region.sphere is not None:
            inside &= np.sum(coded**2, axis=1) <= region.sphere**2 + 1e-12
        if region.constraints:
            inside &= x[:, 0] + 100 * x[:, 1] <= 30 + 1e-9
        return np.where(inside, D, 0.0)

    return responses, goals, overall


def _reference(overall: Callable[[np.ndarray], np.ndarray], box: bool) -> float:
    axes = [np.linspace(lo, hi, 11) for lo, hi in zip(LOW, HIGH, strict=True)]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(5, -1).T
    best = float(overall(grid).max())
    if box:
        v, f, d = np.meshgrid(
            np.linspace(10, 38, 113),
            np.linspace(0.04, 0.22, 73),
            np.linspace(0.25, 1.0, 151),
            indexing="ij",
        )
        pts = np.column_stack(
            [v.ravel(), f.ravel(), d.ravel(), np.full(v.size, 6.0), np.full(v.size, 1.2)]
        )
        best = max(best, float(overall(pts).max()))
    return best


def _timed(fn: Callable[[], float]) -> tuple[float, float]:
    start = time.process_time()
    value = fn()
    return value, time.process_time() - start


def _de(overall: Callable[[np.ndarray], np.ndarray], seed: int) -> float:
    res = optimize.differential_evolution(
        lambda x: -overall(x)[0],
        list(zip(LOW, HIGH, strict=True)),
        seed=seed,
        tol=1e-10,
        maxiter=300,
        polish=True,
    )
    return float(-res.fun)


def _nelder_mead(overall: Callable[[np.ndarray], np.ndarray], seed: int) -> float:
    starts = LOW + stats.qmc.Sobol(5, seed=seed).random(125) * (HIGH - LOW)
    best = 0.0
    for x0 in starts:
        res = optimize.minimize(
            lambda x: -overall(x)[0], x0, method="Nelder-Mead", options={"xatol": 1e-8}
        )
        best = max(best, float(-res.fun))
    return best


def _row(label: str, runs: list[tuple[float, float]], reference: float) -> tuple[float, float]:
    """Print one method's row; return its success rate and the median time of its successful
    runs (NaN when none succeeded)."""
    values = np.array([v for v, _ in runs])
    times = np.array([t for _, t in runs])
    ok = values >= reference * (1 - TOL)
    success = float(np.mean(ok))
    print(
        f"  {label:<38}{success:>8.0%}{np.median(times) * 1e3:>11.1f}{times.max() * 1e3:>10.1f}"
        f"{values.max():>10.5f}{len(runs):>6}"
    )
    return success, float(np.median(times[ok])) if ok.any() else float("nan")


def main() -> None:
    warnings.simplefilter("ignore")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    # warm up imports and caches
    optimize_desirability(paper.FACTORS, paper.paper_responses(), paper.paper_goals("II"))
    verdicts = []
    for name, region in REGIONS.items():
        for group in ("II", "III", "IV"):
            verdicts.append(_case(group, name, region))
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    met = all(v for v in verdicts)
    print(
        f"issue 18 target 2 (median <= {TARGET_MEDIAN_S * 1e3:.0f} ms, max <= "
        f"{TARGET_MAX_S * 1e3:.0f} ms, 100 % success in every case): "
        + ("met" if met else "NOT met")
    )


def _case(group: str, name: str, region: Region) -> bool:
    responses, goals, overall = _problem(group, region)
    runs = [
        _timed(
            lambda s=s: (
                optimize_desirability(paper.FACTORS, responses, goals, region=region, rng=s).overall
            )
        )
        for s in SEEDS
    ]
    peer_seeds = PEER_SEEDS if name == "box" else range(1)
    de = [_timed(lambda s=s: _de(overall, s)) for s in peer_seeds]
    nm = [_timed(lambda s=s: _nelder_mead(overall, s)) for s in peer_seeds]
    reference = max([_reference(overall, name == "box"), *(v for v, _ in runs + de + nm)])
    print(f"\ngroup {group}, region {name}: reference D = {reference:.6f}")
    print(f"  {'method':<38}{'success':>8}{'median ms':>11}{'max ms':>10}{'best D':>10}{'runs':>6}")
    ok, med = _row("honed optimize_desirability", runs, reference)
    de_ok, de_med = _row("naive: scipy differential_evolution", de, reference)
    nm_ok, nm_med = _row("peer: Nelder-Mead x 125 starts (R vign.)", nm, reference)
    if name == "box":
        lattice, lattice_t = _timed(
            lambda: (
                optimize_desirability(
                    paper.FACTORS, responses, goals, steps=paper.PAPER_STEPS
                ).overall
            )
        )
        print(
            f"  {'paper grid, honed enumeration (533 520)':<38}{'—':>8}{lattice_t * 1e3:>11.1f}"
            f"{lattice_t * 1e3:>10.1f}{lattice:>10.5f}{1:>6}"
        )
    times = [t for _, t in runs]
    peers = {"Nelder-Mead x 125": (nm_ok, nm_med), "differential_evolution": (de_ok, de_med)}
    best_peer = max(peers, key=lambda k: (peers[k][0], -np.nan_to_num(peers[k][1], nan=np.inf)))

    def ratio(success: float, median: float) -> str:
        if success == 0:
            return "n/a (0 % success: it stops at D = 0 or short of the optimum)"
        return f"{median / med:.0f}x (its successful runs, {success:.0%} of them)"

    print(f"  naive (DE) / honed: {ratio(de_ok, de_med)}")
    print(f"  best peer ({best_peer}) / honed: {ratio(*peers[best_peer])}")
    met = ok == 1.0 and float(np.median(times)) <= TARGET_MEDIAN_S and max(times) <= TARGET_MAX_S
    print(f"  target: {'met' if met else 'NOT met'}")
    from benchmarks._summary import record

    record(
        f"desirability optimum, group {group}, {name} region",
        f"{ok:.0%} success, median {np.median(times) * 1e3:.1f} ms, max {max(times) * 1e3:.1f} ms",
        vs_naive=f"DE {ratio(de_ok, de_med)}",
        vs_peer=f"{best_peer} {ratio(*peers[best_peer])}",
        target=f"100 %, median <= {TARGET_MEDIAN_S * 1e3:.0f} ms, max <= {TARGET_MAX_S * 1e3:.0f} ms",
        met=met,
    )
    return met


if __name__ == "__main__":
    main()

"""Circle fits: accuracy on known-answer sets far from the origin, and fits per second.

Side by side on the same ISO 10360-6-style null-space sets (known least-squares circle; 25
points; arcs of 30-180°; centres 1000-5000 mm from the origin):

- naive: ``scipy.optimize.least_squares`` on the raw coordinates with its default tolerances and
  a finite-difference Jacobian, started from the centroid (what a quick script does);
- peer: the ``circle-fit`` package (ports of N. Chernov's code): ``hyperSVD`` (algebraic) and
  ``lm`` (its Levenberg-Marquardt on the raw coordinates, started from ``hyperSVD``), with its
  default stopping rule (a step below 1e-5 of |parameters|: ~0.03 mm at 3000 mm) and tightened;
- honed: :func:`honed.geometry.fit_circle` (``method="hyper"`` and ``"geometric"``).

Prints the worst centre/radius deviation from the known least-squares circle and the fits per
second, and the ratios honed/naive and honed/peer.  The algebraic fits (Hyper) are not
least-squares fits: their deviation is the method's, not a numerical error.  ``python -m benchmarks geometry``.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

import numpy as np
from scipy.optimize import least_squares

from honed.geometry import fit_circle
from honed.geometry.reference import ReferenceSet, make_reference_circle

N_SETS = 200


def _sets() -> list[ReferenceSet]:
    rng = np.random.default_rng(7)
    return [
        make_reference_circle(
            n_points=25,
            radius=float(rng.uniform(5.0, 100.0)),
            arc_deg=float(rng.uniform(30.0, 180.0)),
            residual_rms=float(rng.uniform(1e-4, 1e-2)) * 10.0,
            distance=float(rng.uniform(1000.0, 5000.0)),
            rng=rng,
        )
        for _ in range(N_SETS)
    ]


def _naive(points: np.ndarray) -> tuple[np.ndarray, float]:
    def resid(p: np.ndarray) -> np.ndarray:
        return np.hypot(points[:, 0] - p[0], points[:, 1] - p[1]) - p[2]

    c0 = points.mean(axis=0)
    r0 = float(np.mean(np.hypot(*(points - c0).T)))
    x = least_squares(resid, [c0[0], c0[1], r0]).x
    return x[:2], float(x[2])


def _peer(kind: str) -> Callable[[np.ndarray], tuple[np.ndarray, float]] | None:
    try:
        import circle_fit
    except ImportError:  # pragma: no cover - a dev dependency
        return None

    def hyper(points: np.ndarray) -> tuple[np.ndarray, float]:
        xc, yc, r, _ = circle_fit.hyperSVD(points)
        return np.array([xc, yc]), float(r)

    def lm(points: np.ndarray) -> tuple[np.ndarray, float]:
        xc, yc, r, _ = circle_fit.hyperSVD(points)
        out = circle_fit.lm(points, np.array([xc, yc, r]))
        return np.array(out[:2]), float(out[2])

    def lm_tight(points: np.ndarray) -> tuple[np.ndarray, float]:
        xc, yc, r, _ = circle_fit.hyperSVD(points)
        out = circle_fit.lm(points, np.array([xc, yc, r]), iter_max=200, epsilon=1e-14)
        return np.array(out[:2]), float(out[2])

    return {"hyper": hyper, "lm": lm, "lm-tight": lm_tight}[kind]


def _honed(method: str) -> Callable[[np.ndarray], tuple[np.ndarray, float]]:
    def fit(points: np.ndarray) -> tuple[np.ndarray, float]:
        result = fit_circle(points, method=method)
        return result.center, result.radius

    return fit


def _measure(
    fit: Callable[[np.ndarray], tuple[np.ndarray, float]], sets: list[ReferenceSet]
) -> tuple[float, float]:
    worst = 0.0
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for ref in sets:
            centre, radius = fit(ref.points)
            assert ref.size is not None
            worst = max(worst, float(np.linalg.norm(centre - ref.position)), abs(radius - ref.size))
    elapsed = time.perf_counter() - start
    return worst, len(sets) / elapsed


def main() -> None:
    sets = _sets()
    rows: list[tuple[str, float, float]] = []
    candidates: list[tuple[str, Callable[[np.ndarray], tuple[np.ndarray, float]] | None]] = [
        ("naive scipy least_squares (raw coords)", _naive),
        ("peer circle-fit hyperSVD", _peer("hyper")),
        ("peer circle-fit lm (defaults)", _peer("lm")),
        ("peer circle-fit lm (epsilon=1e-14)", _peer("lm-tight")),
        ("honed hyper", _honed("hyper")),
        ("honed geometric", _honed("geometric")),
    ]
    for name, fit in candidates:
        if fit is None:
            print(f"{name}: not installed")
            continue
        worst, rate = _measure(fit, sets)
        rows.append((name, worst, rate))
    print(f"{N_SETS} known-answer circles, 25 points, arcs 30-180°, 1000-5000 mm from the origin")
    print(f"{'fit':42s} {'worst deviation [mm]':>22s} {'fits/s':>10s}")
    for name, worst, rate in rows:
        print(f"{name:42s} {worst:22.2e} {rate:10.0f}")
    by_name = {name: (worst, rate) for name, worst, rate in rows}
    honed_geo = by_name["honed geometric"]
    for other in ("naive scipy least_squares (raw coords)", "peer circle-fit lm (epsilon=1e-14)"):
        if other in by_name:
            worst, rate = by_name[other]
            print(
                f"honed geometric vs {other}: accuracy ×{worst / max(honed_geo[0], 1e-300):.3g}, "
                f"speed ×{honed_geo[1] / rate:.2f}"
            )


if __name__ == "__main__":
    main()

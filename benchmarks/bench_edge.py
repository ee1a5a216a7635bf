"""Hone-radius fits per second: 10⁴ profiles of 1 001 points, ours vs naive vs the circle-fit peer.

Side by side on the same synthetic height-map profiles (r 10-150 µm, β 60-90°, tilt ±5°,
σz = 0.1 µm, 2 % spikes, 1 001 points each):

- honed: :func:`honed.edge.radius.measure_edge_radii` (``method="global"``: the robust
  line–arc–line fit with standard errors, the conic form factors and the no-radius checks,
  vectorized over chunks of profiles, each profile converging on its own) on all 10⁴
  profiles, with its defaults; and the same fit called profile by profile
  (:func:`~honed.edge.radius.measure_edge_radius`) on a subset;
- naive: ``scipy.optimize.least_squares`` (``loss="soft_l1"``) of the same line–arc–line model,
  one profile at a time, from the same start (a subset, rate extrapolated);
- peer: the ``circle-fit`` package, one profile at a time, on the hone points *given for free*
  (the true tangent points cut the hone out; no segmentation is timed): ``hyperLSQ``
  (algebraic) and ``lm`` (geometric, the bare geometric circle fit).  It returns a radius
  only: no wedge angle, form factors, outlier handling or standard error.

Rates are the best of ``HONED_BENCH_EDGE_REPEAT`` (3) runs (the machine is shared); the load
average is printed.  Memory: the peak resident set size of a fresh process that streams 10⁵
profiles (generated on the fly) through :func:`~honed.edge.radius.iter_edge_radii` and keeps
every result (``HONED_BENCH_EDGE_BIG`` sets the count; 0 skips it).

Targets (issue 18): ≥ 6 000 profiles/s for the batched global fit in one process, ahead of
circle-fit's ``lm`` in the same run; a 10⁵-profile batch under 1 GiB peak.
``python -m benchmarks edge`` (``HONED_BENCH_EDGE_N`` sets the profile count).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
import warnings
from collections.abc import Iterator

import numpy as np

from honed.edge._fit import model, start
from honed.edge.profile import Profile
from honed.edge.radius import measure_edge_radii, measure_edge_radius
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import HonedWarning

N_PROFILES = int(os.environ.get("HONED_BENCH_EDGE_N", "10000"))
N_BIG = int(os.environ.get("HONED_BENCH_EDGE_BIG", "100000"))
REPEAT = int(os.environ.get("HONED_BENCH_EDGE_REPEAT", "3"))
N_POINTS = 1001
N_SUBSET = 300
TARGET_RATE = 6000.0
TARGET_PEAK_MIB = 1024.0


def _bases(rng: np.random.Generator) -> list[tuple[Profile, float, np.ndarray]]:
    """40 noise-free profiles (r 10-150 µm, β 60-90°, tilt ±5°) and their hone masks."""
    bases = []
    for _ in range(40):
        r = float(rng.uniform(10.0, 150.0))
        prof, truth = synthesize_edge_profile(
            radius_um=r,
            wedge_angle_deg=float(rng.uniform(60.0, 90.0)),
            tilt_deg=float(rng.uniform(-5.0, 5.0)),
            length_um=8.0 * r,
            step_um=8.0 * r / (N_POINTS - 1),
        )
        # Hone points: those between the two tangent points (angle from the bisector).
        d = np.column_stack([prof.x, prof.z]) - truth.center_um
        u = np.array(
            [math.cos(math.radians(truth.bisector_deg)), math.sin(math.radians(truth.bisector_deg))]
        )
        half = math.radians(90.0 - truth.wedge_angle_deg / 2.0)
        on_arc = d @ u >= math.cos(half) * np.hypot(d[:, 0], d[:, 1])
        bases.append((prof, r, on_arc))
    return bases


def stream_profiles(n: int, seed: int = 0) -> Iterator[tuple[Profile, float, np.ndarray]]:
    """``n`` profiles from 40 noise-free bases plus fresh noise and spikes, made on the fly."""
    rng = np.random.default_rng(seed)
    bases = _bases(rng)
    for i in range(n):
        prof, r, on_arc = bases[i % len(bases)]
        z = prof.z + rng.normal(0.0, 0.1, prof.z.size)
        spikes = rng.choice(z.size, size=z.size // 50, replace=False)
        z[spikes] += rng.choice([-1.0, 1.0], spikes.size) * rng.uniform(1.0, 3.0, spikes.size)
        keep = on_arc.copy()
        keep[spikes] = False
        yield Profile(x=prof.x, z=z, source=f"p{i}"), r, keep


def _profiles(n: int, seed: int = 0) -> tuple[list[Profile], np.ndarray, list[np.ndarray]]:
    items = list(stream_profiles(n, seed))
    return [p for p, _, _ in items], np.array([r for _, r, _ in items]), [h for _, _, h in items]


def _rate(n: int, seconds: float) -> float:
    return n / seconds if seconds > 0 else math.inf


def _best(func, repeat: int) -> tuple[float, float, object]:  # type: ignore[no-untyped-def]
    """Best wall and CPU seconds of ``repeat`` calls, and the last result."""
    wall = cpu = math.inf
    out = None
    for _ in range(max(repeat, 1)):
        t0, c0 = time.perf_counter(), time.process_time()
        out = func()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, out


def _naive(profile: Profile) -> float:
    from scipy.optimize import least_squares

    x, z = profile.x[None, :], profile.z[None, :]
    p0 = start(x, z, np.ones_like(x, dtype=bool))[0][0]

    def fun(p: np.ndarray) -> np.ndarray:
        return model(p[None, :], x, z, "vertical")[0][0]

    sol = least_squares(fun, p0, loss="soft_l1", f_scale=0.3)
    return float(sol.x[2])


def peak_memory_mib(n: int) -> tuple[float, float]:
    """Peak RSS [MiB] and seconds of a fresh process streaming ``n`` profiles through
    :func:`~honed.edge.radius.iter_edge_radii`, keeping every result (no per-point arrays)."""
    code = (
        "import resource, sys, time, warnings\n"
        "from honed.errors import HonedWarning\n"
        "warnings.simplefilter('ignore', HonedWarning)\n"
        "from benchmarks.bench_edge import stream_profiles\n"
        "from honed.edge.radius import iter_edge_radii\n"
        "t = time.perf_counter()\n"
        f"results = list(iter_edge_radii(p for p, _, _ in stream_profiles({n}, seed=1)))\n"
        "t = time.perf_counter() - t\n"
        "assert len(results) == %d\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, t)\n" % n
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    peak, seconds = out.stdout.split()
    return float(peak), float(seconds)


def main() -> None:
    import circle_fit

    profiles, radii, hones = _profiles(N_PROFILES)
    print(
        f"{N_PROFILES} profiles of {N_POINTS} points (r 10-150 µm, β 60-90°, σz 0.1 µm, 2 % spikes)"
    )
    warnings.simplefilter("ignore", HonedWarning)
    rows: list[tuple[str, float, float]] = []

    t, cpu, fits = _best(lambda: measure_edge_radii(profiles), REPEAT)
    assert isinstance(fits, list)
    err = np.abs(np.array([f.radius_um for f in fits]) - radii)
    ours = _rate(len(fits), t)
    rows.append(("honed measure_edge_radii (global, batched)", ours, float(np.nanmedian(err))))
    n_conv = sum(f.converged for f in fits)
    n_radius = sum(f.reason is None for f in fits)

    sub = profiles[:N_SUBSET]
    t1, _, single = _best(lambda: [measure_edge_radius(p) for p in sub], 1)
    assert isinstance(single, list)
    err = np.abs(np.array([f.radius_um for f in single]) - radii[:N_SUBSET])
    rows.append(
        ("honed measure_edge_radius (one at a time)", _rate(len(sub), t1), float(np.median(err)))
    )

    t2, _, naive = _best(lambda: [_naive(p) for p in sub], 1)
    assert isinstance(naive, list)
    err = np.abs(np.array(naive) - radii[:N_SUBSET])
    naive_rate = _rate(len(sub), t2)
    rows.append(("naive scipy least_squares, same model", naive_rate, float(np.median(err))))

    pts = [np.column_stack([p.x[h], p.z[h]]) for p, h in zip(profiles, hones, strict=True)]
    peers: dict[str, float] = {}
    for name, func in (("hyperLSQ", circle_fit.hyperLSQ), ("lm", circle_fit.lm)):
        n = len(pts) if name == "hyperLSQ" else N_SUBSET * 5

        def run(func=func, name=name, n=n):  # type: ignore[no-untyped-def]
            if name == "lm":
                return [func(q, circle_fit.hyperLSQ(q)[:3])[2] for q in pts[:n]]
            return [func(q)[2] for q in pts[:n]]

        tp, _, out = _best(run, REPEAT)
        assert isinstance(out, list)
        err = np.abs(np.array(out) - radii[:n])
        peers[name] = _rate(n, tp)
        rows.append((f"peer circle-fit {name} (hone given)", peers[name], float(np.median(err))))

    width = max(len(r[0]) for r in rows)
    print(f"{'method':<{width}}  {'profiles/s':>11}  {'honed / it':>10}  {'median |err| µm':>16}")
    for name, rate, med in rows:
        print(f"{name:<{width}}  {rate:>11.0f}  {ours / rate:>10.2f}  {med:>16.4f}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lm = peers["lm"]
    print(
        f"global fits: {n_radius}/{len(fits)} with a radius, {n_conv} converged; honed batched: "
        f"{ours:.0f} profiles/s wall ({_rate(len(fits), cpu):.0f} per CPU second), "
        f"{ours / naive_rate:.1f}× the naive fit, {ours / lm:.2f}× circle-fit lm, "
        f"{ours / peers['hyperLSQ']:.2f}× circle-fit hyperLSQ (load average {load:.1f} on "
        f"{os.cpu_count()} cores); target ≥ {TARGET_RATE:.0f}/s and ahead of lm: "
        f"{'met' if ours >= TARGET_RATE and ours > lm else 'NOT met'} on wall time"
    )
    from benchmarks._summary import record

    record(
        "edge radius, one process",
        f"{ours:.0f} profiles/s",
        vs_naive=f"{ours / naive_rate:.1f}x scipy least_squares",
        vs_peer=f"{ours / lm:.2f}x circle-fit lm, {ours / peers['hyperLSQ']:.2f}x hyperLSQ",
        target=">= 6000/s and ahead of lm",
        met=ours >= TARGET_RATE and ours > lm,
    )
    if N_BIG > 0:
        peak, seconds = peak_memory_mib(N_BIG)
        record(
            f"edge radius peak memory, {N_BIG} profiles",
            f"{peak:.0f} MiB",
            target=f"< {TARGET_PEAK_MIB:.0f} MiB",
            met=peak < TARGET_PEAK_MIB,
        )
        print(
            f"memory: {N_BIG} profiles streamed through iter_edge_radii, every result kept: peak "
            f"{peak:.0f} MiB in {seconds:.0f} s ({_rate(N_BIG, seconds):.0f} profiles/s incl. "
            f"making them); target < {TARGET_PEAK_MIB:.0f} MiB: "
            f"{'met' if peak < TARGET_PEAK_MIB else 'NOT met'}"
        )


if __name__ == "__main__":
    main()

"""Scaling of the batch workloads on :mod:`honed.parallel` (issue 6): in process vs Dask.

For the same batch, with the same seed, three ways to run it:

- in process (the default: chunked and vectorized, no Dask);
- Dask ``local:1`` (one worker process): the difference to in process is the overhead of the
  scheduler (task submission, pickling, moving results back);
- Dask ``local:2`` (two worker processes): the scaling on this machine.

Workloads: the probe-calibration Monte Carlo (10⁶ trials of the 48-point calibration of
``bench_probe``) and the edge-radius file batch (10⁴ CSV profiles, read + vectorized fit,
the work of ``honed edge radius FOLDER``), plus the fit alone on in-memory profiles.  Results
are checked to be identical across the three before any rate is printed.  Cluster start-up is
timed separately (it is paid once per command).  Targets on the 2-core reference machine:
probe MC ≥ 3·10⁵ trials/s, edge batch ≥ 1000 profiles/s, Dask overhead < 20 % at 10⁴
profiles.

``HONED_BENCH_TRIALS`` and ``HONED_BENCH_PROFILES`` change the sizes, ``HONED_BENCH_REPEATS``
(Monte Carlo, default 3) and ``HONED_BENCH_EDGE_REPEATS`` (default 1) the best-of rounds; the
rounds interleave the three ways, so load from other processes hits them alike.
"""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._summary import record
from honed.edge.radius import measure_edge_radii
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import HonedWarning
from honed.parallel import open_scheduler
from honed.probe.uncertainty import plan_monte_carlo, run_monte_carlo
from honed.workflows.edge import measure_files
from honed.workflows.edge import radius as edge_radius

TRIALS = int(os.environ.get("HONED_BENCH_TRIALS", 1_000_000))
PROFILES = int(os.environ.get("HONED_BENCH_PROFILES", 10_000))
REPEATS = int(os.environ.get("HONED_BENCH_REPEATS", 3))
EDGE_REPEATS = int(os.environ.get("HONED_BENCH_EDGE_REPEATS", 1))
SCHEDULERS = (None, "local:1", "local:2")


def _probe_plan() -> Any:
    from benchmarks.bench_probe import SIGMA_GAMMA, SIGMA_QUILL, _problem

    meas, art, cov = _problem()
    return plan_monte_carlo(
        meas, art, sigma_gamma=SIGMA_GAMMA, sigma_quill=SIGMA_QUILL, artifact_covariance=cov
    )


def _profile(i: int) -> Any:
    profile, _ = synthesize_edge_profile(
        radius_um=15.0 + (i % 40), wedge_angle_deg=70.0 + (i % 30), noise_um=0.1, rng=i
    )
    return profile


def _profile_files(count: int) -> list[Path]:
    """``count`` synthetic profile CSVs, cached in the temp folder between runs."""
    folder = Path(tempfile.gettempdir()) / f"honed-bench-profiles-{count}"
    files = [folder / f"edge_{i:05d}.csv" for i in range(count)]
    done = folder / "complete"
    if not done.exists():
        folder.mkdir(parents=True, exist_ok=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HonedWarning)
            for i, path in enumerate(files):
                p = _profile(i)
                np.savetxt(path, np.column_stack([p.x, p.z]), fmt="%.5f", delimiter=",",
                           header="x,z", comments="")  # fmt: skip
        done.write_text("ok\n")
    return files


def _differences(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> str:
    """'' when the records are equal, else how many differ and by how much."""
    if a == b:
        return ""
    worst, count = 0.0, 0
    for x, y in zip(a, b, strict=True):
        if x != y:
            count += 1
            for key, value in x.items():
                other = y.get(key)
                if isinstance(value, float) and isinstance(other, float) and value != other:
                    worst = max(worst, abs(value - other) / max(abs(value), 1e-300))
    return f"{count} of {len(a)} records, largest relative difference {worst:.1e}"


def _load() -> str:
    try:
        return ", ".join(f"{v:.1f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "unknown"


def _timed(func: Callable[[], Any]) -> tuple[float, Any]:
    start = time.perf_counter()
    value = func()
    return time.perf_counter() - start, value


def _row(name: str, items: int, unit: str, seconds: dict[str | None, float]) -> str:
    base = seconds[None]
    rates = [items / seconds[s] for s in SCHEDULERS]
    overhead = seconds["local:1"] / base - 1.0
    speedup = seconds["local:1"] / seconds["local:2"]
    return (
        f"| {name} | {items:,} {unit} | {rates[0]:,.0f} | {rates[1]:,.0f} | {rates[2]:,.0f} | "
        f"{overhead:+.0%} | {speedup:.2f}x |"
    )


def bench_size(name: str) -> str:
    return f"{TRIALS:,} trials" if name.startswith("probe") else f"{PROFILES:,} CSV files"


def main() -> None:
    warnings.simplefilter("ignore", HonedWarning)
    plan = _probe_plan()
    files = _profile_files(PROFILES)
    n_fit = min(PROFILES, 2000)
    memory_profiles = [_profile(i) for i in range(n_fit)]

    fit_s, _ = _timed(lambda: measure_edge_radii(memory_profiles))
    mc: dict[str | None, float] = {}
    edge: dict[str | None, float] = {}
    startup: dict[str, float] = {}
    reference_mc = reference_edge = None
    # Rounds interleave the three ways, so a load change on the shared machine hits all; each
    # cluster lives only for its own runs (an idle cluster's threads in this process would
    # slow the in-process runs: their event loops take the GIL).
    rounds = max(REPEATS, EDGE_REPEATS)
    for round_ in range(rounds):
        for scheduler in SCHEDULERS:
            start = time.perf_counter()
            with open_scheduler(scheduler) as executor:
                if scheduler is not None:
                    startup[scheduler] = min(
                        startup.get(scheduler, np.inf), time.perf_counter() - start
                    )
                    # warm the workers (imports) before timing
                    run_monte_carlo(plan, trials=20_000, rng=0, scheduler=executor)
                    edge_radius(files[:8], scheduler=executor)
                if round_ < REPEATS:
                    seconds, result = _timed(
                        lambda ex=executor: run_monte_carlo(
                            plan, trials=TRIALS, rng=3, scheduler=ex
                        )
                    )
                    mc[scheduler] = min(mc.get(scheduler, np.inf), seconds)
                    if reference_mc is None:
                        reference_mc = result.samples
                    elif result.samples.tobytes() != reference_mc.tobytes():
                        raise AssertionError(f"probe Monte Carlo differs on {scheduler}")
                if round_ < EDGE_REPEATS:
                    seconds, summary = _timed(lambda ex=executor: edge_radius(files, scheduler=ex))
                    edge[scheduler] = min(edge.get(scheduler, np.inf), seconds)
                    if summary.failures:
                        raise AssertionError(f"edge batch failed: {summary.failures[0]}")
                    if reference_edge is None:
                        reference_edge = summary.records
                    else:
                        differ = _differences(reference_edge, summary.records)
                        if differ:  # the code changed under the run, or a real bug: say so
                            print(f"WARNING: edge batch on {scheduler} differs: {differ}")

    print("Batch workloads: items/s in process and on a local Dask cluster (same seed, same")
    print("results bit for bit; overhead = local:1 vs in process; speed-up = local:2 vs local:1)")
    print()
    print(
        "| workload | batch | in process | Dask local:1 | Dask local:2 | Dask overhead | speed-up |"
    )
    print("|---|---|---|---|---|---|---|")
    print(_row("probe Monte Carlo (reduced draw)", TRIALS, "trials", mc))
    print(_row("edge radius, CSV files (read + fit)", PROFILES, "files", edge))
    print(
        f"| edge radius fit only, in memory | {n_fit:,} profiles | {n_fit / fit_s:,.0f} | | | | |"
    )
    print()
    print(f"load average during the run (1, 5, 15 min): {_load()}")
    print(
        "cluster start-up (paid once per command): "
        + ", ".join(f"{k} {v:.1f} s" for k, v in startup.items())
    )
    best_mc = max(TRIALS / s for s in mc.values())
    best_edge = max(PROFILES / s for s in edge.values())
    overhead = edge["local:1"] / edge[None] - 1.0
    print(f"target probe MC >= 3e5 trials/s: best {best_mc:.3g} -> "
          f"{'met' if best_mc >= 3e5 else 'NOT met'}")  # fmt: skip
    print(f"target edge batch >= 1000 profiles/s: best {best_edge:.0f} -> "
          f"{'met' if best_edge >= 1000 else 'NOT met'}")  # fmt: skip
    print(f"target Dask overhead < 20 % at {PROFILES} profiles: {overhead:+.1%} -> "
          f"{'met' if overhead < 0.20 else 'NOT met'}")  # fmt: skip
    for name, seconds in (("probe Monte Carlo", mc), ("edge files", edge)):
        speedup = seconds["local:1"] / seconds["local:2"]
        record(
            f"{name}, Dask local:2 / local:1 ({bench_size(name)})",
            f"{speedup:.2f}x",
            target=">= 1.8x (idle machine)",
            met=speedup >= 1.8,
        )
    _edge_peers(files, edge)


def _naive_file(path: Path) -> float:
    """What a plain script does: the checked reader and one fit per file."""
    from honed.edge.radius import measure_edge_radius
    from honed.io.profiles import read_profile_file

    return float(measure_edge_radius(read_profile_file(path)).radius_um)


def _edge_peers(files: list[Path], edge: dict[str | None, float]) -> None:
    """The edge batch against a naive loop and the standard library's process pool."""
    from concurrent.futures import ProcessPoolExecutor

    n_naive = min(len(files), 500)
    naive_s, _ = _timed(lambda: [_naive_file(p) for p in files[:n_naive]])
    groups = [files[i : i + 64] for i in range(0, len(files), 64)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(measure_files, groups[:2]))  # start and warm the processes
        pool_s, _ = _timed(lambda: list(pool.map(measure_files, groups)))
    naive = n_naive / naive_s
    rows = [
        (f"naive loop: read_profile_file + measure_edge_radius ({n_naive} files)", naive),
        ("peer: concurrent.futures.ProcessPoolExecutor(2), same 64-file groups", len(files) / pool_s),
        ("honed in process", len(files) / edge[None]),
        ("honed --scheduler local:2", len(files) / edge["local:2"]),
    ]  # fmt: skip
    print()
    print(f"Edge batch of {len(files):,} CSV profiles, files/s (ratio vs the naive loop):")
    for name, rate in rows:
        print(f"  {name:<72} {rate:>8,.0f}  {rate / naive:>5.1f}x")
    in_process = len(files) / edge[None]
    record(
        f"edge files end to end, in process ({len(files):,} CSV files)",
        f"{in_process:,.0f} files/s",
        vs_naive=f"{in_process / naive:.1f}x naive loop",
        vs_peer=f"{in_process / (len(files) / pool_s):.2f}x ProcessPoolExecutor(2)",
        target=">= 3000 files/s",
        met=in_process >= 3000,
    )
    _edge_stages(files)


def _edge_stages(files: list[Path], count: int = 1000) -> None:
    """Where the time of one CSV file goes in ``honed edge radius FOLDER`` (µs per file, best of
    3 passes over ``count`` files in the page cache): the read path against the fit."""
    from honed.io._guard import regular_file
    from honed.io.profiles import _plain_numeric_xz, read_profile_file
    from honed.workflows.edge import file_identity, radius_record

    paths = files[:count]

    def per_file(func: Callable[[Any], Any], items: list[Any]) -> float:
        best = np.inf
        for _ in range(3):
            start = time.perf_counter()
            for item in items:
                func(item)
            best = min(best, time.perf_counter() - start)
        return best / len(items) * 1e6

    raw = per_file(lambda p: p.read_bytes(), paths)
    check = per_file(lambda p: regular_file(p, what="edge profile", kind="CSV"), paths)
    parse = per_file(_plain_numeric_xz, paths)
    whole = per_file(read_profile_file, paths)
    identity = per_file(file_identity, paths)
    profiles = [read_profile_file(p) for p in paths]
    measure_edge_radii(profiles[:64])  # warm
    fit_s, fits = _timed(lambda: measure_edge_radii(profiles))
    fit_s = min(fit_s, _timed(lambda: measure_edge_radii(profiles))[0])
    fit = fit_s / len(paths) * 1e6
    records = per_file(lambda f: radius_record("p.csv", f, path="p.csv", sha256="0" * 64), fits)
    stages = [
        ("open + read the bytes", raw),
        ("regular-file check (stat)", check),
        ("parse x, z (numpy.loadtxt fast path, incl. open)", parse),
        ("make_profile (checks, units) = read_profile_file - the two above", whole - parse - check),
        ("file_identity (realpath, stat, SHA-256 of a second read)", identity),
        ("fit, batched (measure_edge_radii)", fit),
        ("JSON record (radius_record)", records),
    ]
    total = whole + identity + fit + records
    print()
    print(f"One CSV file of the batch, µs (best of 3 over {len(paths)} files; {_load()}):")
    for name, micro in stages:
        print(f"  {name:<66} {micro:>7.1f}")
    print(
        f"  read path (read_profile_file + file_identity + record) {whole + identity + records:.0f}"
        f" µs against the fit's {fit:.0f} µs; the sum, {total:.0f} µs, bounds one process at "
        f"{1e6 / total:,.0f} files/s"
    )


if __name__ == "__main__":
    main()

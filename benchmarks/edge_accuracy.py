"""The hone-radius accuracy table of docs/edge-radius.md: bias, spread, stderr coverage.

``python -m benchmarks.edge_accuracy`` prints the Markdown table (and the target check);
``--write docs/edge-radius.md`` replaces the table between the ``<!-- accuracy-table -->``
markers in that file.  ``--trials N`` (default 200) sets the profiles per condition; the whole
grid (5 radii × 3 wedge angles × 4 noise levels) takes a few minutes on 2 cores.

Methods: ``global`` (ours), ``segmented`` (classic threshold + geometric circle, ours),
``kasa`` / ``taubin`` (honed.geometry on the thresholded hone), ``circle-fit hyper``
(the circle-fit package's ``hyperLSQ`` on the same hone points; it reports no standard error).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np

from honed.edge.synthetic import AccuracyRow, simulate_accuracy

START, END = "<!-- accuracy-table -->", "<!-- /accuracy-table -->"


def _circle_fit_hyper(points: np.ndarray) -> tuple[float, float]:
    import circle_fit

    return float(circle_fit.hyperLSQ(points)[2]), math.nan


def _fmt(value: float, digits: int = 2, cap: float | None = None) -> str:
    if not math.isfinite(value):
        return "—"
    if cap is not None and abs(value) > cap:
        return f"{'>' if value > 0 else '<-'}{cap:g}"
    return f"{value:.{digits}f}"


def table(rows: list[AccuracyRow]) -> str:
    """Markdown table, one line per (condition, method)."""
    lines = [
        "| r [µm] | β [°] | σz [µm] | method | bias [% of r] | spread [µm] | mean stderr [µm] "
        "| stderr / spread | 95 % coverage | failed |",
        "|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.radius_um:g} | {r.wedge_angle_deg:g} | {r.noise_um:g} | {r.method} "
            f"| {_fmt(r.bias_pct, 3, 100.0)} | {_fmt(r.spread_um, 4, 1e3)} "
            f"| {_fmt(r.mean_stderr_um, 4, 1e3)} | {_fmt(r.stderr_ratio, 2, 100.0)} "
            f"| {_fmt(r.coverage_95, 2)} | {r.n_failed} |"
        )
    return "\n".join(lines)


def check_targets(rows: list[AccuracyRow]) -> tuple[bool, str]:
    """The issue's targets for the global method: σz ≤ 0.25 µm, r ≥ 10 µm, 2 % spikes."""
    sel = [r for r in rows if r.method == "global" and r.noise_um <= 0.25 and r.radius_um >= 10]
    worst_bias = max(abs(r.bias_pct) for r in sel)
    ratios = [r.stderr_ratio for r in sel]
    ok = worst_bias <= 1.0 and all(0.75 <= q <= 1.25 for q in ratios)
    text = (
        f"global method, {len(sel)} conditions with σz ≤ 0.25 µm and r ≥ 10 µm: worst |bias| "
        f"{worst_bias:.3f} % of r (target ≤ 1 %), stderr/spread {min(ratios):.2f}-"
        f"{max(ratios):.2f} (target 0.75-1.25): {'met' if ok else 'NOT met'}"
    )
    return ok, text


def method_summary(rows: list[AccuracyRow]) -> str:
    """Per method, over the target region (σz ≤ 0.25 µm, r ≥ 10 µm): worst bias, stderr ratio."""
    lines = [
        "| method (σz ≤ 0.25 µm, r ≥ 10 µm) | worst abs(bias) [% of r] | median abs(bias) "
        "| stderr / spread (min–max) | failed fits |",
        "|---|---:|---:|---:|---:|",
    ]
    methods = list(dict.fromkeys(r.method for r in rows))
    for name in methods:
        sel = [r for r in rows if r.method == name and r.noise_um <= 0.25 and r.radius_um >= 10]
        bias = np.array([abs(r.bias_pct) for r in sel])
        ratio = np.array([r.stderr_ratio for r in sel])
        ratio = ratio[np.isfinite(ratio)]
        span = f"{ratio.min():.2f}–{ratio.max():.2f}" if ratio.size else "no stderr"
        lines.append(
            f"| {name} | {_fmt(float(np.nanmax(bias)), 3, 100.0)} "
            f"| {_fmt(float(np.nanmedian(bias)), 3, 100.0)} | {span} "
            f"| {sum(r.n_failed for r in sel)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200, help="profiles per condition")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write", type=Path, help="replace the table in this Markdown file")
    args = parser.parse_args(argv)
    rows = simulate_accuracy(
        n_trials=args.trials,
        peers={"circle-fit hyper": _circle_fit_hyper},
        rng=args.seed,
    )
    ok, summary = check_targets(rows)
    body = (
        f"{method_summary(rows)}\n\n{summary}.\n\nAll conditions:\n\n{table(rows)}\n\n"
        "Produced by `python -m benchmarks.edge_accuracy "
        f"--trials {args.trials} --seed {args.seed}` ({args.trials} profiles per condition, "
        "2 % spikes, tilt ±5°)."
    )
    if args.write is not None:
        text = args.write.read_text(encoding="utf-8")
        pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.S)
        if not pattern.search(text):
            print(f"{args.write} has no {START} ... {END} markers", file=sys.stderr)
            return 1
        args.write.write_text(
            pattern.sub(lambda _m: f"{START}\n{body}\n{END}", text), encoding="utf-8"
        )
        print(f"table written to {args.write}")
    else:
        print(body)
    print(summary)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

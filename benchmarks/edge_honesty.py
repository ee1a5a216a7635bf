"""When does a profile support a hone radius?  The simulation behind the no-radius rules.

``python -m benchmarks.edge_honesty`` prints the tables of docs/edge-radius.md ("No radius");
``--write docs/edge-radius.md`` replaces them between the ``<!-- honesty-table -->`` markers;
``--trials N`` (default 20) sets the profiles per condition (a few minutes on 2 cores).

Three populations of simulated height-map profiles (random tilt ±5° and apex offset, 2 %
spikes where σ > 0), each fitted by the global method:

- sharp wedges (no hone, ``synthesize_edge_profile(radius_um=0)``): β 60-110°, σz 0-1 µm,
  sampling step 0.02-0.5 µm -- any radius reported is false;
- concave notches (``synthesize_notched_profile``): notch radius 5-50 µm, depth R/5 and R/2,
  σz 0-0.25 µm -- any radius reported is false;
- hones of r 0.05-50 µm, β 60° and 90°, σz 0.01-1 µm, step 0.02-0.5 µm -- a radius should be
  reported when the profile resolves it, and then be honest (|r̂ - r| ≤ 1.96 stderr in 95 %).

For each fit the decision quantities are kept (points on the hone n_arc, hone signal-to-noise
Δr·sqrt(n_arc)/σ, curvature t of the data over the hone's middle), so the tables show what each
threshold would have done, not only the one chosen (``honed.edge.radius.N_ARC_MIN``,
``HONE_SNR_MIN``, ``CONCAVE_T``).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from honed.edge import _fit
from honed.edge.profile import Profile
from honed.edge.radius import CONCAVE_T, HONE_SNR_MIN, N_ARC_MIN, _stack, measure_edge_radius
from honed.edge.synthetic import synthesize_edge_profile, synthesize_notched_profile
from honed.errors import HonedError, HonedWarning

START, END = "<!-- honesty-table -->", "<!-- /honesty-table -->"
SHARP_BETA = (60.0, 75.0, 90.0, 110.0)
SIGMAS = (0.0, 0.01, 0.05, 0.25, 1.0)
STEPS = (0.02, 0.1, 0.5)
RADII = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0)
MAX_POINTS = 6000


@dataclass
class Fit:
    """Decision quantities and the (rule-free) radius of one simulated profile."""

    kind: str
    truth: float
    sigma: float
    step: float
    beta: float
    radius: float
    stderr: float
    n_arc: int
    snr: float
    curvature_t: float
    error: str = ""


def _quantities(
    kind: str, prof: Profile, truth: float, sigma: float, step: float, beta: float
) -> Fit:
    """Fit with the library's numerics and keep what the rules look at."""
    x, z, valid = _stack([prof], _fit.bucket_length(prof.n_points))
    fit = _fit.fit_global(x, z, valid, "vertical", keep=False)
    if not fit.edge_ok[0]:
        return Fit(
            kind, truth, sigma, step, beta, math.nan, math.nan, 0, math.nan, math.nan, "no edge"
        )
    ff = _fit.form_factors(fit, x, z, valid, "vertical")
    with np.errstate(all="ignore"):
        snr = float(ff.delta_r[0] * math.sqrt(ff.n_hone[0]) / fit.scale[0])
    return Fit(
        kind,
        truth,
        sigma,
        step,
        beta,
        float(fit.p[0, 2]),
        float(math.sqrt(abs(fit.cov[0, 2, 2]))),
        int(ff.n_hone[0]),
        snr,
        float(ff.curvature_t[0]),
    )


def simulate(trials: int, rng: np.random.Generator) -> list[Fit]:
    """All three populations (see the module docstring)."""

    def jitter() -> dict[str, object]:
        return {
            "tilt_deg": float(rng.uniform(-5.0, 5.0)),
            "offset_um": (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))),
        }

    out: list[Fit] = []
    for beta in SHARP_BETA:
        for sigma in SIGMAS:
            for step in STEPS:
                for _ in range(trials):
                    prof, _ = synthesize_edge_profile(
                        radius_um=0.0,
                        wedge_angle_deg=beta,
                        noise_um=sigma,
                        spike_fraction=0.02 if sigma > 0 else 0.0,
                        step_um=step,
                        length_um=1000 * step,
                        rng=rng,
                        **jitter(),  # type: ignore[arg-type]
                    )
                    out.append(_quantities("sharp", prof, 0.0, sigma, step, beta))
    for big_r in (5.0, 20.0, 50.0):
        for depth in (0.2, 0.5):
            for sigma in (0.0, 0.05, 0.25):
                for step in (0.05, 0.2):
                    for _ in range(max(trials // 2, 2)):
                        prof, _ = synthesize_notched_profile(
                            notch_radius_um=big_r,
                            notch_depth_um=depth * big_r,
                            noise_um=sigma,
                            spike_fraction=0.02 if sigma > 0 else 0.0,
                            step_um=step,
                            length_um=max(8 * big_r, 1000 * step),
                            rng=rng,
                            **jitter(),  # type: ignore[arg-type]
                        )
                        # (``beta`` holds the notch depth / R for notches)
                        out.append(_quantities("notch", prof, -big_r, sigma, step, depth))
    for r in RADII:
        for beta in (60.0, 90.0):
            for sigma in SIGMAS[1:]:
                for step in STEPS:
                    length = max(8.0 * r, 1000 * step)
                    if length / step > MAX_POINTS:
                        continue
                    for _ in range(trials):
                        prof, _ = synthesize_edge_profile(
                            radius_um=r,
                            wedge_angle_deg=beta,
                            noise_um=sigma,
                            spike_fraction=0.02,
                            step_um=step,
                            length_um=length,
                            rng=rng,
                            **jitter(),  # type: ignore[arg-type]
                        )
                        out.append(_quantities("hone", prof, r, sigma, step, beta))
    return out


def reported(f: Fit, n_min: float = N_ARC_MIN, snr_min: float = HONE_SNR_MIN) -> bool:
    """Whether the rules (with these thresholds) give ``f`` a radius."""
    if f.error or not math.isfinite(f.radius):
        return False
    if f.curvature_t > CONCAVE_T:
        return False
    return f.n_arc >= n_min and f.snr >= snr_min


def _covered(f: Fit) -> bool:
    return abs(f.radius - f.truth) <= 1.96 * f.stderr


def tables(fits: list[Fit]) -> str:
    """The Markdown of docs/edge-radius.md, "No radius"."""
    sharp = [f for f in fits if f.kind == "sharp"]
    notch = [f for f in fits if f.kind == "notch"]
    hone = [f for f in fits if f.kind == "hone"]
    lines = [
        "Profiles without a hone (a radius reported for them is false):",
        "",
        "| population | σz [µm] | profiles | radius reported | without the rules |",
        "|---|---:|---:|---:|---:|",
    ]
    for sigma in sorted({f.sigma for f in sharp}):
        sel = [f for f in sharp if f.sigma == sigma]
        rep = sum(reported(f) for f in sel)
        raw = sum(math.isfinite(f.radius) and not f.error for f in sel)
        lines.append(f"| sharp wedge | {sigma:g} | {len(sel)} | {rep} | {raw} |")
    for big_r, depth in sorted({(-f.truth, f.beta) for f in notch}):
        for sigma in sorted({f.sigma for f in notch}):
            sel = [f for f in notch if (-f.truth, f.beta, f.sigma) == (big_r, depth, sigma)]
            rep = sum(reported(f) for f in sel)
            raw = sum(math.isfinite(f.radius) and not f.error for f in sel)
            lines.append(
                f"| notch R {big_r:g} µm, {_dip(big_r, depth):.2g} µm below its corners "
                f"| {sigma:g} | {len(sel)} | {rep} | {raw} |"
            )
    lines += [
        "",
        "Hones (r 0.05-50 µm, β 60° and 90°, 2 % spikes): share of profiles given a radius, and "
        "the 95 % coverage of those radii (|r̂ - r| ≤ 1.96 stderr) with the rules and without "
        "them (every fit):",
        "",
        "| r [µm] | σz [µm] | step [µm] | profiles | radius given | coverage (given) "
        "| coverage (all) | median n_arc |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in RADII:
        for sigma in SIGMAS[1:]:
            for step in STEPS:
                sel = [f for f in hone if f.truth == r and f.sigma == sigma and f.step == step]
                if not sel:
                    continue
                given = [f for f in sel if reported(f)]
                ok_all = [f for f in sel if math.isfinite(f.radius) and not f.error]
                cov_g = np.mean([_covered(f) for f in given]) if given else math.nan
                cov_a = np.mean([_covered(f) for f in ok_all]) if ok_all else math.nan
                lines.append(
                    f"| {r:g} | {sigma:g} | {step:g} | {len(sel)} | {len(given) / len(sel):.2f} "
                    f"| {_fmt(cov_g)} | {_fmt(cov_a)} | {int(np.median([f.n_arc for f in sel]))} |"
                )
    given = [f for f in hone if reported(f)]
    lines += [
        "",
        "Radii given, by points on the hone: coverage (|r̂ - r| ≤ 1.96 stderr) and median "
        "|r̂ - r|/r:",
        "",
        "| points on the hone | radii | coverage | median abs(r̂ - r)/r |",
        "|---:|---:|---:|---:|",
    ]
    for lo, hi in ((10, 20), (20, 50), (50, 200), (200, 10**9)):
        sel = [f for f in given if lo <= f.n_arc < hi]
        if sel:
            label = f"{lo}-{hi - 1}" if hi < 10**9 else f"≥ {lo}"
            lines.append(
                f"| {label} | {len(sel)} | {np.mean([_covered(f) for f in sel]):.2f} "
                f"| {np.median([abs(f.radius - f.truth) / f.truth for f in sel]):.4f} |"
            )
    lines += [
        "",
        "Thresholds: what each pair (points on the hone N, signal-to-noise Z) would have done "
        "(the concavity rule t > 3 in all):",
        "",
        "| N | Z | sharp wedges given a radius | notches given a radius | hones given a radius "
        "| coverage of those |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for n_min in (5, 10, 20):
        for snr_min in (0.0, 5.0, 10.0, 20.0):
            hs = [f for f in hone if reported(f, n_min, snr_min)]
            cov = np.mean([_covered(f) for f in hs]) if hs else math.nan
            mark = " (chosen)" if (n_min, snr_min) == (N_ARC_MIN, HONE_SNR_MIN) else ""
            lines.append(
                f"| {n_min}{mark} | {snr_min:g} | {sum(reported(f, n_min, snr_min) for f in sharp)}"
                f"/{len(sharp)} | {sum(reported(f, n_min, snr_min) for f in notch)}/{len(notch)} "
                f"| {len(hs) / len(hone):.2f} | {_fmt(cov)} |"
            )
    return "\n".join(lines)


def _dip(big_r: float, depth_frac: float) -> float:
    """Depth of a notch (90° wedge) below its corners [µm]: the corners solve
    (R - d + x)² + x² = R² with d = depth_frac · R."""
    d = depth_frac * big_r
    c = big_r - d
    corner = (-c + math.sqrt(c * c + 2.0 * (big_r * big_r - c * c))) / 2.0
    return d - corner


def _fmt(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.2f}"


def examples() -> str:
    """The three cases of issue 10 item 6, fitted by the public function."""
    gen = np.random.default_rng(10)
    cases = [
        (
            "sharp wedge, no hone, σz 0",
            synthesize_edge_profile(radius_um=0.0, step_um=0.2, length_um=200.0)[0],
        ),
        ("concave notch R = 20 µm", synthesize_notched_profile(notch_radius_um=20.0, rng=gen)[0]),
        (
            "r = 0.1 µm at σz = 0.05 µm",
            synthesize_edge_profile(radius_um=0.1, noise_um=0.05, rng=gen)[0],
        ),
    ]
    lines = ["| profile | radius_um | converged | reason |", "|---|---:|---|---|"]
    for name, prof in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HonedWarning)
            try:
                est = measure_edge_radius(prof)
                lines.append(f"| {name} | {_fmt(est.radius_um)} | {est.converged} | {est.reason} |")
            except HonedError as exc:
                lines.append(f"| {name} | error | — | {exc} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="profiles per condition")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write", type=Path, help="replace the tables in this Markdown file")
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        fits = simulate(args.trials, np.random.default_rng(args.seed))
    body = (
        f"{examples()}\n\n{tables(fits)}\n\nProduced by `python -m benchmarks.edge_honesty "
        f"--trials {args.trials} --seed {args.seed}`."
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
        print(f"tables written to {args.write}")
    else:
        print(body)
    sharp_false = sum(reported(f) for f in fits if f.kind in ("sharp", "notch"))
    print(f"profiles without a hone given a radius: {sharp_false}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

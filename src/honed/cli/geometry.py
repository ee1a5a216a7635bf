"""The geometry area in ``honed demo`` (the area has no command-line verbs of its own).

``demo_sections`` fits the five circle methods to a seeded short noisy arc, runs a small Monte
Carlo of their radius bias and the known-answer suite, and writes the arc's points to
``OUT/geometry/short_arc.csv``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from honed.geometry import fit_circle
from honed.geometry.reference import run_known_answer_suite, simulate_arc_bias
from honed.io import write_table
from honed.report import Section, Text
from honed.report.geometry import circle_methods_section, known_answer_section

__all__ = ["demo_sections"]

# The demo experiment: a 60° arc, r = 50 mm, σ = 0.5 mm, 30 points, centre 1000 mm out.
RADIUS = 50.0
ARC_DEG = 60.0
SIGMA = 0.5
N_POINTS = 30
CENTER = (1000.0, 0.0)
SEED = 2000
DEMO_TRIALS = 400
DEMO_SETS = 100
METHODS = ("kasa", "pratt", "taubin", "hyper", "geometric")


def _short_arc(rng: np.random.Generator) -> np.ndarray:
    theta = np.radians(np.linspace(0.0, ARC_DEG, N_POINTS)) + np.pi / 2 - np.radians(ARC_DEG) / 2
    exact = np.asarray(CENTER) + RADIUS * np.column_stack([np.cos(theta), np.sin(theta)])
    return np.asarray(exact + rng.normal(0.0, SIGMA, exact.shape), dtype=float)


def demo_sections(out_dir: Path) -> list[Section]:
    """Geometry fits on seeded synthetic data, for ``honed demo``."""
    folder = out_dir / "geometry"
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    points = _short_arc(rng)
    write_table(folder / "short_arc.csv", {"x": points[:, 0], "y": points[:, 1]})
    fits = [fit_circle(points, method=method) for method in METHODS]
    bias = simulate_arc_bias(
        methods=METHODS,
        radius=RADIUS,
        arc_deg=ARC_DEG,
        sigma=SIGMA,
        n_points=N_POINTS,
        n_trials=DEMO_TRIALS,
        distance=float(np.linalg.norm(CENTER)),
        rng=SEED,
    )
    known = run_known_answer_suite(n_sets=DEMO_SETS, rng=0)
    intro = Text(
        "honed.geometry: Gaussian (least-squares, orthogonal-distance) fits of planes, lines, "
        "circles and spheres with standard errors, used by the probe and edge modules. Below: "
        "the five circle methods on a short noisy arc (data in "
        f"{folder / 'short_arc.csv'}), and the ISO 10360-6-style known-answer suite. The "
        "20 000-trial bias study is `python -m honed.geometry.reference arc-bias`."
    )
    return [
        Section("Geometry fits", [intro]),
        circle_methods_section(
            points,
            fits,
            true_center=CENTER,
            true_radius=RADIUS,
            sigma=SIGMA,
            arc_deg=ARC_DEG,
            bias_rows=bias,
            title=f"Five circle fits on a {ARC_DEG:g}° arc",
        ),
        known_answer_section(known, title=f"Known-answer suite ({DEMO_SETS} sets per feature)"),
    ]

"""Report sections for the geometry fits: circle methods on a short arc, known-answer table.

Renders results computed by :mod:`honed.geometry`; nothing here computes an estimate.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from honed.geometry import CircleFit
from honed.geometry.reference import ArcBiasRow, KnownAnswerRow
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Block, Figure, Pre, Section, Table, Text

__all__ = ["circle_methods_figure", "circle_methods_section", "known_answer_section"]

_COLOURS = {
    "kasa": "#cc3311",
    "pratt": "#ee7733",
    "taubin": "#009988",
    "hyper": "#33bbee",
    "geometric": "#0044aa",
}


def _radial_offset(
    fit: CircleFit, centre: np.ndarray, phi: np.ndarray, radius: float
) -> np.ndarray:
    """Where the ray from ``centre`` at angle ``phi`` meets ``fit``'s circle, minus ``radius``."""
    u = np.column_stack([np.cos(phi), np.sin(phi)])
    d = fit.center - centre
    along = u @ d
    disc = along**2 - float(d @ d) + fit.radius**2
    with np.errstate(invalid="ignore"):
        return np.where(disc >= 0, along + np.sqrt(np.maximum(disc, 0.0)) - radius, np.nan)


def circle_methods_figure(
    points: ArrayLike,
    fits: Sequence[CircleFit],
    *,
    true_center: ArrayLike,
    true_radius: float,
    bias_rows: Sequence[ArcBiasRow] = (),
) -> Figure:
    """The points with every fitted circle overlaid, unrolled, and the Monte Carlo bias.

    Panels: (a) the data and the fitted circles in the plane; (b) the same unrolled: radial
    distance from the true circle against the angle seen from its centre, where the fits'
    differences show; (c) each method's mean radius error over the Monte Carlo trials
    (omitted when ``bias_rows`` is empty).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The data [mm].
    fits : sequence of CircleFit
        One fit per method, all to ``points``.
    true_center, true_radius : array_like, float
        The circle the data were simulated from [mm].
    bias_rows : sequence of ArcBiasRow
        Monte Carlo bias per method.
    """
    pts = np.asarray(points, dtype=float)
    centre = np.asarray(true_center, dtype=float)
    ncols = 3 if bias_rows else 2
    fig, axes = new_figure(ncols, 1, width=3.3 * ncols + 0.6, height=4.2)
    plane, unrolled = axes[0], axes[1]
    # Work in the true circle's frame so a 1000 mm offset does not swamp the picture.
    rel = pts - centre
    angles = np.arctan2(rel[:, 1], rel[:, 0])
    middle = float(np.angle(np.mean(np.exp(1j * angles))))
    half = float(np.max(np.abs(np.angle(np.exp(1j * (angles - middle))))))
    phi = np.linspace(middle - 1.6 * half, middle + 1.6 * half, 300)
    plane.scatter(rel[:, 0], rel[:, 1], s=10, color="#444444", zorder=3)
    unrolled.scatter(
        np.degrees(angles),
        np.hypot(rel[:, 0], rel[:, 1]) - true_radius,
        s=10,
        color="#444444",
        zorder=3,
        label="data",
    )
    plane.plot(true_radius * np.cos(phi), true_radius * np.sin(phi), color="#999999", ls=":")
    unrolled.axhline(0.0, color="#999999", ls=":", label=f"true r = {true_radius:g} mm")
    for fit in fits:
        colour = _COLOURS.get(fit.method, "#000000")
        offset = _radial_offset(fit, centre, phi, true_radius)
        ray = true_radius + offset
        plane.plot(ray * np.cos(phi), ray * np.sin(phi), color=colour, linewidth=1.2)
        unrolled.plot(
            np.degrees(phi),
            offset,
            color=colour,
            linewidth=1.3,
            label=f"{fit.method}: r = {fit.radius:.2f}",
        )
    plane.set_aspect("equal", adjustable="datalim")
    plane.set_xlabel("x − x₀ [mm]")
    plane.set_ylabel("y − y₀ [mm]")
    plane.set_title(f"(a) {len(pts)} points, five fits")
    unrolled.set_xlabel("angle seen from the true centre [deg]")
    unrolled.set_ylabel("radial distance from true circle [mm]")
    unrolled.set_title("(b) unrolled")
    unrolled.axvspan(np.degrees(angles.min()), np.degrees(angles.max()), color="#eeeeee", zorder=0)
    unrolled.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=6.5, ncol=3)
    if bias_rows:
        bx = axes[2]
        names = [row.method for row in bias_rows]
        bias = [row.mean_bias_mm for row in bias_rows]
        err = [2 * row.bias_stderr_mm for row in bias_rows]
        colours = [_COLOURS.get(n, "#000000") for n in names]
        bx.bar(names, bias, yerr=err, color=colours, capsize=3)
        bx.axhline(0.0, color="#444444", linewidth=0.8)
        bx.set_ylabel("mean r̂ − r [mm] (± 2 s.e.)")
        bx.tick_params(axis="x", labelsize=7)
        bx.set_title(f"(c) bias, {bias_rows[0].n_trials} trials")
    return Figure(
        figure_to_svg(fig),
        caption="Five circle fits to the same short noisy arc, (a) in the plane and (b) "
        "unrolled (grey band: the data's angular range), and (c) each method's mean radius "
        "error over seeded repetitions of the experiment.",
    )


def circle_methods_section(
    points: ArrayLike,
    fits: Sequence[CircleFit],
    *,
    true_center: ArrayLike,
    true_radius: float,
    sigma: float,
    arc_deg: float,
    bias_rows: Sequence[ArcBiasRow] = (),
    title: str = "Circle fits on a short arc",
) -> Section:
    """Figure, per-method table of this sample's fits, and the Monte Carlo bias table."""
    blocks: list[Block] = [
        Text(
            f"{len(fits[0].residuals)} points on a {arc_deg:g}° arc of a circle of "
            f"radius {true_radius:g} mm, Gaussian noise σ = {sigma:g} mm in x and y, centre "
            f"{np.linalg.norm(np.asarray(true_center)):.0f} mm from the origin. Kasa's algebraic fit "
            "is pulled towards small radii on short arcs; Pratt, Taubin, Hyper and the geometric "
            "(orthogonal least-squares) fit are not."
        ),
        circle_methods_figure(
            points, fits, true_center=true_center, true_radius=true_radius, bias_rows=bias_rows
        ),
    ]
    rows = [
        [
            fit.method,
            float(fit.center[0]),
            float(fit.center[1]),
            fit.radius,
            fit.radius - true_radius,
            fit.radius_stderr,
            fit.rms,
        ]
        for fit in fits
    ]
    blocks.append(
        Table(
            ["method", "cx [mm]", "cy [mm]", "r [mm]", "r − r_true [mm]", "u(r) [mm]", "rms [mm]"],
            rows,
            caption="This sample (u(r): standard error from σ²(JᵀJ)⁻¹ of the orthogonal "
            "residuals at each estimate)",
            digits=7,
        )
    )
    if bias_rows:
        blocks.append(
            Table(
                ["method", "mean r̂ [mm]", "mean bias [mm]", "MC s.e. [mm]", "std of r̂ [mm]"],
                [
                    [
                        row.method,
                        row.mean_radius_mm,
                        row.mean_bias_mm,
                        row.bias_stderr_mm,
                        row.std_radius_mm,
                    ]
                    for row in bias_rows
                ],
                caption=f"Monte Carlo over {bias_rows[0].n_trials} seeded trials",
                digits=4,
            )
        )
    geometric = [fit for fit in fits if fit.method == "geometric"]
    if geometric:
        blocks.append(Pre(geometric[0].summary()))
    return Section(title, blocks, level=3)


def known_answer_section(
    rows: Sequence[KnownAnswerRow], *, title: str = "Known-answer suite"
) -> Section:
    """The worst deviations of every fit over the null-space reference sets."""
    table = Table(
        [
            "feature",
            "sets",
            "data",
            "worst position [mm]",
            "worst radius [mm]",
            "worst angle [rad]",
        ],
        [
            [
                row.feature,
                row.n_sets,
                row.description,
                row.worst_position_mm,
                row.worst_size_mm,
                row.worst_angle_rad,
            ]
            for row in rows
        ],
        caption="Worst deviation from the least-squares solution built into the data "
        "(requirement: 1e-9 mm, 1e-9 rad)",
        digits=2,
    )
    text = Text(
        "ISO 10360-6-style reference sets built by the null-space method: points on an exact "
        "feature, displaced along their normals by residuals orthogonal to the fit's Jacobian, "
        "so the exact feature is the least-squares solution. Centres 1000-5000 mm from the "
        "origin, random rotations, 8-80 points. Reproduce with "
        "`python -m honed.geometry.reference known-answer`."
    )
    return Section(title, [text, table], level=3)

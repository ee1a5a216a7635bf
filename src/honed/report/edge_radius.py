"""Report blocks for hone-radius fits: profile, fitted line–arc–line model, residuals."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from honed.edge.profile import Profile
from honed.edge.radius import EdgeRadius
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Figure, KeyValues, Section, Table, Text

__all__ = ["edge_radius_figure", "edge_radius_sections", "edge_radius_table"]

MAX_FIGURES = 12
"""Profiles drawn in one report (the table lists all of them)."""


def edge_radius_figure(profile: Profile, result: EdgeRadius) -> Figure:
    """Profile with the fitted model (top) and the residuals (bottom)."""
    fig, (ax, axr) = new_figure(1, 2, width=6.4, height=5.2)
    x, z = profile.x, profile.z
    used = np.asarray(result.weights) > 0
    valid = np.isfinite(z)
    ax.plot(x[valid & used], z[valid & used], ".", ms=2.0, color="0.35", label="points used")
    out = valid & ~used
    if out.any():
        ax.plot(x[out], z[out], "x", ms=3.0, color="tab:red", label="rejected (zero weight)")
    extent = float(np.ptp(x)) if x.size else 3.0 * result.radius_um
    curve = result.model_curve(extent)
    ax.plot(curve[:, 0], curve[:, 1], "-", lw=1.2, color="tab:blue", label="fitted model")
    t = result.tangent_points_um
    ax.plot(t[:, 0], t[:, 1], "o", ms=4, mfc="none", color="tab:blue", label="tangent points")
    ax.plot(*result.apex_um, "^", ms=5, color="tab:orange", label="sharp apex")
    lo, hi = float(np.nanmin(z)), float(np.nanmax(z))
    pad = 0.05 * (hi - lo + 1e-9)
    ax.set_xlim(float(x.min()), float(x.max()))
    ax.set_ylim(lo - pad, max(hi, float(result.apex_um[1])) + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("z [µm]")
    ax.set_title(
        f"{profile.source or 'profile'}: r = {result.radius_um:.3f} ± "
        f"{result.radius_stderr_um:.3f} µm, β = {result.wedge_angle_deg:.2f}°, "
        f"K = {result.k_factor:.3f}",
        fontsize=8,
    )
    ax.legend(fontsize=7, loc="lower center")
    res = np.asarray(result.residuals)
    axr.plot(x[valid & used], res[valid & used], ".", ms=2.0, color="0.35")
    if out.any():
        axr.plot(x[out], res[out], "x", ms=3.0, color="tab:red")
        spread = 6.0 * max(result.noise_um, 1e-9)
        axr.set_ylim(-spread, spread)
    axr.axhline(0.0, color="tab:blue", lw=0.8)
    axr.set_xlabel("x [µm]")
    axr.set_ylabel(f"{result.residual} residual [µm]")
    return Figure(
        figure_to_svg(fig),
        caption=(
            f"{profile.source or 'profile'}: {result.method} fit, {result.residual} residuals, "
            f"rms {result.fit_rms_um:.4f} µm, {result.n_used}/{result.n_points} points used"
        ),
    )


def edge_radius_table(files: Sequence[str], results: Sequence[EdgeRadius]) -> Table:
    """One row per profile: radius, uncertainty, wedge angle, form factors, fit quality."""
    rows: list[list[Any]] = []
    for name, r in zip(files, results, strict=True):
        rows.append(
            [
                name,
                r.radius_um,
                r.radius_stderr_um,
                r.wedge_angle_deg,
                r.delta_r_um,
                r.s_gamma_um,
                r.s_alpha_um,
                r.k_factor,
                r.fit_rms_um,
                r.n_points,
                "yes" if r.converged else "NO",
                len(r.warnings),
            ]
        )
    return Table(
        columns=[
            "file",
            "r [µm]",
            "stderr [µm]",
            "β [°]",
            "Δr [µm]",
            "Sγ [µm]",
            "Sα [µm]",
            "K",
            "rms [µm]",
            "points",
            "converged",
            "warnings",
        ],
        rows=rows,
    )


def edge_radius_sections(
    files: Sequence[str], profiles: Sequence[Profile], results: Sequence[EdgeRadius]
) -> list[Section]:
    """The ``honed edge radius`` report: a table of all profiles and figures of the first few."""
    blocks: list[Any] = []
    if results:
        first = results[0]
        blocks.append(
            Text(
                f"Method: {first.method}, {first.residual} residuals. Radius definition: "
                f"{first.radius_definition}. Form factors (Denkena): {first.form_factor_method}."
            )
        )
    blocks.append(edge_radius_table(files, results))
    for _name, prof, res in list(zip(files, profiles, results, strict=True))[:MAX_FIGURES]:
        blocks.append(edge_radius_figure(prof, res))
        if res.warnings:
            blocks.append(KeyValues({f"warning {i + 1}": w for i, w in enumerate(res.warnings)}))
    if len(results) > MAX_FIGURES:
        blocks.append(Text(f"Figures of the first {MAX_FIGURES} of {len(results)} profiles."))
    return [Section("Hone radius", blocks)]

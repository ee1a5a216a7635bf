"""Report sections for PLT calibration design (Secs. 7–8) and uncertainty (GUM, GUM S1)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from honed.probe.design import AlphaMinComparison, DesignSweep, OptimizedDesign
from honed.probe.uncertainty import PARAMETERS, UncertaintyEvaluation
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Block, Figure, KeyValues, Pre, Section, Table, Text

__all__ = [
    "alpha_min_section",
    "design_sections",
    "sweep_figure",
    "uncertainty_section",
]

_LABELS = {
    "points_per_facet": "points per facet k",
    "gamma_offset": "γ offset (Sec. 8 'threshold') [mm]",
    "gamma_range": "γ range of the readings [mm]",
    "alpha": "facet angle α [deg]",
}


def sweep_figure(sweeps: Sequence[DesignSweep]) -> Figure:
    """κ(G) (paper's and at mid stand-off) and predicted point uncertainty per parameter."""
    fig, axes = new_figure(len(sweeps), 2, width=3.0 * len(sweeps), height=5.0)
    axes = np.atleast_2d(axes).reshape(2, len(sweeps))
    for i, sw in enumerate(sweeps):
        top, bottom = axes[0, i], axes[1, i]
        top.semilogy(sw.values, sw.condition_number, "o-", label="κ(G), t at quill (paper)")
        top.semilogy(sw.values, sw.condition_number_mid, "s--", label="κ(G), t at mid stand-off")
        bottom.plot(sw.values, sw.point_uncertainty * 1e3, "o-", color="C2")
        bottom.set_xlabel(_LABELS[sw.parameter])
        if i == 0:
            top.set_ylabel("condition number")
            bottom.set_ylabel("RMS point uncertainty [µm]")
            top.legend(fontsize=7)
        if sw.parameter in ("gamma_offset",):
            top.set_xscale("symlog", linthresh=1.0)
            bottom.set_xscale("symlog", linthresh=1.0)
        bottom.set_ylim(bottom=0)
    return Figure(
        figure_to_svg(fig),
        caption="Sec. 8's four design parameters, one at a time (corner artifact, equal approach "
        "angles, readings evenly spaced). Top: κ(G) as the paper defines it and with t at the "
        "mid stand-off. Bottom: the predicted RMS uncertainty of measured points over the "
        "probe's working range — unchanged by the γ offset, which changes κ(G) by orders of "
        "magnitude.",
    )


def alpha_min_section(comparison: AlphaMinComparison, *, level: int = 3) -> Section:
    """The α_min comparison: the paper's formula vs the numerical value."""
    fig, ax = new_figure(width=5.5, height=3.2)
    ax.plot(comparison.theta_max_deg, comparison.formula_deg, "o-", label="Sec. 8 formula")
    ax.plot(comparison.theta_max_deg, comparison.numerical_deg, "s-", label="numerical")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("θ_max [deg]")
    ax.set_ylabel("α_min [deg]")
    ax.legend()
    rows = [
        [float(t), float(f), float(n), float(c), float(w)]
        for t, f, n, c, w in zip(
            comparison.theta_max_deg,
            comparison.formula_deg,
            comparison.numerical_deg,
            comparison.closed_form_deg,
            comparison.formula_worst_approach_deg,
            strict=True,
        )
    ]
    return Section(
        f"α_min from θ_max (Sec. 8), {comparison.geometry} artifact",
        [
            Text(
                "The smallest facet angle whose artifact can be oriented with every approach "
                "angle within θ_max. The paper's formula, evaluated as printed, does not give a "
                "feasible artifact: the last column is the best achievable largest approach angle "
                "of the artifact built with the formula's α."
            ),
            Table(
                [
                    "θ_max [°]",
                    "paper formula [°]",
                    "numerical [°]",
                    "closed form [°]",
                    "worst θ at formula's α [°]",
                ],
                rows,
                digits=4,
            ),
            Figure(figure_to_svg(fig), caption="α_min versus θ_max."),
        ],
        level=level,
    )


def design_sections(
    opt: OptimizedDesign,
    *,
    comparison: AlphaMinComparison | None = None,
    sweeps: Sequence[DesignSweep] = (),
    level: int = 2,
) -> list[Section]:
    """Baseline vs optimized design, α_min and the sweeps."""
    b, d = opt.baseline, opt.design
    rows = [
        ["max approach angle [°]", float(b.approach_angles_deg.max()),
         float(d.approach_angles_deg.max())],
        ["κ(G) (paper, t at quill)", b.condition_number, d.condition_number],
        ["κ(G), t at mid stand-off", b.condition_number_mid, d.condition_number_mid],
        ["RMS point uncertainty [µm]", b.point_uncertainty * 1e3, d.point_uncertainty * 1e3],
        ["largest point uncertainty [µm]", b.point_uncertainty_max * 1e3,
         d.point_uncertainty_max * 1e3],
        ["u of t at mid stand-off [µm]", b.t_mid_uncertainty * 1e3, d.t_mid_uncertainty * 1e3],
        ["u of |a| [10⁻⁶]", b.scale_uncertainty * 1e6, d.scale_uncertainty * 1e6],
    ]  # fmt: skip
    fig, ax = new_figure(width=5.5, height=3.0)
    for j in range(b.gamma.shape[0]):
        ax.plot(b.gamma[j], np.full(b.gamma.shape[1], j + 0.9), "o", color="C0", ms=4)
        ax.plot(d.gamma[j], np.full(d.gamma.shape[1], j + 1.1), "s", color="C3", ms=4)
    ax.set_yticks(range(1, b.gamma.shape[0] + 1))
    ax.set_ylabel("facet")
    ax.set_xlabel("planned reading γ [mm] (circles: baseline, squares: optimized)")
    where = f"Artifact: {opt.geometry}"
    if np.isfinite(opt.alpha_deg):
        where += (
            f", α = {opt.alpha_deg:.2f}° (α_min = {opt.alpha_min_deg:.2f}° numerically for this "
            f"geometry; Sec. 8's formula gives {opt.alpha_min_formula_deg:.2f}°)"
        )
    blocks: list[Block] = [
        Text(
            f"{where}; θ_max = {opt.theta_max_deg:.2f}°. The baseline follows Sec. 8: artifact "
            "oriented for equal approach angles, readings evenly spaced over the range. The "
            f"optimized design minimizes the '{opt.criterion}' criterion subject to "
            "θ_j ≤ θ_max."
        ),
        Table(["", "baseline", "optimized"], rows, digits=4),
        KeyValues(
            {
                "beam a, baseline (artifact frame)": ", ".join(f"{x:.4f}" for x in b.a),
                "beam a, optimized (artifact frame)": ", ".join(f"{x:.4f}" for x in d.a),
                "improvement (baseline / optimized)": opt.improvement,
                "optimizer converged": opt.converged,
            }
        ),
        Figure(figure_to_svg(fig), caption="The γ layout per facet."),
    ]
    sections = [Section("Calibration design (Secs. 7–8)", blocks, level=level)]
    if comparison is not None:
        sections.append(alpha_min_section(comparison, level=level + 1))
    if sweeps:
        sections.append(
            Section(
                "κ and predicted uncertainty versus the design parameters",
                [sweep_figure(sweeps)],
                level=level + 1,
            )  # fmt: skip
        )
    return sections


def uncertainty_section(ev: UncertaintyEvaluation, *, level: int = 2) -> Section:
    """Estimates with linear and Monte Carlo uncertainties, budget and histograms."""
    h = np.concatenate([ev.a, ev.t])
    u_lin = np.sqrt(np.diag(ev.linear.covariance))
    mc = ev.monte_carlo
    rows = []
    for i, name in enumerate(PARAMETERS):
        unit = "mm" if name.startswith("t") else "1"
        row = [f"{name} [{unit}]", float(h[i]), float(u_lin[i])]
        if mc is not None:
            row += [float(mc.stderr[i]), float(mc.interval_low[i]), float(mc.interval_high[i])]
        rows.append(row)
    cols = ["parameter", "estimate", "u linear"]
    if mc is not None:
        cols += ["u Monte Carlo", "95 % low (MC)", "95 % high (MC)"]
    budget = []
    for i, name in enumerate(PARAMETERS):
        budget.append(
            [name] + [float(np.sqrt(max(c[i, i], 0.0))) for c in ev.linear.contributions.values()]
        )
    blocks: list[Block] = [
        Text(
            f"Inputs: σ_γ = {ev.sigma_gamma * 1e3:.4g} µm ({ev.sigma_gamma_source}), σ_q = "
            f"{ev.sigma_quill * 1e3:.4g} µm per axis, artifact planes with their localization "
            "covariance. Linear: law of propagation with the exact least-squares Jacobian. "
            "Monte Carlo: GUM Supplement 1, every input drawn from its distribution."
        ),
        Table(cols, rows, digits=6),
        Table(
            ["parameter", *(f"u from {k}" for k in ev.linear.contributions)],
            budget,
            caption="Uncertainty budget (linear), by source.",
            digits=3,
        ),
        Pre(ev.summary()),
    ]
    if mc is not None:
        fig, axes = new_figure(3, 2, width=7.5, height=4.4)
        for i, ax in enumerate(np.ravel(axes)):
            x = mc.samples[:, i] - h[i]
            scale = 1e3 if i >= 3 else 1e6
            ax.hist(x * scale, bins=60, density=True, color="C0", alpha=0.6)
            grid = np.linspace(-4 * u_lin[i], 4 * u_lin[i], 200)
            pdf = np.exp(-0.5 * (grid / u_lin[i]) ** 2) / (np.sqrt(2 * np.pi) * u_lin[i])
            ax.plot(grid * scale, pdf / scale, color="C3")
            ax.set_xlabel(f"{PARAMETERS[i]} − estimate [{'µm' if i >= 3 else '10⁻⁶'}]")
            ax.set_yticks([])
        blocks.append(
            Figure(
                figure_to_svg(fig),
                caption=f"Monte Carlo distributions ({mc.trials} trials, "
                f"{mc.deviates_per_trial} random numbers per trial) against the Gaussian of the "
                "linear propagation (red).",
            )
        )
    return Section("Calibration uncertainty (GUM and GUM Supplement 1)", blocks, level=level)

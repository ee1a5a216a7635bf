"""Report sections for designed experiments: effects, ANOVA, equations, optimum plots.

Renders results computed by :mod:`honed.doe` (fits, Lenth's PSE, optima, desirability
profiles and slices); nothing here computes an estimate.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from honed.doe.designs import Design
from honed.doe.optimize import DesirabilityOptimum, DesirabilityProfile, DesirabilitySlice
from honed.doe.paper import PaperReproduction
from honed.doe.rsm import LenthResult, ResponseSurfaceFit
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Block, Figure, KeyValues, Pre, Section, Table, Text

__all__ = [
    "design_section",
    "fit_section",
    "optimum_section",
    "reproduction_section",
]


def design_section(design: Design, *, title: str = "Design") -> Section:
    """The design's runs, defining relation and aliases."""
    blocks: list[Block] = [Pre(design.summary())]
    if design.aliases:
        rows = [[k, " = ".join(v) or "—"] for k, v in design.aliases.items()]
        blocks.append(
            Table(["effect", "aliases (up to 3 letters)"], rows, caption="Alias structure")
        )
    runs: list[list[Any]] = [
        [int(r), int(s), *[float(v) for v in nat], t, lbl]
        for r, s, nat, t, lbl in zip(
            design.run,
            design.standard_order,
            design.natural,
            design.point_type,
            design.treatment,
            strict=True,
        )
    ]
    blocks.append(
        Table(["run", "std", *design.factor_names, "point", "treatment"], runs, caption="Runs")
    )
    return Section(title, blocks, level=3)


def _effects_figure(fit: ResponseSurfaceFit, lenth: LenthResult | None) -> Figure:
    fig, axes = new_figure(2, 1, width=7.6, height=3.4)
    pareto, half = axes
    F, _ = fit.term_F()
    terms = list(fit.terms[1:])
    values = np.asarray(F[1:], dtype=float)
    order = np.argsort(values)
    pareto.barh([terms[i] for i in order], values[order], color="#4477aa")
    crit = fit.anova["lack_of_fit"]["F_crit"]
    if fit.df_pure_error > 0 or fit.df_residual > 0:
        from scipy import stats

        df_err = fit.df_pure_error if fit.error_term == "pure_error" else fit.df_residual
        crit = float(stats.f.ppf(fit.level, 1, df_err))
        pareto.axvline(
            crit, color="#cc3311", linestyle="--", label=f"F(1,{df_err}) {fit.level:.0%}"
        )
        pareto.legend(loc="lower right")
    pareto.set_xscale("log")
    pareto.set_xlabel(f"F against {fit.error_term.replace('_', ' ')}")
    pareto.set_title(f"Pareto of effects: {fit.response}")
    if lenth is not None:
        mags = np.sort(np.abs(lenth.effects))
        half.scatter(lenth.half_normal_quantiles, mags, color="#4477aa", s=14)
        for q, m, name in zip(
            lenth.half_normal_quantiles, mags, lenth.half_normal_order, strict=True
        ):
            if m > lenth.margin_of_error:
                half.annotate(name, (q, m), fontsize=7, xytext=(3, 0), textcoords="offset points")
        half.axhline(lenth.margin_of_error, color="#cc3311", linestyle="--", label="Lenth ME")
        half.plot(
            [0, lenth.half_normal_quantiles[-1]],
            [0, lenth.half_normal_quantiles[-1] * lenth.pse],
            color="0.5",
            linewidth=0.8,
            label="PSE line",
        )
        half.legend(loc="upper left")
    half.set_xlabel("half-normal quantile")
    half.set_ylabel("|effect|")
    half.set_title("Half-normal plot")
    return Figure(figure_to_svg(fig), caption=f"Effects of {fit.response}")


def fit_section(
    fit: ResponseSurfaceFit,
    *,
    lenth: LenthResult | None = None,
    title: str | None = None,
    effects: bool = True,
) -> Section:
    """ANOVA, coefficients (coded and natural), the equation and (``effects``) the Pareto and
    half-normal plots of the effects."""
    F, p = fit.term_F()
    coef_rows = [
        [
            term,
            fit.coef_coded[j],
            fit.stderr[j],
            fit.natural.get(term, 0.0),
            fit.ss_term[j],
            fit.F_pure_error[j],
            fit.F_residual[j],
            p[j],
        ]
        for j, term in enumerate(fit.terms)
    ]
    anova_rows = [
        [
            source.replace("_", " "),
            row["ss"],
            row["df"],
            row["ms"],
            row["F"],
            row["p"],
            row["F_crit"],
        ]
        for source, row in fit.anova.items()
    ]
    if fit.curvature is not None:
        c = fit.curvature
        anova_rows.append(
            ["curvature (1 df)", c["ss"], c["df"], c["ms"], c["F"], c["p"], c["F_crit"]]
        )
    blocks: list[Block] = [
        Text(fit.bookkeeping()),
        Pre(fit.equation()),
        Table(
            ["term", "coded", "stderr", "natural", "SS", "F (pure error)", "F (residual)", "p"],
            coef_rows,
            caption=f"Coefficients of {fit.response} (p against {fit.error_term.replace('_', ' ')})",
            digits=5,
        ),
        Table(
            ["source", "SS", "df", "MS", "F", "p", "F crit"],
            anova_rows,
            caption=f"ANOVA of {fit.response}",
            digits=5,
        ),
        KeyValues(
            {
                "R²": fit.r_squared,
                "adjusted R²": fit.adj_r_squared,
                "predicted R² (PRESS)": fit.pred_r_squared,
                "s (residual)": fit.sigma,
            },
            digits=4,
        ),
    ]
    if effects:
        blocks.append(_effects_figure(fit, lenth))
    blocks.extend(Text(f"Warning: {w}") for w in fit.warnings)
    return Section(title or f"Response surface: {fit.response}", blocks, level=3)


def _profile_figure(profile: DesirabilityProfile) -> Figure:
    names = list(profile.values)
    fig, axes = new_figure(len(names), 1, width=1.9 * len(names) + 1.0, height=2.8)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        x = profile.values[name]
        for goal, d in profile.individual[name].items():
            ax.plot(x, d, linewidth=0.9, label=f"d({goal})")
        ax.plot(x, profile.overall[name], color="k", linewidth=1.8, label="D")
        ax.axvline(profile.point[name], color="0.4", linestyle=":")
        ax.set_xlabel(name)
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("desirability")
    axes[-1].legend(fontsize=6, loc="best")
    return Figure(
        figure_to_svg(fig), caption="Desirability profile: each factor swept through the optimum"
    )


def _slice_figure(slices: Sequence[DesirabilitySlice]) -> Figure:
    fig, axes = new_figure(len(slices), 1, width=3.3 * len(slices), height=3.2)
    axes = np.atleast_1d(axes)
    colors = ["#4477aa", "#ee6677", "#228833", "#ccbb44", "#66ccee", "#aa3377"]
    for ax, sl in zip(axes, slices, strict=True):
        X, Y = np.meshgrid(sl.x, sl.y)
        if sl.feasible.any():
            ax.contourf(X, Y, sl.feasible.astype(float), levels=[0.5, 1.5], colors=["#bbeebb"])
        for k, (name, goal) in enumerate(sl.goals.items()):
            z = sl.responses[name]
            levels = sorted(
                {goal.low, goal.high} | ({goal.target} if goal.target is not None else set())
            )
            if np.nanmin(z) < max(levels) and np.nanmax(z) > min(levels):
                cs = ax.contour(
                    X, Y, z, levels=levels, colors=colors[k % len(colors)], linewidths=0.9
                )
                ax.clabel(cs, fontsize=6, fmt=lambda v, n=name: f"{n}={v:.3g}")
        ax.plot(sl.point[sl.pair[0]], sl.point[sl.pair[1]], marker="*", color="k", markersize=9)
        ax.set_xlabel(sl.pair[0])
        ax.set_ylabel(sl.pair[1])
        ax.grid(False)
    return Figure(
        figure_to_svg(fig),
        caption="Contour overlay at the optimum (other factors held): goal limits of each "
        "response; green = every goal acceptable (D > 0); star = optimum",
    )


def optimum_section(
    optimum: DesirabilityOptimum,
    *,
    profile: DesirabilityProfile | None = None,
    slices: Sequence[DesirabilitySlice] = (),
    sources: dict[str, str] | None = None,
    title: str = "Optimum",
) -> Section:
    """The optimum, its alternatives, the response equations, contours and profile."""
    blocks: list[Block] = [Pre(optimum.summary())]
    rows: list[list[Any]] = [["optimum", optimum.overall, *optimum.factors.values()]]
    for i, alt in enumerate(optimum.alternatives, 1):
        rows.append([f"alternative {i}", alt.overall, *alt.factors.values()])
    blocks.append(
        Table(["", "D", *optimum.factors], rows, caption="Best and alternative optima", digits=5)
    )
    if sources:
        blocks.append(Pre("\n".join(f"{k} = {v}" for k, v in sources.items())))
    if slices:
        blocks.append(_slice_figure(slices))
    if profile is not None:
        blocks.append(_profile_figure(profile))
    return Section(title, blocks, level=3)


def reproduction_section(
    reproduction: PaperReproduction, *, title: str = "Paper vs honed"
) -> Section:
    """Every reproduced table of Subhas et al. (2000): paper, ours, difference."""
    blocks: list[Block] = []
    for name, rows in reproduction.tables.items():
        if rows:
            cols = list(rows[0])
            blocks.append(Table(cols, [[r[c] for c in cols] for r in rows], caption=name, digits=6))
    return Section(title, blocks, level=3)

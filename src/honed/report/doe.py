"""Report sections for designed experiments: effects, ANOVA, equations, optimum plots.

Renders results computed by :mod:`honed.doe` (fits, Lenth's PSE, optima, desirability
profiles and slices); nothing here computes an estimate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from honed.doe._format import fmt_p
from honed.doe.analysis import CanonicalAnalysis, ResponsePath
from honed.doe.designs import Design
from honed.doe.diagnostics import BoxCoxResult, ResponseDiagnostics
from honed.doe.optimize import DesirabilityOptimum, DesirabilityProfile, DesirabilitySlice
from honed.doe.paper import PaperReproduction
from honed.doe.rsm import LenthResult, ResponseSurfaceFit
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Block, Figure, KeyValues, Pre, Section, Table, Text

__all__ = [
    "analysis_section",
    "design_section",
    "fit_section",
    "optimum_section",
    "prediction_section",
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
    units = dict(getattr(design, "units", {}) or {})
    blocks.append(
        Table(
            [
                "run",
                "std",
                *[_label(n, units.get(n, "")) for n in design.factor_names],
                "point",
                "treatment",
            ],
            runs,
            caption="Runs (natural units)",
        )
    )
    return Section(title, blocks, level=3)


def _label(name: str, unit: str) -> str:
    """An axis or column label with its unit: ``v [m/min]``."""
    return f"{name} [{unit}]" if unit else name


def _effects_figure(
    fit: ResponseSurfaceFit, lenth: LenthResult | None, criterion: str = "me"
) -> Figure:
    fig, axes = new_figure(2, 1, width=7.6, height=3.4)
    pareto, half = axes
    F, _ = fit.term_F()
    terms = list(fit.terms[1:])
    values = np.asarray(F[1:], dtype=float)
    order = np.argsort(values)
    pareto.barh([terms[i] for i in order], values[order], color="#4477aa")
    if fit.df_pure_error > 0 or fit.df_residual > 0:
        from scipy import stats

        df_err = fit.df_pure_error if fit.error_term == "pure_error" else fit.df_residual
        crit = float(stats.f.ppf(fit.level, 1, df_err))
        pareto.axvline(
            crit, color="#cc3311", linestyle="--", label=f"F(1,{df_err}) {fit.level:.0%}"
        )
        pareto.legend(loc="lower right")
    pareto.set_xscale("log")
    pareto.set_xlabel(f"F against {fit.error_term.replace('_', ' ')} [-]")
    pareto.set_title(f"Pareto of effects: {fit.response}")
    ru = fit.units.get("response", "")
    if lenth is not None:
        mags = np.sort(np.abs(lenth.effects))
        margin = lenth.margin_of_error if criterion == "me" else lenth.simultaneous_margin
        half.scatter(lenth.half_normal_quantiles, mags, color="#4477aa", s=14)
        for q, m, name in zip(
            lenth.half_normal_quantiles, mags, lenth.half_normal_order, strict=True
        ):
            if m > margin:
                half.annotate(name, (q, m), fontsize=7, xytext=(3, 0), textcoords="offset points")
        half.axhline(lenth.margin_of_error, color="#cc3311", linestyle="--", label="Lenth ME")
        half.axhline(lenth.simultaneous_margin, color="#aa3377", linestyle=":", label="Lenth SME")
        half.plot(
            [0, lenth.half_normal_quantiles[-1]],
            [0, lenth.half_normal_quantiles[-1] * lenth.pse],
            color="0.5",
            linewidth=0.8,
            label="PSE line",
        )
        half.legend(loc="upper left")
    half.set_xlabel("half-normal quantile [-]")
    half.set_ylabel(_label("|effect|", ru))
    half.set_title("Half-normal plot")
    return Figure(figure_to_svg(fig), caption=f"Effects of {fit.response}")


def _diagnostics_figure(fit: ResponseSurfaceFit, diag: ResponseDiagnostics) -> Figure:
    """Normal probability, residual vs fitted, residual vs run order, leverage and Cook's D."""
    fig, axes = new_figure(2, 2, width=7.6, height=5.6)
    (normal, vs_fit), (vs_order, influence) = axes
    ru = fit.units.get("response", "")
    r = np.asarray(diag.studentized_internal, dtype=float)
    finite = np.isfinite(r)
    ordered = np.sort(r[finite])
    q = np.asarray(diag.normal_quantiles, dtype=float)[: ordered.size]
    normal.scatter(q, ordered, color="#4477aa", s=14)
    if ordered.size:
        lim = float(max(np.max(np.abs(q)), 1.0))
        normal.plot([-lim, lim], [-lim, lim], color="0.5", linewidth=0.8)
    normal.set_xlabel("normal quantile [-]")
    normal.set_ylabel("studentized residual [-]")
    normal.set_title("Normal probability")
    vs_fit.scatter(diag.fitted, r, color="#4477aa", s=14)
    vs_fit.axhline(0.0, color="0.5", linewidth=0.8)
    for band in (-3.0, 3.0):
        vs_fit.axhline(band, color="#cc3311", linestyle="--", linewidth=0.8)
    vs_fit.set_xlabel(_label(f"fitted {fit.response}", ru))
    vs_fit.set_ylabel("studentized residual [-]")
    vs_fit.set_title("Residual vs fitted")
    vs_order.plot(diag.run_order, r, marker="o", markersize=3, color="#4477aa", linewidth=0.8)
    vs_order.axhline(0.0, color="0.5", linewidth=0.8)
    vs_order.set_xlabel("run (data row order) [-]")
    vs_order.set_ylabel("studentized residual [-]")
    vs_order.set_title("Residual vs run order")
    influence.bar(diag.run_order, diag.cooks_distance, color="#4477aa", label="Cook's D")
    influence.plot(
        diag.run_order, diag.leverage, color="#ee6677", marker=".", linewidth=0.8, label="leverage"
    )
    influence.axhline(1.0, color="#cc3311", linestyle="--", linewidth=0.8)
    influence.set_xlabel("run [-]")
    influence.set_ylabel("Cook's D, leverage [-]")
    influence.set_title("Influence")
    influence.legend(fontsize=7, loc="upper right")
    return Figure(
        figure_to_svg(fig),
        caption=f"Residual diagnostics of {fit.response} (internally studentized residuals; "
        "dashed: |r| = 3 and Cook's D = 1)",
    )


def _box_cox_figure(bc: BoxCoxResult) -> Figure:
    fig, ax = new_figure(1, 1, width=4.6, height=3.0)
    ax.plot(bc.grid, bc.log_likelihood, color="#4477aa")
    cut = float(np.max(bc.log_likelihood)) - 0.5 * 3.841458820694124  # χ²(1; 0.95) / 2
    ax.axvline(bc.lam, color="k", linestyle=":", label=f"λ = {bc.lam:.3g}")
    for end in (bc.lower, bc.upper):
        if np.isfinite(end):
            ax.axvline(end, color="#cc3311", linestyle="--", linewidth=0.8)
    if bc.level == 0.95:
        ax.axhline(cut, color="0.6", linewidth=0.8)
    ax.set_xlabel("λ [-]")
    ax.set_ylabel("profile log-likelihood [-]")
    ax.legend(fontsize=7)
    return Figure(
        figure_to_svg(fig),
        caption=f"Box-Cox profile of {bc.response}: λ and its {bc.level:.0%} interval (dashed)",
    )


def _p_cell(value: Any) -> str:
    return fmt_p(value)


def fit_section(
    fit: ResponseSurfaceFit,
    *,
    lenth: LenthResult | None = None,
    lenth_criterion: str = "me",
    diagnostics: ResponseDiagnostics | None = None,
    box_cox: BoxCoxResult | str | None = None,
    notes: Sequence[str] = (),
    reduction: dict[str, Any] | None = None,
    title: str | None = None,
    effects: bool = True,
) -> Section:
    """ANOVA (overall, lack of fit, curvature, sequential and partial), coefficients (coded
    and natural, both p columns), the equation, Lenth's method, (``effects``) the Pareto and
    half-normal plots, and (given) the residual diagnostics and the Box-Cox profile.

    ``box_cox`` is a :class:`~honed.doe.diagnostics.BoxCoxResult` or the sentence saying why
    there is none; ``notes`` say where the runs came from.
    """
    units = fit.natural_units
    ru = fit.units.get("response", "")
    coef_rows = [
        [
            term,
            fit.coef_coded[j],
            fit.stderr[j],
            fit.natural.get(term, float("nan")),
            fit.natural_stderr.get(term, float("nan")),
            units.get(term, ""),
            fit.t_value[j],
            _p_cell(fit.p_value[j]),
            fit.F_pure_error[j],
            _p_cell(fit.p_pure_error[j]),
        ]
        for j, term in enumerate(fit.terms)
    ]
    anova_rows = [
        [source.replace("_", " "), row["df"], row["ss"], row["ms"], row["F"], _p_cell(row["p"])]
        for source, row in fit.anova.items()
    ]
    if fit.curvature is not None:
        c = fit.curvature
        anova_rows.append(["curvature (1 df)", c["df"], c["ss"], c["ms"], c["F"], _p_cell(c["p"])])
    blocks: list[Block] = [Text(n) for n in notes]
    blocks.append(Text(fit.bookkeeping()))
    if reduction is not None:
        blocks.append(
            Text(
                f"Reduced at alpha = {reduction['alpha']:g} ({reduction['method']}, against the "
                f"{reduction['error'].replace('_', ' ')}): dropped "
                + (", ".join(reduction["dropped"]) or "nothing")
            )
        )
    blocks += [
        Pre(fit.equation() + ("  (natural units, averaged over the blocks)" if fit.block else "")),
        Table(
            [
                "term",
                "coded",
                "SE",
                "natural",
                "SE (natural)",
                "unit (natural)",
                "t",
                "p (vs residual)",
                "F (vs pure error)",
                "p (vs pure error)",
            ],
            coef_rows,
            caption=f"Coefficients of {_label(fit.response, ru)}",
            digits=5,
        ),
        Table(
            ["source", "df", "SS", "MS", "F", "p"],
            anova_rows,
            caption=f"ANOVA of {fit.response} (lack of fit and curvature against pure error)"
            + (f"; SS in {fit.units['ss']}" if fit.units.get("ss") else ""),
            digits=5,
        ),
    ]
    for rows, caption in (
        (fit.anova_sequential, "Sequential (type I) ANOVA: FO, TWI, PQ in model order"),
        (fit.anova_partial, "Partial (type III) ANOVA: each term last"),
    ):
        if rows:
            blocks.append(
                Table(
                    [
                        "source",
                        "df",
                        "SS",
                        "MS",
                        "F (vs residual)",
                        "p (vs residual)",
                        "F (vs pure error)",
                        "p (vs pure error)",
                    ],
                    [
                        [
                            r["source"],
                            r["df"],
                            r["ss"],
                            r["ms"],
                            r["F"],
                            _p_cell(r["p"]),
                            r.get("F_pure_error"),
                            _p_cell(r.get("p_pure_error")),
                        ]
                        for r in rows
                    ],
                    caption=caption,
                    digits=5,
                )
            )
    blocks.append(
        KeyValues(
            {
                "R²": fit.r_squared,
                "adjusted R²": fit.adj_r_squared,
                "predicted R² (PRESS)": fit.pred_r_squared,
                _label("s (residual)", ru): fit.sigma,
            },
            digits=4,
        )
    )
    if lenth is not None:
        margin = lenth.margin_of_error if lenth_criterion == "me" else lenth.simultaneous_margin
        label = "ME" if lenth_criterion == "me" else "SME"
        blocks.append(
            Table(
                ["effect", _label("estimate", ru), f"active (|effect| > {label})"],
                [
                    [t, e, "yes" if abs(e) > margin else "no"]
                    for t, e in zip(lenth.names, lenth.effects, strict=True)
                ],
                caption=f"Lenth's method: PSE {lenth.pse:.4g}, ME {lenth.margin_of_error:.4g}, "
                f"SME {lenth.simultaneous_margin:.4g} ({lenth.df:.3g} df)",
                digits=5,
            )
        )
    if effects:
        blocks.append(_effects_figure(fit, lenth, lenth_criterion))
    if diagnostics is not None:
        blocks.append(_diagnostics_figure(fit, diagnostics))
        d = diagnostics
        blocks.append(
            Table(
                [
                    "run",
                    _label("fitted", ru),
                    _label("residual", ru),
                    "leverage",
                    "studentized (int.)",
                    "studentized (ext.)",
                    "Cook's D",
                ],
                [
                    [
                        i + 1,
                        d.fitted[i],
                        d.residuals[i],
                        d.leverage[i],
                        d.studentized_internal[i],
                        d.studentized_external[i],
                        d.cooks_distance[i],
                    ]
                    for i in range(d.n_runs)
                ],
                caption=f"Residual diagnostics (|t| > 3: runs "
                f"{', '.join(map(str, d.outliers)) or 'none'}; Cook's D > 1: runs "
                f"{', '.join(map(str, d.influential)) or 'none'})",
                digits=4,
            )
        )
    if isinstance(box_cox, str):
        blocks.append(Text(f"Box-Cox: not available ({box_cox})"))
    elif box_cox is not None:
        blocks.append(Text(box_cox.summary()))
        blocks.append(_box_cox_figure(box_cox))
    blocks.extend(Text(f"Warning: {w}") for w in fit.warnings)
    return Section(title or f"Response surface: {fit.response}", blocks, level=3)


def _surface_figure(
    fit: ResponseSurfaceFit, analysis: CanonicalAnalysis, path: ResponsePath
) -> Figure | None:
    """Contours of the fitted surface over the two factors that move most along the path."""
    names = list(fit.factor_names)
    if len(names) < 2:
        return None
    fu = fit.units.get("factors", {})
    last = path.rows[-1]["coded"]
    pair = sorted(names, key=lambda n: -abs(last[n]))[:2]
    i, j = names.index(pair[0]), names.index(pair[1])
    held: dict[str, float] = {
        n: 0.5 * (lo + hi) for n, lo, hi in zip(names, fit.low, fit.high, strict=True)
    }
    sp = analysis.stationary_point
    if sp is not None and analysis.inside_region:
        held.update(sp["natural"])
    span = max(1.0, float(np.max(np.abs([list(r["coded"].values()) for r in path.rows]))))
    span = min(span, 2.0)
    half = 0.5 * (fit.high - fit.low)
    mid = 0.5 * (fit.high + fit.low)
    gx = np.linspace(mid[i] - span * half[i], mid[i] + span * half[i], 41)
    gy = np.linspace(mid[j] - span * half[j], mid[j] + span * half[j], 41)
    X, Y = np.meshgrid(gx, gy)
    pts = {n: np.full(X.size, held[n]) for n in names}
    pts[pair[0]] = X.ravel()
    pts[pair[1]] = Y.ravel()
    at = dict(analysis.at)
    for name in fit.categorical:
        if name not in at:
            return None
        pts[name] = np.array([at[name]] * X.size)
    Z = fit.evaluate(pts).reshape(X.shape)
    fig, ax = new_figure(1, 1, width=5.2, height=4.0)
    cs = ax.contour(X, Y, Z, levels=12, cmap="viridis", linewidths=0.9)
    ax.clabel(cs, fontsize=6, fmt="%.4g")
    px = [r["natural"][pair[0]] for r in path.rows]
    py = [r["natural"][pair[1]] for r in path.rows]
    ax.plot(px, py, color="#cc3311", marker=".", linewidth=1.0, label="steepest path")
    if sp is not None:
        ax.plot(
            sp["natural"][pair[0]],
            sp["natural"][pair[1]],
            marker="*",
            color="k",
            markersize=10,
            linestyle="none",
            label=f"stationary point ({analysis.nature})",
        )
    ax.add_patch(
        matplotlib_rectangle(
            (float(fit.low[i]), float(fit.low[j])),
            float(fit.high[i] - fit.low[i]),
            float(fit.high[j] - fit.low[j]),
        )
    )
    ax.set_xlim(gx[0], gx[-1])
    ax.set_ylim(gy[0], gy[-1])
    ax.set_xlabel(_label(pair[0], fu.get(pair[0], "")))
    ax.set_ylabel(_label(pair[1], fu.get(pair[1], "")))
    ax.legend(fontsize=7, loc="best")
    others = [n for n in names if n not in pair]
    held_text = ", ".join(f"{n} = {held[n]:.4g}" for n in others) or "no other factor"
    return Figure(
        figure_to_svg(fig),
        caption=f"Fitted {fit.response} over {pair[0]} and {pair[1]} ({held_text}); dashed box: "
        "the coded -1..+1 region; red: path of steepest "
        + ("descent" if "descent" in path.method else "ascent"),
    )


def matplotlib_rectangle(xy: tuple[float, float], width: float, height: float) -> Any:
    """A dashed, unfilled rectangle patch (the coded design region)."""
    from matplotlib.patches import Rectangle

    return Rectangle(xy, width, height, fill=False, linestyle="--", edgecolor="0.4")


def analysis_section(
    fit: ResponseSurfaceFit,
    analysis: CanonicalAnalysis,
    path: ResponsePath,
    *,
    title: str | None = None,
) -> Section:
    """Stationary point, eigenanalysis, the steepest-ascent table and the surface's contours."""
    fu = fit.units.get("factors", {})
    ru = fit.units.get("response", "")
    blocks: list[Block] = [
        Pre(fit.equation() + "  (natural units)"),
        Text(f"Nature of the surface: {analysis.nature}"),
    ]
    sp, se = analysis.stationary_point, analysis.stationary_stderr
    if sp is not None and se is not None:
        blocks.append(
            Table(
                ["factor", "coded", "SE (coded)", "natural", "SE (natural)", "unit"],
                [
                    [
                        n,
                        sp["coded"][n],
                        se["coded"][n],
                        sp["natural"][n],
                        se["natural"][n],
                        fu.get(n, ""),
                    ]
                    for n in analysis.factor_names
                ],
                caption=f"Stationary point: {_label(fit.response, ru)} = "
                f"{analysis.stationary_response:.6g} (SE {analysis.stationary_response_stderr:.3g}); "
                f"{analysis.distance:.3g} coded units from the centre, "
                + ("inside" if analysis.inside_region else "outside")
                + " the design region",
                digits=5,
            )
        )
    if analysis.eigenvalues:
        blocks.append(
            Table(
                ["", *[f"λ{k + 1}" for k in range(len(analysis.eigenvalues))]],
                [["eigenvalue", *analysis.eigenvalues]]
                + [
                    [n, *[vec[j] for vec in analysis.eigenvectors]]
                    for j, n in enumerate(analysis.factor_names)
                ],
                caption="Eigenvalues of B (coded units; columns: eigenvectors)",
                digits=5,
            )
        )
    blocks.append(
        Table(
            [
                "distance (coded)",
                *[f"{n} (coded)" for n in path.factor_names],
                *[_label(n, fu.get(n, "")) for n in path.factor_names],
                _label("predicted", ru),
            ],
            [
                [
                    r["distance"],
                    *[r["coded"][n] for n in path.factor_names],
                    *[r["natural"][n] for n in path.factor_names],
                    r["predicted"],
                ]
                for r in path.rows
            ],
            caption=path.method,
            digits=5,
        )
    )
    figure = _surface_figure(fit, analysis, path)
    if figure is not None:
        blocks.append(figure)
    return Section(title or f"Response-surface analysis: {fit.response}", blocks, level=3)


def prediction_section(prediction: Any, *, title: str | None = None) -> Section:
    """Predictions with their confidence and prediction intervals (a table and a plot).

    ``prediction`` is a :class:`honed.workflows.doe.DoePrediction` (duck typed: ``fit``,
    ``rows()``, ``settings``).
    """
    fit = prediction.fit
    fu = fit.units.get("factors", {})
    ru = fit.units.get("response", "")
    rows = prediction.rows()
    names = list(prediction.settings)
    table = Table(
        [
            "point",
            *[_label(n, fu.get(n, "")) for n in names],
            _label("predicted", ru),
            "SE (mean)",
            "CI low",
            "CI high",
            "PI low",
            "PI high",
        ],
        [
            [
                r["point"],
                *r["settings"].values(),
                r["mean"],
                r["stderr_mean"],
                *r["confidence_interval"],
                *r["prediction_interval"],
            ]
            for r in rows
        ],
        caption=f"{fit.response} predicted with {prediction.confidence.level:.0%} confidence "
        "(CI, of the mean) and prediction (PI, of one new run) intervals",
        digits=6,
    )
    blocks: list[Block] = [Pre(fit.equation() + "  (natural units)"), table]
    if len(rows) <= 60:
        fig, ax = new_figure(1, 1, width=max(3.5, 0.35 * len(rows) + 2.0), height=3.0)
        x = np.arange(1, len(rows) + 1)
        mean = np.array([r["mean"] for r in rows])
        ci = np.array([r["confidence_interval"] for r in rows])
        pi = np.array([r["prediction_interval"] for r in rows])
        ax.errorbar(
            x,
            mean,
            yerr=[mean - pi[:, 0], pi[:, 1] - mean],
            fmt="none",
            ecolor="#bbbbbb",
            elinewidth=4,
            label="PI",
        )
        ax.errorbar(
            x,
            mean,
            yerr=[mean - ci[:, 0], ci[:, 1] - mean],
            fmt="o",
            color="#4477aa",
            capsize=3,
            label="CI",
        )
        ax.set_xticks(x)
        ax.set_xlabel("point [-]")
        ax.set_ylabel(_label(fit.response, ru))
        ax.legend(fontsize=7)
        blocks.append(Figure(figure_to_svg(fig), caption=f"Predicted {fit.response} per point"))
    return Section(title or f"Predictions: {fit.response}", blocks, level=3)


def _profile_figure(profile: DesirabilityProfile, units: Mapping[str, str] | None = None) -> Figure:
    names = list(profile.values)
    units = units or {}
    fig, axes = new_figure(len(names), 1, width=1.9 * len(names) + 1.0, height=2.8)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        x = profile.values[name]
        for goal, d in profile.individual[name].items():
            ax.plot(x, d, linewidth=0.9, label=f"d({goal})")
        ax.plot(x, profile.overall[name], color="k", linewidth=1.8, label="D")
        ax.axvline(profile.point[name], color="0.4", linestyle=":")
        ax.plot(
            profile.point[name],
            float(np.interp(profile.point[name], x, profile.overall[name])),
            marker="*",
            color="#cc3311",
            markersize=9,
            linestyle="none",
        )
        ax.set_xlabel(_label(name, units.get(name, "")))
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("desirability [-]")
    axes[-1].legend(fontsize=6, loc="best")
    return Figure(
        figure_to_svg(fig),
        caption="Desirability profile: each factor swept through the optimum (star: optimum)",
    )


def contour_label(name: str, value: float, unit: str = "") -> str:
    """A contour line's label: ``MRR = 2832 mm^3/min``, ``Ra = 0.4 µm`` (at least four
    significant digits, every integer digit kept: no ``2.83e+03``).

    Examples
    --------
    >>> contour_label("MRR", 2831.7, "mm^3/min"), contour_label("Ra", 0.4, "µm")
    ('MRR = 2832 mm^3/min', 'Ra = 0.4 µm')
    >>> contour_label("T", 12345.6), contour_label("y", 0.000123456)
    ('T = 12346', 'y = 0.0001235')
    """
    from honed.doe._format import fmt_number

    v = float(value)
    digits = 4
    if np.isfinite(v) and 1 <= abs(v) < 1e6:
        digits = max(4, int(np.floor(np.log10(abs(v)))) + 1)
    text = fmt_number(v, digits)
    if "e" in text and np.isfinite(v) and 1e-4 <= abs(v) < 1e6:
        text = f"{v:.{max(0, digits - 1 - int(np.floor(np.log10(abs(v)))))}f}".rstrip("0")
        text = text.rstrip(".")
    return f"{name} = {text}" + (f" {unit}" if unit else "")


def _region_lines(
    ax: Any,
    sl: DesirabilitySlice,
    region: Mapping[str, Any] | None,
    bounds: Mapping[str, tuple[float, float]] | None,
) -> bool:
    """Draw the region's sphere (its section through the slice plane) and its factor
    constraints as dashed lines; True when something was drawn."""
    if not region:
        return False
    from honed.doe.optimize import parse_constraint

    names = list(sl.point)
    a, b = sl.pair
    lo = {a: float(sl.x[0]), b: float(sl.y[0])}
    hi = {a: float(sl.x[-1]), b: float(sl.y[-1])}
    drawn = False
    rho = region.get("sphere")
    if rho is not None and bounds:
        rest = 0.0
        for n in names:
            if n in sl.pair:
                continue
            low, high = bounds[n]
            rest += ((sl.point[n] - 0.5 * (low + high)) / (0.5 * (high - low))) ** 2
        r2 = float(rho) ** 2 - rest
        if r2 > 0:
            t = np.linspace(0.0, 2.0 * np.pi, 181)
            mid = {n: 0.5 * (lo[n] + hi[n]) for n in sl.pair}
            half = {n: 0.5 * (hi[n] - lo[n]) for n in sl.pair}
            r = np.sqrt(r2)
            ax.plot(
                mid[a] + half[a] * r * np.cos(t),
                mid[b] + half[b] * r * np.sin(t),
                color="k",
                linestyle="--",
                linewidth=0.9,
            )
            drawn = True
    for text in region.get("constraints", []):
        try:
            con = parse_constraint(str(text), names)
        except Exception:  # a constraint on responses: its feasibility shows in the shading
            continue
        ca, cb = con.factors.get(a, 0.0), con.factors.get(b, 0.0)
        bound = con.bound - sum(c * sl.point[n] for n, c in con.factors.items() if n not in sl.pair)
        if ca == 0.0 and cb == 0.0:
            continue
        if abs(cb) >= abs(ca):
            xs = np.array([lo[a], hi[a]])
            ys = (bound - ca * xs) / cb
        else:
            ys = np.array([lo[b], hi[b]])
            xs = (bound - cb * ys) / ca
        ax.plot(xs, ys, color="#aa3377", linestyle="--", linewidth=0.9)
        drawn = True
    ax.set_xlim(lo[a], hi[a])
    ax.set_ylim(lo[b], hi[b])
    return drawn


def _slice_figure(
    slices: Sequence[DesirabilitySlice],
    units: Mapping[str, str] | None = None,
    region: Mapping[str, Any] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> Figure:
    units = units or {}
    fig, axes = new_figure(len(slices), 1, width=3.3 * len(slices), height=3.2)
    axes = np.atleast_1d(axes)
    colors = ["#4477aa", "#ee6677", "#228833", "#ccbb44", "#66ccee", "#aa3377"]
    drawn = False
    for ax, sl in zip(axes, slices, strict=True):
        X, Y = np.meshgrid(sl.x, sl.y)
        if sl.feasible.any():
            ax.contourf(X, Y, sl.feasible.astype(float), levels=[0.5, 1.5], colors=["#bbeebb"])
        for k, (name, goal) in enumerate(sl.goals.items()):
            z = sl.responses[name]
            levels = sorted(
                {goal.low, goal.high} | ({goal.target} if goal.target is not None else set())
            )
            levels = [v for v in levels if np.isfinite(v)]
            if levels and np.nanmin(z) < max(levels) and np.nanmax(z) > min(levels):
                unit = units.get(name, "")
                cs = ax.contour(
                    X, Y, z, levels=levels, colors=colors[k % len(colors)], linewidths=0.9
                )
                ax.clabel(
                    cs,
                    fontsize=6,
                    fmt=lambda v, n=name, u=unit: contour_label(n, v, u),
                )
        drawn |= _region_lines(ax, sl, region, bounds)
        ax.plot(sl.point[sl.pair[0]], sl.point[sl.pair[1]], marker="*", color="k", markersize=9)
        ax.set_xlabel(_label(sl.pair[0], units.get(sl.pair[0], "")))
        ax.set_ylabel(_label(sl.pair[1], units.get(sl.pair[1], "")))
        ax.grid(False)
    return Figure(
        figure_to_svg(fig),
        caption="Contour overlay at the optimum (other factors held): goal limits of each "
        "response; green = every goal acceptable (D > 0); star = optimum"
        + (
            "; dashed: the search region (black: the sphere's section, purple: linear constraints)"
            if drawn
            else ""
        ),
    )


def optimum_section(
    optimum: DesirabilityOptimum,
    *,
    profile: DesirabilityProfile | None = None,
    slices: Sequence[DesirabilitySlice] = (),
    sources: dict[str, str] | None = None,
    title: str = "Optimum",
    units: Mapping[str, str] | None = None,
    recommendation: str | None = None,
    factors: Mapping[str, tuple[float, float]] | None = None,
) -> Section:
    """The optimum, its alternatives, the response equations, contours and profile.

    ``units`` (factor and response name -> unit) label the tables and axes; ``factors``
    (name -> (low, high)) codes the sphere of the optimum's region for the contour overlay;
    ``recommendation`` is the shop-terms text of the optimum (settings with units, predicted
    responses with their intervals), shown instead of the optimizer's own summary.
    """
    units = dict(units or {})
    blocks: list[Block] = [Pre(recommendation or optimum.summary())]
    rows: list[list[Any]] = [["optimum", optimum.overall, *optimum.factors.values()]]
    for i, alt in enumerate(optimum.alternatives, 1):
        rows.append([f"alternative {i}", alt.overall, *alt.factors.values()])
    blocks.append(
        Table(
            ["", "D", *[_label(n, units.get(n, "")) for n in optimum.factors]],
            rows,
            caption="Best and alternative optima",
            digits=5,
        )
    )
    if sources:
        blocks.append(Pre("\n".join(f"{k} = {v}" for k, v in sources.items())))
    if slices:
        blocks.append(_slice_figure(slices, units, optimum.region, factors))
    if profile is not None:
        blocks.append(_profile_figure(profile, units))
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

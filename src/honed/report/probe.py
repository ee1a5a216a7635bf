"""Report sections for the probe calibration (Smith & Zheng): residuals, approach angles, Tables 1–4."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from honed.probe.calibrate import ProbeCalibration
from honed.probe.localize import Localization
from honed.probe.metrology import CalibrationBudget
from honed.probe.model import Measurements
from honed.probe.performance import PerformanceTest
from honed.probe.qualify import QualificationRecord
from honed.probe.simulate import TABLE1, Experiment
from honed.probe.sphere import SphereLocalization
from honed.probe.validate import Validation, ValidationUncertainty
from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import Block, Figure, KeyValues, Pre, Section, Table, Text

__all__ = [
    "PAPER_TABLES",
    "budget_section",
    "calibration_section",
    "experiment_sections",
    "localization_section",
    "outlier_table",
    "performance_section",
    "qualification_section",
    "qualification_sheet",
    "sphere_localization_section",
    "studentized_figure",
    "validation_section",
    "validation_uncertainty_section",
    "write_qualification_sheet",
]

#: Tables 2–4 of Smith & Zheng (facets 1–3): ε_n [1e-3 rad], ε_d [mm], ε_r [mm].
PAPER_TABLES: dict[str, dict[str, tuple[float, float, float]]] = {
    "eps_n_mrad": {"plt-a": (0.76, 3.21, 1.07), "plt-b": (0.37, 0.34, 0.41)},
    "eps_d_mm": {"plt-a": (3.328, -0.203, 3.296), "plt-b": (-0.006, -0.013, -0.021)},
    "eps_r_mm": {
        "plt-a": (0.119, 0.401, 0.133),
        "plt-b": (0.019, 0.010, 0.018),
        "touch": (0.005, 0.006, 0.007),
    },
}


def _residual_figure(cal: ProbeCalibration, measurements: Measurements) -> Figure:
    sphere = cal.artifact == "sphere"
    fig, ax = new_figure(width=6.4, height=3.4)
    groups = [None] if sphere else [int(f) for f in np.unique(measurements.facet)]
    for f in groups:
        sel = np.ones(measurements.n_points, bool) if f is None else measurements.facet == f
        ax.plot(
            measurements.gamma[sel],
            cal.residuals[sel] * 1e3,
            "o",
            markersize=3,
            label="sphere" if f is None else f"facet {f}",
        )
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    ax.set_xlabel("reading γ [mm]")
    ax.set_ylabel("residual δ [µm]")
    ax.legend(fontsize=7)
    what = (
        "r_i = |P_q + t + γ a − c| − R (orthogonal distance to the sphere)"
        if sphere
        else "δ_ij = n_j·(P_q + t + γ a) − d_j (Eq. 4) per facet"
    )
    return Figure(figure_to_svg(fig), caption=f"Calibration residuals {what}.")


def studentized_figure(cal: ProbeCalibration) -> Figure:
    """Studentized residual of every reading against its data row, with the outlier limit.

    Flagged readings are drawn as red crosses and labelled with their data row (the
    ``index`` of ``outliers``).
    """
    data = cal.residual_data()
    fig, ax = new_figure(width=6.4, height=3.2)
    keep = ~data.flagged
    ax.plot(data.index[keep], data.studentized[keep], "o", markersize=3, color="#1f5fa8",
            label="reading")  # fmt: skip
    if np.any(data.flagged):
        ax.plot(data.index[data.flagged], data.studentized[data.flagged], "x", markersize=7,
                markeredgewidth=1.6, color="#b3261e", label="flagged outlier")  # fmt: skip
        for i, z in zip(data.index[data.flagged], data.studentized[data.flagged], strict=True):
            if np.isfinite(z):
                ax.annotate(str(int(i)), (float(i), float(z)), textcoords="offset points",
                            xytext=(4, 4), fontsize=7, color="#b3261e")  # fmt: skip
    if np.isfinite(data.critical):
        for sign in (1.0, -1.0):
            ax.axhline(sign * data.critical, color="#b3261e", linestyle="--", linewidth=0.9,
                       label="outlier limit" if sign > 0 else None)  # fmt: skip
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    ax.set_xlabel("reading (data row of the readings file)")
    ax.set_ylabel("studentized residual [1]")
    ax.legend(fontsize=7)
    limit = (
        f"±{data.critical:.3g}, the Bonferroni limit at α = {cal.outlier_alpha:g} per calibration"
        if np.isfinite(data.critical)
        else "no test possible (no degrees of freedom or exact data)"
    )
    return Figure(
        figure_to_svg(fig),
        caption=f"Studentized residuals per reading ({data.statistic or 'externally studentized'}"
        f"); outlier limit {limit}; flagged readings are red crosses labelled by data row.",
    )


def outlier_table(cal: ProbeCalibration) -> Table:
    """The flagged readings: data row, facet, residual [µm], studentized, leverage, weight."""
    sphere = cal.artifact == "sphere"
    return Table(
        ["data row", "facet", "residual [µm]", "studentized [1]", "leverage [1]", "weight [1]"],
        [
            [
                o.index,
                "-" if sphere or o.facet is None else o.facet,
                o.residual * 1e3,
                o.studentized,
                o.leverage,
                o.weight,
            ]  # fmt: skip
            for o in cal.outliers
        ],
        caption=(
            f"Readings flagged by the outlier test (loss {cal.loss}, α = {cal.outlier_alpha:g}); "
            "the data row is the 1-based row of the readings file, header not counted."
        ),
        digits=4,
    )


def _sphere_block(cal: Any) -> KeyValues:
    u_c = np.sqrt(np.clip(np.diag(cal.covariance[3:, 3:] - cal.covariance_readings[3:, 3:]),
                          0.0, None))  # fmt: skip
    angles = np.asarray(cal.approach_angles_deg, dtype=float)
    return KeyValues(
        {
            "centre c [mm]": ", ".join(f"{v:.6f}" for v in cal.center),
            "u(t) from the centre and radius [µm]": ", ".join(f"{v * 1e3:.3g}" for v in u_c),
            f"radius R [mm] ({cal.radius_mode})": f"{cal.radius:.6f}",
            "u(R) [µm]": cal.radius_stderr * 1e3,
            "certified radius [mm]": f"{cal.certified_radius:.6f}",
            "approach angles [deg]": f"{np.min(angles):.2f} … {np.max(angles):.2f}",
        },
        caption="Reference sphere: the centre (touch-probed; t − c is what the readings "
        "determine, so u(c) adds to u(t)) and the radius used, with standard uncertainties.",
    )


def _planes_blocks(cal: Any) -> list[Block]:
    rows = [
        [
            p.facet,
            p.role,
            p.n_points,
            ", ".join(f"{v:+.7f}" for v in p.normal),
            ", ".join(f"{v:.2g}" for v in p.normal_stderr),
            p.offset,
            p.offset_stderr * 1e3,
            p.residual_rms * 1e3,
        ]
        for p in cal.planes
    ]
    blocks: list[Block] = [
        Table(
            [
                "facet",
                "role",
                "k",
                "normal n [1]",
                "u(n) [1]",
                "d [mm]",
                "u(d) [µm]",
                "rms [µm]",
            ],  # fmt: skip
            rows,
            caption="Facet planes n·x = d estimated with the probe (offsets in the gauge of "
            "the result: see the gauge freedoms), with standard uncertainties.",
            digits=9,
        )
    ]
    blocks.extend(Text(f"Gauge: {g}") for g in cal.gauge_freedoms)
    C = np.asarray(cal.t_covariance_determined, dtype=float)
    determined = [
        [
            ", ".join(f"{v:+.4f}" for v in d),
            float(d @ cal.t),
            float(np.sqrt(max(float(d @ C @ d), 0.0))) * 1e3,
        ]  # fmt: skip
        for d in np.asarray(cal.determined_directions, dtype=float).reshape(-1, 3)
    ]
    if determined:
        blocks.append(
            Table(
                ["direction [1]", "t along it [mm]", "u [µm]"],
                determined,
                caption="What the references determine of t: its components along these "
                "directions (the known facets' normals), with standard uncertainties.",
                digits=9,
            )
        )
    return blocks


def calibration_section(
    cal: ProbeCalibration,
    measurements: Measurements | None = None,
    *,
    title: str = "PLT probe calibration",
    level: int = 2,
) -> Section:
    """Estimates with uncertainties, conditioning, the artifact (facets, sphere or fitted
    planes), residual plots per reading and the outlier table."""
    t_err = ", ".join("not determined" if not np.isfinite(v) else f"{v * 1e3:.3g}"
                      for v in cal.t_stderr)  # fmt: skip
    values: dict[str, Any] = {
        "artifact": cal.artifact,
        "method": cal.method,
        "loss": f"{cal.loss} ({cal.covariance_type} covariance)",
        "t [mm]": ", ".join(f"{v:.6f}" for v in cal.t),
        "u(t) [µm]": t_err,
        "a [1]": ", ".join(f"{v:.8f}" for v in cal.a),
        "u(a) [1]": ", ".join(f"{v:.2g}" for v in cal.a_stderr),
        "|a| (scale) [1]": f"{cal.scale:.8f} ± {cal.scale_stderr:.2g}",
        "residual rms [µm]": cal.residual_rms * 1e3,
        "readings": cal.n_points,
        "outliers flagged": len(cal.outliers),
        "calibration point uncertainty [µm]": cal.point_uncertainty * 1e3,
        "rank": cal.rank,
        "κ(G), t at the quill (Sec. 8) [1]": cal.condition_number,
        "κ(G), t at the mid stand-off [1]": cal.condition_number_mid,
    }
    if cal.loss != "linear":
        values["robust scale σ̂ [µm]"] = cal.robust_scale * 1e3
    blocks: list[Block] = [
        KeyValues(values, caption="Calibration parameters (Eq. 2) with standard uncertainties.")
    ]
    if cal.artifact == "sphere":
        blocks.append(_sphere_block(cal))
    elif cal.artifact == "unknown-planes":
        blocks.extend(_planes_blocks(cal))
    if cal.facets:
        blocks.append(
            Table(
                [
                    "facet",
                    "k",
                    "rms [µm]",
                    "range [µm]",
                    "approach θ [deg]",
                    "|n·a| (Eq. 16)",
                    "γ min [mm]",
                    "γ max [mm]",
                ],  # fmt: skip
                [
                    [
                        f.facet,
                        f.n_points,
                        f.residual_rms * 1e3,
                        f.residual_range * 1e3,
                        f.approach_angle_deg,
                        f.sensitivity,
                        f.gamma_min,
                        f.gamma_max,
                    ]  # fmt: skip
                    for f in cal.facets
                ],
                caption="Residuals and approach angles θ_j = acos(n_j·(−â)) per facet.",
                digits=5,
            )
        )
    if measurements is not None:
        blocks.append(_residual_figure(cal, measurements))
    if cal.studentized_residuals is not None:
        blocks.append(studentized_figure(cal))
    if cal.outliers:
        blocks.append(outlier_table(cal))
    else:
        blocks.append(Text(f"No reading was flagged by the outlier test (loss {cal.loss})."))
    blocks.extend(Text(f"Warning: {w}") for w in cal.warnings)
    return Section(title, blocks, level=level)


def qualification_section(
    record: QualificationRecord, *, title: str = "Qualification", level: int = 2
) -> Section:
    """The record's identifiers, each limit with pass/fail, and the verdict."""
    blocks: list[Block] = [
        KeyValues(
            {
                **{k: v if v is not None else "-" for k, v in record.identifiers.items()},
                "created": record.created,
                "uncertainty basis": record.uncertainty_basis,
                "verdict": record.verdict,
            },
            caption="Qualification record (the sheet of --sheet prints it on one A4 page).",
        )
    ]
    if record.checks:
        blocks.append(
            Table(
                ["limit", "key", "value", "limit value", "unit", "result"],
                [
                    [
                        c.label,
                        c.key,
                        c.value,
                        c.limit,
                        c.unit,
                        ("pass" if c.passed else "FAIL") + (f" ({c.note})" if c.note else ""),
                    ]  # fmt: skip
                    for c in record.checks
                ],
                caption="Each limit of LIMITS.toml: passes when the value is at most the limit.",
                digits=5,
            )
        )
    blocks.extend(Text(f"Warning: {w}") for w in record.warnings)
    return Section(title, blocks, level=level)


def localization_section(
    loc: Localization, *, title: str = "Artifact localization", level: int = 2
) -> Section:
    """Facet planes from touch points with their uncertainties."""
    rows = [
        [
            f.facet,
            f.n_points,
            *(float(v) for v in f.normal),
            f.offset,
            f.offset_stderr * 1e3,
            f.residual_range * 1e3,
        ]
        for f in loc.facets
    ]
    blocks: list[Block] = [
        Table(
            ["facet", "k", "nx", "ny", "nz", "d [mm]", "u(d) [µm]", "range [µm]"],
            rows,
            caption=f"Planes n·x = d, tip radius {loc.tip_radius:g} mm compensated (Eq. 1).",
            digits=9,
        )
    ]
    blocks.extend(Text(f"Warning: {w}") for w in loc.warnings)
    return Section(title, blocks, level=level)


def sphere_localization_section(
    loc: SphereLocalization, *, title: str = "Reference sphere localization", level: int = 2
) -> Section:
    """Centre and radius of a reference sphere from touch points, with uncertainties."""
    art = loc.artifact
    blocks: list[Block] = [
        KeyValues(
            {
                "centre c [mm]": ", ".join(f"{v:.6f}" for v in art.center),
                "u(c) [µm]": ", ".join(f"{v * 1e3:.3g}" for v in art.center_stderr),
                f"radius R [mm] ({loc.radius_mode})": f"{art.radius:.6f}",
                "u(R) [µm]": art.radius_stderr * 1e3,
                "touch points": loc.n_points,
                "residual rms [µm]": loc.residual_rms * 1e3,
                "noise estimate [µm]": loc.sigma * 1e3,
                "loss": loc.loss,
                "tip radius r_T [mm]": loc.tip_radius,
            },
            caption="Tip centres on the sphere of radius R + r_T about c (Eq. 1 for a sphere).",
        )
    ]
    if loc.outliers:
        blocks.append(
            Table(
                ["data row", "residual [µm]", "studentized [1]", "leverage [1]", "weight [1]"],
                [
                    [o.index, o.residual * 1e3, o.studentized, o.leverage, o.weight]
                    for o in loc.outliers
                ],  # fmt: skip
                caption="Touch points flagged by the outlier test (data row of the touch file).",
                digits=4,
            )
        )
    blocks.extend(Text(f"Warning: {w}") for w in loc.warnings)
    return Section(title, blocks, level=level)


def validation_section(
    val: Validation,
    *,
    probe: str | None = None,
    touch_range: Sequence[float] | None = None,
    title: str = "Validation against reference planes",
    level: int = 2,
) -> Section:
    """ε_n, ε_d, ε_r per facet (Tables 2–4), both plane fits, with the paper's values."""
    facets = [int(f) for f in val.facet]
    blocks: list[Block] = []
    comps = [c for c in (val.lambda_method, val.orthogonal) if c is not None]
    for key, label, scale, attr in (
        ("eps_n_mrad", "Table 2: ε_n = acos(n_p·n_ideal) [1e-3 rad] (Eq. 26)", 1e3, "eps_n_rad"),
        ("eps_d_mm", "Table 3: ε_d = d_ideal − d_p [mm] (Eq. 27)", 1.0, "eps_d"),
        ("eps_r_mm", "Table 4: ε_r = range(d_p − n_p·P_i) [mm] (Eq. 28)", 1.0, "eps_r"),
    ):
        rows: list[list[object]] = []
        for comp in comps:
            values = getattr(comp, attr) * scale
            rows.append([f"honed, {comp.method} fit", *(float(v) for v in values)])
        if key == "eps_r_mm" and touch_range is not None:
            rows.append(["honed, touch probe", *(float(v) for v in touch_range)])
        if probe is not None and len(facets) == 3:
            for name, values_paper in PAPER_TABLES[key].items():
                if name == probe or (key == "eps_r_mm" and name == "touch"):
                    rows.append([f"paper, {name.upper().replace('-', '_')}", *values_paper])
        blocks.append(Table(["", *(f"facet {f}" for f in facets)], rows, caption=label, digits=4))
    blocks.extend(Text(f"Warning: {w}") for w in val.warnings)
    return Section(title, blocks, level=level)


def performance_section(
    results: dict[str, PerformanceTest],
    *,
    title: str = "Probe performance (Table 1)",
    level: int = 3,
) -> Section:
    """ROR, SDR, ABL of angle-block scans next to Table 1."""
    rows: list[list[object]] = []
    for name, r in results.items():
        paper = TABLE1.get(name)
        rows.append(
            [
                name,
                r.ror_um,
                paper["ror_um"] if paper else None,
                r.sdr_um,
                paper["sdr_um"] if paper else None,
                r.abl_arcmin,
                paper["abl_arcmin"] if paper else None,
            ]
        )
    return Section(
        title,
        [
            Table(
                [
                    "probe",
                    "ROR [µm]",
                    "paper",
                    "SDR [µm]",
                    "paper",
                    "ABL [arcmin]",
                    "paper",
                ],
                rows,
                caption=(
                    "Line fit to a simulated 5-arcmin angle-block scan (100 points over 20 mm) "
                    "with the SDR of Table 1 as reading noise; ABL of a noise-only probe is "
                    "statistical, the paper's PLT_A value reflects systematic errors."
                ),
                digits=4,
            )
        ],
        level=level,
    )


def experiment_sections(exp: Experiment, *, level: int = 3) -> list[Section]:
    """The simulated nine-step validation: localization, calibration, Tables 2–4."""
    name = exp.probe.upper().replace("-", "_")
    intro = Section(
        f"Simulated experiment, {name}",
        [
            Text(
                f"Three-facet artifact, α = {exp.body_calibration.facet_angle_deg:g}°, "
                f"{exp.measurements_calibration.n_points} PLT readings at each position, reading "
                f"noise {exp.noise_gamma * 1e3:g} µm (SDR of Table 1), touch-probe noise "
                f"{exp.noise_touch * 1e3:g} µm, seed {exp.seed}. True t = "
                f"{np.round(exp.t_true, 4).tolist()} mm, a = {np.round(exp.a_true, 6).tolist()}."
            ),
            Pre(exp.calibration.summary()),
        ],
        level=level,
    )
    return [
        intro,
        calibration_section(
            exp.calibration,
            exp.measurements_calibration,
            title=f"Calibration (step 4), {name}",
            level=level + 1,
        ),
        validation_section(
            exp.validation,
            probe=exp.probe,
            touch_range=[f.residual_range for f in exp.localization_validation.facets],
            title=f"Validation (step 9), {name}",
            level=level + 1,
        ),
    ]


# ------------------------------------------------------------------ metrology (issue 13)


def budget_section(
    budget: CalibrationBudget, *, title: str = "Uncertainty budget (GUM)", level: int = 2
) -> Section:
    """One GUM budget table per calibration quantity, then GUM against GUM-S1 (JCGM 101, 8.2)."""
    blocks: list[Block] = []
    for q, b in budget.budgets.items():
        mm = b.unit == "mm"
        scale, unit = (1e3, "µm") if mm else (1e6, "10⁻⁶")
        shares = b.shares()
        rows: list[list[object]] = [
            [
                c.name,
                c.kind,
                c.standard_uncertainty,
                c.unit,
                c.sensitivity,
                c.contribution * scale,
                c.dof,
                f"{shares[c.name]:.1%}",
            ]
            for c in b.components
        ]
        rows.append(["combined u_c", "", None, "", None, b.combined_uncertainty * scale,
                     b.effective_dof, "100%"])  # fmt: skip
        rows.append([f"expanded U (k = {b.coverage_factor:.3g})", "", None, "", None,
                     b.expanded_uncertainty * scale, None, ""])  # fmt: skip
        blocks.append(
            Table(
                ["input x_i", "type", "u(x_i)", "unit", "c_i", f"u_i(y) [{unit}]", "ν_i", "share"],
                rows,
                caption=f"{q} = {b.estimate:.9g} {b.unit}: u_c = {b.combined_uncertainty * scale:.4g} "
                f"{unit}, ν_eff = {b.effective_dof:.1f}, U = {b.expanded_uncertainty * scale:.4g} {unit}",
                digits=4,
            )
        )
    if budget.comparison:
        mc = budget.monte_carlo
        blocks.append(
            Table(
                [
                    "quantity",
                    "u GUM",
                    "u MC",
                    "GUM low",
                    "MC low",
                    "GUM high",
                    "MC high",
                    "δ",
                    "validated",
                ],  # fmt: skip
                [
                    [
                        c.quantity,
                        c.u_gum,
                        c.u_mc,
                        c.gum_low,
                        c.mc_low,
                        c.gum_high,
                        c.mc_high,
                        c.tolerance,
                        c.validated,
                    ]  # fmt: skip
                    for c in budget.comparison
                ],
                caption=(
                    f"GUM (law of propagation) against the Monte Carlo of GUM-S1 with the same "
                    f"inputs ({mc.trials if mc else 0} trials): the GUM interval is validated when "
                    "both ends are within δ = ½·10^l of the Monte Carlo's (u = c·10^l to two "
                    "digits; JCGM 101, 8.2)."
                ),
                digits=6,
            )
        )
    blocks.extend(Text(f"Warning: {w}") for w in budget.warnings)
    return Section(title, blocks, level=level)


def validation_uncertainty_section(
    ex: ValidationUncertainty,
    *,
    title: str = "Are the validation errors explained by U?",
    level: int = 3,
) -> Section:
    """ε_d against U(ε_d) (E_n) and ε_n against its bound, per facet, with the budgets."""
    rows = [
        [
            int(f),
            ex.eps_d[j] * 1e3,
            ex.expanded_eps_d[j] * 1e3,
            ex.en[j],
            bool(ex.explained_d[j]),
            ex.lever_arm[j],
            ex.eps_n_rad[j] * 1e3,
            ex.eps_n_bound_rad[j] * 1e3,
            bool(ex.explained_n[j]),
        ]
        for j, f in enumerate(ex.facet)
    ]
    blocks: list[Block] = [
        Table(
            [
                "facet",
                "ε_d [µm]",
                "U(ε_d) [µm]",
                "E_n",
                "explained",
                "lever arm [mm]",
                "ε_n [10⁻³ rad]",
                "bound [10⁻³ rad]",
                "explained",
            ],  # fmt: skip
            rows,
            caption=(
                "E_n = |ε_d|/U(ε_d); U from a GUM budget of the calibration covariance, the PLT "
                "plane fit at the validation position and the touch-probe reference plane. "
                "ε_d is a distance from the CMM origin: a tilt uncertainty moves it by the tilt "
                "times the lever arm, so U(ε_d) is far larger than u(t)."
            ),
            digits=4,
        )
    ]
    for b in ex.budgets:
        blocks.append(Pre(b.table(scale=1e3, unit="um")))
    return Section(title, blocks, level=level)


_SHEET_ENV = None


def qualification_sheet(record: QualificationRecord) -> str:
    """The one-page qualification record as HTML (A4, printable: @page and print CSS).

    Everything on the page is also in ``record.to_dict()``.
    """
    global _SHEET_ENV
    import jinja2

    import honed

    if _SHEET_ENV is None:
        _SHEET_ENV = jinja2.Environment(
            loader=jinja2.PackageLoader("honed.report", "templates"),
            autoescape=True,
            undefined=jinja2.StrictUndefined,
            trim_blocks=True,
            lstrip_blocks=True,
        )
    return _SHEET_ENV.get_template("qualification.html.j2").render(
        r=record, res=record.results, version=honed.__version__
    )


def write_qualification_sheet(record: QualificationRecord, path: str | os.PathLike[str]) -> Path:
    """Write :func:`qualification_sheet` atomically (temporary name, then rename)."""
    from honed.io.atomic import open_atomic

    target = Path(path)
    with open_atomic(target) as handle:
        handle.write(qualification_sheet(record))
    return target

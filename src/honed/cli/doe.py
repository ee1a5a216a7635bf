"""``honed doe``: designs, response-surface fits, desirability optimization (Subhas et al.)."""

from __future__ import annotations

import io
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer

from honed.cli._common import (
    JsonOption,
    QuietOption,
    ReportOption,
    SchedulerOption,
    emit,
    relay_warnings,
    write_text_atomic,
)
from honed.doe import paper
from honed.doe.designs import (
    Design,
    design_box_behnken,
    design_central_composite,
    design_fractional_factorial,
)
from honed.doe.optimize import (
    DesirabilityOptimum,
    optimize_desirability,
    profile_desirability,
    slice_desirability,
)
from honed.doe.rsm import MODELS, ResponseSurfaceFit, fit_response_surface, reduce_response_surface
from honed.errors import HonedWarning, InputError
from honed.io.doe import (
    PAPER_GROUPS,
    OptimizationSpec,
    load_optimization_spec,
    paper_spec_path,
    read_doe_data,
    read_paper_table3,
)
from honed.io.tables import write_table
from honed.report import Section, Text
from honed.report.doe import design_section, fit_section, optimum_section, reproduction_section

app = typer.Typer(
    help="Designed experiments, response surfaces and desirability (Subhas et al.).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

FactorOption = Annotated[
    list[str],
    typer.Option(
        "--factor", metavar="NAME=LOW:HIGH", help="A factor and its coded -1/+1 levels; repeat."
    ),
]
DESIGN_KINDS = ("factorial", "central-composite", "box-behnken")


def parse_factors(specs: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``["v=10:38", ...]`` -> ``{"v": (10.0, 38.0)}`` with one clear message per mistake."""
    if not specs:
        raise InputError("give at least one --factor NAME=LOW:HIGH, e.g. --factor v=10:38")
    out: dict[str, tuple[float, float]] = {}
    for text in specs:
        name, sep, rng = text.partition("=")
        low_text, colon, high_text = rng.partition(":")
        try:
            low, high = float(low_text), float(high_text)
        except ValueError:
            low = high = float("nan")
        name = name.strip()
        if not sep or not colon or not name or low != low or high != high:
            raise InputError(f"--factor {text!r} must look like NAME=LOW:HIGH, e.g. v=10:38")
        if not name.isidentifier():
            raise InputError(f"--factor {text!r}: the name must be letters, digits and _ only")
        if name in out:
            raise InputError(f"--factor {name!r} is given twice; give each factor once")
        if not low < high:
            raise InputError(f"--factor {text!r}: LOW must be < HIGH")
        out[name] = (low, high)
    return out


def _design_text(design: Design) -> str:
    buffer = io.StringIO()
    cols = design.columns()
    names = list(cols)
    buffer.write(",".join(names) + "\n")
    for i in range(design.n_runs):
        buffer.write(
            ",".join(
                f"{cols[n][i]:.10g}" if isinstance(cols[n][i], float) else str(cols[n][i])
                for n in names
            )
            + "\n"
        )
    return buffer.getvalue()


@app.command("design")
def design_cmd(
    factor: FactorOption = [],  # noqa: B006 (typer needs a literal default)
    generator: Annotated[
        list[str], typer.Option("--generator", metavar="E=ABCD", help="Fraction generator; repeat.")
    ] = [],  # noqa: B006
    center: Annotated[int, typer.Option("--center", help="Number of centre runs.")] = 0,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Randomize the run order with this seed.")
    ] = None,
    kind: Annotated[
        str, typer.Option("--kind", help="factorial | central-composite | box-behnken")
    ] = "factorial",
    order: Annotated[
        str, typer.Option("--order", help="standard (Yates) | treatment (as Table 2).")
    ] = "standard",
    alpha: Annotated[
        str, typer.Option("--alpha", help="CCD axial distance: rotatable | face | a number.")
    ] = "rotatable",
    output: Annotated[
        Path | None, typer.Option("-o", "--output", metavar="FILE.csv", help="Write the runs here.")
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Generate a design: runs in natural units with a run column and point types."""
    factors = parse_factors(factor)
    if kind not in DESIGN_KINDS:
        raise InputError(
            f"--kind {kind!r} is not supported; choose one of {', '.join(DESIGN_KINDS)}"
        )
    randomize = seed is not None
    if kind == "factorial":
        design = design_fractional_factorial(
            factors,
            generators=generator,
            center=center,
            order=order,
            randomize=randomize,
            rng=seed,
        )
    elif kind == "central-composite":
        try:
            axial: str | float = float(alpha)
        except ValueError:
            axial = alpha
        design = design_central_composite(
            factors,
            alpha=axial,
            generators=generator,
            center=center or 4,
            randomize=randomize,
            rng=seed,
        )
    else:
        if generator:
            raise InputError("--generator applies to factorial and central-composite designs only")
        design = design_box_behnken(factors, center=center or 3, randomize=randomize, rng=seed)
    if output is not None:
        write_table(output, design.columns())
    result = design.to_dict()
    result["units"] = {"factors": "natural units as given by --factor", "coded": "1"}
    text = design.summary()
    text += f"\nruns written to {output}" if output is not None else "\n" + _design_text(design)
    emit(
        result,
        text=text,
        json_output=json_output,
        report=report,
        report_title="honed doe design",
        sections=lambda: [Section("Design", design_section(design).blocks)],
    )


def fit_json(fit: ResponseSurfaceFit) -> dict[str, Any]:
    """The ``doe fit`` JSON object (keys fixed by DESIGN.md)."""
    F, p = fit.term_F()
    anova = {
        key: {k: fit.anova[key][k] for k in ("ss", "df", "ms", "F", "p")}
        for key in ("model", "residual", "pure_error", "lack_of_fit", "total")
    }
    return {
        "response": fit.response,
        "n_runs": fit.n_runs,
        "terms": [
            {
                "term": t,
                "coef_coded": float(fit.coef_coded[j]),
                "coef_natural": fit.natural.get(t, 0.0),
                "stderr": float(fit.stderr[j]),
                "F": float(F[j]),
                "p": float(p[j]),
                "F_pure_error": float(fit.F_pure_error[j]),
                "F_residual": float(fit.F_residual[j]),
            }
            for j, t in enumerate(fit.terms)
        ],
        "natural": fit.natural,
        "coded": fit.coded,
        "anova": anova,
        "error_term": fit.error_term,
        "r_squared": fit.r_squared,
        "adj_r_squared": fit.adj_r_squared,
        "pred_r_squared": fit.pred_r_squared,
        "df": {
            "model": fit.df_model,
            "residual": fit.df_residual,
            "pure_error": fit.df_pure_error,
            "lack_of_fit": fit.df_lack_of_fit,
        },
        "bookkeeping": fit.bookkeeping(),
        "equation": fit.equation(),
        "warnings": list(fit.warnings),
        "units": {
            "coef_coded": "response units per coded unit",
            "coef_natural": "response units per product of factor units",
            "ss": "response units squared",
        },
    }


@app.command("fit")
def fit_cmd(
    data: Annotated[
        Path, typer.Argument(metavar="DATA.csv", help="Runs: factor and response columns.")
    ],
    factor: FactorOption = [],  # noqa: B006
    response: Annotated[str, typer.Option("--response", help="The response column.")] = "",
    model: Annotated[
        str,
        typer.Option("--model", help="linear | 2fi | quadratic, or comma-separated terms v,f,v:f"),
    ] = "2fi",
    reduce: Annotated[
        float | None,
        typer.Option("--reduce", metavar="ALPHA", help="Drop terms not significant at ALPHA."),
    ] = None,
    hierarchy: Annotated[
        bool, typer.Option("--hierarchy", help="Keep hierarchy when reducing.")
    ] = False,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Fit a response surface with ANOVA (per-term F against pure error and residual)."""
    factors = parse_factors(factor)
    if not response:
        raise InputError("give the response column with --response NAME")
    terms: str | list[str] = (
        model if model in MODELS else [t.strip() for t in model.split(",") if t.strip()]
    )
    frame = read_doe_data(data, list(factors), [response])
    with relay_warnings(echo=json_output):
        fit = fit_response_surface(frame, factors, response, model=terms)
        if reduce is not None:
            fit = reduce_response_surface(
                fit,
                alpha=reduce,
                hierarchy=hierarchy,
                error="pure_error" if fit.df_pure_error > 0 else "residual",
            )
    lenth = fit.lenth() if len(fit.terms) > 3 else None
    emit(
        fit_json(fit),
        text=fit.summary(),
        json_output=json_output,
        report=report,
        report_title=f"honed doe fit: {response}",
        sections=lambda: [
            Section(f"Response surface: {response}", fit_section(fit, lenth=lenth).blocks)
        ],
    )


def _optimum_json(opt: DesirabilityOptimum) -> dict[str, Any]:
    return {
        "factors": opt.factors,
        "responses": opt.responses,
        "desirability": opt.desirability,
        "overall": opt.overall,
        "alternatives": [a.to_dict() for a in opt.alternatives],
        "method": opt.method,
        "feasible_fraction": opt.feasible_fraction,
        "n_evaluations": opt.n_evaluations,
        "steps": opt.steps,
        "warnings": list(opt.warnings),
        "units": {
            "factors": "natural units of the spec",
            "responses": "response units of the spec",
            "desirability": "1",
            "overall": "1",
        },
    }


def run_spec(spec: OptimizationSpec) -> DesirabilityOptimum:
    """Optimize a loaded spec (options from its [options] table)."""
    opts = spec.options
    return optimize_desirability(
        spec.factors,
        spec.responses,
        spec.goals,
        steps=spec.steps,
        n_alternatives=int(opts.get("n_alternatives", 5)),
        n_screen=int(opts.get("n_screen", 4096)),
        n_starts=int(opts.get("n_starts", 8)),
        rng=int(opts.get("seed", 0)),
    )


def optimum_sections(spec: OptimizationSpec, opt: DesirabilityOptimum, title: str) -> list[Section]:
    """Optimum, alternatives, contour overlays of factor pairs and the desirability profile."""
    names = list(spec.factors)
    prof = profile_desirability(opt.factors, spec.factors, spec.responses, spec.goals)
    pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)][:3]
    if len(names) >= 2 and not pairs:
        pairs = [(names[0], names[1])]
    slices = [
        slice_desirability(opt.factors, spec.factors, spec.responses, spec.goals, p) for p in pairs
    ]
    return [optimum_section(opt, profile=prof, slices=slices, sources=spec.sources, title=title)]


@app.command("optimize")
def optimize_cmd(
    spec_path: Annotated[
        Path, typer.Argument(metavar="SPEC.toml", help="Optimization spec (TOML).")
    ],
    robustness: Annotated[
        int,
        typer.Option(
            "--robustness",
            metavar="N",
            help="Re-evaluate the optimum and its alternatives in N Monte Carlo trials under "
            "--setting-sd noise and the fitted coefficients' uncertainty (0: off).",
        ),
    ] = 0,
    setting_sd: Annotated[
        list[str] | None,
        typer.Option(
            "--setting-sd",
            metavar="NAME=SD",
            help="Standard deviation of a factor setting [its natural units], e.g. v=0.5 "
            "(repeat or comma-separate).",
        ),
    ] = None,
    scheduler: SchedulerOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
    quiet: QuietOption = False,
) -> None:
    """Maximize the composite desirability of the responses in SPEC.toml."""
    with relay_warnings():
        spec = load_optimization_spec(spec_path)
    with relay_warnings(echo=json_output):
        opt = run_spec(spec)
    result, text = _optimum_json(opt), opt.summary()
    if robustness < 0 or robustness == 1:
        raise InputError(f"--robustness must be 0 (off) or at least 2 trials; got {robustness}")
    if robustness:
        from honed.cli._common import progress_callback
        from honed.cli._robust import parse_setting_sd, robustness_for_spec

        sd = parse_setting_sd(setting_sd or [], list(spec.factors))
        n_points = 1 + min(len(opt.alternatives), 5)
        with progress_callback(total=robustness * n_points, quiet=quiet) as advance:
            robust = robustness_for_spec(
                spec, opt, trials=robustness, setting_sd=sd, scheduler=scheduler, progress=advance
            )
        result["robustness"], text = robust.json, f"{text}\n\n{robust.text}"
    emit(
        result,
        text=text,
        json_output=json_output,
        report=report,
        report_title="honed doe optimize",
        sections=lambda: [
            Section("Desirability optimum", optimum_sections(spec, opt, str(spec_path))[0].blocks)
        ],
    )


@app.command("reproduce")
def reproduce_cmd(
    markdown: Annotated[
        Path | None,
        typer.Option("--markdown", metavar="FILE.md", help="Also write the tables as Markdown."),
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Recompute Eqs. (4)-(8), Table 5, Sec. 2.6 and Table 6 of Subhas et al. from Table 3."""
    result = paper.reproduce_subhas2000(read_paper_table3())
    text = result.to_markdown()
    if markdown is not None:
        write_text_atomic(markdown, text)
    out = result.to_dict()
    out["units"] = {"sigma": "MPa", "Ra": "um", "T": "min", "DIMI": "um", "MRR": "mm^3/min"}
    emit(
        out,
        text=text,
        json_output=json_output,
        report=report,
        report_title="Subhas et al. (2000) reproduced",
        sections=lambda: [
            Section("Subhas et al. (2000) reproduced", reproduction_section(result).blocks)
        ],
    )


def demo_sections(out_dir: Path) -> list[Section]:
    """The DOE paper reproduced on embedded data, for ``honed demo``."""
    folder = out_dir / "doe"
    folder.mkdir(parents=True, exist_ok=True)
    table3 = read_paper_table3()
    write_table(folder / "subhas2000_table3.csv", table3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        fits = {
            r: fit_response_surface(table3, paper.FACTORS, r, model=list(t))
            for r, t in paper.PAPER_TERMS.items()
        }
        full = fit_response_surface(table3, paper.FACTORS, "DIMI", model="2fi")
        reproduction = paper.reproduce_subhas2000(table3)
        design = design_fractional_factorial(paper.FACTORS, generators=["E=ABCD"], center=4)
        subsections: list[Section] = [
            design_section(design, title="Table 2: the 2^(5-1) design, I = +ABCDE")
        ]
        subsections.append(
            fit_section(full, lenth=full.lenth(), title="DIMI: full Eq. (2) model (effects)")
        )
        subsections += [
            fit_section(f, title=f"Eq. ({paper.EQUATION_NUMBERS[r]}): {r}", effects=False)
            for r, f in fits.items()
        ]
        subsections.append(reproduction_section(reproduction))
        for group in PAPER_GROUPS:
            spec_file = paper_spec_path(group)
            (folder / spec_file.name).write_text(
                spec_file.read_text(encoding="utf-8"), encoding="utf-8"
            )
            spec = load_optimization_spec(spec_file)
            opt = run_spec(spec)
            subsections += optimum_sections(
                spec, opt, f"Table 6, group {group}: discrete search ({spec_file.name})"
            )
    intro = Text(
        "Subhas et al. (2000): a 2^(5-1) design with four centre points (Tables 2-3), response "
        "surfaces (Eqs. 4-8) with ANOVA (Table 5), and the desirability optimum per tolerance "
        f"group (Table 6). Data and specs are in {folder}; rerun with `honed doe fit` / "
        "`honed doe optimize`, and regenerate every paper-vs-ours table with `honed doe reproduce`."
    )
    return [Section("Machining-parameter optimization (Subhas et al.)", [intro])] + subsections

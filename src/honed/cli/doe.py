"""``honed doe``: designs, response-surface fits and analysis, predictions, desirability.

Parse the options, call :mod:`honed.workflows.doe`, emit the result.  ``--factor`` takes
``NAME[unit]=LOW:HIGH`` (numeric, coded -1..+1), ``NAME[unit]=A,B,C`` (text levels, the first
the reference) or ``NAME[unit]`` alone (range or levels from the data); with no ``--factor``
the factors are inferred from the data and the output says which.
"""

from __future__ import annotations

import math
import re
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
    running,
    terminal_progress,
)
from honed.cli.store import StoreOption, open_recording, record, show_stored
from honed.errors import InputError

__all__ = [
    "app",
    "parse_at",
    "parse_factor_specs",
    "parse_factors",
    "parse_name_unit",
    "parse_setting_sd",
]

app = typer.Typer(
    help="Designed experiments, response surfaces and desirability (Subhas et al.).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

_NAME_UNIT = re.compile(r"^\s*(?P<name>[^\[\]=]*?)\s*(?:\[\s*(?P<unit>[^\[\]]*?)\s*\])?\s*$")

FactorOption = Annotated[
    list[str],
    typer.Option(
        "--factor",
        metavar="NAME[unit]=LOW:HIGH",
        help="A factor and its levels coded -1 and +1, e.g. v[m/min]=10:38; repeat for each "
        "factor.",
    ),
]
DataFactorOption = Annotated[
    list[str],
    typer.Option(
        "--factor",
        metavar="NAME[unit]=LOW:HIGH",
        help="A factor: NAME[unit]=LOW:HIGH (coded -1..+1), NAME=A,B,C (text levels) or NAME "
        "alone (range or levels from the data); repeat for each factor, or leave out to "
        "infer the factors from the data.",
    ),
]
DataArgument = Annotated[
    Path,
    typer.Argument(
        metavar="DATA",
        help="The runs: a CSV file (comma, semicolon or tab separated) or a spreadsheet "
        "(.xlsx, .xls, .ods) with one column per factor and response.",
    ),
]
ResponseOption = Annotated[
    str,
    typer.Option(
        "--response", metavar="NAME[unit]", help="The response column (its unit in brackets)."
    ),
]
ModelOption = Annotated[
    str | None,
    typer.Option(
        "--model",
        help="The model: linear, 2fi or quadratic, or comma-separated terms such as v,f,v:f,v^2.",
    ),
]
BlockOption = Annotated[
    str | None,
    typer.Option(
        "--block",
        metavar="COL",
        help="A block column (text or numbers), fitted as an additive factor never crossed "
        "with the others.",
    ),
]
CodingOption = Annotated[
    str,
    typer.Option(
        "--coding",
        help="Contrasts of text factors and blocks: treatment (each level against the first) "
        "or sum.",
    ),
]
ReduceOption = Annotated[
    float | None,
    typer.Option(
        "--reduce", metavar="ALPHA", help="Drop the terms not significant at ALPHA and refit."
    ),
]
ReduceErrorOption = Annotated[
    str,
    typer.Option(
        "--reduce-error",
        help="The error term of --reduce: auto (pure error when there are replicates), "
        "pure-error or residual.",
    ),
]
ReduceMethodOption = Annotated[
    str,
    typer.Option(
        "--reduce-method",
        help="How --reduce drops terms: backward (one at a time, refitting) or one-step (as "
        "the paper).",
    ),
]
LevelOption = Annotated[
    float,
    typer.Option(
        "--level",
        help="The confidence level of the intervals and critical values, between 0 and 1.",
    ),
]
SepOption = Annotated[
    str | None,
    typer.Option(
        "--sep",
        help="The CSV column separator: ',', ';' or tab (detected from the header when not given).",
    ),
]
DecimalOption = Annotated[
    str | None,
    typer.Option(
        "--decimal",
        help="The CSV decimal mark: '.' or ',' (detected when not given).",
    ),
]
SheetOption = Annotated[
    str | None,
    typer.Option("--sheet", help="The sheet of a spreadsheet to read, by name or 0-based number."),
]


def parse_name_unit(text: str, *, option: str) -> tuple[str, str]:
    """``"v[m/min]"`` -> ``("v", "m/min")``; ``"v"`` -> ``("v", "")``."""
    match = _NAME_UNIT.match(text)
    if match is None or not match["name"]:
        raise InputError(f"{option} {text!r} must be a name with an optional [unit], e.g. v[m/min]")
    name = match["name"]
    if not name.isidentifier():
        raise InputError(f"{option} {text!r}: the name must be letters, digits and _ only")
    return name, (match["unit"] or "").strip()


def _split_spec(text: str) -> tuple[str, str, str]:
    """``NAME[unit]=VALUE`` -> (name, unit, value); the ``=`` may be inside no bracket."""
    depth, cut = 0, -1
    for i, ch in enumerate(text):
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "=" and depth == 0:
            cut = i
            break
    head, value = (text, "") if cut < 0 else (text[:cut], text[cut + 1 :])
    if cut < 0 and (not _NAME_UNIT.match(head) or any(c in head for c in ":,")):
        raise InputError(
            f"--factor {text!r} must look like NAME=LOW:HIGH (e.g. v=10:38), NAME=A,B (text "
            "levels) or NAME alone (range from the data)"
        )
    name, unit = parse_name_unit(head, option="--factor")
    return name, unit, ("=" if cut >= 0 else "") + value


def parse_factor_specs(
    specs: Sequence[str], *, allow_data: bool = True
) -> tuple[dict[str, Any], dict[str, str]]:
    """``["v[m/min]=10:38", "tool=A,B", "f"]`` -> factors for the workflow, and their units.

    A factor is ``(low, high)`` (numeric), a tuple of text levels, or None (range or levels
    from the data, when ``allow_data``).
    """
    factors: dict[str, Any] = {}
    units: dict[str, str] = {}
    for text in specs:
        if not allow_data and "=" not in text:
            raise InputError(f"--factor {text!r} must look like NAME=LOW:HIGH, e.g. v=10:38")
        name, unit, value = _split_spec(text)
        if name in factors:
            raise InputError(f"--factor {name!r} is given twice; give each factor once")
        if unit:
            units[name] = unit
        if not value:
            if not allow_data:
                raise InputError(f"--factor {text!r} must look like NAME=LOW:HIGH, e.g. v=10:38")
            factors[name] = None
            continue
        span = value[1:]
        if ":" in span:
            low_text, _, high_text = span.partition(":")
            try:
                low, high = float(low_text), float(high_text)
            except ValueError:
                low = high = float("nan")
            if math.isnan(low) or math.isnan(high):
                raise InputError(f"--factor {text!r} must look like NAME=LOW:HIGH, e.g. v=10:38")
            if not low < high:
                raise InputError(f"--factor {text!r}: LOW must be < HIGH")
            factors[name] = (low, high)
            continue
        levels = tuple(p.strip() for p in span.split(","))
        if not allow_data or len(levels) < 2 or any(not p for p in levels):
            raise InputError(
                f"--factor {text!r} must look like NAME=LOW:HIGH (numbers, e.g. v=10:38)"
                + (" or NAME=A,B (two or more text levels)" if allow_data else "")
            )
        if len(set(levels)) != len(levels):
            raise InputError(f"--factor {text!r} repeats a level; give each level once")
        factors[name] = levels
    return factors, units


def parse_factors(specs: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``["v=10:38", ...]`` -> ``{"v": (10.0, 38.0)}`` with one clear message per mistake."""
    if not specs:
        raise InputError("give at least one --factor NAME=LOW:HIGH, e.g. --factor v=10:38")
    factors, _ = parse_factor_specs(specs, allow_data=False)
    return factors


def parse_at(specs: Sequence[str], *, option: str = "--at") -> list[dict[str, Any]]:
    """``["v=20,f=0.1", "v=30,f=0.1"]`` -> one mapping per point (numbers where they parse)."""
    points: list[dict[str, Any]] = []
    for spec in specs:
        point: dict[str, Any] = {}
        for part in (p.strip() for p in spec.split(",")):
            if not part:
                continue
            name, sep, value = part.partition("=")
            name, value = name.strip(), value.strip()
            if not sep or not name or not value:
                raise InputError(
                    f"{option} {spec!r} must list NAME=VALUE pairs separated by commas, e.g. "
                    "v=20,f=0.1"
                )
            if name in point:
                raise InputError(f"{option} {spec!r} gives {name!r} twice; give it once")
            try:
                point[name] = float(value)
            except ValueError:
                point[name] = value
        points.append(point)
    return points


def parse_setting_sd(
    specs: Sequence[str], factors: Sequence[str] | None = None
) -> dict[str, float]:
    """``["v=0.5", "f=0.005,r=0.02"]`` -> ``{"v": 0.5, "f": 0.005, "r": 0.02}``.

    With ``factors``, names outside them are refused here (the workflow checks them against
    the spec too).
    """
    out: dict[str, float] = {}
    for spec in specs:
        for part in (p.strip() for p in spec.split(",")):
            if not part:
                continue
            name, sep, value = part.partition("=")
            name = name.strip()
            if not sep:
                raise InputError(
                    f"--setting-sd {part!r} must be NAME=SD such as v=0.5 (the standard "
                    f"deviation of the factor setting, in its natural units)"
                )
            if factors is not None and name not in factors:
                raise InputError(
                    f"--setting-sd names unknown factor {name!r}; the factors are "
                    f"{', '.join(factors)}"
                )
            try:
                number = float(value)
            except ValueError:
                number = -1.0
            if not number >= 0.0 or not math.isfinite(number):
                raise InputError(
                    f"--setting-sd {name}={value.strip()!r}: the standard deviation must be a "
                    f"finite number >= 0"
                )
            out[name] = number
    return out


def _sep(text: str | None) -> str | None:
    if text is None:
        return None
    named = {"tab": "\t", "\\t": "\t", "comma": ",", "semicolon": ";"}
    return named.get(text.lower(), text)


def _sheet(text: str | None) -> str | int | None:
    if text is None:
        return None
    return int(text) if text.strip().isdigit() else text


def _error_name(text: str) -> str:
    return text.replace("-", "_")


def _fit_options(
    factor: Sequence[str],
    response: str,
    *,
    sep: str | None,
    decimal: str | None,
    sheet: str | None,
    reduce_error: str,
) -> dict[str, Any]:
    """What every fitting verb passes on: factors, response, units and how to read the file."""
    if not response:
        raise InputError("give the response column with --response NAME")
    factors, units = parse_factor_specs(factor)
    name, unit = parse_name_unit(response, option="--response")
    if unit:
        units[name] = unit
    return {
        "factors": factors or None,
        "response": name,
        "units": units or None,
        "sep": _sep(sep),
        "decimal": decimal,
        "sheet": _sheet(sheet),
        "reduce_error": _error_name(reduce_error),
    }


@app.command("design", short_help="Generate a factorial, central-composite or Box-Behnken design.")
def design_cmd(
    factor: FactorOption = [],  # noqa: B006 (typer needs a literal default)
    generator: Annotated[
        list[str],
        typer.Option(
            "--generator",
            metavar="E=ABCD",
            help="A generator of the fraction, e.g. E=ABCD; repeat for each generated factor.",
        ),
    ] = [],  # noqa: B006
    center: Annotated[
        int | None,
        typer.Option(
            "--center",
            help="The number of centre runs (default: 0 for a factorial, 4 for a central "
            "composite, 3 for Box-Behnken).",
        ),
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Randomize the run order with this seed.")
    ] = None,
    kind: Annotated[
        str,
        typer.Option(
            "--kind", help="The kind of design: factorial, central-composite or box-behnken."
        ),
    ] = "factorial",
    order: Annotated[
        str,
        typer.Option(
            "--order",
            help="The run order of a factorial: standard (Yates) or treatment (as Table 2).",
        ),
    ] = "standard",
    alpha: Annotated[
        str,
        typer.Option(
            "--alpha",
            help="The axial distance of a central composite design: rotatable, face or a "
            "number (coded units).",
        ),
    ] = "rotatable",
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="FILE.csv",
            help="Write the runs to this CSV file (headers name [unit]).",
        ),
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Generate a design: runs in natural units with a run column and point types."""
    from honed.workflows import doe

    try:
        axial: str | float = float(alpha)
    except ValueError:
        axial = alpha
    if not factor:
        raise InputError("give at least one --factor NAME=LOW:HIGH, e.g. --factor v=10:38")
    factors, units = parse_factor_specs(factor, allow_data=False)
    with running() as caught:
        result = doe.design(
            factors,
            kind=kind,
            generators=generator,
            center=center,
            order=order,
            alpha=axial,
            randomize=seed is not None,
            rng=seed,
            output=output,
            units=units or None,
        )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("fit", short_help="Fit a response surface with its ANOVA and diagnostics.")
def fit_cmd(
    data: DataArgument,
    factor: DataFactorOption = [],  # noqa: B006
    response: ResponseOption = "",
    model: ModelOption = None,
    block: BlockOption = None,
    coding: CodingOption = "treatment",
    reduce: ReduceOption = None,
    reduce_error: ReduceErrorOption = "auto",
    reduce_method: ReduceMethodOption = "backward",
    hierarchy: Annotated[
        bool,
        typer.Option(
            "--hierarchy", help="Keep a term while a higher-order term containing it remains."
        ),
    ] = False,
    lenth: Annotated[
        str,
        typer.Option(
            "--lenth",
            help="The Lenth margin that flags an effect active: me (individual) or sme "
            "(simultaneous).",
        ),
    ] = "me",
    level: LevelOption = 0.95,
    predict: Annotated[
        list[str],
        typer.Option(
            "--predict",
            metavar="v=20,f=0.1,...",
            help="Also predict at this point, with confidence and prediction intervals; "
            "repeat for more points.",
        ),
    ] = [],  # noqa: B006
    sep: SepOption = None,
    decimal: DecimalOption = None,
    sheet: SheetOption = None,
    store: StoreOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Fit a response surface with ANOVA, lack of fit, Lenth's method and diagnostics."""
    from honed.workflows import doe

    options = _fit_options(
        factor, response, sep=sep, decimal=decimal, sheet=sheet, reduce_error=reduce_error
    )
    target = open_recording(store)
    with running() as caught:
        result = doe.fit(
            data,
            options.pop("factors"),
            options.pop("response"),
            model=model or "2fi",
            block=block,
            coding=coding,
            reduce=reduce,
            reduce_method=reduce_method,
            hierarchy=hierarchy,
            lenth=lenth.lower(),
            level=level,
            predict=parse_at(predict, option="--predict") if predict else None,
            **options,
        )
        stored = record(result, target, inputs=[data])
    emit(result, json_output=json_output, report=report, warnings=caught)
    show_stored(stored)


@app.command("analyze", short_help="Find the stationary point and the path of steepest ascent.")
def analyze_cmd(
    data: DataArgument,
    factor: DataFactorOption = [],  # noqa: B006
    response: ResponseOption = "",
    model: ModelOption = None,
    block: BlockOption = None,
    coding: CodingOption = "treatment",
    reduce: ReduceOption = None,
    reduce_error: ReduceErrorOption = "auto",
    reduce_method: ReduceMethodOption = "backward",
    at: Annotated[
        list[str],
        typer.Option(
            "--at",
            metavar="NAME=LEVEL",
            help="The level of a text factor (or block) to analyse the surface at, e.g. "
            "tool=B; repeat or comma-separate.",
        ),
    ] = [],  # noqa: B006
    threshold: Annotated[
        float,
        typer.Option(
            "--threshold",
            help="Eigenvalues below this fraction of the largest count as zero (a ridge).",
        ),
    ] = 0.1,
    distances: Annotated[
        str | None,
        typer.Option(
            "--distances",
            metavar="D,D,...",
            help="Distances of the steepest-ascent table in coded units (default 0,0.5,...,5).",
        ),
    ] = None,
    descent: Annotated[
        bool,
        typer.Option("--descent", help="Follow the path of steepest descent instead of ascent."),
    ] = False,
    level: LevelOption = 0.95,
    sep: SepOption = None,
    decimal: DecimalOption = None,
    sheet: SheetOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Find the stationary point, its nature (canonical analysis) and the steepest path."""
    from honed.workflows import doe

    options = _fit_options(
        factor, response, sep=sep, decimal=decimal, sheet=sheet, reduce_error=reduce_error
    )
    setting: dict[str, Any] = {}
    for point in parse_at(at):
        setting.update(point)
    steps = None
    if distances is not None:
        try:
            steps = [float(p) for p in distances.split(",") if p.strip()]
        except ValueError:
            raise InputError(
                f"--distances {distances!r} must be comma-separated numbers, e.g. 0,0.5,1"
            ) from None
    with running() as caught:
        result = doe.analyze(
            data,
            options.pop("factors"),
            options.pop("response"),
            model=model or "quadratic",
            block=block,
            coding=coding,
            reduce=reduce,
            reduce_method=reduce_method,
            at=setting or None,
            threshold=threshold,
            distances=steps,
            descent=descent,
            level=level,
            **options,
        )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("predict", short_help="Predict the response with confidence and prediction intervals.")
def predict_cmd(
    data: DataArgument,
    factor: DataFactorOption = [],  # noqa: B006
    response: ResponseOption = "",
    at: Annotated[
        list[str],
        typer.Option(
            "--at",
            metavar="v=20,f=0.1,...",
            help="One point: every factor's setting in natural units; repeat for more points.",
        ),
    ] = [],  # noqa: B006
    points: Annotated[
        Path | None,
        typer.Option(
            "--points",
            metavar="FILE",
            help="Points from a CSV file or spreadsheet with one column per factor.",
        ),
    ] = None,
    model: ModelOption = None,
    block: BlockOption = None,
    coding: CodingOption = "treatment",
    reduce: ReduceOption = None,
    reduce_error: ReduceErrorOption = "auto",
    reduce_method: ReduceMethodOption = "backward",
    level: LevelOption = 0.95,
    sep: SepOption = None,
    decimal: DecimalOption = None,
    sheet: SheetOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Predict the response at given settings, with confidence and prediction intervals."""
    from honed.workflows import doe

    if bool(at) == (points is not None):
        raise InputError(
            "give the points with --at v=20,f=0.1,... (repeat for more) or with --points "
            "FILE.csv, not both"
        )
    options = _fit_options(
        factor, response, sep=sep, decimal=decimal, sheet=sheet, reduce_error=reduce_error
    )
    where: Any = points if points is not None else parse_at(at)
    with running() as caught:
        result = doe.predict(
            data,
            options.pop("factors"),
            options.pop("response"),
            at=where,
            model=model or "2fi",
            block=block,
            coding=coding,
            reduce=reduce,
            reduce_method=reduce_method,
            level=level,
            **options,
        )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("optimize", short_help="Find the settings of best composite desirability.")
def optimize_cmd(
    spec_path: Annotated[
        Path,
        typer.Argument(
            metavar="SPEC.toml",
            help="The optimization spec (TOML, docs/doe.md): factors, responses with goals, "
            "an optional [region] (sphere, linear constraints) and [options].",
        ),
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
            help="The standard deviation of a factor setting in its natural units, e.g. "
            "v=0.5; repeat or comma-separate.",
        ),
    ] = None,
    level: Annotated[
        float | None,
        typer.Option(
            "--level",
            help="The confidence level of the intervals at the optimum and of the pessimistic "
            "bounds, 0 to 1 (default: the spec's [options] level, else 0.95).",
            show_default=False,
        ),
    ] = None,
    strict: Annotated[
        bool,
        typer.Option(
            "--strict",
            help="Refuse a fitted model that drives the optimum when it has significant lack "
            "of fit (p < 0.05) or a negative predicted R² (without it, a warning).",
        ),
    ] = False,
    scheduler: SchedulerOption = None,
    store: StoreOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
    quiet: QuietOption = False,
) -> None:
    """Maximize the composite desirability of the responses in SPEC.toml."""
    from honed.workflows import doe

    target = open_recording(store)
    with running() as caught:
        result = doe.optimize(
            spec_path,
            robustness=robustness,
            setting_sd=parse_setting_sd(setting_sd or []),
            level=level,
            strict=strict,
            scheduler=scheduler,
            progress=terminal_progress(quiet=quiet),
        )
        stored = record(result, target, inputs=[spec_path])
    emit(result, json_output=json_output, report=report, warnings=caught)
    show_stored(stored)


@app.command(
    "reproduce", short_help="Reproduce the paper's equations and tables (Subhas et al., 2000)."
)
def reproduce_cmd(
    output: Annotated[
        Path | None,
        typer.Argument(
            metavar="[FILE.md]",
            help="Also write the Markdown tables to this file.",
            show_default=False,
        ),
    ] = None,
    markdown: Annotated[
        bool,
        typer.Option("--markdown", help="Print the comparison as Markdown tables."),
    ] = False,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Recompute the equations and tables of Subhas et al. (2000) from Table 3: paper vs ours."""
    from honed.workflows import doe

    with running() as caught:
        result = doe.reproduce(markdown=output, as_markdown=markdown)
    emit(result, json_output=json_output, report=report, warnings=caught)

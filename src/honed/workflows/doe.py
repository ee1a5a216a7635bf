"""DOE use cases (Subhas et al., 2000): design, fit, optimize (+ robustness), reproduce.

Each function takes paths or already-read data and options, and returns a frozen result whose
``to_dict()`` is the ``honed doe <verb> --json`` object of DESIGN.md.  Imports of the science
happen inside the functions, so that ``import honed.workflows.doe`` (and the command line's
help) stays light.

Examples
--------
>>> import warnings
>>> from honed.doe.paper import FACTORS
>>> from honed.io.doe import read_paper_table3
>>> from honed.workflows import doe
>>> with warnings.catch_warnings():
...     warnings.simplefilter("ignore")  # only 3 pure-error df: a HonedWarning
...     result = doe.fit(read_paper_table3(), FACTORS, "T", model="v,f,alpha,r,v:f")
>>> round(result.to_dict()["natural"]["v:f"], 4)
0.5506
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from honed.errors import HonedError, InputError
from honed.workflows._base import SILENT, Outcome, Progress, seed_of, write_text

if TYPE_CHECKING:  # pragma: no cover
    from honed.doe.analysis import CanonicalAnalysis, ResponsePath
    from honed.doe.designs import Design
    from honed.doe.desirability import DesirabilityGoal
    from honed.doe.diagnostics import ResponseDiagnostics
    from honed.doe.optimize import DesirabilityOptimum
    from honed.doe.paper import PaperReproduction
    from honed.doe.robustness import RobustnessResult
    from honed.doe.rsm import LenthResult, ResponsePrediction, ResponseSurfaceFit
    from honed.io.doe import OptimizationSpec
    from honed.report.html import Section

__all__ = [
    "DESIGN_KINDS",
    "DataSource",
    "DoeAnalysis",
    "DoeDesign",
    "DoeFit",
    "DoeOptimum",
    "DoePrediction",
    "DoeReproduction",
    "OptimizationProblem",
    "Robustness",
    "analyze",
    "build_problem",
    "design",
    "fit",
    "optimize",
    "predict",
    "reproduce",
]

PathLike = str | os.PathLike[str]
FactorBounds = Mapping[str, tuple[float, float]]

#: Design kinds of :func:`design`.
DESIGN_KINDS = ("factorial", "central-composite", "box-behnken")
#: Centre runs of each kind when ``center`` is not given.
DEFAULT_CENTER = {"factorial": 0, "central-composite": 4, "box-behnken": 3}
#: Points of a robustness study at most: the optimum and this many alternatives minus one.
ROBUST_POINTS = 6


def _check_factors(factors: FactorBounds) -> dict[str, tuple[float, float]]:
    if not isinstance(factors, Mapping) or not factors:
        raise InputError("give at least one factor NAME=(LOW, HIGH), e.g. v=(10, 38)")
    return {str(k): (float(v[0]), float(v[1])) for k, v in factors.items()}


# ------------------------------------------------------------------------------------- design


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeDesign(Outcome):
    """A generated design (``honed doe design``); ``output`` is where its CSV went, if anywhere."""

    design: Design
    output: str | None = None

    _units: ClassVar[dict[str, str]] = {
        "factors": "natural units as given by --factor",
        "coded": "1",
    }
    report_title: ClassVar[str] = "honed doe design"

    def _units_dict(self) -> dict[str, Any]:
        units = dict(getattr(self.design, "units", {}) or {})
        return {
            "factors": {n: units.get(n, "") for n in self.design.factor_names},
            "natural": "natural units of each factor (units.factors)",
            "coded": "1",
        }

    def _document(self) -> dict[str, Any]:
        out = self.design.to_dict()
        out.pop("units", None)
        return out

    def csv_text(self) -> str:
        """The runs as CSV text (``run``, the factors in natural units, ``point_type``)."""
        cols = self.design.columns()
        names = list(cols)
        lines = [",".join(names)]
        for i in range(self.design.n_runs):
            cells = (cols[n][i] for n in names)
            lines.append(",".join(f"{c:.10g}" if isinstance(c, float) else str(c) for c in cells))
        return "\n".join(lines) + "\n"

    def summary(self) -> str:
        text = self.design.summary()
        if self.output is not None:
            return text + f"\nruns written to {self.output}"
        return text + "\n" + self.csv_text()

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import design_section
        from honed.report.html import Section

        return [Section("Design", design_section(self.design).blocks)]


def design(
    factors: FactorBounds,
    *,
    kind: str = "factorial",
    generators: Sequence[str] = (),
    center: int | None = None,
    order: str = "standard",
    alpha: str | float = "rotatable",
    randomize: bool = False,
    rng: np.random.Generator | int | None = None,
    output: PathLike | None = None,
    units: Mapping[str, str] | None = None,
) -> DoeDesign:
    """Generate a factorial, central-composite or Box-Behnken design; optionally write its CSV.

    Parameters
    ----------
    factors : mapping
        ``name -> (low, high)`` in natural units (coded -1 and +1).
    kind : {"factorial", "central-composite", "box-behnken"}
    generators : sequence of str
        Fraction generators such as ``"E=ABCD"`` (factorial and central composite).
    center : int, optional
        Centre runs; default 0 (factorial), 4 (central composite), 3 (Box-Behnken).
    order : {"standard", "treatment"}
        Run order of a factorial (Yates, or as the paper's Table 2).
    alpha : {"rotatable", "face"} or float
        Axial distance of a central composite design [coded units].
    randomize : bool
        Randomize the run order with ``rng``.
    rng : numpy Generator, int or None
        Randomness of the run order.
    output : path-like, optional
        Write the runs here as CSV (``run``, factors, ``point_type``); a factor with a unit
        is headed ``name [unit]``, which :func:`fit` reads back as its unit.
    units : mapping, optional
        Unit of each factor, e.g. ``{"v": "m/min"}``.

    Returns
    -------
    DoeDesign

    Raises
    ------
    InputError
        Unknown kind, generators with Box-Behnken, or a bad design (see :mod:`honed.doe.designs`).
    """
    from honed.doe.designs import (
        design_box_behnken,
        design_central_composite,
        design_fractional_factorial,
    )

    bounds = _check_factors(factors)
    if kind not in DESIGN_KINDS:
        raise InputError(
            f"--kind {kind!r} is not supported; choose one of {', '.join(DESIGN_KINDS)}"
        )
    runs = DEFAULT_CENTER[kind] if center is None else center
    if kind == "factorial":
        made = design_fractional_factorial(
            bounds,
            generators=list(generators),
            center=runs,
            order=order,
            randomize=randomize,
            rng=rng,
            units=units,
        )
    elif kind == "central-composite":
        made = design_central_composite(
            bounds,
            alpha=alpha,
            generators=list(generators),
            center=runs,
            randomize=randomize,
            rng=rng,
            units=units,
        )
    else:
        if generators:
            raise InputError("--generator applies to factorial and central-composite designs only")
        made = design_box_behnken(bounds, center=runs, randomize=randomize, rng=rng, units=units)
    if output is not None:
        from honed.io.tables import write_table

        write_table(output, made.columns(), units=made.units)
    return DoeDesign(design=made, output=None if output is None else str(output))


# ------------------------------------------------------------------------------ run tables

#: Factor settings a fit takes: ``(low, high)`` numbers, text levels, or None (from the data).
FactorSpec = Mapping[str, Any]
#: Error terms of ``--reduce`` ("auto": pure error when the design has replicates).
REDUCE_ERRORS = ("auto", "pure_error", "residual")
#: Elimination methods of ``--reduce``.
REDUCE_METHODS = ("backward", "one-step")
#: Lenth margins that flag an effect as active: individual (ME) or simultaneous (SME).
LENTH_CRITERIA = ("me", "sme")
#: Most points one ``doe predict`` evaluates (each is a row of the output).
MAX_POINTS = 100_000


@dataclass(frozen=True, slots=True, kw_only=True)
class DataSource:
    """Where the runs came from and how they were read, in words and in fields.

    ``factors`` has each factor's coding (``{"low", "high", "unit"}`` or ``{"levels"}``);
    ``inferred`` the factors whose range or levels were taken from the data; ``notes`` one
    sentence per decision (how the file was read, which columns were taken as factors).
    """

    file: str | None
    format: str
    read_as: str
    factors: dict[str, dict[str, Any]]
    inferred: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class _Loaded:
    table: Any
    factors: dict[str, tuple[float, float] | tuple[str, ...]]
    units: dict[str, str]
    source: DataSource


def _is_levels(value: Any) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and len(value) > 0
        and all(isinstance(v, str) for v in value)
    )


def _split_factors(
    factors: FactorSpec | None,
) -> tuple[dict[str, tuple[float, float]], dict[str, tuple[str, ...]], list[str]]:
    """Numeric bounds, text levels and names to take from the data."""
    if factors is None:
        return {}, {}, []
    if not isinstance(factors, Mapping):
        raise InputError(
            "factors must be a mapping of name to (low, high), text levels or None (from the "
            "data), e.g. {'v': (10, 38), 'tool': ['A', 'B'], 'f': None}"
        )
    numeric: dict[str, tuple[float, float]] = {}
    levels: dict[str, tuple[str, ...]] = {}
    from_data: list[str] = []
    for raw_name, value in factors.items():
        name = str(raw_name)
        if value is None:
            from_data.append(name)
        elif _is_levels(value):
            levels[name] = tuple(str(v) for v in value)
        else:
            try:
                low, high = (float(v) for v in value)
            except (TypeError, ValueError):
                raise InputError(
                    f"factor {name!r} must have bounds (low, high), text levels or None (from "
                    f"the data); got {value!r}"
                ) from None
            numeric[name] = (low, high)
    return numeric, levels, from_data


def _column_values(table: Any, name: str) -> np.ndarray:
    raw = table[name]
    return np.asarray(raw.to_numpy() if hasattr(raw, "to_numpy") else raw)


def _columns(table: Any) -> list[str]:
    cols = getattr(table, "columns", None)
    if cols is not None and not isinstance(table, Mapping):
        return [str(c) for c in cols]
    if isinstance(table, Mapping):
        return [str(c) for c in table]
    raise InputError(
        "data must be a CSV or spreadsheet path, a DataFrame or a mapping of column name to "
        f"values; got {type(table).__name__}"
    )


def _merge_units(
    header: Mapping[str, str], given: Mapping[str, str] | None, names: Sequence[str]
) -> dict[str, str]:
    """Units of the named columns: the data's header and the caller's, which must agree."""
    from honed.io.tables import split_unit

    out = {n: header[n] for n in names if header.get(n)}
    for name, unit in (given or {}).items():
        if not unit:
            continue
        if name not in names:
            raise InputError(
                f"a unit is given for {name!r}, which is neither a factor nor a response; "
                f"they are {', '.join(names)}"
            )
        have = out.get(name)
        if have and split_unit(f"x [{have}]") != split_unit(f"x [{unit}]"):
            raise InputError(
                f"{name} is in {have} according to the data's header but {unit} is given; "
                "convert the data or give the unit it is in"
            )
        out[name] = unit
    return out


def _load(
    data: PathLike | Any,
    factors: FactorSpec | None,
    responses: Sequence[str],
    *,
    block: str | None = None,
    units: Mapping[str, str] | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
) -> _Loaded:
    """Read the runs by name and settle every factor's coding (given, or from the data)."""
    from honed.io.doe import infer_factors, read_doe_data

    numeric, levels, from_data = _split_factors(factors)
    infer_all = factors is None or (isinstance(factors, Mapping) and not factors)
    if block is not None and (block in numeric or block in levels or block in from_data):
        raise InputError(
            f"{block!r} is given both as a factor and as the block; a block is an additive "
            "factor of its own, so give it only as the block"
        )
    notes: list[str] = []
    if isinstance(data, str | os.PathLike):
        table = read_doe_data(
            data,
            list(numeric),
            list(responses),
            categorical=list(levels),
            block=block,
            auto=from_data,
            infer=infer_all,
            sep=sep,
            decimal=decimal,
            sheet=sheet,
        )
        header_units = dict(table.units)
        file: str | None = str(data)
        fmt, read_as = table.format, table.describe()
        notes.append(f"{table.n_rows} runs read from {data} ({read_as})")
    else:
        if sep is not None or decimal is not None or sheet is not None:
            raise InputError("a separator, decimal mark or sheet applies to a file, not to a table")
        table = data
        available = _columns(table)
        missing = [
            n
            for n in [*numeric, *levels, *from_data, *responses, *([block] if block else [])]
            if n not in available
        ]
        if missing:
            raise InputError(
                f"data has no column {missing[0]!r}; columns are {', '.join(available)}"
            )
        attrs = getattr(table, "attrs", None)
        header_units = dict(attrs.get("units", {})) if isinstance(attrs, Mapping) else {}
        header_units.update(getattr(table, "units", None) or {})
        file, fmt, read_as = None, "table", "a table given in memory"
    settled: dict[str, tuple[float, float] | tuple[str, ...]] = {}
    inferred: list[str] = []
    for name in factors or {}:
        name = str(name)
        if name in numeric:
            settled[name] = numeric[name]
        elif name in levels:
            settled[name] = levels[name]
        else:
            values = _column_values(table, name)
            if values.dtype.kind in "fiu":
                low, high = float(np.min(values)), float(np.max(values))
                if not low < high:
                    raise InputError(
                        f"factor {name!r} has the same value ({low:g}) in every run, so its "
                        f"range cannot come from the data; give it as {name}=LOW:HIGH"
                    )
                settled[name] = (low, high)
            else:
                from honed.io.doe import _level_sort

                found = _level_sort(sorted({str(v).strip() for v in values.ravel()}))
                settled[name] = found
            inferred.append(name)
    if inferred:
        notes.append(
            "taken from the data: "
            + "; ".join(
                f"{n} {settled[n][0]:g}..{settled[n][1]:g} (its minimum and maximum)"
                if not _is_levels(settled[n])
                else f"{n} levels {', '.join(map(str, settled[n]))}"
                for n in inferred
            )
        )
    if infer_all:
        inference = infer_factors(table, list(responses), block=block)
        settled.update(inference.factors)
        inferred.extend(inference.factors)
        notes.extend(inference.notes)
    names = [*settled, *responses]
    merged = _merge_units(header_units, units, names)
    described: dict[str, dict[str, Any]] = {}
    for name, value in settled.items():
        if _is_levels(value):
            described[name] = {"levels": list(value)}
        else:
            described[name] = {"low": value[0], "high": value[1], "unit": merged.get(name, "")}
    source = DataSource(
        file=file,
        format=fmt,
        read_as=read_as,
        factors=described,
        inferred=tuple(inferred),
        notes=tuple(notes),
    )
    return _Loaded(table=table, factors=settled, units=merged, source=source)


def _terms(model: str | Sequence[str]) -> str | list[str]:
    from honed.doe.rsm import MODELS

    if isinstance(model, str):
        return model if model in MODELS else [t.strip() for t in model.split(",") if t.strip()]
    return list(model)


def _load_and_fit(
    data: PathLike | Any,
    factors: FactorSpec | None,
    response: str,
    *,
    block: str | None,
    units: Mapping[str, str] | None,
    sep: str | None,
    decimal: str | None,
    sheet: str | int | None,
    **fit_options: Any,
) -> tuple[_Loaded, ResponseSurfaceFit, ResponseSurfaceFit | None, dict[str, Any] | None]:
    """Read the runs and fit one response (``fit``, ``analyze`` and ``predict`` alike)."""
    if not response:
        raise InputError("give the response column with --response NAME")
    loaded = _load(
        data, factors, [response], block=block, units=units, sep=sep, decimal=decimal, sheet=sheet
    )
    return (loaded, *_fit_loaded(loaded, response, block=block, **fit_options))


def _fit_loaded(
    loaded: _Loaded,
    response: str,
    *,
    model: str | Sequence[str],
    block: str | None,
    coding: str,
    level: float,
    reduce: float | None,
    reduce_error: str,
    reduce_method: str,
    hierarchy: bool,
) -> tuple[ResponseSurfaceFit, ResponseSurfaceFit | None, dict[str, Any] | None]:
    """The fit (reduced when asked), the full model before reduction and what was dropped."""
    from honed.doe.rsm import fit_response_surface, reduce_response_surface

    check = {
        "reduce_error": (reduce_error, REDUCE_ERRORS),
        "reduce_method": (reduce_method, REDUCE_METHODS),
    }
    for option, (value, choices) in check.items():
        if value not in choices:
            raise InputError(
                f"--{option.replace('_', '-')} {value!r} is not supported; choose one of "
                f"{', '.join(choices)}"
            )
    result = fit_response_surface(
        loaded.table,
        loaded.factors,
        response,
        model=_terms(model),
        block=block,
        coding=coding,
        level=level,
        units=loaded.units or None,
    )
    if reduce is None:
        return result, None, None
    error = reduce_error
    if error == "auto":
        error = "pure_error" if result.df_pure_error > 0 else "residual"
    elif error == "pure_error" and result.df_pure_error == 0:
        raise InputError(
            "--reduce-error pure_error needs replicated runs, and this design has none; use "
            "--reduce-error residual (or auto)"
        )
    reduced = reduce_response_surface(
        result, alpha=reduce, error=error, method=reduce_method, hierarchy=hierarchy
    )
    kept = set(reduced.terms)
    info = {
        "alpha": float(reduce),
        "error": error,
        "method": reduce_method,
        "hierarchy": bool(hierarchy),
        "dropped": [t for t in result.terms if t not in kept],
        "kept": list(reduced.terms),
    }
    return reduced, result, info


def _lenth_dict(lenth: LenthResult, criterion: str) -> dict[str, Any]:
    margin = lenth.margin_of_error if criterion == "me" else lenth.simultaneous_margin
    return {
        "pse": lenth.pse,
        "df": lenth.df,
        "margin_of_error": lenth.margin_of_error,
        "simultaneous_margin": lenth.simultaneous_margin,
        "criterion": criterion,
        "effects": [
            {"term": t, "effect": float(e), "active": bool(abs(e) > margin)}
            for t, e in zip(lenth.names, lenth.effects, strict=True)
        ],
    }


def _t(rows: Sequence[Sequence[str]], title: str, headers: Sequence[str]) -> Any:
    from honed.doe._format import Table

    return Table(title, list(headers), [list(r) for r in rows])


def _unit_label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


# ---------------------------------------------------------------------------------------- fit


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeFit(Outcome):
    """A response-surface fit with its ANOVA and diagnostics (``honed doe fit``).

    ``full_fit`` is the model before ``--reduce`` (None without it), ``reduction`` what was
    dropped; ``diagnostics`` the per-run residual diagnostics (None for a saturated fit);
    ``prediction`` the CI and PI at the points of ``--predict`` (None without);
    ``lenth`` Lenth's PSE of the effects (of the full model when reduced: Lenth's method
    screens all effects), ``lenth_criterion`` the margin (``me``/``sme``)
    that flags an effect active; ``source`` where the runs came from and how their factors
    were settled.
    """

    fit: ResponseSurfaceFit
    lenth: LenthResult | None = None
    lenth_criterion: str = "me"
    diagnostics: ResponseDiagnostics | None = None
    full_fit: ResponseSurfaceFit | None = None
    reduction: dict[str, Any] | None = None
    source: DataSource | None = None
    prediction: DoePrediction | None = None

    text_lists_warnings: ClassVar[bool] = True
    _units: ClassVar[dict[str, str]] = {
        "coef_coded": "response units per coded unit",
        "coef_natural": "response units per product of factor units",
        "ss": "response units squared",
    }

    def _units_dict(self) -> dict[str, Any]:
        units: dict[str, Any] = dict(self._units)
        units.update(self.fit.units)
        units.setdefault("factors", {n: "" for n in self.fit.factor_names})
        units.setdefault("response", "")
        units["leverage"] = units["cooks_distance"] = units["studentized_residual"] = "1"
        return units

    def _document(self) -> dict[str, Any]:
        fit = self.fit
        F, p = fit.term_F()
        nat_units = fit.natural_units
        anova = {
            key: {k: fit.anova[key][k] for k in ("ss", "df", "ms", "F", "p")}
            for key in ("model", "residual", "pure_error", "lack_of_fit", "total")
        }
        out: dict[str, Any] = {
            "response": fit.response,
            "n_runs": fit.n_runs,
            "model": list(fit.model),
            "block": fit.block,
            "coding": fit.coding,
            "level": fit.level,
            "terms": [
                {
                    "term": t,
                    "coef_coded": float(fit.coef_coded[j]),
                    "coef_natural": fit.natural.get(t, 0.0),
                    "stderr": float(fit.stderr[j]),
                    "natural_stderr": fit.natural_stderr.get(t),
                    "unit_natural": nat_units.get(t, ""),
                    "t": float(fit.t_value[j]),
                    "p_t": float(fit.p_value[j]),
                    "F": float(F[j]),
                    "p": float(p[j]),
                    "F_pure_error": float(fit.F_pure_error[j]),
                    "p_pure_error": float(fit.p_pure_error[j]),
                    "F_residual": float(fit.F_residual[j]),
                    "p_residual": float(fit.p_residual[j]),
                }
                for j, t in enumerate(fit.terms)
            ],
            "natural": fit.natural,
            "natural_stderr": fit.natural_stderr,
            "coded": fit.coded,
            "anova": anova,
            "anova_sequential": [dict(r) for r in fit.anova_sequential],
            "anova_partial": [dict(r) for r in fit.anova_partial],
            "curvature": None if fit.curvature is None else dict(fit.curvature),
            "error_term": fit.error_term,
            "r_squared": fit.r_squared,
            "adj_r_squared": fit.adj_r_squared,
            "pred_r_squared": fit.pred_r_squared,
            "press": fit.press,
            "sigma": fit.sigma,
            "df": {
                "model": fit.df_model,
                "residual": fit.df_residual,
                "pure_error": fit.df_pure_error,
                "lack_of_fit": fit.df_lack_of_fit,
            },
            "bookkeeping": fit.bookkeeping(),
            "equation": fit.equation(),
            "reduction": self.reduction,
            "lenth": None if self.lenth is None else _lenth_dict(self.lenth, self.lenth_criterion),
            "diagnostics": None
            if self.diagnostics is None
            else _diagnostics_dict(self.diagnostics),
            "data": None if self.source is None else self.source,
            "predictions": None if self.prediction is None else self.prediction.rows(),
            "warnings": list(fit.warnings),
        }
        return out

    # -- text --------------------------------------------------------------------------------

    def _coefficient_table(self) -> Any:
        from honed.doe._format import fmt_number, fmt_p

        fit = self.fit
        units = fit.natural_units
        rows = []
        for j, term in enumerate(fit.terms):
            rows.append(
                [
                    term,
                    fmt_number(fit.coef_coded[j], 6),
                    fmt_number(fit.stderr[j], 4),
                    fmt_number(fit.natural.get(term, float("nan")), 6),
                    fmt_number(fit.natural_stderr.get(term, float("nan")), 4),
                    units.get(term, ""),
                    fmt_number(fit.t_value[j], 4),
                    fmt_p(fit.p_value[j]),
                    fmt_number(fit.F_pure_error[j], 4),
                    fmt_p(fit.p_pure_error[j]),
                ]
            )
        return _t(
            rows,
            "Coefficients (coded: factors on -1..+1; natural: the equation in the factors' units)",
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
        )

    def _anova_table(self) -> Any:
        from honed.doe._format import fmt_number, fmt_p

        fit = self.fit
        rows = []
        for source in ("model", "residual", "lack_of_fit", "pure_error", "total"):
            row = fit.anova[source]
            rows.append(
                [
                    source.replace("_", " "),
                    fmt_number(row["df"]),
                    fmt_number(row["ss"], 6),
                    fmt_number(row["ms"], 6),
                    fmt_number(row["F"], 4),
                    fmt_p(row["p"]),
                ]
            )
        if fit.curvature is not None:
            c = fit.curvature
            rows.append(
                [
                    "curvature",
                    fmt_number(c.get("df", 1)),
                    fmt_number(c["ss"], 6),
                    fmt_number(c.get("ms", c["ss"]), 6),
                    fmt_number(c["F"], 4),
                    fmt_p(c["p"]),
                ]
            )
        unit = fit.units.get("ss", "")
        title = "ANOVA (model and lack of fit against pure error" + (
            "; curvature: factorial mean vs centre mean, 1 df, against pure error)"
            if fit.curvature is not None
            else ")"
        )
        return _t(
            rows,
            title + (f", SS in {unit}" if unit else ""),
            ["source", "df", "SS", "MS", "F", "p"],
        )

    def _type_table(self, rows: Sequence[Mapping[str, Any]], title: str) -> Any:
        from honed.doe._format import fmt_number, fmt_p

        cells = [
            [
                str(r["source"]),
                fmt_number(r["df"]),
                fmt_number(r["ss"], 6),
                fmt_number(r["ms"], 6),
                fmt_number(r["F"], 4),
                fmt_p(r["p"]),
                fmt_number(r.get("F_pure_error"), 4),
                fmt_p(r.get("p_pure_error")),
            ]
            for r in rows
        ]
        return _t(
            cells,
            title,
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
        )

    def _lenth_table(self) -> Any:
        from honed.doe._format import fmt_number

        assert self.lenth is not None
        L = self.lenth
        margin = L.margin_of_error if self.lenth_criterion == "me" else L.simultaneous_margin
        rows = [
            [t, fmt_number(e, 5), fmt_number(abs(e), 5), "yes" if abs(e) > margin else "no"]
            for t, e in zip(L.names, L.effects, strict=True)
        ]
        label = "ME" if self.lenth_criterion == "me" else "SME"
        of = " of the full model" if self.full_fit is not None else ""
        return _t(
            rows,
            f"Lenth's method{of} (effects = 2 x coded coefficient): PSE = {fmt_number(L.pse, 4)}, "
            f"ME = {fmt_number(L.margin_of_error, 4)}, SME = {fmt_number(L.simultaneous_margin, 4)} "
            f"(d = {fmt_number(L.df, 3)} df); active: |effect| > {label}",
            ["effect", "estimate", "|estimate|", f"active ({label})"],
        )

    def _blocks(self) -> list[Any]:
        from honed.doe._format import fmt_number

        fit = self.fit
        ru = fit.units.get("response", "")
        out: list[Any] = [f"Response surface for {_unit_label(fit.response, ru)}"]
        if self.source is not None:
            out.extend(self.source.notes)
            factors = []
            for name, info in self.source.factors.items():
                if "levels" in info:
                    factors.append(f"{name} (text: {', '.join(info['levels'])})")
                else:
                    unit = f" {info['unit']}" if info.get("unit") else ""
                    factors.append(
                        f"{name} {fmt_number(info['low'])}..{fmt_number(info['high'])}{unit}"
                    )
            has_unit = any(i.get("unit") for i in self.source.factors.values())
            if has_unit or set(self.source.inferred) != set(self.source.factors):
                out.append("factors (coded -1..+1 over these ranges): " + "; ".join(factors))
        if fit.block:
            out.append(
                f"block {fit.block!r}: additive ({len(fit.levels.get(fit.block, ()))} levels, "
                f"{fit.coding} coding), never crossed with the factors"
            )
        out.append(fit.bookkeeping())
        if self.reduction is not None:
            r = self.reduction
            out.append(
                f"reduced at alpha = {r['alpha']:g} ({r['method']}, each term's p against the "
                f"{r['error'].replace('_', ' ')}"
                + (", keeping hierarchy" if r["hierarchy"] else "")
                + "): dropped "
                + (", ".join(r["dropped"]) or "nothing")
            )
        out.append(self._coefficient_table())
        out.append(self._anova_table())
        if fit.anova_sequential:
            out.append(
                self._type_table(
                    fit.anova_sequential,
                    "Sequential (type I) ANOVA, in model order (FO: first order, TWI: two-way "
                    "interactions, PQ: pure quadratic)",
                )
            )
        if fit.anova_partial:
            out.append(
                self._type_table(fit.anova_partial, "Partial (type III) ANOVA, each term last")
            )
        out.append(
            f"R² = {fmt_number(fit.r_squared, 4)}, adjusted R² = {fmt_number(fit.adj_r_squared, 4)}, "
            f"predicted R² = {fmt_number(fit.pred_r_squared, 4)} (PRESS = {fmt_number(fit.press, 5)}), "
            f"s = {fmt_number(fit.sigma, 5)}" + (f" {ru}" if ru else "")
        )
        if self.lenth is not None:
            out.append(self._lenth_table())
        if self.diagnostics is not None:
            d = self.diagnostics
            worst = int(np.nanargmax(np.abs(np.nan_to_num(d.studentized_external))))
            out.append(
                "residuals: largest |studentized residual| "
                f"{fmt_number(abs(d.studentized_external[worst]), 3)} (run {worst + 1}); "
                f"|t| > 3: {', '.join(map(str, d.outliers)) or 'none'}; Cook's D > 1: "
                f"{', '.join(map(str, d.influential)) or 'none'}; largest leverage "
                f"{fmt_number(float(np.max(d.leverage)), 3)} (mean p/n = "
                f"{fmt_number(d.n_terms / d.n_runs, 3)}); plots and Box-Cox in --report"
            )
        out.append(
            fit.equation()
            + ("  (natural units, averaged over the blocks)" if fit.block else "  (natural units)")
        )
        if self.prediction is not None:
            out.append(self.prediction.table())
        out.extend(f"warning: {w}" for w in fit.warnings)
        return out

    def summary(self) -> str:
        from honed.doe._format import render_text

        return render_text(self._blocks())

    def report_heading(self) -> str:
        return f"honed doe fit: {self.fit.response}"

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import fit_section
        from honed.report.html import Section

        blocks = fit_section(
            self.fit,
            lenth=self.lenth,
            lenth_criterion=self.lenth_criterion,
            diagnostics=self.diagnostics,
            box_cox=_box_cox_or_reason(self.fit),
            notes=() if self.source is None else self.source.notes,
            reduction=self.reduction,
        ).blocks
        if self.prediction is not None:
            from honed.report.doe import prediction_section

            blocks = [*blocks, *prediction_section(self.prediction).blocks[1:]]
        return [Section(f"Response surface: {self.fit.response}", blocks)]


def _diagnostics_dict(d: ResponseDiagnostics) -> dict[str, Any]:
    return {
        "runs": [
            {
                "run": i + 1,
                "fitted": float(d.fitted[i]),
                "residual": float(d.residuals[i]),
                "leverage": float(d.leverage[i]),
                "studentized_internal": float(d.studentized_internal[i]),
                "studentized_external": float(d.studentized_external[i]),
                "cooks_distance": float(d.cooks_distance[i]),
                "dffits": float(d.dffits[i]),
            }
            for i in range(d.n_runs)
        ],
        "outliers": list(d.outliers),
        "influential": list(d.influential),
    }


def _box_cox_or_reason(fit: ResponseSurfaceFit) -> Any:
    """Box-Cox λ of the fit, or the sentence saying why there is none (report only: ~0.2 s)."""
    from honed.doe.diagnostics import box_cox

    try:
        return box_cox(fit, level=fit.level)
    except HonedError as exc:
        return str(exc)


def _diagnose(fit: ResponseSurfaceFit) -> ResponseDiagnostics | None:
    from honed.doe.diagnostics import diagnose_response_surface

    if fit.df_residual <= 0:
        return None
    return diagnose_response_surface(fit)


def _lenth_of(fit: ResponseSurfaceFit, level: float) -> LenthResult | None:
    return fit.lenth(level=level) if len(fit.terms) > 3 else None


def fit(
    data: PathLike | Any,
    factors: FactorSpec | None = None,
    response: str = "",
    *,
    model: str | Sequence[str] = "2fi",
    block: str | None = None,
    coding: str = "treatment",
    reduce: float | None = None,
    reduce_error: str = "auto",
    reduce_method: str = "backward",
    hierarchy: bool = False,
    lenth: str = "me",
    level: float = 0.95,
    units: Mapping[str, str] | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
    predict: Any = None,
) -> DoeFit:
    """Fit a response surface on coded factors, with ANOVA, lack of fit and diagnostics.

    Parameters
    ----------
    data : path-like, DataFrame or mapping
        The runs, columns matched by name (any order, extra columns ignored): a CSV file
        (``,``/``;``/tab separated, decimal points or commas, ``name [unit]`` headers) or a
        spreadsheet (``.xlsx``, ``.xls``, ``.ods``), or a table already read.
    factors : mapping, optional
        ``name -> (low, high)`` [natural units] coded -1..+1, ``name -> [levels]`` for a
        text factor, or ``name -> None`` to take the range (or levels) from the data.
        Omitted: the factors are inferred from the data (:func:`honed.io.doe.infer_factors`)
        and the result says which and how.
    response : str
        The response column.
    model : {"linear", "2fi", "quadratic"}, str or sequence of str
        A named model, or the terms (``["v", "f", "v:f"]`` or ``"v,f,v:f"``).
    block : str, optional
        A block column: an additive factor, never crossed with the others.
    coding : {"treatment", "sum"}
        Contrasts of text factors and blocks.
    reduce : float, optional
        Drop terms not significant at this level and refit.
    reduce_error : {"auto", "pure_error", "residual"}
        The mean square each term is tested against when reducing (``auto``: pure error when
        the design has replicates, else the residual).
    reduce_method : {"backward", "one-step"}
        Backward elimination, or keep the terms significant in the full model (the paper).
    hierarchy : bool
        Keep hierarchy when reducing.
    lenth : {"me", "sme"}
        The Lenth margin that flags an effect active: individual (ME) or simultaneous (SME).
    level : float
        Confidence level of the critical values and of Lenth's margins [-].
    units : mapping, optional
        Units of factors and the response (``{"v": "m/min", "T": "min"}``); a file's
        ``name [unit]`` headers give them too (they must agree).
    sep, decimal, sheet
        CSV separator and decimal mark (detected when not given), spreadsheet sheet.
    predict : optional
        Points to predict at with CI and PI (``honed doe fit --predict``), in any form
        :func:`predict` takes as ``at``.

    Returns
    -------
    DoeFit

    Raises
    ------
    InputError
        No response, unreadable data, unknown terms or options (see
        :func:`honed.doe.rsm.fit_response_surface`).
    """
    if lenth not in LENTH_CRITERIA:
        raise InputError(f"--lenth {lenth!r} is not supported; choose me or sme")
    loaded, result, full, info = _load_and_fit(
        data,
        factors,
        response,
        block=block,
        units=units,
        sep=sep,
        decimal=decimal,
        sheet=sheet,
        model=model,
        coding=coding,
        level=level,
        reduce=reduce,
        reduce_error=reduce_error,
        reduce_method=reduce_method,
        hierarchy=hierarchy,
    )
    return DoeFit(
        fit=result,
        lenth=_lenth_of(full if full is not None else result, level),
        lenth_criterion=lenth,
        diagnostics=_diagnose(result),
        full_fit=full,
        reduction=info,
        source=loaded.source,
        prediction=None
        if predict is None
        else _prediction(result, predict, level=level, source=None),
    )


# ------------------------------------------------------------------------------------ analyze


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeAnalysis(Outcome):
    """Stationary point, canonical analysis and steepest-ascent path (``honed doe analyze``)."""

    fit: ResponseSurfaceFit
    analysis: CanonicalAnalysis
    path: ResponsePath
    source: DataSource | None = None

    report_title: ClassVar[str] = "honed doe analyze"

    def _units_dict(self) -> dict[str, Any]:
        units: dict[str, Any] = dict(self.analysis.units)
        units.setdefault("factors", {})
        units["response"] = self.fit.units.get("response", "")
        units["stationary_point"] = {
            "coded": "1 (coded units)",
            "natural": dict(units.get("factors", {})),
        }
        units["steepest_ascent"] = dict(self.path.units)
        return units

    def _document(self) -> dict[str, Any]:
        out = self.analysis.to_dict()
        out.pop("units", None)
        out["b"] = self.analysis.b
        out["B"] = self.analysis.B
        out["model"] = list(self.fit.model)
        out["equation"] = self.fit.equation()
        out["path"] = {
            "method": self.path.method,
            "direction": self.path.direction,
            "increment": self.path.increment,
        }
        out["data"] = self.source
        out["warnings"] = list(self.fit.warnings)
        return out

    def summary(self) -> str:
        from honed.doe._format import render_text

        lines: list[Any] = []
        if self.source is not None:
            lines.extend(self.source.notes)
        lines.append(self.fit.equation() + "  (natural units)")
        lines.extend(self.analysis._tables())
        if self.analysis.nature == "first-order":
            lines.append(
                "first-order model: no stationary point; follow the path of steepest ascent"
            )
        lines.extend(self.path._tables())
        lines.extend(f"warning: {w}" for w in self.fit.warnings)
        return render_text(lines)

    def report_heading(self) -> str:
        return f"honed doe analyze: {self.fit.response}"

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import analysis_section
        from honed.report.html import Section

        section = analysis_section(self.fit, self.analysis, self.path)
        return [Section(f"Response-surface analysis: {self.fit.response}", section.blocks)]


def analyze(
    data: PathLike | Any,
    factors: FactorSpec | None = None,
    response: str = "",
    *,
    model: str | Sequence[str] = "quadratic",
    block: str | None = None,
    coding: str = "treatment",
    reduce: float | None = None,
    reduce_error: str = "auto",
    reduce_method: str = "backward",
    hierarchy: bool = True,
    at: Mapping[str, str] | None = None,
    threshold: float = 0.1,
    distances: Sequence[float] | None = None,
    descent: bool = False,
    level: float = 0.95,
    units: Mapping[str, str] | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
) -> DoeAnalysis:
    """Canonical analysis of a fitted surface: stationary point, eigenvalues, steepest path.

    Parameters
    ----------
    data, factors, response, model, block, coding, reduce, reduce_error, reduce_method,
    hierarchy, level, units, sep, decimal, sheet
        As :func:`fit` (default model ``quadratic``; reduction keeps hierarchy).
    at : mapping, optional
        Level of each text factor (required when the model has one) and of the block
        (default: the average over blocks).
    threshold : float
        Eigenvalues below ``threshold``·max|λ| count as zero: a ridge (rsm's 0.1) [-].
    distances : sequence of float, optional
        Distances of the steepest-ascent table [coded units] (default 0, 0.5, ..., 5; at
        most 10 000).
    descent : bool
        Steepest descent (minimize) instead of ascent.

    Returns
    -------
    DoeAnalysis
        ``to_dict()`` has DESIGN.md's keys: ``stationary_point{coded, natural}``,
        ``eigenvalues``, ``eigenvectors``, ``nature``, ``steepest_ascent``.
    """
    from honed.doe.analysis import DEFAULT_DISTANCES, analyze_response_surface, steepest_ascent

    loaded, result, _, _ = _load_and_fit(
        data,
        factors,
        response,
        block=block,
        units=units,
        sep=sep,
        decimal=decimal,
        sheet=sheet,
        model=model,
        coding=coding,
        level=level,
        reduce=reduce,
        reduce_error=reduce_error,
        reduce_method=reduce_method,
        hierarchy=hierarchy,
    )
    steps = DEFAULT_DISTANCES if distances is None else tuple(float(d) for d in distances)
    at = None if at is None else {str(k): _level_text(v) for k, v in at.items()}
    analysis = analyze_response_surface(result, at=at, threshold=threshold, distances=steps)
    path = steepest_ascent(result, distances=steps, descent=descent, at=at)
    return DoeAnalysis(fit=result, analysis=analysis, path=path, source=loaded.source)


# ------------------------------------------------------------------------------------ predict


@dataclass(frozen=True, slots=True, kw_only=True)
class DoePrediction(Outcome):
    """Predictions with confidence (mean) and prediction (new run) intervals (``doe predict``)."""

    fit: ResponseSurfaceFit
    confidence: ResponsePrediction
    prediction: ResponsePrediction
    settings: dict[str, list[Any]]
    source: DataSource | None = None

    report_title: ClassVar[str] = "honed doe predict"

    def _units_dict(self) -> dict[str, Any]:
        ru = self.fit.units.get("response", "")
        return {
            "factors": dict(self.fit.units.get("factors", {})),
            "response": ru,
            "mean": ru,
            "stderr_mean": ru,
            "stderr_prediction": ru,
            "confidence_interval": ru,
            "prediction_interval": ru,
        }

    def rows(self) -> list[dict[str, Any]]:
        """One dict per point: its settings, the mean, both standard errors and intervals."""
        c, p = self.confidence, self.prediction
        names = list(self.settings)
        return [
            {
                "point": i + 1,
                "settings": {n: self.settings[n][i] for n in names},
                "mean": float(c.mean[i]),
                "stderr_mean": float(c.stderr[i]),
                "confidence_interval": [float(c.lower[i]), float(c.upper[i])],
                "stderr_prediction": float(p.stderr[i]),
                "prediction_interval": [float(p.lower[i]), float(p.upper[i])],
            }
            for i in range(c.mean.size)
        ]

    def _document(self) -> dict[str, Any]:
        return {
            "response": self.fit.response,
            "model": list(self.fit.model),
            "level": self.confidence.level,
            "df_residual": self.fit.df_residual,
            "sigma": self.fit.sigma,
            "equation": self.fit.equation(),
            "points": self.rows(),
            "data": self.source,
            "warnings": list(self.fit.warnings),
        }

    def table(self) -> Any:
        """The predictions as a fixed-width table (text and HTML)."""
        from honed.doe._format import Table, fmt_number

        fu = self.fit.units.get("factors", {})
        ru = self.fit.units.get("response", "")
        lvl = f"{self.confidence.level:.0%}"
        heads = ["point", *[_unit_label(n, fu.get(n, "")) for n in self.settings]]
        heads += ["predicted", "SE (mean)", f"{lvl} CI low", "CI high", f"{lvl} PI low", "PI high"]
        cells = []
        for row in self.rows():
            cells.append(
                [
                    str(row["point"]),
                    *[
                        fmt_number(v, 6) if not isinstance(v, str) else v
                        for v in row["settings"].values()
                    ],
                    fmt_number(row["mean"], 6),
                    fmt_number(row["stderr_mean"], 4),
                    *[fmt_number(v, 6) for v in row["confidence_interval"]],
                    *[fmt_number(v, 6) for v in row["prediction_interval"]],
                ]
            )
        return Table(
            f"{_unit_label(self.fit.response, ru)} predicted: CI = confidence interval of the "
            f"mean, PI = prediction interval of one new run (t on {self.fit.df_residual} "
            "residual df)",
            heads,
            cells,
        )

    def summary(self) -> str:
        from honed.doe._format import render_text

        lines: list[Any] = []
        if self.source is not None:
            lines.extend(self.source.notes)
        lines.append(self.fit.equation() + "  (natural units)")
        lines.append(self.table())
        lines.extend(f"warning: {w}" for w in self.fit.warnings)
        return render_text(lines)

    def report_heading(self) -> str:
        return f"honed doe predict: {self.fit.response}"

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import prediction_section
        from honed.report.html import Section

        section = prediction_section(self)
        return [Section(f"Predictions: {self.fit.response}", section.blocks)]


def _points_from(
    points: PathLike | Mapping[str, Any] | Sequence[Mapping[str, Any]] | Any,
    wanted: Sequence[str],
    optional: Sequence[str],
) -> dict[str, list[Any]]:
    """Points as columns by name: from a CSV/spreadsheet, a table, one mapping or a list of them."""
    if isinstance(points, str | os.PathLike):
        from honed.io.tables import Column, read_columns

        read = read_columns(
            points,
            [Column(n, "auto") for n in wanted]
            + [Column(n, "auto", required=False) for n in optional],
            what="points",
        )
        return {n: read[n].tolist() for n in [*wanted, *optional] if n in read}
    if isinstance(points, Sequence) and not isinstance(points, str):
        rows = list(points)
        if not rows or not all(isinstance(r, Mapping) for r in rows):
            raise InputError("give the points as mappings of factor name to value, one per point")
        names = list(rows[0])
        for i, r in enumerate(rows, 1):
            if list(r) != names and set(r) != set(names):
                raise InputError(
                    f"point {i} names {', '.join(map(str, r))} but point 1 names "
                    f"{', '.join(map(str, names))}; give every point the same factors"
                )
        return {str(n): [r[n] for r in rows] for n in names}
    table: Any = points
    available = _columns(table)
    out: dict[str, list[Any]] = {}
    for n in available:
        values = table[n]
        values = values.to_numpy() if hasattr(values, "to_numpy") else values
        out[n] = np.atleast_1d(np.asarray(values, dtype=object)).ravel().tolist()
    return out


def predict(
    data: PathLike | Any,
    factors: FactorSpec | None = None,
    response: str = "",
    *,
    at: PathLike | Mapping[str, Any] | Sequence[Mapping[str, Any]] | Any,
    model: str | Sequence[str] = "2fi",
    block: str | None = None,
    coding: str = "treatment",
    reduce: float | None = None,
    reduce_error: str = "auto",
    reduce_method: str = "backward",
    hierarchy: bool = False,
    level: float = 0.95,
    units: Mapping[str, str] | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
) -> DoePrediction:
    """Predict the response at given settings, with confidence and prediction intervals.

    Parameters
    ----------
    data, factors, response, model, block, coding, reduce, reduce_error, reduce_method,
    hierarchy, level, units, sep, decimal, sheet
        The fit, as :func:`fit`.
    at : path-like, mapping, sequence of mappings or DataFrame
        The points, by factor name in natural units: a CSV/spreadsheet of points (other
        columns ignored), a mapping of name to values (``{"v": [20, 30], "f": [0.1, 0.1]}``),
        one mapping per point, or a DataFrame.  Every factor must be given; the block may be
        left out (the average over blocks).

    Returns
    -------
    DoePrediction
        ``confidence`` (of the mean response) and ``prediction`` (of one new run) at
        ``level``, t on the residual degrees of freedom.

    Raises
    ------
    InputError
        A missing or unknown factor in the points, more than 100 000 points.
    DegenerateError
        A saturated model (no residual degrees of freedom: no interval).
    """
    loaded, result, _, _ = _load_and_fit(
        data,
        factors,
        response,
        block=block,
        units=units,
        sep=sep,
        decimal=decimal,
        sheet=sheet,
        model=model,
        coding=coding,
        level=level,
        reduce=reduce,
        reduce_error=reduce_error,
        reduce_method=reduce_method,
        hierarchy=hierarchy,
    )
    return _prediction(result, at, level=level, source=loaded.source)


def _prediction(
    result: ResponseSurfaceFit, at: Any, *, level: float, source: DataSource | None
) -> DoePrediction:
    """CI and PI of ``result`` at the points ``at`` (by factor name)."""
    from honed.doe.rsm import predict_response

    wanted = [*result.factor_names, *result.categorical]
    optional = [result.block] if result.block else []
    columns = _points_from(at, wanted, optional)
    missing = [n for n in wanted if n not in columns]
    extra = [n for n in columns if n not in wanted and n not in optional]
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"lack {', '.join(map(repr, missing))}")
        if extra:
            parts.append(f"name {', '.join(map(repr, extra))}, which the model does not have")
        raise InputError(
            f"the points {' and '.join(parts)}; give every factor by name ({', '.join(wanted)})"
            + (f", and optionally the block {result.block!r}" if result.block else "")
        )
    counts = {len(v) for v in columns.values()}
    if len(counts) != 1:
        raise InputError("the points' columns have different lengths; give one value per point")
    count = counts.pop()
    if not 1 <= count <= MAX_POINTS:
        raise InputError(
            f"give 1 to {MAX_POINTS} points (each is a row of the output); got {count}"
        )
    settings: dict[str, list[Any]] = {}
    for name in [*wanted, *optional]:
        if name not in columns:
            continue
        if name in result.factor_names:
            try:
                settings[name] = [float(v) for v in columns[name]]
            except (TypeError, ValueError):
                bad = next(v for v in columns[name] if not _is_number(v))
                raise InputError(
                    f"point value {bad!r} of factor {name!r} is not a number; give the "
                    "setting in the factor's natural units"
                ) from None
        else:
            settings[name] = [_level_text(v) for v in columns[name]]
    conf = predict_response(result, settings, interval="confidence", level=level)
    pred = predict_response(result, settings, interval="prediction", level=level)
    return DoePrediction(
        fit=result, confidence=conf, prediction=pred, settings=settings, source=source
    )


def _level_text(value: Any) -> str:
    """A text-factor or block level as the data spell it: ``2.0`` -> ``"2"`` (as the fit does)."""
    if isinstance(value, float | np.floating) and float(value).is_integer():
        return str(int(value))
    return str(value).strip()


def _is_number(value: Any) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


# ---------------------------------------------------------------------------------- optimize


@dataclass(frozen=True, slots=True, kw_only=True)
class OptimizationProblem:
    """A spec made ready for the optimizer: response functions, goals and fitted models.

    ``responses`` maps every response to a callable of an ``(n, k)`` array of natural factor
    values (an :class:`~honed.doe.expressions.Expression` or a fit's ``evaluate``);
    ``equations`` holds the parsed equations, ``fits`` the fitted models, ``sources`` the
    text shown in reports and ``units`` the unit of each factor and response (the spec's
    ``unit`` keys and the data files' ``name [unit]`` headers).
    """

    spec: OptimizationSpec
    responses: dict[str, Callable[[np.ndarray], np.ndarray]]
    equations: dict[str, Any]
    fits: dict[str, ResponseSurfaceFit]
    sources: dict[str, str]
    units: dict[str, str] = field(default_factory=dict)

    @property
    def factors(self) -> dict[str, tuple[float, float]]:
        return self.spec.factors

    @property
    def goals(self) -> dict[str, DesirabilityGoal]:
        return self.spec.goals

    @property
    def steps(self) -> dict[str, float | None]:
        return self.spec.steps

    @property
    def levels(self) -> dict[str, tuple[str, ...]]:
        """Text factors and the levels searched over."""
        return self.spec.levels


def build_problem(spec: OptimizationSpec) -> OptimizationProblem:
    """Compile a spec's equations and fit its ``data = "runs.csv"`` responses.

    Raises
    ------
    InputError
        A data file that cannot be read or fitted (the message names the spec table).
    """
    from honed.doe.expressions import parse_expression
    from honed.doe.rsm import fit_response_surface, reduce_response_surface
    from honed.io.doe import read_doe_data

    names = list(spec.factors)
    responses: dict[str, Callable[[np.ndarray], np.ndarray]] = {}
    equations: dict[str, Any] = {}
    fits: dict[str, ResponseSurfaceFit] = {}
    sources: dict[str, str] = {}
    units = dict(spec.units)
    for name, entry in spec.responses.items():
        if entry.equation is not None:
            expr = parse_expression(entry.equation, names, what=f"{entry.where}: equation")
            equations[name] = expr
            responses[name] = expr.evaluate
            sources[name] = entry.equation
            continue
        assert entry.data is not None
        text = list(spec.levels)
        frame = read_doe_data(entry.data, names, [name], categorical=text)
        try:
            wanted = {n: u for n, u in units.items() if n in (*names, *text, name)}
            given = _merge_units(frame.units, wanted, [*names, *text, name])
            for key, unit in given.items():
                units.setdefault(key, unit)
            model = fit_response_surface(
                frame,
                {**spec.factors, **spec.levels},
                name,
                model=entry.model,
                units=given or None,
            )
            if entry.reduce is not None:
                model = reduce_response_surface(
                    model,
                    alpha=entry.reduce,
                    error="pure_error" if model.df_pure_error > 0 else "residual",
                )
        except HonedError as exc:
            raise type(exc)(f"{entry.where}: {exc}") from None
        fits[name] = model
        responses[name] = model.evaluate
        label = entry.model if isinstance(entry.model, str) else ", ".join(entry.model)
        sources[name] = f"fitted ({label}) to {entry.data}: {model.equation()}"
    return OptimizationProblem(
        spec=spec,
        responses=responses,
        equations=equations,
        fits=fits,
        sources=sources,
        units=units,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Robustness(Outcome):
    """The optimum and its alternatives re-evaluated under setting noise and model error."""

    trials: int
    seed: int | None
    setting_sd: dict[str, float]
    points: list[RobustnessResult]
    most_robust: int
    units: dict[str, str] = field(default_factory=dict)

    _units: ClassVar[dict[str, str]] = {
        "factors": "natural units of the spec",
        "setting_sd": "natural units of the spec",
        "desirability": "1",
        "probability": "1",
    }

    def _units_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(self._units)
        if self.units:
            out["factors"] = out["setting_sd"] = dict(self.units)
        return out

    def _document(self) -> dict[str, Any]:
        rows = []
        for point in self.points:
            row = point.to_dict()
            row.pop("units", None)
            rows.append(row)
        return {
            "trials": self.trials,
            "seed": self.seed,
            "setting_sd": self.setting_sd,
            "points": rows,
            "most_robust": self.most_robust,
        }

    def summary(self) -> str:
        sd = (
            ", ".join(
                f"{k} = {v:g}" + (f" {self.units[k]}" if self.units.get(k) else "")
                for k, v in self.setting_sd.items()
            )
            or "none"
        )
        uncertain = "on" if self.points[0].coefficient_uncertainty else "off"
        lines = [
            f"robustness: {self.trials} trials (seed {self.seed}), setting sd {sd}, "
            f"coefficient uncertainty {uncertain}",
            f"{'point':>6} {'D nominal':>10} {'D mean':>8} {'D sd':>7} {'D 5%':>7} {'P(D>0)':>7}"
            f" {'P(held)':>8}  factors",
        ]
        for i, res in enumerate(self.points):
            label = "opt" if i == 0 else f"alt {i}"
            mark = " *" if i == self.most_robust else ""
            lines.append(
                f"{label:>6} {res.nominal_overall:>10.4f} {res.mean_overall:>8.4f} "
                f"{res.sd_overall:>7.4f} {res.quantiles_overall['0.05']:>7.4f} "
                f"{res.probability_feasible:>7.3f} {res.probability_held:>8.3f}  "
                + ", ".join(
                    f"{k}={v:.5g}" + (f" {self.units[k]}" if self.units.get(k) else "")
                    for k, v in res.factors.items()
                )
                + mark
            )
        lines.append("* most robust: highest mean D under the noise")
        return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeOptimum(Outcome):
    """The maximum composite desirability of a spec (``honed doe optimize``).

    ``intervals`` holds, for each response fitted to data, its prediction at the optimum with
    the confidence interval of the mean (``ci``) and the prediction interval of one new part
    (``pi``) at ``level``; a response given as an equation has none (no data, no error).
    """

    problem: OptimizationProblem
    optimum: DesirabilityOptimum
    robustness: Robustness | None = None
    title: str = ""
    level: float = 0.95
    intervals: dict[str, dict[str, Any]] = field(default_factory=dict)

    report_title: ClassVar[str] = "honed doe optimize"
    text_lists_warnings: ClassVar[bool] = True

    def _units_dict(self) -> dict[str, Any]:
        u = self.problem.units
        responses = {n: u.get(n, "") for n in self.problem.spec.responses}
        return {
            "factors": {n: u.get(n, "") for n in [*self.problem.factors, *self.problem.levels]},
            "responses": responses,
            "intervals": {n: responses[n] for n in self.intervals},
            "desirability": "1",
            "overall": "1",
            "region": {
                "sphere": "coded units (low..high -> -1..+1)",
                "constraints": "natural units",
            },
        }

    def _document(self) -> dict[str, Any]:
        opt = self.optimum
        out: dict[str, Any] = {
            "factors": opt.factors,
            "responses": opt.responses,
            "desirability": opt.desirability,
            "overall": opt.overall,
            "alternatives": [a.to_dict() for a in opt.alternatives],
            "method": opt.method,
            "feasible_fraction": opt.feasible_fraction,
            "n_evaluations": opt.n_evaluations,
            "steps": opt.steps,
            "objective": opt.objective,
            "region": opt.region,
            "level": self.level,
            "intervals": self.intervals,
            "adequacy": opt.adequacy,
            "start": opt.start,
            "basin": opt.basin,
            "warnings": list(opt.warnings),
        }
        if self.robustness is not None:
            out["robustness"] = self.robustness.to_dict()
        return out

    def recommendation(self) -> list[Any]:
        """The optimum in shop terms: each factor's setting with its unit, each response's
        prediction with its unit, interval, goal and desirability (fixed-width tables)."""
        from honed.doe._format import DASH, Table, fmt_number

        p, opt = self.problem, self.optimum
        units = p.units
        factor_rows = []
        for name, value in opt.factors.items():
            if name in p.levels:
                factor_rows.append(
                    [name, str(value), units.get(name, ""), ", ".join(p.levels[name])]
                )
                continue
            low, high = p.factors[name]
            step = p.steps.get(name)
            span = f"{fmt_number(low)}..{fmt_number(high)}" + (
                f" in steps of {fmt_number(step)}" if step else ""
            )
            factor_rows.append([name, fmt_number(value, 6), units.get(name, ""), span])
        lvl = f"{self.level:.0%}"
        response_rows = []
        for name, value in opt.responses.items():
            goal = p.goals.get(name)
            iv = self.intervals.get(name)
            ci = pi = DASH
            if iv is not None:
                ci = f"{fmt_number(iv['ci'][0], 5)} .. {fmt_number(iv['ci'][1], 5)}"
                pi = f"{fmt_number(iv['pi'][0], 5)} .. {fmt_number(iv['pi'][1], 5)}"
            response_rows.append(
                [
                    name,
                    fmt_number(value, 6),
                    units.get(name, ""),
                    ci,
                    pi,
                    _goal_text(goal),
                    fmt_number(opt.desirability[name], 4) if name in opt.desirability else DASH,
                ]
            )
        for name, goal in p.spec.categorical.items():
            if name in opt.desirability:
                response_rows.append(
                    [
                        name,
                        str(opt.factors.get(name, DASH)),
                        "",
                        DASH,
                        DASH,
                        "categorical "
                        + ", ".join(f"{k} {fmt_number(v)}" for k, v in goal.values.items()),
                        fmt_number(opt.desirability[name], 4),
                    ]
                )
        pessimistic = (
            f", the {lvl} prediction bounds' desirability (pessimistic)"
            if opt.objective == "pessimistic"
            else ""
        )
        out: list[Any] = [
            Table(
                f"Recommended setting: composite desirability D = {fmt_number(opt.overall, 4)} "
                f"({opt.method}{pessimistic})",
                ["factor", "setting", "unit", "allowed"],
                factor_rows,
            ),
            Table(
                f"Predicted responses at that setting ({lvl} CI: of the mean response; {lvl} "
                "PI: of one new part)",
                ["response", "predicted", "unit", f"{lvl} CI", f"{lvl} PI", "goal", "d"],
                response_rows,
            ),
        ]
        without = [n for n in opt.responses if n not in self.intervals]
        if without:
            out.append(
                "no interval for "
                + ", ".join(without)
                + ": given as equations in the spec, without data to say their error (give "
                'data = "runs.csv" to fit them instead)'
            )
        return out

    def region_text(self) -> str:
        """The search region in words: ``box; sphere of radius 1.5 (coded); v + 100*f <= 40``."""
        from honed.doe._format import fmt_number

        region = self.optimum.region or {}
        parts = ["factor box" if region.get("box", True) else "no factor box"]
        if region.get("sphere") is not None:
            rho = float(region["sphere"])
            radius = self.sphere_radius()
            at = f", the optimum at {fmt_number(radius, 6)}" if radius is not None else ""
            parts.append(f"sphere of radius {fmt_number(rho)} in coded units{at}")
        parts += [f"{c} (natural units)" for c in region.get("constraints", [])]
        return "search region: " + "; ".join(parts)

    def sphere_radius(self) -> float | None:
        """The optimum's distance from the centre in coded units (``low..high -> ±1``), or
        None when the region has no sphere."""
        if (self.optimum.region or {}).get("sphere") is None:
            return None
        total = 0.0
        for name, (low, high) in self.problem.factors.items():
            coded = (float(self.optimum.factors[name]) - 0.5 * (low + high)) / (0.5 * (high - low))
            total += coded * coded
        return math.sqrt(total)

    def _setting_text(self, factors: Mapping[str, Any]) -> str:
        units = self.problem.units
        return ", ".join(
            f"{k} = {v}"
            if isinstance(v, str)
            else f"{k} = {v:.4g}" + (f" {units[k]}" if units.get(k) else "")
            for k, v in factors.items()
        )

    def adequacy_lines(self) -> list[str]:
        """One line per fitted model that drives the optimum: lack-of-fit p, predicted R²."""
        from honed.doe._format import fmt_number, fmt_p

        out = []
        for name, a in self.optimum.adequacy.items():
            verdict = "adequate" if a.get("adequate") else "NOT adequate"
            out.append(
                f"model of {name}: lack-of-fit p {fmt_p(a.get('lack_of_fit_p'))}, predicted R² "
                f"{fmt_number(a.get('pred_r_squared'), 4)}: {verdict}"
            )
        return out

    def summary(self) -> str:
        from honed.doe._format import render_text

        opt = self.optimum
        lines: list[Any] = self.recommendation()
        lines.append(self.region_text())
        lines.extend(self.adequacy_lines())
        lines.append(f"feasible fraction of the region (screening): {opt.feasible_fraction:.4g}")
        for i, alt in enumerate(opt.alternatives, 1):
            basin = f" (basin of {alt.basin} starts)" if alt.basin else ""
            lines.append(
                f"alternative {i}: D = {alt.overall:.4f} at {self._setting_text(alt.factors)}{basin}"
            )
        lines.extend(f"warning: {w}" for w in opt.warnings)
        text = render_text(lines)
        if self.robustness is not None:
            text += "\n\n" + self.robustness.summary()
        return text

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        return [self.optimum_section(level=2)]

    def held_responses(self) -> dict[str, Callable[[np.ndarray], np.ndarray]]:
        """The response functions of the numeric factors, with each text factor held at the
        optimum's level (for profiles and contour slices)."""
        p, opt = self.problem, self.optimum
        if not p.levels:
            return p.responses
        names = list(p.factors)
        at = {t: str(opt.factors[t]) for t in p.levels}

        def holding(fit: Any) -> Callable[[np.ndarray], np.ndarray]:
            def evaluate(x: np.ndarray) -> np.ndarray:
                x = np.atleast_2d(np.asarray(x, dtype=float))
                columns: dict[str, Any] = {n: x[:, j] for j, n in enumerate(names)}
                columns.update({t: [v] * x.shape[0] for t, v in at.items()})
                wanted = [*fit.factor_names, *fit.categorical]
                return np.asarray(fit.evaluate({k: columns[k] for k in wanted if k in columns}))

            return evaluate

        return {n: holding(p.fits[n]) if n in p.fits else fn for n, fn in p.responses.items()}

    def optimum_section(self, *, level: int = 3, title: str | None = None) -> Section:
        """Optimum, alternatives, contour overlays of factor pairs and the desirability profile."""
        from honed.doe._format import render_text
        from honed.doe.optimize import profile_desirability, slice_desirability
        from honed.report.doe import optimum_section
        from honed.report.html import Section

        p, opt = self.problem, self.optimum
        names = list(p.factors)
        held = self.held_responses()
        point = {n: opt.factors[n] for n in names}
        prof = profile_desirability(point, p.factors, held, p.goals)
        pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)][:3]
        slices = [slice_desirability(point, p.factors, held, p.goals, pair) for pair in pairs]
        section = optimum_section(
            opt,
            profile=prof,
            slices=slices,
            sources=p.sources,
            title=title or self.title or p.spec.path,
            units=p.units,
            recommendation=render_text(self.recommendation()),
            factors=p.factors,
        )
        if level == 3:
            return section
        return Section("Desirability optimum", section.blocks, level=level)


def _goal_text(goal: Any) -> str:
    """``maximize 5..20``, ``target 40 in 30..50``, or a dash (reported only)."""
    from honed.doe._format import DASH, fmt_number

    if goal is None:
        return DASH
    kind = str(getattr(goal, "goal", ""))
    low, high = getattr(goal, "low", None), getattr(goal, "high", None)
    if low is None or high is None or not (math.isfinite(low) and math.isfinite(high)):
        return kind
    if kind == "target" and getattr(goal, "target", None) is not None:
        return f"target {fmt_number(goal.target)} in {fmt_number(low)}..{fmt_number(high)}"
    return f"{kind} {fmt_number(low)}..{fmt_number(high)}"


def _optimum_intervals(
    problem: OptimizationProblem, factors: Mapping[str, float], level: float
) -> dict[str, dict[str, Any]]:
    """CI and PI of each fitted response at a setting (rsm's predict_response)."""
    from honed.doe.rsm import predict_response

    point: dict[str, list[Any]] = {n: [float(factors[n])] for n in problem.factors}
    point.update({n: [str(factors[n])] for n in problem.levels if n in factors})
    out: dict[str, dict[str, Any]] = {}
    for name, model in problem.fits.items():
        if model.df_residual <= 0:
            continue
        conf = predict_response(model, point, interval="confidence", level=level)
        pred = predict_response(model, point, interval="prediction", level=level)
        out[name] = {
            "mean": float(conf.mean[0]),
            "stderr_mean": float(conf.stderr[0]),
            "ci": [float(conf.lower[0]), float(conf.upper[0])],
            "stderr_prediction": float(pred.stderr[0]),
            "pi": [float(pred.lower[0]), float(pred.upper[0])],
            "level": level,
            "df_residual": model.df_residual,
        }
    return out


def _robustness(
    problem: OptimizationProblem,
    optimum: DesirabilityOptimum,
    *,
    trials: int,
    setting_sd: Mapping[str, float],
    seed: int | None,
    scheduler: Any,
    progress: Progress,
) -> Robustness:
    from honed.doe.robustness import evaluate_robustness, response_from_equation, response_from_fit
    from honed.parallel import open_scheduler

    names = list(problem.factors)
    responses = []
    for name, goal in problem.goals.items():
        if name in problem.fits:
            responses.append(response_from_fit(problem.fits[name], goal, name=name))
        else:
            responses.append(
                response_from_equation(problem.equations[name], goal, name=name, factor_names=names)
            )
    points = [optimum.factors] + [a.factors for a in optimum.alternatives][: ROBUST_POINTS - 1]
    sd = dict(setting_sd)
    with (
        progress.task("robustness", total=trials * len(points)) as advance,
        open_scheduler(scheduler) as executor,  # one cluster for every point
    ):
        results = [
            evaluate_robustness(
                responses,
                point,
                setting_sd=sd,
                coefficient_uncertainty=True,
                trials=trials,
                rng=seed,
                scheduler=executor,
                progress=advance,
            )
            for point in points
        ]
    best = max(range(len(results)), key=lambda i: results[i].mean_overall)
    return Robustness(
        trials=trials,
        seed=seed,
        setting_sd=sd,
        points=results,
        most_robust=best,
        units={n: u for n, u in problem.units.items() if n in problem.factors},
    )


def _check_setting_sd(setting_sd: Mapping[str, float], factors: Sequence[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, value in setting_sd.items():
        if name not in factors:
            raise InputError(
                f"--setting-sd names unknown factor {name!r}; the factors are {', '.join(factors)}"
            )
        number = float(value)
        if not number >= 0.0 or not math.isfinite(number):
            raise InputError(
                f"--setting-sd {name}={value!r}: the standard deviation must be a finite "
                "number >= 0"
            )
        out[name] = number
    return out


def _spec_options(
    loaded: OptimizationSpec, level: float | None, strict: bool, objective: str | None
) -> tuple[float, bool, str, dict[str, Any]]:
    """Level, strictness, objective and the optimizer's keyword options of a spec.

    Only the size options the spec sets are passed on: the core's own defaults
    (:func:`honed.doe.optimize.optimize_desirability`) are the tuned ones.
    """
    opts = loaded.options
    lvl = float(opts.get("level", 0.95) if level is None else level)
    if not 0.0 < lvl < 1.0:
        raise InputError(f"--level must be a confidence level between 0 and 1; got {level!r}")
    goal = str(opts.get("objective", "mean") if objective is None else objective)
    from honed.io.doe import SPEC_OBJECTIVES

    if goal not in SPEC_OBJECTIVES:
        raise InputError(
            f"objective {goal!r} is not supported; choose " + " or ".join(SPEC_OBJECTIVES)
        )
    sizes: dict[str, Any] = {
        key: int(opts[key])
        for key in ("n_alternatives", "n_screen", "n_starts", "n_candidates")
        if key in opts
    }
    return lvl, bool(strict or opts.get("strict", False)), goal, sizes


def optimize(
    spec: PathLike | OptimizationSpec | Any,
    *,
    robustness: int = 0,
    setting_sd: Mapping[str, float] | None = None,
    rng: np.random.Generator | int | None = 0,
    scheduler: Any = None,
    progress: Progress | None = None,
    title: str = "",
    level: float | None = None,
    strict: bool = False,
    objective: str | None = None,
) -> DoeOptimum:
    """Maximize the composite desirability of a spec; optionally test the optimum's robustness.

    Parameters
    ----------
    spec : path-like, Traversable or OptimizationSpec
        The spec (TOML, docs/doe.md) or one already read: factors (numeric, or text with
        levels and a categorical goal), responses with goals, the ``[region]`` (sphere in
        coded units, linear constraints in natural units) and ``[options]``.
    robustness : int
        Monte Carlo trials re-evaluating the optimum and up to five alternatives under
        ``setting_sd`` noise and the fitted coefficients' uncertainty (0: off, else >= 2).
    setting_sd : mapping, optional
        Standard deviation of each factor setting [its natural units].
    rng : numpy Generator, int or None
        Randomness of the robustness trials (the optimizer's seed is the spec's
        ``[options] seed``).
    scheduler : str, Executor or None
        Where the robustness trials run (:mod:`honed.parallel`).
    progress : Progress, optional
        Progress of the robustness trials.
    title : str
        Heading of the optimum in a report (default: the spec path).
    level : float, optional
        Confidence level of the intervals at the optimum and of the pessimistic bounds [-]
        (default: the spec's ``[options] level``, else 0.95).
    strict : bool
        Refuse a fitted model driving the optimum with lack-of-fit p < 0.05 or negative
        predicted R² (also when the spec sets ``strict = true``); else it is a warning.
    objective : {"mean", "pessimistic"}, optional
        Overrides the spec's ``[options] objective``.

    Returns
    -------
    DoeOptimum

    Raises
    ------
    InputError
        A bad spec (see :func:`honed.io.doe.load_optimization_spec`), bad robustness options,
        an inadequate model when strict.
    DegenerateError
        No setting in the region meets every goal.
    """
    from honed.doe.optimize import optimize_desirability
    from honed.io.doe import OptimizationSpec, load_optimization_spec

    if robustness < 0 or robustness == 1:
        raise InputError(f"--robustness must be 0 (off) or at least 2 trials; got {robustness}")
    loaded = spec if isinstance(spec, OptimizationSpec) else load_optimization_spec(spec)
    if not loaded.goals:
        needs = "robustness" if robustness else "optimizing"
        raise InputError(
            f"the spec has no response with a goal; {needs} needs at least one ({loaded.path})"
        )
    lvl, strict_on, goal, sizes = _spec_options(loaded, level, strict, objective)
    if robustness and loaded.levels:
        raise InputError(
            f"--robustness works on numeric factors only; the spec ({loaded.path}) has the text "
            f"factor {next(iter(loaded.levels))!r} (fix its level in the data or leave "
            "--robustness out)"
        )
    sd = _check_setting_sd(setting_sd or {}, list(loaded.factors))
    problem = build_problem(loaded)
    try:
        best = optimize_desirability(
            problem.factors,
            problem.responses,
            {**problem.goals, **loaded.categorical},
            region=loaded.region,
            steps=problem.steps,
            levels=loaded.levels or None,
            objective=goal,
            level=lvl,
            strict=strict_on,
            units=problem.units,
            rng=int(loaded.options.get("seed", 0)),
            **sizes,
        )
    except InputError as exc:
        text = str(exc).replace(
            "pass strict=False to accept it",
            "leave out --strict (and strict = true in [options]) to accept it with a warning",
        )
        raise InputError(f"spec file {loaded.path}: {text}") from None
    robust = None
    if robustness:
        robust = _robustness(
            problem,
            best,
            trials=robustness,
            setting_sd=sd,
            seed=seed_of(rng),
            scheduler=scheduler,
            progress=progress or SILENT,
        )
    return DoeOptimum(
        problem=problem,
        optimum=best,
        robustness=robust,
        title=title,
        level=lvl,
        intervals=_optimum_intervals(problem, best.factors, lvl),
    )


# --------------------------------------------------------------------------------- reproduce


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeReproduction(Outcome):
    """Eqs. (4)-(8), Table 5, Sec. 2.6 and Table 6 of Subhas et al. recomputed from Table 3.

    ``markdown`` is the file the Markdown tables were written to (if any); ``as_markdown``
    makes ``summary()`` the Markdown tables (``--markdown``), as ``honed edge reproduce``.
    """

    reproduction: PaperReproduction
    markdown: str | None = None
    as_markdown: bool = False

    _units: ClassVar[dict[str, str]] = {
        "sigma": "MPa",
        "Ra": "um",
        "T": "min",
        "DIMI": "um",
        "MRR": "mm^3/min",
    }
    report_title: ClassVar[str] = "Subhas et al. (2000) reproduced"

    def _document(self) -> dict[str, Any]:
        return self.reproduction.to_dict()

    def to_markdown(self) -> str:
        """Every reproduced table as Markdown (the body of docs/reproduction.md, section 2)."""
        return self.reproduction.to_markdown()

    def summary(self) -> str:
        text = self.to_markdown()
        if self.markdown is not None and not self.as_markdown:
            text += f"\n\nMarkdown written to {self.markdown}"
        return text

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import reproduction_section
        from honed.report.html import Section

        blocks = reproduction_section(self.reproduction).blocks
        return [Section("Subhas et al. (2000) reproduced", blocks)]


def reproduce(*, markdown: PathLike | None = None, as_markdown: bool = False) -> DoeReproduction:
    """Recompute the paper's equations and tables from the embedded Table 3.

    Parameters
    ----------
    markdown : path-like, optional
        Also write the tables as Markdown here (atomically).
    as_markdown : bool
        The text is the Markdown tables (``honed doe reproduce --markdown``).
    """
    from honed.doe.paper import reproduce_subhas2000
    from honed.io.doe import read_paper_table3

    result = reproduce_subhas2000(read_paper_table3())
    if markdown is not None:
        write_text(markdown, result.to_markdown())
    return DoeReproduction(
        reproduction=result,
        markdown=None if markdown is None else str(markdown),
        as_markdown=as_markdown,
    )

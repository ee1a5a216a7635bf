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
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from honed.errors import HonedError, InputError
from honed.workflows._base import SILENT, Outcome, Progress, seed_of, write_text

if TYPE_CHECKING:  # pragma: no cover
    from honed.doe.designs import Design
    from honed.doe.desirability import DesirabilityGoal
    from honed.doe.optimize import DesirabilityOptimum
    from honed.doe.paper import PaperReproduction
    from honed.doe.robustness import RobustnessResult
    from honed.doe.rsm import LenthResult, ResponseSurfaceFit
    from honed.io.doe import OptimizationSpec
    from honed.report.html import Section

__all__ = [
    "DESIGN_KINDS",
    "DoeDesign",
    "DoeFit",
    "DoeOptimum",
    "DoeReproduction",
    "OptimizationProblem",
    "Robustness",
    "build_problem",
    "design",
    "fit",
    "optimize",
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

    def _document(self) -> dict[str, Any]:
        return self.design.to_dict()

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
        Write the runs here as CSV (``run``, factors, ``point_type``).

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
        )
    elif kind == "central-composite":
        made = design_central_composite(
            bounds,
            alpha=alpha,
            generators=list(generators),
            center=runs,
            randomize=randomize,
            rng=rng,
        )
    else:
        if generators:
            raise InputError("--generator applies to factorial and central-composite designs only")
        made = design_box_behnken(bounds, center=runs, randomize=randomize, rng=rng)
    if output is not None:
        from honed.io.tables import write_table

        write_table(output, made.columns())
    return DoeDesign(design=made, output=None if output is None else str(output))


# ---------------------------------------------------------------------------------------- fit


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeFit(Outcome):
    """A response-surface fit with its ANOVA (``honed doe fit``)."""

    fit: ResponseSurfaceFit
    lenth: LenthResult | None = None

    text_lists_warnings: ClassVar[bool] = True
    _units: ClassVar[dict[str, str]] = {
        "coef_coded": "response units per coded unit",
        "coef_natural": "response units per product of factor units",
        "ss": "response units squared",
    }

    def _document(self) -> dict[str, Any]:
        fit = self.fit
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
        }

    def summary(self) -> str:
        return self.fit.summary()

    def report_heading(self) -> str:
        return f"honed doe fit: {self.fit.response}"

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import fit_section
        from honed.report.html import Section

        blocks = fit_section(self.fit, lenth=self.lenth).blocks
        return [Section(f"Response surface: {self.fit.response}", blocks)]


def fit(
    data: PathLike | Any,
    factors: FactorBounds,
    response: str,
    *,
    model: str | Sequence[str] = "2fi",
    reduce: float | None = None,
    hierarchy: bool = False,
) -> DoeFit:
    """Fit a response surface on coded factors, with per-term F tests and lack of fit.

    Parameters
    ----------
    data : path-like or DataFrame
        The runs: a CSV file (or a table with ``.columns``) with one column per factor
        (natural units) and the response.
    factors : mapping
        ``name -> (low, high)`` [natural units]: the coding -1 .. +1.
    response : str
        The response column.
    model : {"linear", "2fi", "quadratic"}, str or sequence of str
        A named model, or the terms as a list (``["v", "f", "v:f"]``) or comma-separated
        text (``"v,f,v:f"``).
    reduce : float, optional
        Drop terms not significant at this level (against pure error when there is any).
    hierarchy : bool
        Keep hierarchy when reducing.

    Returns
    -------
    DoeFit

    Raises
    ------
    InputError
        No response, unreadable data, unknown terms (see :func:`honed.doe.rsm.fit_response_surface`).
    """
    from honed.doe.rsm import MODELS, fit_response_surface, reduce_response_surface

    bounds = _check_factors(factors)
    if not response:
        raise InputError("give the response column with --response NAME")
    if isinstance(data, str | os.PathLike):
        from honed.io.doe import read_doe_data

        data = read_doe_data(data, list(bounds), [response])
    if isinstance(model, str):
        terms: str | list[str] = (
            model if model in MODELS else [t.strip() for t in model.split(",") if t.strip()]
        )
    else:
        terms = list(model)
    result = fit_response_surface(data, bounds, response, model=terms)
    if reduce is not None:
        result = reduce_response_surface(
            result,
            alpha=reduce,
            hierarchy=hierarchy,
            error="pure_error" if result.df_pure_error > 0 else "residual",
        )
    lenth = result.lenth() if len(result.terms) > 3 else None
    return DoeFit(fit=result, lenth=lenth)


# ---------------------------------------------------------------------------------- optimize


@dataclass(frozen=True, slots=True, kw_only=True)
class OptimizationProblem:
    """A spec made ready for the optimizer: response functions, goals and fitted models.

    ``responses`` maps every response to a callable of an ``(n, k)`` array of natural factor
    values (an :class:`~honed.doe.expressions.Expression` or a fit's ``evaluate``);
    ``equations`` holds the parsed equations, ``fits`` the fitted models and ``sources`` the
    text shown in reports.
    """

    spec: OptimizationSpec
    responses: dict[str, Callable[[np.ndarray], np.ndarray]]
    equations: dict[str, Any]
    fits: dict[str, ResponseSurfaceFit]
    sources: dict[str, str]

    @property
    def factors(self) -> dict[str, tuple[float, float]]:
        return self.spec.factors

    @property
    def goals(self) -> dict[str, DesirabilityGoal]:
        return self.spec.goals

    @property
    def steps(self) -> dict[str, float | None]:
        return self.spec.steps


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
    for name, entry in spec.responses.items():
        if entry.equation is not None:
            expr = parse_expression(entry.equation, names, what=f"{entry.where}: equation")
            equations[name] = expr
            responses[name] = expr.evaluate
            sources[name] = entry.equation
            continue
        assert entry.data is not None
        frame = read_doe_data(entry.data, names, [name])
        try:
            model = fit_response_surface(frame, spec.factors, name, model=entry.model)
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
        spec=spec, responses=responses, equations=equations, fits=fits, sources=sources
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Robustness(Outcome):
    """The optimum and its alternatives re-evaluated under setting noise and model error."""

    trials: int
    seed: int | None
    setting_sd: dict[str, float]
    points: list[RobustnessResult]
    most_robust: int

    _units: ClassVar[dict[str, str]] = {
        "factors": "natural units of the spec",
        "setting_sd": "natural units of the spec",
        "desirability": "1",
        "probability": "1",
    }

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
        sd = ", ".join(f"{k} = {v:g}" for k, v in self.setting_sd.items()) or "none"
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
                + ", ".join(f"{k}={v:.5g}" for k, v in res.factors.items())
                + mark
            )
        lines.append("* most robust: highest mean D under the noise")
        return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeOptimum(Outcome):
    """The maximum composite desirability of a spec (``honed doe optimize``)."""

    problem: OptimizationProblem
    optimum: DesirabilityOptimum
    robustness: Robustness | None = None
    title: str = ""

    _units: ClassVar[dict[str, str]] = {
        "factors": "natural units of the spec",
        "responses": "response units of the spec",
        "desirability": "1",
        "overall": "1",
    }
    report_title: ClassVar[str] = "honed doe optimize"
    text_lists_warnings: ClassVar[bool] = True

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
            "warnings": list(opt.warnings),
        }
        if self.robustness is not None:
            out["robustness"] = self.robustness.to_dict()
        return out

    def summary(self) -> str:
        text = self.optimum.summary()
        if self.robustness is not None:
            text += "\n\n" + self.robustness.summary()
        return text

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        return [self.optimum_section(level=2)]

    def optimum_section(self, *, level: int = 3, title: str | None = None) -> Section:
        """Optimum, alternatives, contour overlays of factor pairs and the desirability profile."""
        from honed.doe.optimize import profile_desirability, slice_desirability
        from honed.report.doe import optimum_section
        from honed.report.html import Section

        p, opt = self.problem, self.optimum
        names = list(p.factors)
        prof = profile_desirability(opt.factors, p.factors, p.responses, p.goals)
        pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)][:3]
        slices = [
            slice_desirability(opt.factors, p.factors, p.responses, p.goals, pair) for pair in pairs
        ]
        section = optimum_section(
            opt,
            profile=prof,
            slices=slices,
            sources=p.sources,
            title=title or self.title or p.spec.path,
        )
        if level == 3:
            return section
        return Section("Desirability optimum", section.blocks, level=level)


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
    return Robustness(trials=trials, seed=seed, setting_sd=sd, points=results, most_robust=best)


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


def optimize(
    spec: PathLike | OptimizationSpec | Any,
    *,
    robustness: int = 0,
    setting_sd: Mapping[str, float] | None = None,
    rng: np.random.Generator | int | None = 0,
    scheduler: Any = None,
    progress: Progress | None = None,
    title: str = "",
) -> DoeOptimum:
    """Maximize the composite desirability of a spec; optionally test the optimum's robustness.

    Parameters
    ----------
    spec : path-like, Traversable or OptimizationSpec
        The spec (TOML, DESIGN.md "Optimization spec") or one already read.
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

    Returns
    -------
    DoeOptimum

    Raises
    ------
    InputError
        A bad spec (see :func:`honed.io.doe.load_optimization_spec`), bad robustness options.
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
    sd = _check_setting_sd(setting_sd or {}, list(loaded.factors))
    problem = build_problem(loaded)
    opts = loaded.options
    best = optimize_desirability(
        problem.factors,
        problem.responses,
        problem.goals,
        steps=problem.steps,
        n_alternatives=int(opts.get("n_alternatives", 5)),
        n_screen=int(opts.get("n_screen", 4096)),
        n_starts=int(opts.get("n_starts", 8)),
        rng=int(opts.get("seed", 0)),
    )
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
    return DoeOptimum(problem=problem, optimum=best, robustness=robust, title=title)


# --------------------------------------------------------------------------------- reproduce


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeReproduction(Outcome):
    """Eqs. (4)-(8), Table 5, Sec. 2.6 and Table 6 of Subhas et al. recomputed from Table 3."""

    reproduction: PaperReproduction
    markdown: str | None = None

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

    def summary(self) -> str:
        return self.reproduction.to_markdown()

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.doe import reproduction_section
        from honed.report.html import Section

        blocks = reproduction_section(self.reproduction).blocks
        return [Section("Subhas et al. (2000) reproduced", blocks)]


def reproduce(*, markdown: PathLike | None = None) -> DoeReproduction:
    """Recompute the paper's equations and tables from the embedded Table 3.

    Parameters
    ----------
    markdown : path-like, optional
        Also write the tables as Markdown here (atomically).
    """
    from honed.doe.paper import reproduce_subhas2000
    from honed.io.doe import read_paper_table3

    result = reproduce_subhas2000(read_paper_table3())
    if markdown is not None:
        write_text(markdown, result.to_markdown())
    return DoeReproduction(
        reproduction=result, markdown=None if markdown is None else str(markdown)
    )

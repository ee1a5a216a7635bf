"""Use cases of the workbench (``honed serve``) that the command line has no verb for.

The web app (:mod:`honed.web`) calls these and the verbs' own workflows
(:mod:`honed.workflows.doe`, ``.probe``, ``.edge``); like every workflow they take paths or
read data and keyword options and return a frozen :class:`~honed.workflows._base.Outcome`
whose ``to_dict()`` is the JSON the browser gets:

- :func:`preview_table` -- the columns of an uploaded run table (names, numeric ranges), so
  that the DOE page can offer factors and responses with sensible default ranges;
- :func:`doe_study` -- every response of a run table fitted (the ``honed doe fit`` JSON each),
  with residual diagnostics and the *profiler model*: the fitted polynomial in coded units,
  its coefficient covariance and the Student t quantile of the confidence band, which is all a
  browser needs to evaluate the prediction, its interval, the desirabilities and D itself;
- :func:`doe_spec_study` -- the same model of an optimization spec (equations and fitted
  ``data`` responses, with their goals);
- :func:`qualify_probe` -- calibration, GUM budget with U, qualification verdict, per-facet
  residuals, with the QIF document and the qualification sheet written to a folder;
- :func:`profile_overlay` -- one edge profile and its fitted hone circle, for a plot;
- :func:`example_files` -- the sample inputs each workbench page offers ("Load example").

The science is imported inside the functions, as in every workflow module.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from honed.errors import HonedError, InputError
from honed.workflows._base import Outcome, write_json, write_text

if TYPE_CHECKING:  # pragma: no cover
    from honed.doe.desirability import DesirabilityGoal
    from honed.doe.rsm import ResponseSurfaceFit
    from honed.report.html import Section
    from honed.workflows.doe import DoeFit

__all__ = [
    "EXAMPLES",
    "DoeStudy",
    "EdgeOverlay",
    "ExampleFiles",
    "ProbeQualification",
    "TablePreview",
    "doe_spec_study",
    "doe_study",
    "example_files",
    "goal_document",
    "preview_table",
    "profile_overlay",
    "qualify_probe",
    "spec_knows_units",
]

PathLike = str | os.PathLike[str]

#: Columns of a previewed table at most (a wider file is refused: the page lists them all).
MAX_PREVIEW_COLUMNS = 200
#: Responses of one study at most (each is fitted and shown as a profiler row).
MAX_RESPONSES = 12
#: Monte Carlo trials of a probe budget at most from the workbench (a few seconds' work).
MAX_PROBE_TRIALS = 200_000
#: Synthetic edge scans an example may hold at most.
MAX_EXAMPLE_SCANS = 2_000
#: Units of the paper's factors and responses (Subhas et al. 2000, Table 1 and Sec. 2).
PAPER_UNITS = {
    "v": "m/min",
    "f": "mm/rev",
    "d": "mm",
    "alpha": "deg",
    "r": "mm",
    "T": "min",
    "MRR": "mm^3/min",
    "DIMI": "um",
    "Ra": "um",
    "sigma_c": "MPa",
    "sigma_l": "MPa",
}


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


# ------------------------------------------------------------------------------ table preview


@dataclass(frozen=True, slots=True, kw_only=True)
class TablePreview(Outcome):
    """Columns of a run table: ``name``, ``numeric``, ``min``, ``max``, ``levels`` (distinct)."""

    file: str
    n_rows: int
    columns: list[dict[str, Any]]
    _units: ClassVar[dict[str, str]] = {"min": "the column's unit", "max": "the column's unit"}

    def summary(self) -> str:
        return f"{self.file}: {self.n_rows} rows, columns " + ", ".join(
            c["name"] for c in self.columns
        )


def preview_table(path: PathLike) -> TablePreview:
    """The columns of a DOE run table (CSV, or what :func:`honed.io.doe.read_doe_data` reads).

    Raises
    ------
    InputError
        An unreadable table (see :func:`honed.io.tables.read_table`), or more than
        :data:`MAX_PREVIEW_COLUMNS` columns.
    """
    from honed.io.doe import read_doe_data

    frame = read_doe_data(path, [], [])
    if len(frame.columns) > MAX_PREVIEW_COLUMNS:
        raise InputError(
            f"{Path(path).name} has {len(frame.columns)} columns; the workbench shows at most "
            f"{MAX_PREVIEW_COLUMNS}: keep the factor and response columns only"
        )
    columns = []
    for name in frame.columns:
        values = frame[name]
        try:
            numbers = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            numbers = None
        if numbers is not None and np.all(np.isfinite(numbers)):
            columns.append(
                {
                    "name": str(name),
                    "numeric": True,
                    "min": float(numbers.min()),
                    "max": float(numbers.max()),
                    "levels": int(np.unique(numbers).size),
                }
            )
        else:
            columns.append(
                {
                    "name": str(name),
                    "numeric": False,
                    "min": None,
                    "max": None,
                    "levels": int(len(set(map(str, values)))),
                }
            )
    return TablePreview(file=Path(path).name, n_rows=len(frame), columns=columns)


# ---------------------------------------------------------------------------------- DOE study


def goal_document(goal: DesirabilityGoal | None) -> dict[str, Any] | None:
    """The goal of a response as the browser edits it (``None``: reported, not optimized)."""
    if goal is None:
        return None
    out: dict[str, Any] = {
        "goal": goal.goal,
        "low": goal.low,
        "high": goal.high,
        "target": goal.target,
        "shape": goal.shape,
        "shape_high": goal.shape_high,
        "weight": goal.weight,
    }
    if goal.goal == "piecewise":
        out["points"] = [[float(y), float(d)] for y, d in goal.points]
    return out


def _polynomial_model(names: Sequence[str], terms: Mapping[tuple[int, ...], float]) -> dict:
    monomials = [list(m) for m in terms]
    return {
        "coding": "natural",
        "monomials": monomials,
        "coef": [float(c) for c in terms.values()],
        "covariance": None,
        "t_quantile": None,
        "df": None,
    }


def _fit_model(fit: ResponseSurfaceFit, *, level: float) -> dict[str, Any]:
    """The fitted polynomial on coded factors, its covariance and the t quantile of its CI."""
    from scipy import stats

    monomials, coef, cov = fit.polynomial_map(coded=True)
    df = int(fit.df_residual)
    t = float(stats.t.ppf(0.5 + level / 2.0, df)) if df > 0 else None
    covariance = cov.tolist() if df > 0 and np.all(np.isfinite(cov)) else None
    return {
        "coding": "coded",
        "monomials": [list(m) for m in monomials],
        "coef": coef.tolist(),
        "covariance": covariance,
        "t_quantile": t,
        "df": df,
    }


def _diagnostics(fit: ResponseSurfaceFit) -> dict[str, Any] | None:
    from honed.doe.diagnostics import diagnose_response_surface

    try:
        diag = diagnose_response_surface(fit)
    except HonedError:  # a saturated fit has no residual diagnostics
        return None
    out = diag.to_dict()
    out["observed"] = (np.asarray(diag.fitted) + np.asarray(diag.residuals)).tolist()
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class DoeStudy(Outcome):
    """Responses fitted (or given by equations) over a set of factors, ready for a profiler.

    ``to_dict()``: ``factors`` (``name, low, high, step, unit``), ``responses`` (``name, unit,
    source, text, goal, model`` and, for fitted ones, ``fit`` -- the ``honed doe fit`` JSON --
    and ``diagnostics``), ``level``, ``data`` (the run table's file name, if any) and
    ``warnings``.  ``model`` holds ``coding`` (``coded``: x_c = (2x - (high + low)) / (high -
    low), or ``natural``), ``monomials`` (exponents per factor), ``coef``, ``covariance`` (of
    ``coef``, null for an equation), ``t_quantile`` and ``df`` of the confidence band.
    """

    factors: list[dict[str, Any]]
    responses: list[dict[str, Any]]
    level: float = 0.95
    data: str | None = None
    fits: dict[str, DoeFit] = field(default_factory=dict, repr=False)
    warnings: tuple[str, ...] = ()
    region: dict[str, Any] | None = None

    _exclude_from_dict: ClassVar[tuple[str, ...]] = ("fits",)
    _units: ClassVar[dict[str, str]] = {
        "factors": "each factor's unit",
        "responses": "each response's unit",
        "coef": "response units per product of coded (or natural) factor units",
    }
    report_title: ClassVar[str] = "honed workbench: response surfaces"

    def summary(self) -> str:
        return "\n\n".join(f.summary() for f in self.fits.values()) or ", ".join(
            r["name"] for r in self.responses
        )

    def report_sections(self, *, progress: Any = None) -> list[Section]:
        sections: list[Section] = []
        for fit in self.fits.values():
            sections.extend(fit.report_sections())
        if not sections:
            raise InputError("this study has no fitted response; the optimum has a report")
        return sections


def _factor_rows(
    bounds: Mapping[str, tuple[float, float]],
    steps: Mapping[str, float | None] | None,
    units: Mapping[str, str],
) -> list[dict[str, Any]]:
    return [
        {
            "name": name,
            "low": float(lo),
            "high": float(hi),
            "step": None if steps is None else steps.get(name),
            "unit": units.get(name, ""),
        }
        for name, (lo, hi) in bounds.items()
    ]


def doe_study(
    data: PathLike,
    factors: Mapping[str, tuple[float, float]],
    responses: Sequence[str],
    *,
    model: str | Sequence[str] = "quadratic",
    reduce: float | None = None,
    hierarchy: bool = True,
    units: Mapping[str, str] | None = None,
    level: float = 0.95,
) -> DoeStudy:
    """Fit every response of a run table and build the profiler model of each.

    Parameters
    ----------
    data : path-like
        The run table (one column per factor in natural units and per response).
    factors : mapping
        ``name -> (low, high)`` [natural units]: the coding -1 .. +1.
    responses : sequence of str
        Response columns (at most :data:`MAX_RESPONSES`).
    model, reduce, hierarchy
        As :func:`honed.workflows.doe.fit` (the same model for every response).
    units : mapping, optional
        Unit of each factor and response (shown beside the numbers).
    level : float
        Confidence level of the profiler's bands [-].

    Returns
    -------
    DoeStudy
    """
    from honed.io.doe import read_doe_data
    from honed.workflows.doe import fit as fit_response

    names = [str(r) for r in responses]
    if not names:
        raise InputError("choose at least one response column to fit")
    if len(names) > MAX_RESPONSES:
        raise InputError(
            f"{len(names)} responses chosen; a study fits at most {MAX_RESPONSES} (one profiler "
            "row each): choose fewer"
        )
    if len(set(names)) != len(names):
        raise InputError("a response is chosen twice; choose each response column once")
    if not 0.5 <= level < 1.0:
        raise InputError(f"level must be in [0.5, 1); got {level!r}")
    overlap = sorted(set(names) & set(factors))
    if overlap:
        raise InputError(
            f"{overlap[0]!r} is chosen both as a factor and as a response; choose it as one of them"
        )
    unit_of = dict(units or {})
    frame = read_doe_data(data, list(factors), names)
    fits: dict[str, DoeFit] = {}
    rows = []
    for name in names:
        done = fit_response(frame, factors, name, model=model, reduce=reduce, hierarchy=hierarchy)
        fits[name] = done
        rows.append(
            {
                "name": name,
                "unit": unit_of.get(name, ""),
                "source": "fit",
                "text": done.fit.equation(),
                "goal": None,
                "terms": [t for t in done.fit.terms if t != "Intercept"],
                "model": _fit_model(done.fit, level=level),
                "fit": done.to_dict(),
                "diagnostics": _diagnostics(done.fit),
            }
        )
    return DoeStudy(
        factors=_factor_rows(factors, None, unit_of),
        responses=rows,
        level=level,
        data=Path(data).name,
        fits=fits,
    )


def doe_spec_study(
    spec: PathLike | Any, *, units: Mapping[str, str] | None = None, level: float = 0.95
) -> DoeStudy:
    """The profiler model of an optimization spec: its equations and fitted ``data`` responses.

    Raises
    ------
    InputError
        A bad spec (:func:`honed.io.doe.load_optimization_spec`), or an equation that is not a
        polynomial (the browser evaluates polynomials only).
    """
    from honed.io.doe import load_optimization_spec
    from honed.workflows.doe import DoeFit, build_problem

    loaded = load_optimization_spec(spec)
    if loaded.levels:
        raise InputError(
            f"{Path(loaded.path).name} has the text factor {next(iter(loaded.levels))!r}; the "
            "profiler "
            "takes numeric factors only (optimize it with honed doe optimize)"
        )
    problem = build_problem(loaded)
    names = list(loaded.factors)
    unit_of = dict(units or {})
    rows = []
    fits: dict[str, DoeFit] = {}
    data_file = None
    for name, entry in loaded.responses.items():
        row: dict[str, Any] = {
            "name": name,
            "unit": unit_of.get(name, ""),
            "goal": goal_document(entry.goal_spec),
        }
        if name in problem.fits:
            fitted = problem.fits[name]
            done = DoeFit(fit=fitted)
            fits[name] = done
            data_file = entry.data.name if entry.data is not None else None
            row.update(
                source="fit",
                text=fitted.equation(),
                terms=[t for t in fitted.terms if t != "Intercept"],
                data=data_file,
                model=_fit_model(fitted, level=level),
                fit=done.to_dict(),
                diagnostics=_diagnostics(fitted),
            )
        else:
            expr = problem.equations[name]
            if expr.polynomial is None:
                raise InputError(
                    f"{entry.where}: the profiler evaluates polynomial equations only; "
                    "write the equation without exp, log, sqrt or abs"
                )
            row.update(
                source="equation",
                text=entry.equation,
                model=_polynomial_model(names, expr.polynomial.terms),
            )
        rows.append(row)
    return DoeStudy(
        factors=_factor_rows(loaded.factors, loaded.steps, unit_of),
        responses=rows,
        level=level,
        data=data_file,
        fits=fits,
        region=loaded.region.describe() if loaded.region is not None else None,
    )


def spec_knows_units() -> bool:
    """Whether the spec reader accepts ``unit = "..."`` on factors and responses."""
    from honed.io.doe import spec_keys

    return "unit" in spec_keys("factors") and "unit" in spec_keys("responses")


# ------------------------------------------------------------------------------------ probe


@dataclass(frozen=True, slots=True, kw_only=True)
class ProbeQualification(Outcome):
    """A calibration with its GUM budget, qualification verdict and per-facet residuals.

    ``to_dict()``: ``calibration`` (the ``honed probe calibrate`` JSON), ``budget`` (the
    :class:`~honed.probe.metrology.CalibrationBudget` JSON: U of t and |a|), ``qualification``
    (the record: checks, verdict), ``residuals`` (per facet, one group 0 for a sphere: the
    reading ``gamma`` [mm], the residual [µm], the data row ``index``, the ``studentized``
    residual [1] and whether the outlier test ``flagged`` it, for each point),
    ``outlier_limit`` (± the test's critical value [1]), ``solvability`` (rank, condition numbers, warnings) and
    ``files`` (the QIF document and the qualification sheet written, by name).
    """

    #: The ``honed probe calibrate`` result with its budget and qualification record: what the
    #: store keeps (:func:`honed.workflows.store.record_outcome`, the command line's record).
    run: Any
    residuals: list[dict[str, Any]]
    files: dict[str, str]
    #: ±limit of the outlier test on the studentized residuals [1] (None: no test possible).
    outlier_limit: float | None = None

    _exclude_from_dict: ClassVar[tuple[str, ...]] = ("run",)

    @property
    def calibration(self) -> Any:
        """The calibration (``run.calibration``)."""
        return self.run.calibration

    @property
    def budget(self) -> Any:
        """The GUM budget, or None outside a least-squares linear polyhedron calibration."""
        return self.run.budget

    @property
    def record(self) -> Any:
        """The qualification record (``run.qualification``)."""
        return self.run.qualification

    _units: ClassVar[dict[str, str]] = {"residuals": "gamma mm, residual um"}
    report_title: ClassVar[str] = "honed probe qualification"

    def _document(self) -> dict[str, Any]:
        cal = self.calibration
        cal_doc = cal.to_dict()
        return {
            "calibration": cal_doc,
            "budget": self.budget.to_dict() if self.budget is not None else None,
            "qualification": self.record.to_dict(),
            "residuals": self.residuals,
            "outlier_limit": self.outlier_limit,
            "solvability": {
                "rank": cal_doc.get("rank"),
                "condition_number": cal_doc.get("condition_number"),
                "condition_number_mid": cal_doc.get("condition_number_mid"),
                "warnings": cal_doc.get("warnings", []),
            },
            "files": self.files,
        }

    def summary(self) -> str:
        return self.calibration.summary()

    def report_sections(self, *, progress: Any = None) -> list[Section]:
        from honed.report.html import Section
        from honed.report.probe import budget_section

        blocks: list[Any] = []
        if self.budget is not None:
            blocks.extend(budget_section(self.budget).blocks)
        return [Section("Uncertainty budget", blocks)]


def qualify_probe(
    measurements: PathLike,
    *,
    artifact: PathLike,
    limits: PathLike | None = None,
    meta: Mapping[str, str] | None = None,
    method: str = "linear",
    loss: str = "linear",
    artifact_type: str | None = None,
    trials: int = 0,
    rng: np.random.Generator | int | None = 0,
    out: PathLike,
) -> ProbeQualification:
    """Calibrate, budget (GUM, optional GUM-S1 check), qualify; write QIF and the sheet.

    Parameters
    ----------
    measurements, artifact : path-like
        ``facet,qx,qy,qz,gamma`` and a polyhedron ``facet,nx,ny,nz,d`` [mm], or readings
        ``qx,qy,qz,gamma`` and a reference sphere ``cx,cy,cz,radius[,u_center,u_radius]``:
        the artifact's kind is read from its header (:func:`honed.workflows.probe.calibrate`).
    limits : path-like, optional
        LIMITS.toml (:func:`honed.io.limits.read_limits`); none gives "not judged".
    meta : mapping, optional
        ``probe``, ``cmm``, ``artifact``, ``operator``.
    method : {"linear", "unit"}
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Least squares or a robust loss; flagged readings are named by their data row.
    artifact_type : {"polyhedron", "sphere"}, optional
        The kind the page chose; an artifact file of the other kind is refused.
    trials : int
        GUM-S1 Monte Carlo trials (0: none; at most :data:`MAX_PROBE_TRIALS` here; the GUM
        budget is made for a least-squares linear calibration on a polyhedron).
    rng : numpy.random.Generator, int or None
        Randomness of the Monte Carlo (an integer seed reproduces it).
    out : path-like
        Folder for ``qualification.qif``, ``qualification-sheet.html`` and
        ``calibration.json``.
    """
    from honed.io.limits import read_limits
    from honed.io.qif import build_qif, write_qif
    from honed.probe.metrology import budget_calibration
    from honed.probe.qualify import qualify_calibration
    from honed.report.probe import write_qualification_sheet
    from honed.workflows.probe import calibrate

    if isinstance(trials, bool) or not isinstance(trials, int) or not 0 <= trials:
        raise InputError(f"trials must be a whole number >= 0; got {trials!r}")
    if trials > MAX_PROBE_TRIALS:
        raise InputError(
            f"trials {trials} is more than the workbench's {MAX_PROBE_TRIALS} (a few seconds); "
            "run larger studies with honed probe uncertainty"
        )
    if artifact_type is not None:
        from honed.workflows.probe import _artifact_kind

        found = _artifact_kind(artifact)
        if found != artifact_type:
            header = "cx,cy,cz,radius" if found == "sphere" else "facet,nx,ny,nz,d"
            raise InputError(
                f"artifact file {Path(artifact).name} is a {found} (header {header}), but the "
                f"artifact type is {artifact_type!r}; choose {found!r} or another file"
            )
    run = calibrate(measurements, artifact=artifact, method=method, loss=loss)
    cal, meas = run.calibration, run.measurements
    sphere = cal.artifact == "sphere"
    budget = None
    if not sphere and method == "linear" and loss == "linear":
        from honed.io.probe import read_artifact

        budget = budget_calibration(meas, read_artifact(artifact), trials=trials, rng=rng)
    lim = read_limits(limits) if limits is not None else None
    clean = {k: v for k, v in (meta or {}).items() if v}
    record = qualify_calibration(
        cal,
        budget=budget,
        limits=lim,
        meta=clean,
        inputs={"measurements": measurements, "artifact": artifact},
    )
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    master = (
        f"reference sphere, radius {getattr(cal, 'certified_radius', 0.0):.6g} mm (certified)"
        if sphere
        else "polyhedron calibration artifact (Smith & Zheng, Sec. 9)"
    )
    write_qif(
        folder / "qualification.qif",
        build_qif(calibration=cal, budget=budget, record=record, master_description=master),
    )
    write_qualification_sheet(record, folder / "qualification-sheet.html")
    write_json(folder / "calibration.json", cal.to_dict())
    data = cal.residual_data()
    groups = np.zeros(meas.n_points, np.int64) if sphere else np.asarray(meas.facet)
    gamma = np.asarray(meas.gamma, dtype=float)
    resid = np.asarray(cal.residuals, dtype=float) * 1e3
    residuals = [
        {
            "facet": int(f),
            "gamma": gamma[groups == f].tolist(),
            "residual_um": resid[groups == f].tolist(),
            "index": data.index[groups == f].tolist(),
            "studentized": [_finite(v) for v in data.studentized[groups == f]],
            "flagged": data.flagged[groups == f].tolist(),
        }
        for f in np.unique(groups)
    ]
    return ProbeQualification(
        run=replace(run, qualification=record, budget=budget),
        residuals=residuals,
        outlier_limit=_finite(data.critical),
        files={
            "qif": "qualification.qif",
            "sheet": "qualification-sheet.html",
            "calibration": "calibration.json",
        },
    )


# ------------------------------------------------------------------------------------- edge


@dataclass(frozen=True, slots=True, kw_only=True)
class EdgeOverlay(Outcome):
    """One profile and its fitted hone circle: ``x_um``, ``z_um`` (NaN dropouts as null),
    ``circle`` (``x_um``, ``z_um`` of the fitted arc), ``record`` (the ``edge radius`` JSON)."""

    file: str
    x_um: list[float | None]
    z_um: list[float | None]
    circle: dict[str, list[float]]
    record: dict[str, Any]

    _units: ClassVar[dict[str, str]] = {"x_um": "um", "z_um": "um"}

    def summary(self) -> str:
        return f"{self.file}: r = {self.record.get('radius_um')} um"


def profile_overlay(path: PathLike, *, units: str = "um", name: str | None = None) -> EdgeOverlay:
    """Read and measure one profile file, keeping the points and the fitted circle."""
    from honed.workflows.edge import radius

    done = radius([path], units=units, keep=True)
    if done.failures:
        raise InputError(done.failures[0][1])
    measured = done.measured[0]
    profile, fit = measured.profile, measured.result
    assert profile is not None and fit is not None
    x = np.asarray(profile.x, dtype=float)
    z = np.asarray(profile.z, dtype=float)
    circle: dict[str, list[float]] = {"x_um": [], "z_um": []}
    center = getattr(fit, "center_um", None)
    r = float(fit.radius_um)
    if center is not None and math.isfinite(r):
        cx, cz = (float(c) for c in center)
        t = np.linspace(0, 2 * np.pi, 181)
        circle = {"x_um": (cx + r * np.cos(t)).tolist(), "z_um": (cz + r * np.sin(t)).tolist()}
    return EdgeOverlay(  # a Profile is in um whatever the file's unit
        file=name or Path(path).name,
        x_um=[_finite(v) for v in x],
        z_um=[_finite(v) for v in z],
        circle=circle,
        record=measured.record,
    )


# -------------------------------------------------------------------------------- examples

#: Sample inputs each page offers: name -> what it holds.
EXAMPLES = {
    "doe-paper": "Subhas et al. (2000) Table 3 runs and the tolerance-group II spec",
    "probe-simulated": "a simulated PLT_B calibration on the paper's artifact and on a "
    "reference sphere, and LIMITS.toml",
    "edge-synthetic": "synthetic hone profiles with known radii (CSV, x,z in um)",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class ExampleFiles(Outcome):
    """Files of an example written to a folder (``files``: names), with ``units`` of its data."""

    name: str
    files: list[str]
    units: dict[str, str] = field(default_factory=dict)

    def summary(self) -> str:
        return f"{self.name}: " + ", ".join(self.files)


def _example_sphere(folder: Path, exp: Any, *, rng: np.random.Generator | int | None) -> list[str]:
    """The same simulated probe on a 25 mm reference sphere (``sphere.csv``, certified radius
    and a touch-probed centre) with 17 contact directions up to 40° at three stand-offs, and
    gross errors of 20-40 µm in two readings (``sphere_readings.csv``, ``qx,qy,qz,gamma``)."""
    from honed.io.probe import write_sphere_artifact
    from honed.io.tables import write_table
    from honed.probe.simulate import PROBE_NOISE, plant_outliers, simulate_sphere_measurements
    from honed.probe.sphere import make_sphere_artifact, sphere_directions

    gen = np.random.default_rng(rng)
    sphere = make_sphere_artifact(
        [420.0, 310.0, -180.0], 12.5, center_stderr=0.0004, radius_stderr=0.0001
    )
    a = np.asarray(exp.a_true, dtype=float)
    g = np.asarray(exp.measurements_calibration.gamma, dtype=float)
    readings = simulate_sphere_measurements(
        sphere,
        t=exp.t_true,
        a=a,
        directions=sphere_directions(a, theta_max_deg=40.0),
        gamma=[float(np.min(g)), float(np.mean(g)), float(np.max(g))],
        noise_gamma=PROBE_NOISE["plt-b"],
        rng=gen,
    )
    readings, _ = plant_outliers(readings, fraction=0.04, size=(0.02, 0.04), rng=gen)
    write_sphere_artifact(folder / "sphere.csv", sphere)
    q = readings.quill
    import pandas as pd

    frame = pd.DataFrame({"qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "gamma": readings.gamma})
    write_table(folder / "sphere_readings.csv", frame, float_format="%.12g")
    return ["sphere.csv", "sphere_readings.csv"]


def example_files(
    name: str, out: PathLike, *, scans: int = 24, rng: np.random.Generator | int | None = 0
) -> ExampleFiles:
    """Write the sample inputs ``name`` (one of :data:`EXAMPLES`) into the folder ``out``.

    Raises
    ------
    InputError
        An unknown example (the message lists them), or ``scans`` out of range.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    if name == "doe-paper":
        from honed.io.doe import paper_spec_path, read_paper_table3

        table = read_paper_table3()
        write_text(folder / "subhas2000_table3.csv", table.to_csv(index=False))
        write_text(folder / "subhas2000_group2.toml", paper_spec_path("II").read_text("utf-8"))
        return ExampleFiles(
            name=name,
            files=["subhas2000_table3.csv", "subhas2000_group2.toml"],
            units=dict(PAPER_UNITS),
        )
    if name == "probe-simulated":
        from honed.workflows.examples import EXAMPLE_LIMITS
        from honed.workflows.probe import simulate

        sim = simulate(out=folder, probe="plt-b", rng=rng)
        write_text(folder / "LIMITS.toml", EXAMPLE_LIMITS)
        sphere_files = _example_sphere(folder, sim.experiment, rng=rng)
        files = sorted({Path(f).name for f in sim.files} | {"LIMITS.toml", *sphere_files})
        return ExampleFiles(name=name, files=files)
    if name == "edge-synthetic":
        from honed.edge.synthetic import synthesize_edge_profile
        from honed.io.profiles import write_profile_csv

        if isinstance(scans, bool) or not isinstance(scans, int) or not 1 <= scans:
            raise InputError(f"scans must be a whole number >= 1; got {scans!r}")
        if scans > MAX_EXAMPLE_SCANS:
            raise InputError(f"scans {scans} is more than the {MAX_EXAMPLE_SCANS} an example has")
        gen = np.random.default_rng(rng)
        files = []
        for i in range(scans):
            profile, _ = synthesize_edge_profile(
                radius_um=float(30.0 + gen.normal(0.0, 1.5)),
                wedge_angle_deg=90.0,
                noise_um=0.15,
                step_um=0.5,
                rng=gen,
            )
            file = f"insert{1 + i // 4:02d}_edge{1 + i % 4}.csv"
            write_profile_csv(folder / file, profile)
            files.append(file)
        return ExampleFiles(name=name, files=files, units={"x": "um", "z": "um"})
    raise InputError(f"unknown example {name!r}; choose one of {', '.join(EXAMPLES)}")

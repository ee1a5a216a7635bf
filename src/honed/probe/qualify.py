"""Qualification record of a PLT probe calibration: identifiers, inputs, results with U, limits.

A metrology lab files, for each calibration, a record of *what* was calibrated (probe, CMM,
artifact, operator), *when* (ISO 8601 date and time), *from what* (input files with their
SHA-256), *the results* with their expanded uncertainties, and *whether they meet the lab's
limits* (each limit with pass/fail, then a verdict).  :func:`qualify_calibration` builds that
record as a frozen result; ``to_dict()`` is the JSON, and
:func:`honed.report.probe.qualification_sheet` prints it on one A4 page.

Limits (:class:`Limits`, read from a LIMITS.toml by :func:`honed.io.limits.read_limits`):

=========================== ======================================================== ======
key                         checked quantity                                         unit
=========================== ======================================================== ======
max_expanded_t_um           largest U of t_x, t_y, t_z                               µm
max_expanded_scale          U of the scale |a|                                       1
max_residual_rms_um         rms of the calibration residuals δ (Eq. 4)               µm
max_scale_deviation         |1 − |a||                                                1
max_condition_number        κ(G), t at the quill (the paper's, Sec. 8)               1
max_condition_number_mid    κ(G), t at the mid stand-off                             1
max_approach_angle_deg      largest approach angle θ_j = acos(n_j·(−â)) (Sec. 8)      deg
=========================== ======================================================== ======

A limit passes when the value is at most the limit (a value with no uncertainty available
fails, and says why).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed.errors import InputError
from honed.probe.calibrate import ProbeCalibration
from honed.probe.metrology import CalibrationBudget

__all__ = [
    "LIMIT_KEYS",
    "META_KEYS",
    "InputFile",
    "Limits",
    "QualificationCheck",
    "QualificationRecord",
    "file_digest",
    "qualify_calibration",
]

#: The identifiers a record names (``--meta KEY=VALUE``); other keys are kept as given.
META_KEYS = ("probe", "cmm", "artifact", "operator")

#: Limit key → (label, unit) in the record.
LIMIT_KEYS: dict[str, tuple[str, str]] = {
    "max_expanded_t_um": ("largest U(t)", "µm"),
    "max_expanded_scale": ("U(|a|)", "1"),
    "max_residual_rms_um": ("residual rms", "µm"),
    "max_scale_deviation": ("|1 − |a||", "1"),
    "max_condition_number": ("κ(G), t at the quill", "1"),
    "max_condition_number_mid": ("κ(G), t at mid stand-off", "1"),
    "max_approach_angle_deg": ("largest approach angle", "deg"),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Limits(Result):
    """Acceptance limits of a probe calibration (every one optional; see the module table)."""

    max_expanded_t_um: float | None = None
    max_expanded_scale: float | None = None
    max_residual_rms_um: float | None = None
    max_scale_deviation: float | None = None
    max_condition_number: float | None = None
    max_condition_number_mid: float | None = None
    max_approach_angle_deg: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        for key in LIMIT_KEYS:
            value = getattr(self, key)
            if value is None:
                continue
            where = f"{self.source}: " if self.source else ""
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(
                    f"{where}limit {key} must be a number [{LIMIT_KEYS[key][1]}]; got {value!r}"
                )
            if not math.isfinite(value) or value <= 0:
                raise InputError(
                    f"{where}limit {key} must be a positive finite number "
                    f"[{LIMIT_KEYS[key][1]}]; got {value!r}"
                )

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], *, source: str = "") -> Limits:
        """Limits from a mapping; an unknown key is refused by name, with the valid keys."""
        where = f"{source}: " if source else ""
        unknown = sorted(set(values) - set(LIMIT_KEYS))
        if unknown:
            raise InputError(
                f"{where}unknown limit {', '.join(repr(k) for k in unknown)}; valid keys are "
                f"{', '.join(LIMIT_KEYS)}"
            )
        return cls(**{k: values[k] for k in values}, source=source)

    def given(self) -> dict[str, float]:
        """The limits that are set."""
        return {k: float(getattr(self, k)) for k in LIMIT_KEYS if getattr(self, k) is not None}


@dataclass(frozen=True, slots=True, kw_only=True)
class InputFile(Result):
    """An input of the calibration with its SHA-256 (FIPS 180-4)."""

    role: str
    name: str
    sha256: str
    size_bytes: int


@dataclass(frozen=True, slots=True, kw_only=True)
class QualificationCheck(Result):
    """One limit: the value, the limit, the unit and the outcome."""

    key: str
    label: str
    value: float | None
    limit: float
    unit: str
    passed: bool
    note: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class QualificationRecord(Result):
    """A calibration's qualification record (one page; :func:`qualify_calibration`).

    Attributes
    ----------
    title : str
    created : str
        Date and time of the record, ISO 8601 with UTC offset.
    identifiers : dict
        ``probe``, ``cmm``, ``artifact``, ``operator`` (``None`` where not given) and any other
        meta keys.
    inputs : tuple of InputFile
    results : dict
        t [mm] and U(t) [µm], a, |a| and U(|a|), residual rms [µm], κ(G), points, level, k,
        with their units under ``units``.
    checks : tuple of QualificationCheck
    verdict : str
        ``"pass"`` (every limit met), ``"fail"`` (one or more not met) or ``"not judged"``
        (no limits).
    uncertainty_basis : str
        Where U comes from (a GUM budget with Type B terms, or the Type A standard errors).
    warnings : tuple of str
    """

    title: str
    created: str
    identifiers: dict[str, str | None]
    inputs: tuple[InputFile, ...]
    results: dict[str, Any]
    checks: tuple[QualificationCheck, ...]
    verdict: str
    uncertainty_basis: str
    warnings: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """The verdict is "pass"."""
        return self.verdict == "pass"

    def flat(self) -> dict[str, Any]:
        """One flat mapping of the record's key figures (what a results store keeps per run).

        ``probe``, ``cmm``, ``artifact``, ``operator``, ``method``, ``t`` [mm], ``a``, ``scale``,
        ``residual_rms`` [mm], ``n_points``, ``expanded_uncertainty`` (the largest U of t [mm]),
        ``verdict`` and ``created``.
        """
        res = self.results
        return {
            **{k: self.identifiers.get(k) for k in META_KEYS},
            "method": res["method"],
            "t": list(res["t"]),
            "a": list(res["a"]),
            "scale": res["scale"],
            "residual_rms": res["residual_rms_um"] / 1e3,
            "n_points": res["n_points"],
            "expanded_uncertainty": max(res["expanded_t_um"]) / 1e3,
            "verdict": self.verdict,
            "created": self.created,
        }

    def summary(self) -> str:
        """Plain-text record."""
        lines = [f"{self.title} -- {self.created}"]
        lines += [f"  {k}: {v if v is not None else '-'}" for k, v in self.identifiers.items()]
        lines += [f"  input {f.role}: {f.name} sha256 {f.sha256}" for f in self.inputs]
        for c in self.checks:
            value = "-" if c.value is None else f"{c.value:.4g}"
            lines.append(
                f"  {c.label}: {value} <= {c.limit:g} {c.unit}: {'pass' if c.passed else 'FAIL'}"
            )
        lines.append(f"verdict: {self.verdict}")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def file_digest(path: str | os.PathLike[str], *, role: str = "input") -> InputFile:
    """SHA-256 and size of a file (read in 1 MiB blocks).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile(delete=False) as f:
    ...     _ = f.write(b"abc")
    >>> file_digest(f.name).sha256[:16]  # FIPS 180-2, Appendix B.1: SHA-256("abc")
    'ba7816bf8f01cfea'
    """
    p = Path(path)
    digest = hashlib.sha256()
    try:
        with p.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise InputError(
            f"cannot read input file {str(p)!r} to record its SHA-256 ({exc.strerror}); "
            "give an existing file"
        ) from None
    return InputFile(role=role, name=p.name, sha256=digest.hexdigest(), size_bytes=p.stat().st_size)


def _created(created: _dt.datetime | str | None) -> str:
    if created is None:
        return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    if isinstance(created, _dt.datetime):
        if created.tzinfo is None:
            raise InputError(
                "created must carry a time zone (ISO 8601 with an offset), e.g. "
                "datetime.now(timezone.utc)"
            )
        return created.replace(microsecond=0).isoformat()
    try:
        parsed = _dt.datetime.fromisoformat(str(created))
    except ValueError:
        raise InputError(
            f"created={created!r} is not an ISO 8601 date and time; use e.g. "
            "2026-03-01T14:05:00+01:00"
        ) from None
    if parsed.tzinfo is None:
        raise InputError(f"created={created!r} has no UTC offset; add one, e.g. {created}+00:00")
    return parsed.isoformat()


def _meta(meta: Mapping[str, Any] | None) -> dict[str, str | None]:
    out: dict[str, str | None] = {k: None for k in META_KEYS}
    for key, value in (meta or {}).items():
        if not isinstance(key, str) or not key.strip():
            raise InputError(f"meta keys must be non-empty strings; got {key!r}")
        text = str(value).strip()
        if not text:
            raise InputError(f"meta {key!r} is empty; give a value (--meta {key}=VALUE)")
        out[key.strip()] = text
    return out


def qualify_calibration(
    calibration: ProbeCalibration,
    *,
    budget: CalibrationBudget | None = None,
    limits: Limits | None = None,
    meta: Mapping[str, Any] | None = None,
    inputs: Mapping[str, str | os.PathLike[str]] | Sequence[InputFile] | None = None,
    created: _dt.datetime | str | None = None,
    title: str = "PLT probe qualification",
) -> QualificationRecord:
    """The qualification record of one calibration (results with U, limits, verdict).

    Parameters
    ----------
    calibration : ProbeCalibration
        From :func:`honed.probe.calibrate_probe`.
    budget : CalibrationBudget, optional
        From :func:`honed.probe.metrology.budget_calibration` (same data): U with its Type B
        terms.  Without it U = 2 × the Type A standard errors of the fit, and the record says so.
    limits : Limits, optional
        Acceptance limits (:func:`honed.io.limits.read_limits`); none gives "not judged".
    meta : mapping, optional
        Identifiers: ``probe``, ``cmm``, ``artifact``, ``operator`` and any others.
    inputs : mapping role → path, or sequence of InputFile, optional
        The input files; each is recorded with its SHA-256.
    created : datetime or str, optional
        The record's date and time (default now, UTC); ISO 8601 with an offset.
    title : str
        Heading of the record.

    Returns
    -------
    QualificationRecord

    Raises
    ------
    InputError
        An unreadable input file, a timestamp without offset, an empty meta value.

    Examples
    --------
    >>> from honed.probe.simulate import simulate_experiment
    >>> exp = simulate_experiment(probe="plt-b", seed=0)
    >>> rec = qualify_calibration(exp.calibration, limits=Limits(max_residual_rms_um=5.0),
    ...                           meta={"probe": "PLT_B"}, created="2026-03-01T14:05:00+01:00")
    >>> rec.verdict, rec.checks[0].passed
    ('pass', True)
    """
    identifiers = _meta(meta)
    warnings: list[str] = []
    missing = [k for k in META_KEYS if identifiers[k] is None]
    if missing:
        warnings.append(
            f"no {', '.join(missing)} given: the record cannot be traced to them "
            f"(--meta {missing[0]}=VALUE)"
        )
    files: list[InputFile] = []
    if isinstance(inputs, Mapping):
        files = [file_digest(p, role=str(role)) for role, p in inputs.items()]
    elif inputs is not None:
        files = list(inputs)
    cal = calibration
    if budget is not None:
        if not np.allclose(budget.t, cal.t - cal.gamma_reference * cal.a, rtol=0, atol=1e-9):
            raise InputError(
                "budget and calibration disagree on t: build the budget from the same "
                "measurements and artifact as the calibration"
            )
        u_t: NDArray[np.float64] = budget.expanded_t
        u_scale = budget.expanded_scale
        k = budget.budgets["tx"].coverage_factor
        level = budget.level
        basis = (
            f"GUM budget with {len(budget.sources)} sources "
            f"({', '.join(sorted({s.kind for s in budget.sources}))} evaluations), "
            f"k = {k:.3g} at level {level:g}"
        )
        if budget.comparison:
            basis += "; Monte Carlo (GUM-S1) " + (
                "validates it"
                if budget.gum_validated
                else "does NOT validate it for every quantity"
            )
    else:
        k, level = 2.0, 0.95
        u_t = k * np.asarray(cal.t_stderr)
        u_scale = k * float(cal.scale_stderr)
        basis = (
            "k = 2 × the Type A standard errors of the fit only (no Type B terms: give a budget)"
        )
        if cal.artifact == "sphere":  # its covariance holds the centre's and radius' terms
            basis = (
                "k = 2 × the standard uncertainties of the sphere calibration (readings, sphere "
                "centre and certified radius; no CMM or temperature terms)"
            )
        warnings.append(
            "U comes from the fit's standard errors only (no CMM, temperature or artifact "
            "terms): build a GUM budget (budget_calibration) for a complete U"
            if cal.artifact != "sphere"
            else "U comes from the sphere calibration's standard uncertainties (readings, "
            "centre, certified radius) without CMM or temperature terms"
        )
    theta = max((f.approach_angle_deg for f in cal.facets), default=float("nan"))
    per_reading = getattr(cal, "approach_angles_deg", None)  # a sphere: one angle per reading
    if not cal.facets and per_reading is not None and len(per_reading):
        theta = float(np.max(per_reading))
    values: dict[str, float | None] = {
        "max_expanded_t_um": float(np.max(u_t)) * 1e3,
        "max_expanded_scale": float(u_scale),
        "max_residual_rms_um": float(cal.residual_rms) * 1e3,
        "max_scale_deviation": abs(1.0 - float(cal.scale)),
        "max_condition_number": float(cal.condition_number),
        "max_condition_number_mid": float(cal.condition_number_mid),
        "max_approach_angle_deg": float(theta),
    }
    checks: list[QualificationCheck] = []
    for key, limit in (limits.given() if limits is not None else {}).items():
        label, unit = LIMIT_KEYS[key]
        value = values[key]
        ok = value is not None and math.isfinite(value) and value <= limit
        checks.append(
            QualificationCheck(
                key=key,
                label=label,
                value=value if value is not None and math.isfinite(value) else None,
                limit=limit,
                unit=unit,
                passed=bool(ok),
                note="" if value is not None and math.isfinite(value) else "value not available",
            )
        )
    if not checks:
        verdict = "not judged"
        warnings.append("no limits given: the record has no verdict (give a LIMITS.toml)")
    else:
        verdict = "pass" if all(c.passed for c in checks) else "fail"
    results = {
        "method": cal.method,
        "t": [float(v) for v in cal.t],
        "gamma_reference": float(cal.gamma_reference),
        "expanded_t_um": [float(v) * 1e3 for v in u_t],
        "a": [float(v) for v in cal.a],
        "scale": float(cal.scale),
        "expanded_scale": float(u_scale),
        "residual_rms_um": float(cal.residual_rms) * 1e3,
        "condition_number": float(cal.condition_number),
        "condition_number_mid": float(cal.condition_number_mid),
        "max_approach_angle_deg": float(theta),
        "n_points": int(cal.n_points),
        "coverage_factor": float(k),
        "level": float(level),
        "units": {
            "t": "mm",
            "gamma_reference": "mm",
            "expanded_t_um": "µm",
            "a": "1",
            "scale": "1",
            "expanded_scale": "1",
            "residual_rms_um": "µm",
            "max_approach_angle_deg": "deg",
        },
    }
    warnings.extend(cal.warnings)
    return QualificationRecord(
        title=title,
        created=_created(created),
        identifiers=identifiers,
        inputs=tuple(files),
        results=results,
        checks=tuple(checks),
        verdict=verdict,
        uncertainty_basis=basis,
        warnings=tuple(warnings),
    )

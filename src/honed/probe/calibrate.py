"""PLT probe calibration against a localized polyhedron (Smith & Zheng, Secs. 5–8).

:func:`calibrate_probe` estimates the translational vector t and the approach vector a of
Eq. (2) from readings on the facets of a localized artifact, by the paper's unconstrained
six-parameter least squares (``method="linear"``, Eqs. 4–9) or with |a| = 1 enforced
(``method="unit"``), with a least-squares or a robust loss (``loss="huber"|"soft_l1"|
"tukey"``, :mod:`honed.probe.robust`).  :func:`check_solvability` tests the sufficient
conditions of Sec. 6 (Eqs. 10–15) and the numerical rank before anything is solved.

Every calibration reports per-reading leverages and studentized residuals, runs a Bonferroni
outlier test with a stated false-alarm rate, and warns when the calibration's predicted
contribution to a measured point's uncertainty (:func:`point_uncertainty`) exceeds a
tolerance (by default :data:`NOISE_AMPLIFICATION_LIMIT` times the reading noise).

References
----------
Smith, K. B. and Zheng, Y. F., "Point Laser Triangulation Probe Calibration for Coordinate
Metrology", J. Manuf. Sci. Eng. 122 (2000).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import check_choice, check_positive, warn
from honed.errors import DegenerateError, InputError
from honed.probe.model import Artifact, Measurements, design_matrix, facet_rows
from honed.probe.robust import (
    DEFAULT_OUTLIER_ALPHA,
    LOSSES,
    MFit,
    Outlier,
    check_alpha,
    covariance_of_fit,
    fit_m_estimator,
    outlier_message,
    outlier_records,
    residual_checks,
)

__all__ = [
    "ILL_CONDITIONED",
    "NOISE_AMPLIFICATION_LIMIT",
    "RANK_RTOL",
    "FacetStats",
    "ProbeCalibration",
    "ResidualData",
    "calibrate_probe",
    "check_solvability",
    "condition_numbers",
    "point_uncertainty",
]

#: Relative singular-value threshold (of the column-equilibrated design matrix) below which the
#: system is treated as rank deficient.
RANK_RTOL = 1e-10

#: κ(G) at the mid-range stand-off above which a calibration is flagged as ill-conditioned.
ILL_CONDITIONED = 1e8

#: Default tolerance of the conditioning check, in units of the estimated reading noise: a
#: calibration is flagged when it alone gives a measured point a standard uncertainty above
#: this many times the noise of one reading.  A well spread design (three facets, 16 readings
#: each, γ over ±2 mm) gives 0.8; facets 10° from parallel give 9, 1° give 93.
NOISE_AMPLIFICATION_LIMIT = 10.0

#: Relative rounding level of the data: residuals below this times the largest coordinate are
#: treated as exact (no outlier test, and the robust scale is kept above it).
ROUNDING_RTOL = 1e-13

_METHODS = ("linear", "unit")
_T_REFERENCES = ("quill", "mid")
_CITE = "(Smith & Zheng, Sec. 6)"


@dataclass(frozen=True, slots=True, kw_only=True)
class FacetStats(Result):
    """Per-facet diagnostics of a calibration.

    Attributes
    ----------
    facet : int
        Facet id.
    n_points : int
        Readings on the facet, k_j.
    residual_rms : float
        Root mean square of the residuals δ_ij (Eq. 4) on the facet [mm].
    residual_range : float
        max − min of the residuals on the facet [mm].
    approach_angle_deg : float
        θ_j = acos(n_j · (−â)) [deg] (Sec. 8).
    sensitivity : float
        |n_j · a| (Eq. 16) [1].
    gamma_min, gamma_max : float
        Range of the readings on the facet [mm].
    """

    facet: int
    n_points: int
    residual_rms: float
    residual_range: float
    approach_angle_deg: float
    sensitivity: float
    gamma_min: float
    gamma_max: float


@dataclass(frozen=True, slots=True, kw_only=True)
class ProbeCalibration(Result):
    """Result of :func:`calibrate_probe`.

    Measured points follow from ``P = P_q + t + (γ − gamma_reference) a`` (Eq. 2 with
    ``gamma_reference = 0`` for ``t_reference="quill"``); use :meth:`points`.

    Attributes
    ----------
    method : str
        ``"linear"`` (Eqs. 4–9) or ``"unit"`` (|a| = 1 enforced).
    t : ndarray, shape (3,)
        Translational vector [mm].
    a : ndarray, shape (3,)
        Approach vector [1]; its length is the probe's displacement scale.
    scale, scale_stderr : float
        |a| and its standard uncertainty [1] (0 for ``method="unit"``).
    t_stderr, a_stderr : ndarray, shape (3,)
        Standard uncertainties [mm], [1].
    covariance : ndarray, shape (6, 6)
        Covariance of h = [a_x, a_y, a_z, t_x, t_y, t_z] from the residual variance.
    t_reference : str
        ``"quill"`` (t as in Eq. 2) or ``"mid"`` (t at the mean reading).
    gamma_reference : float
        The reading at which t is referenced [mm].
    t_mid, t_mid_stderr : ndarray, shape (3,)
        t + γ̄ a, the beam point at the mean reading, and its uncertainty [mm].
    rank : int
        Numerical rank of the design matrix (6 when solvable).
    singular_values : ndarray, shape (6,)
        Singular values of the column-equilibrated design matrix [1].
    condition_number : float
        κ(G) = ‖G‖₂‖G⁻¹‖₂ of the displacement matrix G (Eq. 6) with t at the quill.
    condition_number_mid : float
        κ(G) with the readings centred on γ̄ (t referenced at the mid stand-off).
    gram : ndarray, shape (6, 6)
        G of Eq. (6).
    residuals : ndarray, shape (n,)
        δ_ij of Eq. (4) [mm], in the order of the readings.
    residual_rms : float
        sqrt(Σδ²/n) [mm].
    residual_stderr : float
        sqrt(Σδ²/(n − p)), the estimate of the reading noise [mm] (NaN when n = p).
    dof : int
        Residual degrees of freedom n − p (p = 6 linear, 5 unit).
    n_points : int
        Number of readings.
    facets : tuple of FacetStats
        Per-facet diagnostics.
    iterations : int
        Gauss–Newton iterations (0 for ``method="linear"`` with ``loss="linear"``).
    warnings : tuple of str
        Doubts raised during the calibration.
    artifact : str
        ``"polyhedron"`` (this function), ``"sphere"`` or ``"unknown-planes"``.
    loss : str
        ``"linear"`` (least squares) or the robust loss used.
    covariance_type : str
        ``"least squares"`` (s²(JᵀJ)⁻¹) or ``"sandwich"`` (M-estimate, see
        :func:`honed.probe.robust.covariance_of_fit`).
    robust_scale : float
        σ̂, the MAD scale of the residuals of a robust fit [mm] (NaN for least squares).
    leverage : ndarray, shape (n,)
        Diagonal h_ii of the hat matrix at the solution [1].
    studentized_residuals : ndarray, shape (n,)
        Externally studentized residuals (least squares; for robust losses against the
        least-squares fit to the readings the robust fit does not flag) [1].
    weights : ndarray, shape (n,)
        Final IRLS weights of the readings (all 1 for least squares) [1].
    reading_facets : ndarray of int, shape (n,)
        Facet id of each reading (for residual plots per facet).
    outliers : tuple of Outlier
        Readings beyond the Bonferroni critical value; ``index`` is 1-based (the data row of
        the readings file).
    outlier_alpha : float
        Family-wise false-alarm rate of the outlier test.
    outlier_critical : float
        Its critical |studentized residual| (NaN when no test was possible: no degrees of
        freedom, or residuals at the rounding level of exact data) [1].
    outlier_statistic : str
        The test statistic and its reference distribution.
    point_uncertainty : float
        Largest standard uncertainty the calibration alone gives a measured point
        P = P_q + t + γ a over the calibrated γ range (largest eigenvalue of the 3×3
        covariance of t + γ a, at γ_min or γ_max) [mm].
    noise_amplification : float
        point_uncertainty divided by the reading-noise estimate [1].
    tolerance : float
        The point uncertainty above which the calibration was flagged [mm].
    converged : bool
        Whether the iterations (``method="unit"``, robust losses) converged.
    """

    method: str
    t: NDArray[np.float64]
    a: NDArray[np.float64]
    scale: float
    scale_stderr: float
    t_stderr: NDArray[np.float64]
    a_stderr: NDArray[np.float64]
    covariance: NDArray[np.float64]
    t_reference: str
    gamma_reference: float
    t_mid: NDArray[np.float64]
    t_mid_stderr: NDArray[np.float64]
    rank: int
    singular_values: NDArray[np.float64]
    condition_number: float
    condition_number_mid: float
    gram: NDArray[np.float64]
    residuals: NDArray[np.float64]
    residual_rms: float
    residual_stderr: float
    dof: int
    n_points: int
    facets: tuple[FacetStats, ...]
    iterations: int
    warnings: tuple[str, ...]
    artifact: str = "polyhedron"
    loss: str = "linear"
    covariance_type: str = "least squares"
    robust_scale: float = float("nan")
    leverage: NDArray[np.float64] | None = None
    studentized_residuals: NDArray[np.float64] | None = None
    weights: NDArray[np.float64] | None = None
    reading_facets: NDArray[np.int64] | None = None
    outliers: tuple[Outlier, ...] = ()
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA
    outlier_critical: float = float("nan")
    outlier_statistic: str = ""
    point_uncertainty: float = float("nan")
    noise_amplification: float = float("nan")
    tolerance: float = float("nan")
    converged: bool = True

    _units = {
        "t": "mm",
        "t_stderr": "mm",
        "t_mid": "mm",
        "a": "1",
        "scale": "1",
        "covariance": "[1, mm] products, order ax ay az tx ty tz",
        "residuals": "mm",
        "residual_rms": "mm",
        "gamma_reference": "mm",
        "approach_angle_deg": "deg",
        "gamma_min": "mm",
        "gamma_max": "mm",
        "robust_scale": "mm",
        "residual_stderr": "mm",
        "point_uncertainty": "mm",
        "tolerance": "mm",
        "leverage": "1",
        "studentized_residuals": "1",
        "weights": "1",
    }

    def residual_data(self) -> ResidualData:
        """Per-reading data for residual plots (see :class:`ResidualData`)."""
        return _residual_data(self)

    def _table_rows(self) -> dict[str, list[dict[str, Any]]]:
        """``facets`` first (what a calibration is read by), then ``readings`` (one row per
        reading: facet, residual, leverage, studentized residual, weight)."""
        tables = Result._table_rows(self)  # (zero-argument super() fails in slots classes)
        first = {"facets": tables.pop("facets")} if "facets" in tables else {}
        if "reading_facets" in tables:
            first["readings"] = tables.pop("reading_facets")
        return {**first, **tables}

    def points(self, quill: ArrayLike, gamma: ArrayLike) -> NDArray[np.float64]:
        """Points measured with this calibration, Eq. (2) [mm]."""
        q = np.asarray(quill, dtype=float)
        g = np.asarray(gamma, dtype=float) - self.gamma_reference
        return q + self.t + g[..., None] * self.a

    def _estimate_lines(self) -> list[str]:
        """The summary's t, a and |a| lines with their standard errors."""
        return [
            "  t = ["
            + ", ".join(f"{v:.6f}" for v in self.t)
            + "] mm  ± ["
            + ", ".join(f"{v:.2g}" for v in self.t_stderr)
            + "]",
            "  a = ["
            + ", ".join(f"{v:.8f}" for v in self.a)
            + "]  ± ["
            + ", ".join(f"{v:.2g}" for v in self.a_stderr)
            + "]",
            f"  |a| = {self.scale:.8f} ± {self.scale_stderr:.2g}",
        ]

    def summary(self) -> str:
        """Plain-text summary."""
        lines = [
            f"PLT probe calibration ({self.method}, {self.n_points} readings on "
            f"{len(self.facets)} facets)",
            *self._estimate_lines(),
            f"  residual rms = {self.residual_rms * 1e3:.4g} µm, rank {self.rank}, "
            f"κ(G) = {self.condition_number:.4g}, κ(G) at mid stand-off = "
            f"{self.condition_number_mid:.4g}",
            "  facet  k   rms [µm]  θ [deg]  |n·a|   γ range [mm]",
        ]
        for f in self.facets:
            lines.append(
                f"  {f.facet:5d} {f.n_points:3d} {f.residual_rms * 1e3:9.4g} "
                f"{f.approach_angle_deg:8.3f} {f.sensitivity:6.4f}  "
                f"{f.gamma_min:.4g} .. {f.gamma_max:.4g}"
            )
        lines.append(_robust_line(self))
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class ResidualData(Result):
    """Per-reading residual diagnostics of a calibration, for residual plots.

    Attributes
    ----------
    index : ndarray of int, shape (n,)
        1-based reading number (the data row of the readings file).
    group : ndarray of int, shape (n,)
        Facet id of each reading (0 for a sphere).
    residual : ndarray, shape (n,)
        Residuals [mm] (Eq. 4 for a polyhedron; |P − c| − R for a sphere).
    studentized : ndarray, shape (n,)
        Studentized residuals [1].
    leverage : ndarray, shape (n,)
        h_ii [1].
    weight : ndarray, shape (n,)
        IRLS weights [1].
    flagged : ndarray of bool, shape (n,)
        Readings beyond the critical value.
    critical : float
        ±critical value of the outlier test [1].
    statistic : str
        What ``studentized`` is and its reference distribution.
    """

    index: NDArray[np.int64]
    group: NDArray[np.int64]
    residual: NDArray[np.float64]
    studentized: NDArray[np.float64]
    leverage: NDArray[np.float64]
    weight: NDArray[np.float64]
    flagged: NDArray[np.bool_]
    critical: float
    statistic: str

    _units = {"residual": "mm", "studentized": "1", "leverage": "1", "weight": "1"}


def _residual_data(cal: ProbeCalibration) -> ResidualData:
    n = int(cal.residuals.shape[0])
    flagged = np.zeros(n, dtype=bool)
    for o in cal.outliers:
        flagged[o.index - 1] = True
    nan = np.full(n, np.nan)
    return ResidualData(
        index=np.arange(1, n + 1),
        group=np.zeros(n, np.int64) if cal.reading_facets is None else cal.reading_facets,
        residual=cal.residuals,
        studentized=nan if cal.studentized_residuals is None else cal.studentized_residuals,
        leverage=nan if cal.leverage is None else cal.leverage,
        weight=np.ones(n) if cal.weights is None else cal.weights,
        flagged=flagged,
        critical=cal.outlier_critical,
        statistic=cal.outlier_statistic,
    )


def _robust_line(cal: ProbeCalibration) -> str:
    scale = f", robust scale σ̂ = {cal.robust_scale * 1e3:.4g} µm" if cal.loss != "linear" else ""
    test = (
        f"{len(cal.outliers)} outlier(s) beyond ±{cal.outlier_critical:.3g} "
        f"(α = {cal.outlier_alpha:g})"
        if np.isfinite(cal.outlier_critical)
        else "no outlier test (no degrees of freedom or exact data)"
    )
    return (
        f"  loss {cal.loss} ({cal.covariance_type} covariance{scale}); {test}; calibration "
        f"point uncertainty {cal.point_uncertainty * 1e3:.4g} µm "
        f"({cal.noise_amplification:.3g} × reading noise)"
    )


def point_uncertainty(
    covariance: ArrayLike, gamma_min: float, gamma_max: float
) -> tuple[float, NDArray[np.float64]]:
    """Largest standard uncertainty of t + γ a over γ_min ≤ γ ≤ γ_max, and its direction.

    A point measured with the calibration is P = P_q + t + γ a (Eq. 2); the calibration alone
    gives it the covariance C(γ) = [γ I, I] Σ_h [γ I, I]ᵀ, Σ_h the 6×6 covariance of
    h = [a; t].  The largest eigenvalue of C(γ) is convex in γ, so its maximum over the range
    is at γ_min or γ_max.

    Parameters
    ----------
    covariance : array_like, shape (6, 6)
        Covariance of [a_x, a_y, a_z, t_x, t_y, t_z] with t at γ = 0 [1, mm products].
    gamma_min, gamma_max : float
        The calibrated range of readings [mm].

    Returns
    -------
    (u, direction) : float [mm] and unit ndarray, shape (3,)
        NaN and zeros when the covariance is unknown.

    Examples
    --------
    >>> cov = np.diag([1e-8, 1e-8, 1e-8, 1e-6, 1e-6, 4e-6])
    >>> u, d = point_uncertainty(cov, -2.0, 2.0)
    >>> round(u, 6), np.abs(d).round(3)
    (0.00201, array([0., 0., 1.]))
    """
    cov = np.asarray(covariance, dtype=float)
    if not np.all(np.isfinite(cov)):
        return float("nan"), np.zeros(3)
    best, direction = -1.0, np.zeros(3)
    for g in (float(gamma_min), float(gamma_max)):
        M = np.hstack([g * np.eye(3), np.eye(3)])
        vals, vecs = np.linalg.eigh(M @ cov @ M.T)
        if vals[-1] > best:
            best, direction = float(vals[-1]), vecs[:, -1]
    return float(np.sqrt(max(best, 0.0))), np.asarray(direction, dtype=float)


def check_tolerance(tolerance: float | None) -> float | None:
    """Validate the ``tolerance=`` option [mm] (``None``: the default relative tolerance)."""
    if tolerance is None:
        return None
    return check_positive(tolerance, name="tolerance", unit="mm")


def conditioning_message(
    *,
    u_point: float,
    direction: NDArray[np.float64],
    sigma: float,
    tolerance: float | None,
    kappa: float | None,
    fix: str,
) -> tuple[str | None, float, float]:
    """The ill-conditioning warning (or None), the tolerance used [mm] and the amplification.

    Flagged when the predicted point uncertainty from the calibration exceeds ``tolerance``
    (default :data:`NOISE_AMPLIFICATION_LIMIT` × the reading-noise estimate ``sigma``), or when
    κ exceeds :data:`ILL_CONDITIONED`.
    """
    amplification = u_point / sigma if sigma > 0 and np.isfinite(sigma) else float("nan")
    if tolerance is not None:
        limit = tolerance
        told = f"the tolerance {limit:.3g} mm"
    else:
        limit = NOISE_AMPLIFICATION_LIMIT * sigma if np.isfinite(sigma) else float("nan")
        told = (
            f"the default tolerance {NOISE_AMPLIFICATION_LIMIT:g} × the reading noise "
            f"({limit:.3g} mm; set tolerance= in mm)"
        )
    over = bool(np.isfinite(u_point) and np.isfinite(limit) and u_point > limit)
    bad_kappa = kappa is not None and kappa > ILL_CONDITIONED
    if not (over or bad_kappa):
        return None, limit, amplification
    parts = []
    if np.isfinite(u_point):
        along = ", ".join(f"{v:.2f}" for v in direction)
        parts.append(
            f"the calibration alone gives a measured point a standard uncertainty of up to "
            f"{u_point:.3g} mm (largest along [{along}]; {amplification:.3g} × the reading "
            f"noise {sigma:.3g} mm){' above ' + told if over else ''}"
        )
    if bad_kappa:
        parts.append(f"κ(G) at the mid stand-off = {kappa:.3g} > {ILL_CONDITIONED:g}")
    return (
        "the calibration is ill-conditioned: " + "; ".join(parts) + f"; {fix}",
        limit,
        amplification,
    )


def _equilibrated_singular_values(A: NDArray[np.float64]) -> NDArray[np.float64]:
    norms = np.linalg.norm(A, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    return np.asarray(np.linalg.svd(A / norms, compute_uv=False), dtype=float)


def condition_numbers(measurements: Measurements, artifact: Artifact) -> tuple[float, float]:
    """κ(G) of Eq. (6) with t at the quill and with t at the mid-range stand-off.

    κ(G) = ‖G‖₂ ‖G⁻¹‖₂ = σ_max(A)² / σ_min(A)² (Sec. 8).  Re-expressing t at the mean reading
    γ̄ (t_mid = t + γ̄ a) centres the readings, γ → γ − γ̄; the fit and its covariance of
    physical quantities are unchanged but κ changes, so κ measures the parametrization as much
    as the data.

    Returns
    -------
    (kappa, kappa_mid) : tuple of float
        ``inf`` when G is singular.

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [0.0, 0.0, 0.0])
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [9, 11, 9, 11, 9, 11])
    >>> k, k_mid = condition_numbers(m, art)
    >>> round(k), round(k_mid)
    (10402, 1)
    """
    A, _ = design_matrix(measurements, artifact)
    gbar = float(np.mean(measurements.gamma))
    A_mid = A.copy()
    A_mid[:, :3] -= gbar * A[:, 3:]

    def kappa(M: NDArray[np.float64]) -> float:
        s = np.linalg.svd(M, compute_uv=False)
        return float(s[0] ** 2 / s[-1] ** 2) if s[-1] > 0 else float("inf")

    return kappa(A), kappa(A_mid)


def _facet_groups(
    measurements: Measurements, artifact: Artifact
) -> tuple[NDArray[np.int64], NDArray[np.intp]]:
    rows = facet_rows(measurements, artifact)
    return np.unique(measurements.facet), rows


def check_solvability(measurements: Measurements, artifact: Artifact) -> None:
    """Raise :class:`~honed.errors.DegenerateError` if the data cannot determine t and a.

    Checks, in order, the sufficient conditions of Sec. 6 and then the numerical rank:

    1. readings on at least three facets;
    2. the measured facets' normals span R³ (rank of {n_j} = 3);
    3. enough independent constraints: a facet contributes rank(D_j) = 2 to G when it has at
       least two readings that are not all equal (k_j τ_j ≠ ρ_j², Eq. 14), else 1; G is
       singular when Σ rank(D_j) < 6 (Eq. 15).  With three facets each must therefore be
       measured at least twice with varying γ; with k_j τ_j = ρ_j² on every facet six facets
       are needed;
    4. the singular values of the column-equilibrated design matrix: the smallest must exceed
       :data:`RANK_RTOL` times the largest.

    Parameters
    ----------
    measurements : Measurements
        PLT readings.
    artifact : Artifact
        Facet planes; facets without readings are ignored here.

    Raises
    ------
    DegenerateError
        Naming the condition that fails and the fix.
    InputError
        A reading refers to a facet the artifact does not define.

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [0.0, 0.0, 0.0])
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [1, 2, 1, 2, 1.25, 1.25])
    >>> check_solvability(m, art)
    Traceback (most recent call last):
    ...
    honed.errors.DegenerateError: facet 3 has all displacement readings equal (γ = 1.250 mm)...
    """
    facets, rows = _facet_groups(measurements, artifact)
    if facets.shape[0] < 3:
        listed = ", ".join(str(int(f)) for f in facets)
        raise DegenerateError(
            f"readings on {facets.shape[0]} facet(s) ({listed}) cannot determine the probe; "
            f"measure at least three facets with linearly independent normals {_CITE}"
        )
    normals = artifact.normal[np.unique(rows)]
    sv = np.linalg.svd(normals, compute_uv=False)
    if sv.shape[0] < 3 or sv[2] <= 1e-8 * sv[0]:
        raise DegenerateError(
            "the normals of the measured facets do not span 3-D space (rank "
            f"{int(np.sum(sv > 1e-8 * sv[0]))} < 3); measure at least three facets with linearly "
            f"independent normals {_CITE}"
        )
    total_rank = 0
    single: list[int] = []
    constant: list[tuple[int, float]] = []
    for f in facets:
        g = measurements.gamma[measurements.facet == f]
        if g.shape[0] < 2:
            single.append(int(f))
            total_rank += 1
        elif np.ptp(g) <= 8 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(g)))):
            constant.append((int(f), float(g[0])))
            total_rank += 1
        else:
            total_rank += 2
    if total_rank < 6:  # Eq. (15): rank(G) <= min(6, sum rank(D_j))
        all_rank_one = len(single) + len(constant) == facets.shape[0]
        six = (
            "; with k_j τ_j = ρ_j² on every facet at least six facets are needed (Eqs. 14–15)"
            if all_rank_one
            else ""
        )
        if single:
            raise DegenerateError(
                f"facet {single[0]} has a single reading, so the data give only {total_rank} of "
                "the 6 independent constraints; measure each facet at least twice at different "
                f"stand-offs {_CITE}{six}"
            )
        f0, g0 = constant[0]
        raise DegenerateError(
            f"facet {f0} has all displacement readings equal (γ = {g0:.3f} mm), so the data give "
            f"only {total_rank} of the 6 independent constraints; vary the stand-off while "
            f"measuring a facet {_CITE}{six}"
        )
    A, _ = design_matrix(measurements, artifact)
    s = _equilibrated_singular_values(A)
    if s[-1] <= RANK_RTOL * s[0]:
        shown = ", ".join(f"{v:.3g}" for v in s)
        raise DegenerateError(
            f"the calibration system is numerically rank deficient (singular values {shown}; "
            f"smallest/largest {s[-1] / s[0]:.2g} <= {RANK_RTOL:g}); spread the readings over a "
            f"wider stand-off range and more facet orientations {_CITE}"
        )


def _covariance_from(J: NDArray[np.float64], s2: float) -> NDArray[np.float64]:
    """s² (JᵀJ)⁻¹ computed from the SVD of J (never inverting JᵀJ directly)."""
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    return np.asarray((vt.T / sv**2) @ vt * s2, dtype=float)


def _tangent_basis(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Two orthonormal vectors perpendicular to the unit vector ``a`` (as columns).

    e₁ = a × e_k / |a × e_k| with e_k the axis of a's smallest component, e₂ = a × e₁ (written
    out: this runs in every Gauss–Newton step of the nonlinear fits).
    """
    ax, ay, az = float(a[0]), float(a[1]), float(a[2])
    k = int(np.argmin(np.abs(a)))
    if k == 0:
        e1 = (0.0, az, -ay)
    elif k == 1:
        e1 = (-az, 0.0, ax)
    else:
        e1 = (ay, -ax, 0.0)
    norm = (e1[0] ** 2 + e1[1] ** 2 + e1[2] ** 2) ** 0.5
    x, y, z = e1[0] / norm, e1[1] / norm, e1[2] / norm
    return np.array([[x, ay * z - az * y], [y, az * x - ax * z], [z, ax * y - ay * x]])


def _solve_unit(
    A: NDArray[np.float64], b: NDArray[np.float64], h0: NDArray[np.float64]
) -> tuple[NDArray[np.float64], int]:
    """min ‖A h − b‖ subject to |a| = 1, by Gauss–Newton on the sphere from ``h0``."""
    a = h0[:3] / np.linalg.norm(h0[:3])
    A1, A2 = A[:, :3], A[:, 3:]
    # Best t for the normalized start.
    t = np.linalg.lstsq(A2, b - A1 @ a, rcond=None)[0]
    cost = float(np.sum((A1 @ a + A2 @ t - b) ** 2))
    iterations = 0
    for iterations in range(1, 101):  # noqa: B007
        E = _tangent_basis(a)
        r = A1 @ a + A2 @ t - b
        J = np.hstack([A1 @ E, A2])
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        lam = 1.0
        while True:
            a_new = a + lam * (E @ step[:2])
            a_new /= np.linalg.norm(a_new)
            t_new = t + lam * step[2:]
            new_cost = float(np.sum((A1 @ a_new + A2 @ t_new - b) ** 2))
            if new_cost <= cost or lam < 1e-6:
                break
            lam *= 0.5
        small = np.max(np.abs(lam * step)) <= 1e-15 * max(1.0, float(np.max(np.abs(t))))
        a, t, cost = a_new, t_new, min(new_cost, cost)
        if small:
            break
    return np.concatenate([a, t]), iterations


def _unit_problem(
    A: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[
    Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
]:
    """Residuals, local Jacobian and retraction of the |a| = 1 problem (h = [a; t])."""

    def fun(h: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        E = _tangent_basis(h[:3])
        return A @ h - b, np.hstack([A[:, :3] @ E, A[:, 3:]])

    def update(h: NDArray[np.float64], step: NDArray[np.float64]) -> NDArray[np.float64]:
        a = h[:3] + _tangent_basis(h[:3]) @ step[:2]
        return np.concatenate([a / np.linalg.norm(a), h[3:] + step[2:]])

    return fun, update


def _linear_problem(
    A: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[
    Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
]:
    def fun(h: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return A @ h - b, A

    def update(h: NDArray[np.float64], step: NDArray[np.float64]) -> NDArray[np.float64]:
        return h + step

    return fun, update


def calibrate_probe(
    measurements: Measurements,
    artifact: Artifact,
    *,
    method: str = "linear",
    theta_max_deg: float | None = None,
    t_reference: str = "quill",
    loss: str = "linear",
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA,
    tolerance: float | None = None,
) -> ProbeCalibration:
    """Calibrate a PLT probe from readings on a localized polyhedron.

    Parameters
    ----------
    measurements : Measurements
        PLT readings γ [mm] with quill positions P_q [mm] and facet ids.
    artifact : Artifact
        Facet planes n_j · x = d_j in the CMM frame; every facet must have readings.
    method : {"linear", "unit"}
        ``"linear"``: the paper's six-parameter least squares h = [a; t] (Eqs. 4–9), solved by
        SVD of the design matrix (not by inverting G); |a| then estimates the probe's
        displacement scale.  ``"unit"``: the same residuals with |a| = 1 enforced
        (Gauss–Newton on the unit sphere started from the linear solution).
    theta_max_deg : float, optional
        The probe's maximum allowed approach angle θ_max [deg]; facets seen at a larger angle
        θ_j = acos(n_j · (−â)) raise a warning (Sec. 8).
    t_reference : {"quill", "mid"}
        Where t is referenced: at γ = 0 as in Eq. (2) (``"quill"``) or at the mean reading γ̄
        (``"mid"``, P = P_q + t + (γ − γ̄) a).  The fit is the same.
    loss : {"linear", "huber", "soft_l1", "tukey"}
        ``"linear"``: least squares (the paper).  The others are M-estimates by IRLS with a
        MAD scale (:func:`honed.probe.robust.fit_m_estimator`), whose covariance is the
        sandwich form; readings far from the fit are down-weighted (Huber, soft-L1) or
        rejected (Tukey's biweight, weight 0).
    outlier_alpha : float
        Family-wise false-alarm rate of the Bonferroni outlier test (default 0.01: a
        calibration without outliers flags a reading with probability at most 1 %).
    tolerance : float, optional
        Largest acceptable standard uncertainty that the calibration alone may give a
        measured point [mm]; above it the calibration warns as ill-conditioned.  Default:
        :data:`NOISE_AMPLIFICATION_LIMIT` (10) times the estimated reading noise.

    Returns
    -------
    ProbeCalibration

    Raises
    ------
    DegenerateError
        The data cannot determine t and a (see :func:`check_solvability`).
    InputError
        Unknown method, reference or loss, a bad ``outlier_alpha`` or ``tolerance``, readings
        on facets the artifact lacks, artifact facets without readings.

    Warns
    -----
    HonedWarning
        Outlying readings (named by their 1-based data row), ill-conditioning (the predicted
        point uncertainty above the tolerance, or κ(G) above :data:`ILL_CONDITIONED`), facets
        beyond θ_max or facing away from the beam, no residual degrees of freedom.

    Notes
    -----
    The residual of reading i on facet j is δ_ij = n_j · (P_q + t + γ a) − d_j (Eq. 4).  The
    covariance is s² (JᵀJ)⁻¹ with s² = Σδ²/(n − p), J the Jacobian in h (p = 6 linear; for
    ``"unit"``, p = 5 and the covariance lives in the tangent space of |a| = 1).  The
    uncertainty of |a| is sqrt(âᵀ Σ_aa â).  κ(G) is reported with t at the quill (the paper's
    parametrization) and at the mid stand-off; the covariance of t_mid and a is what the data
    determine.  For a robust loss the covariance is the sandwich σ̂² n/(n − p) B⁻¹ M B⁻¹
    (:func:`honed.probe.robust.covariance_of_fit`).

    The outlier test (Cook & Weisberg 1982) flags a reading whose externally studentized
    residual exceeds the Student-t quantile 1 − α/(2n) with n − p − 1 degrees of freedom
    (robust losses: the robust fit names candidates, which are then tested the same way
    against the least-squares fit to the other readings; see
    :func:`honed.probe.robust.diagnose_residuals`).

    References
    ----------
    Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements, predict_points
    >>> normals = [[0.5, 0.0, 0.866025403784], [-0.25, 0.433012701892, 0.866025403784],
    ...            [-0.25, -0.433012701892, 0.866025403784]]
    >>> art = make_artifact([1, 2, 3], normals, [0.0, 0.0, 0.0])
    >>> t, a = np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, -1.0])
    >>> facet = np.repeat([1, 2, 3], 4)
    >>> gamma = np.tile([-1.0, -0.5, 0.5, 1.0], 3)
    >>> rng = np.random.default_rng(0)
    >>> quill = np.empty((12, 3))
    >>> for i, (f, g) in enumerate(zip(facet, gamma)):
    ...     n = art.normal[f - 1]
    ...     x = rng.normal(size=3); x -= (n @ x) * n       # a point on facet f
    ...     quill[i] = x - t - g * a
    >>> cal = calibrate_probe(make_measurements(facet, quill, gamma), art)
    >>> np.round(cal.t, 9), np.round(cal.a, 9)
    (array([1., 2., 3.]), array([ 0.,  0., -1.]))
    """
    check_choice(method, _METHODS, name="method")
    check_choice(t_reference, _T_REFERENCES, name="t_reference")
    check_choice(loss, LOSSES, name="loss")
    alpha = check_alpha(outlier_alpha)
    tol = check_tolerance(tolerance)
    theta_max = (
        None
        if theta_max_deg is None
        else check_positive(theta_max_deg, name="theta_max_deg", unit="deg")
    )
    rows = facet_rows(measurements, artifact)
    unused = np.setdiff1d(artifact.facet, measurements.facet)
    if unused.size:
        listed = ", ".join(str(int(f)) for f in unused)
        raise InputError(
            f"artifact facet(s) {listed} have no readings; measure them or remove them from the "
            "artifact"
        )
    check_solvability(measurements, artifact)
    A, b = design_matrix(measurements, artifact)
    n = A.shape[0]
    G = A.T @ A  # Eq. (6)
    kappa, kappa_mid = condition_numbers(measurements, artifact)
    sv = _equilibrated_singular_values(A)
    rank = int(np.sum(sv > RANK_RTOL * sv[0]))
    magnitude = max(1.0, float(np.max(np.abs(measurements.quill))), float(np.max(np.abs(b))))
    floor = ROUNDING_RTOL * magnitude

    h_lin = np.asarray(np.linalg.lstsq(A, b, rcond=None)[0], dtype=float)  # Eq. (5), via SVD
    iterations = 0
    converged = True
    p = 6 if method == "linear" else 5
    dof = n - p
    if method == "linear":
        h = h_lin
        fun, update = _linear_problem(A, b)
    else:
        h, iterations = _solve_unit(A, b, h_lin)
        fun, update = _unit_problem(A, b)
    if loss == "linear":
        r0, J0 = fun(h)
        fit = MFit(
            x=h,
            residuals=r0,
            jacobian=J0,
            weights=np.ones(n),
            scale=float("nan"),
            loss="linear",
            tuning=None,
            converged=True,
            iterations=iterations,
        )
    else:
        fit = fit_m_estimator(fun, update, h, loss=loss, scale_floor=floor)
        h = fit.x
        iterations += fit.iterations
        converged = fit.converged
    J = fit.jacobian
    if method == "linear":
        jac_to_h = np.eye(6)
    else:
        E = _tangent_basis(h[:3])
        jac_to_h = np.zeros((6, 5))
        jac_to_h[:3, :2] = E
        jac_to_h[3:, 2:] = np.eye(3)
    residuals = A @ h - b  # Eq. (4)
    messages: list[str] = []
    if dof <= 0:
        messages.append(
            warn(
                f"{n} readings leave no residual degrees of freedom for {p} parameters; the "
                "uncertainties are unknown (take more readings)"
            )
        )
    if loss == "linear":
        s2 = float(residuals @ residuals / dof) if dof > 0 else float("nan")
        cov_p = _covariance_from(J, s2) if dof > 0 else np.full((p, p), np.nan)
        cov_type = "least squares"
        sigma = float(np.sqrt(s2))
    else:
        cov_p, sigma, cov_type = covariance_of_fit(fit, dof=dof)
        s2 = float(residuals @ residuals / dof) if dof > 0 else float("nan")
    if not converged:
        messages.append(
            warn(
                f"the {loss} fit did not converge in {iterations} iterations; the estimate may "
                "not be the M-estimate (check the readings for gross errors)"
            )
        )
    cov = jac_to_h @ cov_p @ jac_to_h.T
    a, t = h[:3], h[3:]
    scale = float(np.linalg.norm(a))
    a_hat = a / scale
    scale_var = float(a_hat @ cov[:3, :3] @ a_hat)
    scale_stderr = 0.0 if method == "unit" else float(np.sqrt(max(scale_var, 0.0)))
    gbar = float(np.mean(measurements.gamma))
    # t_mid = t + γ̄ a: linear map of h.
    M = np.hstack([gbar * np.eye(3), np.eye(3)])
    t_mid = t + gbar * a
    t_mid_cov = M @ cov @ M.T
    if t_reference == "mid":
        t_out, g_ref = t_mid, gbar
        T = np.zeros((6, 6))
        T[:3, :3] = np.eye(3)
        T[3:, :] = M
        cov_out = T @ cov @ T.T
    else:
        t_out, g_ref, cov_out = t, 0.0, cov
    stderr = np.sqrt(np.clip(np.diag(cov_out), 0.0, None))

    stats: list[FacetStats] = []
    facets = np.unique(measurements.facet)
    for f in facets:
        sel = measurements.facet == f
        nj = artifact.normal[rows[sel][0]]
        rj = residuals[sel]
        gj = measurements.gamma[sel]
        cos_theta = float(np.clip(-(nj @ a_hat), -1.0, 1.0))
        theta = float(np.degrees(np.arccos(cos_theta)))  # Sec. 8
        stats.append(
            FacetStats(
                facet=int(f),
                n_points=int(sel.sum()),
                residual_rms=float(np.sqrt(np.mean(rj**2))),
                residual_range=float(np.ptp(rj)),
                approach_angle_deg=theta,
                sensitivity=float(abs(nj @ a)),  # Eq. (16)
                gamma_min=float(gj.min()),
                gamma_max=float(gj.max()),
            )
        )
    back = [s.facet for s in stats if s.approach_angle_deg >= 90.0]
    if back:
        messages.append(
            warn(
                f"facet(s) {', '.join(map(str, back))} face away from the beam (approach angle "
                ">= 90 deg); check that the artifact normals point out of the material"
            )
        )
    if theta_max is not None:
        steep = [s for s in stats if theta_max < s.approach_angle_deg < 90.0]
        if steep:
            worst = max(steep, key=lambda s: s.approach_angle_deg)
            messages.append(
                warn(
                    f"approach angle on facet(s) {', '.join(str(s.facet) for s in steep)} exceeds "
                    f"θ_max = {theta_max:g} deg (largest {worst.approach_angle_deg:.2f} deg on "
                    f"facet {worst.facet}); the probe is outside its specification there "
                    "(Smith & Zheng, Sec. 8)"
                )
            )
    diag = residual_checks(fit, sigma=sigma, dof=dof, alpha=alpha, floor=floor)
    outliers = outlier_records(diag, residuals, fit.weights, facets=measurements.facet)
    if outliers:
        messages.append(warn(outlier_message(outliers, diag, loss=loss, what="reading")))
    u_point, direction = point_uncertainty(
        cov, float(np.min(measurements.gamma)), float(np.max(measurements.gamma))
    )
    text, limit, amplification = conditioning_message(
        u_point=u_point,
        direction=direction,
        sigma=sigma,
        tolerance=tol,
        kappa=kappa_mid,
        fix="widen the γ range and the spread of facet normals (Smith & Zheng, Sec. 8)",
    )
    if text is not None:
        messages.append(warn(text))
    return ProbeCalibration(
        method=method,
        t=t_out,
        a=a,
        scale=scale,
        scale_stderr=scale_stderr,
        t_stderr=stderr[3:],
        a_stderr=stderr[:3],
        covariance=cov_out,
        t_reference=t_reference,
        gamma_reference=g_ref,
        t_mid=t_mid,
        t_mid_stderr=np.sqrt(np.clip(np.diag(t_mid_cov), 0.0, None)),
        rank=rank,
        singular_values=sv,
        condition_number=kappa,
        condition_number_mid=kappa_mid,
        gram=G,
        residuals=residuals,
        residual_rms=float(np.sqrt(np.mean(residuals**2))),
        residual_stderr=float(np.sqrt(s2)),
        dof=dof,
        n_points=n,
        facets=tuple(stats),
        iterations=iterations,
        warnings=tuple(messages),
        loss=loss,
        covariance_type=cov_type,
        robust_scale=fit.scale,
        leverage=diag.leverage,
        studentized_residuals=diag.studentized,
        weights=fit.weights,
        reading_facets=measurements.facet.copy(),
        outliers=outliers,
        outlier_alpha=alpha,
        outlier_critical=diag.critical,
        outlier_statistic=diag.statistic,
        point_uncertainty=u_point,
        noise_amplification=amplification,
        tolerance=limit,
        converged=converged,
    )

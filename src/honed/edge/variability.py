"""Statistics of hone-radius tables: nested ANOVA, variance components, along-edge and corner.

Schimmel, Manjunathaiah & Endres (2000) report three analyses of measured edge radii:

1. a *nested* analysis of variance of edge-centre radii with a tool (insert) effect and an
   edge-within-insert effect, with P = 0.024 (insert) and 0.014 (edge) for set B, and 95 %
   confidence bands on the insert means ("off by as much as 22 µm" for set A);
2. the variation *along* an edge: five zones at 7.8, 5.2, 0.7, -3.4 and -6.7 mm, a parabolic
   fit per edge (R² about 60 %), and an ANOVA in which location is significant and the
   edge-number label is not;
3. the *corner* study: a general linear model with insert, position, corner nested in insert
   and the two two-factor interactions (insert P = 0.035, position P = 0.009).

This module does each of them, and does them right where the usual tools do not:

- :func:`analyze_nested_variance` tests the insert effect against the edge-within-insert mean
  square (its expected mean square differs from the insert's only by the insert component),
  not against the residual as ``statsmodels.formula.api.ols`` + ``anova_lm`` do for every term;
  for unbalanced data it uses the exact expected-mean-square coefficients and a Satterthwaite
  synthesized denominator.  Variance components come from the ANOVA (method of moments, with
  the exact χ² interval of the residual and Graybill-Wang MLS intervals of the differences of
  mean squares) and from REML (with Satterthwaite χ² intervals from the asymptotic variance);
  the share due to measurement (gauge R&R %contribution) when the
  replicates are repeat scans; and confidence intervals on insert means.
- :func:`fit_along_edge` fits the parabola per edge and pooled (common curvature, one
  intercept per edge) with a test of location, and the paper's categorical ANOVA.
- :func:`fit_corner_model` fits the corner general linear model with sequential sums of
  squares and adds the test of insert against corner(insert) that a random-insert reading needs.

All radii are in µm and positions along the edge in mm.

References
----------
Schimmel, R. J., Manjunathaiah, J., Endres, W. J., 2000, "Edge Radius Variability and Force
Measurement Considerations", J. Manuf. Sci. Eng. 122.

Searle, S. R., Casella, G., McCulloch, C. E., 1992, *Variance Components*, Wiley, Ch. 4
(expected mean squares of unbalanced nested designs) and Ch. 6 (REML).
doi:10.1002/9780470316856

Satterthwaite, F. E., 1946, "An approximate distribution of estimates of variance components",
Biometrics Bulletin 2, pp. 110-114. doi:10.2307/3002019

Graybill, F. A., Wang, C.-M., 1980, "Confidence intervals on nonnegative linear combinations of
variances", J. Am. Stat. Assoc. 75, pp. 869-873. doi:10.1080/01621459.1980.10477565

Burdick, R. K., Graybill, F. A., 1992, *Confidence Intervals on Variance Components*, Dekker.

AIAG, 2010, *Measurement Systems Analysis*, 4th ed. (gauge R&R %contribution).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from honed._results import Result
from honed._validation import as_array, check_choice, require_count, warn
from honed.errors import DegenerateError, InputError

__all__ = [
    "AlongEdge",
    "AnovaRow",
    "CornerModel",
    "EdgeParabola",
    "InsertMean",
    "NestedAnova",
    "VarianceComponent",
    "analyze_nested_variance",
    "fit_along_edge",
    "fit_corner_model",
]

RADIUS_UNITS = {"radius": "um", "variance": "um^2", "position": "mm", "percent": "%"}


# --------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True, slots=True, kw_only=True)
class AnovaRow(Result):
    """One line of an ANOVA table.

    ``error_term`` names the mean square the F ratio divides by (``"residual"``,
    ``"edge(insert)"`` or a synthesized combination) and ``error_df`` its degrees of freedom
    (Satterthwaite where synthesized).  ``expected_ms`` is the expected mean square as text.
    """

    source: str
    df: float
    ss: float
    ms: float
    F: float | None = None
    p: float | None = None
    error_term: str = ""
    error_df: float | None = None
    expected_ms: str = ""


def _find_row(rows: Sequence[AnovaRow], source: str) -> AnovaRow:
    """The ANOVA row named ``source`` (KeyError if there is none)."""
    for r in rows:
        if r.source == source:
            return r
    raise KeyError(source)


@dataclass(frozen=True, slots=True, kw_only=True)
class VarianceComponent(Result):
    """A variance component [µm²] with its confidence interval.

    ``df`` is the (Satterthwaite) degrees of freedom of the estimate; ``percent`` the share of
    the total variance (%contribution); ``interval`` names the interval method: ``"chi2"``
    (exact, one mean square), ``"MLS"`` (Graybill-Wang modified large-sample interval of a
    difference of mean squares; its lower limit may be 0), ``"Satterthwaite chi2"`` (REML
    estimates).  ``lower``/``upper`` are None where no interval can be formed (a REML estimate
    on the boundary: use the ANOVA/MLS interval).
    """

    source: str
    variance_um2: float
    stddev_um: float
    lower_um2: float | None
    upper_um2: float | None
    df: float | None
    percent: float
    interval: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class InsertMean(Result):
    """An insert's mean radius [µm] with its confidence interval (insert taken as fixed)."""

    insert: str
    n_edges: int
    n: int
    mean_um: float
    stderr_um: float
    df: float
    lower_um: float
    upper_um: float


@dataclass(frozen=True, slots=True, kw_only=True)
class NestedAnova(Result):
    """Nested ANOVA of radius on insert and edge-within-insert, with variance components.

    Attributes
    ----------
    rows : tuple of AnovaRow
        ``insert``, ``edge(insert)``, ``residual`` (absent without replicates), ``total``.
    balanced : bool
        Same number of edges per insert and of observations per edge.
    method : str
        How the insert F ratio was formed.
    ems_coefficients : dict
        ``k1`` (σ²_edge in E[MS_edge]), ``k2`` (σ²_edge in E[MS_insert]), ``k3`` (σ²_insert in
        E[MS_insert]); n, n and b·n for a balanced design.
    components_anova, components_reml : tuple of VarianceComponent
        ``insert``, ``edge(insert)``, ``residual`` (or ``edge+residual`` without replicates).
    measurement_percent : float or None
        Gauge R&R %contribution of the residual (repeat scans) to the total variance (REML).
    measurement_study_percent : float or None
        σ_measurement / σ_total in percent (%study variation).
    distinct_categories : float or None
        1.41 · σ_part / σ_measurement (AIAG ndc; part = insert + edge).
    insert_means : tuple of InsertMean
        Means and ``confidence`` intervals of each insert.
    nominal_um, max_deviation_um, max_deviation_insert :
        With ``nominal_um``, the largest distance from the nominal to an insert-mean
        confidence limit (the paper's "off by as much as 22 µm") and which insert has it.
    """

    rows: tuple[AnovaRow, ...]
    balanced: bool
    method: str
    replicate: str
    ems_coefficients: dict[str, float]
    components_anova: tuple[VarianceComponent, ...]
    components_reml: tuple[VarianceComponent, ...]
    measurement_percent: float | None
    measurement_study_percent: float | None
    distinct_categories: float | None
    insert_means: tuple[InsertMean, ...]
    grand_mean_um: float
    confidence: float
    n_obs: int
    n_inserts: int
    n_edges: int
    nominal_um: float | None = None
    max_deviation_um: float | None = None
    max_deviation_insert: str | None = None
    reml_converged: bool = True
    warnings: tuple[str, ...] = ()
    units: dict[str, str] = field(default_factory=lambda: dict(RADIUS_UNITS))

    def row(self, source: str) -> AnovaRow:
        """Return the ANOVA row named ``source``."""
        return _find_row(self.rows, source)

    def component(self, source: str, *, method: str = "reml") -> VarianceComponent:
        """Return the variance component ``source`` from ``"reml"`` or ``"anova"``."""
        comps = self.components_reml if method == "reml" else self.components_anova
        for c in comps:
            if c.source == source:
                return c
        raise KeyError(source)

    def summary(self) -> str:
        """The ANOVA table, the variance components and the insert means as text."""
        lines = [
            f"Nested ANOVA: {self.n_obs} radii, {self.n_inserts} inserts, {self.n_edges} edges "
            f"({'balanced' if self.balanced else 'unbalanced'}; {self.method})",
            f"{'source':<14}{'df':>7}{'SS':>12}{'MS':>12}{'F':>9}{'p':>9}  error term",
        ]
        for r in self.rows:
            f_txt = "" if r.F is None else f"{r.F:9.3f}"
            p_txt = "" if r.p is None else f"{r.p:9.4f}"
            lines.append(
                f"{r.source:<14}{r.df:7.2f}{r.ss:12.3f}{r.ms:12.3f}{f_txt:>9}{p_txt:>9}  "
                f"{r.error_term}"
            )
        lines.append("variance components [µm²] (REML; 95 % Satterthwaite χ² interval):")
        for c in self.components_reml:
            ci = "" if c.lower_um2 is None else f"  [{c.lower_um2:.3g}, {c.upper_um2:.3g}]"
            lines.append(
                f"  {c.source:<14}{c.variance_um2:10.3f}  (σ = {c.stddev_um:.3f} µm, "
                f"{c.percent:.1f} %){ci}"
            )
        if self.measurement_percent is not None:
            lines.append(
                f"measurement (repeat scans): {self.measurement_percent:.1f} % contribution, "
                f"{self.measurement_study_percent:.1f} % study variation"
            )
        if self.max_deviation_um is not None:
            lines.append(
                f"largest distance nominal {self.nominal_um:g} µm -> insert-mean "
                f"{100 * self.confidence:g} % limit: {self.max_deviation_um:.1f} µm "
                f"(insert {self.max_deviation_insert})"
            )
        return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class EdgeParabola(Result):
    """Quadratic fit r = b0 + b1·x + b2·x² of radius [µm] on position x [mm] for one edge.

    ``F``/``p`` test location (b1 = b2 = 0) against the fit's residual; ``p_curvature``
    tests b2 = 0.  ``vertex_mm`` is -b1/(2 b2) (None when b2 = 0).
    """

    edge: str
    n: int
    coefficients: tuple[float, float, float]
    stderr: tuple[float | None, float | None, float | None]
    r_squared: float
    F: float | None
    p: float | None
    p_curvature: float | None
    vertex_mm: float | None
    residual_sd_um: float | None
    positions_mm: tuple[float, ...] = ()
    radii_um: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class AlongEdge(Result):
    """Along-edge variation: parabola per edge, pooled parabola, and the categorical ANOVA.

    ``pooled`` has one intercept per edge and a common b1, b2: its ``F``/``p`` test location
    against the pooled residual.  ``anova`` is the paper's analysis: sequential sums of
    squares of insert, edge label and position (as categories) against the residual.
    ``expected_r_squared_no_trend`` is (p - 1)/(n - 1) for a fit with p coefficients to n
    points: what R² averages when there is no trend at all (0.5 for a parabola on 5 zones).
    """

    edges: tuple[EdgeParabola, ...]
    pooled: EdgeParabola
    anova: tuple[AnovaRow, ...]
    mean_r_squared: float
    expected_r_squared_no_trend: float
    n_obs: int
    positions_mm: tuple[float, ...]
    warnings: tuple[str, ...] = ()
    units: dict[str, str] = field(default_factory=lambda: dict(RADIUS_UNITS))

    def summary(self) -> str:
        """Per-edge and pooled fits and the ANOVA as text."""
        lines = [f"{'edge':<12}{'n':>4}{'b2 [µm/mm²]':>13}{'vertex':>9}{'R²':>7}{'p':>9}"]
        for e in (*self.edges, self.pooled):
            vertex = "" if e.vertex_mm is None else f"{e.vertex_mm:9.2f}"
            p = "" if e.p is None else f"{e.p:9.4f}"
            lines.append(
                f"{e.edge:<12}{e.n:4d}{e.coefficients[2]:13.4f}{vertex:>9}{e.r_squared:7.3f}{p:>9}"
            )
        lines.append(
            f"mean R² per edge {self.mean_r_squared:.3f} (no trend at all gives "
            f"{self.expected_r_squared_no_trend:.3f} on average)"
        )
        lines.append("ANOVA (sequential SS, F against the residual):")
        lines.extend(_format_rows(self.anova))
        return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class CornerModel(Result):
    """The corner study's general linear model (sequential SS, F against the residual).

    ``insert_vs_corner`` is the F test of insert against corner(insert): the right test when
    inserts and corners are random and the interactions are negligible.
    """

    rows: tuple[AnovaRow, ...]
    insert_vs_corner: AnovaRow
    balanced: bool
    n_obs: int
    r_squared: float
    warnings: tuple[str, ...] = ()
    units: dict[str, str] = field(default_factory=lambda: dict(RADIUS_UNITS))

    def row(self, source: str) -> AnovaRow:
        """Return the ANOVA row named ``source``."""
        return _find_row(self.rows, source)

    def summary(self) -> str:
        """The GLM table as text."""
        lines = [f"Corner GLM: {self.n_obs} radii, R² = {self.r_squared:.3f}"]
        lines.extend(_format_rows(self.rows))
        r = self.insert_vs_corner
        lines.append(f"insert vs corner(insert): F = {r.F:.3f}, p = {r.p:.4f}")
        return "\n".join(lines)


def _format_rows(rows: Sequence[AnovaRow]) -> list[str]:
    out = [f"{'source':<24}{'df':>6}{'SS':>12}{'MS':>12}{'F':>9}{'p':>9}"]
    for r in rows:
        f_txt = "" if r.F is None else f"{r.F:9.3f}"
        p_txt = "" if r.p is None else f"{r.p:9.4f}"
        out.append(f"{r.source:<24}{r.df:6.0f}{r.ss:12.3f}{r.ms:12.3f}{f_txt:>9}{p_txt:>9}")
    return out


# --------------------------------------------------------------------------------------------
# shared helpers


def _labels(values: ArrayLike, *, name: str, n: int) -> NDArray[np.str_]:
    array = np.asarray(values)
    if array.ndim != 1 or array.shape[0] != n:
        raise InputError(
            f"{name} must be a 1-D sequence with one label per radius ({n}); "
            f"got shape {array.shape}"
        )
    return np.asarray([str(v) for v in array.tolist()], dtype=str)


def _radii(radius_um: ArrayLike) -> NDArray[np.float64]:
    y = as_array(radius_um, name="radius_um", ndim=1)
    if np.any(y <= 0):
        i = int(np.flatnonzero(y <= 0)[0])
        raise InputError(
            f"radius_um must be positive; entry {i} is {y[i]:g} µm; check the radius column"
        )
    if y.shape[0] > 1 and float(np.ptp(y)) == 0.0:
        raise DegenerateError(
            f"all {y.shape[0]} radii are equal ({y[0]:g} µm), so there is no variation to "
            "analyse; check that the radius column holds the measured values"
        )
    return y


def _combine(*labels: NDArray[np.str_]) -> NDArray[np.str_]:
    if len(labels) == 1:
        return labels[0]
    joined = labels[0].astype(object)
    for lab in labels[1:]:
        joined = joined + "\x1f" + lab.astype(object)
    return np.asarray(joined.tolist(), dtype=str)


def _codes(labels: NDArray[np.str_]) -> tuple[NDArray[np.str_], NDArray[np.intp]]:
    uniq, inverse = np.unique(labels, return_inverse=True)
    return uniq, inverse.astype(np.intp)


def _indicators(labels: NDArray[np.str_]) -> NDArray[np.float64]:
    uniq, inverse = _codes(labels)
    out = np.zeros((labels.shape[0], uniq.shape[0]))
    out[np.arange(labels.shape[0]), inverse] = 1.0
    return out


def _rss_rank(y: NDArray[np.float64], x: NDArray[np.float64]) -> tuple[float, int]:
    coef, _, rank, _ = np.linalg.lstsq(x, y, rcond=None)
    resid = y - x @ coef
    return float(resid @ resid), int(rank)


def _f_test(
    ms: float, ms_error: float, df: float, df_error: float
) -> tuple[float | None, float | None]:
    if df <= 0 or df_error <= 0 or not np.isfinite(ms_error):
        return None, None
    if ms_error <= 0:
        return (None, None) if ms <= 0 else (float("inf"), 0.0)
    f = ms / ms_error
    return float(f), float(stats.f.sf(f, df, df_error))


def sequential_anova(
    y: NDArray[np.float64],
    terms: Sequence[tuple[str, NDArray[np.str_] | NDArray[np.float64]]],
) -> tuple[list[AnovaRow], float, float]:
    """Sequential (Type I) sums of squares, every F against the residual.

    Each term is ``(name, labels)`` with 1-D string labels (a categorical term whose columns
    are the indicators of its cells; nesting and interactions are expressed by combined
    labels) or a 2-D float array of regressor columns.  Returns the rows (terms, residual,
    total), the residual mean square and its degrees of freedom.
    """
    n = y.shape[0]
    x = np.ones((n, 1))
    rss_prev, rank_prev = _rss_rank(y, x)
    total_ss = rss_prev
    partial: list[tuple[str, float, int]] = []
    for name, term in terms:
        cols = (
            _indicators(np.asarray(term, dtype=str))
            if term.dtype.kind in "US"
            else np.asarray(term, float)
        )
        cols = cols.reshape(n, -1)
        x = np.hstack([x, cols])
        rss, rank = _rss_rank(y, x)
        partial.append((name, max(rss_prev - rss, 0.0), rank - rank_prev))
        rss_prev, rank_prev = rss, rank
    df_res = n - rank_prev
    ms_res = rss_prev / df_res if df_res > 0 else float("nan")
    rows = []
    for name, ss, df in partial:
        ms = ss / df if df > 0 else float("nan")
        f, p = _f_test(ms, ms_res, df, df_res)
        rows.append(
            AnovaRow(
                source=name,
                df=float(df),
                ss=ss,
                ms=ms,
                F=f,
                p=p,
                error_term="residual",
                error_df=float(df_res),
            )
        )
    rows.append(AnovaRow(source="residual", df=float(df_res), ss=rss_prev, ms=ms_res))
    rows.append(AnovaRow(source="total", df=float(n - 1), ss=total_ss, ms=total_ss / (n - 1)))
    return rows, ms_res, float(df_res)


def _satterthwaite(coefs: Sequence[float], ms: Sequence[float], dfs: Sequence[float]) -> float:
    """Satterthwaite (1946) degrees of freedom of Σ c_k MS_k."""
    value = sum(c * m for c, m in zip(coefs, ms, strict=True))
    denom = sum((c * m) ** 2 / d for c, m, d in zip(coefs, ms, dfs, strict=True) if d > 0)
    if denom <= 0 or value <= 0:
        return float("nan")
    return float(value**2 / denom)


def _chi2_interval(
    estimate: float, df: float, confidence: float
) -> tuple[float | None, float | None]:
    if not (estimate > 0 and np.isfinite(df) and df > 0):
        return None, None
    alpha = 1.0 - confidence
    q_hi = float(stats.chi2.ppf(1.0 - alpha / 2.0, df))
    q_lo = float(stats.chi2.ppf(alpha / 2.0, df))
    lower = df * estimate / q_hi if q_hi > 0 else 0.0
    upper = df * estimate / q_lo if q_lo > 0 else None
    return float(lower), None if upper is None else float(upper)


def _mls_interval(
    coefs: Sequence[float], ms: Sequence[float], dfs: Sequence[float], confidence: float
) -> tuple[float | None, float | None]:
    """Modified large-sample interval of θ = a1 - a2, a1 = c_0 MS_0, a2 = -Σ_k≥1 c_k MS_k.

    Graybill & Wang (1980), in the form of Burdick & Graybill (1992, Sec. 3.3) with
    F_{δ: m, n} the upper-δ quantile::

        G1 = 1 - 1/F_{α/2: n1, ∞}      H1 = 1/F_{1-α/2: n1, ∞} - 1
        G2 = 1 - 1/F_{α/2: n2, ∞}      H2 = 1/F_{1-α/2: n2, ∞} - 1
        G12 = [(F_{α/2: n1, n2} - 1)² - G1² F²_{α/2: n1, n2} - H2²] / F_{α/2: n1, n2}
        H12 = [(1 - F_{1-α/2: n1, n2})² - H1² F²_{1-α/2: n1, n2} - G2²] / F_{1-α/2: n1, n2}
        L = θ̂ - sqrt(G1² a1² + H2² a2² + G12 a1 a2),  U = θ̂ + sqrt(H1² a1² + G2² a2² + H12 a1 a2)

    with n2 the Satterthwaite degrees of freedom of a2 when it combines several mean squares.
    L is truncated at 0.  Unlike the Satterthwaite χ² interval it exists when θ̂ ≤ 0 and keeps
    its coverage when the component is small.
    """
    a1 = coefs[0] * ms[0]
    n1 = dfs[0]
    sub_c = [-c for c in coefs[1:]]
    a2 = sum(c * m for c, m in zip(sub_c, ms[1:], strict=True))
    if not (a1 > 0 and a2 > 0 and n1 > 0):
        return None, None
    n2 = _satterthwaite(sub_c, ms[1:], dfs[1:])
    if not np.isfinite(n2):
        return None, None
    alpha = 1.0 - confidence

    def f_upper(delta: float, m: float, n: float) -> float:  # upper-δ quantile
        if np.isinf(n):
            return float(stats.chi2.isf(delta, m) / m)
        return float(stats.f.isf(delta, m, n))

    f1_hi, f1_lo = f_upper(alpha / 2, n1, np.inf), f_upper(1 - alpha / 2, n1, np.inf)
    f2_hi, f2_lo = f_upper(alpha / 2, n2, np.inf), f_upper(1 - alpha / 2, n2, np.inf)
    f12_hi, f12_lo = f_upper(alpha / 2, n1, n2), f_upper(1 - alpha / 2, n1, n2)
    g1, h1 = 1.0 - 1.0 / f1_hi, 1.0 / f1_lo - 1.0
    g2, h2 = 1.0 - 1.0 / f2_hi, 1.0 / f2_lo - 1.0
    g12 = ((f12_hi - 1.0) ** 2 - g1**2 * f12_hi**2 - h2**2) / f12_hi
    h12 = ((1.0 - f12_lo) ** 2 - h1**2 * f12_lo**2 - g2**2) / f12_lo
    theta = a1 - a2
    v_l = g1**2 * a1**2 + h2**2 * a2**2 + g12 * a1 * a2
    v_u = h1**2 * a1**2 + g2**2 * a2**2 + h12 * a1 * a2
    lower = max(theta - float(np.sqrt(max(v_l, 0.0))), 0.0)
    upper = theta + float(np.sqrt(max(v_u, 0.0)))
    return lower, (upper if upper > 0 else 0.0)


# --------------------------------------------------------------------------------------------
# nested ANOVA and variance components


def _reml_nested(
    y: NDArray[np.float64],
    ins: NDArray[np.intp],
    edg: NDArray[np.intp],
    start: NDArray[np.float64],
    with_residual: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, bool]:
    """REML estimates of (σ²_insert, σ²_edge[, σ²_e]) and their asymptotic covariance.

    V = σ²_A Z_A Z_Aᵀ + σ²_B Z_B Z_Bᵀ + σ² I and the mean is one constant.  Fisher scoring on
    the restricted log-likelihood -½ (log|V| + log|1ᵀV⁻¹1| + yᵀPy), with score
    ½ (yᵀP K_k P y - tr(P K_k)) and information ½ tr(P K_k P K_l) (Searle et al. 1992,
    Sec. 6.3), components that would turn negative held at zero (active set), and step
    halving so the likelihood never falls.  V is block-diagonal by insert, so with W = V⁻¹,
    w = W1 and s = 1ᵀW1 (P = W - w wᵀ/s) every quantity is a sum over inserts: the cost is
    Σ n_i³, not N³.  Without replicates σ²_B and σ² are not separable and only
    (σ²_A, σ²_B + σ²) is fitted.
    """
    blocks = []
    for i in range(int(ins.max()) + 1):
        sel = np.flatnonzero(ins == i)
        e = edg[sel]
        same_edge = (e[:, None] == e[None, :]).astype(float)
        n_i = sel.shape[0]
        kernels = [np.ones((n_i, n_i)), same_edge, np.eye(n_i)]
        if not with_residual:
            kernels = [kernels[0], kernels[2]]
        blocks.append((y[sel], kernels))
    m = len(blocks[0][1])
    scale = float(np.var(y)) or 1.0

    def evaluate(
        theta: NDArray[np.float64], *, derivatives: bool
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        logdet = s = wy = ywy = 0.0
        parts = []
        for yb, ks in blocks:
            v = sum(t * k for t, k in zip(theta, ks, strict=True))
            c = np.linalg.cholesky(v)
            logdet += 2.0 * float(np.sum(np.log(np.diag(c))))
            winv = np.linalg.inv(v)
            wb = winv.sum(axis=1)
            s += float(wb.sum())
            wy += float(wb @ yb)
            ywy += float(yb @ winv @ yb)
            parts.append((yb, ks, winv, wb))
        loglik = -0.5 * (logdet + np.log(s) + ywy - wy**2 / s)
        score = np.zeros(m)
        info = np.zeros((m, m))
        if not derivatives:
            return loglik, score, info
        beta = wy / s
        tr_wk = np.zeros(m)
        wkw = np.zeros(m)
        tr_wkwk = np.zeros((m, m))
        cross = np.zeros((m, m))
        for yb, ks, winv, wb in parts:
            py = winv @ yb - wb * beta  # (P y) on this block
            wk = [winv @ k for k in ks]
            kw = [k @ wb for k in ks]
            for a in range(m):
                score[a] += 0.5 * float(py @ ks[a] @ py)
                tr_wk[a] += float(np.trace(wk[a]))
                wkw[a] += float(wb @ kw[a])
                for b in range(a, m):
                    tr_wkwk[a, b] += float(np.sum(wk[a] * wk[b].T))
                    cross[a, b] += float(kw[a] @ winv @ kw[b])
        tr_wkwk = np.triu(tr_wkwk) + np.triu(tr_wkwk, 1).T
        cross = np.triu(cross) + np.triu(cross, 1).T
        score -= 0.5 * (tr_wk - wkw / s)
        info = 0.5 * (tr_wkwk - 2.0 * cross / s + np.outer(wkw, wkw) / s**2)
        return loglik, score, info

    def climb(theta0: NDArray[np.float64]) -> tuple[NDArray[np.float64], float, bool]:
        theta = theta0.copy()
        loglik, score, info = evaluate(theta, derivatives=True)
        for _ in range(200):
            free = ~((theta <= 0.0) & (score <= 0.0))
            free[-1] = True
            step = np.zeros(m)
            try:
                step[free] = np.linalg.solve(info[np.ix_(free, free)], score[free])
            except np.linalg.LinAlgError:
                return theta, loglik, False
            if 0.5 * float(step @ score) < 1e-10:  # predicted gain of the Newton step: optimum
                return theta, loglik, True
            target = theta + step
            candidates = [np.maximum(target, 0.0)]
            if np.any(target < 0.0):  # active-set move: the violated components to the bound
                pinned = theta.copy()
                pinned[target < 0.0] = 0.0
                candidates.append(pinned)
            accepted = None
            for cand in candidates:
                new = cand.copy()
                new[-1] = max(new[-1], 1e-12 * scale)
                for _half in range(30):
                    try:
                        ll_new = evaluate(new, derivatives=False)[0]
                    except np.linalg.LinAlgError:
                        ll_new = -np.inf
                    if ll_new >= loglik - 1e-12 * abs(loglik):
                        accepted = new
                        break
                    new = 0.5 * (new + theta)
                if accepted is not None:
                    break
            if accepted is None:
                return theta, loglik, False
            change = float(np.max(np.abs(accepted - theta))) / max(float(theta.sum()), 1e-300)
            theta = accepted
            loglik, score, info = evaluate(theta, derivatives=True)
            if change < 1e-10:
                return theta, loglik, True
        return theta, loglik, False

    # Two starts (the moment estimates and an equal split) and the higher likelihood wins.
    best: tuple[NDArray[np.float64], float, bool] | None = None
    for theta0 in (
        np.maximum(np.asarray(start, dtype=float), 1e-6 * scale),
        np.full(m, scale / m),
    ):
        found = climb(theta0)
        if best is None or found[1] > best[1] + 1e-9 * abs(best[1]):
            best = found
    assert best is not None
    theta, _, converged = best
    info = evaluate(theta, derivatives=True)[2]
    cov: NDArray[np.float64] | None
    try:
        cov = np.asarray(np.linalg.inv(info), dtype=float)
    except np.linalg.LinAlgError:
        cov = None
    return np.asarray(theta, dtype=float), cov, converged


def analyze_nested_variance(
    radius_um: ArrayLike,
    *,
    insert: ArrayLike,
    edge: ArrayLike,
    replicate: str = "scan",
    confidence: float = 0.95,
    nominal_um: float | None = None,
) -> NestedAnova:
    """Nested ANOVA of radius on insert and edge-within-insert, with variance components.

    Parameters
    ----------
    radius_um : array_like, shape (n,)
        Measured radii [µm] (edge-centre points, say).
    insert, edge : array_like, shape (n,)
        Labels; an edge label is local to its insert (edge "1" of insert A1 and of A2 are two
        different edges).
    replicate : {"scan", "location"}
        What several radii of one edge are: ``"scan"`` — repeat scans of the same location,
        so the residual is measurement variation and its share is reported (gauge R&R
        %contribution); ``"location"`` — different sites near the edge centre.
    confidence : float
        Level of the variance-component and insert-mean intervals.
    nominal_um : float, optional
        Nominal radius [µm]; gives the largest distance from it to an insert-mean confidence
        limit (the paper's "off by as much as 22 µm").

    Returns
    -------
    NestedAnova

    Raises
    ------
    InputError
        Mismatched lengths, non-finite or non-positive radii, unknown ``replicate``.
    DegenerateError
        Fewer than two inserts, an insert with one edge only, or no edge-to-edge degrees of
        freedom.

    Notes
    -----
    Model y_ijk = μ + A_i + B_j(i) + e_ijk with random A, B, e.  With n_ij radii on edge j of
    insert i, n_i = Σ_j n_ij, N = Σ n_i, a inserts and B edges, the expected mean squares are
    (Searle et al. 1992, Sec. 4.4)::

        E[MS_e]    = σ²
        E[MS_B(A)] = σ² + k1 σ²_B,                k1 = (N - Σ n_ij²/n_i) / (B - a)
        E[MS_A]    = σ² + k2 σ²_B + k3 σ²_A,      k2 = (Σ n_ij²/n_i - Σ n_ij²/N) / (a - 1)
                                                  k3 = (N - Σ n_i²/N) / (a - 1)

    For balanced data k1 = k2 = n and k3 = b·n, so MS_A / MS_B(A) ~ F(a-1, a(b-1)) exactly.
    Unbalanced, the denominator with the same expectation as MS_A under σ²_A = 0 is
    (k2/k1) MS_B(A) + (1 - k2/k1) MS_e, whose degrees of freedom are Satterthwaite's.
    ANOVA (moment) estimates solve these equations; the residual's interval is the exact χ²
    one, the insert's and edge's (differences of mean squares) the Graybill-Wang modified
    large-sample intervals, which exist at a zero estimate and keep their coverage for small
    components (the subtracted mean-square combination gets Satterthwaite degrees of freedom
    when unbalanced).  REML
    estimates maximise the restricted likelihood; their intervals use df = 2 σ̂⁴ / var(σ̂²)
    from the REML information.  An insert mean's variance is
    σ²_B Σ_j n_ij²/n_i² + σ²/n_i (= MS_B(A)/(b n) balanced).

    Examples
    --------
    >>> import numpy as np
    >>> r = [40, 42, 44, 46, 41, 43,  50, 52, 47, 49, 53, 55]
    >>> ins = ["A"] * 6 + ["B"] * 6
    >>> edg = ["1", "1", "2", "2", "3", "3"] * 2
    >>> res = analyze_nested_variance(r, insert=ins, edge=edg)
    >>> round(res.row("insert").F, 3), res.row("insert").error_term
    (15.625, 'edge(insert)')
    >>> res.row("edge(insert)").df, res.row("residual").df
    (4.0, 6.0)
    """
    check_choice(replicate, ("scan", "location"), name="replicate")
    if not 0.0 < confidence < 1.0:
        raise InputError(f"confidence must lie between 0 and 1; got {confidence!r}")
    y = _radii(radius_um)
    n = y.shape[0]
    ins_lab = _labels(insert, name="insert", n=n)
    edg_lab = _combine(ins_lab, _labels(edge, name="edge", n=n))
    ins_names, ins = _codes(ins_lab)
    edg_names, edg = _codes(edg_lab)
    a, b_tot = ins_names.shape[0], edg_names.shape[0]
    require_count(a, 2, what="inserts for a nested ANOVA")
    edges_per_insert = np.bincount(ins[np.unique(edg, return_index=True)[1]], minlength=a)
    if np.any(edges_per_insert < 2):
        bad = str(ins_names[int(np.argmin(edges_per_insert))])
        raise DegenerateError(
            f"insert {bad!r} has only one edge, so edge-within-insert variation cannot be "
            "separated from insert variation; measure at least two edges of every insert"
        )
    warnings_: list[str] = []

    n_ij = np.bincount(edg, minlength=b_tot).astype(float)
    n_i = np.bincount(ins, minlength=a).astype(float)
    ins_of_edge = np.zeros(b_tot, dtype=np.intp)
    ins_of_edge[edg] = ins
    mean = float(y.mean())
    mean_i = np.bincount(ins, weights=y, minlength=a) / n_i
    mean_ij = np.bincount(edg, weights=y, minlength=b_tot) / n_ij
    ss_a = float(np.sum(n_i * (mean_i - mean) ** 2))
    ss_b = float(np.sum(n_ij * (mean_ij - mean_i[ins_of_edge]) ** 2))
    ss_e = float(np.sum((y - mean_ij[edg]) ** 2))
    df_a, df_b, df_e = a - 1.0, b_tot - float(a), n - float(b_tot)
    ms_a, ms_b = ss_a / df_a, ss_b / df_b
    has_res = df_e > 0
    ms_e = ss_e / df_e if has_res else float("nan")

    sum_nij2_ni = float(np.sum(n_ij**2 / n_i[ins_of_edge]))
    k1 = (n - sum_nij2_ni) / df_b
    k2 = (sum_nij2_ni - float(np.sum(n_ij**2)) / n) / df_a
    k3 = (n - float(np.sum(n_i**2)) / n) / df_a
    balanced = bool(np.all(n_ij == n_ij[0]) and np.all(edges_per_insert == edges_per_insert[0]))

    # F tests with the right error terms.
    ratio = k2 / k1
    if balanced or not has_res or abs(ratio - 1.0) < 1e-12:
        den_a, df_den_a, err_a = ms_b, df_b, "edge(insert)"
        method = (
            "exact F: insert against edge(insert)"
            if balanced
            else "insert against edge(insert) (equal k1, k2)"
        )
    else:
        den_a = ratio * ms_b + (1.0 - ratio) * ms_e
        df_den_a = _satterthwaite([ratio, 1.0 - ratio], [ms_b, ms_e], [df_b, df_e])
        err_a = f"{ratio:.4g}·MS edge(insert) + {1 - ratio:.4g}·MS residual"
        method = "Satterthwaite synthesized denominator for insert (unbalanced)"
    f_a, p_a = _f_test(ms_a, den_a, df_a, df_den_a)
    f_b, p_b = _f_test(ms_b, ms_e, df_b, df_e) if has_res else (None, None)
    rows = [
        AnovaRow(
            source="insert",
            df=df_a,
            ss=ss_a,
            ms=ms_a,
            F=f_a,
            p=p_a,
            error_term=err_a,
            error_df=df_den_a,
            expected_ms=f"σ² + {k2:.4g}·σ²_edge + {k3:.4g}·σ²_insert",
        ),
        AnovaRow(
            source="edge(insert)",
            df=df_b,
            ss=ss_b,
            ms=ms_b,
            F=f_b,
            p=p_b,
            error_term="residual" if has_res else "",
            error_df=df_e if has_res else None,
            expected_ms=f"σ² + {k1:.4g}·σ²_edge",
        ),
    ]
    if has_res:
        rows.append(AnovaRow(source="residual", df=df_e, ss=ss_e, ms=ms_e, expected_ms="σ²"))
    else:
        warnings_.append(
            warn(
                "one radius per edge: edge-within-insert and measurement variation are "
                "confounded and the edge effect cannot be tested; scan each edge at least twice"
            )
        )
    total = ss_a + ss_b + ss_e
    rows.append(AnovaRow(source="total", df=n - 1.0, ss=total, ms=total / (n - 1)))

    # ANOVA (moment) estimators with χ² / MLS intervals.
    if has_res:
        # σ²_B = (MS_B - MS_e)/k1 ; σ²_A = (MS_A - r MS_B - (1-r) MS_e)/k3 ; σ² = MS_e
        combos = {
            "insert": (
                [1 / k3, -ratio / k3, -(1 - ratio) / k3],
                [ms_a, ms_b, ms_e],
                [df_a, df_b, df_e],
            ),
            "edge(insert)": ([1 / k1, -1 / k1], [ms_b, ms_e], [df_b, df_e]),
            "residual": ([1.0], [ms_e], [df_e]),
        }
    else:
        combos = {
            "insert": ([1 / k3, -1 / k3], [ms_a, ms_b], [df_a, df_b]),
            "edge+residual": ([1.0], [ms_b], [df_b]),
        }
    moment = {k: sum(c * m for c, m in zip(*v[:2], strict=True)) for k, v in combos.items()}
    if any(val < 0 for val in moment.values()):
        warnings_.append(
            warn(
                "a moment (ANOVA) variance estimate is negative and is reported as 0; the REML "
                "estimates are constrained to be non-negative"
            )
        )
    total_var = sum(max(v, 0.0) for v in moment.values())
    comps_anova = []
    for name, (cs, ms, dfs) in combos.items():
        est = max(moment[name], 0.0)
        dfe = _satterthwaite(cs, ms, dfs)
        if len(cs) == 1:
            lo, hi = _chi2_interval(est, dfe, confidence)
            how = "chi2"
        else:
            lo, hi = _mls_interval(cs, ms, dfs, confidence)
            how = "MLS"
        comps_anova.append(
            VarianceComponent(
                source=name,
                variance_um2=est,
                stddev_um=float(np.sqrt(est)),
                lower_um2=lo,
                upper_um2=hi,
                df=dfe if np.isfinite(dfe) else None,
                percent=100.0 * est / total_var if total_var > 0 else 0.0,
                interval=how,
            )
        )

    # REML.
    start = np.array([max(v, 0.0) for v in moment.values()], dtype=float)
    start = np.where(start > 0, start, 0.1 * max(total_var, 1e-12))
    theta, cov, converged = _reml_nested(y, ins, edg, start, has_res)
    if not converged:
        warnings_.append(warn("REML optimisation did not report convergence; check the data"))
    total_reml = float(theta.sum())
    comps_reml = []
    for idx, name in enumerate(combos):
        est = float(theta[idx])
        dfr: float | None = None
        lo = hi = None
        if cov is not None and est > 1e-8 * max(total_reml, 1e-300) and cov[idx, idx] > 0:
            dfr = float(2.0 * est**2 / cov[idx, idx])
            lo, hi = _chi2_interval(est, dfr, confidence)
        comps_reml.append(
            VarianceComponent(
                source=name,
                variance_um2=est,
                stddev_um=float(np.sqrt(est)),
                lower_um2=lo,
                upper_um2=hi,
                df=dfr,
                percent=100.0 * est / total_reml if total_reml > 0 else 0.0,
                interval="Satterthwaite chi2",
            )
        )

    meas_pct = meas_sv = ndc = None
    if has_res and replicate == "scan" and total_reml > 0:
        var_meas = float(theta[2])
        meas_pct = 100.0 * var_meas / total_reml
        meas_sv = 100.0 * np.sqrt(var_meas / total_reml)
        part = float(theta[0] + theta[1])
        ndc = float(1.41 * np.sqrt(part / var_meas)) if var_meas > 0 else float("inf")

    # Insert means: var = σ²_B w_i + σ²/n_i with σ² from the moment combination of MS_B, MS_e.
    means = []
    for i in range(a):
        w = float(np.sum(n_ij[ins_of_edge == i] ** 2)) / n_i[i] ** 2
        if has_res:
            cs = [w / k1, 1.0 / n_i[i] - w / k1]
            var = cs[0] * ms_b + cs[1] * ms_e
            dfi = _satterthwaite(cs, [ms_b, ms_e], [df_b, df_e])
        else:
            var, dfi = w * ms_b, df_b
        se = float(np.sqrt(max(var, 0.0)))
        tq = float(stats.t.ppf(0.5 + confidence / 2.0, dfi)) if np.isfinite(dfi) else np.nan
        means.append(
            InsertMean(
                insert=str(ins_names[i]),
                n_edges=int(edges_per_insert[i]),
                n=int(n_i[i]),
                mean_um=float(mean_i[i]),
                stderr_um=se,
                df=float(dfi),
                lower_um=float(mean_i[i] - tq * se),
                upper_um=float(mean_i[i] + tq * se),
            )
        )
    max_dev = max_ins = None
    if nominal_um is not None:
        nominal = float(nominal_um)
        devs = [max(abs(m.lower_um - nominal), abs(m.upper_um - nominal)) for m in means]
        j = int(np.argmax(devs))
        max_dev, max_ins = float(devs[j]), means[j].insert

    return NestedAnova(
        rows=tuple(rows),
        balanced=balanced,
        method=method,
        replicate=replicate,
        ems_coefficients={"k1": float(k1), "k2": float(k2), "k3": float(k3)},
        components_anova=tuple(comps_anova),
        components_reml=tuple(comps_reml),
        measurement_percent=meas_pct,
        measurement_study_percent=meas_sv,
        distinct_categories=ndc,
        insert_means=tuple(means),
        grand_mean_um=mean,
        confidence=confidence,
        n_obs=n,
        n_inserts=a,
        n_edges=b_tot,
        nominal_um=None if nominal_um is None else float(nominal_um),
        max_deviation_um=max_dev,
        max_deviation_insert=max_ins,
        reml_converged=converged,
        warnings=tuple(warnings_),
    )


# --------------------------------------------------------------------------------------------
# along the edge


def _parabola(edge: str, x: NDArray[np.float64], y: NDArray[np.float64]) -> EdgeParabola:
    n = x.shape[0]
    design = np.column_stack([np.ones(n), x, x**2])
    coef, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    rss = float(resid @ resid)
    tss = float(np.sum((y - y.mean()) ** 2))
    df_res = n - rank
    r2 = 1.0 - rss / tss if tss > 0 else 0.0
    se: tuple[float | None, float | None, float | None] = (None, None, None)
    f = p = p_curv = sd = None
    if df_res > 0 and rank == 3:
        s2 = rss / df_res
        sd = float(np.sqrt(s2))
        cov = s2 * np.linalg.inv(design.T @ design)
        se = tuple(float(np.sqrt(c)) for c in np.diag(cov))  # type: ignore[assignment]
        f, p = _f_test(max(tss - rss, 0.0) / 2.0, s2, 2.0, float(df_res))
        if cov[2, 2] > 0:
            p_curv = float(2.0 * stats.t.sf(abs(coef[2]) / np.sqrt(cov[2, 2]), df_res))
    vertex = float(-coef[1] / (2.0 * coef[2])) if coef[2] != 0 else None
    return EdgeParabola(
        edge=edge,
        n=n,
        coefficients=(float(coef[0]), float(coef[1]), float(coef[2])),
        stderr=se,
        r_squared=float(r2),
        F=f,
        p=p,
        p_curvature=p_curv,
        vertex_mm=vertex,
        residual_sd_um=sd,
        positions_mm=tuple(float(v) for v in x),
        radii_um=tuple(float(v) for v in y),
    )


def fit_along_edge(
    position_mm: ArrayLike,
    radius_um: ArrayLike,
    *,
    insert: ArrayLike,
    edge: ArrayLike,
) -> AlongEdge:
    """Parabolic variation of radius along the edge, per edge and pooled, with a test of location.

    Parameters
    ----------
    position_mm : array_like, shape (n,)
        Position of each radius along the edge [mm] from the edge centre (the paper's zones
        7.8, 5.2, 0.7, -3.4 and -6.7 mm).
    radius_um : array_like, shape (n,)
        Radii [µm].
    insert, edge : array_like, shape (n,)
        Labels; the edge label is the edge number on its insert (the paper's "edge-number
        label", compared across inserts in the ANOVA).

    Returns
    -------
    AlongEdge

    Raises
    ------
    InputError
        Mismatched lengths, non-finite values.
    DegenerateError
        An edge with fewer than three distinct positions (no parabola), or no residual degrees
        of freedom in the pooled fit.

    Notes
    -----
    Per edge: r = b0 + b1 x + b2 x² by least squares; F = [(TSS - RSS)/2] / [RSS/(n-3)] tests
    location.  With the paper's five zones a parabola has R² = 0.5 on average even when the
    radius does not vary with position at all (E[R²] = (p-1)/(n-1) under the null), so the
    paper's "R² about 60 %" says little on its own; the pooled fit (one intercept per edge, a
    common b1, b2) and the categorical ANOVA (insert, edge label, position; sequential SS)
    test location with all the data.

    Examples
    --------
    >>> x = [7.8, 5.2, 0.7, -3.4, -6.7] * 2
    >>> r = [60.1, 50.2, 45.3, 48.0, 58.5, 61.0, 51.5, 44.9, 47.1, 57.3]
    >>> res = fit_along_edge(x, r, insert=["A1"] * 10, edge=["1"] * 5 + ["2"] * 5)
    >>> round(res.pooled.coefficients[2], 3), res.pooled.p < 0.01
    (0.278, True)
    """
    x = as_array(position_mm, name="position_mm", ndim=1)
    y = _radii(radius_um)
    if x.shape != y.shape:
        raise InputError(
            f"position_mm and radius_um must have the same length; got {x.shape[0]} and "
            f"{y.shape[0]}"
        )
    n = y.shape[0]
    ins_lab = _labels(insert, name="insert", n=n)
    edge_lab = _labels(edge, name="edge", n=n)
    edge_id = _combine(ins_lab, edge_lab)
    names, codes = _codes(edge_id)
    fits = []
    for k, name in enumerate(names):
        sel = codes == k
        if np.unique(x[sel]).shape[0] < 3:
            shown = name.replace("\x1f", " edge ")
            raise DegenerateError(
                f"insert {shown} has fewer than 3 distinct positions, so no parabola can be "
                "fitted; measure at least three zones along every edge"
            )
        fits.append(_parabola(name.replace("\x1f", "/"), x[sel], y[sel]))
    warnings_: list[str] = []
    # Pooled: one intercept per edge, common b1, b2.
    ind = _indicators(edge_id)
    design = np.hstack([ind, x[:, None], x[:, None] ** 2])
    coef, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    rss = float(resid @ resid)
    rss0, rank0 = _rss_rank(y, ind)
    df_res = n - rank
    if df_res <= 0:
        raise DegenerateError(
            "the pooled along-edge fit has no residual degrees of freedom; measure more zones "
            "or more edges"
        )
    s2 = rss / df_res
    cov = s2 * np.linalg.pinv(design.T @ design)
    b1, b2 = float(coef[-2]), float(coef[-1])
    f, p = _f_test(max(rss0 - rss, 0.0) / (rank - rank0), s2, float(rank - rank0), float(df_res))
    p_curv = float(2.0 * stats.t.sf(abs(b2) / np.sqrt(cov[-1, -1]), df_res))
    tss = float(np.sum((y - y.mean()) ** 2))
    pooled = EdgeParabola(
        edge="pooled",
        n=n,
        coefficients=(float(np.mean(coef[:-2])), b1, b2),
        stderr=(None, float(np.sqrt(cov[-2, -2])), float(np.sqrt(cov[-1, -1]))),
        r_squared=1.0 - rss / tss if tss > 0 else 0.0,
        F=f,
        p=p,
        p_curvature=p_curv,
        vertex_mm=float(-b1 / (2 * b2)) if b2 != 0 else None,
        residual_sd_um=float(np.sqrt(s2)),
    )
    pos_lab = np.asarray([f"{v:g}" for v in x], dtype=str)
    terms: list[tuple[str, NDArray[Any]]] = []
    if np.unique(ins_lab).shape[0] > 1:
        terms.append(("insert", ins_lab))
    terms += [("edge label", edge_lab), ("position", pos_lab)]
    rows, _, _ = sequential_anova(y, terms)
    mean_n = float(np.mean([e.n for e in fits]))
    return AlongEdge(
        edges=tuple(fits),
        pooled=pooled,
        anova=tuple(rows),
        mean_r_squared=float(np.mean([e.r_squared for e in fits])),
        expected_r_squared_no_trend=2.0 / (mean_n - 1.0),
        n_obs=n,
        positions_mm=tuple(float(v) for v in np.unique(x)[::-1]),
        warnings=tuple(warnings_),
    )


# --------------------------------------------------------------------------------------------
# corner study


def fit_corner_model(
    radius_um: ArrayLike,
    *,
    insert: ArrayLike,
    corner: ArrayLike,
    position: ArrayLike,
) -> CornerModel:
    """The corner study's general linear model: insert, position, corner(insert), interactions.

    Parameters
    ----------
    radius_um : array_like, shape (n,)
        Radii [µm] measured around insert corners.
    insert, corner, position : array_like, shape (n,)
        Labels; ``corner`` is local to its insert; ``position`` names the place on the corner
        (the paper's two tangent points and the apex).

    Returns
    -------
    CornerModel

    Raises
    ------
    InputError
        Mismatched lengths, non-finite or non-positive radii.
    DegenerateError
        No residual degrees of freedom (each insert/corner/position measured once: the
        position × corner(insert) interaction then is the residual; scan each point twice).

    Notes
    -----
    Terms in order: insert, position, corner(insert), insert × position,
    position × corner(insert), residual; sequential (Type I) sums of squares, which equal the
    adjusted (Type III) ones for balanced data; every F against the residual as in the paper
    (all effects fixed).  ``insert_vs_corner`` tests insert against corner(insert), which
    is the test when inserts and corners are random draws (the interactions being negligible).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> ins = np.repeat(["1", "2", "3"], 18)
    >>> cor = np.tile(np.repeat(["a", "b", "c"], 6), 3)
    >>> pos = np.tile(np.repeat(["t1", "apex", "t2"], 2), 9)
    >>> r = 40 + 5 * (pos == "apex") + rng.normal(0, 1, 54)
    >>> res = fit_corner_model(r, insert=ins, corner=cor, position=pos)
    >>> [row.source for row in res.rows][:3], res.row("position").p < 1e-6
    (['insert', 'position', 'corner(insert)'], True)
    """
    y = _radii(radius_um)
    n = y.shape[0]
    ins = _labels(insert, name="insert", n=n)
    cor = _combine(ins, _labels(corner, name="corner", n=n))
    pos = _labels(position, name="position", n=n)
    terms = [
        ("insert", ins),
        ("position", pos),
        ("corner(insert)", cor),
        ("insert×position", _combine(ins, pos)),
        ("position×corner(insert)", _combine(cor, pos)),
    ]
    rows, ms_res, df_res = sequential_anova(y, terms)
    if df_res <= 0:
        raise DegenerateError(
            "the corner model has no residual degrees of freedom (one radius per insert, corner "
            "and position); scan every point at least twice"
        )
    cells = np.unique(_combine(cor, pos), return_counts=True)[1]
    balanced = bool(np.all(cells == cells[0]))
    r_ins = rows[0]
    r_cor = rows[2]
    f, p = _f_test(r_ins.ms, r_cor.ms, r_ins.df, r_cor.df)
    vs = AnovaRow(
        source="insert",
        df=r_ins.df,
        ss=r_ins.ss,
        ms=r_ins.ms,
        F=f,
        p=p,
        error_term="corner(insert)",
        error_df=r_cor.df,
    )
    total = rows[-1].ss
    return CornerModel(
        rows=tuple(rows),
        insert_vs_corner=vs,
        balanced=balanced,
        n_obs=n,
        r_squared=1.0 - rows[-2].ss / total if total > 0 else 0.0,
    )

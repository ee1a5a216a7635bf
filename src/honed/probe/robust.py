"""Robust calibration machinery: residual diagnostics, an outlier test and M-estimation.

Every probe fit (polyhedron, sphere, unknown planes, touch-point localization) is a
least-squares problem ``min Σ ρ(r_i(x)/σ)`` over parameters x that may live on a manifold
(|a| = 1, unit plane normals).  This module holds the parts they share:

- :func:`solve_least_squares` -- weighted Gauss–Newton / Levenberg–Marquardt in local
  coordinates (``fun(x) -> (r, J)`` with J the Jacobian in a local chart, ``update(x, δ)`` the
  retraction);
- :func:`fit_m_estimator` -- Huber, soft-L1 (pseudo-Huber) and Tukey biweight losses by
  iteratively re-weighted least squares (IRLS) with a MAD scale;
- :func:`covariance_of_fit` -- s²(JᵀJ)⁻¹ for least squares, the sandwich form for M-estimates;
- :func:`diagnose_residuals` -- leverage, studentized residuals and a Bonferroni outlier test
  with a stated family-wise false-alarm rate.

Losses (u = r/σ̂, c the tuning constant; w = ψ(u)/u is the IRLS weight):

======== ========================================== ====================== ==========
loss     ρ(u)                                       w(u)                   c
======== ========================================== ====================== ==========
linear   u²/2                                       1                      --
huber    u²/2 if |u| ≤ c else c|u| − c²/2            min(1, c/|u|)          1.345
soft_l1  c²(√(1 + (u/c)²) − 1)                      1/√(1 + (u/c)²)        1.345
tukey    c²/6 (1 − (1 − (u/c)²)³) if |u| ≤ c else c²/6  (1 − (u/c)²)² or 0     4.685
======== ========================================== ====================== ==========

The constants give 95 % asymptotic efficiency at the normal distribution for Huber and Tukey
(Huber 1981; Beaton & Tukey 1974); soft-L1 is scipy's ``loss="soft_l1"`` with
``f_scale = 1.345 σ̂``, a smooth approximation of Huber's loss.

References
----------
.. [1] P. J. Huber, *Robust Statistics*, Wiley (1981), Secs. 7.6 (covariance) and 7.8 (IRLS).
.. [2] A. E. Beaton and J. W. Tukey, "The fitting of power series, meaning polynomials,
   illustrated on band-spectroscopic data", Technometrics 16 (1974) 147–185.
.. [3] R. D. Cook and S. Weisberg, *Residuals and Influence in Regression*, Chapman & Hall
   (1982), Sec. 2.2 (externally studentized residuals, the Bonferroni outlier test).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.special import stdtrit  # Student's t quantile, as scipy.stats.t.ppf(q, df)

from honed._results import Result
from honed._validation import check_choice
from honed.errors import InputError

__all__ = [
    "DEFAULT_OUTLIER_ALPHA",
    "LOSSES",
    "MAD_CONSISTENCY",
    "TUNING",
    "MFit",
    "Outlier",
    "ResidualDiagnostics",
    "check_alpha",
    "covariance_of_fit",
    "diagnose_residuals",
    "fit_m_estimator",
    "hat_diagonal",
    "lms_scale",
    "loss_functions",
    "outlier_message",
    "outlier_records",
    "residual_checks",
    "robust_scale",
    "solve_least_squares",
]

FloatArray = NDArray[np.float64]
Fun = Callable[[FloatArray], tuple[FloatArray, FloatArray]]
Update = Callable[[FloatArray, FloatArray], FloatArray]

#: Valid ``loss=`` choices.
LOSSES = ("linear", "huber", "soft_l1", "tukey")

#: Tuning constants c (in units of the robust scale σ̂).
TUNING: dict[str, float] = {"huber": 1.345, "soft_l1": 1.345, "tukey": 4.685}

#: Default family-wise false-alarm rate of the outlier test: the probability that a calibration
#: with normally distributed reading errors flags at least one reading.
DEFAULT_OUTLIER_ALPHA = 0.01

#: The standard normal of the standard library: scipy.stats (0.6 s to import) is loaded only by
#: the functions that need Student's t.
_NORMAL = NormalDist()

#: 1/Φ⁻¹(3/4): median(|r|)·MAD_CONSISTENCY estimates σ for normal errors.
MAD_CONSISTENCY = 1.0 / _NORMAL.inv_cdf(0.75)


#: sd of a standard normal truncated to ±2.5: sqrt(1 − 2·2.5 φ(2.5)/(2Φ(2.5) − 1)).
_TRIMMED_SD = float(np.sqrt(1.0 - 2 * 2.5 * _NORMAL.pdf(2.5) / (2 * _NORMAL.cdf(2.5) - 1.0)))


def check_alpha(alpha: float) -> float:
    """Return the outlier test's false-alarm rate ``alpha`` if 0 < alpha < 1."""
    try:
        value = float(alpha)
    except (TypeError, ValueError):
        raise InputError(f"outlier_alpha must be a number in (0, 1); got {alpha!r}") from None
    if not 0.0 < value < 1.0:
        raise InputError(
            f"outlier_alpha must be a false-alarm rate in (0, 1), e.g. 0.01; got {alpha!r}"
        )
    return value


def loss_functions(
    u: FloatArray, loss: str, tuning: float | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """IRLS weight w(u) = ψ(u)/u, ψ(u) and ψ'(u) of a loss at standardized residuals ``u``.

    Examples
    --------
    >>> w, psi, dpsi = loss_functions(np.array([0.5, 3.0]), "huber")
    >>> w.round(4), psi.round(4), dpsi
    (array([1.    , 0.4483]), array([0.5  , 1.345]), array([1., 0.]))
    """
    u = np.asarray(u, dtype=float)
    if loss == "linear":
        one = np.ones_like(u)
        return one, u.copy(), one
    c = TUNING[loss] if tuning is None else float(tuning)
    au = np.abs(u)
    if loss == "huber":
        inside = au <= c
        w = np.where(inside, 1.0, c / np.where(inside, 1.0, au))
        return w, w * u, inside.astype(float)
    if loss == "soft_l1":
        q = 1.0 + (u / c) ** 2
        w = 1.0 / np.sqrt(q)
        return w, w * u, q**-1.5
    if loss == "tukey":
        z = (u / c) ** 2
        inside = z < 1.0
        w = np.where(inside, (1.0 - z) ** 2, 0.0)
        dpsi = np.where(inside, (1.0 - z) * (1.0 - 5.0 * z), 0.0)
        return w, w * u, dpsi
    raise InputError(f"loss={loss!r} is not supported; choose one of {', '.join(LOSSES)}")


def robust_scale(residuals: FloatArray, *, floor: float = 0.0) -> float:
    """σ̂ = median(|r|) / Φ⁻¹(3/4) (the MAD about zero, as statsmodels' ``mad(center=0)``)."""
    return max(float(np.median(np.abs(residuals))) * MAD_CONSISTENCY, floor)


def lms_scale(q_h: float, n: int, h: int, p: int) -> float:
    """σ from the h-th smallest squared residual q_h of a least-median-of-squares fit.

    Rousseeuw & Leroy (1987), Eq. 5.1.2, with the normal quantile of the h-th of n residuals
    in place of the median's: σ = (1 + 5/(n − p)) √q_h / Φ⁻¹((1 + h/n)/2).
    """
    return float((1.0 + 5.0 / (n - p)) * np.sqrt(q_h) / _NORMAL.inv_cdf(0.5 + 0.5 * h / n))


def _small(step: NDArray[np.floating[Any]], x: FloatArray, tol: float) -> bool:
    return float(np.linalg.norm(step)) <= tol * (float(np.linalg.norm(x)) + tol)


def solve_least_squares(
    fun: Fun,
    update: Update,
    start: FloatArray,
    *,
    weights: FloatArray | None = None,
    max_iterations: int = 200,
    xtol: float = 1e-14,
) -> tuple[FloatArray, FloatArray, FloatArray, bool, int]:
    """Minimize Σ w_i r_i(x)² by Gauss–Newton with Levenberg–Marquardt damping.

    ``fun(x)`` returns the residuals and their Jacobian in local coordinates at x;
    ``update(x, δ)`` moves x by the local step δ (x + δ for a vector space; a retraction on a
    manifold).  A full Gauss–Newton step is tried first; when it does not lower the cost, the
    damped step of ``[√W J; √λ D] δ = [−√W r; 0]`` (D Marquardt's column scaling) is solved by
    least squares with λ raised tenfold until the cost falls.  Convergence is judged on the
    undamped step: ‖δ‖ ≤ xtol (‖x‖ + xtol).  When a short step (‖δ‖ ≤ 1e-6 (‖x‖ + 1e-6))
    does not lower the cost, the cost is at its rounding floor and the iteration finishes with
    plain Gauss–Newton steps while they contract (as :func:`honed.geometry` does); when no
    step lowers the cost otherwise, it stops, converged if ‖δ‖ ≤ √ε (‖x‖ + √ε).

    Returns
    -------
    (x, r, J, converged, iterations)
    """
    x = np.array(start, dtype=float)
    r, J = fun(x)
    w = np.ones_like(r) if weights is None else np.asarray(weights, dtype=float)
    sw = np.sqrt(w)
    cost = float(np.sum(w * r * r))
    root_eps = float(np.sqrt(np.finfo(float).eps))
    lam = 1e-3
    for iteration in range(1, max_iterations + 1):
        Jw = J * sw[:, None]
        rw = r * sw
        step = np.linalg.lstsq(Jw, -rw, rcond=None)[0]
        if _small(step, x, xtol):
            return x, r, J, True, iteration
        trial_x = update(x, step)
        trial_r, trial_J = fun(trial_x)
        trial_cost = float(np.sum(w * trial_r * trial_r))
        if trial_cost <= cost:
            x, r, J, cost = trial_x, trial_r, trial_J, trial_cost
            lam = max(lam / 10.0, 1e-12)
            continue
        if _small(step, x, 1e-6):
            # Near the minimum the cost's rounding (each residual is a difference of numbers
            # of the coordinates' size) hides the decrease: finish with plain Gauss–Newton
            # steps for as long as they contract, as the geometry fits do.
            return _polish(fun, update, x, r, J, sw, iteration, max_iterations, xtol)
        diag = np.sqrt(np.maximum(np.sum(Jw * Jw, axis=0), 1e-300))
        accepted = False
        while lam <= 1e16:
            aug = np.vstack([Jw, np.diag(np.sqrt(lam) * diag)])
            rhs = np.concatenate([-rw, np.zeros(step.shape[0])])
            damped = np.linalg.lstsq(aug, rhs, rcond=None)[0]
            trial_x = update(x, damped)
            trial_r, trial_J = fun(trial_x)
            trial_cost = float(np.sum(w * trial_r * trial_r))
            if trial_cost < cost:
                x, r, J, cost = trial_x, trial_r, trial_J, trial_cost
                lam = max(lam / 10.0, 1e-12)
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            return x, r, J, _small(step, x, root_eps), iteration
    step = np.linalg.lstsq(J * sw[:, None], -r * sw, rcond=None)[0]
    return x, r, J, _small(step, x, root_eps), max_iterations


def _polish(
    fun: Fun,
    update: Update,
    x: FloatArray,
    r: FloatArray,
    J: FloatArray,
    sw: FloatArray,
    iterations: int,
    max_iterations: int,
    xtol: float,
) -> tuple[FloatArray, FloatArray, FloatArray, bool, int]:
    """Plain Gauss–Newton steps while their length contracts (the end game)."""
    root_eps = float(np.sqrt(np.finfo(float).eps))
    previous = np.inf
    for _ in range(50):
        step = np.asarray(np.linalg.lstsq(J * sw[:, None], -r * sw, rcond=None)[0], dtype=float)
        size = float(np.linalg.norm(step))
        if _small(step, x, xtol):
            return x, r, J, True, iterations
        if size >= previous or iterations >= max_iterations:
            return x, r, J, _small(step, x, root_eps), iterations
        previous = size
        x = update(x, step)
        r, J = fun(x)
        iterations += 1
    step = np.linalg.lstsq(J * sw[:, None], -r * sw, rcond=None)[0]
    return x, r, J, _small(step, x, root_eps), iterations


@dataclass(frozen=True, slots=True, kw_only=True)
class MFit:
    """An M-estimate from :func:`fit_m_estimator` (internal container)."""

    x: FloatArray
    residuals: FloatArray
    jacobian: FloatArray
    weights: FloatArray
    scale: float
    loss: str
    tuning: float | None
    converged: bool
    iterations: int


def fit_m_estimator(
    fun: Fun,
    update: Update,
    start: FloatArray,
    *,
    loss: str,
    tuning: float | None = None,
    scale_floor: float = 0.0,
    max_iterations: int = 200,
    initial_weights: FloatArray | None = None,
) -> MFit:
    """M-estimate by iteratively re-weighted least squares, started from ``start``.

    ``loss="linear"`` is plain least squares (one call of :func:`solve_least_squares`).
    Huber and soft-L1: weights w(r_i/σ̂) with σ̂ re-estimated by the MAD of the current
    residuals at every step (statsmodels' RLM default).  Tukey's biweight is not convex: it
    starts from the Huber estimate and keeps Huber's final scale fixed (the usual two-stage
    procedure), so that it cannot collapse onto a subset of the readings.  Each re-weighted
    problem is solved to convergence by :func:`solve_least_squares` from the previous estimate;
    the IRLS stops when the residuals change by less than 1e-10 σ̂ (plus 1e-3 of the floor,
    the rounding level, for exact data).

    ``scale_floor`` [same unit as r] keeps σ̂ above the rounding level of exact data.
    ``initial_weights`` weight the first (least-squares) solve, e.g. 0/1 for readings a
    high-breakdown start has rejected; the robust iterations then start from that fit, and
    Tukey's biweight starts there directly with the MAD scale of its residuals (the
    MM-estimator's structure, with the high-breakdown start in place of Huber's).
    """
    check_choice(loss, LOSSES, name="loss")
    x, r, J, converged, iterations = solve_least_squares(
        fun, update, start, weights=initial_weights
    )
    if loss == "linear":
        return MFit(
            x=x,
            residuals=r,
            jacobian=J,
            weights=np.ones_like(r),
            scale=float("nan"),
            loss=loss,
            tuning=None,
            converged=converged,
            iterations=iterations,
        )
    if loss == "tukey" and initial_weights is None:
        stages = [("huber", None), ("tukey", tuning)]
    else:
        # With a high-breakdown start (``initial_weights``) Tukey's biweight starts from it
        # directly: a Huber stage could drift towards L1 when the scale is tiny and pull a
        # facet's plane through the wrong readings.
        stages = [(loss, tuning)]
    scale = robust_scale(r, floor=scale_floor)
    if initial_weights is not None:
        # The start's scale: the residual standard deviation of the readings it kept (all
        # within ~2.5 σ), corrected for that truncation -- more efficient than their MAD.
        keep = np.asarray(initial_weights) > 0
        dof_keep = int(keep.sum()) - J.shape[1]
        if dof_keep > 0:
            s_keep = float(np.sqrt(np.sum(r[keep] ** 2) / dof_keep)) / _TRIMMED_SD
            scale = max(s_keep, scale_floor)
    weights = np.ones_like(r)
    total = iterations
    for stage_loss, stage_tuning in stages:
        c = TUNING[stage_loss] if stage_tuning is None else float(stage_tuning)
        fixed_scale = stage_loss == "tukey"  # Huber's final scale, or the start's MAD
        converged = False
        for _ in range(max_iterations):
            if not fixed_scale:
                scale = robust_scale(r, floor=scale_floor)
            weights = loss_functions(r / scale, stage_loss, c)[0]
            x_new, r_new, J_new, _, inner = solve_least_squares(fun, update, x, weights=weights)
            total += inner
            change = float(np.max(np.abs(r_new - r)))
            x, r, J = x_new, r_new, J_new
            if change <= 1e-10 * scale + 1e-3 * scale_floor:
                converged = True
                break
        weights = loss_functions(r / scale, stage_loss, c)[0]
    c_final = TUNING[loss] if tuning is None else float(tuning)
    return MFit(
        x=x,
        residuals=r,
        jacobian=J,
        weights=weights,
        scale=scale,
        loss=loss,
        tuning=c_final,
        converged=converged,
        iterations=total,
    )


def _pinv_psd(M: FloatArray) -> FloatArray:
    """Inverse of a symmetric positive (semi-)definite matrix through its eigenvalues."""
    vals, vecs = np.linalg.eigh(M)
    top = float(np.max(np.abs(vals))) if vals.size else 0.0
    keep = vals > 1e-13 * top
    inv = np.where(keep, 1.0 / np.where(keep, vals, 1.0), 0.0)
    return np.asarray((vecs * inv) @ vecs.T, dtype=float)


def covariance_of_fit(fit: MFit, *, dof: int) -> tuple[FloatArray, float, str]:
    """Covariance of the parameters (local coordinates), the noise estimate and its form.

    Least squares: s² (JᵀJ)⁻¹ with s² = Σr²/dof, through the SVD of J.  M-estimates: the
    sandwich (Huber 1981, Sec. 7.6, in its per-reading form, with Huber's small-sample factor)

        Cov = K² σ̂² n/(n − p) B⁻¹ M B⁻¹,   B = Σ ψ'(u_i) J_iᵀJ_i,   M = Σ ψ(u_i)² J_iᵀJ_i,
        K = 1 + (p/n) var(ψ')/mean(ψ')²,

    u_i = r_i/σ̂; rejected readings (ψ = ψ' = 0) drop out of both.  K (1 for least squares,
    ~1.03 for Huber and ~1.05 for Tukey at p/n = 0.2) corrects the sandwich's downward
    small-sample bias (Huber 1981, Sec. 7.6); in the unknown-plane coverage study (p/n = 0.2)
    Tukey's intervals covered 93.6 % without it and 95.2 % with it (400 trials).  Where Tukey's ψ' < 0
    makes B indefinite the weights w_i replace ψ'(u_i) in B (the IRLS normal matrix).

    Returns
    -------
    (covariance, sigma, form) : the p×p covariance, the noise estimate s or σ̂ [unit of r],
    and ``"least squares"`` or ``"sandwich"``.
    """
    J = fit.jacobian
    r = fit.residuals
    n, p = J.shape
    if dof <= 0:
        return np.full((p, p), np.nan), float("nan"), "least squares"
    if fit.loss == "linear":
        s2 = float(r @ r) / dof
        _, sv, vt = np.linalg.svd(J, full_matrices=False)
        with np.errstate(divide="ignore"):
            inv = np.where(sv > 0, 1.0 / sv**2, np.inf)
        return np.asarray((vt.T * inv) @ vt * s2, dtype=float), float(np.sqrt(s2)), "least squares"
    u = r / fit.scale
    w, psi, dpsi = loss_functions(u, fit.loss, fit.tuning)
    B = (J * dpsi[:, None]).T @ J
    if np.min(np.linalg.eigvalsh(B)) <= 1e-12 * np.max(np.abs(np.linalg.eigvalsh(B))):
        B = (J * w[:, None]).T @ J
    M = (J * (psi**2)[:, None]).T @ J
    Binv = _pinv_psd(B)
    mean_dpsi = float(np.mean(dpsi))
    K = 1.0 + (p / n) * float(np.var(dpsi)) / mean_dpsi**2 if mean_dpsi > 0 else 1.0
    cov = K**2 * fit.scale**2 * n / (n - p) * Binv @ M @ Binv
    return np.asarray(0.5 * (cov + cov.T), dtype=float), float(fit.scale), "sandwich"


@dataclass(frozen=True, slots=True, kw_only=True)
class Outlier(Result):
    """A reading flagged by the outlier test.

    Attributes
    ----------
    index : int
        1-based position of the reading in the input (the data row of the readings file,
        header not counted).
    residual : float
        Its residual [mm].
    studentized : float
        Externally studentized residual (against the least-squares fit to the readings the
        robust fit does not flag, for M-estimates) [1].
    leverage : float
        h_ii, the diagonal of the hat matrix [1].
    weight : float
        Final IRLS weight (1 for least squares; 0 = rejected outright by Tukey's loss) [1].
    facet : int or None
        Facet id of the reading, where the artifact has facets.
    """

    index: int
    residual: float
    studentized: float
    leverage: float
    weight: float
    facet: int | None = None

    _units = {"residual": "mm", "studentized": "1", "leverage": "1", "weight": "1"}


@dataclass(frozen=True, slots=True, kw_only=True)
class ResidualDiagnostics(Result):
    """Per-reading diagnostics and the outlier test (see :func:`diagnose_residuals`).

    Attributes
    ----------
    leverage : ndarray, shape (n,)
        h_ii of the hat matrix J(JᵀJ)⁻¹Jᵀ at the solution [1].
    studentized : ndarray, shape (n,)
        Externally studentized residuals (for M-estimates against the least-squares fit to
        the readings the robust fit does not flag) [1]; NaN where undefined (h_ii = 1, no
        degrees of freedom).
    critical : float
        Bonferroni critical value of |studentized| [1] (NaN when the test cannot be made).
    alpha : float
        Family-wise false-alarm rate of the test.
    flagged : ndarray of int
        0-based positions of the readings beyond ``critical``.
    statistic : str
        Which statistic and reference distribution the test uses.
    """

    leverage: FloatArray
    studentized: FloatArray
    critical: float
    alpha: float
    flagged: NDArray[np.int64]
    statistic: str


def hat_diagonal(J: FloatArray) -> FloatArray:
    """Leverages h_ii = ‖U_i‖² from the thin SVD J = U S Vᵀ (numerical rank only)."""
    U, s, _ = np.linalg.svd(J, full_matrices=False)
    keep = s > 1e-12 * (s[0] if s.size else 0.0)
    return np.asarray(np.clip(np.sum(U[:, keep] ** 2, axis=1), 0.0, 1.0), dtype=float)


def _studentized_ls(r: FloatArray, h: FloatArray, dof: int) -> tuple[FloatArray, FloatArray]:
    """Externally studentized residuals of a least-squares fit and their t degrees of freedom."""
    n = r.shape[0]
    stud = np.full(n, np.nan)
    if dof < 2:
        return stud, np.full(n, np.nan)
    one_minus_h = 1.0 - h
    positive = one_minus_h > 1e-12
    safe = np.where(positive, one_minus_h, 1.0)
    ssr = float(r @ r)
    s_i2 = (ssr - np.where(positive, r**2 / safe, 0.0)) / (dof - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        stud = np.where(positive & (s_i2 > 0), r / np.sqrt(np.abs(s_i2) * safe), np.nan)
    return stud, np.full(n, float(dof - 1))


def _deletion_test(
    r: FloatArray,
    J: FloatArray,
    candidates: NDArray[np.bool_],
    level: float,
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Studentized residuals against the least-squares fit to the non-candidate readings.

    Readings in the clean set get their externally studentized residual within the clean fit
    (t with ν_c − 1 degrees of freedom, ν_c = n_c − p); candidates get their prediction
    residual e_i/(s_c √(1 + h*_i)) (t with ν_c), h*_i = J_i (J_cᵀJ_c)⁻¹ J_iᵀ.  The fit is
    the Gauss–Newton step from the robust solution restricted to the clean set (exact for
    linear models).
    """
    n, p = J.shape
    stud = np.full(n, np.nan)
    dofs = np.full(n, np.nan)
    clean = ~candidates
    dof_c = int(clean.sum()) - p
    if dof_c < 2:
        return stud, dofs, candidates
    Jc = J[clean]
    step = np.linalg.lstsq(Jc, r[clean], rcond=None)[0]
    e = r - J @ step
    U, sv, vt = np.linalg.svd(Jc, full_matrices=False)
    keep = sv > 1e-12 * sv[0]
    G = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    h_star = np.einsum("ij,jk,ik->i", J, G, J)
    inner, inner_dof = _studentized_ls(e[clean], np.clip(h_star[clean], 0.0, 1.0), dof_c)
    stud[clean] = inner
    dofs[clean] = inner_dof
    s_c = float(np.sqrt(np.sum(e[clean] ** 2) / dof_c))
    if s_c > 0:
        stud[candidates] = e[candidates] / (s_c * np.sqrt(1.0 + h_star[candidates]))
    dofs[candidates] = float(dof_c)
    with np.errstate(invalid="ignore"):
        crit = np.where(
            np.isfinite(dofs), stdtrit(np.where(np.isfinite(dofs), dofs, 1), level), np.nan
        )
        flagged = np.isfinite(stud) & (np.abs(stud) > crit)
    return stud, dofs, flagged


def diagnose_residuals(
    residuals: FloatArray,
    jacobian: FloatArray,
    *,
    loss: str,
    scale: float,
    alpha: float,
    dof: int,
    exact_level: float = 0.0,
) -> ResidualDiagnostics:
    """Leverage, studentized residuals and a Bonferroni outlier test.

    Least squares: the externally studentized residual t_i = r_i/(s_(i)√(1 − h_ii)) with
    s_(i)² = (Σr² − r_i²/(1 − h_ii))/(ν − 1), ν = n − p, follows Student's t with ν − 1 degrees
    of freedom for normal errors (exactly for a linear model, Cook & Weisberg 1982); a reading is
    flagged when |t_i| > t_{1−α/(2n)}(ν − 1).  By Bonferroni's inequality the probability that
    a calibration without outliers flags any reading is at most α.

    M-estimates: the robust fit names candidates, |r_i|/(σ̂√(1 − h_ii)) beyond the normal
    quantile z_{1−α/(2n)} (σ̂ the MAD scale, which is robust but too noisy to test with: at
    n = 48 its relative standard deviation is 17 %, which alone would raise the false-alarm
    rate of clean calibrations to ~20 %).  The candidates are then tested exactly as above
    against the least-squares fit to the other readings (deletion residuals, Student t), and
    the set is updated until it is stable (at most 10 rounds).  The robust fit keeps gross
    outliers from masking each other; the deletion test keeps the false-alarm rate at α.

    Exact data (``scale <= exact_level``, more than half the residuals at the rounding level):
    a reading is flagged when its residual exceeds 10⁶ × ``exact_level``.
    """
    r = np.asarray(residuals, dtype=float)
    J = np.asarray(jacobian, dtype=float)
    n = r.shape[0]
    h = hat_diagonal(J)
    level = 1.0 - alpha / (2.0 * n)
    nan = float("nan")
    if loss == "linear":
        statistic = "externally studentized residual, Student t(n - p - 1), Bonferroni"
        stud, _ = _studentized_ls(r, h, dof)
        critical = float(stdtrit(dof - 1, level)) if dof >= 2 else nan
        with np.errstate(invalid="ignore"):
            flagged = np.flatnonzero(np.isfinite(stud) & (np.abs(stud) > critical))
    elif exact_level > 0 and scale <= exact_level and dof >= 1:
        statistic = "exact data: residual above 1e6 x the rounding level"
        stud = r / exact_level
        critical = 1e6
        flagged = np.flatnonzero(np.abs(stud) > critical)
    else:
        statistic = (
            "deletion-studentized residual against the least-squares fit to the readings the "
            "robust fit does not flag, Student t, Bonferroni"
        )
        if dof < 2 or not scale > 0:
            stud, critical, flagged = np.full(n, nan), nan, np.zeros(0, np.int64)
        else:
            safe = np.sqrt(np.clip(1.0 - h, 1e-12, None))
            candidates = np.abs(r / (scale * safe)) > _NORMAL.inv_cdf(level)
            stud = np.full(n, nan)
            for _ in range(10):
                stud, _, flagged_mask = _deletion_test(r, J, candidates, level)
                if np.array_equal(flagged_mask, candidates):
                    break
                candidates = flagged_mask
            p = J.shape[1]
            dof_c = int((~candidates).sum()) - p
            critical = float(stdtrit(dof_c - 1, level)) if dof_c >= 2 else nan
            flagged = np.flatnonzero(candidates) if dof_c >= 2 else np.zeros(0, np.int64)
    return ResidualDiagnostics(
        leverage=h,
        studentized=stud,
        critical=critical,
        alpha=float(alpha),
        flagged=np.asarray(flagged, dtype=np.int64),
        statistic=statistic,
    )


def outlier_records(
    diagnostics: ResidualDiagnostics,
    residuals: FloatArray,
    weights: FloatArray,
    *,
    facets: Sequence[int] | NDArray[np.int64] | None = None,
) -> tuple[Outlier, ...]:
    """One :class:`Outlier` per flagged reading (index 1-based)."""
    out = []
    for i in diagnostics.flagged:
        k = int(i)
        out.append(
            Outlier(
                index=k + 1,
                residual=float(residuals[k]),
                studentized=float(diagnostics.studentized[k]),
                leverage=float(diagnostics.leverage[k]),
                weight=float(weights[k]),
                facet=None if facets is None else int(facets[k]),
            )
        )
    return tuple(out)


def outlier_message(
    outliers: Sequence[Outlier], diagnostics: ResidualDiagnostics, *, loss: str, what: str
) -> str:
    """The warning naming flagged readings (at most 10 listed)."""
    shown = list(outliers[:10])
    rows = ", ".join(str(o.index) for o in shown)
    values = ", ".join(f"{o.studentized:+.3g}" for o in shown)
    more = f" and {len(outliers) - 10} more" if len(outliers) > 10 else ""
    rate = f"family-wise false-alarm rate {diagnostics.alpha:g}"
    if loss == "linear":
        return (
            f"{len(outliers)} {what}(s) look like outliers: data row(s) {rows}{more} have "
            f"externally studentized residuals {values} beyond ±{diagnostics.critical:.3g} "
            f"(Bonferroni, {rate}); check those readings or refit with loss='huber' or "
            "loss='tukey'"
        )
    weights = ", ".join(f"{o.weight:.2g}" for o in shown)
    verb = "rejected" if loss == "tukey" else "down-weighted"
    return (
        f"loss={loss!r} {verb} {len(outliers)} outlying {what}(s): data row(s) {rows}{more} "
        f"(studentized residuals {values} beyond ±{diagnostics.critical:.3g}, "
        f"Bonferroni, {rate}; weights {weights}); check those readings"
    )


def residual_checks(
    fit: MFit, *, sigma: float, dof: int, alpha: float, floor: float
) -> ResidualDiagnostics:
    """:func:`diagnose_residuals` for a fit, with exact data recognized.

    When a least-squares noise estimate is at the rounding level of the data
    (``sigma <= floor``) the residuals are rounding errors, not reading errors, and no test is
    made; for a robust fit the exact-data rule of :func:`diagnose_residuals` applies.
    """
    if fit.loss == "linear":
        exact = not np.isfinite(sigma) or sigma <= floor
        return diagnose_residuals(
            fit.residuals,
            fit.jacobian,
            loss="linear",
            scale=sigma,
            alpha=alpha,
            dof=0 if exact else dof,
        )
    return diagnose_residuals(
        fit.residuals,
        fit.jacobian,
        loss=fit.loss,
        scale=fit.scale,
        alpha=alpha,
        dof=dof,
        exact_level=floor,
    )

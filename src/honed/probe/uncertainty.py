"""Uncertainty of a PLT probe calibration: linear propagation and Monte Carlo (GUM S1).

The calibration h = [a; t] is the least-squares solution of Eq. (4),

    δ_ij = n_j · (P_q,ij + t + γ_ij a) − d_j,

and inherits the uncertainty of every input: the probe readings γ (standard deviation
``sigma_gamma``), the CMM quill positions P_q (isotropic, ``sigma_quill`` per axis) and the
artifact planes (n_j, d_j) from the touch-probe localization (a 4×4 covariance per facet).

Two evaluations are offered and agree on a well-conditioned calibration:

- :func:`propagate_uncertainty` -- the law of propagation of uncertainty (GUM, JCGM 100) with
  the exact Jacobian of the least-squares estimator at the estimate, source by source.
- :func:`run_monte_carlo` -- the Monte Carlo method of GUM Supplement 1 (JCGM 101): draw every
  input from its distribution, re-solve the six-parameter least squares, and summarize the
  distribution of h.  It is vectorized over trials (batched 6×6 normal equations) and draws
  only the random numbers the estimator actually depends on (see :func:`plan_monte_carlo`).

The Monte Carlo is split into chunks, each driven by a child of a
:class:`numpy.random.SeedSequence` (:func:`simulate_trials` through :func:`honed.parallel.map_chunks`), so the same
seed gives the same result however the chunks are scheduled (in-process here; on a cluster by
the parallel layer).

References
----------
JCGM 100:2008, *Evaluation of measurement data -- Guide to the expression of uncertainty in
measurement* (GUM).  JCGM 101:2008, *Supplement 1 -- Propagation of distributions using a
Monte Carlo method*.  Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import as_array, as_rng, check_choice, renamed_keyword
from honed.errors import DegenerateError, InputError
from honed.parallel import iter_chunks
from honed.probe.model import Artifact, Measurements, design_matrix, facet_rows
from honed.probe.typeb import ArtifactCertificate, CmmLengthError, TemperatureDrift, draw_bounded

__all__ = [
    "LinearUncertainty",
    "MonteCarloPlan",
    "MonteCarloResult",
    "UncertaintyEvaluation",
    "artifact_covariance_from_sigmas",
    "evaluate_uncertainty",
    "plan_monte_carlo",
    "predict_facet_centers",
    "propagate_uncertainty",
    "run_monte_carlo",
    "simulate_trials",
    "solve_calibration",
    "summarize_trials",
]

#: Names of the six calibration parameters, in the order of h in Eq. (5).
PARAMETERS = ("ax", "ay", "az", "tx", "ty", "tz")
_UNITS = {"a": "1", "t": "mm", "scale": "1", "covariance": "[1, mm] products"}


# --------------------------------------------------------------------------------------------
# Least squares and input checks
# --------------------------------------------------------------------------------------------


def solve_calibration(
    measurements: Measurements, artifact: Artifact
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Linear least-squares h = [a; t] of Eq. (4), solved by QR of the design matrix.

    Returns ``(h, residuals, G_inverse)`` where ``G_inverse`` = (AᵀA)⁻¹ (Eq. 6's G).

    Raises
    ------
    DegenerateError
        The design matrix is rank-deficient (Sec. 6's conditions fail).

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> q = np.zeros((6, 3))
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], q, [0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    >>> h, r, _ = solve_calibration(m, art)  # a = 0, t = (1, 1, 1) fits exactly
    >>> np.round(h, 12) + 0.0
    array([0., 0., 0., 1., 1., 1.])
    """
    A, b = design_matrix(measurements, artifact)
    gamma_ref = float(np.mean(measurements.gamma))
    # Centre γ (t at mid stand-off) for conditioning; map back afterwards (t = t_mid − γ̄ a).
    Ac = A.copy()
    Ac[:, :3] -= gamma_ref * A[:, 3:]
    q, r = np.linalg.qr(Ac)
    diag = np.abs(np.diag(r))
    if diag.min() <= 1e-12 * max(diag.max(), 1e-300) or A.shape[0] < 6:
        raise DegenerateError(
            "the calibration design matrix is rank-deficient (numerically); measure at least "
            "three facets with independent normals, two or more distinct γ per facet "
            "(Smith & Zheng, Sec. 6)"
        )
    hc = np.linalg.solve(r, q.T @ b)
    rinv = np.linalg.solve(r, np.eye(6))
    ginv_c = rinv @ rinv.T
    # h = T hc with T = [[I, 0], [−γ̄ I, I]]
    T = np.eye(6)
    T[3:, :3] = -gamma_ref * np.eye(3)
    h = T @ hc
    ginv = T @ ginv_c @ T.T
    return h, A @ h - b, ginv


def _facet_covariance(
    artifact: Artifact, artifact_covariance: ArrayLike | None
) -> NDArray[np.float64]:
    m = artifact.n_facets
    if artifact_covariance is None:
        if artifact.covariance is None:
            return np.zeros((m, 4, 4))
        return np.asarray(artifact.covariance, dtype=float)
    cov = as_array(artifact_covariance, name="artifact_covariance")
    if cov.shape != (m, 4, 4):
        raise InputError(
            f"artifact_covariance must have shape ({m}, 4, 4) (one 4x4 of [nx, ny, nz, d] per "
            f"facet); got {cov.shape}"
        )
    sym = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    eig = np.linalg.eigvalsh(sym)
    if np.any(eig < -1e-9 * np.maximum(np.abs(eig).max(axis=1, keepdims=True), 1e-300)):
        j = int(np.argmin(eig.min(axis=1)))
        raise InputError(
            f"artifact_covariance of facet {int(artifact.facet[j])} is not positive "
            "semi-definite; give a covariance matrix (symmetric, eigenvalues ≥ 0)"
        )
    return sym


def artifact_covariance_from_sigmas(
    artifact: Artifact,
    *,
    sigma_normal: float,
    sigma_position: float,
    centers: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Per-facet covariance of [n, d] from a normal tilt and a plane-position uncertainty.

    The normal is perturbed in its tangent plane with standard deviation ``sigma_normal``
    [rad] per axis; the plane's position at ``centers[j]`` (the middle of the measured area,
    default the point of the plane nearest the origin) has standard deviation
    ``sigma_position`` [mm] along n_j, independent of the tilt.  With d = n·c the tilt then
    moves d by δn·c, as a plane fit's covariance does.

    Parameters
    ----------
    artifact : Artifact
        The facet planes.
    sigma_normal : float
        Standard uncertainty of each tangential normal component [rad] (≥ 0).
    sigma_position : float
        Standard uncertainty of the plane position at the centre [mm] (≥ 0).
    centers : array_like, shape (m, 3), optional
        A point of each facet where the position uncertainty applies [mm].

    Returns
    -------
    ndarray, shape (m, 4, 4)

    Examples
    --------
    >>> from honed.probe.model import make_artifact
    >>> art = make_artifact([1, 2, 3], np.eye(3), [0.0, 0.0, 0.0])
    >>> cov = artifact_covariance_from_sigmas(art, sigma_normal=1e-4, sigma_position=1e-3)
    >>> cov.shape, float(cov[0, 3, 3])
    ((3, 4, 4), 1e-06)
    """
    sn = _check_nonnegative(sigma_normal, name="sigma_normal", unit="rad")
    sp = _check_nonnegative(sigma_position, name="sigma_position", unit="mm")
    n = artifact.normal
    m = artifact.n_facets
    c = n * artifact.offset[:, None] if centers is None else as_array(centers, name="centers")
    if c.shape != (m, 3):
        raise InputError(f"centers must have shape ({m}, 3), one point per facet; got {c.shape}")
    tangent = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
    cov = np.zeros((m, 4, 4))
    cov[:, :3, :3] = sn**2 * tangent
    tc = np.einsum("jab,jb->ja", tangent, c)
    cov[:, :3, 3] = sn**2 * tc
    cov[:, 3, :3] = sn**2 * tc
    cov[:, 3, 3] = sn**2 * np.einsum("ja,ja->j", c, tc) + sp**2
    return cov


def predict_facet_centers(measurements: Measurements, artifact: Artifact) -> NDArray[np.float64]:
    """Centroid of the measured points (Eq. 2 with the linear calibration) on each facet [mm].

    The natural place to state a localized plane's position uncertainty
    (:func:`artifact_covariance_from_sigmas`); facets without readings get the plane's point
    nearest the origin.

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [0, 1, 0, 1, 0, 1])
    >>> predict_facet_centers(m, art).round(12) + 0.0
    array([[1., 1., 1.],
           [1., 1., 1.],
           [1., 1., 1.]])
    """
    h, _, _ = solve_calibration(measurements, artifact)
    rows = facet_rows(measurements, artifact)
    x = measurements.quill + h[3:] + measurements.gamma[:, None] * h[:3]  # Eq. (2)
    centers = artifact.normal * artifact.offset[:, None]
    for j in range(artifact.n_facets):
        sel = rows == j
        if np.any(sel):
            centers[j] = x[sel].mean(axis=0)
    return centers


def _check_nonnegative(value: float, *, name: str, unit: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number [{unit}]; got {value!r}") from None
    if not np.isfinite(number) or number < 0.0:
        raise InputError(f"{name} must be a finite number ≥ 0 [{unit}]; got {value!r}")
    return number


# --------------------------------------------------------------------------------------------
# Linear propagation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class LinearUncertainty(Result):
    """Law-of-propagation covariance of h = [a; t] with the contribution of each source.

    Attributes
    ----------
    t, a : ndarray, shape (3,)
        The estimate (linearization point) [mm], [1].
    covariance : ndarray, shape (6, 6)
        Total covariance of h, order ax ay az tx ty tz.
    contributions : dict
        ``{"gamma", "quill", "artifact"}`` → 6×6 covariance from that source alone, plus the
        Type B sources given (``"cmm constant"``, ``"cmm scale x|y|z"``, ``"temperature"``,
        ``"certificate"``).
    artifact_by_facet : dict
        Facet id → 6×6 covariance from that facet's plane alone (they sum to ``"artifact"``).
    t_stderr, a_stderr : ndarray, shape (3,)
        Standard uncertainties [mm], [1].
    scale, scale_stderr : float
        |a| and its standard uncertainty.
    """

    t: NDArray[np.float64]
    a: NDArray[np.float64]
    covariance: NDArray[np.float64]
    contributions: dict[str, NDArray[np.float64]]
    t_stderr: NDArray[np.float64]
    a_stderr: NDArray[np.float64]
    scale: float
    scale_stderr: float
    sigma_gamma: float
    sigma_quill: float
    artifact_by_facet: dict[int, NDArray[np.float64]] = dataclasses.field(default_factory=dict)

    def interval(self, level: float = 0.95) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Symmetric interval h ± k·u with the Gaussian coverage factor k for ``level``."""
        from scipy.stats import norm

        k = float(norm.ppf(0.5 + level / 2))
        h = np.concatenate([self.a, self.t])
        u = np.sqrt(np.diag(self.covariance))
        return h - k * u, h + k * u

    _units = _UNITS


def _facet_centers_or_planes(measurements: Measurements, artifact: Artifact) -> NDArray[np.float64]:
    try:
        return predict_facet_centers(measurements, artifact)
    except DegenerateError:
        return artifact.normal * artifact.offset[:, None]


def temperature_levers(
    measurements: Measurements, artifact: Artifact, temperature: TemperatureDrift
) -> NDArray[np.float64]:
    """L_j = d_j − n_j·c₀: signed distance of each facet plane from the expansion centre [mm].

    c₀ is ``temperature.reference_point`` or, by default, the centroid of the facet centres
    (:func:`predict_facet_centers`).  A relative expansion s moves plane j to d_j + s L_j.
    """
    if temperature.reference_point is not None:
        c0 = np.asarray(temperature.reference_point, dtype=float)
    else:
        c0 = _facet_centers_or_planes(measurements, artifact).mean(axis=0)
    return np.asarray(artifact.offset - artifact.normal @ c0, dtype=float)


def _perturbed_solution(
    measurements: Measurements,
    artifact: Artifact,
    *,
    scale: NDArray[np.float64],
    on_artifact: bool,
    expansion: float,
    levers: NDArray[np.float64],
) -> NDArray[np.float64]:
    """h for quill positions scaled by (1 + e_c) per axis and the planes seen through it."""
    quill = measurements.quill * (1.0 + scale)
    normal = artifact.normal
    offset = artifact.offset + expansion * levers
    if on_artifact:
        n = normal / (1.0 + scale)
        norm = np.linalg.norm(n, axis=1)
        normal, offset = n / norm[:, None], offset / norm
    meas = dataclasses.replace(measurements, quill=quill)
    art = dataclasses.replace(artifact, normal=normal, offset=offset)
    return solve_calibration(meas, art)[0]


#: Central-difference step of the Type B Jacobians (relative scale and expansion) [1]; the
#: estimator is smooth in them, so the truncation error is O(step²) ≈ 1e-12 relative.
_TYPEB_STEP = 1e-6


def _typeb_jacobian(
    measurements: Measurements,
    artifact: Artifact,
    *,
    axis: int | None,
    on_artifact: bool,
    levers: NDArray[np.float64],
) -> NDArray[np.float64]:
    """dh/de for the scale error of CMM axis ``axis`` (or, with None, the relative expansion)."""
    out = []
    for sign in (1.0, -1.0):
        scale = np.zeros(3)
        expansion = 0.0
        if axis is None:
            expansion = sign * _TYPEB_STEP
        else:
            scale[axis] = sign * _TYPEB_STEP
        out.append(
            _perturbed_solution(
                measurements,
                artifact,
                scale=scale,
                on_artifact=on_artifact,
                expansion=expansion,
                levers=levers,
            )
        )
    return (out[0] - out[1]) / (2.0 * _TYPEB_STEP)


def certificate_covariance(
    measurements: Measurements, artifact: Artifact, certificate: ArtifactCertificate
) -> NDArray[np.float64]:
    """Per-facet [n, d] covariance (m, 4, 4) of a certificate, stated at the facet centres."""
    return artifact_covariance_from_sigmas(
        artifact,
        sigma_normal=certificate.standard_normal_rad,
        sigma_position=certificate.standard_offset_mm,
        centers=_facet_centers_or_planes(measurements, artifact),
    )


def propagate_uncertainty(
    measurements: Measurements,
    artifact: Artifact,
    *,
    sigma_gamma: float,
    sigma_quill: float = 0.0,
    artifact_covariance: ArrayLike | None = None,
    cmm: CmmLengthError | None = None,
    temperature: TemperatureDrift | None = None,
    certificate: ArtifactCertificate | None = None,
) -> LinearUncertainty:
    """Covariance of the linear calibration by the law of propagation of uncertainty.

    The estimator h(z) solves the normal equations F = Aᵀ(A h − b) = 0, so its Jacobian with
    respect to any input z is dh/dz = −G⁻¹ [(∂A/∂z)ᵀ r + Aᵀ ∂δ/∂z] with G = AᵀA (Eq. 6) and
    r = A h − b, evaluated at the estimate.  The partial derivatives of the residual (Eq. 4)
    are ∂δ/∂γ = n·a (Eq. 16), ∂δ/∂P_q = nᵀ (Eqs. 17–19), ∂δ/∂n = x (the measured point) and
    ∂δ/∂d = −1.  The residual term keeps the Jacobian exact for data that do not fit exactly.

    The Type B inputs (:mod:`honed.probe.typeb`) enter the same way: the CMM's constant error
    as an independent error of every quill coordinate (like ``sigma_quill``), its scale error
    of each axis and the artifact's thermal expansion through the Jacobian of h with respect
    to them (central differences of the exact solution), a certificate as a covariance of the
    planes.

    Parameters
    ----------
    measurements : Measurements
        PLT readings.
    artifact : Artifact
        Facet planes; ``artifact.covariance`` is used unless ``artifact_covariance`` is given.
    sigma_gamma : float
        Standard uncertainty of a reading γ [mm] (≥ 0).
    sigma_quill : float
        Standard uncertainty of each quill coordinate [mm] (≥ 0, isotropic).
    artifact_covariance : array_like, shape (m, 4, 4), optional
        Covariance of [n_x, n_y, n_z, d] per facet, in the artifact's facet order.
    cmm : CmmLengthError, optional
        The CMM's MPE_E = A + L/K.
    temperature : TemperatureDrift, optional
        Thermal expansion of the artifact between localization and readings.
    certificate : ArtifactCertificate, optional
        Certified uncertainty of the planes.

    Returns
    -------
    LinearUncertainty

    Raises
    ------
    InputError
        Negative or non-finite sigmas, a covariance of the wrong shape.
    DegenerateError
        The calibration is not solvable (Sec. 6).

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [0, 1, 0, 1, 0, 1])
    >>> lin = propagate_uncertainty(m, art, sigma_gamma=0.0, sigma_quill=0.001)
    >>> np.round(lin.t_stderr * 1000, 3)  # µm: a point at γ = 0 on each facet
    array([1., 1., 1.])
    """
    sg = _check_nonnegative(sigma_gamma, name="sigma_gamma", unit="mm")
    sq = _check_nonnegative(sigma_quill, name="sigma_quill", unit="mm")
    cov_art = _facet_covariance(artifact, artifact_covariance)
    h, r, ginv = solve_calibration(measurements, artifact)
    A, _ = design_matrix(measurements, artifact)
    rows = facet_rows(measurements, artifact)
    n = artifact.normal[rows]
    a = h[:3]
    t = h[3:]
    gamma = measurements.gamma
    # γ: dδ_i/dγ_i = n·a (Eq. 16); ∂A_i/∂γ_i = [n_jᵀ, 0]
    col = A * (n @ a)[:, None]
    col[:, :3] += n * r[:, None]
    jg = -(ginv @ col.T)  # (6, n)
    cov_g = sg**2 * (jg @ jg.T)
    # P_q: dδ_i/dP_i = n_jᵀ (Eqs. 17-19), isotropic: Σ A_iᵀ A_i = G
    cov_q = sq**2 * ginv
    # artifact: z_j = [n_j; d_j]
    x = measurements.quill + t + gamma[:, None] * a  # Eq. (2)
    jac_art: list[NDArray[np.float64]] = []
    for j in range(artifact.n_facets):
        sel = rows == j
        Aj = A[sel]
        dz = np.hstack([x[sel], -np.ones((int(sel.sum()), 1))])  # ∂δ/∂[n, d]
        term = Aj.T @ dz  # (6, 4)
        rj = r[sel]
        term[:3, :3] += np.eye(3) * float(gamma[sel] @ rj)
        term[3:, :3] += np.eye(3) * float(rj.sum())
        jac_art.append(-(ginv @ term))
    by_facet = {
        int(artifact.facet[j]): jac_art[j] @ cov_art[j] @ jac_art[j].T
        for j in range(artifact.n_facets)
    }
    cov_a = np.sum(list(by_facet.values()), axis=0) if by_facet else np.zeros((6, 6))
    contributions = {"gamma": cov_g, "quill": cov_q, "artifact": cov_a}
    if cmm is not None:
        contributions["cmm constant"] = cmm.u_point_mm**2 * ginv
        if math.isfinite(cmm.k):
            levers = np.zeros(artifact.n_facets)
            for axis, name in enumerate("xyz"):
                jac = _typeb_jacobian(
                    measurements,
                    artifact,
                    axis=axis,
                    on_artifact=cmm.artifact_on_cmm,
                    levers=levers,
                )
                contributions[f"cmm scale {name}"] = cmm.u_scale**2 * np.outer(jac, jac)
    if temperature is not None:
        levers = temperature_levers(measurements, artifact, temperature)
        jac = _typeb_jacobian(measurements, artifact, axis=None, on_artifact=False, levers=levers)
        contributions["temperature"] = temperature.u_relative**2 * np.outer(jac, jac)
    if certificate is not None:
        cov_c = certificate_covariance(measurements, artifact, certificate)
        contributions["certificate"] = np.sum(
            [jac_art[j] @ cov_c[j] @ jac_art[j].T for j in range(artifact.n_facets)], axis=0
        )
    cov = np.sum(list(contributions.values()), axis=0)
    cov = 0.5 * (cov + cov.T)
    u = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    scale = float(np.linalg.norm(a))
    grad = a / scale if scale > 0 else np.zeros(3)
    scale_var = float(grad @ cov[:3, :3] @ grad)
    return LinearUncertainty(
        t=t,
        a=a,
        covariance=cov,
        contributions=contributions,
        t_stderr=u[3:],
        a_stderr=u[:3],
        scale=scale,
        scale_stderr=float(np.sqrt(max(scale_var, 0.0))),
        sigma_gamma=sg,
        sigma_quill=sq,
        artifact_by_facet=by_facet,
    )


# --------------------------------------------------------------------------------------------
# Monte Carlo (GUM Supplement 1)
# --------------------------------------------------------------------------------------------

#: Largest number of Monte Carlo trials one run keeps (issue 10, bounded work): the trials are
#: kept as float32 deviations, 24 bytes each, in one array that the chunks are copied into as
#: they arrive, so 2·10⁷ trials need about 0.45 GiB.  GUM S1 (7.2.2) asks for about 10⁶ for a
#: 95 % interval.
MAX_TRIALS = 20_000_000
#: Largest chunk: a chunk's work arrays take about 1 kB per trial (≈ 0.25 GiB at this size).
MAX_CHUNK_SIZE = 262_144
#: Bytes kept per trial (six float32 deviations).
_BYTES_PER_TRIAL = 24


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloPlan:
    """Everything a Monte Carlo chunk needs: nominal sums and noise factors (picklable).

    The estimator depends on the readings of facet j only through a few sums, so the plan
    keeps those sums and an orthonormal basis Q_j (k_j × r) of the span of the vectors they
    are taken against (1, γ and the quill coordinates).  A trial then draws, per facet, the
    r components of the γ noise and of the quill noise in that span (2r normals), the squared
    length of the γ noise outside it (one χ²_{k_j−r} deviate) and its inner product with the
    quill noise outside it (one normal), plus one normal per non-zero eigenvalue of the
    facet's [n, d] covariance.  This is exact in distribution: the rest of the random
    vector does not enter the least-squares solution.  For isotropic quill noise only its
    component along the (perturbed, unit) facet normal matters, which is N(0, σ_q²) whatever
    the normal.

    Type B inputs add per trial: three scale errors of the CMM axes and one relative
    expansion of the artifact, each from its own distribution.  The CMM's constant error
    (per reading, per axis, bounded) is folded into the quill noise as a Gaussian of the same
    variance in the reduced draw -- the estimator sums it over each facet's readings, so only
    its variance matters to first order -- and drawn from its own distribution by the direct
    method.  A certificate's plane covariance is added to the localization covariance.
    """

    method: str
    gamma_ref: float
    sigma_gamma: float
    sigma_quill: float
    normal: NDArray[np.float64]  # (m, 3)
    offset: NDArray[np.float64]  # (m,)
    artifact_sqrt: NDArray[np.float64]  # (m, 4, q) with cov = S Sᵀ
    count: NDArray[np.float64]  # (m,) k_j
    sum_g: NDArray[np.float64]  # (m,) Σ γ̃ (γ̃ = γ − γ_ref)
    sum_g2: NDArray[np.float64]  # (m,) Σ γ̃²
    sum_p: NDArray[np.float64]  # (m, 3) Σ P
    sum_gp: NDArray[np.float64]  # (m, 3) Σ γ̃ P
    one_q: NDArray[np.float64]  # (m, r) 1ᵀ Q
    g_q: NDArray[np.float64]  # (m, r) γ̃ᵀ Q
    p_q: NDArray[np.float64]  # (m, 3, r) Pᵀ Q
    basis_mask: NDArray[np.float64]  # (m, r) 1 for a real basis vector, 0 for padding
    chi2_dof: NDArray[np.float64]  # (m,) k_j − r_j
    # raw nominal data for the direct method
    rows: NDArray[np.intp]
    gamma: NDArray[np.float64]
    quill: NDArray[np.float64]
    # the estimate at the nominal inputs (trials are kept as deviations from it)
    reference: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros(6))
    # Type B: CMM scale (per axis), CMM constant error (per quill coordinate), expansion
    scale_half_width: float = 0.0
    scale_distribution: str = "rectangular"
    scale_coverage: float = 2.0
    scale_on_artifact: bool = True
    point_half_width: float = 0.0
    point_distribution: str = "rectangular"
    point_coverage: float = 2.0
    sigma_point: float = 0.0
    expansion_half_width: float = 0.0
    expansion_distribution: str = "rectangular"
    expansion_levers: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros(0))

    @property
    def functionals(self) -> NDArray[np.float32]:
        """(m, 5, r) float32: the rows 1ᵀQ, γ̃ᵀQ and PᵀQ (x, y, z) of each facet."""
        return np.concatenate(
            [self.one_q[:, None, :], self.g_q[:, None, :], self.p_q], axis=1
        ).astype(np.float32)

    @property
    def sigma_quill_total(self) -> float:
        """√(σ_q² + u²(CMM constant)): the per-coordinate noise of the reduced draw [mm]."""
        return float(math.hypot(self.sigma_quill, self.sigma_point))

    @property
    def deviates_per_trial(self) -> int:
        """Random numbers one trial draws."""
        m, r = self.basis_mask.shape
        count = m * int(self.artifact_sqrt.shape[2])
        count += 3 * (self.scale_half_width > 0) + (self.expansion_half_width > 0)
        if self.method == "direct":
            points = int(self.gamma.shape[0])
            return count + 4 * points + 3 * points * (self.point_half_width > 0)
        n_dof = int(np.count_nonzero(self.chi2_dof > 0))
        if self.sigma_gamma > 0:
            count += m * r + n_dof  # ε in span(Q), |ε⊥|²
        if self.sigma_quill_total > 0:
            count += m * r + (n_dof if self.sigma_gamma > 0 else 0)  # u in span(Q), ε⊥·u⊥
        return count


def _sqrt_psd(cov: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m, 4, q) factors S_j with S_j S_jᵀ = cov_j, q the largest rank."""
    w, v = np.linalg.eigh(cov)
    tol = 1e-12 * np.maximum(w.max(axis=1, keepdims=True), 1e-300)
    keep = w > tol
    q = int(keep.sum(axis=1).max()) if cov.size else 0
    out = np.zeros((cov.shape[0], 4, q))
    for j in range(cov.shape[0]):
        cols = v[j][:, keep[j]] * np.sqrt(w[j][keep[j]])
        out[j, :, : cols.shape[1]] = cols
    return out


def plan_monte_carlo(
    measurements: Measurements,
    artifact: Artifact,
    *,
    sigma_gamma: float,
    sigma_quill: float = 0.0,
    artifact_covariance: ArrayLike | None = None,
    cmm: CmmLengthError | None = None,
    temperature: TemperatureDrift | None = None,
    certificate: ArtifactCertificate | None = None,
    method: str = "reduced",
) -> MonteCarloPlan:
    """Prepare a Monte Carlo evaluation (see :class:`MonteCarloPlan`).

    Parameters
    ----------
    measurements, artifact
        The calibration data; their values are the centres of the input distributions.
    sigma_gamma : float
        Standard deviation of the Gaussian γ noise [mm].
    sigma_quill : float
        Standard deviation of the isotropic Gaussian quill noise per axis [mm].
    artifact_covariance : array_like, shape (m, 4, 4), optional
        Gaussian covariance of [n, d] per facet (default ``artifact.covariance``).  A drawn
        normal is re-normalized, d with it (the drawn plane is kept).
    cmm : CmmLengthError, optional
        CMM length error (Type B): scale error per axis and constant error per coordinate.
    temperature : TemperatureDrift, optional
        Thermal expansion of the artifact (Type B).
    certificate : ArtifactCertificate, optional
        Certified plane uncertainty (Type B, Gaussian).
    method : {"reduced", "direct"}
        ``"reduced"`` draws only what the estimator depends on; ``"direct"`` perturbs every
        γ and every quill coordinate and re-solves the full system (slower, for checking).

    Returns
    -------
    MonteCarloPlan

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> m = make_measurements(np.repeat([1, 2, 3], 16), np.zeros((48, 3)), np.tile(
    ...     np.linspace(0, 4, 16), 3))
    >>> # all quills at the origin: span{1, γ, P} has rank 2, so 3 × (2 + 1 + 2 + 1)
    >>> plan_monte_carlo(m, art, sigma_gamma=0.002, sigma_quill=0.001).deviates_per_trial
    18
    >>> plan_monte_carlo(m, art, sigma_gamma=0.002, method="direct").deviates_per_trial
    192
    """
    check_choice(method, ("reduced", "direct"), name="method")
    sg = _check_nonnegative(sigma_gamma, name="sigma_gamma", unit="mm")
    sq = _check_nonnegative(sigma_quill, name="sigma_quill", unit="mm")
    cov_art = _facet_covariance(artifact, artifact_covariance)
    h0, _, _ = solve_calibration(measurements, artifact)  # raises DegenerateError (Sec. 6)
    if certificate is not None:
        cov_art = cov_art + certificate_covariance(measurements, artifact, certificate)
    rows = facet_rows(measurements, artifact)
    gamma_ref = float(np.mean(measurements.gamma))
    g_all = measurements.gamma - gamma_ref
    m = artifact.n_facets
    bases: list[NDArray[np.float64]] = []
    for j in range(m):
        sel = rows == j
        g = g_all[sel]
        p = measurements.quill[sel]
        mat = np.column_stack([np.ones(g.shape[0]), g, p])
        u, s, _ = np.linalg.svd(mat, full_matrices=False)
        rank = int(np.sum(s > 1e-12 * max(s[0], 1e-300))) if s.size else 0
        bases.append(u[:, :rank])
    r = max(b.shape[1] for b in bases)
    count = np.zeros(m)
    sum_g = np.zeros(m)
    sum_g2 = np.zeros(m)
    sum_p = np.zeros((m, 3))
    sum_gp = np.zeros((m, 3))
    one_q = np.zeros((m, r))
    g_q = np.zeros((m, r))
    p_q = np.zeros((m, 3, r))
    mask = np.zeros((m, r))
    dof = np.zeros(m)
    for j in range(m):
        sel = rows == j
        g = g_all[sel]
        p = measurements.quill[sel]
        basis = bases[j]
        rj = basis.shape[1]
        count[j] = g.shape[0]
        sum_g[j] = g.sum()
        sum_g2[j] = g @ g
        sum_p[j] = p.sum(axis=0)
        sum_gp[j] = g @ p
        one_q[j, :rj] = basis.sum(axis=0)
        g_q[j, :rj] = g @ basis
        p_q[j, :, :rj] = p.T @ basis
        mask[j, :rj] = 1.0
        dof[j] = g.shape[0] - rj
    typeb: dict[str, Any] = {}
    if cmm is not None:
        if math.isfinite(cmm.k):
            typeb.update(
                scale_half_width=cmm.scale_half_width,
                scale_distribution=cmm.distribution,
                scale_coverage=cmm.coverage_factor,
                scale_on_artifact=cmm.artifact_on_cmm,
            )
        typeb.update(
            point_half_width=cmm.point_half_width_mm,
            point_distribution=cmm.distribution,
            point_coverage=cmm.coverage_factor,
            sigma_point=cmm.u_point_mm,
        )
    if temperature is not None:
        typeb.update(
            expansion_half_width=temperature.relative_half_width,
            expansion_distribution=temperature.draw_distribution,
            expansion_levers=temperature_levers(measurements, artifact, temperature),
        )
    return MonteCarloPlan(
        method=method,
        gamma_ref=gamma_ref,
        sigma_gamma=sg,
        sigma_quill=sq,
        normal=artifact.normal.copy(),
        offset=artifact.offset.copy(),
        artifact_sqrt=_sqrt_psd(cov_art),
        count=count,
        sum_g=sum_g,
        sum_g2=sum_g2,
        sum_p=sum_p,
        sum_gp=sum_gp,
        one_q=one_q,
        g_q=g_q,
        p_q=p_q,
        basis_mask=mask,
        chi2_dof=dof,
        rows=rows,
        gamma=g_all,
        quill=measurements.quill.copy(),
        reference=h0,
        **typeb,
    )


#: Largest M·N·K of one small matrix product in the Monte Carlo: OpenBLAS runs a product
#: below 65536·4 on the calling thread; above it, it wakes its thread pool, whose start-up and
#: contention (on a loaded machine) cost more than these tiny products (measured: the chunk
#: loop ran at half speed at load 8 with two BLAS threads, at full speed with one).
_BLAS_SERIAL = 65_536 * 4


def _small_matmul(a: NDArray[Any], b: NDArray[Any], out: NDArray[Any]) -> None:
    """``np.matmul(a, b, out=out)`` for a (m, M, K) @ (m, K, T), split along T so that each
    product stays below :data:`_BLAS_SERIAL` (same values: each output column is one dot)."""
    rows, inner = a.shape[-2], a.shape[-1]
    size = b.shape[-1]
    step = max(_BLAS_SERIAL // max(rows * inner, 1) - 1, 1)
    if size <= step:
        np.matmul(a, b, out=out)
        return
    for start in range(0, size, step):
        stop = min(start + step, size)
        np.matmul(a, b[..., start:stop], out=out[..., start:stop])


class _Workspace:
    """Reusable work arrays of one chunk size (per thread): no fresh pages for each temporary.

    A chunk's temporaries are 0.1–1 MB each; allocated anew they come from fresh memory pages
    (the allocator returns freed blocks of that size to the system), and the page faults cost
    about a fifth of the Monte Carlo's time.  Reusing the arrays changes no value.
    """

    def __init__(self) -> None:
        self.arrays: dict[tuple[str, tuple[int, ...], str], NDArray[Any]] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype: Any = np.float64) -> NDArray[Any]:
        key = (name, tuple(shape), np.dtype(dtype).str)
        arr = self.arrays.get(key)
        if arr is None:
            if len(self.arrays) > 512:  # many chunk sizes in one thread: start afresh
                self.arrays.clear()
            arr = self.arrays[key] = np.empty(shape, dtype=dtype)
        return arr


_LOCAL = threading.local()


def _workspace() -> _Workspace:
    ws = getattr(_LOCAL, "workspace", None)
    if ws is None:
        ws = _LOCAL.workspace = _Workspace()
    return ws


def _draw_planes(
    plan: MonteCarloPlan, size: int, rng: np.random.Generator, ws: _Workspace | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Drawn unit normals (m, 3, T) and offsets (m, T) of the facet planes (trials contiguous)."""
    ws = ws or _Workspace()
    m = plan.normal.shape[0]
    q = plan.artifact_sqrt.shape[2]
    eta = None
    if q > 0:
        eta = ws.get("eta", (m, size, q), np.float32)
        rng.standard_normal(dtype=np.float32, out=eta)
    return _planes(plan, eta, size, ws)


def _planes(
    plan: MonteCarloPlan, eta: NDArray[np.float32] | None, size: int, ws: _Workspace
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit normals (m, 3, T) and offsets (m, T) of the planes drawn with deviates ``eta``."""
    m = plan.normal.shape[0]
    if eta is None:
        return (
            np.broadcast_to(plan.normal[:, :, None], (m, 3, size)),
            np.broadcast_to(plan.offset[:, None], (m, size)),
        )
    # (m, 4, q) @ (m, q, T): the perturbation of [n, d], one contiguous row per component
    dz = ws.get("dz", (m, 4, size), np.float32)
    _small_matmul(plan.artifact_sqrt.astype(np.float32), eta.transpose(0, 2, 1), dz)
    dn = dz[:, :3]
    # |n₀ + δn|² = 1 + Σ (2 n₀ + δn) δn: the small part in single precision (relative 1e-7
    # of a 1e-5 correction), the square root in double
    two_n0 = (2.0 * plan.normal).astype(np.float32)
    eps = ws.get("eps", (m, size), np.float32)
    tmp = ws.get("tmp32", (m, size), np.float32)
    np.add(dn[:, 0], two_n0[:, 0, None], out=eps)
    eps *= dn[:, 0]
    for c in (1, 2):
        np.add(dn[:, c], two_n0[:, c, None], out=tmp)
        tmp *= dn[:, c]
        eps += tmp
    inv = ws.get("inv", (m, size))
    np.add(eps, 1.0, out=inv)
    np.sqrt(inv, out=inv)
    np.divide(1.0, inv, out=inv)
    n = ws.get("n", (m, 3, size))
    np.add(plan.normal[:, :, None], dn, out=n)
    n *= inv[:, None]
    d = ws.get("d", (m, size))
    np.add(plan.offset[:, None], dz[:, 3], out=d)
    d *= inv
    return n, d


def _draw_type_b(
    plan: MonteCarloPlan, size: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64] | None]:
    """Per-trial CMM scale errors (3, T) and relative expansion (T,), or None where absent."""
    scale = expansion = None
    if plan.scale_half_width > 0:
        scale = draw_bounded(
            rng,
            (3, size),
            half_width=plan.scale_half_width,
            distribution=plan.scale_distribution,
            coverage_factor=plan.scale_coverage,
        )
    if plan.expansion_half_width > 0:
        expansion = draw_bounded(
            rng,
            (size,),
            half_width=plan.expansion_half_width,
            distribution=plan.expansion_distribution,
            coverage_factor=1.0,
        )
    return scale, expansion


def _apply_type_b_planes(
    plan: MonteCarloPlan,
    n: NDArray[np.float64],
    d: NDArray[np.float64],
    scale: NDArray[np.float64] | None,
    expansion: NDArray[np.float64] | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Planes (m, 3, T), (m, T) moved by the artifact's expansion and seen through the CMM scale."""
    if expansion is not None:
        d = d + plan.expansion_levers[:, None] * expansion[None, :]
    if scale is not None and plan.scale_on_artifact:
        n = n / (1.0 + scale[None])
        inv = 1.0 / np.sqrt(n[:, 0] ** 2 + n[:, 1] ** 2 + n[:, 2] ** 2)
        n = n * inv[:, None]
        d = d * inv
    return n, d


def _solve_three(
    plan: MonteCarloPlan,
    n: NDArray[np.float64],
    s1: NDArray[np.float64],
    s2: NDArray[np.float64],
    beta_g: NDArray[np.float64],
    beta_1: NDArray[np.float64],
    ws: _Workspace | None = None,
) -> NDArray[np.float64]:
    """Exact least squares for three facets: per-facet 2×2 systems and one 3×3 inverse.

    With m = 3 independent normals N = [n_1 n_2 n_3], G = (I₂ ⊗ N) C (I₂ ⊗ Nᵀ) and
    B = (I₂ ⊗ N) β with C_j = [[Σγ̃², Σγ̃], [Σγ̃, k_j]] (Eqs. 6–9), so G h = B splits into
    C_j [n_j·a; n_j·t] = [β_g,j; β_1,j] -- the line fit of each facet -- and a = N⁻ᵀ u,
    t = N⁻ᵀ w with N⁻ᵀ = [n₂×n₃, n₃×n₁, n₁×n₂] / det N.  The same solution as the 6×6
    normal equations in about a third of the arithmetic.  Returns h as rows, shape (6, T)
    (a work array of ``ws``: copy it to keep it).
    """
    ws = ws or _Workspace()
    size = n.shape[2]
    k = plan.count[:, None]
    tmp = ws.get("s_tmp", s1.shape)
    inv = ws.get("s_inv", s1.shape)
    np.multiply(s2, k, out=inv)
    np.multiply(s1, s1, out=tmp)
    inv -= tmp
    np.divide(1.0, inv, out=inv)
    u = ws.get("s_u", s1.shape)  # n_j·a
    np.multiply(beta_g, k, out=u)
    np.multiply(s1, beta_1, out=tmp)
    u -= tmp
    u *= inv
    w = ws.get("s_w", s1.shape)  # n_j·t (t at mid stand-off)
    np.multiply(s2, beta_1, out=w)
    np.multiply(s1, beta_g, out=tmp)
    w -= tmp
    w *= inv
    cof = ws.get("s_cof", (3, 3, size))  # n₂×n₃, n₃×n₁, n₁×n₂
    t1 = ws.get("s_t1", (size,))
    for out, p, q in ((cof[0], n[1], n[2]), (cof[1], n[2], n[0]), (cof[2], n[0], n[1])):
        for i, (a_i, b_i) in enumerate(((1, 2), (2, 0), (0, 1))):
            np.multiply(p[a_i], q[b_i], out=out[i])
            np.multiply(p[b_i], q[a_i], out=t1)
            out[i] -= t1
    det = ws.get("s_det", (size,))
    np.multiply(n[0, 0], cof[0, 0], out=det)
    for i in (1, 2):
        np.multiply(n[0, i], cof[0, i], out=t1)
        det += t1
    np.divide(1.0, det, out=det)
    u *= det
    w *= det
    h = ws.get("s_h", (6, size))
    t3 = ws.get("s_t3", (3, size))
    for rows, coef in ((h[:3], u), (h[3:], w)):
        np.multiply(cof[0], coef[0], out=rows)
        for j in (1, 2):
            np.multiply(cof[j], coef[j], out=t3)
            rows += t3
    np.multiply(h[:3], plan.gamma_ref, out=t3)
    h[3:] -= t3  # t = t_mid − γ_ref a
    return h


def _solve_batched(
    plan: MonteCarloPlan,
    n: NDArray[np.float64],
    s1: NDArray[np.float64],
    s2: NDArray[np.float64],
    beta_g: NDArray[np.float64],
    beta_1: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Assemble G = Σ_j C_j ⊗ n_j n_jᵀ (Eqs. 6-7) and B (Eqs. 8-9) per trial and solve.

    Arrays are laid out (m, T) and n as (m, 3, T): facets first, trials contiguous.  The 6×6
    systems are solved by a Cholesky factorization written over the trial axis (structure of
    arrays: each of the 21 entries of G is one length-T vector), which avoids one LAPACK call
    per trial.  With γ centred (t at mid stand-off) G is well conditioned.  t is mapped back
    from the mid stand-off reference to the quill reference at the end.  Returns h as rows,
    shape (6, T).
    """
    k = plan.count[:, None]
    weights = (s2, s1, k)  # a-a, a-t, t-t blocks
    g: dict[tuple[int, int], NDArray[np.float64]] = {}
    for a_i in range(3):
        for b_i in range(a_i + 1):
            nn = n[:, a_i] * n[:, b_i]  # (m, T)
            blocks = [np.sum(w * nn, axis=0) for w in weights]
            g[(a_i, b_i)] = blocks[0]
            g[(3 + a_i, b_i)] = blocks[1]
            g[(3 + b_i, a_i)] = blocks[1]
            g[(3 + a_i, 3 + b_i)] = blocks[2]
    rhs = [np.sum(beta_g * n[:, c], axis=0) for c in range(3)]
    rhs += [np.sum(beta_1 * n[:, c], axis=0) for c in range(3)]
    # Cholesky G = L Lᵀ, column by column
    low: dict[tuple[int, int], NDArray[np.float64]] = {}
    inv_diag: list[NDArray[np.float64]] = []
    for j in range(6):
        acc = g[(j, j)].copy()
        for q in range(j):
            acc -= low[(j, q)] ** 2
        with np.errstate(invalid="ignore", divide="ignore"):
            inv_diag.append(1.0 / np.sqrt(acc))
        for i in range(j + 1, 6):
            acc = g[(i, j)].copy()
            for q in range(j):
                acc -= low[(i, q)] * low[(j, q)]
            low[(i, j)] = acc * inv_diag[j]
    # forward (L y = B) and back (Lᵀ h = y) substitution
    y: list[NDArray[np.float64]] = []
    for i in range(6):
        acc = rhs[i].copy()
        for q in range(i):
            acc -= low[(i, q)] * y[q]
        y.append(acc * inv_diag[i])
    h = np.empty((6, n.shape[2]))
    for i in range(5, -1, -1):
        acc = y[i].copy()
        for q in range(i + 1, 6):
            acc -= low[(q, i)] * h[q]
        h[i] = acc * inv_diag[i]
    h[3:] -= plan.gamma_ref * h[:3]  # t = t_mid − γ_ref a
    return h


#: Trials per block of the chunk arithmetic: the deviates of a whole chunk are drawn first, then
#: the arithmetic runs block by block on arrays of 8192 trials (64 kB float64 each) rather than
#: on 16 384 at once.  Changes no value.  Measured (chunks of 16 384, best of 3, load 4.2):
#: 2.21·10⁶ trials/s at 8192 against 1.99·10⁶ at 4096, 1.77·10⁶ at 2048 (Python overhead of
#: the ~250 array operations per block) and 2.19·10⁶ unblocked; 4096 was best while the
#: ziggurat draws took two thirds of the time.
_BLOCK = 8192


#: 2π in single precision (the Box–Muller angle).
_TWO_PI32 = np.float32(2.0 * math.pi)


def _fill_standard_normal(
    rng: np.random.Generator, out: NDArray[np.float32], ws: _Workspace | None = None
) -> NDArray[np.float32]:
    """Fill the float32 array ``out`` with independent standard normal deviates (Box–Muller).

    JCGM 101:2008, Annex C.4: with U₁, U₂ independent and uniform on (0, 1],
    R = √(−2 ln U₁) and Θ = 2π U₂ give two independent standard normals R cos Θ and R sin Θ.
    The radius is taken in double precision (U₁ = 1 − ``rng.random()``, 53-bit, so the tails
    reach 8.5 standard deviations and the small radii are not quantized); the angle in single
    precision (a 2⁻²⁴ grid of the circle).  The first half of ``out`` gets the cosines, the
    second half the sines.  Vectorized, this draws a normal in about 40 % of the time of
    numpy's ziggurat ``standard_normal(dtype=np.float32)`` (3.8 against 9.2 ns on the
    reference machine); the values are a different stream of the same distribution.

    Examples
    --------
    >>> x = _fill_standard_normal(np.random.default_rng(1), np.empty(200_000, np.float32))
    >>> bool(abs(x.mean()) < 0.01 and abs(x.std() - 1.0) < 0.01)
    True
    """
    ws = ws or _Workspace()
    flat = out.reshape(-1)
    total = flat.shape[0]
    half = (total + 1) // 2
    if half == 0:
        return out
    radius = ws.get("bm_radius", (half,))
    rng.random(out=radius)
    np.subtract(1.0, radius, out=radius)  # (0, 1]: no log(0)
    np.log(radius, out=radius)
    radius *= -2.0
    np.sqrt(radius, out=radius)
    radius32 = ws.get("bm_radius32", (half,), np.float32)
    radius32[...] = radius
    angle = ws.get("bm_angle", (half,), np.float32)
    rng.random(dtype=np.float32, out=angle)
    angle *= _TWO_PI32
    rest = total - half
    np.cos(angle, out=flat[:half])
    flat[:half] *= radius32
    np.sin(angle[:rest], out=flat[half:])
    flat[half:] *= radius32[:rest]
    return out


def _reduced_draws(
    plan: MonteCarloPlan, size: int, rng: np.random.Generator, ws: _Workspace
) -> dict[str, Any]:
    """Every deviate of one chunk, in the fixed draw order.

    All standard normals of the chunk in one Box–Muller call (:func:`_fill_standard_normal`),
    split in order into the plane deviates, the γ noise in span(Q), the quill noise in span(Q)
    and the ε⊥·u⊥ normals; then the |ε⊥|² (χ²) deviates and the Type B deviates (only when
    present): a seed gives the same trials however the arithmetic runs.
    """
    m, r = plan.basis_mask.shape
    q = plan.artifact_sqrt.shape[2]
    sg, sq = plan.sigma_gamma, plan.sigma_quill_total
    has_dof = plan.chi2_dof > 0
    all_dof = bool(np.all(has_dof))
    full = bool(np.all(plan.basis_mask == 1.0))  # every facet spans r: no padding to zero
    mask = plan.basis_mask[:, None, :].astype(np.float32)
    out: dict[str, Any] = {"eta": None, "alpha": None, "chi2": None, "bq": None, "z": None}
    n_z = int(has_dof.sum()) if (sg > 0 and sq > 0) else 0
    shapes = {
        "eta": (m, size, q) if q > 0 else None,
        "alpha": (m, size, r) if sg > 0 else None,
        "bq": (m, size, r) if sq > 0 else None,
        "z": (n_z, size) if n_z > 0 else None,
    }
    total = sum(math.prod(shape) for shape in shapes.values() if shape is not None)
    normals = ws.get("normals", (total,), np.float32)
    _fill_standard_normal(rng, normals, ws)
    start = 0
    for name, shape in shapes.items():
        if shape is not None:
            count = math.prod(shape)
            out[name] = normals[start : start + count].reshape(shape)
            start += count
    if sg > 0:
        alpha = out["alpha"]
        if not full:
            alpha *= mask
        chi2 = out["chi2"] = ws.get("chi2", (m, size), np.float32)
        if all_dof:
            rng.standard_gamma(
                (plan.chi2_dof / 2.0).astype(np.float32)[:, None], dtype=np.float32, out=chi2
            )
            chi2 *= 2.0
        else:
            chi2[...] = 0.0
            if np.any(has_dof):
                dof = (plan.chi2_dof[has_dof] / 2.0).astype(np.float32)
                chi2[has_dof] = 2.0 * rng.standard_gamma(
                    dof[:, None], size=(dof.size, size), dtype=np.float32
                )
    if sq > 0 and not full:
        out["bq"] *= mask
    out["scale"], out["expansion"] = _draw_type_b(plan, size, rng)
    return out


def _reduced_block(
    plan: MonteCarloPlan, draws: dict[str, Any], sl: slice, ws: _Workspace
) -> tuple[NDArray[np.float64], ...]:
    """Planes and per-facet sums of the trials ``sl`` of a chunk: n (m,3,T), s1, s2, β_g, β_1."""
    m, r = plan.basis_mask.shape
    size = sl.stop - sl.start
    sg, sq = plan.sigma_gamma, plan.sigma_quill_total
    has_dof = plan.chi2_dof > 0
    all_dof = bool(np.all(has_dof))
    ones = np.ones((m, 1, r), dtype=np.float32)

    def part(name: str, axis: int = 1) -> Any:
        arr = draws[name]
        if arr is None:
            return None
        index = [slice(None)] * arr.ndim
        index[axis] = sl
        return arr[tuple(index)]

    n, d = _planes(plan, part("eta"), size, ws)
    alpha, chi2, bq, z = part("alpha"), part("chi2"), part("bq"), part("z")
    scale = part("scale")
    expansion = part("expansion", axis=0)
    # --- sums over each facet's readings
    functionals = plan.functionals  # (m, 5, r): rows 1ᵀQ, γ̃ᵀQ, PᵀQ (x, y, z)
    tmp32 = ws.get("tmp32", (m, size), np.float32)
    tmp = ws.get("tmp64", (m, size))
    s1 = ws.get("s1", (m, size))
    s2 = ws.get("s2", (m, size))
    if alpha is not None and chi2 is not None:
        lin = ws.get("lin", (m, 5, size), np.float32)
        _small_matmul(functionals, alpha.transpose(0, 2, 1), lin)
        np.multiply(lin[:, 0], sg, out=s1)
        s1 += plan.sum_g[:, None]  # Σ γ̃ (m, T)
        sq_r = ws.get("sq_r", (m, size, r), np.float32)
        np.multiply(alpha, alpha, out=sq_r)
        _small_matmul(ones, sq_r.transpose(0, 2, 1), tmp32[:, None, :])
        tmp32 += chi2  # εᵀε
        np.multiply(lin[:, 1], 2.0 * sg, out=s2)
        s2 += plan.sum_g2[:, None]
        np.multiply(tmp32, sg**2, out=tmp)
        s2 += tmp  # Σ γ̃²
        sgp = ws.get("sgp", (m, 3, size))
        np.multiply(lin[:, 2:], sg, out=sgp)
        sgp += plan.sum_gp[:, :, None]  # Σ γ̃ P (m, 3, T)
    else:
        s1[...] = plan.sum_g[:, None]
        s2[...] = plan.sum_g2[:, None]
        sgp = np.broadcast_to(plan.sum_gp[:, :, None], (m, 3, size))
    sp: NDArray[np.float64] = np.broadcast_to(plan.sum_p[:, :, None], (m, 3, size))
    if scale is not None:  # quill coordinates read (1 + e_c) times too long
        sp = sp * (1.0 + scale[None])
        sgp = sgp * (1.0 + scale[None])
    if scale is not None or expansion is not None:
        n, d = _apply_type_b_planes(plan, n, d, scale, expansion)
    # b_i = d_j − n_j·P_i − σ_q u_i; Σb and Σγ̃b per facet
    beta_1 = ws.get("beta_1", (m, size))
    beta_g = ws.get("beta_g", (m, size))
    np.multiply(d, plan.count[:, None], out=beta_1)
    np.multiply(d, s1, out=beta_g)
    for c in range(3):
        np.multiply(n[:, c], sp[:, c], out=tmp)
        beta_1 -= tmp
        np.multiply(n[:, c], sgp[:, c], out=tmp)
        beta_g -= tmp
    if bq is not None:
        ulin = ws.get("ulin", (m, 2, size), np.float32)
        _small_matmul(functionals[:, :2, :], bq.transpose(0, 2, 1), ulin)
        np.multiply(ulin[:, 0], sq, out=tmp)
        beta_1 -= tmp
        if alpha is not None and chi2 is not None:
            cross = ws.get("cross", (m, size), np.float32)
            sq_r = ws.get("sq_r", (m, size, r), np.float32)
            np.multiply(alpha, bq, out=sq_r)
            _small_matmul(ones, sq_r.transpose(0, 2, 1), cross[:, None, :])
            if z is not None:
                if all_dof:
                    np.sqrt(chi2, out=tmp32)
                    tmp32 *= z
                    cross += tmp32  # ε⊥·u⊥
                else:
                    cross[has_dof] += np.sqrt(chi2[has_dof]) * z
            cross *= sg
            cross += ulin[:, 1]
            np.multiply(cross, sq, out=tmp)
        else:
            np.multiply(ulin[:, 1], sq, out=tmp)
        beta_g -= tmp
    return n, s1, s2, beta_g, beta_1


def simulate_trials(
    plan: MonteCarloPlan, chunk_size: int, seed_sequence: np.random.SeedSequence
) -> NDArray[np.float64]:
    """Run ``chunk_size`` Monte Carlo trials; return their h = [a; t], shape (chunk_size, 6).

    The unit of parallel work: a pure function of the plan, the size and the seed sequence.
    Deviates are drawn in single precision (they scale perturbations of a few µm, so their
    rounding is far below 10⁻⁹ mm); everything they are added to stays in double precision.
    A plan without Type B inputs draws exactly the deviates it drew before they existed.

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> m = make_measurements([1, 1, 2, 2, 3, 3], np.zeros((6, 3)), [0, 1, 0, 1, 0, 1])
    >>> plan = plan_monte_carlo(m, art, sigma_gamma=0.0, sigma_quill=0.0)
    >>> simulate_trials(plan, 2, np.random.SeedSequence(1)).round(12) + 0.0
    array([[0., 0., 0., 1., 1., 1.],
           [0., 0., 0., 1., 1., 1.]])
    """
    return np.array(_simulate_rows(plan, int(chunk_size), seed_sequence).T)


def _simulate_rows(
    plan: MonteCarloPlan, size: int, seed_sequence: np.random.SeedSequence
) -> NDArray[np.float64]:
    """The trials of one chunk as rows h_i, shape (6, T) (a per-thread work array)."""
    rng = np.random.default_rng(seed_sequence)
    if plan.method == "direct":
        return np.ascontiguousarray(_simulate_direct(plan, size, rng).T)
    ws = _workspace()
    draws = _reduced_draws(plan, size, rng, ws)
    h = ws.get("h_chunk", (6, size))
    for start in range(0, size, _BLOCK):
        sl = slice(start, min(start + _BLOCK, size))
        n, s1, s2, beta_g, beta_1 = _reduced_block(plan, draws, sl, ws)
        if plan.normal.shape[0] == 3:
            h[:, sl] = _solve_three(plan, n, s1, s2, beta_g, beta_1, ws)
        else:
            h[:, sl] = _solve_batched(plan, n, s1, s2, beta_g, beta_1)
    return h


@dataclass(frozen=True, slots=True)
class _Chunk:
    """One chunk's trials (float32 deviations, rows (6, T)) and their float64 moments."""

    deviations: NDArray[np.float32]
    moments: NDArray[np.float64]  # [Σx (6), Σxxᵀ (36), Σδ|a|, Σδ|a|²]


def _moments(
    x: NDArray[np.float64], reference: NDArray[np.float64], ws: _Workspace | None = None
) -> NDArray[np.float64]:
    """Σx, Σxxᵀ and the sums of δ|a| = |a| − |a₀| and its square, of deviation rows x (6, T)."""
    ws = ws or _Workspace()
    size = x.shape[1]
    a = ws.get("m_a", (3, size))
    np.add(x[:3], reference[:3, None], out=a)
    a *= a
    ds = ws.get("m_ds", (size,))
    np.add(a[0], a[1], out=ds)
    ds += a[2]
    np.sqrt(ds, out=ds)
    ds -= float(np.linalg.norm(reference[:3]))
    xxt = np.zeros((6, 6))
    step = _BLAS_SERIAL // 36 - 1  # keep each product on the calling thread
    for start in range(0, size, step):
        part = x[:, start : start + step]
        xxt += part @ part.T
    sum_ds = float(ds.sum())
    ds *= ds  # Σδ|a|² by numpy's own sum, not a BLAS dot (OpenBLAS threads dots of > 10⁴ terms)
    return np.concatenate([x.sum(axis=1), xxt.ravel(), [sum_ds, float(ds.sum())]])


def _simulate_deviations(
    plan: MonteCarloPlan, chunk_size: int, seed_sequence: np.random.SeedSequence
) -> _Chunk:
    """One chunk kept as float32 deviations from the estimate (24 bytes a trial), with the
    chunk's moments taken in double precision where the chunk is computed (so that the
    summary's serial part is only the quantiles)."""
    rows = _simulate_rows(plan, int(chunk_size), seed_sequence)
    rows -= plan.reference[:, None]
    return _Chunk(rows.astype(np.float32), _moments(rows, plan.reference, _workspace()))


def _simulate_direct(
    plan: MonteCarloPlan, size: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Perturb every reading and quill coordinate; batched normal equations of Eq. (5)."""
    n_mt, d_mt = _draw_planes(plan, size, rng)  # (m, 3, T), (m, T)
    npts = plan.gamma.shape[0]
    eps = rng.standard_normal((size, npts))
    dq = rng.standard_normal((size, npts, 3))
    scale, expansion = _draw_type_b(plan, size, rng)
    n_mt, d_mt = _apply_type_b_planes(plan, n_mt, d_mt, scale, expansion)
    n = np.transpose(n_mt, (2, 0, 1))  # (T, m, 3)
    d = d_mt.T
    g = plan.gamma + plan.sigma_gamma * eps  # (T, n)
    p = plan.quill + plan.sigma_quill * dq  # (T, n, 3)
    if plan.point_half_width > 0:
        p = p + draw_bounded(
            rng,
            (size, npts, 3),
            half_width=plan.point_half_width,
            distribution=plan.point_distribution,
            coverage_factor=plan.point_coverage,
        )
    if scale is not None:
        p = p * (1.0 + scale.T[:, None, :])
    ni = n[:, plan.rows]  # (T, n, 3)
    b = d[:, plan.rows] - np.einsum("tia,tia->ti", ni, p)
    A = np.concatenate([g[:, :, None] * ni, ni], axis=2)  # (T, n, 6)
    G = np.einsum("tia,tib->tab", A, A)
    B = np.einsum("tia,ti->ta", A, b)
    h = np.linalg.solve(G, B[:, :, None])[:, :, 0]
    h[:, 3:] -= plan.gamma_ref * h[:, :3]
    return h


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloResult(Result):
    """Summary of the Monte Carlo distribution of h = [a; t] (GUM S1, Sec. 7).

    Attributes
    ----------
    trials : int
        Number of trials M.
    level : float
        Coverage probability of the interval.
    mean, stderr : ndarray, shape (6,)
        Mean and standard deviation of h over the trials (order ax ay az tx ty tz).
    covariance : ndarray, shape (6, 6)
    interval_low, interval_high : ndarray, shape (6,)
        Probabilistically symmetric coverage interval (2.5 % and 97.5 % quantiles for 95 %).
    scale_mean, scale_stderr : float
        Mean and standard deviation of |a|.
    deviates_per_trial : int
        Random numbers drawn per trial.
    reference : ndarray, shape (6,)
        The estimate the trials are kept relative to.
    deviations : ndarray of float32, shape (6, trials)
        h − ``reference`` of every trial, one row per parameter (not in ``to_dict()``; 24
        bytes per trial).
    samples : ndarray, shape (trials, 6)
        ``reference + deviations`` in double precision (a property: computed when asked).
    """

    _exclude_from_dict = ("deviations",)

    trials: int
    method: str
    level: float
    mean: NDArray[np.float64]
    stderr: NDArray[np.float64]
    covariance: NDArray[np.float64]
    interval_low: NDArray[np.float64]
    interval_high: NDArray[np.float64]
    scale_mean: float
    scale_stderr: float
    deviates_per_trial: int
    seed: int | None
    reference: NDArray[np.float64]
    deviations: NDArray[np.float32]

    _units = _UNITS

    @property
    def samples(self) -> NDArray[np.float64]:
        """Every trial's h = [a; t] (trials, 6), in double precision."""
        return self.reference + self.deviations.T.astype(np.float64)

    @property
    def coverage(self) -> float:
        """The coverage probability (older name of ``level``)."""
        return self.level

    def _extra_dict(self) -> dict[str, Any]:
        # "coverage" is the JSON key this result had before ``level`` (kept for readers of it)
        return {"parameters": list(PARAMETERS), "coverage": self.level}


#: Trials per block when the summary streams over the kept deviations (bounds its memory).
_SUMMARY_BLOCK = 1 << 18


def _order_statistics(
    values: NDArray[np.float32], ranks: NDArray[np.intp], prob: float
) -> NDArray[np.float64]:
    """The ``ranks``-th smallest values (0-based), found in the tail that holds them.

    A strided subsample gives a threshold safely beyond the ``prob`` quantile; one comparison
    pass selects the tail (a few per cent of the values), which is partially sorted alone.
    If the tail turns out too small for the ranks (it cannot, bar a pathological sample), the
    whole array is partitioned: the result is exact either way.
    """
    n = values.shape[0]
    step = max(n // 8192, 1)
    sample = np.sort(values[::step])
    ns = sample.shape[0]
    margin = 6.0 * math.sqrt(prob * (1.0 - prob) / ns) + 2.0 / ns
    if prob < 0.5 and n > 65_536:
        tau = sample[min(int((prob + margin) * ns), ns - 1)]
        tail = values[values <= tau]
        if tail.shape[0] > int(ranks.max()):
            return np.partition(tail, ranks)[ranks].astype(float)
    elif prob >= 0.5 and n > 65_536:
        tau = sample[max(int((prob - margin) * ns), 0)]
        tail = values[values >= tau]
        offset = n - tail.shape[0]
        if offset <= int(ranks.min()):
            return np.partition(tail, ranks - offset)[ranks - offset].astype(float)
    return np.partition(values, ranks)[ranks].astype(float)


def _quantiles(values: NDArray[np.float32], probs: list[float]) -> NDArray[np.float64]:
    """numpy's default ("linear") quantiles of a 1-D array, exact, in about one pass each."""
    n = values.shape[0]
    out = np.empty(len(probs))
    for i, p in enumerate(probs):
        pos = p * (n - 1)
        lo = int(math.floor(pos))
        hi = min(lo + 1, n - 1)
        v = _order_statistics(values, np.array([lo, hi], dtype=np.intp), p)
        frac = pos - lo
        out[i] = v[0] * (1.0 - frac) + v[1] * frac
    return out


class _TailCollector:
    """The two tails of each of the six rows, gathered chunk by chunk as the chunks arrive.

    The first chunk of at least :data:`_PILOT_MIN` trials sets, per row, a threshold safely
    beyond each quantile of ``probs`` (the margin of :func:`_order_statistics`); every chunk
    then gives up the values at or beyond it (a few per cent).  On a cluster this runs while
    the workers compute the next chunks, instead of two passes over every kept trial at the
    end.  :meth:`quantiles` is exact: it uses a tail only when the tail holds the ranks asked
    for (all values beyond the threshold, hence all below the order statistic, are in it) and
    returns None otherwise, and the caller then takes :func:`_quantiles` of the whole rows.
    """

    def __init__(self, n_trials: int, chunk_size: int, probs: list[float]) -> None:
        self.n = n_trials
        self.probs = probs
        self.low: NDArray[np.float32] | None = None  # thresholds (6, len(probs))
        self.parts: list[list[list[NDArray[np.float32]]]] = [[[] for _ in probs] for _ in range(6)]
        # chunks seen before the thresholds: only the last, short one can be
        self.pending: list[NDArray[np.float32]] = []
        self.usable = n_trials > 65_536 and chunk_size >= _PILOT_MIN

    def add(self, chunk: NDArray[np.float32]) -> None:
        if not self.usable:
            return
        if self.low is None:
            if chunk.shape[1] < _PILOT_MIN:
                self.pending.append(chunk.copy())
                return
            self._thresholds(chunk)
            pending, self.pending = self.pending, []
            for early in pending:
                self._take(early)
        self._take(chunk)

    def _thresholds(self, pilot: NDArray[np.float32]) -> None:
        ns = pilot.shape[1]
        ordered = np.sort(pilot, axis=1)
        tau = np.empty((6, len(self.probs)), dtype=np.float32)
        for k, prob in enumerate(self.probs):
            margin = 6.0 * math.sqrt(prob * (1.0 - prob) / ns) + 2.0 / ns
            if prob < 0.5:
                tau[:, k] = ordered[:, min(int((prob + margin) * ns), ns - 1)]
            else:
                tau[:, k] = ordered[:, max(int((prob - margin) * ns), 0)]
        self.low = tau

    def _take(self, chunk: NDArray[np.float32]) -> None:
        assert self.low is not None
        for k, prob in enumerate(self.probs):
            if prob < 0.5:
                mask = chunk <= self.low[:, k : k + 1]
            else:
                mask = chunk >= self.low[:, k : k + 1]
            for i in range(6):
                self.parts[i][k].append(chunk[i][mask[i]])

    def quantiles(self) -> NDArray[np.float64] | None:
        """(6, len(probs)) quantiles as :func:`_quantiles` gives them, or None (use it)."""
        if not self.usable or self.low is None or self.pending:
            return None
        n = self.n
        out = np.empty((6, len(self.probs)))
        for k, prob in enumerate(self.probs):
            pos = prob * (n - 1)
            lo = int(math.floor(pos))
            ranks = np.array([lo, min(lo + 1, n - 1)], dtype=np.intp)
            frac = pos - lo
            for i in range(6):
                tail = np.concatenate(self.parts[i][k])
                if prob < 0.5:
                    if tail.shape[0] <= int(ranks.max()):
                        return None
                    v = np.partition(tail, ranks)[ranks].astype(float)
                else:
                    offset = n - tail.shape[0]
                    if offset > int(ranks.min()):
                        return None
                    v = np.partition(tail, ranks - offset)[ranks - offset].astype(float)
                out[i, k] = v[0] * (1.0 - frac) + v[1] * frac
        return out


#: Smallest chunk that sets the tail thresholds of :class:`_TailCollector`.
_PILOT_MIN = 4096


def _summarize_deviations(
    deviations: NDArray[np.float32],
    reference: NDArray[np.float64],
    *,
    method: str,
    level: float,
    deviates_per_trial: int,
    seed: int | None,
    moments: NDArray[np.float64] | None = None,
    quantiles: NDArray[np.float64] | None = None,
) -> MonteCarloResult:
    """Mean, covariance, quantiles and |a| of the trials (rows (6, M)).

    ``moments`` are the summed chunk moments (:func:`_moments`); without them they are taken
    here, streaming over blocks of the float32 deviations in double precision.  ``quantiles``
    (6, 2), if given, are the interval's ends from the tails (:class:`_TailCollector`).
    """
    n_trials = int(deviations.shape[1])
    if moments is None:
        moments = np.zeros(44)
        for start in range(0, n_trials, _SUMMARY_BLOCK):
            x = deviations[:, start : start + _SUMMARY_BLOCK].astype(np.float64)
            moments += _moments(x, reference)
    s1, s2 = moments[:6], moments[6:42].reshape(6, 6)
    ds1, ds2 = float(moments[42]), float(moments[43])
    scale0 = float(np.linalg.norm(reference[:3]))
    mu = s1 / n_trials
    cov = (s2 - n_trials * np.outer(mu, mu)) / (n_trials - 1)
    cov = 0.5 * (cov + cov.T)
    probs = [0.5 - level / 2, 0.5 + level / 2]
    if quantiles is not None:
        quant = quantiles
    else:
        quant = np.array([_quantiles(deviations[i], probs) for i in range(6)])
    scale_mu = ds1 / n_trials
    scale_var = (ds2 - n_trials * scale_mu**2) / (n_trials - 1)
    return MonteCarloResult(
        trials=n_trials,
        method=method,
        level=float(level),
        mean=reference + mu,
        stderr=np.sqrt(np.clip(np.diag(cov), 0.0, None)),
        covariance=cov,
        interval_low=reference + quant[:, 0],
        interval_high=reference + quant[:, 1],
        scale_mean=scale0 + scale_mu,
        scale_stderr=float(np.sqrt(max(scale_var, 0.0))),
        deviates_per_trial=int(deviates_per_trial),
        seed=seed,
        reference=np.asarray(reference, dtype=float),
        deviations=deviations,
    )


def summarize_trials(
    samples: ArrayLike,
    *,
    method: str = "reduced",
    level: float = 0.95,
    deviates_per_trial: int = 0,
    rng: np.random.Generator | int | None = None,
    reference: ArrayLike | None = None,
    seed: int | None = None,
) -> MonteCarloResult:
    """Summarize trial results (rows h = [a; t]) into a :class:`MonteCarloResult`.

    The trials are kept as float32 deviations from ``reference`` (default their mean), which
    is exact to 10⁻⁷ of their spread.

    Parameters
    ----------
    samples : array_like, shape (trials, 6)
        Every trial's h = [a; t] [1], [mm].
    method : str
        The calibration method the trials used (recorded).
    level : float
        Coverage probability of the reported interval, in (0, 1).
    deviates_per_trial : int
        Random numbers drawn per trial (recorded).
    rng : numpy.random.Generator, int or None
        The randomness the trials came from: an integer seed is recorded as ``seed`` (a
        Generator or None records none).
    reference : array_like, shape (6,), optional
        The estimate the trials are kept relative to (default their mean).
    seed : int, optional
        Deprecated name of ``rng`` (a DeprecationWarning).

    Examples
    --------
    >>> x = np.tile(np.arange(1001.0)[:, None], (1, 6))
    >>> summarize_trials(x, level=0.9).interval_low
    array([50., 50., 50., 50., 50., 50.])
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 2 or x.shape[1] != 6 or x.shape[0] < 2:
        raise InputError(
            f"samples must be a (trials ≥ 2, 6) array of h = [a; t]; got shape {x.shape}"
        )
    if not 0.0 < float(level) < 1.0:
        raise InputError(f"level must be between 0 and 1; got {level!r}")
    rng = renamed_keyword("summarize_trials", "seed", seed, "rng", rng)
    as_rng(rng)  # a bad type is an InputError here too
    ref = x.mean(axis=0) if reference is None else np.asarray(reference, dtype=float)
    return _summarize_deviations(
        (x - ref).T.astype(np.float32),
        ref,
        method=method,
        level=level,
        deviates_per_trial=deviates_per_trial,
        seed=int(rng) if isinstance(rng, int | np.integer) else None,
    )


def _check_trials(trials: object, *, allow_zero: bool = False) -> int:
    try:
        count = int(trials)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise InputError(f"trials must be a whole number; got {trials!r}") from None
    if count != trials:
        raise InputError(f"trials must be a whole number; got {trials!r}")
    low = 0 if allow_zero else 2
    if count < low or (allow_zero and count == 1):
        need = "0 (no Monte Carlo) or at least 2" if allow_zero else "at least 2"
        raise InputError(f"trials must be {need}; got {trials!r}")
    if count > MAX_TRIALS:
        gib = count * _BYTES_PER_TRIAL / 2**30
        raise InputError(
            f"trials={count} is above the bound of {MAX_TRIALS} (the trials are kept, 24 bytes "
            f"each: {gib:.1f} GiB at this size); use at most {MAX_TRIALS} "
            "trials (GUM S1 asks for about 10⁶ for a 95 % interval)"
        )
    return count


def _check_chunk(chunk_size: object) -> int:
    try:
        size = int(chunk_size)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise InputError(f"chunk_size must be a whole number; got {chunk_size!r}") from None
    if size < 1 or size > MAX_CHUNK_SIZE:
        raise InputError(
            f"chunk_size must be between 1 and {MAX_CHUNK_SIZE} trials (a chunk's work arrays "
            f"take about 1 kB per trial); got {chunk_size!r}"
        )
    return size


def _root_seed(
    rng: np.random.Generator | int | None,
) -> tuple[np.random.SeedSequence | int | None, int | None]:
    """The seed for :func:`honed.parallel.map_chunks` (and the integer to report, if any)."""
    if rng is None or isinstance(rng, int | np.integer):
        return (None if rng is None else int(rng)), (None if rng is None else int(rng))
    gen = as_rng(rng)  # raises InputError for anything else
    return np.random.SeedSequence(gen.integers(0, 2**63, size=4).tolist()), None


def run_monte_carlo(
    plan: MonteCarloPlan,
    *,
    trials: int = 100_000,
    rng: np.random.Generator | int | None = None,
    chunk_size: int = 16_384,
    level: float = 0.95,
    scheduler: Any = None,
    progress: Callable[[int], None] | None = None,
    seed: int | None = None,
    coverage: float | None = None,
) -> MonteCarloResult:
    """Run the Monte Carlo of ``plan`` in seeded chunks and summarize it.

    Chunk ``i`` of ``chunk_size`` trials is :func:`simulate_trials` driven by child ``i`` of
    ``SeedSequence(seed)`` (through :func:`honed.parallel.map_chunks`), so the result depends
    on the seed, ``trials`` and ``chunk_size`` only, not on where the chunks run.  The trials
    are kept as float32 deviations from the estimate (24 bytes each): 10⁷ trials stay well
    under 1 GiB.

    Parameters
    ----------
    plan : MonteCarloPlan
        From :func:`plan_monte_carlo`.
    trials : int
        Number of trials M (2 … :data:`MAX_TRIALS`).  GUM S1 suggests M ≥ 10⁴/(1 − p) for a
        coverage p.
    rng : numpy.random.Generator, int or None
        Randomness: an integer seed (reproducible), a Generator (a root seed is drawn from it)
        or None (fresh entropy).
    chunk_size : int
        Trials per chunk (1 … :data:`MAX_CHUNK_SIZE`; chunks of ~10⁴ stay in cache).
    level : float
        Coverage probability of the reported interval.
    scheduler : optional
        ``None`` (in process) or a :func:`honed.parallel.open_scheduler` spec.
    progress : callable, optional
        Called with the number of trials finished after each chunk (progress bars).
    seed, coverage
        Deprecated names of ``rng`` (an integer seed) and ``level`` (a DeprecationWarning).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    InputError
        ``trials`` or ``chunk_size`` out of bounds (checked before any work), a bad level.
    DegenerateError
        A trial's calibration system was singular.

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> m = make_measurements([1] * 4 + [2] * 4 + [3] * 4, np.zeros((12, 3)), [0, 1, 2, 3] * 3)
    >>> plan = plan_monte_carlo(m, art, sigma_gamma=0.001)
    >>> mc = run_monte_carlo(plan, trials=20_000, rng=1)
    >>> lin = propagate_uncertainty(m, art, sigma_gamma=0.001)
    >>> bool(np.allclose(mc.stderr, np.sqrt(np.diag(lin.covariance)), rtol=0.03))
    True
    """
    rng = renamed_keyword("run_monte_carlo", "seed", seed, "rng", rng)
    level = renamed_keyword("run_monte_carlo", "coverage", coverage, "level", level, default=0.95)
    n_trials = _check_trials(trials)
    size = _check_chunk(chunk_size)
    if not 0.0 < float(level) < 1.0:
        raise InputError(f"level must be a coverage probability between 0 and 1; got {level!r}")
    root, seed_int = _root_seed(rng)
    # Each chunk goes to its place in the kept trials as it arrives (while the workers of a
    # cluster compute the next ones): no list of chunks beside their concatenation.  The
    # moments are summed in chunk order at the end, so the sums do not depend on which chunk
    # finished first.
    deviations = np.empty((6, n_trials), dtype=np.float32)
    chunk_moments = np.zeros((math.ceil(n_trials / size), 44))
    tails = _TailCollector(n_trials, size, [0.5 - float(level) / 2, 0.5 + float(level) / 2])
    for index, part in iter_chunks(
        functools.partial(_simulate_deviations, plan),
        n_trials,
        block_size=size,
        seed=root,
        scheduler=scheduler,
        progress=progress,
    ):
        start = index * size
        deviations[:, start : start + part.deviations.shape[1]] = part.deviations
        chunk_moments[index] = part.moments
        tails.add(part.deviations)
    moments = np.sum(chunk_moments, axis=0)
    if not np.all(np.isfinite(moments)):  # a NaN or inf in any trial reaches the sums
        bad = ~np.all(np.isfinite(deviations), axis=0)
        raise DegenerateError(
            f"{int(bad.sum())} of {deviations.shape[1]} Monte Carlo trials gave a singular "
            "calibration system; at these input uncertainties the design is too close to "
            "degenerate (Sec. 6): use more facets, more distinct γ per facet or smaller sigmas"
        )
    return _summarize_deviations(
        deviations,
        plan.reference,
        method=plan.method,
        level=float(level),
        deviates_per_trial=plan.deviates_per_trial,
        seed=seed_int,
        moments=moments,
        quantiles=tails.quantiles(),
    )


# --------------------------------------------------------------------------------------------
# Both together
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class UncertaintyEvaluation(Result):
    """Linear propagation and Monte Carlo side by side.

    ``agreement`` is the largest |u_MC / u_linear − 1| over the six parameters.
    """

    t: NDArray[np.float64]
    a: NDArray[np.float64]
    sigma_gamma: float
    sigma_quill: float
    sigma_gamma_source: str
    linear: LinearUncertainty
    monte_carlo: MonteCarloResult | None
    agreement: float | None
    n_points: int
    warnings: tuple[str, ...] = ()

    def summary(self) -> str:
        """Plain-text table of the estimate and both uncertainties."""
        h = np.concatenate([self.a, self.t])
        u_lin = np.sqrt(np.diag(self.linear.covariance))
        lines = [
            f"inputs: sigma_gamma = {self.sigma_gamma * 1e3:.4g} um ({self.sigma_gamma_source}), "
            f"sigma_quill = {self.sigma_quill * 1e3:.4g} um, {self.n_points} readings",
            f"{'param':>5} {'estimate':>14} {'u linear':>11} {'u MC':>11} "
            f"{'95% low (MC)':>14} {'95% high (MC)':>14}",
        ]
        for i, name in enumerate(PARAMETERS):
            mc = self.monte_carlo
            u_mc = f"{mc.stderr[i]:11.4g}" if mc else f"{'-':>11}"
            lo = f"{mc.interval_low[i]:14.8g}" if mc else f"{'-':>14}"
            hi = f"{mc.interval_high[i]:14.8g}" if mc else f"{'-':>14}"
            lines.append(f"{name:>5} {h[i]:14.8g} {u_lin[i]:11.4g} {u_mc} {lo} {hi}")
        lines.append(
            f"scale |a| = {self.linear.scale:.8f} ± {self.linear.scale_stderr:.2g} (linear)"
        )
        if self.monte_carlo is not None:
            lines.append(
                f"Monte Carlo: {self.monte_carlo.trials} trials, "
                f"{self.monte_carlo.deviates_per_trial} random numbers per trial; "
                f"max |u_MC/u_lin - 1| = {self.agreement:.3g}"
            )
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    _units = {**_UNITS, "sigma_gamma": "mm", "sigma_quill": "mm"}

    def _extra_dict(self) -> dict[str, Any]:
        return {"parameters": list(PARAMETERS)}


def evaluate_uncertainty(
    measurements: Measurements,
    artifact: Artifact,
    *,
    sigma_gamma: float | None = None,
    sigma_quill: float = 0.0,
    artifact_covariance: ArrayLike | None = None,
    trials: int = 100_000,
    rng: np.random.Generator | int | None = None,
    chunk_size: int = 16_384,
    scheduler: Any = None,
    progress: Callable[[int], None] | None = None,
    seed: int | None = None,
) -> UncertaintyEvaluation:
    """Linear propagation and (``trials`` > 0) Monte Carlo of one calibration.

    With ``sigma_gamma=None`` the reading noise is estimated from the calibration residuals:
    s² = σ_γ² · mean((n·a)²) + σ_q² (Eq. 16), which attributes any form error of the facets to
    the probe (conservative).

    Parameters
    ----------
    measurements, artifact
        Calibration data.
    sigma_gamma : float, optional
        Reading standard uncertainty [mm]; estimated from the residuals when omitted.
    sigma_quill : float
        Quill standard uncertainty per axis [mm].
    artifact_covariance : array_like, shape (m, 4, 4), optional
        Covariance of [n, d] per facet (default ``artifact.covariance``, else none).
    trials : int
        Monte Carlo trials; 0 skips the Monte Carlo (bounded by :data:`MAX_TRIALS`, checked
        before any work).
    rng : numpy.random.Generator, int or None
        Monte Carlo randomness.
    chunk_size : int
        Trials per chunk.
    scheduler : optional
        Where the Monte Carlo chunks run (see :func:`honed.parallel.open_scheduler`).
    progress : callable, optional
        Progress callback (trials finished per chunk).
    seed : int, optional
        Deprecated name of ``rng`` (a DeprecationWarning).

    Returns
    -------
    UncertaintyEvaluation

    Examples
    --------
    >>> from honed.probe.model import make_artifact, make_measurements
    >>> art = make_artifact([1, 2, 3], np.eye(3), [1.0, 1.0, 1.0])
    >>> f, g = np.repeat([1, 2, 3], 4), np.tile([0.0, 1.0, 2.0, 3.0], 3)
    >>> a = -np.ones(3) / np.sqrt(3)  # the beam; t = 0
    >>> m = make_measurements(f, np.eye(3)[f - 1] - g[:, None] * a, g)  # Eq. (2) inverted
    >>> ev = evaluate_uncertainty(m, art, sigma_gamma=0.001, trials=20_000, rng=1)
    >>> np.round(ev.a, 6) + 0.0
    array([-0.57735, -0.57735, -0.57735])
    >>> bool(ev.agreement < 0.05)
    True
    """
    warnings: list[str] = []
    n_trials = _check_trials(trials, allow_zero=True)  # bounded before any work (issue 10)
    _check_chunk(chunk_size)
    rng = renamed_keyword("evaluate_uncertainty", "seed", seed, "rng", rng)
    h, r, _ = solve_calibration(measurements, artifact)
    sq = _check_nonnegative(sigma_quill, name="sigma_quill", unit="mm")
    if sigma_gamma is None:
        dof = measurements.n_points - 6
        if dof < 1:
            raise InputError(
                "cannot estimate sigma_gamma from the residuals with 6 or fewer readings; "
                "give sigma_gamma or measure more points"
            )
        s2 = float(r @ r) / dof
        rows = facet_rows(measurements, artifact)
        sens = float(np.mean((artifact.normal[rows] @ h[:3]) ** 2))
        sg = float(np.sqrt(max(s2 - sq**2, 0.0) / sens))
        source = "estimated from residuals"
    else:
        sg = _check_nonnegative(sigma_gamma, name="sigma_gamma", unit="mm")
        source = "given"
    linear = propagate_uncertainty(
        measurements,
        artifact,
        sigma_gamma=sg,
        sigma_quill=sq,
        artifact_covariance=artifact_covariance,
    )
    mc: MonteCarloResult | None = None
    agreement: float | None = None
    if n_trials > 0:
        plan = plan_monte_carlo(
            measurements,
            artifact,
            sigma_gamma=sg,
            sigma_quill=sq,
            artifact_covariance=artifact_covariance,
        )
        mc = run_monte_carlo(
            plan,
            trials=n_trials,
            rng=rng,
            chunk_size=chunk_size,
            scheduler=scheduler,
            progress=progress,
        )
        u_lin = np.sqrt(np.diag(linear.covariance))
        ok = u_lin > 0
        if np.any(ok):
            agreement = float(np.max(np.abs(mc.stderr[ok] / u_lin[ok] - 1.0)))
        if agreement is not None and agreement > 0.1:
            warnings.append(
                f"Monte Carlo and linear uncertainties differ by up to {agreement:.0%}; the "
                "calibration is non-linear at this noise level: report the Monte Carlo interval"
            )
    return UncertaintyEvaluation(
        t=h[3:],
        a=h[:3],
        sigma_gamma=sg,
        sigma_quill=sq,
        sigma_gamma_source=source,
        linear=linear,
        monte_carlo=mc,
        agreement=agreement,
        n_points=measurements.n_points,
        warnings=tuple(warnings),
    )

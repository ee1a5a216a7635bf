"""PLT probe calibration on a reference sphere of certified radius.

A CMM lab qualifies its probes on a certified reference sphere (centre c, radius R).  A PLT
reading γ taken at quill position P_q measures the point P = P_q + t + γ a (Eq. 2 of Smith &
Zheng), which must lie on the sphere:

    r_i = |P_q,i + t + γ_i a − c| − R = 0.

:func:`calibrate_probe_sphere` estimates t and a (its length |a| is the reading scale with
``method="linear"``; ``method="unit"`` enforces |a| = 1) by Gauss–Newton/Levenberg–Marquardt
on these orthogonal distances, with the least-squares or a robust loss, and reports the full
covariance: the readings' part plus the centre's and the radius' uncertainties.
:func:`localize_sphere` finds the centre from touch-probe points; :func:`check_sphere_solvability`
names the patterns of contact points and stand-offs that cannot determine the probe, and
:func:`plan_sphere_calibration` proposes a measurement plan and predicts its uncertainty.

Gauge freedom.  t and c enter only as t − c: moving the probe offset and the sphere by the same
vector leaves every residual unchanged.  The readings alone therefore never locate the
sphere; its centre must come from elsewhere (touch probing, the SPHERE file), and its
uncertainty Σ_c adds to that of t exactly (∂t̂/∂c = I).

Solvability (R certified).  Linearizing, δr_i = u_i · (δt + γ_i δa) with u_i = (P_i − c)/|P_i − c|
the contact direction.  A change (x, y) of (a, t) is invisible when γ_i u_i · x + u_i · y = 0
for every reading.  The patterns that allow such a change, each tested and named:

1. fewer readings than parameters;
2. one stand-off for all readings (γ_i = γ₀): (x, −γ₀ x) for any x;
3. all contact points at one point (the u_i parallel), or on one great circle with axis w:
   (0, w) and (w, 0);
4. the stand-off varied only at contact points on one great circle with axis w, the others all
   at γ₀: (w, −γ₀ w);
5. with the radius estimated too (``radius="fitted"``, δr_i gains −δR): contact points on one
   small circle with axis w at angle β: (0, w, cos β);
6. any other numerical rank deficiency, reported with its null vector.

Away from these patterns the design is solvable; how well is told by the predicted point
uncertainty, which drives the ill-conditioning warning as for the polyhedron.

References
----------
Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).  ISO 10360-5:2020 (probing
error on a reference sphere).  C. M. Shakarji, J. Res. NIST 103 (1998) 633–641 (orthogonal
distance sphere fit).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import as_array, check_choice, check_positive, warn
from honed.errors import DegenerateError, InputError
from honed.geometry import fit_sphere
from honed.probe.calibrate import (
    ROUNDING_RTOL,
    ProbeCalibration,
    _tangent_basis,
    check_tolerance,
    conditioning_message,
    point_uncertainty,
)
from honed.probe.localize import TouchPoints
from honed.probe.model import Measurements
from honed.probe.robust import (
    DEFAULT_OUTLIER_ALPHA,
    LOSSES,
    MFit,
    Outlier,
    check_alpha,
    covariance_of_fit,
    fit_m_estimator,
    lms_scale,
    outlier_message,
    outlier_records,
    residual_checks,
)

__all__ = [
    "RADIUS_MODES",
    "SPHERE_RANK_RTOL",
    "SphereArtifact",
    "SphereCalibration",
    "SphereLocalization",
    "SpherePlan",
    "calibrate_probe_sphere",
    "check_sphere_solvability",
    "localize_sphere",
    "make_sphere_artifact",
    "plan_sphere_calibration",
    "sphere_directions",
]

FloatArray = NDArray[np.float64]

#: ``radius=`` choices of :func:`calibrate_probe_sphere`.
RADIUS_MODES = ("certified", "fitted")

_METHODS = ("linear", "unit")
_T_REFERENCES = ("quill", "mid")
#: Relative singular value (of the contact directions, and of the column-equilibrated
#: Jacobian at the least-squares solution) at or below which a sphere design is singular.  The
#: problem is nonlinear: on exactly singular data the fit stops about √ε·R from the truth
#: along the singular direction (where the residuals change only at second order), leaving
#: relative singular values of 1e-7..1e-6; 1e-5 is above that, and a design that close to
#: singular amplifies the reading noise more than 10⁴ times.
SPHERE_RANK_RTOL = 1e-5
_RANK_RTOL = SPHERE_RANK_RTOL
_SPAN_RTOL = SPHERE_RANK_RTOL


@dataclass(frozen=True, slots=True, kw_only=True)
class SphereArtifact(Result):
    """A reference sphere in the CMM frame.

    Attributes
    ----------
    center : ndarray, shape (3,)
        Centre c [mm].
    radius : float
        Certified radius R [mm].
    center_covariance : ndarray, shape (3, 3)
        Covariance of c [mm²] (zero when the centre is taken as exact).
    radius_stderr : float
        Standard uncertainty of R [mm].
    center_radius_covariance : ndarray, shape (3,)
        Covariance of c with R [mm²]: nonzero when the centre was found by touch probing with
        the certified radius (:func:`localize_sphere`), so that an error of R moved it.
    """

    center: FloatArray
    radius: float
    center_covariance: FloatArray
    radius_stderr: float
    center_radius_covariance: FloatArray = field(default_factory=lambda: np.zeros(3))

    _units = {"center": "mm", "radius": "mm", "center_covariance": "mm^2", "radius_stderr": "mm"}

    @property
    def center_stderr(self) -> FloatArray:
        """Standard uncertainties of the centre coordinates [mm]."""
        return np.sqrt(np.clip(np.diag(self.center_covariance), 0.0, None))


def make_sphere_artifact(
    center: ArrayLike,
    radius: float,
    *,
    center_stderr: float | ArrayLike = 0.0,
    center_covariance: ArrayLike | None = None,
    radius_stderr: float = 0.0,
    center_radius_covariance: ArrayLike | None = None,
) -> SphereArtifact:
    """Validate a reference sphere and return a :class:`SphereArtifact`.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre in the CMM frame [mm].
    radius : float
        Certified radius [mm].
    center_stderr : float or array_like, shape (3,)
        Standard uncertainty of each centre coordinate [mm] (``u_center`` of the SPHERE file:
        one number for all three axes).  Ignored when ``center_covariance`` is given.
    center_covariance : array_like, shape (3, 3), optional
        Full covariance of the centre [mm²].
    radius_stderr : float
        Standard uncertainty of the radius [mm] (``u_radius``).
    center_radius_covariance : array_like, shape (3,), optional
        Covariance of the centre with the radius [mm²] (default 0: independent).

    Raises
    ------
    InputError
        A centre that is not three finite numbers, a radius that is not positive, negative
        uncertainties, a covariance that is not symmetric positive semi-definite.

    Examples
    --------
    >>> s = make_sphere_artifact([100.0, 50.0, -200.0], 12.5, center_stderr=0.0005)
    >>> s.center_stderr
    array([0.0005, 0.0005, 0.0005])
    """
    c = as_array(center, name="sphere centre", ndim=1)
    if c.shape != (3,):
        raise InputError(
            f"the sphere centre must have 3 coordinates cx, cy, cz [mm]; got {c.shape[0]}"
        )
    r = check_positive(radius, name="sphere radius", unit="mm")
    u_r = _nonnegative(radius_stderr, name="radius uncertainty u_radius")
    if center_covariance is not None:
        cov = as_array(center_covariance, name="centre covariance")
        if cov.shape != (3, 3):
            raise InputError(f"the centre covariance must be 3x3 [mm²]; got shape {cov.shape}")
        top = max(float(np.max(np.abs(cov))), 1e-300)
        if (
            not np.allclose(cov, cov.T, rtol=0.0, atol=1e-9 * top)
            or np.min(np.linalg.eigvalsh(0.5 * (cov + cov.T))) < -1e-9 * top
        ):
            raise InputError(
                "the centre covariance must be symmetric positive semi-definite; check its entries"
            )
        cov = 0.5 * (cov + cov.T)
    else:
        u = as_array(center_stderr, name="centre uncertainty u_center")
        if u.ndim == 0:
            u = np.full(3, float(u))
        if u.shape != (3,):
            raise InputError(
                f"the centre uncertainty must be one number or one per axis [mm]; got shape "
                f"{u.shape}"
            )
        if np.any(u < 0):
            raise InputError(f"the centre uncertainty u_center must be >= 0 mm; got {u.tolist()}")
        cov = np.diag(u**2)
    if center_radius_covariance is None:
        cross = np.zeros(3)
    else:
        cross = as_array(center_radius_covariance, name="centre-radius covariance", ndim=1)
        if cross.shape != (3,):
            raise InputError(
                f"the centre-radius covariance must have 3 entries [mm²]; got {cross.shape[0]}"
            )
    return SphereArtifact(
        center=c.copy(),
        radius=r,
        center_covariance=cov,
        radius_stderr=u_r,
        center_radius_covariance=cross.copy(),
    )


def _nonnegative(value: float, *, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number >= 0 [mm]; got {value!r}") from None
    if not np.isfinite(number) or number < 0:
        raise InputError(f"{name} must be a finite number >= 0 [mm]; got {value!r}")
    return number


# --- the sphere model ---------------------------------------------------------------------


def _offsets(measurements: Measurements, center: FloatArray, x: FloatArray) -> FloatArray:
    """D_i = P_q,i + t + γ_i a − c for the state x = [a, t, (R)]."""
    return measurements.quill - center + x[3:6] + measurements.gamma[:, None] * x[:3]


def _problem(
    measurements: Measurements,
    center: FloatArray,
    radius: float,
    *,
    method: str,
    fitted: bool,
) -> tuple[
    Callable[[FloatArray], tuple[FloatArray, FloatArray]],
    Callable[[FloatArray, FloatArray], FloatArray],
]:
    """Residuals |D_i| − R and their Jacobian in the local chart, and the retraction.

    State x = [a_x, a_y, a_z, t_x, t_y, t_z] (+ R when fitted).  Local coordinates: all of x
    for ``method="linear"``; two tangent coordinates of a on |a| = 1, then t (and R), for
    ``"unit"``.
    """
    g = measurements.gamma

    def fun(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        D = _offsets(measurements, center, x)
        dist = np.sqrt(np.einsum("ij,ij->i", D, D))
        u = D / np.where(dist > 0, dist, 1.0)[:, None]
        R = x[6] if fitted else radius
        cols = [g[:, None] * u, u]
        if method == "unit":
            cols[0] = cols[0] @ _tangent_basis(x[:3])
        if fitted:
            cols.append(-np.ones((g.shape[0], 1)))
        return dist - R, np.hstack(cols)

    def update(x: FloatArray, step: FloatArray) -> FloatArray:
        if method == "linear":
            return x + step
        a = x[:3] + _tangent_basis(x[:3]) @ step[:2]
        return np.concatenate([a / np.linalg.norm(a), x[3:] + step[2:]])

    return fun, update


def _linear_jacobian(
    measurements: Measurements, center: FloatArray, x: FloatArray, *, fitted: bool
) -> FloatArray:
    """Jacobian in (a, t[, R]) whatever the method (for κ and the null-space analysis)."""
    D = _offsets(measurements, center, x)
    u = D / np.linalg.norm(D, axis=1)[:, None]
    cols = [measurements.gamma[:, None] * u, u]
    if fitted:
        cols.append(-np.ones((u.shape[0], 1)))
    return np.hstack(cols)


def _algebraic_start(measurements: Measurements, center: FloatArray, radius: float) -> FloatArray:
    """Linear start from |D + t + γ a|² = R² with |a|² = 1 (exact for unit a, no noise).

    Unknowns t, a, |t|² and t·a: rows [2 D_i, 2 γ_i D_i, 1, 2 γ_i], right-hand side
    R² − |D_i|² − γ_i², D_i = P_q,i − c.
    """
    D = measurements.quill - center
    g = measurements.gamma
    M = np.hstack([2 * D, 2 * g[:, None] * D, np.ones((g.shape[0], 1)), 2 * g[:, None]])
    rhs = radius**2 - np.einsum("ij,ij->i", D, D) - g**2
    scale = np.linalg.norm(M, axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    sol = np.linalg.lstsq(M / scale, rhs, rcond=None)[0] / scale
    t, a = sol[:3], sol[3:6]
    norm = float(np.linalg.norm(a))
    if not np.isfinite(norm) or norm < 1e-6:
        a = np.array([0.0, 0.0, -1.0])
    else:
        a = a / norm
    return np.concatenate([a, t])


def _lmeds_inliers(
    measurements: Measurements,
    center: FloatArray,
    radius: float,
    *,
    floor: float,
    subsets: int = 500,
) -> NDArray[np.bool_]:
    """Readings accepted by a least-median-of-squares fit of the algebraic sphere.

    The linear form of :func:`_algebraic_start` (eight unknowns) is solved on ``subsets``
    random 8-reading subsets (seeded by the data size: the result is deterministic); the
    candidate with the smallest h-th squared geometric residual wins (h = 75 % of the readings,
    see :func:`_coverage_h`: a candidate fitting the readings taken at one stand-off -- which
    determine only t + γ a -- and a few others cannot win), and readings within 2.5
    robust standard deviations of it are accepted, provided they determine the probe about as
    well as all the readings do (relative singular value of their equilibrated Jacobian at
    least 1 % of the full set's; otherwise the next candidate is taken).  With 10 % gross errors a subset is clean with probability
    0.43, so 500 subsets miss a clean one with probability 1e-120.
    """
    n = measurements.n_points
    k = 8
    if n < k + 2:
        return np.ones(n, dtype=bool)
    D = measurements.quill - center
    g = measurements.gamma
    M = np.hstack([2 * D, 2 * g[:, None] * D, np.ones((n, 1)), 2 * g[:, None]])
    rhs = radius**2 - np.einsum("ij,ij->i", D, D) - g**2
    scale = np.linalg.norm(M, axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    Ms = M / scale
    rng = np.random.default_rng(n)
    picks = np.array([rng.choice(n, size=k, replace=False) for _ in range(subsets)])
    U, sv, Vt = np.linalg.svd(Ms[picks], full_matrices=False)  # (s, 8, 8) each
    good = sv[:, -1] > 1e-10 * sv[:, 0]
    if not np.any(good):
        return np.ones(n, dtype=bool)
    U, sv, Vt, picks = U[good], sv[good], Vt[good], picks[good]
    coef = np.einsum("sji,sj->si", U, rhs[picks]) / sv
    sol = np.einsum("sji,sj->si", Vt, coef) / scale  # (s, 8): t, a, |t|², t·a
    t, a = sol[:, :3], sol[:, 3:6]
    P = measurements.quill[None, :, :] + t[:, None, :] + g[None, :, None] * a[:, None, :]
    r = np.linalg.norm(P - center, axis=2) - radius  # geometric residuals (s, n)
    h = _coverage_h(n, k)
    q = np.partition(r * r, h - 1, axis=1)[:, h - 1]
    for best in np.argsort(q)[:25]:
        sigma = max(lms_scale(float(q[best]), n, h, k), floor)
        accepted = np.abs(r[best]) <= 2.5 * sigma
        if int(np.sum(accepted)) < k:
            continue
        # A candidate that fits the readings of one stand-off (which determine only t + γ a)
        # is degenerate: its accepted readings must determine the probe about as well as all.
        D_c = P[best] - center
        u = D_c / np.linalg.norm(D_c, axis=1)[:, None]
        J = np.hstack([g[:, None] * u, u])
        if _relative_conditioning(J[accepted]) >= 0.01 * _relative_conditioning(J):
            return np.asarray(accepted, dtype=bool)
    return np.ones(n, dtype=bool)


def _coverage_h(n: int, p: int) -> int:
    """The order statistic of the least-median start: 75 % of the readings.

    Rousseeuw's h = ⌊n/2⌋ + ⌊(p+1)/2⌋ assumes readings in general position; calibration designs
    are structured (half the sphere readings share a stand-off, which determines only t + γ a),
    and a degenerate candidate fitting such a half plus p/2 others exactly would win.  With
    75 % the start breaks down only beyond 25 % gross errors.
    """
    return min(n, max(n // 2 + (p + 1) // 2, int(np.ceil(0.75 * n))))


def _relative_conditioning(J: FloatArray) -> float:
    """Smallest over largest singular value of the column-equilibrated J."""
    norms = np.linalg.norm(J, axis=0)
    s = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


# --- solvability --------------------------------------------------------------------------


def _check_counts(measurements: Measurements, p: int) -> None:
    n = measurements.n_points
    if n < p:
        raise DegenerateError(
            f"{n} readings cannot determine the {p} probe parameters on a sphere; take at "
            f"least {p + 1} readings (two stand-offs at each of three or more contact points "
            "spread over the sphere)"
        )
    g = measurements.gamma
    if np.ptp(g) <= 8 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(g)))):
        raise DegenerateError(
            f"all readings are at the same stand-off (γ = {g[0]:.3f} mm), so only t + γ a is "
            "determined, not t and a separately; take readings at two or more stand-offs "
            "(the ends of the probe's range)"
        )
    # One contact point: the quill moves only along one line, in step with γ
    # (P_q = X − t − γ a), so the centred [P_q, γ] has rank 1.
    centred = np.column_stack([measurements.quill, g]) - np.mean(
        np.column_stack([measurements.quill, g]), axis=0
    )
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] <= 1e-8 * sv[0]:
        raise DegenerateError(
            "all readings hit the sphere at one point (the quill moved only along the beam), "
            "which determines neither t nor a; spread the contact points over the sphere "
            "(three or more directions, not on one great circle)"
        )


def _vec(v: FloatArray) -> str:
    k = int(np.argmax(np.abs(v)))
    v = -v if v[k] < 0 else v
    return "[" + ", ".join(f"{x:.3f}" for x in v) + "]"


def check_sphere_solvability(
    measurements: Measurements,
    sphere: SphereArtifact,
    *,
    t: ArrayLike,
    a: ArrayLike,
    method: str = "linear",
    radius: str = "certified",
    fitted_radius: float | None = None,
) -> None:
    """Raise :class:`~honed.errors.DegenerateError` if the readings cannot determine the probe.

    The Jacobian of the residuals depends on the contact directions, so the test is made at
    a probe estimate (t, a); :func:`calibrate_probe_sphere` makes it at its least-squares
    solution.  The patterns of the module docstring are checked in order: too few readings,
    one stand-off, contact points at one point or on one great circle (the contact directions
    u_i span fewer than three dimensions), the stand-off varied only on one great circle, and
    (``radius="fitted"``) contact points on one small circle; then any numerical rank
    deficiency of the column-equilibrated Jacobian (smallest/largest singular value ≤
    :data:`SPHERE_RANK_RTOL`).

    Parameters
    ----------
    measurements : Measurements
        The readings (facet ids are ignored).
    sphere : SphereArtifact
        The reference sphere.
    t, a : array_like, shape (3,)
        Probe estimate [mm], [1].
    method : {"linear", "unit"}
        Whether |a| is estimated (``"linear"``) or fixed to 1.
    radius : {"certified", "fitted"}
        Whether the radius is estimated from the readings too.
    fitted_radius : float, optional
        The radius estimate [mm] for ``radius="fitted"`` (default: the certified radius).

    Raises
    ------
    DegenerateError
        Naming the pattern and the fix.

    Examples
    --------
    >>> from honed.probe.model import make_measurements
    >>> s = make_sphere_artifact([0.0, 0.0, 0.0], 10.0)
    >>> u = np.array([[0, 0, 1.0], [0.5, 0, 0.866], [-0.5, 0, 0.866], [0.3, 0, 0.954]] * 2)
    >>> u /= np.linalg.norm(u, axis=1)[:, None]
    >>> gamma = np.repeat([-1.0, 1.0], 4)
    >>> quill = 10.0 * u - [0.0, 0.0, -50.0] - gamma[:, None] * [0.0, 0.0, -1.0]
    >>> m = make_measurements(np.zeros(8), quill, gamma)
    >>> check_sphere_solvability(m, s, t=[0, 0, -50.0], a=[0, 0, -1.0])
    Traceback (most recent call last):
    ...
    honed.errors.DegenerateError: the contact points lie on one great circle of the sphere...
    """
    check_choice(method, _METHODS, name="method")
    check_choice(radius, RADIUS_MODES, name="radius")
    fitted = radius == "fitted"
    p = (6 if method == "linear" else 5) + int(fitted)
    _check_counts(measurements, p)
    tv = as_array(t, name="t", ndim=1)
    av = as_array(a, name="a", ndim=1)
    R = sphere.radius if fitted_radius is None else float(fitted_radius)
    x = np.concatenate([av, tv, [R]])
    D = _offsets(measurements, sphere.center, x)
    u = D / np.linalg.norm(D, axis=1)[:, None]
    sv_u = np.linalg.svd(u, compute_uv=False)
    _, _, vt_u = np.linalg.svd(u)
    if sv_u[1] <= _SPAN_RTOL * sv_u[0]:
        raise DegenerateError(
            f"all readings hit the sphere at one point (direction {_vec(u[0])}), which "
            "determines neither t nor a; spread the contact points over the sphere (three or "
            "more directions, not on one great circle)"
        )
    if sv_u[2] <= _SPAN_RTOL * sv_u[0]:
        raise DegenerateError(
            f"the contact points lie on one great circle of the sphere (axis {_vec(vt_u[2])}), "
            "so t and a along that axis are not determined; add contact points off that circle"
        )
    J = _linear_jacobian(measurements, sphere.center, x, fitted=fitted)
    if method == "unit":
        E = _tangent_basis(av / np.linalg.norm(av))
        J_local = np.hstack([J[:, :3] @ E, J[:, 3:]])
        to_full = np.zeros((J.shape[1], J_local.shape[1]))
        to_full[:3, :2] = E
        to_full[3:, 2:] = np.eye(J.shape[1] - 3)
    else:
        J_local = J
        to_full = np.eye(J.shape[1])
    norms = np.linalg.norm(J_local, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    _, s, vt = np.linalg.svd(J_local / norms, full_matrices=False)
    if s[-1] > _RANK_RTOL * s[0]:
        return
    null = to_full @ (vt[-1] / norms)
    null /= np.linalg.norm(null)
    xa, yt = null[:3], null[3:6]
    zr = null[6] if fitted else 0.0
    if fitted and np.linalg.norm(xa) <= 1e-3 and abs(zr) > 1e-3:
        w = yt / np.linalg.norm(yt)
        raise DegenerateError(
            f"the contact points lie on one circle of the sphere (axis {_vec(w)}), so the "
            "radius and t along the axis are confounded; take readings at two or more angles "
            "from the axis, or use radius='certified'"
        )
    if np.linalg.norm(xa) > 1e-3:
        g0 = -float(xa @ yt) / float(xa @ xa)
        if np.linalg.norm(yt + g0 * xa) <= 1e-3 and abs(zr) <= 1e-3:
            w = xa / np.linalg.norm(xa)
            raise DegenerateError(
                f"the stand-off varies only at contact points on the great circle with axis "
                f"{_vec(w)} (the other readings are all at γ = {g0:.3f} mm), so a and t along "
                "that axis are confounded; vary the stand-off at contact points off that circle "
                "too"
            )
    names = ["a_x", "a_y", "a_z", "t_x", "t_y", "t_z", "R"][: null.shape[0]]
    combo = " ".join(f"{v:+.3f} {nm}" for v, nm in zip(null, names, strict=True) if abs(v) > 1e-3)
    shown = ", ".join(f"{v:.3g}" for v in s)
    raise DegenerateError(
        f"the readings do not determine the combination {combo} of the probe parameters "
        f"(equilibrated singular values {shown}); spread the contact points over the sphere "
        "and measure each at two or more stand-offs"
    )


# --- localization from touch points --------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class SphereLocalization(Result):
    """Result of :func:`localize_sphere`.

    Attributes
    ----------
    artifact : SphereArtifact
        The centre with its covariance and the radius used.
    radius_mode : str
        ``"certified"`` (centre fitted with the radius fixed) or ``"fitted"``.
    fitted_radius, fitted_radius_stderr : float
        The radius fitted from the touch points (NaN when certified) [mm].
    residuals : ndarray, shape (n,)
        |C_i − c| − (R + r_T) of the tip centres C_i [mm].
    residual_rms, sigma : float
        rms of the residuals and the noise estimate (s or the robust σ̂) [mm].
    leverage, studentized_residuals, weights : ndarray, shape (n,)
        Per-point diagnostics [1].
    outliers : tuple of Outlier
        Touch points beyond the outlier test (index 1-based: the data row of the touch file).
    loss : str
        Loss of the fit.
    n_points : int
        Touch points.
    tip_radius : float
        r_T [mm].
    tip_offset : ndarray, shape (3,)
        t_T [mm].
    warnings : tuple of str
        Doubts raised.
    """

    artifact: SphereArtifact
    radius_mode: str
    fitted_radius: float
    fitted_radius_stderr: float
    residuals: FloatArray
    residual_rms: float
    sigma: float
    leverage: FloatArray
    studentized_residuals: FloatArray
    weights: FloatArray
    outliers: tuple[Outlier, ...]
    loss: str
    n_points: int
    tip_radius: float
    tip_offset: FloatArray
    warnings: tuple[str, ...]

    _units = {
        "fitted_radius": "mm",
        "fitted_radius_stderr": "mm",
        "residuals": "mm",
        "residual_rms": "mm",
        "sigma": "mm",
        "tip_radius": "mm",
        "tip_offset": "mm",
    }


def localize_sphere(
    touch: TouchPoints,
    *,
    tip_radius: float,
    tip_offset: ArrayLike,
    radius: float | None = None,
    radius_stderr: float = 0.0,
    loss: str = "linear",
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA,
) -> SphereLocalization:
    """Find a reference sphere's centre from touch-probe points (facet ids are ignored).

    The tip centres C_i = P_q,i + t_T lie on the sphere of radius R + r_T about c (Eq. 1 of
    Smith & Zheng with the contact normal along the radius).  With the certified ``radius``
    only c is fitted (three parameters) and the radius' uncertainty is propagated into c
    (∂ĉ/∂R = (JᵀWJ)⁻¹JᵀW·1, which vanishes for points spread evenly over the whole sphere);
    without it c and R are fitted together.  A robust ``loss`` and the outlier test work as in
    :func:`~honed.probe.calibrate.calibrate_probe`.

    Parameters
    ----------
    touch : TouchPoints
        Quill positions at the triggers [mm].
    tip_radius : float
        r_T [mm] (≥ 0).
    tip_offset : array_like, shape (3,)
        t_T [mm].
    radius : float, optional
        Certified radius R [mm].
    radius_stderr : float
        Its standard uncertainty [mm].
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Loss of the orthogonal-distance fit.
    outlier_alpha : float
        Family-wise false-alarm rate of the outlier test.

    Returns
    -------
    SphereLocalization

    Raises
    ------
    InputError
        Bad tip radius or offset, unknown loss.
    DegenerateError
        Too few points, or points on one plane (``fit_sphere``'s conditions).

    Examples
    --------
    >>> from honed.probe.localize import make_touch_points
    >>> u = np.array([[0, 0, 1.0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0.6, 0, 0.8]])
    >>> quill = [5.0, 6.0, 7.0] + 13.0 * u - [0.0, 0.0, -100.0]       # tip 0.5 mm, R = 12.5
    >>> loc = localize_sphere(make_touch_points(np.zeros(6), quill), tip_radius=0.5,
    ...                       tip_offset=[0, 0, -100.0], radius=12.5)
    >>> loc.artifact.center.round(9) + 0.0
    array([5., 6., 7.])
    """
    check_choice(loss, LOSSES, name="loss")
    alpha = check_alpha(outlier_alpha)
    r_t = _nonnegative(tip_radius, name="tip_radius")
    offset = as_array(tip_offset, name="tip_offset", ndim=1)
    if offset.shape != (3,):
        raise InputError(f"tip_offset must have 3 components [mm]; got {offset.shape[0]}")
    certified = radius is not None
    R = check_positive(radius, name="radius", unit="mm") if radius is not None else float("nan")
    u_r = _nonnegative(radius_stderr, name="radius_stderr")
    centres = touch.quill + offset
    n = centres.shape[0]
    p = 3 if certified else 4
    if n < p + 1:
        raise DegenerateError(
            f"{n} touch points cannot locate a sphere ({p} parameters); touch at least "
            f"{max(p + 2, 6)} points spread over the sphere"
        )
    start_fit = fit_sphere(centres)  # also rejects coplanar points
    rho0 = R + r_t if certified else start_fit.radius
    x0 = np.concatenate([start_fit.center, [rho0]])

    def fun(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        diff = centres - x[:3]
        dist = np.linalg.norm(diff, axis=1)
        u = diff / np.where(dist > 0, dist, 1.0)[:, None]
        rho = x[3] if not certified else R + r_t
        cols = [-u] if certified else [-u, -np.ones((n, 1))]
        return dist - rho, np.hstack(cols)

    def update(x: FloatArray, step: FloatArray) -> FloatArray:
        out = x.copy()
        out[: step.shape[0]] += step
        return out

    floor = ROUNDING_RTOL * max(1.0, float(np.max(np.abs(centres))))
    fit = fit_m_estimator(fun, update, x0, loss=loss, scale_floor=floor)
    dof = n - p
    cov, sigma, _ = covariance_of_fit(fit, dof=dof)
    center = fit.x[:3]
    notes: list[str] = []
    if certified:
        W = fit.weights
        J = fit.jacobian
        g = np.linalg.lstsq(J * np.sqrt(W)[:, None], np.sqrt(W), rcond=None)[0]
        center_cov = cov[:3, :3] + u_r**2 * np.outer(g, g)
        fitted_radius, fitted_stderr = float("nan"), float("nan")
        art = make_sphere_artifact(
            center,
            R,
            center_covariance=center_cov,
            radius_stderr=u_r,
            center_radius_covariance=u_r**2 * g,
        )
    else:
        fitted_radius = float(fit.x[3] - r_t)
        fitted_stderr = float(np.sqrt(max(cov[3, 3], 0.0)))
        art = make_sphere_artifact(
            center, fitted_radius, center_covariance=cov[:3, :3], radius_stderr=fitted_stderr
        )
    diag = residual_checks(fit, sigma=sigma, dof=dof, alpha=alpha, floor=floor)
    outliers = outlier_records(diag, fit.residuals, fit.weights)
    if outliers:
        notes.append(warn(outlier_message(outliers, diag, loss=loss, what="touch point")))
    if not fit.converged:
        notes.append(
            warn(f"the sphere localization ({loss}) did not converge; check the touch points")
        )
    return SphereLocalization(
        artifact=art,
        radius_mode="certified" if certified else "fitted",
        fitted_radius=fitted_radius,
        fitted_radius_stderr=fitted_stderr,
        residuals=fit.residuals,
        residual_rms=float(np.sqrt(np.mean(fit.residuals**2))),
        sigma=sigma,
        leverage=diag.leverage,
        studentized_residuals=diag.studentized,
        weights=fit.weights,
        outliers=outliers,
        loss=loss,
        n_points=n,
        tip_radius=r_t,
        tip_offset=offset,
        warnings=tuple(notes),
    )


# --- calibration ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class SphereCalibration(ProbeCalibration):
    """Result of :func:`calibrate_probe_sphere`: the fields of a
    :class:`~honed.probe.calibrate.ProbeCalibration` (``facets`` is empty, ``gram`` is JᵀJ of
    the Gauss–Newton Jacobian in h = [a; t] at the solution, κ its condition number) and:

    Attributes
    ----------
    center : ndarray, shape (3,)
        The sphere centre used [mm].
    radius : float
        The radius used: certified, or fitted from the readings [mm].
    radius_stderr : float
        Its standard uncertainty [mm].
    radius_mode : str
        ``"certified"`` or ``"fitted"``.
    certified_radius : float
        The artifact's radius [mm].
    covariance_readings : ndarray, shape (6, 6)
        The readings' part of ``covariance`` (without the centre's and the radius'
        uncertainty).
    approach_angles_deg : ndarray, shape (n,)
        θ_i = acos(−u_i · â) of every reading [deg].
    """

    center: FloatArray
    radius: float
    radius_stderr: float
    radius_mode: str
    certified_radius: float
    covariance_readings: FloatArray
    approach_angles_deg: FloatArray

    def summary(self) -> str:
        """Plain-text summary."""
        lines = [
            f"PLT probe calibration on a sphere ({self.method}, {self.n_points} readings, "
            f"R = {self.radius:.6f} mm {self.radius_mode})",
            *self._estimate_lines(),
            f"  residual rms = {self.residual_rms * 1e3:.4g} µm, rank {self.rank}, "
            f"κ = {self.condition_number:.4g} (mid stand-off {self.condition_number_mid:.4g}), "
            f"approach angles {np.min(self.approach_angles_deg):.1f}.."
            f"{np.max(self.approach_angles_deg):.1f} deg",
            f"  loss {self.loss}: {len(self.outliers)} outlier(s); calibration point "
            f"uncertainty {self.point_uncertainty * 1e3:.4g} µm",
        ]
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)


def calibrate_probe_sphere(
    measurements: Measurements,
    sphere: SphereArtifact,
    *,
    method: str = "linear",
    radius: str = "certified",
    loss: str = "linear",
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA,
    tolerance: float | None = None,
    theta_max_deg: float | None = None,
    t_reference: str = "quill",
    start: tuple[ArrayLike, ArrayLike] | None = None,
) -> SphereCalibration:
    """Calibrate a PLT probe from readings on a reference sphere.

    Parameters
    ----------
    measurements : Measurements
        PLT readings γ [mm] at quill positions P_q [mm]; facet ids are ignored.
    sphere : SphereArtifact
        Centre (with its covariance) and certified radius (with its uncertainty).
    method : {"linear", "unit"}
        ``"linear"``: a is free, |a| estimates the reading scale.  ``"unit"``: |a| = 1.
    radius : {"certified", "fitted"}
        Use the certified radius (default) or estimate it from the readings as well (then the
        certified value is only compared with the fitted one).
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Least squares or a robust loss (see :mod:`honed.probe.robust`).
    outlier_alpha : float
        Family-wise false-alarm rate of the outlier test.
    tolerance : float, optional
        Largest acceptable standard uncertainty of a measured point from the calibration
        (readings, centre and radius together) [mm]; default: 10 × the reading noise, judged
        on the readings' part alone.
    theta_max_deg : float, optional
        The probe's largest allowed approach angle [deg]; steeper readings are warned about.
    t_reference : {"quill", "mid"}
        t at γ = 0 (Eq. 2) or at the mean reading.
    start : (t, a), optional
        Starting values [mm], [1]; default: the algebraic solution of
        |P_q + t + γ a − c|² = R² with |a| = 1 (linear in t, a, |t|², t·a).

    Returns
    -------
    SphereCalibration

    Raises
    ------
    DegenerateError
        The readings cannot determine the probe (see :func:`check_sphere_solvability`).
    InputError
        Unknown option values.

    Warns
    -----
    HonedWarning
        Outliers (named by their data rows), ill-conditioning, approach angles beyond
        ``theta_max_deg`` or ≥ 90°, a fitted radius that disagrees with the certified one,
        no convergence, no residual degrees of freedom.

    Notes
    -----
    Residual r_i = |P_q,i + t + γ_i a − c| − R, Jacobian rows [γ_i u_iᵀ, u_iᵀ] (and −1 for R)
    with u_i the unit contact direction.  The covariance of h = [a; t] is the readings' part
    (s²(JᵀJ)⁻¹, or the sandwich form for a robust loss) plus the centre's and the radius'
    parts, [S_c, g] Σ_cR [S_c, g]ᵀ: t − c is what the readings determine, so ∂t̂/∂c = I
    (S_c = [0; I]), and for a certified radius g = ∂ĥ/∂R = (JᵀWJ)⁻¹JᵀW·1 (W the final IRLS
    weights); Σ_cR is the joint covariance of (c, R), whose off-diagonal part is nonzero when
    the centre was touch-probed with the certified radius.  Touch probe and PLT probe then
    see the same cap, and an error of R largely cancels between ĉ and t̂.

    Examples
    --------
    >>> from honed.probe.simulate import simulate_sphere_measurements
    >>> s = make_sphere_artifact([200.0, 100.0, -300.0], 12.5)
    >>> t, a = np.array([30.0, -20.0, -95.0]), np.array([0.0, 0.0, -1.0])
    >>> m = simulate_sphere_measurements(s, t=t, a=a, directions=sphere_directions(a,
    ...     theta_max_deg=40.0), gamma=[-2.0, 2.0])
    >>> cal = calibrate_probe_sphere(m, s)
    >>> np.round(cal.t, 9) + 0.0, np.round(cal.a, 9) + 0.0
    (array([ 30., -20., -95.]), array([ 0.,  0., -1.]))
    """
    check_choice(method, _METHODS, name="method")
    check_choice(radius, RADIUS_MODES, name="radius")
    check_choice(loss, LOSSES, name="loss")
    check_choice(t_reference, _T_REFERENCES, name="t_reference")
    alpha = check_alpha(outlier_alpha)
    tol = check_tolerance(tolerance)
    theta_max = (
        None
        if theta_max_deg is None
        else check_positive(theta_max_deg, name="theta_max_deg", unit="deg")
    )
    fitted = radius == "fitted"
    p = (6 if method == "linear" else 5) + int(fitted)
    _check_counts(measurements, p)
    c = sphere.center
    R_cert = sphere.radius
    if start is None:
        x0 = _algebraic_start(measurements, c, R_cert)
    else:
        t0 = as_array(start[0], name="start t", ndim=1)
        a0 = as_array(start[1], name="start a", ndim=1)
        if t0.shape != (3,) or a0.shape != (3,) or np.linalg.norm(a0) == 0:
            raise InputError("start must be (t, a), two 3-vectors with a nonzero a")
        x0 = np.concatenate([a0, t0])
    if method == "unit":
        x0[:3] /= np.linalg.norm(x0[:3])
    if fitted:
        x0 = np.concatenate([x0, [R_cert]])
    fun, update = _problem(measurements, c, R_cert, method=method, fitted=fitted)
    n = measurements.n_points
    magnitude = max(1.0, float(np.max(np.abs(measurements.quill))), float(np.max(np.abs(c))))
    floor = ROUNDING_RTOL * magnitude
    ls = fit_m_estimator(fun, update, x0, loss="linear")
    check_sphere_solvability(
        measurements,
        sphere,
        t=ls.x[3:6],
        a=ls.x[:3],
        method=method,
        radius=radius,
        fitted_radius=float(ls.x[6]) if fitted else None,
    )
    if loss == "linear":
        fit: MFit = ls
    else:
        # Gross errors can leave the least-squares start in another basin of this nonconvex
        # problem: the robust fit starts from the readings a least-median-of-squares fit of
        # the algebraic sphere accepts.
        inliers = _lmeds_inliers(measurements, c, R_cert, floor=floor)
        fit = fit_m_estimator(
            fun,
            update,
            ls.x,
            loss=loss,
            scale_floor=floor,
            initial_weights=inliers.astype(float),
        )
    x = fit.x
    a, t = x[:3], x[3:6]
    R_used = float(x[6]) if fitted else R_cert
    dof = n - p
    messages: list[str] = []
    if dof <= 0:
        messages.append(
            warn(
                f"{n} readings leave no residual degrees of freedom for {p} parameters; the "
                "uncertainties are unknown (take more readings)"
            )
        )
    cov_local, sigma, cov_type = covariance_of_fit(fit, dof=dof)
    # Local chart -> (a, t[, R]).
    q = 7 if fitted else 6
    if method == "linear":
        to_full = np.eye(q)
    else:
        E = _tangent_basis(a)
        to_full = np.zeros((q, p))
        to_full[:3, :2] = E
        to_full[3:, 2:] = np.eye(q - 3)
    cov_full = to_full @ cov_local @ to_full.T
    cov_readings = cov_full[:6, :6]
    cov = cov_readings.copy()
    cov[3:, 3:] += sphere.center_covariance  # ∂t̂/∂c = I (translation gauge)
    if not fitted and sphere.radius_stderr > 0:
        W = fit.weights
        J = fit.jacobian
        g_local = np.linalg.lstsq(J * np.sqrt(W)[:, None], np.sqrt(W), rcond=None)[0]
        g = (to_full @ g_local)[:6]  # ∂ĥ/∂R
        S_c = np.vstack([np.zeros((3, 3)), np.eye(3)])  # ∂ĥ/∂c
        x = S_c @ sphere.center_radius_covariance
        cov = cov + sphere.radius_stderr**2 * np.outer(g, g) + np.outer(x, g) + np.outer(g, x)
    radius_stderr = float(np.sqrt(max(cov_full[6, 6], 0.0))) if fitted else sphere.radius_stderr
    if fitted and np.isfinite(radius_stderr):
        combined = float(np.hypot(radius_stderr, sphere.radius_stderr))
        if combined > 0 and abs(R_used - R_cert) > 3.0 * combined:
            messages.append(
                warn(
                    f"the radius fitted from the readings, {R_used:.5f} mm, differs from the "
                    f"certified {R_cert:.5f} mm by {abs(R_used - R_cert) * 1e3:.3g} µm "
                    f"(> 3 combined standard uncertainties, {combined * 1e3:.3g} µm); check "
                    "the reading scale, the centre and the sphere's certificate"
                )
            )
    if not fit.converged:
        messages.append(
            warn(
                f"the {loss} sphere fit did not converge in {fit.iterations} iterations; check "
                "the readings for gross errors or give start=(t, a)"
            )
        )
    scale = float(np.linalg.norm(a))
    a_hat = a / scale
    scale_stderr = (
        0.0 if method == "unit" else float(np.sqrt(max(float(a_hat @ cov[:3, :3] @ a_hat), 0.0)))
    )
    # Contact directions, approach angles.
    D = _offsets(measurements, c, x)
    u = D / np.linalg.norm(D, axis=1)[:, None]
    theta = np.degrees(np.arccos(np.clip(-(u @ a_hat), -1.0, 1.0)))
    back = np.flatnonzero(theta >= 90.0)
    if back.size:
        rows = ", ".join(str(int(i) + 1) for i in back[:10])
        messages.append(
            warn(
                f"{back.size} reading(s) (data rows {rows}) would hit the sphere from behind "
                "(approach angle >= 90 deg); check the sphere centre and the sign of the readings"
            )
        )
    if theta_max is not None:
        steep = np.flatnonzero((theta > theta_max) & (theta < 90.0))
        if steep.size:
            rows = ", ".join(str(int(i) + 1) for i in steep[:10])
            messages.append(
                warn(
                    f"{steep.size} reading(s) (data rows {rows}) exceed θ_max = {theta_max:g} "
                    f"deg (largest {float(np.max(theta[steep])):.2f} deg); the probe is outside "
                    "its specification there (Smith & Zheng, Sec. 8)"
                )
            )
    # κ of JᵀJ in h with t at the quill and at the mean reading.
    J_lin = _linear_jacobian(measurements, c, np.concatenate([a, t]), fitted=fitted)
    gbar = float(np.mean(measurements.gamma))
    J_mid = J_lin.copy()
    J_mid[:, :3] -= gbar * J_lin[:, 3:6]

    def kappa(M: FloatArray) -> float:
        s = np.linalg.svd(M, compute_uv=False)
        return float(s[0] ** 2 / s[-1] ** 2) if s[-1] > 0 else float("inf")

    kappa_q, kappa_mid = kappa(J_lin), kappa(J_mid)
    norms = np.linalg.norm(J_lin, axis=0)
    sv = np.asarray(
        np.linalg.svd(J_lin / np.where(norms > 0, norms, 1.0), compute_uv=False), dtype=float
    )
    rank = int(np.sum(sv > _RANK_RTOL * sv[0]))
    diag = residual_checks(fit, sigma=sigma, dof=dof, alpha=alpha, floor=floor)
    outliers = outlier_records(diag, fit.residuals, fit.weights)
    if outliers:
        messages.append(warn(outlier_message(outliers, diag, loss=loss, what="reading")))
    g_lo, g_hi = float(np.min(measurements.gamma)), float(np.max(measurements.gamma))
    u_total, dir_total = point_uncertainty(cov, g_lo, g_hi)
    u_read, dir_read = point_uncertainty(cov_readings, g_lo, g_hi)
    text, limit, _ = conditioning_message(
        u_point=u_total if tol is not None else u_read,
        direction=dir_total if tol is not None else dir_read,
        sigma=sigma,
        tolerance=tol,
        kappa=kappa_mid,
        fix=(
            "spread the contact points over a wider cap of the sphere and widen the stand-off "
            "range (see plan_sphere_calibration)"
        ),
    )
    if text is not None:
        messages.append(warn(text))
    amplification = u_read / sigma if sigma > 0 and np.isfinite(sigma) else float("nan")
    M = np.hstack([gbar * np.eye(3), np.eye(3)])
    t_mid = t + gbar * a
    t_mid_cov = M @ cov @ M.T
    if t_reference == "mid":
        T = np.zeros((6, 6))
        T[:3, :3] = np.eye(3)
        T[3:, :] = M
        t_out, g_ref, cov_out = t_mid, gbar, T @ cov @ T.T
        cov_read_out = T @ cov_readings @ T.T
    else:
        t_out, g_ref, cov_out, cov_read_out = t, 0.0, cov, cov_readings
    stderr = np.sqrt(np.clip(np.diag(cov_out), 0.0, None))
    residuals = fit.residuals
    return SphereCalibration(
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
        condition_number=kappa_q,
        condition_number_mid=kappa_mid,
        gram=J_lin[:, :6].T @ J_lin[:, :6],
        residuals=residuals,
        residual_rms=float(np.sqrt(np.mean(residuals**2))),
        residual_stderr=float(np.sqrt(residuals @ residuals / dof)) if dof > 0 else float("nan"),
        dof=dof,
        n_points=n,
        facets=(),
        iterations=fit.iterations,
        warnings=tuple(messages),
        artifact="sphere",
        loss=loss,
        covariance_type=cov_type,
        robust_scale=fit.scale,
        leverage=diag.leverage,
        studentized_residuals=diag.studentized,
        weights=fit.weights,
        reading_facets=np.zeros(n, dtype=np.int64),
        outliers=outliers,
        outlier_alpha=alpha,
        outlier_critical=diag.critical,
        outlier_statistic=diag.statistic,
        point_uncertainty=u_total,
        noise_amplification=amplification,
        tolerance=limit,
        converged=fit.converged,
        center=c.copy(),
        radius=R_used,
        radius_stderr=radius_stderr,
        radius_mode=radius,
        certified_radius=R_cert,
        covariance_readings=cov_read_out,
        approach_angles_deg=theta,
    )


# --- design advice ------------------------------------------------------------------------


def sphere_directions(
    a: ArrayLike,
    *,
    theta_max_deg: float,
    n_rings: int = 2,
    n_azimuth: int = 8,
    pole: bool = True,
) -> FloatArray:
    """Contact directions on the cap of a sphere that a beam along ``a`` can reach.

    The pole u = −â (approach angle 0) and ``n_rings`` rings at approach angles
    θ_k = k θ_max / n_rings, ``n_azimuth`` evenly spaced directions each (alternate rings
    rotated by half a step).

    Parameters
    ----------
    a : array_like, shape (3,)
        Beam direction (nominal approach vector) [1].
    theta_max_deg : float
        The largest approach angle [deg], 0 < θ_max < 90.
    n_rings, n_azimuth : int
        Rings (≥ 1) and directions per ring (≥ 3).
    pole : bool
        Include the pole.

    Returns
    -------
    ndarray, shape (k, 3)
        Unit outward contact directions u (the contact point is c + R u).

    Examples
    --------
    >>> sphere_directions([0, 0, -1.0], theta_max_deg=30.0, n_rings=1, n_azimuth=4).round(3)
    array([[ 0.   ,  0.   ,  1.   ],
           [ 0.   ,  0.5  ,  0.866],
           [-0.5  ,  0.   ,  0.866],
           [ 0.   , -0.5  ,  0.866],
           [ 0.5  ,  0.   ,  0.866]])
    """
    av = as_array(a, name="a", ndim=1)
    if av.shape != (3,) or np.linalg.norm(av) == 0:
        raise InputError(f"a must be a nonzero 3-vector; got {av.tolist()}")
    theta_max = check_positive(theta_max_deg, name="theta_max_deg", unit="deg")
    if theta_max >= 90.0:
        raise InputError(
            f"theta_max_deg must be below 90 deg (a beam cannot reach further round the "
            f"sphere); got {theta_max_deg!r}"
        )
    if int(n_rings) != n_rings or n_rings < 1:
        raise InputError(f"n_rings must be an integer >= 1; got {n_rings!r}")
    if int(n_azimuth) != n_azimuth or n_azimuth < 3:
        raise InputError(f"n_azimuth must be an integer >= 3; got {n_azimuth!r}")
    axis = -av / np.linalg.norm(av)
    E = _tangent_basis(axis)
    dirs = [axis] if pole else []
    for k in range(1, int(n_rings) + 1):
        th = np.radians(theta_max * k / int(n_rings))
        offset = 0.5 * (k - 1) * 2 * np.pi / int(n_azimuth)
        for j in range(int(n_azimuth)):
            phi = offset + 2 * np.pi * j / int(n_azimuth)
            dirs.append(
                np.cos(th) * axis + np.sin(th) * (np.cos(phi) * E[:, 0] + np.sin(phi) * E[:, 1])
            )
    out = np.array(dirs)
    return np.asarray(np.where(np.abs(out) < 1e-15, 0.0, out), dtype=float)


@dataclass(frozen=True, slots=True, kw_only=True)
class SpherePlan(Result):
    """A measurement plan on a reference sphere and its predicted uncertainty.

    Attributes
    ----------
    directions : ndarray, shape (k, 3)
        Contact directions u (contact point c + R u).
    gamma : ndarray, shape (2,)
        The stand-offs to take at every direction [mm] (both ends of the range).
    repeats : int
        How many times to take the whole pattern.
    n_readings : int
        k × 2 × repeats.
    t_stderr, a_stderr : ndarray, shape (3,)
        Predicted standard uncertainties of t [mm] and a [1] from the readings.
    scale_stderr : float
        Predicted uncertainty of |a| [1] (``method="linear"``).
    point_uncertainty : float
        Predicted largest standard uncertainty the calibration gives a measured point [mm].
    noise_amplification : float
        point_uncertainty / σ_γ [1].
    condition_number : float
        κ(JᵀJ) of the plan at the mid stand-off.
    theta_max_deg : float
        The largest approach angle used [deg].
    target : float
        The point-uncertainty target [mm] (NaN if none was given).
    notes : tuple of str
        The advice in words.
    """

    directions: FloatArray
    gamma: FloatArray
    repeats: int
    n_readings: int
    t_stderr: FloatArray
    a_stderr: FloatArray
    scale_stderr: float
    point_uncertainty: float
    noise_amplification: float
    condition_number: float
    theta_max_deg: float
    target: float
    notes: tuple[str, ...]

    _units = {
        "gamma": "mm",
        "t_stderr": "mm",
        "a_stderr": "1",
        "point_uncertainty": "mm",
        "theta_max_deg": "deg",
        "target": "mm",
    }

    def quill_positions(
        self, sphere: SphereArtifact, *, t: ArrayLike, a: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Quill positions and nominal readings of the plan, P_q = c + R u − t − γ a [mm]."""
        tv = as_array(t, name="t", ndim=1)
        av = as_array(a, name="a", ndim=1)
        u = np.repeat(self.directions, self.gamma.shape[0], axis=0)
        g = np.tile(self.gamma, self.directions.shape[0])
        u = np.tile(u, (self.repeats, 1))
        g = np.tile(g, self.repeats)
        return sphere.center + sphere.radius * u - tv - g[:, None] * av, g


def _plan_covariance(
    directions: FloatArray, gamma: FloatArray, a: FloatArray, sigma: float, method: str
) -> FloatArray:
    """Covariance of h = [a; t] from one pass of the pattern (unweighted LS, noise σ along
    the beam: residual noise σ |u · â|)."""
    u = np.repeat(directions, gamma.shape[0], axis=0)
    g = np.tile(gamma, directions.shape[0])
    J = np.hstack([g[:, None] * u, u])
    a_hat = a / np.linalg.norm(a)
    if method == "unit":
        E = _tangent_basis(a_hat)
        to_full = np.zeros((6, 5))
        to_full[:3, :2] = E
        to_full[3:, 2:] = np.eye(3)
    else:
        to_full = np.eye(6)
    Jl = J @ to_full
    noise = (sigma * np.abs(u @ a_hat)) ** 2
    bread = np.linalg.pinv(Jl.T @ Jl)
    cov_l = bread @ (Jl.T * noise) @ Jl @ bread
    return np.asarray(to_full @ cov_l @ to_full.T, dtype=float)


def plan_sphere_calibration(
    *,
    theta_max_deg: float,
    gamma_range: tuple[float, float],
    noise_gamma: float,
    a: ArrayLike = (0.0, 0.0, -1.0),
    target: float | None = None,
    method: str = "linear",
    n_rings: int | None = None,
    n_azimuth: int | None = None,
    max_readings: int = 10_000,
) -> SpherePlan:
    """Propose a measurement plan on a reference sphere and predict its uncertainty.

    The advice follows from the Jacobian rows [γ u_iᵀ, u_iᵀ]: t across the beam is seen only
    through the tilt of the contact directions, so use the widest cap the probe allows
    (approach angles up to θ_max, rings at θ_max/2 and θ_max); a is seen only through the
    stand-off, so take every direction at both ends of the probe's range (the D-optimal
    choice for a linear term); spread the azimuths evenly so that no great circle carries all
    the stand-off variation.  The predicted covariance is the unweighted least-squares one with
    the reading noise σ_γ acting along the beam (residual noise σ_γ |u · â|); repeating the
    pattern m times divides it by m, and with a ``target`` the smallest pattern and number of
    repeats meeting it is returned.

    Parameters
    ----------
    theta_max_deg : float
        Largest approach angle the probe accepts [deg] (0 < θ_max < 90).
    gamma_range : (float, float)
        The probe's measuring range [mm]; the plan uses both ends.
    noise_gamma : float
        Standard deviation of a reading [mm].
    a : array_like, shape (3,)
        Nominal beam direction [1].
    target : float, optional
        Largest acceptable point uncertainty from the calibration [mm].
    method : {"linear", "unit"}
        Whether |a| is to be estimated.
    n_rings, n_azimuth : int, optional
        Fix the pattern (default: searched, 1–3 rings of 3–24 directions, for the fewest
        readings; 2 rings of 8 without a target).
    max_readings : int
        Refuse plans larger than this (a target far below the noise needs millions).

    Returns
    -------
    SpherePlan

    Raises
    ------
    InputError
        Bad ranges or options; a target that needs more than ``max_readings`` readings.

    Examples
    --------
    >>> plan = plan_sphere_calibration(theta_max_deg=40.0, gamma_range=(-2.0, 2.0),
    ...                                noise_gamma=0.002, target=0.001)
    >>> plan.n_readings, bool(plan.point_uncertainty <= 0.001)
    (26, True)
    """
    check_choice(method, _METHODS, name="method")
    theta_max = check_positive(theta_max_deg, name="theta_max_deg", unit="deg")
    sigma = check_positive(noise_gamma, name="noise_gamma", unit="mm")
    lo, hi = (float(v) for v in gamma_range)
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        raise InputError(
            f"gamma_range must be (low, high) with low < high [mm]; got {gamma_range!r}"
        )
    av = as_array(a, name="a", ndim=1)
    tgt = None if target is None else check_positive(target, name="target", unit="mm")
    gamma = np.array([lo, hi])
    if n_rings is not None or n_azimuth is not None or tgt is None:
        patterns = [(int(n_rings or 2), int(n_azimuth or 8))]
    else:
        patterns = [(k, m) for k in (1, 2, 3) for m in range(3, 25)]
    best: tuple[int, int, int, FloatArray, FloatArray] | None = None
    for k, m in patterns:
        dirs = sphere_directions(av, theta_max_deg=theta_max, n_rings=k, n_azimuth=m)
        cov1 = _plan_covariance(dirs, gamma, av, sigma, method)
        u1, _ = point_uncertainty(cov1, lo, hi)
        repeats = 1 if tgt is None else max(1, int(np.ceil((u1 / tgt) ** 2 - 1e-12)))
        total = dirs.shape[0] * 2 * repeats
        if best is None or total < best[2]:
            best = (k, m, total, dirs, cov1 / repeats)
    assert best is not None
    k, m, total, dirs, cov = best
    if total > max_readings:
        raise InputError(
            f"a point uncertainty of {tgt:g} mm at σ_γ = {sigma:g} mm needs about {total} "
            f"readings (more than max_readings = {max_readings}); relax the target or use a "
            "less noisy probe"
        )
    repeats = total // (dirs.shape[0] * 2)
    u_point, _ = point_uncertainty(cov, lo, hi)
    stderr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    a_hat = av / np.linalg.norm(av)
    scale_stderr = 0.0 if method == "unit" else float(np.sqrt(a_hat @ cov[:3, :3] @ a_hat))
    u = np.repeat(dirs, 2, axis=0)
    g = np.tile(gamma, dirs.shape[0]) - gamma.mean()
    Jm = np.hstack([g[:, None] * u, u])
    s = np.linalg.svd(Jm, compute_uv=False)
    notes = (
        f"{dirs.shape[0]} contact directions: the pole and {k} ring(s) of {m} up to "
        f"θ_max = {theta_max:g} deg (a wider cap determines t across the beam better)",
        f"each direction at both ends of the range, γ = {lo:g} and {hi:g} mm (the stand-off "
        "range determines a and the scale)",
        f"{repeats} pass(es): {total} readings (at least {(6 if method == 'linear' else 5) + 1} "
        "are needed; two stand-offs at every direction keep the stand-off variation off any "
        "single great circle)",
    )
    return SpherePlan(
        directions=dirs,
        gamma=gamma,
        repeats=repeats,
        n_readings=total,
        t_stderr=stderr[3:],
        a_stderr=stderr[:3],
        scale_stderr=scale_stderr,
        point_uncertainty=u_point,
        noise_amplification=u_point / sigma,
        condition_number=float(s[0] ** 2 / s[-1] ** 2),
        theta_max_deg=theta_max,
        target=float("nan") if tgt is None else tgt,
        notes=notes,
    )

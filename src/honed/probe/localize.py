"""Artifact localization from touch-probe points (Smith & Zheng, Eq. 1 and Sec. 9 step 3).

A touch probe with offset t_T (quill to tip centre) and tip radius r_T triggers on a facet at
quill position P_q; the contact point is P_T = P_q + t_T − r_T n_w (Eq. 1), n_w the outward
surface normal.  The tip centres P_q + t_T lie on the plane offset by r_T along the outward
normal, so each facet plane is the orthogonal least-squares plane of the tip centres moved back
by r_T along its normal: n · x = d_centre − r_T.

With ``loss="huber"|"soft_l1"|"tukey"`` each plane is an M-estimate (IRLS with a MAD scale,
:mod:`honed.probe.robust`); every fit runs the Bonferroni outlier test, splitting the
family-wise false-alarm rate α over the facets in proportion to their points, and the
localization warns naming the outlying touch points by their 1-based data row.

References
----------
Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import as_array, check_choice, warn
from honed.errors import DegenerateError, InputError
from honed.geometry import fit_plane
from honed.probe.model import Artifact, _as_ids, make_artifact
from honed.probe.robust import (
    DEFAULT_OUTLIER_ALPHA,
    LOSSES,
    MFit,
    Outlier,
    check_alpha,
    covariance_of_fit,
    fit_m_estimator,
    outlier_records,
    residual_checks,
)

#: Relative rounding level of touch-point coordinates (as in :mod:`honed.probe.calibrate`).
_ROUNDING_RTOL = 1e-13

__all__ = [
    "FacetPlane",
    "Localization",
    "TouchPoints",
    "localize_artifact",
    "make_touch_points",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class TouchPoints(Result):
    """Touch-probe trigger positions on the facets of an artifact.

    Attributes
    ----------
    facet : ndarray of int, shape (n,)
        Facet id of each trigger.
    quill : ndarray, shape (n, 3)
        CMM quill position at the trigger [mm].
    """

    facet: NDArray[np.int64]
    quill: NDArray[np.float64]


def make_touch_points(facet: ArrayLike, quill: ArrayLike) -> TouchPoints:
    """Validate touch-probe trigger positions.

    Examples
    --------
    >>> make_touch_points([1, 1, 1], np.zeros((3, 3))).quill.shape
    (3, 3)
    """
    ids = _as_ids(facet, name="facet")
    q = as_array(quill, name="quill")
    if q.ndim != 2 or q.shape[1] != 3:
        raise InputError(
            f"quill must be an (n, 3) array of CMM positions [mm]; got shape {q.shape}"
        )
    if ids.shape[0] != q.shape[0]:
        raise InputError(
            f"facet and quill must have one entry per touch point; got {ids.shape[0]} and "
            f"{q.shape[0]}"
        )
    if ids.shape[0] == 0:
        raise InputError("touch points are empty; give at least three points per facet")
    return TouchPoints(facet=ids, quill=q.copy())


@dataclass(frozen=True, slots=True, kw_only=True)
class FacetPlane(Result):
    """Plane fit of one facet from touch points.

    Attributes
    ----------
    facet : int
        Facet id.
    n_points : int
        Touch points on the facet.
    normal : ndarray, shape (3,)
        Outward unit normal.
    offset : float
        d of n · x = d (tip radius compensated) [mm].
    normal_stderr : ndarray, shape (3,)
        Standard uncertainties of the normal components [1].
    offset_stderr : float
        Standard uncertainty of d [mm].
    residual_rms : float
        rms of the orthogonal residuals [mm].
    residual_range : float
        max − min of the residuals (ε_r of the touch probe in Table 4) [mm].
    """

    facet: int
    n_points: int
    normal: NDArray[np.float64]
    offset: float
    normal_stderr: NDArray[np.float64]
    offset_stderr: float
    residual_rms: float
    residual_range: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Localization(Result):
    """Result of :func:`localize_artifact`.

    Attributes
    ----------
    artifact : Artifact
        The facet planes with their 4×4 covariances of [n_x, n_y, n_z, d].
    facets : tuple of FacetPlane
        Per-facet fit statistics.
    tip_radius : float
        r_T [mm].
    tip_offset : ndarray, shape (3,)
        t_T [mm].
    warnings : tuple of str
        Doubts raised by the plane fits.
    loss : str
        Loss of the plane fits.
    residuals : ndarray, shape (n,)
        Orthogonal residuals of every touch point in input order [mm].
    leverage, studentized_residuals, weights : ndarray, shape (n,)
        Per-point diagnostics of the plane fits [1].
    outliers : tuple of Outlier
        Touch points beyond the outlier test (``index`` 1-based: the data row of the touch
        file; ``facet`` their facet).
    outlier_alpha : float
        Family-wise false-alarm rate of the test over all facets.
    """

    artifact: Artifact
    facets: tuple[FacetPlane, ...]
    tip_radius: float
    tip_offset: NDArray[np.float64]
    warnings: tuple[str, ...]
    loss: str = "linear"
    residuals: NDArray[np.float64] | None = None
    leverage: NDArray[np.float64] | None = None
    studentized_residuals: NDArray[np.float64] | None = None
    weights: NDArray[np.float64] | None = None
    outliers: tuple[Outlier, ...] = ()
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA

    _units = {
        "offset": "mm",
        "offset_stderr": "mm",
        "residual_rms": "mm",
        "residual_range": "mm",
        "tip_radius": "mm",
        "tip_offset": "mm",
        "normal": "1",
        "residuals": "mm",
    }

    def summary(self) -> str:
        """Plain-text summary."""
        lines = [
            f"artifact localized from touch points (tip radius {self.tip_radius:g} mm)",
            "  facet  k   nx          ny          nz           d [mm]        u(d) [µm]  range [µm]",
        ]
        for f in self.facets:
            n = f.normal
            lines.append(
                f"  {f.facet:5d} {f.n_points:3d} {n[0]:+.8f} {n[1]:+.8f} {n[2]:+.8f} "
                f"{f.offset:13.6f} {f.offset_stderr * 1e3:9.3g} {f.residual_range * 1e3:9.3g}"
            )
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)


def localize_artifact(
    touch: TouchPoints,
    *,
    tip_radius: float,
    tip_offset: ArrayLike,
    normal_hints: dict[int, ArrayLike] | None = None,
    loss: str = "linear",
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA,
) -> Localization:
    """Fit each facet plane from touch-probe points, compensating the tip radius.

    Parameters
    ----------
    touch : TouchPoints
        Quill positions at the triggers [mm], with facet ids.
    tip_radius : float
        Tip sphere radius r_T [mm] (≥ 0).
    tip_offset : array_like, shape (3,)
        Touch probe offset t_T from the quill to the tip centre [mm].
    normal_hints : dict of int to array_like, optional
        Approximate outward normal of each facet.  Without a hint a facet's normal is oriented
        away from the centroid of all touch points, which is right for a convex artifact
        measured on at least two non-parallel facets.
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Least-squares planes (default) or robust M-estimates.
    outlier_alpha : float
        Family-wise false-alarm rate of the outlier test over the whole localization.

    Returns
    -------
    Localization
        The artifact (planes n_j · x = d_j with covariances) and fit statistics.

    Raises
    ------
    InputError
        Negative tip radius, bad offset, unknown loss.
    DegenerateError
        A facet with fewer than three points or collinear points; a single facet without a
        normal hint.

    Notes
    -----
    Tip centres c_i = P_q,i + t_T are fitted by an orthogonal least-squares plane n · c = d_c
    (:func:`honed.geometry.fit_plane`); the surface plane is n · x = d_c − r_T (Eq. 1 with the
    contact normal equal to the facet normal).  The covariance of [n, d] is the plane fit's,
    r_T and t_T being treated as exact.  A robust plane minimizes Σ ρ(e_i/σ̂) over the normal
    (two tangent coordinates) and the offset at the centroid, by IRLS from the least-squares
    plane; its covariance is the sandwich form (:func:`honed.probe.robust.covariance_of_fit`).

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0.0]])
    >>> touch = make_touch_points([1, 1, 1, 1], pts + [0, 0, 100.5])   # tip centres above z=0
    >>> loc = localize_artifact(touch, tip_radius=0.5, tip_offset=[0, 0, -100],
    ...                         normal_hints={1: [0, 0, 1]})
    >>> loc.artifact.normal, loc.artifact.offset
    (array([[0., 0., 1.]]), array([0.]))
    """
    check_choice(loss, LOSSES, name="loss")
    alpha = check_alpha(outlier_alpha)
    try:
        radius = float(tip_radius)
    except (TypeError, ValueError):
        raise InputError(f"tip_radius must be a number [mm]; got {tip_radius!r}") from None
    if not np.isfinite(radius) or radius < 0:
        raise InputError(f"tip_radius must be a finite number >= 0 [mm]; got {tip_radius!r}")
    offset = as_array(tip_offset, name="tip_offset", ndim=1)
    if offset.shape != (3,):
        raise InputError(f"tip_offset must have 3 components [mm]; got {offset.shape[0]}")
    hints = {
        int(k): as_array(v, name=f"normal hint of facet {k}", ndim=1)
        for k, v in (normal_hints or {}).items()
    }
    centres = touch.quill + offset  # tip centres P_q + t_T
    facets = np.unique(touch.facet)
    if facets.shape[0] < 2 and not all(int(f) in hints for f in facets):
        raise DegenerateError(
            f"cannot tell the outward side of facet {int(facets[0])} from its touch points "
            "alone; touch at least two facets or give the facet's approximate normal"
        )
    overall = centres.mean(axis=0)
    planes: list[FacetPlane] = []
    normals = np.empty((facets.shape[0], 3))
    offsets = np.empty(facets.shape[0])
    covs = np.empty((facets.shape[0], 4, 4))
    notes: list[str] = []
    n_all = touch.facet.shape[0]
    all_res = np.zeros(n_all)
    all_lev = np.zeros(n_all)
    all_stud = np.full(n_all, np.nan)
    all_w = np.ones(n_all)
    outliers: list[Outlier] = []
    floor = _ROUNDING_RTOL * max(1.0, float(np.max(np.abs(centres))))
    for k, f in enumerate(facets):
        sel = touch.facet == f
        where = np.flatnonzero(sel)
        pts = centres[sel]
        if pts.shape[0] < 3:
            raise DegenerateError(
                f"facet {int(f)} has {pts.shape[0]} touch point(s); a plane needs at least 3 "
                "(take 8 or more, spread over the facet)"
            )
        hint = hints.get(int(f))
        if hint is None:
            hint = pts.mean(axis=0) - overall  # outward for a convex body
        try:
            fit = fit_plane(pts, normal_hint=hint)
        except DegenerateError as exc:
            raise DegenerateError(f"facet {int(f)}: {exc}") from None
        mfit, cov4, sigma = _plane_m_estimate(
            pts, fit.normal, fit.offset, fit.covariance, loss, floor
        )
        normal = mfit.x[:3]
        d = float(mfit.x[3] + normal @ mfit.x[4:]) - radius  # Eq. (1): r_T inside the centres
        normals[k] = normal
        offsets[k] = d
        covs[k] = cov4
        notes.extend(f"facet {int(f)}: {w}" for w in fit.warnings)
        diag = residual_checks(
            mfit,
            sigma=sigma,
            dof=pts.shape[0] - 3,
            alpha=alpha * pts.shape[0] / n_all,
            floor=floor,
        )
        all_res[where] = mfit.residuals
        all_lev[where] = diag.leverage
        all_stud[where] = diag.studentized
        all_w[where] = mfit.weights
        for o in outlier_records(diag, mfit.residuals, mfit.weights):
            outliers.append(
                Outlier(
                    index=int(where[o.index - 1]) + 1,
                    residual=o.residual,
                    studentized=o.studentized,
                    leverage=o.leverage,
                    weight=o.weight,
                    facet=int(f),
                )
            )
        se = np.sqrt(np.clip(np.diag(cov4), 0.0, None))
        planes.append(
            FacetPlane(
                facet=int(f),
                n_points=fit.n_points,
                normal=normal,
                offset=d,
                normal_stderr=se[:3],
                offset_stderr=float(se[3]),
                residual_rms=float(np.sqrt(np.mean(mfit.residuals**2))),
                residual_range=float(np.ptp(mfit.residuals)),
            )
        )
    if outliers:
        outliers.sort(key=lambda o: o.index)
        shown = outliers[:10]
        rows = ", ".join(f"{o.index} (facet {o.facet})" for o in shown)
        more = f" and {len(outliers) - 10} more" if len(outliers) > 10 else ""
        verb = {"linear": "look like outliers", "tukey": "were rejected"}.get(
            loss, "were down-weighted"
        )
        fix = (
            "check them or refit with loss='huber' or loss='tukey'"
            if loss == "linear"
            else "check those touch points"
        )
        notes.append(
            warn(
                f"{len(outliers)} touch point(s) {verb} (data rows {rows}{more}; Bonferroni test, "
                f"family-wise false-alarm rate {alpha:g}); {fix}"
            )
        )
    artifact = make_artifact(facets, normals, offsets, covariance=covs)
    return Localization(
        artifact=artifact,
        facets=tuple(planes),
        tip_radius=radius,
        tip_offset=offset,
        warnings=tuple(notes),
        loss=loss,
        residuals=all_res,
        leverage=all_lev,
        studentized_residuals=all_stud,
        weights=all_w,
        outliers=tuple(outliers),
        outlier_alpha=alpha,
    )


def _plane_m_estimate(
    pts: NDArray[np.float64],
    normal: NDArray[np.float64],
    offset: float,
    covariance: NDArray[np.float64],
    loss: str,
    floor: float,
) -> tuple[MFit, NDArray[np.float64], float]:
    """The plane as an M-estimate; state x = [n (3), d' (1), centroid (3, fixed)].

    Residuals e_i = n · (x_i − x̄) − d' with local coordinates (two tilts of n, d'); the least-
    squares case returns :func:`fit_plane`'s own covariance.
    """
    centroid = pts.mean(axis=0)
    y = pts - centroid

    def basis(n: NDArray[np.float64]) -> NDArray[np.float64]:
        k = int(np.argmin(np.abs(n)))
        e = np.zeros(3)
        e[k] = 1.0
        e1 = np.cross(n, e)
        e1 /= np.linalg.norm(e1)
        return np.column_stack([e1, np.cross(n, e1)])

    def fun(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = x[:3]
        E = basis(n)
        return y @ n - x[3], np.column_stack([y @ E, -np.ones(y.shape[0])])

    def update(x: NDArray[np.float64], step: NDArray[np.float64]) -> NDArray[np.float64]:
        n = x[:3] + basis(x[:3]) @ step[:2]
        out = x.copy()
        out[:3] = n / np.linalg.norm(n)
        out[3] = x[3] + step[2]
        return out

    x0 = np.concatenate([normal, [offset - float(normal @ centroid)], centroid])
    if loss == "linear":
        r, J = fun(x0)
        fit = MFit(
            x=x0,
            residuals=r,
            jacobian=J,
            weights=np.ones_like(r),
            scale=float("nan"),
            loss="linear",
            tuning=None,
            converged=True,
            iterations=0,
        )
        dof = r.shape[0] - 3
        sigma = float(np.sqrt(r @ r / dof)) if dof > 0 else float("nan")
        return fit, covariance, sigma
    fit = fit_m_estimator(fun, update, x0, loss=loss, scale_floor=floor)
    n = fit.x[:3]
    if float(n @ normal) < 0:  # keep the outward orientation
        fit = MFit(
            x=np.concatenate([-n, [-fit.x[3]], centroid]),
            residuals=-fit.residuals,
            jacobian=fit.jacobian * np.array([1.0, 1.0, -1.0]),
            weights=fit.weights,
            scale=fit.scale,
            loss=fit.loss,
            tuning=fit.tuning,
            converged=fit.converged,
            iterations=fit.iterations,
        )
        n = -n
    cov_l, sigma, _ = covariance_of_fit(fit, dof=pts.shape[0] - 3)
    E = basis(n)
    G = np.zeros((4, 3))
    G[:3, :2] = E
    G[3, :2] = centroid @ E
    G[3, 2] = 1.0
    return fit, G @ cov_l @ G.T, sigma

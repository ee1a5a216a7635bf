"""PLT probe calibration on facets whose planes are not known beforehand.

Many labs own flats and polyhedra whose facet planes have never been located by a touch
probe.  :func:`calibrate_probe_unknown_planes` estimates the probe (t, a) and the facet planes
(n_j, d_j) together from the PLT readings,

    r_i = n_j · (P_q,i + t + γ_i a) − d_j,        |n_j| = 1,

with optional references: facets whose planes are known (``known=``, e.g. one flat located by a
touch probe) and gauge blocks wrung to a facet (``gauge_blocks=``: the block's top face is
parallel to the facet it stands on, ``length`` above it).

Gauge freedoms.  Moving t by any vector v and every unknown plane with it (d_j → d_j + n_j · v)
leaves every residual unchanged: a three-dimensional translation gauge.  A known facet with
normal n_k removes the part of it along n_k; what remains, the translations v with n_k · v = 0
for every known normal, is removed explicitly by fixing t's component in that subspace to
``t_nominal`` (default 0) and reporting it as not determined (standard uncertainty NaN).  With
three known facets of independent normals the gauge is gone (and the problem is the localized
polyhedron with extra unknown facets).  A gauge block does not fix the translation (its two
faces move together); it ties two offsets (d_top = d_base + L) and shares one normal.

What the readings determine (derived from the Jacobian's null space).  Apart from the
translation gauge, nothing is free: in particular the scale |a| is fixed by the CMM's own
scales, since moving the quill by Δ along the beam changes γ by Δ/|a|.  On one facet the
readings determine the facet's plane and the component n_j · a, provided the stand-off does
not vary in step with the target position (γ affine in the position on the facet: then tilting
the plane absorbs a change of a along n_j exactly, because an affine image of a plane is a
plane); with three facets of independent normals doing so, a is determined.  The named
conditions, each tested:

1. every unknown facet has at least three readings;
2. the facets whose readings determine n_j · a have normals spanning 3-D space.  A known facet
   determines it when its readings are not all equal; an unknown facet when, in addition, the
   stand-off does not vary in step with the target position and the targets are not on one
   line (the centred [P_q, γ] of its readings has a one-dimensional null space, (n_j, n_j · a)).
   A change δ of a is otherwise absorbed exactly: a facet at one stand-off moves, a facet
   whose stand-off is affine in the position tilts, and the other facets do not see δ when
   n_j · δ = 0 for all of them;
3. any other numerical rank deficiency of the gauge-fixed, column-equilibrated Jacobian
   (relative singular value ≤ :data:`PLANES_RANK_RTOL`), reported with its null vector.

References
----------
Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).  A. B. Forbes, "Least squares
best fit geometric elements", NPL report DITC 140/89 (footpoint/gauge parametrizations).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import as_array, check_choice, check_positive, warn
from honed.errors import DegenerateError, InputError
from honed.probe.calibrate import (
    ROUNDING_RTOL,
    FacetStats,
    ProbeCalibration,
    _tangent_basis,
    check_tolerance,
    conditioning_message,
    point_uncertainty,
)
from honed.probe.model import Artifact, Measurements, make_artifact
from honed.probe.robust import (
    DEFAULT_OUTLIER_ALPHA,
    LOSSES,
    check_alpha,
    covariance_of_fit,
    fit_m_estimator,
    lms_scale,
    outlier_message,
    outlier_records,
    residual_checks,
)

__all__ = [
    "PLANES_RANK_RTOL",
    "EstimatedPlane",
    "GaugeBlock",
    "PlanesCalibration",
    "calibrate_probe_unknown_planes",
    "make_gauge_block",
]

FloatArray = NDArray[np.float64]

#: Relative singular value of the gauge-fixed, column-equilibrated Jacobian at or below which
#: the unknown-plane problem is singular.  Its exact singularities (the patterns above) are
#: exact at every order, so the fit reaches them to rounding (~1e-15).
PLANES_RANK_RTOL = 1e-8

_METHODS = ("linear", "unit")


@dataclass(frozen=True, slots=True, kw_only=True)
class GaugeBlock(Result):
    """A gauge block of ``length`` [mm] wrung to facet ``base``; its top face is facet ``top``.

    The top face is the plane n · x = d_base + length with the base facet's normal n.
    """

    top: int
    base: int
    length: float

    _units = {"length": "mm"}


def make_gauge_block(top: int, base: int, length: float) -> GaugeBlock:
    """Validate a gauge block (facet ids and a positive length [mm]).

    Examples
    --------
    >>> make_gauge_block(4, 1, 10.0)
    GaugeBlock(top=4, base=1, length=10)
    """
    ids = []
    for name, value in (("top", top), ("base", base)):
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise InputError(f"gauge block {name} must be a facet id; got {value!r}") from None
        if not np.isfinite(number) or number != round(number):
            raise InputError(f"gauge block {name} must be a whole-number facet id; got {value!r}")
        ids.append(int(number))
    if ids[0] == ids[1]:
        raise InputError(
            f"a gauge block needs two different facets (top and base); got {ids[0]} for both"
        )
    L = check_positive(length, name="gauge block length", unit="mm")
    return GaugeBlock(top=ids[0], base=ids[1], length=L)


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatedPlane(Result):
    """A facet plane estimated together with the probe.

    Attributes
    ----------
    facet : int
        Facet id.
    role : str
        ``"unknown"``, ``"known"`` or ``"gauge block on facet j"`` / ``"base of a gauge block"``.
    normal : ndarray, shape (3,)
        Outward unit normal [1].
    offset : float
        d of n · x = d [mm] (in the gauge of the result: see ``PlanesCalibration``).
    normal_stderr : ndarray, shape (3,)
        Standard uncertainties of the normal components [1] (0 for a known facet).
    offset_stderr : float
        Standard uncertainty of d given the gauge [mm].
    covariance : ndarray, shape (4, 4)
        Covariance of [n_x, n_y, n_z, d] [1, mm products].
    n_points : int
        Readings on the facet.
    residual_rms : float
        rms residual on the facet [mm].
    """

    facet: int
    role: str
    normal: FloatArray
    offset: float
    normal_stderr: FloatArray
    offset_stderr: float
    covariance: FloatArray
    n_points: int
    residual_rms: float

    _units = {"offset": "mm", "offset_stderr": "mm", "residual_rms": "mm", "normal": "1"}


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanesCalibration(ProbeCalibration):
    """Result of :func:`calibrate_probe_unknown_planes`: the fields of a
    :class:`~honed.probe.calibrate.ProbeCalibration` (t's coordinates along a gauge direction
    have NaN standard errors and covariance entries; ``gram`` and the condition numbers are
    those of Eq. (6) with the fitted planes; ``rank`` and ``singular_values`` are those of the
    gauge-fixed, column-equilibrated Jacobian of all parameters) and:

    Attributes
    ----------
    planes : tuple of EstimatedPlane
        Every measured facet's plane.
    gauge_directions : ndarray, shape (k, 3)
        Orthonormal directions along which t is not determined (k = 3 − rank of the known
        normals).
    determined_directions : ndarray, shape (3 − k, 3)
        Orthonormal directions along which it is.
    gauge_freedoms : tuple of str
        The freedoms, and how each was removed, in words.
    t_nominal : ndarray, shape (3,)
        The value fixing t along the gauge directions [mm].
    t_covariance_determined : ndarray, shape (3, 3)
        Covariance of t in the determined directions (zero along the gauge) [mm²].
    n_parameters : int
        Parameters estimated after the gauge is removed.
    """

    planes: tuple[EstimatedPlane, ...]
    gauge_directions: FloatArray
    determined_directions: FloatArray
    gauge_freedoms: tuple[str, ...]
    t_nominal: FloatArray
    t_covariance_determined: FloatArray
    n_parameters: int

    def artifact_estimate(self) -> Artifact:
        """The estimated planes as an :class:`~honed.probe.model.Artifact` (with covariances)."""
        return make_artifact(
            [p.facet for p in self.planes],
            np.array([p.normal for p in self.planes]),
            [p.offset for p in self.planes],
            covariance=np.array([p.covariance for p in self.planes]),
        )

    def summary(self) -> str:
        """Plain-text summary."""
        t_err = ", ".join("—" if not np.isfinite(v) else f"{v:.2g}" for v in self.t_stderr)
        lines = [
            f"PLT probe calibration with unknown planes ({self.method}, {self.n_points} readings "
            f"on {len(self.planes)} facets, {self.n_parameters} parameters)",
            "  t = [" + ", ".join(f"{v:.6f}" for v in self.t) + f"] mm  ± [{t_err}]",
            "  a = ["
            + ", ".join(f"{v:.8f}" for v in self.a)
            + "]  ± ["
            + ", ".join(f"{v:.2g}" for v in self.a_stderr)
            + "]",
            f"  |a| = {self.scale:.8f} ± {self.scale_stderr:.2g}, residual rms = "
            f"{self.residual_rms * 1e3:.4g} µm, κ = {self.condition_number:.4g}",
        ]
        lines.extend(f"  gauge: {g}" for g in self.gauge_freedoms)
        lines.append(
            "  facet  role                      k   rms [µm]  n                          d [mm]"
        )
        for p in self.planes:
            n = ", ".join(f"{v:+.6f}" for v in p.normal)
            lines.append(
                f"  {p.facet:5d}  {p.role:24s} {p.n_points:3d} {p.residual_rms * 1e3:9.4g}  "
                f"[{n}] {p.offset:.6f}"
            )
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)


# --- structure: groups of facets tied by gauge blocks --------------------------------------


@dataclass
class _Group:
    facets: list[int]
    shift: dict[int, float]  # d_f = d_root + shift[f]
    known: int | None  # the known facet of the group, if any
    root: int


def _groups(
    facets: NDArray[np.int64], known_ids: set[int], blocks: Sequence[GaugeBlock]
) -> list[_Group]:
    present = set(int(f) for f in facets)
    adjacency: dict[int, list[tuple[int, float]]] = {int(f): [] for f in facets}
    for b in blocks:
        for f in (b.top, b.base):
            if f not in present:
                raise InputError(
                    f"gauge block facet {f} has no readings; measure it or drop the gauge block"
                )
        adjacency[b.base].append((b.top, b.length))
        adjacency[b.top].append((b.base, -b.length))
    seen: set[int] = set()
    groups: list[_Group] = []
    for f in sorted(present):
        if f in seen:
            continue
        # Breadth-first over the gauge-block links.
        order = [f]
        shift = {f: 0.0}
        edges = 0
        k = 0
        while k < len(order):
            g = order[k]
            k += 1
            for h, L in adjacency[g]:
                edges += 1
                if h not in shift:
                    shift[h] = shift[g] + L
                    order.append(h)
        if edges // 2 > len(order) - 1:
            raise InputError(
                f"the gauge blocks on facets {', '.join(map(str, sorted(order)))} form a loop; "
                "give each facet at most one chain of gauge blocks"
            )
        seen.update(order)
        knowns = [g for g in order if g in known_ids]
        if len(knowns) > 1:
            raise InputError(
                f"facets {knowns[0]} and {knowns[1]} are both known and tied by gauge blocks; "
                "give only one of them as known"
            )
        root = knowns[0] if knowns else min(order)
        base = shift[root]
        groups.append(
            _Group(
                facets=sorted(order),
                shift={g: shift[g] - base for g in order},
                known=knowns[0] if knowns else None,
                root=root,
            )
        )
    return groups


def _facet_start(q: FloatArray, g: FloatArray) -> tuple[FloatArray, float] | None:
    """(n, n·a) of one facet from the null vector of the centred [P_q, γ] (n·P_q + γ n·a = c)."""
    if q.shape[0] < 4:
        return None
    M = np.column_stack([q, g])
    M = M - M.mean(axis=0)
    _, s, vt = np.linalg.svd(M, full_matrices=False)
    if s[-2] <= 1e-8 * s[0]:
        return None  # a double null space: this facet alone cannot tell n·a
    v = vt[-1]
    n = v[:3]
    norm = float(np.linalg.norm(n))
    if norm < 1e-8:
        return None
    n, s_j = n / norm, float(v[3] / norm)
    if s_j > 0:  # orient so that the beam approaches from outside: n·a < 0
        n, s_j = -n, -s_j
    return n, s_j


def _vec(v: FloatArray) -> str:
    k = int(np.argmax(np.abs(v)))
    v = -v if v[k] < 0 else v
    return "[" + ", ".join(f"{x:.3f}" for x in v) + "]"


def calibrate_probe_unknown_planes(
    measurements: Measurements,
    *,
    known: Artifact | None = None,
    gauge_blocks: Sequence[GaugeBlock] = (),
    method: str = "linear",
    loss: str = "linear",
    outlier_alpha: float = DEFAULT_OUTLIER_ALPHA,
    tolerance: float | None = None,
    t_nominal: ArrayLike = (0.0, 0.0, 0.0),
    a_start: ArrayLike | None = None,
    theta_max_deg: float | None = None,
) -> PlanesCalibration:
    """Calibrate a PLT probe and the facet planes together from readings alone.

    Parameters
    ----------
    measurements : Measurements
        PLT readings γ [mm] at quill positions P_q [mm] with facet ids.
    known : Artifact, optional
        Facets whose planes are known in the CMM frame (a subset of the measured facets).
        Each removes the translation gauge along its normal.
    gauge_blocks : sequence of GaugeBlock
        Gauge blocks: facet ``top`` is parallel to facet ``base``, ``length`` [mm] above it.
    method : {"linear", "unit"}
        ``"linear"``: a free (|a| is the reading scale); ``"unit"``: |a| = 1.
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Least squares or a robust loss.
    outlier_alpha : float
        Family-wise false-alarm rate of the outlier test.
    tolerance : float, optional
        Largest acceptable standard uncertainty of a measured point from the calibration, in
        the determined directions [mm] (default: 10 × the reading noise).
    t_nominal : array_like, shape (3,)
        The value given to t along the gauge directions [mm] (e.g. the probe's nominal offset
        from its drawing); the data say nothing about it there.
    a_start : array_like, shape (3,), optional
        Starting value of a; default: from each facet's algebraic fit n · P_q + γ (n · a) =
        const (the null vector of the centred [P_q, γ]).
    theta_max_deg : float, optional
        Largest allowed approach angle [deg]; steeper facets are warned about.

    Returns
    -------
    PlanesCalibration

    Raises
    ------
    InputError
        Unknown options, known or gauge-block facets without readings, conflicting references.
    DegenerateError
        A condition of the module docstring fails (named, with the fix).

    Notes
    -----
    Parameters after the gauge is removed: a (3, or 2 on |a| = 1), the components τ of t along
    the known normals' span B (t = (I − BBᵀ) t_nominal + B τ), and per free group of facets (a
    facet, or facets tied by gauge blocks) two tilt coordinates of n and an offset referenced
    at the group's centroid o (d = d' + n · o).  Gauss–Newton/Levenberg–Marquardt in these
    local coordinates; covariance s²(JᵀJ)⁻¹ or the sandwich form for a robust loss, mapped to
    (a, t) and to each plane's [n, d].

    Examples
    --------
    >>> from honed.probe.simulate import make_polyhedron, simulate_measurements
    >>> body = make_polyhedron(apex=(250.0, 180.0, -320.0))
    >>> t, a = np.array([32.0, -18.5, -95.0]), np.array([0.0, 0.0, -1.0])
    >>> rng = np.random.default_rng(0)
    >>> g = np.array([rng.permutation(np.linspace(-2, 2, 16)) for _ in range(3)])
    >>> m = simulate_measurements(body, t=t, a=a, gamma=g)
    >>> known = make_artifact([1], body.artifact.normal[:1], body.artifact.offset[:1])
    >>> cal = calibrate_probe_unknown_planes(m, known=known, t_nominal=t)
    >>> np.round(cal.a, 9) + 0.0, np.round(cal.t, 9) + 0.0
    (array([ 0.,  0., -1.]), array([ 32. , -18.5, -95. ]))
    >>> len(cal.gauge_freedoms), cal.gauge_directions.shape
    (1, (2, 3))
    """
    check_choice(method, _METHODS, name="method")
    check_choice(loss, LOSSES, name="loss")
    alpha = check_alpha(outlier_alpha)
    tol = check_tolerance(tolerance)
    theta_max = (
        None
        if theta_max_deg is None
        else check_positive(theta_max_deg, name="theta_max_deg", unit="deg")
    )
    t_nom = as_array(t_nominal, name="t_nominal", ndim=1)
    if t_nom.shape != (3,):
        raise InputError(f"t_nominal must have 3 components [mm]; got {t_nom.shape[0]}")
    blocks = list(gauge_blocks)
    for b in blocks:
        if not isinstance(b, GaugeBlock):
            raise InputError(
                "gauge_blocks must hold GaugeBlock objects (make_gauge_block(top, base, length))"
            )
    facets = np.unique(measurements.facet)
    known_ids: set[int] = set()
    known_plane: dict[int, tuple[FloatArray, float]] = {}
    if known is not None:
        for k, f in enumerate(known.facet):
            if int(f) not in set(int(x) for x in facets):
                raise InputError(
                    f"known facet {int(f)} has no readings; measure it or remove it from the "
                    "known planes"
                )
            known_ids.add(int(f))
            known_plane[int(f)] = (known.normal[k], float(known.offset[k]))
    groups = _groups(facets, known_ids, blocks)
    group_of = {f: gi for gi, grp in enumerate(groups) for f in grp.facets}
    # Known normals of every facet in a known group.
    fixed: dict[int, tuple[FloatArray, float]] = {}
    for grp in groups:
        if grp.known is not None:
            n_k, d_k = known_plane[grp.known]
            for f in grp.facets:
                fixed[f] = (n_k, d_k + grp.shift[f])
    free_groups = [gi for gi, grp in enumerate(groups) if grp.known is None]
    q, gam, fac = measurements.quill, measurements.gamma, measurements.facet
    n_read = measurements.n_points
    reading_group = np.array([group_of[int(f)] for f in fac])
    reading_shift = np.array([groups[group_of[int(f)]].shift[int(f)] for f in fac])

    # Condition 1: each free facet has at least three readings.
    for gi in free_groups:
        for f in groups[gi].facets:
            k = int(np.sum(fac == f))
            if k < 3:
                raise DegenerateError(
                    f"facet {f} has {k} reading(s); an unknown plane needs at least 3 (take 8 or "
                    "more, at several stand-offs, spread over the facet)"
                )

    # Gauge: span of the known normals.
    if fixed:
        Nk = np.array([fixed[f][0] for f in sorted(fixed)])
        _, sk, vk = np.linalg.svd(Nk)
        rk = int(np.sum(sk > 1e-8 * sk[0]))
    else:
        vk = np.eye(3)
        rk = 0
    B = vk[:rk].T  # (3, rk) determined directions
    Gd = vk[rk:].T  # (3, 3 - rk) gauge directions
    t_fixed = Gd @ (Gd.T @ t_nom)

    # --- which facets determine n·a (conditions 2 and 3), and the start of a ---------------
    starts: dict[int, tuple[FloatArray, float]] = {}
    constant: list[int] = []
    in_step: list[int] = []
    for f in facets:
        fi = int(f)
        sel = fac == f
        gj = gam[sel]
        if np.ptp(gj) <= 8 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(gj)))):
            constant.append(fi)
            continue
        if fi in fixed:
            n_f = fixed[fi][0]
            starts[fi] = (n_f, -float(np.polyfit(gj, q[sel] @ n_f, 1)[0]))
            continue
        est = _facet_start(q[sel], gj)
        if est is None:
            in_step.append(fi)
        else:
            starts[fi] = est
    good_normals = np.array([v[0] for v in starts.values()]).reshape(-1, 3)
    sv_good = np.linalg.svd(good_normals, compute_uv=False) if starts else np.zeros(1)
    if sv_good.shape[0] < 3 or sv_good[2] <= 1e-8 * sv_good[0]:
        listed = ", ".join(map(str, sorted(starts))) or "none"
        why = []
        if in_step:
            why.append(
                f"on facet(s) {', '.join(map(str, in_step))} the stand-off varies in step with "
                "the position (a scan at one quill height) or the targets lie on a line"
            )
        if constant:
            why.append(f"on facet(s) {', '.join(map(str, constant))} all readings are equal")
        reason = ("; " + "; ".join(why)) if why else ""
        raise DegenerateError(
            f"the facets whose readings determine n·a (facet(s) {listed}) do not have normals "
            f"spanning 3-D space, so a is not determined{reason}; measure at least three facets "
            "with independent normals on a grid of targets, each at two or more stand-offs"
        )
    if a_start is not None:
        a0 = as_array(a_start, name="a_start", ndim=1)
        if a0.shape != (3,) or np.linalg.norm(a0) == 0:
            raise InputError("a_start must be a nonzero 3-vector")
    else:
        ss = np.array([v[1] for v in starts.values()])
        a0 = np.linalg.lstsq(good_normals, ss, rcond=None)[0]
    if method == "unit":
        a0 = a0 / np.linalg.norm(a0)
    # τ from the known facets (linear given a0).
    if rk:
        rows, rhs = [], []
        for f, (n_f, d_f) in fixed.items():
            sel = fac == f
            rows.append(np.tile(n_f @ B, (int(sel.sum()), 1)))
            rhs.append(d_f - (q[sel] + t_fixed + gam[sel, None] * a0) @ n_f)
        tau0 = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    else:
        tau0 = np.zeros(0)
    t0 = t_fixed + B @ tau0
    P0 = q + t0 + gam[:, None] * a0
    origins: dict[int, FloatArray] = {}
    group_start: list[FloatArray] = []
    for gi in free_groups:
        grp = groups[gi]
        sel = reading_group == gi
        # Normal: orthogonal plane fit of the facet with most readings.
        counts = {f: int(np.sum(fac == f)) for f in grp.facets}
        main = max(counts, key=lambda f: counts[f])
        pts = P0[fac == main]
        centred = pts - pts.mean(axis=0)
        n_g = np.linalg.svd(centred, full_matrices=False)[2][-1]
        if n_g @ a0 > 0:
            n_g = -n_g
        o = P0[sel].mean(axis=0)
        origins[gi] = o
        d_prime = float(np.mean((P0[sel] - o) @ n_g - reading_shift[sel]))
        group_start.append(np.concatenate([n_g, [d_prime]]))
    x0 = np.concatenate([a0, tau0, *group_start]) if group_start else np.concatenate([a0, tau0])

    na_local = 3 if method == "linear" else 2
    p = na_local + rk + 3 * len(free_groups)
    base_g = 3 + rk  # index of the first group in the state

    def unpack(x: FloatArray) -> tuple[FloatArray, FloatArray, list[FloatArray], list[float]]:
        a = x[:3]
        t = t_fixed + B @ x[3 : 3 + rk]
        normals, offs = [], []
        for k in range(len(free_groups)):
            v = x[base_g + 4 * k : base_g + 4 * k + 4]
            normals.append(v[:3])
            offs.append(float(v[3]))
        return a, t, normals, offs

    def fun(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        a, t, normals, offs = unpack(x)
        P = q + t + gam[:, None] * a
        r = np.empty(n_read)
        J = np.zeros((n_read, p))
        Ea = _tangent_basis(a / np.linalg.norm(a)) if method == "unit" else np.eye(3)
        for f in facets:
            sel = fac == f
            gi = group_of[int(f)]
            if int(f) in fixed:
                n_f, d_f = fixed[int(f)]
                r[sel] = P[sel] @ n_f - d_f
            else:
                k = free_groups.index(gi)
                n_f = normals[k]
                o = origins[gi]
                r[sel] = (P[sel] - o) @ n_f - offs[k] - reading_shift[sel]
                E = _tangent_basis(n_f)
                col = na_local + rk + 3 * k
                J[sel, col : col + 2] = (P[sel] - o) @ E
                J[sel, col + 2] = -1.0
            J[sel, :na_local] = gam[sel, None] * (n_f @ Ea)
            if rk:
                J[sel, na_local : na_local + rk] = n_f @ B
        return r, J

    def update(x: FloatArray, step: FloatArray) -> FloatArray:
        out = x.copy()
        a = x[:3]
        if method == "unit":
            a_new = a + _tangent_basis(a / np.linalg.norm(a)) @ step[:2]
            out[:3] = a_new / np.linalg.norm(a_new)
        else:
            out[:3] = a + step[:3]
        out[3 : 3 + rk] = x[3 : 3 + rk] + step[na_local : na_local + rk]
        for k in range(len(free_groups)):
            i0 = base_g + 4 * k
            j0 = na_local + rk + 3 * k
            n_f = x[i0 : i0 + 3]
            n_new = n_f + _tangent_basis(n_f) @ step[j0 : j0 + 2]
            out[i0 : i0 + 3] = n_new / np.linalg.norm(n_new)
            out[i0 + 3] = x[i0 + 3] + step[j0 + 2]
        return out

    magnitude = max(1.0, float(np.max(np.abs(q))))
    floor = ROUNDING_RTOL * magnitude
    ls = fit_m_estimator(fun, update, x0, loss="linear")
    _check_rank(ls.jacobian, ls.x, facets, fac, fixed, free_groups, groups, group_of, na_local, rk)
    if loss == "linear":
        fit = ls
    else:
        # The joint problem is not convex: gross errors can pull the least-squares planes into
        # another basin, so the M-estimate starts from a least-squares fit to the readings
        # that every facet's least-median-of-squares fit accepts.
        inliers = _lmeds_inliers(q, gam, fac, fixed, floor=floor)
        fit = fit_m_estimator(
            fun,
            update,
            ls.x,
            loss=loss,
            scale_floor=floor,
            initial_weights=inliers.astype(float),
        )
    x = fit.x
    a, t, normals, offs = unpack(x)
    dof = n_read - p
    messages: list[str] = []
    if dof <= 0:
        messages.append(
            warn(
                f"{n_read} readings leave no residual degrees of freedom for {p} parameters; the "
                "uncertainties are unknown (take more readings)"
            )
        )
    cov_local, sigma, cov_type = covariance_of_fit(fit, dof=dof)
    # Local -> (a, t) and per-group [n, d].
    Ea = _tangent_basis(a / np.linalg.norm(a)) if method == "unit" else np.eye(3)
    T_at = np.zeros((6, p))
    T_at[:3, :na_local] = Ea
    if rk:
        T_at[3:, na_local : na_local + rk] = B
    cov_at = T_at @ cov_local @ T_at.T
    t_cov_det = cov_at[3:, 3:].copy()
    undetermined = np.any(np.abs(Gd) > 1e-9, axis=1) if Gd.size else np.zeros(3, dtype=bool)
    cov = cov_at.copy()
    for i in np.flatnonzero(undetermined):
        cov[3 + i, :] = np.nan
        cov[:, 3 + i] = np.nan
    stderr = np.sqrt(np.clip(np.diag(cov_at), 0.0, None))
    stderr[3:][undetermined] = np.nan
    scale = float(np.linalg.norm(a))
    a_hat = a / scale
    scale_stderr = (
        0.0 if method == "unit" else float(np.sqrt(max(float(a_hat @ cov_at[:3, :3] @ a_hat), 0.0)))
    )
    if not fit.converged:
        messages.append(
            warn(
                f"the {loss} fit with unknown planes did not converge in {fit.iterations} "
                "iterations; check the readings or give a_start"
            )
        )
    # Planes.
    residuals = fit.residuals
    planes: list[EstimatedPlane] = []
    for f in facets:
        fi = int(f)
        sel = fac == f
        gi = group_of[fi]
        grp = groups[gi]
        if grp.known is not None:
            n_f, d_f = fixed[fi]
            cov4 = np.zeros((4, 4))
            role = "known" if fi == grp.known else f"tied to known facet {grp.known}"
        else:
            k = free_groups.index(gi)
            n_f = normals[k]
            o = origins[gi]
            d_f = offs[k] + float(n_f @ o) + grp.shift[fi]
            j0 = na_local + rk + 3 * k
            E = _tangent_basis(n_f)
            T = np.zeros((4, p))
            T[:3, j0 : j0 + 2] = E
            T[3, j0 : j0 + 2] = o @ E
            T[3, j0 + 2] = 1.0
            cov4 = T @ cov_local @ T.T
            if len(grp.facets) == 1:
                role = "unknown"
            elif grp.shift[fi] > 0:
                role = "gauge block top"
            elif fi == grp.root:
                role = "gauge block base"
            else:
                role = "tied by gauge blocks"
        se4 = np.sqrt(np.clip(np.diag(cov4), 0.0, None))
        planes.append(
            EstimatedPlane(
                facet=fi,
                role=role,
                normal=np.asarray(n_f, dtype=float),
                offset=float(d_f),
                normal_stderr=se4[:3],
                offset_stderr=float(se4[3]),
                covariance=cov4,
                n_points=int(sel.sum()),
                residual_rms=float(np.sqrt(np.mean(residuals[sel] ** 2))),
            )
        )
    theta = {
        pl.facet: float(np.degrees(np.arccos(np.clip(-(pl.normal @ a_hat), -1, 1))))
        for pl in planes
    }
    facet_stats = tuple(
        FacetStats(
            facet=pl.facet,
            n_points=pl.n_points,
            residual_rms=pl.residual_rms,
            residual_range=float(np.ptp(residuals[fac == pl.facet])),
            approach_angle_deg=theta[pl.facet],
            sensitivity=float(abs(pl.normal @ a)),  # Eq. (16)
            gamma_min=float(np.min(gam[fac == pl.facet])),
            gamma_max=float(np.max(gam[fac == pl.facet])),
        )
        for pl in planes
    )
    back = [f for f, th in theta.items() if th >= 90.0]
    if back:
        messages.append(
            warn(
                f"facet(s) {', '.join(map(str, back))} face away from the beam (approach angle "
                ">= 90 deg); check the known normals (they must point out of the material)"
            )
        )
    if theta_max is not None:
        steep = [f for f, th in theta.items() if theta_max < th < 90.0]
        if steep:
            messages.append(
                warn(
                    f"approach angle on facet(s) {', '.join(map(str, steep))} exceeds θ_max = "
                    f"{theta_max:g} deg (largest {max(theta[f] for f in steep):.2f} deg); the "
                    "probe is outside its specification there (Smith & Zheng, Sec. 8)"
                )
            )
    # Gauge statement.
    freedoms = []
    if Gd.shape[1]:
        dirs = "; ".join(_vec(Gd[:, k]) for k in range(Gd.shape[1]))
        freedoms.append(
            f"translation of t together with every unknown plane (d_j + n_j·v) along "
            f"{Gd.shape[1]} direction(s) {dirs}: fixed at t_nominal there, so t_"
            + ", t_".join("xyz"[i] for i in np.flatnonzero(undetermined))
            + " are not determined (give known facets whose normals span these directions)"
        )
    else:
        freedoms.append("none: the known facets' normals span 3-D space, so t is determined")
    # Diagnostics and conditioning (in the determined directions).
    diag = residual_checks(fit, sigma=sigma, dof=dof, alpha=alpha, floor=floor)
    outliers = outlier_records(diag, residuals, fit.weights, facets=fac)
    if outliers:
        messages.append(warn(outlier_message(outliers, diag, loss=loss, what="reading")))
    cov_det = cov_at.copy()
    g_lo, g_hi = float(np.min(gam)), float(np.max(gam))
    u_point, direction = point_uncertainty(cov_det, g_lo, g_hi)
    normal_of = np.array([next(pl.normal for pl in planes if pl.facet == int(f)) for f in fac])
    J_at = np.hstack([gam[:, None] * normal_of, normal_of])  # Eq. (4) with the fitted planes
    gbar = float(np.mean(gam))
    J_mid = J_at.copy()
    J_mid[:, :3] -= gbar * J_at[:, 3:]
    kappa, kappa_mid = _kappa(J_at), _kappa(J_mid)
    sv_full = np.asarray(
        np.linalg.svd(fit.jacobian / _norms(fit.jacobian), compute_uv=False), dtype=float
    )
    text, limit, amplification = conditioning_message(
        u_point=u_point,
        direction=direction,
        sigma=sigma,
        tolerance=tol,
        kappa=kappa_mid,
        fix=(
            "vary the stand-off at fixed targets on every facet, widen the γ range and the "
            "spread of facet normals, or add known facets"
        ),
    )
    if text is not None:
        messages.append(warn(text))
    M = np.hstack([gbar * np.eye(3), np.eye(3)])
    t_mid = t + gbar * a
    t_mid_stderr = np.sqrt(np.clip(np.diag(M @ cov_at @ M.T), 0.0, None))
    t_mid_stderr[undetermined] = np.nan
    return PlanesCalibration(
        method=method,
        t=t,
        a=a,
        scale=scale,
        scale_stderr=scale_stderr,
        t_stderr=stderr[3:],
        a_stderr=stderr[:3],
        covariance=cov,
        t_reference="quill",
        gamma_reference=0.0,
        t_mid=t_mid,
        t_mid_stderr=t_mid_stderr,
        rank=int(np.sum(sv_full > PLANES_RANK_RTOL * sv_full[0])),
        singular_values=sv_full,
        condition_number=kappa,
        condition_number_mid=kappa_mid,
        gram=J_at.T @ J_at,
        residuals=residuals,
        residual_rms=float(np.sqrt(np.mean(residuals**2))),
        residual_stderr=float(np.sqrt(residuals @ residuals / dof)) if dof > 0 else float("nan"),
        dof=dof,
        n_points=n_read,
        facets=facet_stats,
        iterations=fit.iterations,
        warnings=tuple(messages),
        artifact="unknown-planes",
        loss=loss,
        covariance_type=cov_type,
        robust_scale=fit.scale,
        leverage=diag.leverage,
        studentized_residuals=diag.studentized,
        weights=fit.weights,
        reading_facets=fac.copy(),
        outliers=outliers,
        outlier_alpha=alpha,
        outlier_critical=diag.critical,
        outlier_statistic=diag.statistic,
        point_uncertainty=u_point,
        noise_amplification=amplification,
        tolerance=limit,
        converged=fit.converged,
        planes=tuple(planes),
        gauge_directions=Gd.T.copy(),
        determined_directions=B.T.copy(),
        gauge_freedoms=tuple(freedoms),
        t_nominal=t_nom.copy(),
        t_covariance_determined=t_cov_det,
        n_parameters=p,
    )


def _lmeds_inliers(
    q: FloatArray,
    gam: FloatArray,
    fac: NDArray[np.int64],
    fixed: dict[int, tuple[FloatArray, float]],
    *,
    floor: float,
    max_subsets: int = 500,
) -> NDArray[np.bool_]:
    """Readings accepted by each facet's least-median-of-squares fit (Rousseeuw 1984).

    A facet's readings satisfy n · P_q + γ (n · a) = c: four unknowns up to scale for an
    unknown facet, two ((n · a, c) with n given) for a known one.  Every minimal subset (or
    ``max_subsets`` random ones, seeded by the data size) gives a candidate from the null
    vector of [P_q, γ, 1] (or [n · P_q, γ, 1]), and the candidate with the smallest h-th
    squared residual wins (Rousseeuw's h = ⌊k/2⌋ + ⌊(p+1)/2⌋: a facet of twelve readings may
    carry four gross errors), provided the readings it keeps determine the facet about as well
    as all of them (no candidate fitting, say, only the readings at one stand-off).  Readings within 2.5
    robust standard deviations of it are accepted (Rousseeuw & Leroy 1987, Eq. 5.1.2).  Facets with
    fewer than p + 2 readings keep all of theirs; ``floor`` [mm] keeps the scale above the
    rounding level of exact data.
    """
    from itertools import combinations
    from math import comb

    keep = np.ones(fac.shape[0], dtype=bool)
    rng = np.random.default_rng(fac.shape[0])
    for f in np.unique(fac):
        idx = np.flatnonzero(fac == f)
        k = idx.shape[0]
        known_facet = int(f) in fixed
        size = 2 if known_facet else 4  # unknowns up to scale: (s, c) or (n, s, c)
        if k < size + 2:
            continue
        if known_facet:
            M = np.column_stack([q[idx] @ fixed[int(f)][0], gam[idx], np.ones(k)])
            lead = 1
        else:
            M = np.column_stack([q[idx], gam[idx], np.ones(k)])
            lead = 3
        M[:, :-1] -= M[:, :-1].mean(axis=0)
        if comb(k, size) <= max_subsets:
            subsets = np.array(list(combinations(range(k), size)))
        else:
            subsets = np.array(
                [rng.choice(k, size=size, replace=False) for _ in range(max_subsets)]
            )
        V = np.linalg.svd(M[subsets], full_matrices=True)[2][:, -1, :]  # null vectors
        norms = np.linalg.norm(V[:, :lead], axis=1)
        ok = norms > 1e-12
        if not np.any(ok):
            continue
        V = V[ok] / norms[ok, None]
        h = k // 2 + (size + 1) // 2  # Rousseeuw's h: a facet may carry several outliers
        R2 = (M @ V.T) ** 2
        qh = np.partition(R2, h - 1, axis=0)[h - 1]
        full = _spread(M[:, :-1])
        chosen = None
        for j in np.argsort(qh)[:25]:
            sc = max(lms_scale(float(qh[j]), k, h, size), floor)
            acc = np.sqrt(R2[:, j]) <= 2.5 * sc
            # The kept readings must determine the facet about as well as all of them (no
            # candidate fitting, say, only the readings at one stand-off).
            if int(acc.sum()) >= size + 1 and (
                _spread(M[acc, :-1] - M[acc, :-1].mean(axis=0)) >= 0.01 * full
            ):
                chosen = (float(qh[j]), V[j])
                break
        if chosen is None:
            continue
        best, best_v = chosen
        scale = max(lms_scale(best, k, h, size), floor)
        accepted = np.abs(M @ best_v) <= 2.5 * scale
        if int(np.sum(accepted)) >= size + 1:
            keep[idx] = accepted
    return keep


def _spread(M: FloatArray) -> float:
    """Second-smallest over largest singular value of the column-equilibrated, centred M.

    The readings of a facet satisfy one linear relation (the plane with n·a), so M has one
    (near-)null direction; the next singular value says how well they determine it.
    """
    norms = np.linalg.norm(M, axis=0)
    s = np.linalg.svd(M / np.where(norms > 0, norms, 1.0), compute_uv=False)
    return float(s[-2] / s[0]) if s.size >= 2 and s[0] > 0 else 0.0


def _kappa(M: FloatArray) -> float:
    sv = np.linalg.svd(M, compute_uv=False)
    return float(sv[0] ** 2 / sv[-1] ** 2) if sv[-1] > 0 else float("inf")


def _norms(J: FloatArray) -> FloatArray:
    norms = np.linalg.norm(J, axis=0)
    return np.where(norms > 0, norms, 1.0)


def _check_rank(
    J: FloatArray,
    x: FloatArray,
    facets: NDArray[np.int64],
    fac: NDArray[np.int64],
    fixed: dict[int, tuple[FloatArray, float]],
    free_groups: list[int],
    groups: list[_Group],
    group_of: dict[int, int],
    na_local: int,
    rk: int,
) -> None:
    """Conditions 2 and 3 at the least-squares solution (see the module docstring)."""
    base_g = 3 + rk
    normals = []
    for f in facets:
        if int(f) in fixed:
            normals.append(fixed[int(f)][0])
        else:
            k = free_groups.index(group_of[int(f)])
            normals.append(x[base_g + 4 * k : base_g + 4 * k + 3])
    N = np.array(normals)
    sv_n = np.linalg.svd(N, compute_uv=False)
    if sv_n.shape[0] < 3 or sv_n[2] <= 1e-8 * sv_n[0]:
        raise DegenerateError(
            "the normals of the measured facets do not span 3-D space, so a (and t) along their "
            "common perpendicular are not determined; measure at least three facets with "
            "linearly independent normals"
        )
    norms = _norms(J)
    _, s, vt = np.linalg.svd(J / norms, full_matrices=False)
    if s[-1] > PLANES_RANK_RTOL * s[0]:
        return
    null = vt[-1] / norms
    null /= np.linalg.norm(null)
    a_part = null[:na_local]
    tilt_facets = []
    for k, gi in enumerate(free_groups):
        j0 = na_local + rk + 3 * k
        if np.linalg.norm(null[j0 : j0 + 3]) > 1e-3:
            tilt_facets.extend(groups[gi].facets)
    shown = ", ".join(f"{v:.3g}" for v in s[-3:])
    if np.linalg.norm(a_part) > 1e-3 and tilt_facets:
        listed = ", ".join(map(str, sorted(tilt_facets)))
        raise DegenerateError(
            f"the readings do not determine a: on facet(s) {listed} the stand-off varies in step "
            "with the position on the facet (as in a scan at one quill height), so tilting those "
            "planes absorbs a change of a; vary the stand-off at fixed targets (move the quill "
            "along the beam) or give those planes as known"
        )
    raise DegenerateError(
        "the unknown-plane calibration is numerically rank deficient after the gauge is removed "
        f"(smallest equilibrated singular values {shown}); vary the stand-off at fixed targets on "
        "more facets and spread the facet normals"
    )

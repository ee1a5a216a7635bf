"""Hone radius of a cutting edge from a measured profile.

Two methods:

``method="global"`` (default)
    One tangent-continuous line–arc–line model -- a wedge of angle β whose apex is rounded by a
    circular arc of radius r tangent to both faces -- fitted to *all* points of the profile
    with a robust loss (Huber, then Tukey's bisquare).  There is no threshold that separates
    the faces from the hone.  Parameters: arc centre (cx, cz), r, bisector direction φ and
    β.  The start comes from robust straight-line fits to the outer quarters of the profile
    (the faces) and an algebraic (Kasa) circle through the points that leave both lines; a
    damped Gauss–Newton (Levenberg–Marquardt) iteration runs on many profiles at once
    (:func:`measure_edge_radii`, numerics in :mod:`honed.edge._fit`), each profile until its
    own convergence test is met, with further starts for profiles that do not converge or
    fall into a false minimum (collapsed radius, many rejected points).
``method="segmented"``
    The classic procedure of commercial edge-measurement software and most of the
    literature: fit the two faces, cut the hone out where the profile leaves them by more
    than a threshold, fit a circle to the hone points (:func:`honed.geometry.fit_circle`).

Residuals: ``"vertical"`` (height maps: only z is noisy, the model is z(x); an
orthogonal-distance fit to such data is biased) or ``"orthogonal"`` (contours).

Asymmetric hones.  A real hone need not be circular: Denkena's form factors describe it by
the distances Sγ and Sα from the sharp (ideal) apex to the points where the profile leaves
the rake and flank faces, K = Sγ/Sα, S̄ = (Sγ + Sα)/2 and Δr, the distance from the sharp
apex to the profile along the bisector.  Both methods report them: ``global`` by fitting a
conic hone (a rational quadratic Bézier, exactly circular at K = 1) between the fitted
faces; ``segmented`` from the separation points.  ``radius_um`` is always the radius of the
best-fitting circular arc (``radius_definition`` says so); for K ≠ 1 read the form factors.

No radius.  A fit that cannot support a radius says so instead of returning a number:
``radius_um`` (and the quantities derived from the hone) are NaN -- ``null`` in JSON --,
``converged`` is False and ``reason`` names why (see :data:`NO_RADIUS_REASONS` and
``docs/edge-radius.md``).

References
----------
Schimmel, R. J., Manjunathaiah, J., Endres, W. J., 2000, "Edge Radius Variability and Force
Measurement Considerations", J. Manuf. Sci. Eng. 122.
Denkena, B., Biermann, D., 2014, "Cutting edge geometries", CIRP Annals 63(2), pp. 631-653.
doi:10.1016/j.cirp.2014.05.009
Wyen, C.-F., Jaeger, D., Wegener, K., 2013, "Influence of cutting edge radius on surface
integrity and burr formation in milling titanium", Int. J. Adv. Manuf. Technol. 67, pp.
589-599 (the line–circle–line fit of edge profiles). doi:10.1007/s00170-012-4507-3
Huber, P. J., Ronchetti, E. M., 2009, *Robust Statistics*, 2nd ed., Wiley, Sec. 7.6
(covariance of M-estimates). doi:10.1002/9780470434697
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from itertools import islice
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import as_rng, check_choice, warn
from honed.edge import _fit
from honed.edge._fit import COARSE_POINTS, STEP_TOL
from honed.edge.profile import Profile
from honed.errors import DegenerateError, HonedError, InputError

__all__ = [
    "EDGE_METHODS",
    "EDGE_RESIDUALS",
    "EdgeRadius",
    "iter_edge_radii",
    "measure_edge_radii",
    "measure_edge_radius",
]

EDGE_METHODS = ("global", "segmented")
EDGE_RESIDUALS = ("vertical", "orthogonal")

MIN_POINTS = 12
"""Fewest valid points a profile must have for a radius fit."""

PLAUSIBLE_RADIUS_UM = (0.1, 2000.0)
"""Radii outside this range [µm] are taken as a unit mistake (mm read as µm or back)."""

N_ARC_MIN = 10
"""Fewest points with weight on the hone arc for a radius (``docs/edge-radius.md``)."""

HONE_SNR_MIN = 10.0
"""Least hone signal-to-noise Δr·sqrt(n_arc)/noise for a radius (``docs/edge-radius.md``)."""

CONCAVE_T = 3.0
"""The hone is concave when the data over its middle curve upward with t > 3."""

NO_RADIUS_REASONS = {
    "concave_hone": "the profile curves upward (concave or notched) where the hone should be",
    "no_hone_points": f"fewer than {N_ARC_MIN} points lie on the hone arc: no hone, or one "
    "sharper than the sampling resolves",
    "unresolved_radius": "the hone does not rise above the noise: signal-to-noise "
    f"Δr·sqrt(n_arc)/noise below {HONE_SNR_MIN:g}",
}
"""Why a result has no radius (``EdgeRadius.reason``)."""

CHUNK_SIZE = 256
"""Profiles fitted together by default (memory about 1.5 kB × points per profile each)."""

__all__ += [
    "CHUNK_SIZE",
    "COARSE_POINTS",
    "CONCAVE_T",
    "HONE_SNR_MIN",
    "MIN_POINTS",
    "NO_RADIUS_REASONS",
    "N_ARC_MIN",
    "PLAUSIBLE_RADIUS_UM",
    "STEP_TOL",
]

_MAD = _fit.MAD

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class EdgeRadius(Result):
    """Hone radius and edge geometry of one profile (lengths [µm], angles [deg]).

    Attributes
    ----------
    radius_um, radius_stderr_um : float
        Radius r of the circular hone and its standard error.
    center_um, center_stderr_um : ndarray (2,)
        Arc centre (x, z) and its standard errors.
    apex_um : ndarray (2,)
        The sharp (ideal) apex: the intersection of the two faces.
    tangent_points_um : ndarray (2, 2)
        Where the arc meets the rake face (row 0) and the flank face (row 1).
    bisector_deg : float
        Direction the edge points to (90 = straight up).
    wedge_angle_deg, wedge_angle_stderr_deg : float
        Wedge angle β between the faces and its standard error.
    arc_span_deg : float
        Angle the hone arc spans, 180 - β.
    delta_r_um, s_gamma_um, s_alpha_um, s_bar_um, k_factor : float
        Denkena's form factors: Δr, Sγ (rake side), Sα (flank side), S̄ = (Sγ+Sα)/2, K = Sγ/Sα.
    s_gamma_stderr_um, s_alpha_stderr_um, k_factor_stderr : float
        Their standard errors (NaN when not available, e.g. segmented method).
    fit_rms_um : float
        RMS residual of the inliers (robust weight > 0).
    noise_um : float
        Robust (MAD) scale of the residuals, the estimated measurement noise.
    n_points, n_used, n_outliers, n_dropouts, n_arc : int
        Points in the profile, points that carry weight in the fit, points rejected as
        outliers (zero weight), dropouts (NaN heights), points on the hone (global: between
        the separation points of the conic hone and within 4.685 × noise, or 0.1 % of S, of
        it; segmented: with weight on the circle's arc).
    hone_snr : float
        Signal-to-noise of the hone, Δr·sqrt(n_arc)/noise.
    converged : bool
        Whether the iteration met its convergence test and the profile supports a radius.
    iterations : int
        Levenberg–Marquardt iterations, all stages and starts.
    reason : str or None
        Why there is no radius (:data:`NO_RADIUS_REASONS`): ``"concave_hone"``,
        ``"no_hone_points"`` or ``"unresolved_radius"``; None when there is one.  Without
        a radius, ``radius_um`` and everything derived from the hone (centre, tangent points,
        arc span, Δr, Sγ, Sα, S̄, K and their standard errors, the centre and radius part of
        ``covariance``) are NaN, ``converged`` is False and the warnings say why; the wedge
        (apex, bisector, wedge angle) is still reported.
    method, residual, radius_definition, form_factor_method, rake_side, source : str
    covariance : ndarray (5, 5)
        Covariance of (cx [µm], cz [µm], r [µm], bisector [deg], β [deg]) (global) or of
        (cx, cz, r) padded with NaN (segmented).
    residuals, weights : ndarray (n,)
        Residuals [µm] (vertical or orthogonal, NaN at dropouts) and robust weights; not
        part of ``to_dict()``.
    warnings : tuple of str
    """

    radius_um: float
    radius_stderr_um: float
    center_um: FloatArray
    center_stderr_um: FloatArray
    apex_um: FloatArray
    tangent_points_um: FloatArray
    bisector_deg: float
    wedge_angle_deg: float
    wedge_angle_stderr_deg: float
    arc_span_deg: float
    delta_r_um: float
    s_gamma_um: float
    s_alpha_um: float
    s_bar_um: float
    k_factor: float
    s_gamma_stderr_um: float
    s_alpha_stderr_um: float
    k_factor_stderr: float
    fit_rms_um: float
    noise_um: float
    n_points: int
    n_used: int
    n_outliers: int
    n_dropouts: int
    n_arc: int
    hone_snr: float
    converged: bool
    iterations: int
    reason: str | None
    method: str
    residual: str
    radius_definition: str
    form_factor_method: str
    rake_side: str
    source: str
    covariance: FloatArray
    residuals: FloatArray
    weights: FloatArray
    warnings: tuple[str, ...] = ()

    _exclude_from_dict: ClassVar[tuple[str, ...]] = ("residuals", "weights")

    _units = {
        "length": "um",
        "angle": "deg",
        "covariance": "um, um, um, deg, deg",
        "k_factor": "1",
    }

    def summary(self) -> str:
        """A few lines of text for the terminal."""
        head = (
            f"{self.source or 'profile'}: r = {self.radius_um:.3f} ± {self.radius_stderr_um:.3f} µm"
            if self.reason is None
            else f"{self.source or 'profile'}: no radius ({self.reason})"
        )
        lines = [
            f"{head} ({self.method}, {self.residual} residuals)",
            f"  wedge angle β = {self.wedge_angle_deg:.2f} ± {self.wedge_angle_stderr_deg:.2f}°,"
            f" arc span {self.arc_span_deg:.1f}°, bisector {self.bisector_deg:.2f}°",
            f"  Δr = {self.delta_r_um:.3f} µm, Sγ = {self.s_gamma_um:.3f} µm,"
            f" Sα = {self.s_alpha_um:.3f} µm, K = {self.k_factor:.3f}, S̄ = {self.s_bar_um:.3f} µm",
            f"  fit rms {self.fit_rms_um:.4f} µm, noise {self.noise_um:.4f} µm,"
            f" {self.n_used}/{self.n_points} points used, {self.n_outliers} outliers,"
            f" {self.n_dropouts} dropouts, converged: {'yes' if self.converged else 'NO'}",
        ]
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def model_curve(self, extent_um: float | None = None, *, n_arc: int = 181) -> FloatArray:
        """Polyline (k, 2) [µm] of the fitted line–arc–line model, rake face first.

        Parameters
        ----------
        extent_um : float, optional
            Length of each face drawn beyond its tangent point [µm]; default 3 r (without a
            radius: the sharp wedge, faces of 20 µm from the apex).
        n_arc : int
            Points on the arc.
        """
        if self.reason is not None:  # no hone: the sharp wedge of the fitted faces
            length = 20.0 if extent_um is None else float(extent_um)
            phi, half = math.radians(self.bisector_deg), math.radians(self.wedge_angle_deg) / 2
            apex_pt = np.asarray(self.apex_um, dtype=float)
            ends = [
                apex_pt - length * np.array([math.cos(phi + s * half), math.sin(phi + s * half)])
                for s in (-1.0, 1.0)
            ]
            rake_first = ends[::-1] if self.rake_side == "left" else ends
            return np.vstack([rake_first[0], apex_pt, rake_first[1]])
        length = 3.0 * self.radius_um if extent_um is None else float(extent_um)
        c = np.asarray(self.center_um, dtype=float)
        t_rake, t_flank = self.tangent_points_um[0], self.tangent_points_um[1]
        a_rake = math.atan2(t_rake[1] - c[1], t_rake[0] - c[0])
        a_flank = math.atan2(t_flank[1] - c[1], t_flank[0] - c[0])
        span = (a_rake - a_flank) % (2.0 * math.pi)
        if span > math.pi:  # rake on the clockwise side (rake_side="right")
            span -= 2.0 * math.pi
        angles = a_flank + np.linspace(span, 0.0, n_arc)
        arc = c + self.radius_um * np.column_stack([np.cos(angles), np.sin(angles)])
        apex = np.asarray(self.apex_um, dtype=float)

        def away(t: FloatArray) -> FloatArray:
            d = t - apex
            norm = float(np.hypot(*d))
            return d / norm if norm > 0 else d

        start = t_rake + length * away(t_rake)
        end = t_flank + length * away(t_flank)
        return np.vstack([start, arc, end])


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def _check_profile(profile: Profile) -> None:
    if not isinstance(profile, Profile):
        raise InputError(
            f"expected a honed.edge.Profile (use make_profile(x, z)); got {type(profile).__name__}"
        )
    if profile.n_points == 0:
        where = f" {profile.source}" if profile.source else ""
        raise InputError(f"the profile{where} is empty; give at least {MIN_POINTS} points")
    n_valid = profile.n_valid
    if n_valid < MIN_POINTS:
        where = f" {profile.source}" if profile.source else ""
        if n_valid == 0:
            raise InputError(
                f"the profile{where} has no valid heights (all {profile.n_points} points are "
                "dropouts); check the scan"
            )
        raise InputError(
            f"the profile{where} is too short for a radius fit: {n_valid} valid "
            f"point(s), need at least {MIN_POINTS}; scan a longer section across the edge"
        )


def _no_edge(profile: Profile) -> DegenerateError:
    where = f" {profile.source}" if profile.source else ""
    return DegenerateError(
        f"no edge is visible in the profile{where}: its outer parts do not form a wedge pointing "
        "up (the profile looks like a single line, a groove, or a face is hidden); scan across "
        "the edge with both faces in view"
    )


def _check_options(method: str, residual: str, rake_side: str, chunk_size: int) -> int:
    check_choice(method, EDGE_METHODS, name="method")
    check_choice(residual, EDGE_RESIDUALS, name="residual")
    check_choice(rake_side, ("left", "right"), name="rake_side")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer):
        raise InputError(f"chunk_size must be a whole number of profiles; got {chunk_size!r}")
    if not 1 <= int(chunk_size) <= 100_000:
        raise InputError(
            f"chunk_size={int(chunk_size)} is outside 1-100000 profiles (a chunk needs about "
            "1.5 kB per point of each of its profiles); choose a few hundred"
        )
    return int(chunk_size)


def measure_edge_radii(
    profiles: Iterable[Profile],
    *,
    method: str = "global",
    residual: str = "vertical",
    rake_side: str = "left",
    chunk_size: int = CHUNK_SIZE,
    keep_residuals: bool = True,
    rng: np.random.Generator | int | None = None,
) -> list[EdgeRadius]:
    """Measure the hone radius of many profiles; the global fit runs on them in blocks.

    This is the batch entry point (for scans along an edge, whole studies, and the chunks of
    :mod:`honed.parallel`): the ``global`` method stacks ``chunk_size`` profiles of similar
    length at a time and runs one vectorized robust Levenberg–Marquardt iteration over them,
    every profile stopping by its own convergence test.  Each profile's result -- every field,
    bit for bit -- is the same as :func:`measure_edge_radius` gives it alone, whatever other
    profiles share its batch, in whatever order and chunk size.

    Parameters
    ----------
    profiles : iterable of Profile
        Profiles [µm] (see :func:`honed.edge.profile.make_profile`); all are checked before
        any is fitted.
    method, residual, rake_side, rng
        As for :func:`measure_edge_radius`.
    chunk_size : int
        Profiles fitted together (1-100000; memory about 1.5 kB × chunk_size × points per
        profile); it changes the speed, never the results.  Parallelism belongs to
        :mod:`honed.parallel`, which hands this function a block of profiles per task
        (threads do not help: the small array operations hold the GIL).
    keep_residuals : bool
        Keep each result's per-point ``residuals`` and ``weights`` (16 bytes a point); with
        False they are empty arrays, for batches too large to hold them.

    Returns
    -------
    list of EdgeRadius
        In the order of ``profiles``.

    Raises
    ------
    InputError, DegenerateError
        As for :func:`measure_edge_radius`, for the first profile that fails.

    See Also
    --------
    iter_edge_radii : the same, streamed: bounded memory for any number of profiles.

    Examples
    --------
    >>> from honed.edge.synthetic import synthesize_edge_profile
    >>> profs = [synthesize_edge_profile(radius_um=r, noise_um=0.05, rng=i)[0]
    ...          for i, r in enumerate([20.0, 40.0])]
    >>> [round(e.radius_um) for e in measure_edge_radii(profs)]
    [20, 40]
    """
    size = _check_options(method, residual, rake_side, chunk_size)
    as_rng(rng)
    items = list(profiles)
    for prof in items:
        _check_profile(prof)
    return list(
        _stream(
            items,
            method=method,
            residual=residual,
            rake_side=rake_side,
            chunk_size=size,
            keep_residuals=keep_residuals,
            checked=True,
        )
    )


def iter_edge_radii(
    profiles: Iterable[Profile],
    *,
    method: str = "global",
    residual: str = "vertical",
    rake_side: str = "left",
    chunk_size: int = CHUNK_SIZE,
    keep_residuals: bool = False,
) -> Iterator[EdgeRadius]:
    """Measure profiles as they come: fit ``chunk_size`` at a time, yield results in order.

    The streaming form of :func:`measure_edge_radii` (same results, bit for bit): it takes
    ``chunk_size`` profiles from ``profiles`` (a generator that reads files, say), fits them
    together and yields their results before it takes the next ones, so memory stays bounded
    (about 1.5 kB × chunk_size × points per profile, plus what the caller keeps).

    Parameters
    ----------
    profiles : iterable of Profile
        Profiles [µm]; each is checked when its chunk is taken.
    method, residual, rake_side, chunk_size
        As for :func:`measure_edge_radii`.
    keep_residuals : bool
        Keep the per-point ``residuals`` and ``weights`` in each result (default False here).

    Yields
    ------
    EdgeRadius
        One per profile, in order.

    Raises
    ------
    InputError, DegenerateError
        As for :func:`measure_edge_radius`, when the failing profile's turn comes.

    Examples
    --------
    >>> from honed.edge.synthetic import synthesize_edge_profile
    >>> scans = (synthesize_edge_profile(radius_um=30.0, noise_um=0.05, rng=i)[0] for i in range(3))
    >>> [round(e.radius_um) for e in iter_edge_radii(scans, chunk_size=2)]
    [30, 30, 30]
    """
    size = _check_options(method, residual, rake_side, chunk_size)
    return _stream(
        profiles,
        method=method,
        residual=residual,
        rake_side=rake_side,
        chunk_size=size,
        keep_residuals=keep_residuals,
        checked=False,
    )


def _stream(
    profiles: Iterable[Profile],
    *,
    method: str,
    residual: str,
    rake_side: str,
    chunk_size: int,
    keep_residuals: bool,
    checked: bool,
) -> Iterator[EdgeRadius]:
    source = iter(profiles)
    while True:
        window = list(islice(source, chunk_size))
        if not window:
            return
        if not checked:
            for prof in window:
                _check_profile(prof)
        for item in _measure_window(
            window,
            method=method,
            residual=residual,
            rake_side=rake_side,
            keep_residuals=keep_residuals,
        ):
            if isinstance(item, HonedError):
                raise item
            yield item


def _measure_window(
    window: Sequence[Profile],
    *,
    method: str,
    residual: str,
    rake_side: str,
    keep_residuals: bool,
) -> list[EdgeRadius | HonedError]:
    """Results (or the error) of each profile of ``window``, in order."""
    if method == "segmented":
        results = [_measure_segmented(p, residual=residual, rake_side=rake_side) for p in window]
        if keep_residuals:
            return results
        empty = np.zeros(0)
        return [
            dataclasses.replace(r, residuals=empty, weights=empty)
            if isinstance(r, EdgeRadius)
            else r
            for r in results
        ]
    # Profiles of one padded length are fitted together; a profile's padded length depends
    # on its own length only, so its row of every array is the same in any batch.
    groups: dict[int, list[int]] = {}
    for i, prof in enumerate(window):
        groups.setdefault(_fit.bucket_length(prof.n_points), []).append(i)
    out: list[EdgeRadius | HonedError | None] = [None] * len(window)
    for length, idx in groups.items():
        block = [window[i] for i in idx]
        for i, res in zip(
            idx, _measure_block(block, length, residual, rake_side, keep_residuals), strict=True
        ):
            out[i] = res
    return [r for r in out if r is not None]


def _stack(
    profiles: Sequence[Profile], length: int
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Rows of ``length`` points: padding (x repeated) and dropouts get z = 0 and no weight."""
    m = len(profiles)
    x = np.empty((m, length))
    z = np.full((m, length), np.nan)
    for i, p in enumerate(profiles):
        n = p.x.size
        x[i, :n] = p.x
        z[i, :n] = p.z
        if n < length:
            x[i, n:] = p.x[-1]
    valid = np.isfinite(z)
    np.nan_to_num(z, copy=False, nan=0.0)
    return x, z, valid


def _measure_block(
    block: Sequence[Profile], length: int, residual: str, rake_side: str, keep_residuals: bool
) -> list[EdgeRadius | HonedError]:
    x, z, valid = _stack(block, length)
    fit = _fit.fit_global(x, z, valid, residual, keep=keep_residuals)
    ff = _fit.form_factors(fit, x, z, valid, residual)
    stats = (fit.n_used, fit.n_outliers, fit.rms, ff.n_hone)
    no_edge = ~fit.edge_ok | (fit.p[:, 4] > math.radians(175.0))
    return _assemble(
        block,
        method="global",
        residual=residual,
        rake_side=rake_side,
        p=fit.p,
        cov5=fit.cov,
        scale=fit.scale,
        residuals=fit.residuals,
        weights=fit.weights,
        converged=fit.converged,
        iterations=fit.iterations,
        ff=(ff.s_ccw, ff.s_cw, ff.cov, ff.delta_r),
        ff_method="conic (rational quadratic Bézier) hone fitted between the faces",
        curvature_t=ff.curvature_t,
        stats=stats,
        no_edge=no_edge,
        valid_counts=valid.sum(axis=1),
    )


def measure_edge_radius(
    profile: Profile,
    *,
    method: str = "global",
    residual: str = "vertical",
    rake_side: str = "left",
    rng: np.random.Generator | int | None = None,
) -> EdgeRadius:
    """Measure the hone radius, wedge angle and form factors of one edge profile.

    Parameters
    ----------
    profile : Profile
        Edge cross-section [µm], edge pointing up (+z); see
        :func:`honed.edge.profile.make_profile`.
    method : {"global", "segmented"}
        ``"global"``: robust tangent-continuous line–arc–line fit to all points (no
        threshold); ``"segmented"``: face lines, threshold, circle through the hone points.
    residual : {"vertical", "orthogonal"}
        ``"vertical"`` for height maps (noise in z only), ``"orthogonal"`` for contours.
    rake_side : {"left", "right"}
        Which face is the rake face (γ) when the edge points up: the one at smaller x
        (``"left"``) or larger x.  Only the labels Sγ/Sα (and K) depend on it.
    rng : numpy.random.Generator, int or None
        Accepted for API symmetry; the fit is deterministic.

    Returns
    -------
    EdgeRadius
        Without a radius (the profile is concave where the hone should be, has fewer than
        :data:`N_ARC_MIN` points on the hone, or its hone does not rise above the noise)
        ``radius_um`` and the hone quantities are NaN, ``converged`` is False and ``reason``
        says which (:data:`NO_RADIUS_REASONS`).

    Raises
    ------
    InputError
        Unknown option; empty, too short or all-dropout profile; a resolved radius outside
        0.1-2000 µm (a unit mistake).
    DegenerateError
        No visible edge (the profile is one line, a groove, or a face is missing).

    Warns
    -----
    HonedWarning
        No radius (and why); arc span under 60°, dropouts or face slopes beyond optical
        instruments, poor fit, many outliers, few points on the hone, an asymmetric hone
        (K ≠ 1), no convergence.

    Notes
    -----
    Model (global).  With centre c = (cx, cz), radius r, bisector φ and wedge angle β, the
    unit normals at the tangent points are n₁,₂ = (cos θ₁,₂, sin θ₁,₂), θ₁,₂ = φ ∓ (π − β)/2.
    The model is the arc |p − c| = r for normal angles in [θ₁, θ₂] and the face lines
    n·(p − c) = r beyond them; it is continuous with continuous slope.  Vertical residuals
    e = z − z_model(x) need both faces visible from above (0 < θ₁ < θ₂ < π); orthogonal
    residuals are signed distances (positive outside the material).

    Loss.  A Huber stage (c = 1.345) from the start, then two Tukey-bisquare stages
    (c = 4.685) with the scale re-estimated (1.4826·MAD) before each.  Spikes get zero weight.

    Standard errors.  The M-estimator sandwich s²·n/(n − p)·A⁻¹BA⁻¹ with A = Jᵀdiag(ψ′)J,
    B = Jᵀdiag(ψ²)J (Huber & Ronchetti 2009, Sec. 7.6), at the final scale s.

    Form factors (global).  With the faces fixed, a conic hone -- the rational quadratic
    Bézier with control points at the separation points (Sγ, Sα from the sharp apex) and the
    apex (weight sin(β/2)) -- is fitted to the inliers; it is the model's circle when K = 1.

    Examples
    --------
    >>> from honed.edge.synthetic import synthesize_edge_profile
    >>> prof, truth = synthesize_edge_profile(radius_um=30.0, wedge_angle_deg=80.0,
    ...                                       noise_um=0.05, spike_fraction=0.02, rng=7)
    >>> est = measure_edge_radius(prof)
    >>> abs(est.radius_um - 30.0) < 4 * est.radius_stderr_um, round(est.wedge_angle_deg)
    (True, 80)
    """
    return measure_edge_radii([profile], method=method, residual=residual, rake_side=rake_side)[0]


# --------------------------------------------------------------------------------------------
# Results of a block
# --------------------------------------------------------------------------------------------


def _deg(value: float) -> float:
    return math.degrees(value)


def _warn_level() -> int:
    """``stacklevel`` that attributes a warning to the first caller outside this module."""
    frame = sys._getframe(1)  # the caller of this function, warned from (level 2)
    level = 2
    while frame.f_back is not None and frame.f_globals.get("__name__") == __name__:
        frame = frame.f_back
        level += 1
    return level


_RADIUS_DEFINITION = {
    "global": "radius of the circular arc of the least-squares line-arc-line model, tangent "
    "to both faces",
    "segmented": "radius of the circle fitted to the points between the face separation points",
}


def _assemble(
    profiles: Sequence[Profile],
    *,
    method: str,
    residual: str,
    rake_side: str,
    p: FloatArray,
    cov5: FloatArray,
    scale: FloatArray,
    residuals: FloatArray | None,
    weights: FloatArray | None,
    converged: NDArray[np.bool_],
    iterations: NDArray[np.int64],
    ff: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None,
    ff_method: str,
    stats: tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64]],
    no_edge: NDArray[np.bool_],
    valid_counts: NDArray[np.int64],
    curvature_t: FloatArray | None = None,
    n_outliers: NDArray[np.int64] | None = None,
) -> list[EdgeRadius | HonedError]:
    """One :class:`EdgeRadius` (or the error to raise) per row of the block's arrays.

    Decides, per row, whether the profile supports a radius (:data:`NO_RADIUS_REASONS`, in
    this order): the data over the hone's middle curve upward (``curvature_t`` >
    :data:`CONCAVE_T`); fewer than :data:`N_ARC_MIN` points on the hone (``stats[3]``: on
    the conic hone within the noise for the global method, on the circle for the segmented
    one); hone signal-to-noise Δr·sqrt(n_arc)/noise below :data:`HONE_SNR_MIN` (Δr of the
    same hone).
    """
    m = len(profiles)
    cx, cz, r, phi, beta = (p[:, i] for i in range(5))
    sinh = np.sin(0.5 * beta)
    half = 0.5 * (np.pi - beta)
    with np.errstate(all="ignore"):
        apex = np.column_stack([cx + r / sinh * np.cos(phi), cz + r / sinh * np.sin(phi)])
        delta_circle = r / sinh - r
    th_ccw, th_cw = phi + half, phi - half
    t_ccw = np.column_stack([cx + r * np.cos(th_ccw), cz + r * np.sin(th_ccw)])
    t_cw = np.column_stack([cx + r * np.cos(th_cw), cz + r * np.sin(th_cw)])
    # For an edge pointing up the counter-clockwise face is on the left (smaller x).
    rake_is_ccw = rake_side == "left"
    tangents = np.stack([t_ccw, t_cw] if rake_is_ccw else [t_cw, t_ccw], axis=1)
    if ff is not None:
        s_ccw, s_cw, ff_cov, delta_r = ff
        sg, sa = (s_ccw, s_cw) if rake_is_ccw else (s_cw, s_ccw)
        if not rake_is_ccw:
            ff_cov = ff_cov[:, ::-1, ::-1]
        with np.errstate(all="ignore"):
            var_g, var_a = ff_cov[:, 0, 0], ff_cov[:, 1, 1]
            sg_se = np.where(var_g >= 0, np.sqrt(np.abs(var_g)), np.nan)
            sa_se = np.where(var_a >= 0, np.sqrt(np.abs(var_a)), np.nan)
            k = sg / sa
            g0, g1 = 1.0 / sa, -sg / sa**2
            k_var = (
                g0 * g0 * ff_cov[:, 0, 0]
                + 2.0 * g0 * g1 * ff_cov[:, 0, 1]
                + g1 * g1 * ff_cov[:, 1, 1]
            )
            k_se = np.where(np.isfinite(k_var) & (k_var >= 0), np.sqrt(np.abs(k_var)), np.nan)
    else:
        with np.errstate(all="ignore"):
            sg = sa = r * np.cos(0.5 * beta) / sinh
        delta_r = delta_circle
        sg_se = sa_se = k_se = np.full(m, np.nan)
        k = np.ones(m)
    deg = 180.0 / math.pi
    conv = np.array([1.0, 1.0, 1.0, deg, deg])
    cov = cov5 * (conv[:, None] * conv[None, :])
    var = np.diagonal(cov, axis1=1, axis2=2)
    with np.errstate(all="ignore"):
        se = np.where(var >= 0, np.sqrt(np.abs(var)), np.nan)
    n_used, n_out_w, rms, arc_pts = stats
    if n_outliers is None:
        n_outliers = n_out_w
    span = 180.0 - np.degrees(beta)
    face_slope = np.maximum(np.abs(90.0 - np.degrees(th_ccw)), np.abs(90.0 - np.degrees(th_cw)))
    # Does the profile support a radius?  (NO_RADIUS_REASONS, docs/edge-radius.md)
    with np.errstate(all="ignore"):
        snr = np.asarray(delta_r) * np.sqrt(np.asarray(arc_pts, dtype=float)) / scale
    concave = np.asarray(curvature_t) > CONCAVE_T if curvature_t is not None else np.zeros(m, bool)
    few = np.asarray(arc_pts) < N_ARC_MIN
    weak = ~(snr >= HONE_SNR_MIN)
    lo, hi = PLAUSIBLE_RADIUS_UM
    definition = _RADIUS_DEFINITION[method]
    level = _warn_level()
    rows = {
        "r": r.tolist(),
        "r_se": se[:, 2].tolist(),
        "phi": np.degrees(phi).tolist(),
        "beta": np.degrees(beta).tolist(),
        "beta_se": se[:, 4].tolist(),
        "span": span.tolist(),
        "delta_r": np.asarray(delta_r, dtype=float).tolist(),
        "sg": np.asarray(sg, dtype=float).tolist(),
        "sa": np.asarray(sa, dtype=float).tolist(),
        "k": np.asarray(k, dtype=float).tolist(),
        "sg_se": np.asarray(sg_se, dtype=float).tolist(),
        "sa_se": np.asarray(sa_se, dtype=float).tolist(),
        "k_se": np.asarray(k_se, dtype=float).tolist(),
        "rms": np.asarray(rms, dtype=float).tolist(),
        "scale": np.asarray(scale, dtype=float).tolist(),
        "n_used": np.asarray(n_used).tolist(),
        "n_out": np.asarray(n_outliers).tolist(),
        "arc": np.asarray(arc_pts).tolist(),
        "snr": snr.tolist(),
        "curv_t": (
            np.asarray(curvature_t, dtype=float).tolist() if curvature_t is not None else [0.0] * m
        ),
        "concave": concave.tolist(),
        "few": few.tolist(),
        "weak": weak.tolist(),
        "conv": np.asarray(converged).tolist(),
        "iters": np.asarray(iterations).tolist(),
        "slope": face_slope.tolist(),
        "no_edge": np.asarray(no_edge).tolist(),
    }
    nan2 = np.full(2, np.nan)
    nan22 = np.full((2, 2), np.nan)
    hone_cov = np.ones((5, 5))
    hone_cov[:3, :] = hone_cov[:, :3] = np.nan  # no hone: only the wedge part of the covariance
    empty = np.zeros(0)
    out: list[EdgeRadius | HonedError] = []
    for i, profile in enumerate(profiles):
        if rows["no_edge"][i]:
            out.append(_no_edge(profile))
            continue
        ri = rows["r"][i]
        where = f" {profile.source}" if profile.source else ""
        n_points = profile.n_points
        n_valid = int(valid_counts[i])
        n_drop = n_points - n_valid
        n_out_i = int(rows["n_out"][i])
        arc_i = int(rows["arc"][i])
        sc = rows["scale"][i]
        reason: str | None = None
        notes: list[str] = []
        if rows["concave"][i]:
            reason = "concave_hone"
            notes.append(
                f"no radius: the profile{where} curves upward where the hone should be "
                f"(concave or notched edge, curvature t = {rows['curv_t'][i]:.1f}); "
                "check the edge for chipping or wear"
            )
        elif rows["few"][i]:
            reason = "no_hone_points"
            notes.append(
                f"no radius: only {arc_i} point(s) of the profile{where} lie on the hone arc "
                f"(at least {N_ARC_MIN} needed); the edge has no hone or one sharper than the "
                "sampling resolves, sample more finely"
            )
        elif rows["weak"][i]:
            reason = "unresolved_radius"
            notes.append(
                f"no radius: the hone of the profile{where} rises only "
                f"{rows['delta_r'][i]:.3g} µm above a sharp wedge, with noise {sc:.3g} µm "
                f"over {arc_i} points (signal-to-noise {rows['snr'][i]:.1f}, at least "
                f"{HONE_SNR_MIN:g} needed); reduce the noise or sample more finely"
            )
        elif not lo <= ri <= hi:
            out.append(_implausible(ri, where))
            continue
        span_i, beta_i = rows["span"][i], rows["beta"][i]
        if reason is None and span_i < 60.0:
            notes.append(
                f"the hone arc spans only {span_i:.1f}° (wedge angle {beta_i:.1f}°), under 60°; "
                "the radius is poorly determined"
            )
        if not rows["conv"][i]:
            notes.append(
                "the fit did not converge; the radius is the best value found, check the residuals"
            )
        if n_drop > 0.2 * n_points:
            notes.append(
                f"{n_drop} of {n_points} points are dropouts; slopes this steep are beyond "
                "what the instrument can see, tilt the edge towards the objective"
            )
        if residual == "vertical" and rows["slope"][i] > 75.0:
            notes.append(
                f"a face is inclined {rows['slope'][i]:.0f}° to the scan plane; slopes above "
                "about 75° are beyond most optical instruments"
            )
        if n_out_i > 0.1 * max(n_valid, 1):
            notes.append(
                f"{n_out_i} of {n_valid} points were rejected as outliers; poor fit, "
                "check the profile"
            )
        k_i, k_se_i = rows["k"][i], rows["k_se"][i]
        if reason is None:
            if math.isfinite(sc) and sc > 0.05 * ri:
                notes.append(
                    f"the noise ({sc:.3g} µm) is large compared to the radius ({ri:.3g} µm); "
                    "poor fit"
                )
            if arc_i < 2 * N_ARC_MIN:
                notes.append(f"only {arc_i} points lie on the hone arc; sample more finely")
            if (
                ff is not None
                and abs(k_i - 1.0) > 0.1
                and (not math.isfinite(k_se_i) or abs(k_i - 1) > 3 * k_se_i)
            ):
                notes.append(
                    f"asymmetric hone (K = {k_i:.2f}): radius_um is the best-fitting circular "
                    "arc; use the form factors Sγ, Sα, K and Δr to describe this edge"
                )
        for note in notes:
            warn(note, stacklevel=level)
        res_i = residuals[i, :n_points] if residuals is not None else empty
        w_i = weights[i, :n_points] if weights is not None else empty
        if reason is None:
            sg_i, sa_i = rows["sg"][i], rows["sa"][i]
            out.append(
                EdgeRadius(
                    radius_um=ri,
                    radius_stderr_um=rows["r_se"][i],
                    center_um=p[i, :2],
                    center_stderr_um=se[i, :2],
                    apex_um=apex[i],
                    tangent_points_um=tangents[i],
                    bisector_deg=rows["phi"][i],
                    wedge_angle_deg=beta_i,
                    wedge_angle_stderr_deg=rows["beta_se"][i],
                    arc_span_deg=span_i,
                    delta_r_um=rows["delta_r"][i],
                    s_gamma_um=sg_i,
                    s_alpha_um=sa_i,
                    s_bar_um=0.5 * (sg_i + sa_i),
                    k_factor=k_i,
                    s_gamma_stderr_um=rows["sg_se"][i],
                    s_alpha_stderr_um=rows["sa_se"][i],
                    k_factor_stderr=k_se_i,
                    fit_rms_um=rows["rms"][i],
                    noise_um=sc,
                    n_points=n_points,
                    n_used=int(rows["n_used"][i]),
                    n_outliers=n_out_i,
                    n_dropouts=n_drop,
                    n_arc=arc_i,
                    hone_snr=rows["snr"][i],
                    converged=bool(rows["conv"][i]),
                    iterations=int(rows["iters"][i]),
                    reason=None,
                    method=method,
                    residual=residual,
                    radius_definition=definition,
                    form_factor_method=ff_method,
                    rake_side=rake_side,
                    source=profile.source,
                    covariance=cov[i],
                    residuals=res_i,
                    weights=w_i,
                    warnings=tuple(notes),
                )
            )
            continue
        nan = math.nan
        out.append(
            EdgeRadius(
                radius_um=nan,
                radius_stderr_um=nan,
                center_um=nan2,
                center_stderr_um=nan2,
                apex_um=apex[i],
                tangent_points_um=nan22,
                bisector_deg=rows["phi"][i],
                wedge_angle_deg=beta_i,
                wedge_angle_stderr_deg=rows["beta_se"][i],
                arc_span_deg=nan,
                delta_r_um=nan,
                s_gamma_um=nan,
                s_alpha_um=nan,
                s_bar_um=nan,
                k_factor=nan,
                s_gamma_stderr_um=nan,
                s_alpha_stderr_um=nan,
                k_factor_stderr=nan,
                fit_rms_um=rows["rms"][i],
                noise_um=sc,
                n_points=n_points,
                n_used=int(rows["n_used"][i]),
                n_outliers=n_out_i,
                n_dropouts=n_drop,
                n_arc=arc_i,
                hone_snr=rows["snr"][i],
                converged=False,
                iterations=int(rows["iters"][i]),
                reason=reason,
                method=method,
                residual=residual,
                radius_definition=definition,
                form_factor_method=ff_method,
                rake_side=rake_side,
                source=profile.source,
                covariance=cov[i] * hone_cov,
                residuals=res_i,
                weights=w_i,
                warnings=tuple(notes),
            )
        )
    return out


def _implausible(r: float, where: str) -> InputError:
    lo, hi = PLAUSIBLE_RADIUS_UM
    if r < lo:
        return InputError(
            f"the fitted hone radius{where} is {r:.4g} µm, outside the plausible "
            f"{lo:g}-{hi:g} µm range; the profile is probably in mm (pass units='mm', "
            "--units mm) (lengths are read as µm by default)"
        )
    return InputError(
        f"the fitted hone radius{where} is {r:.4g} µm, outside the plausible "
        f"{lo:g}-{hi:g} µm range; the profile is probably in nm or the heights are scaled "
        "differently from x; convert it to µm (or give --units mm for mm data)"
    )


# --------------------------------------------------------------------------------------------
# Segmented (classic) method
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class HoneSegmentation(Result):
    """Face lines and the hone points between the separation points (classic method)."""

    hone_mask: NDArray[np.bool_]
    apex_um: FloatArray
    face_dirs: FloatArray  # (2, 2): unit vectors from the apex along the left / right face
    separation_um: FloatArray  # (2, 2): separation points on the left / right face
    threshold_um: float
    face_rms_um: float
    p_start: FloatArray


def segment_hone(profile: Profile, *, threshold: float = 4.0, run: int = 3) -> HoneSegmentation:
    """Split a profile into faces and hone by a deviation threshold (the classic method).

    Parameters
    ----------
    profile : Profile
    threshold : float
        The profile leaves a face where it deviates from the face line by more than
        ``threshold`` × the robust rms of the face-line fit [-].
    run : int
        Consecutive points beyond the threshold needed to call a separation (so a single
        spike does not).

    Returns
    -------
    HoneSegmentation
    """
    _check_profile(profile)
    valid = np.isfinite(profile.z)
    x = profile.x[valid][None, :]
    z = profile.z[valid][None, :]
    ok = np.ones_like(x, dtype=bool)
    p_k, _, _, edge_ok, face_rms = _fit.start(x, z, ok)
    if not edge_ok[0]:
        raise _no_edge(profile)
    rank = np.cumsum(ok, axis=1)
    nv = rank[:, -1:]
    left = rank <= np.maximum(0.25 * nv, 3)
    right = rank > np.minimum(0.75 * nv, nv - 3)
    pl, dl, rl = _fit.weighted_lines(x, z, left.astype(float))
    pr, dr, rr = _fit.weighted_lines(x, z, right.astype(float))
    cx, cz, r, phi, beta = p_k[0]
    apex = np.array(
        [cx + r / math.sin(beta / 2) * math.cos(phi), cz + r / math.sin(beta / 2) * math.sin(phi)]
    )
    xs, zs = x[0], z[0]
    dev_l = np.abs(-(xs - pl[0, 0]) * dl[0, 1] + (zs - pl[0, 1]) * dl[0, 0])
    dev_r = np.abs(-(xs - pr[0, 0]) * dr[0, 1] + (zs - pr[0, 1]) * dr[0, 0])
    thr = float(threshold * max(rl[0], rr[0], 1e-9))
    n = xs.size

    def first_run(dev: FloatArray, order: NDArray[np.int64]) -> int:
        count = 0
        for k, i in enumerate(order):
            count = count + 1 if dev[i] > thr else 0
            if count >= run:
                return int(order[k - run + 1])
        return int(order[-1])

    # Walk from each end towards the other until the profile leaves the face.
    i_left = first_run(dev_l, np.arange(n))
    i_right = first_run(dev_r, np.arange(n)[::-1])
    if i_right <= i_left:
        raise _no_edge(profile)
    mask_valid = np.zeros(n, dtype=bool)
    mask_valid[i_left : i_right + 1] = True
    hone = np.zeros(profile.n_points, dtype=bool)
    hone[np.flatnonzero(valid)[mask_valid]] = True

    def unit(v: FloatArray) -> FloatArray:
        return v / float(np.hypot(*v))

    tl = unit(np.array([xs[0], zs[0]]) - apex)
    tr = unit(np.array([xs[-1], zs[-1]]) - apex)
    sep = np.array([[xs[i_left], zs[i_left]], [xs[i_right], zs[i_right]]])
    return HoneSegmentation(
        hone_mask=hone,
        apex_um=apex,
        face_dirs=np.vstack([tl, tr]),
        separation_um=sep,
        threshold_um=thr,
        face_rms_um=float(face_rms[0]),
        p_start=p_k[0],
    )


def _measure_segmented(
    profile: Profile, *, residual: str, rake_side: str
) -> EdgeRadius | HonedError:
    from honed.geometry import fit_circle

    try:
        seg = segment_hone(profile)
    except HonedError as exc:
        return exc
    pts = np.column_stack([profile.x, profile.z])[seg.hone_mask]
    if pts.shape[0] < 5:
        return _no_edge(profile)
    fit = fit_circle(pts, method="geometric", residual=residual)
    # One pass of outlier rejection (3 robust sigma), as commercial tools do.
    mad = _MAD * float(np.median(np.abs(fit.residuals)))
    keep = np.abs(fit.residuals) <= 3.0 * max(mad, 1e-12)
    if keep.sum() >= 5 and not keep.all():
        fit = fit_circle(pts[keep], method="geometric", residual=residual)
    cx, cz = fit.center
    r = fit.radius
    apex = seg.apex_um
    tl, tr = seg.face_dirs
    bis = -(tl + tr)
    phi = math.atan2(bis[1], bis[0])
    beta = math.acos(float(np.clip(np.dot(tl, tr), -1.0, 1.0)))
    cov = np.full((5, 5), np.nan)
    cov[:3, :3] = fit.covariance
    mask = seg.hone_mask.copy()
    idx = np.flatnonzero(mask)
    if not keep.all():
        mask[idx[~keep]] = False
    # Residuals of all valid points from the circle (for the report), weights 1 on the hone.
    if residual == "vertical":
        res = profile.z - (cz + np.sqrt(np.maximum(r**2 - (profile.x - cx) ** 2, 0.0)))
    else:
        res = np.hypot(profile.x - cx, profile.z - cz) - r
    res = np.where(np.isfinite(profile.z), res, np.nan)
    weights = mask.astype(float)
    s_l = float(np.dot(seg.separation_um[0] - apex, tl))
    s_r = float(np.dot(seg.separation_um[1] - apex, tr))
    ff_cov = np.full((2, 2), np.nan)
    delta_r = float(np.hypot(*(apex - fit.center)) - r)
    p = np.array([[cx, cz, r, phi, beta]])
    valid = np.isfinite(profile.z)
    stats = _fit.point_stats(
        p,
        profile.x[None, :],
        np.where(valid, profile.z, 0.0)[None, :],
        valid[None, :],
        weights[None, :],
        res[None, :],
    )
    scale = _MAD * float(np.median(np.abs(res[mask]))) if mask.any() else math.nan
    return _assemble(
        [profile],
        method="segmented",
        residual=residual,
        rake_side=rake_side,
        p=p,
        cov5=cov[None],
        scale=np.array([scale]),
        residuals=res[None, :],
        weights=weights[None, :],
        converged=np.array([bool(fit.converged)]),
        iterations=np.zeros(1, dtype=np.int64),
        ff=(np.array([s_l]), np.array([s_r]), ff_cov[None], np.array([delta_r])),
        ff_method="separation points where the profile leaves the face lines (threshold "
        f"{seg.threshold_um:.3g} µm)",
        stats=stats,
        no_edge=np.zeros(1, dtype=bool),
        valid_counts=np.array([int(valid.sum())]),
        n_outliers=np.array([int(np.count_nonzero(~keep))]),
    )[0]

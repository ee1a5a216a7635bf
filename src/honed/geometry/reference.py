"""Reference data sets with a known least-squares solution (ISO 10360-6 / ASME B89.4.10 style).

Each generator starts from an exact feature, places points on it, and displaces every point
along the feature's normal at that point by a residual.  The residual vector is projected onto
the orthogonal complement of the columns of the fit's Jacobian at the exact feature (the
*null-space method*), so the normal equations ``Jᵀe = 0`` hold there: the exact feature is a
stationary point of the sum of squares, and for residuals small against the feature's size it
is the least-squares solution.  The sets are rotated arbitrarily and placed ≥ 1000 mm from the
origin, where careless algorithms lose digits.

Run the known-answer suite and print its table of worst deviations, or the short-arc bias
study of the circle fits, with::

    python -m honed.geometry.reference known-answer [--sets 1000] [--seed 0]
    python -m honed.geometry.reference arc-bias [--trials 20000] [--seed 0]

References
----------
.. [1] ISO 10360-6:2001, Estimation of errors in computing Gaussian associated features.
.. [2] ASME B89.4.10-2000, Methods for performance evaluation of coordinate measuring system
   software.
.. [3] A. B. Forbes, "Generation of reference data sets for least-squares geometric element
   fitting", NPL report DITC 140/89 (1989); M. G. Cox, A. B. Forbes, NPL report DITC 211/92.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import as_rng, check_choice, check_positive
from honed.errors import InputError
from honed.geometry.circle import CIRCLE_METHODS, fit_circle
from honed.geometry.line import fit_line
from honed.geometry.plane import fit_plane
from honed.geometry.sphere import fit_sphere

__all__ = [
    "REFERENCE_FEATURES",
    "ArcBiasRow",
    "KnownAnswerRow",
    "ReferenceSet",
    "format_arc_bias_table",
    "format_known_answer_table",
    "make_reference_circle",
    "make_reference_line",
    "make_reference_plane",
    "make_reference_sphere",
    "measure_deviation",
    "run_known_answer_suite",
    "simulate_arc_bias",
]

FloatArray = NDArray[np.float64]

REFERENCE_FEATURES = ("plane", "line-2d", "line-3d", "circle", "circle-vertical", "sphere")


@dataclass(frozen=True, slots=True, kw_only=True)
class ReferenceSet(Result):
    """A point set and the least-squares feature it was built to have.

    Attributes
    ----------
    feature : str
        One of :data:`REFERENCE_FEATURES`.
    points : ndarray, shape (n, d)
        The coordinates [mm].
    residuals : ndarray, shape (n,)
        The residuals the points were given (orthogonal, or vertical for
        ``"circle-vertical"``) [mm]; ``(n, 2)`` components along two perpendicular axes for
        ``"line-3d"``.
    position : ndarray, shape (d,)
        Plane/line: a point on the feature (the points' centroid); circle/sphere: the centre
        [mm].
    orientation : ndarray, shape (d,) or None
        Plane: unit normal; line: unit direction; ``None`` otherwise.
    size : float or None
        Circle/sphere: radius [mm]; ``None`` otherwise.
    """

    feature: str
    points: FloatArray
    residuals: FloatArray
    position: FloatArray
    orientation: FloatArray | None
    size: float | None


def _rotation(rng: np.random.Generator, dim: int) -> FloatArray:
    """A uniformly random rotation matrix (det = +1)."""
    q, r = np.linalg.qr(rng.normal(size=(dim, dim)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return np.asarray(q, dtype=float)


def _far_point(rng: np.random.Generator, dim: int, distance: float) -> FloatArray:
    direction = rng.normal(size=dim)
    return distance * direction / np.linalg.norm(direction)


def _null_space_residuals(jacobian: FloatArray, rng: np.random.Generator, rms: float) -> FloatArray:
    """Random residuals orthogonal to the columns of ``jacobian``, scaled to ``rms``."""
    n = jacobian.shape[0]
    q, _ = np.linalg.qr(jacobian)
    e = np.asarray(rng.normal(size=n), dtype=float)
    e -= q @ (q.T @ e)
    e -= q @ (q.T @ e)  # second pass: orthogonal to rounding level
    norm = float(np.sqrt(np.mean(e * e)))
    return np.asarray(e * (rms / norm), dtype=float)


def _check_count(n_points: int, minimum: int, feature: str) -> int:
    if int(n_points) != n_points or n_points < minimum:
        raise InputError(
            f"n_points must be an integer ≥ {minimum} for a reference {feature} (the residuals "
            f"need degrees of freedom); got {n_points!r}"
        )
    return int(n_points)


def make_reference_plane(
    *,
    n_points: int = 30,
    size: float = 100.0,
    residual_rms: float = 0.01,
    distance: float = 1000.0,
    rng: np.random.Generator | int | None = None,
) -> ReferenceSet:
    """Points whose least-squares plane is known (null-space method).

    Parameters
    ----------
    n_points : int, keyword-only
        Number of points (≥ 4).
    size : float, keyword-only
        Side of the square patch the points are drawn from [mm].
    residual_rms : float, keyword-only
        RMS of the residuals [mm]; keep it well below ``size``.
    distance : float, keyword-only
        Distance of the patch centre from the origin [mm].
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness (positions, residuals, rotation).

    Returns
    -------
    ReferenceSet
        ``orientation`` is the normal, ``position`` the centroid of the points.

    Examples
    --------
    >>> from honed.geometry import fit_plane
    >>> ref = make_reference_plane(rng=1)
    >>> fit = fit_plane(ref.points)
    >>> bool(abs(abs(fit.normal @ ref.orientation) - 1) < 1e-12)
    True
    """
    n = _check_count(n_points, 4, "plane")
    generator = as_rng(rng)
    size = check_positive(size, name="size", unit="mm")
    rotation = _rotation(generator, 3)
    u, v, normal = rotation.T
    t = generator.uniform(-size / 2, size / 2, size=(n, 2))
    # Residual e = n·x − d: Jacobian columns for (tilt along u, tilt along v, offset).
    e = _null_space_residuals(np.column_stack([t, np.ones(n)]), generator, residual_rms)
    origin = _far_point(generator, 3, distance)
    points = origin + t[:, :1] * u + t[:, 1:] * v + e[:, None] * normal
    return ReferenceSet(
        feature="plane",
        points=points,
        residuals=e,
        position=origin + t.mean(axis=0) @ np.vstack([u, v]),
        orientation=normal,
        size=None,
    )


def make_reference_line(
    *,
    dim: int = 3,
    n_points: int = 30,
    length: float = 100.0,
    residual_rms: float = 0.01,
    distance: float = 1000.0,
    rng: np.random.Generator | int | None = None,
) -> ReferenceSet:
    """Points whose least-squares line (2-D or 3-D) is known (null-space method).

    Parameters
    ----------
    dim : {2, 3}, keyword-only
        Dimension of the space.
    n_points : int, keyword-only
        Number of points (≥ 3).
    length : float, keyword-only
        Length of the segment the points are drawn from [mm].
    residual_rms : float, keyword-only
        RMS residual per perpendicular axis [mm].
    distance : float, keyword-only
        Distance of the segment's middle from the origin [mm].
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness.

    Returns
    -------
    ReferenceSet
        ``orientation`` is the direction, ``position`` the centroid of the points.

    Examples
    --------
    >>> from honed.geometry import fit_line
    >>> ref = make_reference_line(dim=2, rng=1)
    >>> bool(abs(abs(fit_line(ref.points).direction @ ref.orientation) - 1) < 1e-12)
    True
    """
    if dim not in (2, 3):
        raise InputError(f"dim must be 2 or 3 for a reference line; got {dim!r}")
    n = _check_count(n_points, 3, "line")
    generator = as_rng(rng)
    length = check_positive(length, name="length", unit="mm")
    rotation = _rotation(generator, dim)
    direction, perpendicular = rotation[:, 0], rotation[:, 1:].T
    t = generator.uniform(-length / 2, length / 2, size=n)
    # Perpendicular residual components: Jacobian columns (tilt, shift) = (t, 1) per axis.
    jac = np.column_stack([t, np.ones(n)])
    e = np.column_stack(
        [_null_space_residuals(jac, generator, residual_rms) for _ in range(dim - 1)]
    )
    origin = _far_point(generator, dim, distance)
    points = origin + t[:, None] * direction + e @ perpendicular
    return ReferenceSet(
        feature=f"line-{dim}d",
        points=points,
        residuals=e[:, 0] if dim == 2 else e,
        position=origin + t.mean() * direction,
        orientation=direction,
        size=None,
    )


def make_reference_circle(
    *,
    n_points: int = 30,
    radius: float = 50.0,
    arc_deg: float = 360.0,
    residual_rms: float = 0.01,
    residual: str = "orthogonal",
    distance: float = 1000.0,
    rng: np.random.Generator | int | None = None,
) -> ReferenceSet:
    """Points whose least-squares circle is known (null-space method).

    Parameters
    ----------
    n_points : int, keyword-only
        Number of points (≥ 4).
    radius : float, keyword-only
        Radius [mm].
    arc_deg : float, keyword-only
        Angular span the points are drawn from [deg] (for ``residual="vertical"`` at most
        170°, centred on the top of the circle).
    residual_rms : float, keyword-only
        RMS residual [mm].
    residual : {"orthogonal", "vertical"}, keyword-only
        Orthogonal: residuals along the radius, arbitrary rotation.  Vertical: residuals in z
        of a height map on the upper branch (no rotation, which would break ``z(x)``).
    distance : float, keyword-only
        Distance of the centre from the origin [mm].
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness.

    Returns
    -------
    ReferenceSet
        ``position`` is the centre, ``size`` the radius.

    Examples
    --------
    >>> from honed.geometry import fit_circle
    >>> ref = make_reference_circle(arc_deg=90, rng=1)
    >>> fit = fit_circle(ref.points)
    >>> bool(abs(fit.radius - ref.size) < 1e-9)
    True
    """
    n = _check_count(n_points, 4, "circle")
    check_choice(residual, ("orthogonal", "vertical"), name="residual")
    generator = as_rng(rng)
    radius = check_positive(radius, name="radius", unit="mm")
    arc = np.radians(check_positive(arc_deg, name="arc_deg", unit="deg"))
    center = _far_point(generator, 2, distance)
    if residual == "orthogonal":
        start = generator.uniform(0, 2 * np.pi)
        theta = start + generator.uniform(0, min(arc, 2 * np.pi), size=n)
        cos, sin = np.cos(theta), np.sin(theta)
        # Residual |x − c| − r: Jacobian columns (cx, cy, r) = −(cos θ, sin θ, 1).
        e = _null_space_residuals(np.column_stack([cos, sin, np.ones(n)]), generator, residual_rms)
        points = center + (radius + e)[:, None] * np.column_stack([cos, sin])
    else:
        if arc > np.radians(170.0):
            raise InputError(
                f"arc_deg must be at most 170 for a vertical-residual reference circle (the "
                f"height map z(x) needs |x − cx| < r); got {arc_deg!r}"
            )
        u = radius * np.sin(generator.uniform(-arc / 2, arc / 2, size=n))
        h = np.sqrt(radius**2 - u**2)
        # Residual z − cz − sqrt(r² − u²): Jacobian columns (cx, cz, r) ∝ (u/h, 1, r/h).
        e = _null_space_residuals(
            np.column_stack([u / h, np.ones(n), radius / h]), generator, residual_rms
        )
        points = np.column_stack([center[0] + u, center[1] + h + e])
    return ReferenceSet(
        feature="circle" if residual == "orthogonal" else "circle-vertical",
        points=points,
        residuals=e,
        position=center,
        orientation=None,
        size=radius,
    )


def make_reference_sphere(
    *,
    n_points: int = 40,
    radius: float = 25.0,
    cap_deg: float = 180.0,
    residual_rms: float = 0.01,
    distance: float = 1000.0,
    rng: np.random.Generator | int | None = None,
) -> ReferenceSet:
    """Points whose least-squares sphere is known (null-space method).

    Parameters
    ----------
    n_points : int, keyword-only
        Number of points (≥ 5).
    radius : float, keyword-only
        Radius [mm].
    cap_deg : float, keyword-only
        Polar angle of the spherical cap the points are drawn from, about a random axis [deg]
        (180 = the whole sphere, 90 = a hemisphere).
    residual_rms : float, keyword-only
        RMS residual [mm].
    distance : float, keyword-only
        Distance of the centre from the origin [mm].
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness.

    Returns
    -------
    ReferenceSet
        ``position`` is the centre, ``size`` the radius.

    Examples
    --------
    >>> from honed.geometry import fit_sphere
    >>> ref = make_reference_sphere(cap_deg=90, rng=1)
    >>> bool(abs(fit_sphere(ref.points).radius - ref.size) < 1e-9)
    True
    """
    n = _check_count(n_points, 5, "sphere")
    generator = as_rng(rng)
    radius = check_positive(radius, name="radius", unit="mm")
    cap = np.radians(check_positive(cap_deg, name="cap_deg", unit="deg"))
    # Uniform on the cap: cos(polar) uniform in [cos(cap), 1].
    cos_polar = generator.uniform(np.cos(min(cap, np.pi)), 1.0, size=n)
    sin_polar = np.sqrt(1.0 - cos_polar**2)
    azimuth = generator.uniform(0, 2 * np.pi, size=n)
    local = np.column_stack([sin_polar * np.cos(azimuth), sin_polar * np.sin(azimuth), cos_polar])
    directions = local @ _rotation(generator, 3).T
    # Residual |x − c| − r: Jacobian columns (c, r) = −(direction, 1).
    e = _null_space_residuals(np.column_stack([directions, np.ones(n)]), generator, residual_rms)
    center = _far_point(generator, 3, distance)
    points = center + (radius + e)[:, None] * directions
    return ReferenceSet(
        feature="sphere",
        points=points,
        residuals=e,
        position=center,
        orientation=None,
        size=radius,
    )


def _angle(a: FloatArray, b: FloatArray) -> float:
    """Angle between two lines' directions (sign-insensitive) [rad], accurate near zero."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    if a @ b < 0:
        b = -b
    return float(2.0 * np.arctan2(np.linalg.norm(a - b), np.linalg.norm(a + b)))


def measure_deviation(reference: ReferenceSet) -> dict[str, float]:
    """Fit ``reference.points`` with honed and return the deviations from the truth.

    Returns
    -------
    dict
        ``position_mm`` (plane: distance of the reference point from the fitted plane; line:
        its perpendicular distance from the fitted line; circle/sphere: centre distance),
        ``size_mm`` (radius difference, NaN for planes and lines) and ``angle_rad`` (angle
        between normals or directions, NaN for circles and spheres).

    Examples
    --------
    >>> deviation = measure_deviation(make_reference_sphere(rng=3))
    >>> deviation["position_mm"] < 1e-9, deviation["size_mm"] < 1e-9
    (True, True)
    """
    nan = float("nan")
    ref = reference
    if ref.feature == "plane":
        plane = fit_plane(ref.points)
        assert ref.orientation is not None
        return {
            "position_mm": abs(float(plane.normal @ (ref.position - plane.centroid))),
            "size_mm": nan,
            "angle_rad": _angle(plane.normal, ref.orientation),
        }
    if ref.feature in ("line-2d", "line-3d"):
        line = fit_line(ref.points)
        assert ref.orientation is not None
        offset = ref.position - line.point
        perpendicular = offset - (offset @ line.direction) * line.direction
        return {
            "position_mm": float(np.linalg.norm(perpendicular)),
            "size_mm": nan,
            "angle_rad": _angle(line.direction, ref.orientation),
        }
    fit: Any
    if ref.feature == "sphere":
        fit = fit_sphere(ref.points)
    else:
        residual = "vertical" if ref.feature == "circle-vertical" else "orthogonal"
        fit = fit_circle(ref.points, residual=residual)
    assert ref.size is not None
    return {
        "position_mm": float(np.linalg.norm(fit.center - ref.position)),
        "size_mm": abs(fit.radius - ref.size),
        "angle_rad": nan,
    }


@dataclass(frozen=True, slots=True, kw_only=True)
class KnownAnswerRow(Result):
    """Worst deviations of one feature type over the known-answer suite."""

    feature: str
    n_sets: int
    worst_position_mm: float
    worst_size_mm: float
    worst_angle_rad: float
    min_distance_mm: float
    description: str


def _random_set(feature: str, rng: np.random.Generator) -> tuple[ReferenceSet, str]:
    distance = float(rng.uniform(1000.0, 5000.0))
    n = int(rng.integers(8, 80))
    if feature == "plane":
        size = float(rng.uniform(5.0, 500.0))
        rms = size * float(rng.uniform(1e-5, 1e-2))
        return make_reference_plane(
            n_points=n, size=size, residual_rms=rms, distance=distance, rng=rng
        ), "square patch 5-500 mm"
    if feature in ("line-2d", "line-3d"):
        length = float(rng.uniform(5.0, 500.0))
        rms = length * float(rng.uniform(1e-5, 1e-2))
        return make_reference_line(
            dim=2 if feature == "line-2d" else 3,
            n_points=n,
            length=length,
            residual_rms=rms,
            distance=distance,
            rng=rng,
        ), "segment 5-500 mm"
    if feature in ("circle", "circle-vertical"):
        radius = float(rng.uniform(0.5, 200.0))
        rms = radius * float(rng.uniform(1e-5, 1e-2))
        vertical = feature == "circle-vertical"
        arc = float(rng.uniform(45.0, 170.0 if vertical else 360.0))
        return make_reference_circle(
            n_points=n,
            radius=radius,
            arc_deg=arc,
            residual_rms=rms,
            residual="vertical" if vertical else "orthogonal",
            distance=distance,
            rng=rng,
        ), f"r 0.5-200 mm, arcs 45-{170 if vertical else 360}°"
    radius = float(rng.uniform(0.5, 200.0))
    rms = radius * float(rng.uniform(1e-5, 1e-2))
    cap = float(rng.uniform(60.0, 180.0))
    return make_reference_sphere(
        n_points=n, radius=radius, cap_deg=cap, residual_rms=rms, distance=distance, rng=rng
    ), "r 0.5-200 mm, caps 60-180°"


def run_known_answer_suite(
    *, n_sets: int = 100, rng: np.random.Generator | int | None = 0
) -> list[KnownAnswerRow]:
    """Fit ``n_sets`` random reference sets per feature; report the worst deviations.

    Each set has 8-80 points, its centre 1000-5000 mm from the origin, a random rotation,
    residuals of 1e-5 to 1e-2 of the feature's size, and the ranges in the row's description.

    Parameters
    ----------
    n_sets : int, keyword-only
        Sets per feature.
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness (default seed 0: the table in docs/geometry.md).

    Returns
    -------
    list of KnownAnswerRow
        One row per feature in :data:`REFERENCE_FEATURES`.

    Examples
    --------
    >>> rows = run_known_answer_suite(n_sets=3, rng=1)
    >>> [row.feature for row in rows][:3], max(row.worst_position_mm for row in rows) < 1e-9
    (['plane', 'line-2d', 'line-3d'], True)
    """
    generator = as_rng(rng)
    rows = []
    for feature in REFERENCE_FEATURES:
        worst = {"position_mm": 0.0, "size_mm": float("nan"), "angle_rad": float("nan")}
        closest = float("inf")
        description = ""
        for _ in range(int(n_sets)):
            ref, description = _random_set(feature, generator)
            deviation = measure_deviation(ref)
            for key, value in deviation.items():
                if np.isfinite(value):
                    worst[key] = value if not np.isfinite(worst[key]) else max(worst[key], value)
            closest = min(closest, float(np.min(np.linalg.norm(ref.points, axis=1))))
        rows.append(
            KnownAnswerRow(
                feature=feature,
                n_sets=int(n_sets),
                worst_position_mm=worst["position_mm"],
                worst_size_mm=worst["size_mm"],
                worst_angle_rad=worst["angle_rad"],
                min_distance_mm=closest,
                description=description,
            )
        )
    return rows


def format_known_answer_table(rows: list[KnownAnswerRow]) -> str:
    """The suite's rows as a Markdown table."""

    def cell(value: float) -> str:
        return "—" if not np.isfinite(value) else f"{value:.1e}"

    lines = [
        "| feature | sets | data | worst position [mm] | worst radius [mm] | worst angle [rad] |",
        "|---|---:|---|---:|---:|---:|",
    ]
    for row in rows:
        lines.append(
            f"| {row.feature} | {row.n_sets} | {row.description} | "
            f"{cell(row.worst_position_mm)} | {cell(row.worst_size_mm)} | "
            f"{cell(row.worst_angle_rad)} |"
        )
    return "\n".join(lines)


@dataclass(frozen=True, slots=True, kw_only=True)
class ArcBiasRow(Result):
    """Monte Carlo bias of one circle-fit method on a noisy arc."""

    method: str
    mean_radius_mm: float
    mean_bias_mm: float
    bias_stderr_mm: float
    std_radius_mm: float
    n_trials: int


def simulate_arc_bias(
    *,
    methods: tuple[str, ...] = ("kasa", "pratt", "taubin", "hyper", "geometric"),
    radius: float = 50.0,
    arc_deg: float = 60.0,
    sigma: float = 0.5,
    n_points: int = 30,
    n_trials: int = 2000,
    distance: float = 1000.0,
    rng: np.random.Generator | int | None = 0,
) -> list[ArcBiasRow]:
    """Mean radius error of each circle fit over seeded noisy arcs (Monte Carlo).

    Each trial places ``n_points`` equally spaced points on an arc of ``arc_deg`` of a circle
    of ``radius`` centred ``distance`` from the origin, adds independent Gaussian noise of
    standard deviation ``sigma`` to both coordinates, and fits every method to the same points.

    Parameters
    ----------
    methods : tuple of str, keyword-only
        Methods of :func:`honed.geometry.fit_circle`.
    radius, sigma, distance : float, keyword-only
        True radius, noise standard deviation per coordinate, centre's distance from the
        origin [mm].
    arc_deg : float, keyword-only
        Arc span [deg].
    n_points, n_trials : int, keyword-only
        Points per arc and Monte Carlo trials.
    rng : numpy.random.Generator or int or None, keyword-only
        Randomness (default seed 0: the numbers in docs/geometry.md).

    Returns
    -------
    list of ArcBiasRow
        Per method: mean radius, mean bias ``r̂ − r`` with its Monte Carlo standard error
        ``std / sqrt(n_trials)``, and the standard deviation of ``r̂``.

    Examples
    --------
    >>> rows = simulate_arc_bias(methods=("kasa", "geometric"), n_trials=50, rng=1)
    >>> [row.method for row in rows], rows[0].mean_bias_mm < rows[1].mean_bias_mm
    (['kasa', 'geometric'], True)
    """
    for method in methods:
        check_choice(method, CIRCLE_METHODS, name="method")
    generator = as_rng(rng)
    theta = (
        np.radians(np.linspace(0.0, arc_deg, int(n_points))) + np.pi / 2 - np.radians(arc_deg) / 2
    )
    center = np.array([distance, 0.0])
    exact = center + radius * np.column_stack([np.cos(theta), np.sin(theta)])
    radii = np.empty((int(n_trials), len(methods)))
    for trial in range(int(n_trials)):
        points = exact + generator.normal(0.0, sigma, size=exact.shape)
        for k, method in enumerate(methods):
            radii[trial, k] = fit_circle(points, method=method).radius
    rows = []
    for k, method in enumerate(methods):
        std = float(radii[:, k].std(ddof=1))
        rows.append(
            ArcBiasRow(
                method=method,
                mean_radius_mm=float(radii[:, k].mean()),
                mean_bias_mm=float(radii[:, k].mean() - radius),
                bias_stderr_mm=std / float(np.sqrt(n_trials)),
                std_radius_mm=std,
                n_trials=int(n_trials),
            )
        )
    return rows


def format_arc_bias_table(rows: list[ArcBiasRow]) -> str:
    """The Monte Carlo rows as a Markdown table."""
    lines = [
        "| method | mean radius [mm] | mean bias [mm] | ± MC s.e. [mm] | std of r̂ [mm] |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in rows:
        lines.append(
            f"| {row.method} | {row.mean_radius_mm:.4f} | {row.mean_bias_mm:+.4f} | "
            f"{row.bias_stderr_mm:.4f} | {row.std_radius_mm:.4f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m honed.geometry.reference [known-answer|arc-bias] ...``."""
    parser = argparse.ArgumentParser(
        prog="python -m honed.geometry.reference",
        description="Known-answer suite and short-arc bias study of honed.geometry.",
    )
    sub = parser.add_subparsers(dest="study")
    known = sub.add_parser("known-answer", help="worst deviations over null-space sets")
    known.add_argument("--sets", type=int, default=1000, help="sets per feature (1000)")
    known.add_argument("--seed", type=int, default=0)
    arc = sub.add_parser("arc-bias", help="Monte Carlo radius bias of the circle fits")
    arc.add_argument("--trials", type=int, default=20000, help="Monte Carlo trials (20000)")
    arc.add_argument("--arc-deg", type=float, default=60.0)
    arc.add_argument("--radius", type=float, default=50.0)
    arc.add_argument("--sigma", type=float, default=0.5)
    arc.add_argument("--points", type=int, default=30)
    arc.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.study == "arc-bias":
        rows = simulate_arc_bias(
            radius=args.radius,
            arc_deg=args.arc_deg,
            sigma=args.sigma,
            n_points=args.points,
            n_trials=args.trials,
            rng=args.seed,
        )
        header = (
            f"{args.arc_deg:g}° arc, r = {args.radius:g} mm, σ = {args.sigma:g} mm, "
            f"{args.points} points, {args.trials} trials, seed {args.seed}"
        )
        sys.stdout.write(header + "\n\n" + format_arc_bias_table(rows) + "\n")
    else:
        sets = getattr(args, "sets", 1000)
        seed = getattr(args, "seed", 0)
        table = format_known_answer_table(run_known_answer_suite(n_sets=sets, rng=seed))
        sys.stdout.write(f"{sets} sets per feature, seed {seed}\n\n" + table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Synthetic edge profiles with known truth, for accuracy studies and tests.

The edge is a wedge of angle β whose sharp apex is rounded by a hone tangent to both faces.
The hone is a rational quadratic Bézier curve with control points ``P0`` (separation point on
the rake face, distance Sγ from the sharp apex), ``P1`` (the sharp apex, weight w = sin(β/2))
and ``P2`` (separation point on the flank face, distance Sα).  It is a conic; for K = Sγ/Sα = 1
it is exactly the circular arc of radius r = S·tan(β/2) tangent to both faces, so the same
generator covers symmetric circular hones and asymmetric ("waterfall"/"trumpet") hones.

Faces: the rake face (γ) is on the left (smaller x) of an untilted profile, the flank face (α)
on the right; the edge points to +z.

References
----------
Denkena, B., Biermann, D., 2014, "Cutting edge geometries", CIRP Annals 63(2), pp. 631-653.
doi:10.1016/j.cirp.2014.05.009 (form factors Sγ, Sα, K, Δr).
Piegl, L., Tiller, W., 1997, *The NURBS Book*, 2nd ed., Springer, Sec. 7.3 (circular arcs as
rational quadratic Bézier curves).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import as_rng, check_choice, check_positive
from honed.edge.profile import Profile
from honed.errors import InputError

__all__ = [
    "AccuracyRow",
    "EdgeTruth",
    "edge_model_curve",
    "simulate_accuracy",
    "synthesize_edge_profile",
    "synthesize_notched_profile",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class EdgeTruth(Result):
    """The true geometry behind a synthetic profile (lengths [µm], angles [deg]).

    ``radius_um`` is the radius of the circular hone with the same mean form factor
    S̄ = (Sγ + Sα)/2, i.e. r = S̄·tan(β/2); for K = 1 the hone is exactly that circle and
    ``center_um`` is its centre.
    """

    radius_um: float
    wedge_angle_deg: float
    k_factor: float
    s_gamma_um: float
    s_alpha_um: float
    s_bar_um: float
    delta_r_um: float
    apex_um: NDArray[np.float64]
    center_um: NDArray[np.float64]
    bisector_deg: float
    tilt_deg: float
    noise_um: float
    step_um: float
    n_spikes: int
    n_dropouts: int
    sampling: str

    _units = {"length": "um", "angle": "deg"}


def _bezier(
    p0: NDArray[np.float64],
    p1: NDArray[np.float64],
    p2: NDArray[np.float64],
    w: float,
    t: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Rational quadratic Bézier points at parameters ``t`` (weights 1, w, 1)."""
    b0 = (1.0 - t) ** 2
    b1 = 2.0 * t * (1.0 - t) * w
    b2 = t**2
    den = b0 + b1 + b2
    return (b0[:, None] * p0 + b1[:, None] * p1 + b2[:, None] * p2) / den[:, None]


def edge_model_curve(
    *,
    wedge_angle_deg: float,
    s_gamma_um: float,
    s_alpha_um: float,
    flank_length_um: float,
    n_hone: int = 2001,
) -> NDArray[np.float64]:
    """Polyline of the edge contour in the apex frame (apex at 0, bisector +z), left to right.

    Parameters
    ----------
    wedge_angle_deg : float
        Wedge angle β [deg].
    s_gamma_um, s_alpha_um : float
        Distances from the sharp apex to the separation points on the left (rake) and right
        (flank) faces [µm].
    flank_length_um : float
        Length of each straight face drawn beyond the apex [µm].
    n_hone : int
        Points on the hone.

    Returns
    -------
    ndarray, shape (n_hone + 2, 2)
        (x, z) vertices [µm].

    Examples
    --------
    >>> c = edge_model_curve(wedge_angle_deg=90.0, s_gamma_um=10.0, s_alpha_um=10.0,
    ...                      flank_length_um=50.0, n_hone=5)
    >>> float(np.hypot(*(c[3] - [0.0, -10.0 * np.sqrt(2.0)])))  # on the r = 10 circle
    10.0
    """
    half = math.radians(wedge_angle_deg) / 2.0
    t_left = np.array([-math.sin(half), -math.cos(half)])
    t_right = np.array([math.sin(half), -math.cos(half)])
    p0 = s_gamma_um * t_left
    p2 = s_alpha_um * t_right
    hone = _bezier(p0, np.zeros(2), p2, math.sin(half), np.linspace(0.0, 1.0, n_hone))
    far_left = max(flank_length_um, s_gamma_um * 1.01) * t_left
    far_right = max(flank_length_um, s_alpha_um * 1.01) * t_right
    return np.vstack([far_left, hone, far_right])


def synthesize_edge_profile(
    *,
    radius_um: float,
    wedge_angle_deg: float = 90.0,
    k_factor: float = 1.0,
    tilt_deg: float = 0.0,
    offset_um: tuple[float, float] = (0.0, 0.0),
    step_um: float | None = None,
    length_um: float | None = None,
    noise_um: float = 0.0,
    spike_fraction: float = 0.0,
    spike_um: float | None = None,
    dropout_slope_deg: float | None = None,
    dropout_probability: float = 1.0,
    sampling: str = "height",
    rng: np.random.Generator | int | None = None,
) -> tuple[Profile, EdgeTruth]:
    """Simulate a measured edge profile with known truth.

    Parameters
    ----------
    radius_um : float
        Hone radius r [µm] (for K ≠ 1: the circle with the same mean form factor S̄); 0 gives
        a sharp wedge (no hone).
    wedge_angle_deg : float
        Wedge angle β [deg], between 10 and 170.
    k_factor : float
        Form factor K = Sγ/Sα [-]; 1 is a circular hone, > 1 leans towards the rake face.
    tilt_deg : float
        Rotation of the edge in the profile plane [deg] (positive counter-clockwise); each face
        must stay visible from above: |tilt| < 90 - β/2.
    offset_um : (float, float)
        Position of the sharp apex (x, z) [µm].
    step_um : float, optional
        Sampling step along x [µm]; default ``length_um / 500``.
    length_um : float, optional
        Profile length [µm], centred on the apex; default ``max(8 r, 40)``.
    noise_um : float
        Standard deviation of Gaussian height noise [µm] (normal to the surface for
        ``sampling="contour"``).
    spike_fraction : float
        Fraction of points replaced by spikes [-].
    spike_um : float, optional
        Typical spike height [µm]; spikes are ±``spike_um``·U(0.5, 1.5); default
        ``max(20 noise_um, 2 µm)``.
    dropout_slope_deg : float, optional
        Points where the true surface is steeper than this [deg] become dropouts (NaN) with
        probability ``dropout_probability`` (the instrument's slope limit).
    dropout_probability : float
        Probability of a dropout on a too-steep slope [-].
    sampling : {"height", "contour"}
        ``"height"``: a height map, z sampled at regular x with vertical noise;
        ``"contour"``: points evenly spaced along the contour with noise normal to it (then
        sorted by x).
    rng : numpy.random.Generator, int or None
        Random source.

    Returns
    -------
    profile : Profile
    truth : EdgeTruth

    Raises
    ------
    InputError
        Out-of-range parameters.

    Examples
    --------
    >>> prof, truth = synthesize_edge_profile(radius_um=25.0, wedge_angle_deg=90.0, rng=1)
    >>> prof.n_points, round(truth.delta_r_um, 3)
    (501, 10.355)
    """
    r = float(radius_um)
    if not (math.isfinite(r) and r >= 0.0):
        raise InputError(
            f"radius_um must be a finite radius ≥ 0 µm (0: a sharp wedge); got {radius_um!r}"
        )
    beta_deg = float(wedge_angle_deg)
    if not 10.0 <= beta_deg <= 170.0:
        raise InputError(f"wedge_angle_deg must be between 10 and 170; got {wedge_angle_deg!r}")
    k = check_positive(k_factor, name="k_factor")
    check_choice(sampling, ("height", "contour"), name="sampling")
    if abs(tilt_deg) >= 90.0 - beta_deg / 2.0:
        raise InputError(
            f"tilt_deg={tilt_deg!r} hides a face of a {beta_deg:g}° wedge from above; "
            f"keep |tilt| below {90.0 - beta_deg / 2.0:g}°"
        )
    if noise_um < 0 or not math.isfinite(noise_um):
        raise InputError(f"noise_um must be zero or positive; got {noise_um!r}")
    if not 0.0 <= spike_fraction < 0.5:
        raise InputError(f"spike_fraction must be in [0, 0.5); got {spike_fraction!r}")
    gen = as_rng(rng)
    length = max(8.0 * r, 40.0) if length_um is None else check_positive(length_um, name="length")
    step = length / 500.0 if step_um is None else check_positive(step_um, name="step_um")
    half = math.radians(beta_deg) / 2.0
    s_bar = r / math.tan(half)
    s_gamma = 2.0 * s_bar * k / (1.0 + k)
    s_alpha = 2.0 * s_bar / (1.0 + k)
    if r > 0.0:
        curve = edge_model_curve(
            wedge_angle_deg=beta_deg,
            s_gamma_um=s_gamma,
            s_alpha_um=s_alpha,
            flank_length_um=2.0 * length + 4.0 * s_bar,
            n_hone=20001,
        )
        # Δr: distance from the sharp apex to the hone along the bisector (x = 0 here).
        i = int(np.searchsorted(curve[:, 0], 0.0))
        a, b = curve[i - 1], curve[i]
        delta_r = -float(a[1] + (b[1] - a[1]) * (0.0 - a[0]) / (b[0] - a[0]))
    else:  # a sharp wedge
        far = 2.0 * length
        curve = np.array(
            [[-far * math.sin(half), -far * math.cos(half)], [0.0, 0.0]]
            + [[far * math.sin(half), -far * math.cos(half)]]
        )
        delta_r = 0.0
    tilt = math.radians(tilt_deg)
    rot = np.array([[math.cos(tilt), -math.sin(tilt)], [math.sin(tilt), math.cos(tilt)]])
    offset = np.asarray(offset_um, dtype=float)
    world = curve @ rot.T + offset
    center_local = np.array([0.0, -r / math.sin(half)])
    center = rot @ center_local + offset
    n_spikes = 0
    if sampling == "height":
        x = offset[0] + np.arange(-length / 2.0, length / 2.0 + 0.5 * step, step)
        z_true = np.interp(x, world[:, 0], world[:, 1])
        slope = np.gradient(z_true, x)
        z = z_true + (gen.normal(0.0, noise_um, x.size) if noise_um > 0 else 0.0)
    else:
        seg = np.hypot(*np.diff(world, axis=0).T)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        mid = float(np.interp(offset[0], world[:, 0], arc))
        s = mid + np.arange(-length / 2.0, length / 2.0 + 0.5 * step, step)
        px = np.interp(s, arc, world[:, 0])
        pz = np.interp(s, arc, world[:, 1])
        tx, tz = np.gradient(px), np.gradient(pz)
        norm = np.hypot(tx, tz)
        nx, nz = -tz / norm, tx / norm
        e = gen.normal(0.0, noise_um, s.size) if noise_um > 0 else np.zeros(s.size)
        x, z = px + e * nx, pz + e * nz
        order = np.argsort(x, kind="stable")
        x, z = x[order], z[order]
        keep = np.concatenate([[True], np.diff(x) > 0])
        x, z = x[keep], z[keep]
        slope = np.gradient(np.interp(x, world[:, 0], world[:, 1]), x)
    if spike_fraction > 0:
        height = max(20.0 * noise_um, 2.0) if spike_um is None else float(spike_um)
        n_spikes = int(round(spike_fraction * x.size))
        idx = gen.choice(x.size, size=n_spikes, replace=False)
        sign = gen.choice([-1.0, 1.0], size=n_spikes)
        z = np.array(z, dtype=float)
        z[idx] += sign * height * gen.uniform(0.5, 1.5, n_spikes)
    z = np.array(z, dtype=float)
    n_dropouts = 0
    if dropout_slope_deg is not None:
        steep = np.degrees(np.arctan(np.abs(slope))) > float(dropout_slope_deg)
        lost = steep & (gen.uniform(size=x.size) < dropout_probability)
        n_dropouts = int(np.count_nonzero(lost))
        z[lost] = np.nan
    truth = EdgeTruth(
        radius_um=r,
        wedge_angle_deg=beta_deg,
        k_factor=k,
        s_gamma_um=s_gamma,
        s_alpha_um=s_alpha,
        s_bar_um=s_bar,
        delta_r_um=delta_r,
        apex_um=offset.copy(),
        center_um=center,
        bisector_deg=90.0 + float(tilt_deg),
        tilt_deg=float(tilt_deg),
        noise_um=float(noise_um),
        step_um=step,
        n_spikes=n_spikes,
        n_dropouts=n_dropouts,
        sampling=sampling,
    )
    return Profile(x=np.asarray(x, dtype=float), z=z, source="synthetic"), truth


def synthesize_notched_profile(
    *,
    notch_radius_um: float,
    notch_depth_um: float | None = None,
    wedge_angle_deg: float = 90.0,
    tilt_deg: float = 0.0,
    offset_um: tuple[float, float] = (0.0, 0.0),
    step_um: float | None = None,
    length_um: float | None = None,
    noise_um: float = 0.0,
    spike_fraction: float = 0.0,
    spike_um: float | None = None,
    rng: np.random.Generator | int | None = None,
) -> tuple[Profile, EdgeTruth]:
    """Simulate a wedge whose apex is cut by a concave circular notch (a chipped edge).

    There is no hone: the faces run into a circular notch of radius R, centred on the
    bisector above the apex, whose lowest point lies ``notch_depth_um`` below the sharp apex;
    the profile has a corner where each face meets the notch.  ``truth.radius_um`` is -R and
    ``truth.delta_r_um`` is minus the depth; the form factors are NaN.  Height-map sampling,
    noise and spikes as in :func:`synthesize_edge_profile`.

    Parameters
    ----------
    notch_radius_um : float
        Radius R of the notch [µm].
    notch_depth_um : float, optional
        Depth of the notch below the sharp apex [µm], between 0 and R; default R/2.
    wedge_angle_deg, tilt_deg, offset_um, step_um, length_um, noise_um, spike_fraction, \
spike_um, rng
        As for :func:`synthesize_edge_profile` (default length max(8 R, 40) µm).

    Returns
    -------
    profile : Profile
    truth : EdgeTruth

    Examples
    --------
    >>> prof, truth = synthesize_notched_profile(notch_radius_um=20.0, rng=1)
    >>> truth.radius_um, round(float(prof.z.max()), 1)  # the corners, 8.2 µm below the apex
    (-20.0, -8.3)
    """
    big_r = check_positive(notch_radius_um, name="notch_radius_um", unit="µm")
    depth = 0.5 * big_r if notch_depth_um is None else float(notch_depth_um)
    if not 0.0 < depth < big_r:
        raise InputError(
            f"notch_depth_um must be between 0 and the notch radius {big_r:g} µm; got "
            f"{notch_depth_um!r}"
        )
    beta_deg = float(wedge_angle_deg)
    if not 10.0 <= beta_deg <= 170.0:
        raise InputError(f"wedge_angle_deg must be between 10 and 170; got {wedge_angle_deg!r}")
    if abs(tilt_deg) >= 90.0 - beta_deg / 2.0:
        raise InputError(
            f"tilt_deg={tilt_deg!r} hides a face of a {beta_deg:g}° wedge from above; "
            f"keep |tilt| below {90.0 - beta_deg / 2.0:g}°"
        )
    if noise_um < 0 or not math.isfinite(noise_um):
        raise InputError(f"noise_um must be zero or positive; got {noise_um!r}")
    if not 0.0 <= spike_fraction < 0.5:
        raise InputError(f"spike_fraction must be in [0, 0.5); got {spike_fraction!r}")
    gen = as_rng(rng)
    length = (
        max(8.0 * big_r, 40.0) if length_um is None else check_positive(length_um, name="length")
    )
    step = length / 500.0 if step_um is None else check_positive(step_um, name="step_um")
    half = math.radians(beta_deg) / 2.0
    # Local frame (apex 0, bisector +z): faces z = -|x| cot(β/2), notch circle centred at
    # (0, R - depth); the profile is the lower of the two.
    far = 2.0 * length + 4.0 * big_r
    xl = np.linspace(-far, far, 40001)
    xl = np.union1d(xl, np.linspace(-big_r, big_r, 20001))
    face = -np.abs(xl) / math.tan(half)
    under = big_r * big_r - xl * xl
    circle = np.where(under > 0, (big_r - depth) - np.sqrt(np.maximum(under, 0.0)), np.inf)
    local = np.column_stack([xl, np.minimum(face, circle)])
    tilt = math.radians(tilt_deg)
    rot = np.array([[math.cos(tilt), -math.sin(tilt)], [math.sin(tilt), math.cos(tilt)]])
    offset = np.asarray(offset_um, dtype=float)
    world = local @ rot.T + offset
    order = np.argsort(world[:, 0], kind="stable")
    world = world[order]
    x = offset[0] + np.arange(-length / 2.0, length / 2.0 + 0.5 * step, step)
    z = np.interp(x, world[:, 0], world[:, 1])
    if noise_um > 0:
        z = z + gen.normal(0.0, noise_um, x.size)
    n_spikes = 0
    if spike_fraction > 0:
        height = max(20.0 * noise_um, 2.0) if spike_um is None else float(spike_um)
        n_spikes = int(round(spike_fraction * x.size))
        idx = gen.choice(x.size, size=n_spikes, replace=False)
        sign = gen.choice([-1.0, 1.0], size=n_spikes)
        z = np.array(z, dtype=float)
        z[idx] += sign * height * gen.uniform(0.5, 1.5, n_spikes)
    nan = math.nan
    truth = EdgeTruth(
        radius_um=-big_r,
        wedge_angle_deg=beta_deg,
        k_factor=nan,
        s_gamma_um=nan,
        s_alpha_um=nan,
        s_bar_um=nan,
        delta_r_um=-depth,
        apex_um=offset.copy(),
        center_um=rot @ np.array([0.0, big_r - depth]) + offset,
        bisector_deg=90.0 + float(tilt_deg),
        tilt_deg=float(tilt_deg),
        noise_um=float(noise_um),
        step_um=step,
        n_spikes=n_spikes,
        n_dropouts=0,
        sampling="height",
    )
    return Profile(x=x, z=np.asarray(z, dtype=float), source="synthetic notch"), truth


# --------------------------------------------------------------------------------------------
# Accuracy study
# --------------------------------------------------------------------------------------------

CircleFitter = Callable[[NDArray[np.float64]], tuple[float, float]]
"""A peer circle fit: (n, 2) hone points [µm] -> (radius, its standard error or NaN)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class AccuracyRow(Result):
    """Accuracy of one method at one (r, β, σ) condition over ``n_trials`` simulated profiles.

    ``bias_pct`` = 100·(mean r̂ - r)/r; ``spread_um`` the standard deviation of r̂;
    ``stderr_ratio`` = mean reported standard error / observed spread (1 = honest);
    ``coverage_95`` the fraction of trials with |r̂ - r| ≤ 1.96·reported stderr;
    ``n_failed`` trials that raised or gave no estimate.
    """

    method: str
    radius_um: float
    wedge_angle_deg: float
    noise_um: float
    n_trials: int
    bias_pct: float
    spread_um: float
    mean_stderr_um: float
    stderr_ratio: float
    coverage_95: float
    n_failed: int


def _summarize(
    method: str, r: float, beta: float, sigma: float, est: list[tuple[float, float]], n: int
) -> AccuracyRow:
    good = [(a, b) for a, b in est if math.isfinite(a)]
    values = np.array([a for a, _ in good])
    ses = np.array([b for _, b in good])
    if values.size < 2:
        nan = math.nan
        return AccuracyRow(
            method=method,
            radius_um=r,
            wedge_angle_deg=beta,
            noise_um=sigma,
            n_trials=n,
            bias_pct=nan,
            spread_um=nan,
            mean_stderr_um=nan,
            stderr_ratio=nan,
            coverage_95=nan,
            n_failed=n - values.size,
        )
    spread = float(np.std(values, ddof=1))
    finite_se = ses[np.isfinite(ses)]
    mean_se = float(np.mean(finite_se)) if finite_se.size else math.nan
    with np.errstate(all="ignore"):
        covered = np.abs(values - r) <= 1.96 * ses
    return AccuracyRow(
        method=method,
        radius_um=r,
        wedge_angle_deg=beta,
        noise_um=sigma,
        n_trials=n,
        bias_pct=float(100.0 * (np.mean(values) - r) / r),
        spread_um=spread,
        mean_stderr_um=mean_se,
        stderr_ratio=mean_se / spread if spread > 0 else math.nan,
        coverage_95=float(np.mean(covered)) if finite_se.size else math.nan,
        n_failed=n - values.size,
    )


def simulate_accuracy(
    *,
    radii_um: Sequence[float] = (5.0, 10.0, 25.0, 50.0, 150.0),
    wedge_angles_deg: Sequence[float] = (60.0, 75.0, 90.0),
    noises_um: Sequence[float] = (0.01, 0.05, 0.25, 1.0),
    n_trials: int = 200,
    spike_fraction: float = 0.02,
    methods: Sequence[str] = ("global", "segmented", "kasa", "taubin"),
    peers: Mapping[str, CircleFitter] | None = None,
    rng: np.random.Generator | int | None = 0,
) -> list[AccuracyRow]:
    """Bias, spread and standard-error coverage of radius estimates on synthetic profiles.

    For every (r, β, σ) condition ``n_trials`` height-map profiles (500 points over
    max(8 r, 40) µm, random tilt within ±5°, random apex offset, ``spike_fraction`` spikes)
    are simulated and measured by each method:

    - ``"global"``: :func:`~honed.edge.radius.measure_edge_radii` (robust line–arc–line);
    - ``"segmented"``: the classic threshold + geometric circle (vertical residuals);
    - ``"kasa"``, ``"taubin"``: algebraic circles (:func:`honed.geometry.fit_circle`) on the
      same thresholded hone points -- the usual quick approach;
    - ``peers``: any further circle fits on those hone points (e.g. the ``circle-fit``
      package), by name.

    Parameters
    ----------
    radii_um, wedge_angles_deg, noises_um : sequence of float
        The grid of true radius [µm], wedge angle [deg] and height noise σ [µm].
    n_trials : int
        Profiles per condition.
    spike_fraction : float
        Fraction of spike points in every profile [-].
    methods : sequence of str
        Built-in methods to run.
    peers : mapping of str to callable, optional
        Extra circle fits ``points -> (radius, stderr)`` on the thresholded hone.
    rng : numpy.random.Generator, int or None

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = simulate_accuracy(radii_um=[25.0], wedge_angles_deg=[75.0], noises_um=[0.1],
    ...                          n_trials=20, methods=["global"], rng=1)
    >>> abs(rows[0].bias_pct) < 1.0, rows[0].n_failed
    (True, 0)
    """
    import warnings

    from honed.edge.radius import measure_edge_radii, segment_hone
    from honed.errors import HonedError, HonedWarning
    from honed.geometry import fit_circle

    gen = as_rng(rng)
    extra = dict(peers or {})
    rows: list[AccuracyRow] = []
    for r in radii_um:
        for beta in wedge_angles_deg:
            for sigma in noises_um:
                profiles = []
                for _ in range(int(n_trials)):
                    prof, _truth = synthesize_edge_profile(
                        radius_um=r,
                        wedge_angle_deg=beta,
                        tilt_deg=float(gen.uniform(-5.0, 5.0)),
                        offset_um=(float(gen.uniform(-1.0, 1.0)), float(gen.uniform(-1, 1))),
                        noise_um=sigma,
                        spike_fraction=spike_fraction,
                        rng=gen,
                    )
                    profiles.append(prof)
                results: dict[str, list[tuple[float, float]]] = {}
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", HonedWarning)
                    if "global" in methods:
                        try:
                            fits = measure_edge_radii(profiles)
                            results["global"] = [(f.radius_um, f.radius_stderr_um) for f in fits]
                        except HonedError:
                            results["global"] = []
                            for prof in profiles:
                                try:
                                    f = measure_edge_radii([prof])[0]
                                    results["global"].append((f.radius_um, f.radius_stderr_um))
                                except HonedError:
                                    results["global"].append((math.nan, math.nan))
                    hone_methods = [m for m in methods if m != "global"] + list(extra)
                    for name in hone_methods:
                        results[name] = []
                    for prof in profiles:
                        pts: NDArray[np.float64] | None
                        try:
                            seg = segment_hone(prof)
                            pts = np.column_stack([prof.x, prof.z])[seg.hone_mask]
                        except HonedError:
                            pts = None
                        for name in hone_methods:
                            value = (math.nan, math.nan)
                            if pts is not None and pts.shape[0] >= 5:
                                try:
                                    if name in ("segmented", "kasa", "taubin"):
                                        fit = fit_circle(
                                            pts,
                                            method="geometric" if name == "segmented" else name,
                                            residual="vertical"
                                            if name == "segmented"
                                            else "orthogonal",
                                        )
                                        value = (fit.radius, fit.radius_stderr)
                                    else:
                                        value = extra[name](pts)
                                except (HonedError, ValueError, np.linalg.LinAlgError):
                                    pass
                            results[name].append(value)
                for name, est in results.items():
                    rows.append(
                        _summarize(name, float(r), float(beta), float(sigma), est, n_trials)
                    )
    return rows

"""A virtual CMM, PLT probe, touch probe and polyhedron: the experiment of Smith & Zheng, Sec. 9.

Everything here is generated from known parameters, so the calibration, localization and
validation code can be checked against the truth:

- :func:`make_polyhedron` -- an m-facet pyramid with facet angle α (three facets, α = 60° in
  the paper), placed and rotated in the CMM frame.
- :func:`simulate_measurements` -- PLT readings on the facets for a probe (t, a) with noise.
- :func:`simulate_touch_points` -- touch-probe triggers (offset t_T, tip radius r_T) with noise.
- :func:`simulate_experiment` -- the nine-step validation of Sec. 9 (localize, calibrate, move
  and rotate, measure with both probes, compare), with the noise levels of Table 1.
- :func:`simulate_sphere_measurements`, :func:`simulate_sphere_touch_points` -- readings and
  touch points on a reference sphere (:mod:`honed.probe.sphere`).
- :func:`plant_outliers` -- gross errors added to a chosen fraction of the readings, with
  their positions returned (the truth for outlier tests).

Geometry convention.  The facet angle α is the angle between a facet and the pyramid's axis
(the facet normal is tilted 90° − α from the axis), so that with the beam along −axis every
facet is seen at the approach angle θ = 90° − α; α = 60° gives θ = 30°.

References
----------
Smith, K. B. and Zheng, Y. F., J. Manuf. Sci. Eng. 122 (2000).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._results import Result
from honed._validation import as_array, as_rng, check_choice, check_positive
from honed.errors import InputError
from honed.probe.calibrate import ProbeCalibration, calibrate_probe
from honed.probe.localize import Localization, TouchPoints, localize_artifact, make_touch_points
from honed.probe.model import Artifact, Measurements, make_artifact, make_measurements
from honed.probe.sphere import SphereArtifact
from honed.probe.validate import Validation, validate_calibration

__all__ = [
    "PROBE_NOISE",
    "TABLE1",
    "Experiment",
    "Polyhedron",
    "TableSummary",
    "make_polyhedron",
    "plant_outliers",
    "rotation_matrix",
    "simulate_experiment",
    "simulate_measurements",
    "simulate_sphere_measurements",
    "simulate_sphere_touch_points",
    "simulate_tables",
    "simulate_touch_points",
]

#: Table 1 of Smith & Zheng: ROR [µm], SDR [µm], ABL [arcmin] of the angle-block test.
TABLE1: dict[str, dict[str, float]] = {
    "touch": {"ror_um": 2.4, "sdr_um": 0.53, "abl_arcmin": -0.16},
    "plt-a": {"ror_um": 485.0, "sdr_um": 80.0, "abl_arcmin": 32.7},
    "plt-b": {"ror_um": 11.0, "sdr_um": 2.18, "abl_arcmin": 0.44},
}

#: Reading noise (standard deviation) of each probe [mm]: the SDR of Table 1.
PROBE_NOISE: dict[str, float] = {k: v["sdr_um"] * 1e-3 for k, v in TABLE1.items()}


def rotation_matrix(axis: ArrayLike, angle_deg: float) -> NDArray[np.float64]:
    """Rotation by ``angle_deg`` [deg] about ``axis`` (Rodrigues' formula).

    Examples
    --------
    >>> rotation_matrix([0, 0, 1], 90.0) @ [1.0, 0.0, 0.0]
    array([0., 1., 0.])
    """
    k = as_array(axis, name="axis", ndim=1)
    norm = float(np.linalg.norm(k))
    if k.shape != (3,) or norm == 0:
        raise InputError(f"axis must be a nonzero 3-vector; got {k.tolist()}")
    k = k / norm
    th = np.radians(float(angle_deg))
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
    return np.asarray(np.where(np.abs(R) < 1e-15, 0.0, R), dtype=float)


@dataclass(frozen=True, slots=True, kw_only=True)
class Polyhedron(Result):
    """A pyramid artifact in the CMM frame.

    Attributes
    ----------
    artifact : Artifact
        The exact facet planes (outward normals).
    centers : ndarray, shape (m, 3)
        A point in the middle of each facet's measuring patch [mm].
    along : ndarray, shape (m, 3)
        Unit in-plane direction down each facet, away from the apex.
    across : ndarray, shape (m, 3)
        Unit in-plane direction along each facet, perpendicular to ``along``.
    apex : ndarray, shape (3,)
        Apex position [mm].
    axis : ndarray, shape (3,)
        Unit symmetry axis (pointing out through the apex).
    facet_angle_deg : float
        α [deg].
    """

    artifact: Artifact
    centers: NDArray[np.float64]
    along: NDArray[np.float64]
    across: NDArray[np.float64]
    apex: NDArray[np.float64]
    axis: NDArray[np.float64]
    facet_angle_deg: float

    def moved(self, rotation: ArrayLike, translation: ArrayLike) -> Polyhedron:
        """The same body after x → R x + c (rotation about the CMM origin, then translation)."""
        R = as_array(rotation, name="rotation")
        c = as_array(translation, name="translation", ndim=1)
        n = self.artifact.normal @ R.T
        apex = R @ self.apex + c
        d = n @ apex
        return Polyhedron(
            artifact=make_artifact(self.artifact.facet, n, d),
            centers=self.centers @ R.T + c,
            along=self.along @ R.T,
            across=self.across @ R.T,
            apex=apex,
            axis=R @ self.axis,
            facet_angle_deg=self.facet_angle_deg,
        )


def make_polyhedron(
    *,
    facet_angle_deg: float = 60.0,
    n_facets: int = 3,
    apex: ArrayLike = (0.0, 0.0, 0.0),
    rotation: ArrayLike | None = None,
    patch_distance: float = 15.0,
    first_facet: int = 1,
) -> Polyhedron:
    """An m-facet pyramid with facet angle α, apex at ``apex``, axis R·z.

    Parameters
    ----------
    facet_angle_deg : float
        α, the angle between each facet and the axis [deg], 0 < α < 90.
    n_facets : int
        m ≥ 3 facets at equal azimuth spacing.
    apex : array_like, shape (3,)
        Apex position in the CMM frame [mm].
    rotation : array_like, shape (3, 3), optional
        Orientation (applied about the apex); identity means axis +z.
    patch_distance : float
        Distance from the apex, along each facet, of the measuring patch centre [mm].
    first_facet : int
        Id of the first facet; the others follow.

    Returns
    -------
    Polyhedron

    Examples
    --------
    >>> body = make_polyhedron(facet_angle_deg=60.0)
    >>> np.degrees(np.arccos(body.artifact.normal @ [0, 0, 1])).round(6)
    array([30., 30., 30.])
    """
    alpha = check_positive(facet_angle_deg, name="facet_angle_deg", unit="deg")
    if alpha >= 90.0:
        raise InputError(f"facet_angle_deg must be below 90 deg; got {facet_angle_deg!r}")
    if int(n_facets) != n_facets or n_facets < 3:
        raise InputError(f"n_facets must be an integer >= 3; got {n_facets!r}")
    m = int(n_facets)
    tilt = np.radians(90.0 - alpha)
    phi = 2 * np.pi * np.arange(m) / m
    radial = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(m)])
    z = np.array([0.0, 0.0, 1.0])
    normal = np.cos(tilt) * z + np.sin(tilt) * radial
    along = -np.sin(tilt) * z + np.cos(tilt) * radial
    across = np.cross(normal, along)
    R = np.eye(3) if rotation is None else as_array(rotation, name="rotation")
    p = as_array(apex, name="apex", ndim=1)
    normal, along, across = normal @ R.T, along @ R.T, across @ R.T
    centers = p + float(patch_distance) * along
    ids = np.arange(first_facet, first_facet + m)
    return Polyhedron(
        artifact=make_artifact(ids, normal, normal @ p),
        centers=centers,
        along=along,
        across=across,
        apex=p,
        axis=R @ z,
        facet_angle_deg=alpha,
    )


def _patch_points(body: Polyhedron, k: int, half_width: float) -> NDArray[np.float64]:
    """A √k × √k-ish grid of targets on every facet: (m, k, 3)."""
    side = int(np.ceil(np.sqrt(k)))
    u = np.linspace(-half_width, half_width, side)
    uu, vv = np.meshgrid(u, u, indexing="ij")
    grid = np.column_stack([uu.ravel(), vv.ravel()])[:k]
    return (
        body.centers[:, None, :]
        + grid[None, :, 0, None] * body.along[:, None, :]
        + grid[None, :, 1, None] * body.across[:, None, :]
    )


def simulate_measurements(
    body: Polyhedron,
    *,
    t: ArrayLike,
    a: ArrayLike,
    gamma: ArrayLike,
    half_width: float = 6.0,
    noise_gamma: float = 0.0,
    noise_quill: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> Measurements:
    """PLT readings on every facet of ``body`` for a probe with parameters (t, a).

    The beam of reading i on facet j hits the target X_ij (a grid over the facet patch); the
    quill is placed at P_q = X_ij − t − γ_ij a so that Eq. (2) holds exactly; then noise is
    added to the reported γ and P_q.

    Parameters
    ----------
    body : Polyhedron
        The artifact (see :func:`make_polyhedron`).
    t : array_like, shape (3,)
        True translational vector [mm].
    a : array_like, shape (3,)
        True approach vector [1].  A probe whose readings are short by a factor s
        (γ_read = γ_true / s) is simulated by ``a = s · beam direction``.
    gamma : array_like, shape (k,) or (m, k)
        Readings γ_ij [mm] (the same on every facet, or one row per facet).
    half_width : float
        Half the side of the square patch of targets on each facet [mm].
    noise_gamma : float
        Standard deviation of the reading noise [mm].
    noise_quill : float
        Standard deviation of the CMM position noise per axis [mm].
    rng : Generator, int or None
        Random source.

    Returns
    -------
    Measurements
        Rows ordered by facet, then reading.

    Examples
    --------
    >>> body = make_polyhedron(apex=[100.0, 50.0, -200.0])
    >>> m = simulate_measurements(body, t=[0, 0, -80.0], a=[0, 0, -1.0], gamma=[-1, 0, 1.0])
    >>> m.n_points
    9
    """
    tv = as_array(t, name="t", ndim=1)
    av = as_array(a, name="a", ndim=1)
    art = body.artifact
    m = art.n_facets
    g = as_array(gamma, name="gamma")
    if g.ndim == 1:
        g = np.broadcast_to(g, (m, g.shape[0]))
    if g.ndim != 2 or g.shape[0] != m:
        raise InputError(f"gamma must have shape (k,) or ({m}, k); got {g.shape}")
    k = g.shape[1]
    generator = as_rng(rng)
    targets = _patch_points(body, k, half_width)  # (m, k, 3)
    quill = targets - tv - g[..., None] * av  # Eq. (2) inverted
    gamma_read = g.copy()
    if noise_gamma > 0:
        gamma_read = gamma_read + noise_gamma * generator.standard_normal(g.shape)
    if noise_quill > 0:
        quill = quill + noise_quill * generator.standard_normal(quill.shape)
    facet = np.repeat(art.facet, k)
    return make_measurements(facet, quill.reshape(-1, 3), gamma_read.ravel())


def simulate_touch_points(
    body: Polyhedron,
    *,
    tip_offset: ArrayLike,
    tip_radius: float,
    n_points: int = 16,
    half_width: float = 6.0,
    noise: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> TouchPoints:
    """Touch-probe triggers on every facet: P_q = X + r_T n − t_T (Eq. 1) plus noise along n.

    Returns
    -------
    TouchPoints

    Examples
    --------
    >>> body = make_polyhedron()
    >>> simulate_touch_points(body, tip_offset=[0, 0, -100.0], tip_radius=0.5).quill.shape
    (48, 3)
    """
    off = as_array(tip_offset, name="tip_offset", ndim=1)
    art = body.artifact
    generator = as_rng(rng)
    targets = _patch_points(body, n_points, half_width)
    centre = targets + float(tip_radius) * art.normal[:, None, :]  # Eq. (1) inverted
    quill = centre - off
    if noise > 0:
        quill = (
            quill
            + (noise * generator.standard_normal(targets.shape[:2]))[..., None]
            * art.normal[:, None, :]
        )
    return make_touch_points(np.repeat(art.facet, n_points), quill.reshape(-1, 3))


@dataclass(frozen=True, slots=True, kw_only=True)
class Experiment(Result):
    """The simulated nine-step validation of Sec. 9 (see :func:`simulate_experiment`).

    Attributes
    ----------
    probe : str
        Probe model (noise level from Table 1).
    noise_gamma, noise_touch : float
        Reading noise of the PLT and touch probes [mm].
    t_true, a_true : ndarray, shape (3,)
        The PLT probe's true parameters.
    tip_offset : ndarray, shape (3,)
        Touch probe offset t_T [mm]; tip radius ``tip_radius`` [mm].
    body_calibration, body_validation : Polyhedron
        The artifact at the calibration and the validation (moved and rotated) positions.
    touch_calibration, touch_validation : TouchPoints
        Touch-probe points at the two positions (steps 3 and 8).
    localization_calibration, localization_validation : Localization
        The localized artifacts (steps 3 and 8).
    measurements_calibration, measurements_validation : Measurements
        PLT readings at the two positions (steps 4 and 6).
    calibration : ProbeCalibration
        Step 4.
    validation : Validation
        Step 9: ε_n, ε_d, ε_r per facet.
    """

    probe: str
    seed: int | None
    noise_gamma: float
    noise_touch: float
    t_true: NDArray[np.float64]
    a_true: NDArray[np.float64]
    tip_offset: NDArray[np.float64]
    tip_radius: float
    body_calibration: Polyhedron
    body_validation: Polyhedron
    touch_calibration: TouchPoints
    touch_validation: TouchPoints
    localization_calibration: Localization
    localization_validation: Localization
    measurements_calibration: Measurements
    measurements_validation: Measurements
    calibration: ProbeCalibration
    validation: Validation

    _exclude_from_dict = (
        "touch_calibration",
        "touch_validation",
        "measurements_calibration",
        "measurements_validation",
        "body_calibration",
        "body_validation",
    )

    _units = {"noise_gamma": "mm", "noise_touch": "mm", "t_true": "mm"}


#: Default true PLT probe: offset from the touch-probe centre and a slightly tilted beam.
DEFAULT_T = (32.0, -18.5, -95.0)
DEFAULT_A = (0.015, -0.02, -1.0)


def simulate_experiment(
    *,
    probe: str = "plt-b",
    seed: int | None = 0,
    facet_angle_deg: float = 60.0,
    points_per_facet: int = 16,
    gamma_range: tuple[float, float] = (-2.0, 2.0),
    noise_gamma: float | None = None,
    noise_touch: float | None = None,
    t: ArrayLike = DEFAULT_T,
    a: ArrayLike = DEFAULT_A,
    tip_offset: ArrayLike = (0.0, 0.0, -120.0),
    tip_radius: float = 0.5,
    method: str = "linear",
) -> Experiment:
    """Simulate the validation experiment of Sec. 9 with the noise levels of Table 1.

    Steps: (1) the touch probe is calibrated (t_T, r_T known); (2–3) the three-facet artifact
    (α = 60°) is localized with the touch probe at the calibration position; (4) the PLT probe
    is calibrated on it; (5) the artifact is moved and rotated; (6) it is measured with the PLT
    probe and (7–8) with the touch probe; (9) the PLT planes are compared with the touch-probe
    planes (Eqs. 20–28, both the λ method and the orthogonal fit).

    Parameters
    ----------
    probe : {"plt-a", "plt-b", "touch"}
        PLT noise level: the SDR of Table 1 (80, 2.18, 0.53 µm).
    seed : int or None
        Random seed.
    facet_angle_deg : float
        α [deg].
    points_per_facet : int
        Readings per facet (16 in the paper, Eq. 21), also used for the touch points.
    gamma_range : (float, float)
        Smallest and largest reading on each facet [mm].
    noise_gamma, noise_touch : float, optional
        Override the reading noise of the PLT probe and of the touch probe [mm].
    t, a : array_like, shape (3,)
        True PLT parameters (a is normalized).
    tip_offset, tip_radius : array_like, float
        Touch probe t_T and r_T [mm] (the paper's tip has a 1 mm diameter).
    method : {"linear", "unit"}
        Calibration method.

    Returns
    -------
    Experiment

    Examples
    --------
    >>> exp = simulate_experiment(probe="plt-b", seed=1)
    >>> bool(np.all(exp.validation.orthogonal.eps_n_rad < 2e-3))
    True
    """
    check_choice(probe, tuple(PROBE_NOISE), name="probe")
    sd_gamma = PROBE_NOISE[probe] if noise_gamma is None else float(noise_gamma)
    sd_touch = PROBE_NOISE["touch"] if noise_touch is None else float(noise_touch)
    rng = as_rng(seed)
    a_true = as_array(a, name="a", ndim=1)
    a_true = a_true / np.linalg.norm(a_true)
    t_true = as_array(t, name="t", ndim=1)
    off = as_array(tip_offset, name="tip_offset", ndim=1)
    k = int(points_per_facet)
    lo, hi = gamma_range
    # Readings over the range, in a shuffled order so γ is not tied to the patch position.
    base = np.linspace(float(lo), float(hi), k)
    body_cal = make_polyhedron(facet_angle_deg=facet_angle_deg, apex=(250.0, 180.0, -320.0))
    moved = rotation_matrix([0.3, -0.2, 1.0], 35.0) @ rotation_matrix([1.0, 0.0, 0.0], 8.0)
    body_val = body_cal.moved(moved, np.array([-120.0, 310.0, -300.0]) - moved @ body_cal.apex)
    # Steps 2-3: localize the artifact with the touch probe.
    touch_cal = simulate_touch_points(
        body_cal, tip_offset=off, tip_radius=tip_radius, n_points=k, noise=sd_touch, rng=rng
    )
    loc_cal = localize_artifact(touch_cal, tip_radius=tip_radius, tip_offset=off)
    # Step 4: calibrate the PLT probe on the localized artifact.
    g_cal = np.stack([rng.permutation(base) for _ in range(body_cal.artifact.n_facets)])
    meas_cal = simulate_measurements(
        body_cal, t=t_true, a=a_true, gamma=g_cal, noise_gamma=sd_gamma, rng=rng
    )
    cal = calibrate_probe(meas_cal, loc_cal.artifact, method=method)
    # Steps 5-8: move, measure with the PLT probe and the touch probe.
    g_val = np.stack([rng.permutation(base) for _ in range(body_val.artifact.n_facets)])
    meas_val = simulate_measurements(
        body_val, t=t_true, a=a_true, gamma=g_val, noise_gamma=sd_gamma, rng=rng
    )
    touch_val = simulate_touch_points(
        body_val, tip_offset=off, tip_radius=tip_radius, n_points=k, noise=sd_touch, rng=rng
    )
    loc_val = localize_artifact(touch_val, tip_radius=tip_radius, tip_offset=off)
    # Step 9: compare.
    val = validate_calibration(
        meas_val, loc_val.artifact, t=cal.t, a=cal.a, gamma_reference=cal.gamma_reference
    )
    return Experiment(
        probe=probe,
        seed=seed,
        noise_gamma=sd_gamma,
        noise_touch=sd_touch,
        t_true=t_true,
        a_true=a_true,
        tip_offset=off,
        tip_radius=float(tip_radius),
        body_calibration=body_cal,
        body_validation=body_val,
        touch_calibration=touch_cal,
        touch_validation=touch_val,
        localization_calibration=loc_cal,
        localization_validation=loc_val,
        measurements_calibration=meas_cal,
        measurements_validation=meas_val,
        calibration=cal,
        validation=val,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class TableSummary(Result):
    """Tables 2–4 summarized over repeated simulated experiments (see :func:`simulate_tables`).

    Attributes
    ----------
    probe : str
    runs : int
        Number of simulated experiments (seeds ``seed``, ``seed + 1``, ...).
    facet : ndarray of int, shape (m,)
    eps_n_rad, eps_d, eps_r : ndarray, shape (m,)
        Medians over the runs of ε_n [rad], |ε_d| [mm] and ε_r [mm] (orthogonal fit).
    eps_n_rad_lambda, eps_d_lambda, eps_r_lambda : ndarray, shape (m,)
        The same for the paper's λ fit.
    eps_r_touch : ndarray, shape (m,)
        Median range of the touch-probe residuals at the validation position [mm].
    """

    probe: str
    runs: int
    seed: int
    facet: NDArray[np.int64]
    eps_n_rad: NDArray[np.float64]
    eps_d: NDArray[np.float64]
    eps_r: NDArray[np.float64]
    eps_n_rad_lambda: NDArray[np.float64]
    eps_d_lambda: NDArray[np.float64]
    eps_r_lambda: NDArray[np.float64]
    eps_r_touch: NDArray[np.float64]

    _units = {"eps_n_rad": "rad", "eps_d": "mm", "eps_r": "mm"}

    def summary(self) -> str:
        """Plain-text table of the medians."""
        lines = [
            f"medians over {self.runs} simulated experiments, probe {self.probe} (seeds "
            f"{self.seed}..{self.seed + self.runs - 1})",
            "  facet  ε_n [1e-3 rad]  |ε_d| [mm]  ε_r [mm]  (orthogonal; λ method in brackets)",
        ]
        for j, f in enumerate(self.facet):
            lines.append(
                f"  {int(f):5d} {self.eps_n_rad[j] * 1e3:8.3f} ({self.eps_n_rad_lambda[j] * 1e3:.3f})"
                f" {self.eps_d[j]:8.4f} ({self.eps_d_lambda[j]:.4f})"
                f" {self.eps_r[j]:8.4f} ({self.eps_r_lambda[j]:.4f})"
            )
        lines.append("  touch probe ε_r [mm]: " + ", ".join(f"{v:.4f}" for v in self.eps_r_touch))
        return "\n".join(lines)


def simulate_tables(
    *, probe: str = "plt-b", runs: int = 50, seed: int = 0, **options: Any
) -> TableSummary:
    """Run :func:`simulate_experiment` ``runs`` times and take medians of Tables 2–4.

    Parameters
    ----------
    probe : {"plt-a", "plt-b", "touch"}
    runs : int
        Number of experiments, seeds ``seed .. seed + runs − 1``.
    seed : int
        First seed.
    **options
        Passed to :func:`simulate_experiment`.

    Examples
    --------
    >>> s = simulate_tables(probe="plt-b", runs=3)
    >>> s.eps_n_rad.shape
    (3,)
    """
    n_runs = int(runs)
    if n_runs < 1:
        raise InputError(f"runs must be a positive integer; got {runs!r}")
    rows: list[list[NDArray[np.float64]]] = [[] for _ in range(7)]
    facet: NDArray[np.int64] | None = None
    for k in range(n_runs):
        exp = simulate_experiment(probe=probe, seed=int(seed) + k, **options)
        v = exp.validation
        lam = v.lambda_method if v.lambda_method is not None else v.orthogonal
        facet = v.facet
        for i, values in enumerate(
            (
                v.orthogonal.eps_n_rad,
                np.abs(v.orthogonal.eps_d),
                v.orthogonal.eps_r,
                lam.eps_n_rad,
                np.abs(lam.eps_d),
                lam.eps_r,
                np.array([f.residual_range for f in exp.localization_validation.facets]),
            )
        ):
            rows[i].append(values)
    med = [np.median(np.array(r), axis=0) for r in rows]
    assert facet is not None
    return TableSummary(
        probe=probe,
        runs=n_runs,
        seed=int(seed),
        facet=facet,
        eps_n_rad=med[0],
        eps_d=med[1],
        eps_r=med[2],
        eps_n_rad_lambda=med[3],
        eps_d_lambda=med[4],
        eps_r_lambda=med[5],
        eps_r_touch=med[6],
    )


def simulate_sphere_measurements(
    sphere: SphereArtifact,
    *,
    t: ArrayLike,
    a: ArrayLike,
    directions: ArrayLike,
    gamma: ArrayLike,
    noise_gamma: float = 0.0,
    noise_quill: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> Measurements:
    """PLT readings on a reference sphere for a probe (t, a).

    Every contact direction u (the beam hits c + R u) is measured at every stand-off in
    ``gamma``: P_q = c + R u − t − γ a, so that |P_q + t + γ a − c| = R holds exactly; then
    noise is added to the reported γ and to P_q.  Facet ids are 0.

    Parameters
    ----------
    sphere : SphereArtifact
        The true sphere (its centre and radius; the uncertainties are not used).
    t, a : array_like, shape (3,)
        True probe parameters [mm], [1] (a of length s simulates a reading scale s).
    directions : array_like, shape (k, 3)
        Outward contact directions (normalized here); see
        :func:`honed.probe.sphere.sphere_directions`.
    gamma : array_like, shape (g,) or (k, g)
        Stand-offs [mm], the same for every direction or one row per direction.
    noise_gamma, noise_quill : float
        Standard deviations of the reading and of each quill coordinate [mm].
    rng : Generator, int or None
        Random source.

    Returns
    -------
    Measurements
        k × g readings, ordered by direction, then stand-off.

    Examples
    --------
    >>> from honed.probe.sphere import make_sphere_artifact
    >>> s = make_sphere_artifact([0.0, 0.0, 0.0], 10.0)
    >>> m = simulate_sphere_measurements(s, t=[0, 0, -50.0], a=[0, 0, -1.0],
    ...                                  directions=[[0, 0, 1.0], [1, 0, 1.0]], gamma=[-1, 1.0])
    >>> m.n_points
    4
    """
    tv = as_array(t, name="t", ndim=1)
    av = as_array(a, name="a", ndim=1)
    u = as_array(directions, name="directions")
    if u.ndim != 2 or u.shape[1] != 3:
        raise InputError(f"directions must be a (k, 3) array; got shape {u.shape}")
    norms = np.linalg.norm(u, axis=1)
    if np.any(norms == 0):
        raise InputError("directions must be nonzero vectors")
    u = u / norms[:, None]
    g = as_array(gamma, name="gamma")
    if g.ndim == 1:
        g = np.broadcast_to(g, (u.shape[0], g.shape[0]))
    if g.ndim != 2 or g.shape[0] != u.shape[0]:
        raise InputError(f"gamma must have shape (g,) or ({u.shape[0]}, g); got {g.shape}")
    generator = as_rng(rng)
    targets = sphere.center + sphere.radius * u  # (k, 3)
    quill = targets[:, None, :] - tv - g[..., None] * av  # Eq. (2) inverted
    gamma_read = np.array(g, dtype=float)
    if noise_gamma > 0:
        gamma_read = gamma_read + noise_gamma * generator.standard_normal(g.shape)
    if noise_quill > 0:
        quill = quill + noise_quill * generator.standard_normal(quill.shape)
    n = g.size
    return make_measurements(np.zeros(n), quill.reshape(-1, 3), gamma_read.ravel())


def simulate_sphere_touch_points(
    sphere: SphereArtifact,
    *,
    tip_offset: ArrayLike,
    tip_radius: float,
    n_points: int = 25,
    cap_deg: float = 90.0,
    axis: ArrayLike = (0.0, 0.0, 1.0),
    noise: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> TouchPoints:
    """Touch-probe triggers on a sphere: P_q = c + (R + r_T) u − t_T, noise along u.

    The contact directions u are spread over a cap of half-angle ``cap_deg`` about ``axis``
    (90° = the upper hemisphere a CMM reaches): the pole, then rings of directions.

    Examples
    --------
    >>> from honed.probe.sphere import make_sphere_artifact
    >>> s = make_sphere_artifact([0.0, 0.0, 0.0], 10.0)
    >>> simulate_sphere_touch_points(s, tip_offset=[0, 0, -100.0], tip_radius=0.5).quill.shape
    (25, 3)
    """
    from honed.probe.sphere import sphere_directions

    off = as_array(tip_offset, name="tip_offset", ndim=1)
    k = int(n_points)
    if k < 5:
        raise InputError(f"n_points must be an integer >= 5; got {n_points!r}")
    rings = max(1, int(np.sqrt(k / 6.0)))
    per_ring = max(3, (k - 1) // rings)
    dirs = sphere_directions(
        -as_array(axis, name="axis", ndim=1),
        theta_max_deg=min(float(cap_deg), 89.999),
        n_rings=rings,
        n_azimuth=per_ring,
    )[:k]
    generator = as_rng(rng)
    radial = sphere.radius + float(tip_radius)
    if noise > 0:
        radial = radial + noise * generator.standard_normal(dirs.shape[0])
    quill = sphere.center + np.asarray(radial).reshape(-1, 1) * dirs - off
    return make_touch_points(np.zeros(dirs.shape[0]), quill)


def plant_outliers(
    measurements: Measurements,
    *,
    fraction: float,
    size: float | tuple[float, float],
    rng: np.random.Generator | int | None = None,
) -> tuple[Measurements, NDArray[np.intp]]:
    """Add gross errors to the readings γ of a random ``fraction`` of rows.

    Each error is ±``size`` [mm] (random sign), or of a magnitude drawn uniformly from
    ``size = (low, high)``.  Returns the new measurements and the 0-based positions of the
    corrupted readings (the outlier test's truth).  At least one reading is corrupted when
    ``fraction > 0``.

    Examples
    --------
    >>> from honed.probe.model import make_measurements
    >>> m = make_measurements([1] * 20, np.zeros((20, 3)), np.zeros(20))
    >>> m2, where = plant_outliers(m, fraction=0.05, size=0.1, rng=0)
    >>> where.shape, float(abs(m2.gamma[where[0]]))
    ((1,), 0.1)
    """
    frac = float(fraction)
    if not 0.0 <= frac < 0.5:
        raise InputError(
            f"fraction must be in [0, 0.5) (a robust fit needs a majority of good readings); "
            f"got {fraction!r}"
        )
    generator = as_rng(rng)
    n = measurements.n_points
    k = 0 if frac == 0 else max(1, int(round(frac * n)))
    where = np.sort(generator.choice(n, size=k, replace=False)) if k else np.zeros(0, np.intp)
    if isinstance(size, tuple):
        lo, hi = (float(v) for v in size)
        magnitude = generator.uniform(lo, hi, size=k)
    else:
        magnitude = np.full(k, float(size))
    gamma = measurements.gamma.copy()
    gamma[where] += magnitude * generator.choice([-1.0, 1.0], size=k)
    return (
        Measurements(facet=measurements.facet, quill=measurements.quill, gamma=gamma),
        np.asarray(where, dtype=np.intp),
    )

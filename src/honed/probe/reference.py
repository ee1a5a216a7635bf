"""Known-answer data sets for the probe calibrations (the null-space method).

As for the geometry fits (:mod:`honed.geometry.reference`), each generator starts from an
exact probe (t, a) and artifact, simulates exact readings, and then moves every quill position
along the artifact's surface normal at the contact point by a residual e_i.  For every model
here that move changes the residual of reading i by exactly e_i and leaves the Jacobian at the
truth unchanged (the contact directions and the tangential coordinates do not move), so when
e is orthogonal to the Jacobian's columns (Jᵀe = 0) the truth is a stationary point of the sum
of squares -- for residuals small against the artifact, the least-squares solution.  The
artifact sits about ``distance`` mm from the CMM origin, in a random orientation.

- polyhedron: r = n_j·(P_q + t + γ a) − d_j (linear; move P_q by e n_j);
- sphere: r = |P_q + t + γ a − c| − R (move P_q by e u, u the contact direction);
- unknown planes: the polyhedron's residual with the planes' tilts and offsets as parameters
  too (the tilt columns (P − o)·e_k do not change under a move along n_j).

Robust losses have no such construction (ψ is not linear), so their known answer is exact data
with gross errors planted in a fraction of the readings: Tukey's biweight gives the outliers
weight zero, and Huber's and soft-L1's pull is bounded by c σ̂, which is at the rounding floor
when the other readings are exact, so all three recover the truth.

Run the suite and print the worst deviations with::

    python -m honed.probe.reference known-answer [--sets 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import as_rng, check_choice
from honed.errors import InputError
from honed.probe.calibrate import _tangent_basis, calibrate_probe
from honed.probe.model import Artifact, Measurements, make_artifact, make_measurements
from honed.probe.planes import calibrate_probe_unknown_planes
from honed.probe.simulate import (
    make_polyhedron,
    simulate_measurements,
    simulate_sphere_measurements,
)
from honed.probe.sphere import (
    SphereArtifact,
    calibrate_probe_sphere,
    make_sphere_artifact,
    sphere_directions,
)

__all__ = [
    "KNOWN_ANSWER_DATA",
    "KNOWN_ANSWER_KINDS",
    "KnownAnswerRow",
    "ProbeReferenceSet",
    "format_known_answer_table",
    "make_known_answer_planes",
    "make_known_answer_polyhedron",
    "make_known_answer_sphere",
    "run_known_answer_suite",
]

FloatArray = NDArray[np.float64]

#: The data-set kinds of :func:`run_known_answer_suite`.
KNOWN_ANSWER_KINDS = ("polyhedron", "sphere", "sphere-fitted-radius", "unknown-planes")


@dataclass(frozen=True, slots=True, kw_only=True)
class ProbeReferenceSet(Result):
    """Readings whose calibration is known.

    Attributes
    ----------
    kind : str
        ``"polyhedron"``, ``"sphere"`` or ``"unknown-planes"``.
    measurements : Measurements
        The readings.
    artifact : Artifact or SphereArtifact
        The polyhedron or sphere (exact).  For ``"unknown-planes"`` the true planes.
    known : Artifact or None
        The facets given as known (``"unknown-planes"``).
    t, a : ndarray, shape (3,)
        The probe the data were built for [mm], [1].
    residuals : ndarray, shape (n,)
        The residuals given to the readings [mm] (orthogonal to the Jacobian).
    outliers : ndarray of int
        0-based positions of planted gross errors (empty for null-space sets).
    """

    kind: str
    measurements: Measurements
    artifact: Artifact | SphereArtifact
    known: Artifact | None
    t: FloatArray
    a: FloatArray
    residuals: FloatArray
    outliers: NDArray[np.intp]

    _exclude_from_dict = ("measurements",)
    _units = {"t": "mm", "a": "1", "residuals": "mm"}


def _rotation(rng: np.random.Generator) -> FloatArray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return np.asarray(q, dtype=float)


def _far_point(rng: np.random.Generator, distance: float) -> FloatArray:
    v = rng.normal(size=3)
    return np.asarray(distance * v / np.linalg.norm(v), dtype=float)


def _null_space(J: FloatArray, rng: np.random.Generator, rms: float) -> FloatArray:
    """Random residuals orthogonal to the columns of J, scaled to ``rms``."""
    q, _ = np.linalg.qr(J)
    e = np.asarray(rng.normal(size=J.shape[0]), dtype=float)
    e = e - q @ (q.T @ e)
    e = e - q @ (q.T @ e)
    return np.asarray(e * rms / np.sqrt(np.mean(e * e)), dtype=float)


def _probe(
    rng: np.random.Generator, axis: FloatArray, *, scale: float
) -> tuple[FloatArray, FloatArray]:
    """A probe offset (~100 mm) and a beam within 10° of −axis (length ``scale``)."""
    tilt = _tangent_basis(axis) @ rng.uniform(-0.15, 0.15, size=2)
    a = -axis + tilt
    a = scale * a / np.linalg.norm(a)
    t = rng.uniform(-60.0, 60.0, size=3) + 100.0 * axis
    return t, a


def _plant(
    measurements: Measurements, rng: np.random.Generator, fraction: float, size: float
) -> tuple[Measurements, NDArray[np.intp]]:
    """Gross errors in ``fraction`` of the readings, at most a quarter of any facet's.

    A robust fit of a facet plane breaks down when a third or more of the facet's readings are
    gross (the least-median start needs a majority); the cap keeps the known answer a test of
    the method inside its breakdown point.
    """
    n = measurements.n_points
    k = 0 if fraction <= 0 else max(1, int(round(fraction * n)))
    facet = measurements.facet
    counts = {int(f): int(np.sum(facet == f)) for f in np.unique(facet)}
    used = dict.fromkeys(counts, 0)
    chosen: list[int] = []
    for i in rng.permutation(n):
        f = int(facet[i])
        if len(counts) > 1 and used[f] + 1 > max(1, counts[f] // 4):
            continue
        chosen.append(int(i))
        used[f] += 1
        if len(chosen) == k:
            break
    where = np.sort(np.array(chosen, dtype=np.intp))
    gamma = measurements.gamma.copy()
    gamma[where] += size * rng.choice([-1.0, 1.0], size=k) * rng.uniform(1.0, 2.0, size=k)
    return (
        make_measurements(measurements.facet, measurements.quill, gamma),
        np.asarray(where, dtype=np.intp),
    )


def make_known_answer_polyhedron(
    *,
    n_facets: int = 4,
    points_per_facet: int = 12,
    residual_rms: float = 0.002,
    distance: float = 1000.0,
    unit: bool = False,
    outlier_fraction: float = 0.0,
    outlier_size: float = 0.05,
    rng: np.random.Generator | int | None = None,
) -> ProbeReferenceSet:
    """Polyhedron readings whose least-squares calibration is (t, a).

    Parameters
    ----------
    n_facets, points_per_facet : int
        Pyramid facets (≥ 3) and readings per facet.
    residual_rms : float
        RMS of the null-space residuals [mm] (0 with ``outlier_fraction > 0``: exact data).
    distance : float
        Distance of the artifact from the CMM origin [mm].
    unit : bool
        |a| = 1 (for ``method="unit"``); otherwise |a| is drawn in 0.99..1.01.
    outlier_fraction, outlier_size : float
        Plant gross errors of 1–2 × ``outlier_size`` [mm] in γ of this fraction of the
        readings, at most a quarter of any facet's (then the data are otherwise exact).
    rng : Generator, int or None
        Randomness.

    Examples
    --------
    >>> ref = make_known_answer_polyhedron(rng=1)
    >>> cal = calibrate_probe(ref.measurements, ref.artifact)
    >>> bool(np.max(np.abs(cal.t - ref.t)) < 1e-9 and np.max(np.abs(cal.a - ref.a)) < 1e-9)
    True
    """
    generator = as_rng(rng)
    R = _rotation(generator)
    body = make_polyhedron(
        facet_angle_deg=float(generator.uniform(45.0, 65.0)),
        n_facets=int(n_facets),
        apex=_far_point(generator, distance),
        rotation=R,
    )
    t, a = _probe(generator, body.axis, scale=1.0 if unit else float(generator.uniform(0.99, 1.01)))
    k = int(points_per_facet)
    gamma = np.stack([generator.uniform(-2.0, 2.0, size=k) for _ in range(body.artifact.n_facets)])
    m = simulate_measurements(body, t=t, a=a, gamma=gamma, half_width=5.0)
    n_of = body.artifact.normal[m.facet - body.artifact.facet[0]]
    if outlier_fraction > 0:
        m, where = _plant(m, generator, outlier_fraction, outlier_size)
        e = np.zeros(m.n_points)
    else:
        A = np.hstack([m.gamma[:, None] * n_of, n_of])
        e = _null_space(A, generator, residual_rms)
        m = make_measurements(m.facet, m.quill + e[:, None] * n_of, m.gamma)
        where = np.zeros(0, np.intp)
    return ProbeReferenceSet(
        kind="polyhedron",
        measurements=m,
        artifact=body.artifact,
        known=None,
        t=t,
        a=a,
        residuals=e,
        outliers=where,
    )


def make_known_answer_sphere(
    *,
    radius: float = 12.5,
    theta_max_deg: float = 45.0,
    residual_rms: float = 0.002,
    distance: float = 1000.0,
    fitted_radius: bool = False,
    unit: bool = False,
    outlier_fraction: float = 0.0,
    outlier_size: float = 0.05,
    rng: np.random.Generator | int | None = None,
) -> ProbeReferenceSet:
    """Sphere readings whose least-squares calibration is (t, a) (and R).

    The contact directions are the pole and two rings up to ``theta_max_deg`` about the beam
    (:func:`~honed.probe.sphere.sphere_directions`, randomly rotated about it), each at two
    random stand-offs in ±2 mm.  Residuals are orthogonal to [γ u, u] (and −1 with
    ``fitted_radius``).

    Examples
    --------
    >>> ref = make_known_answer_sphere(rng=1)
    >>> cal = calibrate_probe_sphere(ref.measurements, ref.artifact)
    >>> bool(np.max(np.abs(cal.t - ref.t)) < 1e-9)
    True
    """
    generator = as_rng(rng)
    sphere = make_sphere_artifact(_far_point(generator, distance), float(radius))
    axis = _rotation(generator)[:, 2]
    t, a = _probe(generator, axis, scale=1.0 if unit else float(generator.uniform(0.99, 1.01)))
    dirs = sphere_directions(a, theta_max_deg=theta_max_deg, n_rings=2, n_azimuth=7)
    spin = float(generator.uniform(0, 2 * np.pi))
    w = -a / np.linalg.norm(a)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    Rw = np.eye(3) + np.sin(spin) * K + (1 - np.cos(spin)) * K @ K
    dirs = dirs @ Rw.T
    gamma = generator.uniform(-2.0, 2.0, size=(dirs.shape[0], 2))
    m = simulate_sphere_measurements(sphere, t=t, a=a, directions=dirs, gamma=gamma)
    u = np.repeat(dirs, 2, axis=0)
    if outlier_fraction > 0:
        m, where = _plant(m, generator, outlier_fraction, outlier_size)
        e = np.zeros(m.n_points)
    else:
        cols = [m.gamma[:, None] * u, u]
        if fitted_radius:
            cols.append(-np.ones((m.n_points, 1)))
        e = _null_space(np.hstack(cols), generator, residual_rms)
        m = make_measurements(m.facet, m.quill + e[:, None] * u, m.gamma)
        where = np.zeros(0, np.intp)
    return ProbeReferenceSet(
        kind="sphere",
        measurements=m,
        artifact=sphere,
        known=None,
        t=t,
        a=a,
        residuals=e,
        outliers=where,
    )


def make_known_answer_planes(
    *,
    n_facets: int = 4,
    n_known: int = 1,
    points_per_facet: int = 12,
    residual_rms: float = 0.002,
    distance: float = 1000.0,
    unit: bool = False,
    outlier_fraction: float = 0.0,
    outlier_size: float = 0.05,
    rng: np.random.Generator | int | None = None,
) -> ProbeReferenceSet:
    """Readings whose joint least-squares estimate of the probe and the planes is the truth.

    The first ``n_known`` facets are given as known; the others are estimated.  The residuals
    are orthogonal to the columns [γ n, n] and, per unknown facet, [P·e₁, P·e₂, −1] (e_k the
    tangents of its plane), so the truth is stationary; t along the gauge directions is
    whatever ``t_nominal`` says (give ``t_nominal=ref.t``).

    Examples
    --------
    >>> ref = make_known_answer_planes(rng=1)
    >>> cal = calibrate_probe_unknown_planes(ref.measurements, known=ref.known, t_nominal=ref.t)
    >>> bool(np.max(np.abs(cal.a - ref.a)) < 1e-9)
    True
    """
    if int(n_known) != n_known or not 0 <= n_known <= n_facets:
        raise InputError(f"n_known must be an integer in 0..n_facets; got {n_known!r}")
    generator = as_rng(rng)
    R = _rotation(generator)
    body = make_polyhedron(
        facet_angle_deg=float(generator.uniform(45.0, 65.0)),
        n_facets=int(n_facets),
        apex=_far_point(generator, distance),
        rotation=R,
    )
    art = body.artifact
    t, a = _probe(generator, body.axis, scale=1.0 if unit else float(generator.uniform(0.99, 1.01)))
    k = int(points_per_facet)
    gamma = np.stack([generator.uniform(-2.0, 2.0, size=k) for _ in range(art.n_facets)])
    m = simulate_measurements(body, t=t, a=a, gamma=gamma, half_width=5.0)
    rows = m.facet - art.facet[0]
    n_of = art.normal[rows]
    known = (
        make_artifact(art.facet[:n_known], art.normal[:n_known], art.offset[:n_known])
        if n_known
        else None
    )
    if outlier_fraction > 0:
        m, where = _plant(m, generator, outlier_fraction, outlier_size)
        e = np.zeros(m.n_points)
    else:
        P = m.quill + t + m.gamma[:, None] * a
        cols = [m.gamma[:, None] * n_of, n_of]
        for j in range(int(n_known), art.n_facets):
            sel = (rows == j).astype(float)
            E = _tangent_basis(art.normal[j])
            cols.append((P @ E) * sel[:, None])
            cols.append(sel[:, None])
        e = _null_space(np.hstack(cols), generator, residual_rms)
        m = make_measurements(m.facet, m.quill + e[:, None] * n_of, m.gamma)
        where = np.zeros(0, np.intp)
    return ProbeReferenceSet(
        kind="unknown-planes",
        measurements=m,
        artifact=art,
        known=known,
        t=t,
        a=a,
        residuals=e,
        outliers=where,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class KnownAnswerRow(Result):
    """Worst deviations from the truth over a suite of known-answer sets.

    Attributes
    ----------
    kind, method, loss : str
        Data set, calibration method and loss.
    data : str
        One of :data:`KNOWN_ANSWER_DATA`.
    sets : int
        Sets run.
    t_mm, a : float
        Largest |t̂ − t| [mm] and |â − a| [1] over the sets (components).
    planes : float
        Largest deviation of an estimated plane: its normal's components [1] and its offset
        at the facet's centroid [mm] (the offset at the CMM origin, ~1000 mm away, carries the
        normal's error times that lever arm); unknown planes only, NaN otherwise.
    """

    kind: str
    method: str
    loss: str
    data: str
    sets: int
    t_mm: float
    a: float
    planes: float

    _units = {"t_mm": "mm", "a": "1"}


def _calibrate(
    ref: ProbeReferenceSet, *, method: str, loss: str, radius: str
) -> tuple[FloatArray, FloatArray, float]:
    if ref.kind == "polyhedron":
        assert isinstance(ref.artifact, Artifact)
        cal = calibrate_probe(ref.measurements, ref.artifact, method=method, loss=loss)
        return cal.t, cal.a, float("nan")
    if ref.kind == "sphere":
        assert isinstance(ref.artifact, SphereArtifact)
        sc = calibrate_probe_sphere(
            ref.measurements, ref.artifact, method=method, loss=loss, radius=radius
        )
        return sc.t, sc.a, float("nan")
    assert isinstance(ref.artifact, Artifact)
    pc = calibrate_probe_unknown_planes(
        ref.measurements, known=ref.known, method=method, loss=loss, t_nominal=ref.t
    )
    dev = 0.0
    m = ref.measurements
    for p in pc.planes:
        j = int(np.flatnonzero(ref.artifact.facet == p.facet)[0])
        n0, d0 = ref.artifact.normal[j], float(ref.artifact.offset[j])
        sel = m.facet == p.facet
        c = np.mean(m.quill[sel] + ref.t + m.gamma[sel, None] * ref.a, axis=0)
        dev = max(
            dev,
            float(np.max(np.abs(p.normal - n0))),
            abs((p.offset - float(p.normal @ c)) - (d0 - float(n0 @ c))),
        )
    return pc.t, pc.a, dev


#: Data of the known-answer suite: null-space residuals (least squares), exact readings
#: (every loss), and exact readings with gross errors in 10 % of them (robust losses).
KNOWN_ANSWER_DATA = ("null-space", "exact", "exact + 10 % outliers")


def run_known_answer_suite(*, sets: int = 50, seed: int = 0) -> tuple[KnownAnswerRow, ...]:
    """Worst deviations of every mode, method and loss over ``sets`` known-answer sets each.

    Least squares on null-space sets (2 µm rms residuals); every robust loss on exact data and
    on exact data with gross errors of 50–100 µm planted in 10 % of the readings.  Tukey's
    biweight rejects those errors outright and recovers the truth to rounding; Huber's and
    soft-L1's bounded but nonzero influence leaves a bias (c σ̂ per outlier, with σ̂ the MAD
    scale the iteration settles at), which the table records.  The HonedWarnings the
    calibrations raise (outliers, by design) are not shown.

    Examples
    --------
    >>> rows = run_known_answer_suite(sets=1)
    >>> all(r.t_mm < 1e-9 and r.a < 1e-9 for r in rows if r.loss in ("linear", "tukey"))
    True
    """
    import warnings

    from honed.errors import HonedWarning

    n_sets = int(sets)
    if n_sets < 1 or n_sets > 100_000:
        raise InputError(f"sets must be an integer in 1..100000; got {sets!r}")
    out: list[KnownAnswerRow] = []
    makers = {
        "polyhedron": make_known_answer_polyhedron,
        "sphere": make_known_answer_sphere,
        "sphere-fitted-radius": make_known_answer_sphere,
        "unknown-planes": make_known_answer_planes,
    }
    configs = [("linear", "null-space")] + [
        (loss, data)
        for loss in ("huber", "soft_l1", "tukey")
        for data in ("exact", "exact + 10 % outliers")
    ]
    for kind in KNOWN_ANSWER_KINDS:
        for method in ("linear", "unit"):
            for loss, data in configs:
                worst = [0.0, 0.0, 0.0 if kind == "unknown-planes" else float("nan")]
                rng = np.random.default_rng([int(seed), KNOWN_ANSWER_KINDS.index(kind)])
                for _ in range(n_sets):
                    options: dict[str, object] = {"unit": method == "unit", "rng": rng}
                    if data == "exact":
                        options["residual_rms"] = 0.0
                    elif data != "null-space":
                        options["outlier_fraction"] = 0.1
                    if kind == "sphere-fitted-radius":
                        options["fitted_radius"] = True
                    ref = makers[kind](**options)  # type: ignore[operator]
                    radius = "fitted" if kind == "sphere-fitted-radius" else "certified"
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", HonedWarning)
                        t, a, planes = _calibrate(ref, method=method, loss=loss, radius=radius)
                    worst[0] = max(worst[0], float(np.max(np.abs(t - ref.t))))
                    worst[1] = max(worst[1], float(np.max(np.abs(a - ref.a))))
                    if kind == "unknown-planes":
                        worst[2] = max(worst[2], planes)
                out.append(
                    KnownAnswerRow(
                        kind=kind,
                        method=method,
                        loss=loss,
                        data=data,
                        sets=n_sets,
                        t_mm=worst[0],
                        a=worst[1],
                        planes=worst[2],
                    )
                )
    return tuple(out)


def format_known_answer_table(rows: tuple[KnownAnswerRow, ...]) -> str:
    """A plain-text table of :func:`run_known_answer_suite`."""
    lines = [
        f"{'kind':22s} {'method':7s} {'loss':8s} {'data':22s} {'sets':>5s} "
        f"{'max|dt| [mm]':>13s} {'max|da|':>10s} {'planes':>10s}"
    ]
    for r in rows:
        planes = "-" if not np.isfinite(r.planes) else f"{r.planes:.2e}"
        lines.append(
            f"{r.kind:22s} {r.method:7s} {r.loss:8s} {r.data:22s} {r.sets:5d} "
            f"{r.t_mm:13.2e} {r.a:10.2e} {planes:>10s}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m honed.probe.reference known-answer [--sets N] [--seed S]``."""
    parser = argparse.ArgumentParser(prog="python -m honed.probe.reference")
    sub = parser.add_subparsers(dest="command", required=True)
    ka = sub.add_parser("known-answer", help="worst deviations over known-answer sets")
    ka.add_argument("--sets", type=int, default=200)
    ka.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    check_choice(args.command, ("known-answer",), name="command")
    try:
        rows = run_known_answer_suite(sets=args.sets, seed=args.seed)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(format_known_answer_table(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""Property tests of the geometry fits: rigid-motion equivariance, point-order invariance,
exact recovery from noise-free data and least-squares optimality.

Strategies are bounded (sizes 1-500 mm, offsets up to 5000 mm, 6-40 points, noise up to 1 % of
the size) so that every example is well posed and fast.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from honed.geometry import CIRCLE_METHODS, fit_circle, fit_line, fit_plane, fit_sphere
from tests.tolerances import (
    GEOMETRY_COST_RTOL,
    GEOMETRY_EQUIVARIANCE_RTOL,
    GEOMETRY_EXACT_RTOL,
)

seeds = st.integers(0, 2**32 - 1)
sizes = st.floats(1.0, 500.0)
offsets = st.floats(-5000.0, 5000.0)
counts = st.integers(6, 40)
noise = st.floats(0.0, 0.01)  # relative to the size
arcs = st.floats(60.0, 360.0)
angles = st.floats(0.0, 2 * np.pi)
methods = st.sampled_from(CIRCLE_METHODS)


def _rotation3(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _rotation2(angle: float) -> np.ndarray:
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def _circle_points(seed, n, radius, arc_deg, rel_noise, cx, cy):
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, np.radians(arc_deg), n) + rng.uniform(0, 2 * np.pi)
    # Guarantee the span: first and last points at the arc's ends.
    t[0], t[-1] = t.min(), t.min() + np.radians(arc_deg) * 0.999
    pts = np.array([cx, cy]) + radius * np.column_stack([np.cos(t), np.sin(t)])
    return pts + rng.normal(0, rel_noise * radius, pts.shape)


def _sphere_points(seed, n, radius, rel_noise, centre):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return np.asarray(centre) + radius * u + rng.normal(0, rel_noise * radius, (n, 3))


def _plane_points(seed, n, size, rel_noise, centre):
    rng = np.random.default_rng(seed)
    local = np.column_stack([rng.uniform(-size, size, (n, 2)), rng.normal(0, rel_noise * size, n)])
    return np.asarray(centre) + local @ _rotation3(rng).T


def _line_points(seed, n, size, rel_noise, centre, dim):
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=dim)
    direction /= np.linalg.norm(direction)
    t = rng.uniform(-size, size, n)
    return (
        np.asarray(centre[:dim])
        + np.outer(t, direction)
        + rng.normal(0, rel_noise * size, (n, dim))
    )


# --- rigid-motion equivariance --------------------------------------------------------------


@given(
    seeds,
    counts,
    sizes,
    st.floats(90.0, 360.0),
    noise,
    offsets,
    offsets,
    angles,
    offsets,
    offsets,
    methods,
)
def test_circle_rigid_motion(seed, n, radius, arc, rel, cx, cy, angle, tx, ty, method):
    pts = _circle_points(seed, n, radius, arc, rel, cx, cy)
    rot, shift = _rotation2(angle), np.array([tx, ty])
    a = fit_circle(pts, method=method)
    b = fit_circle(pts @ rot.T + shift, method=method)
    tol = GEOMETRY_EQUIVARIANCE_RTOL * radius
    np.testing.assert_allclose(b.center, rot @ a.center + shift, rtol=0, atol=tol)
    np.testing.assert_allclose(b.radius, a.radius, rtol=0, atol=tol)
    np.testing.assert_allclose(b.residuals, a.residuals, rtol=0, atol=tol)
    np.testing.assert_allclose(b.radius_stderr, a.radius_stderr, rtol=1e-5, atol=tol)


@given(seeds, counts, sizes, noise, offsets, offsets, offsets, angles)
def test_sphere_and_plane_rigid_motion(seed, n, size, rel, x, y, z, _angle):
    rng = np.random.default_rng(seed + 1)
    rot, shift = _rotation3(rng), rng.uniform(-3000, 3000, 3)
    centre = np.array([x, y, z])
    tol = GEOMETRY_EQUIVARIANCE_RTOL * size

    pts = _sphere_points(seed, n, size, rel, centre)
    a, b = fit_sphere(pts), fit_sphere(pts @ rot.T + shift)
    np.testing.assert_allclose(b.center, rot @ a.center + shift, rtol=0, atol=tol)
    np.testing.assert_allclose(b.radius, a.radius, rtol=0, atol=tol)

    pts = _plane_points(seed, n, size, rel, centre)
    p, q = fit_plane(pts), fit_plane(pts @ rot.T + shift)
    sign = np.sign(q.normal @ (rot @ p.normal))
    np.testing.assert_allclose(
        sign * q.normal, rot @ p.normal, rtol=0, atol=GEOMETRY_EQUIVARIANCE_RTOL
    )
    np.testing.assert_allclose(sign * q.residuals, p.residuals, rtol=0, atol=tol)
    np.testing.assert_allclose(q.flatness, p.flatness, rtol=0, atol=2 * tol)


@given(seeds, counts, sizes, noise, offsets, offsets, offsets, st.sampled_from([2, 3]))
def test_line_rigid_motion(seed, n, size, rel, x, y, z, dim):
    rng = np.random.default_rng(seed + 2)
    rot = _rotation3(rng)[:dim, :dim] if dim == 3 else _rotation2(rng.uniform(0, 2 * np.pi))
    shift = rng.uniform(-3000, 3000, dim)
    pts = _line_points(seed, n, size, rel, np.array([x, y, z]), dim)
    a, b = fit_line(pts), fit_line(pts @ rot.T + shift)
    tol = GEOMETRY_EQUIVARIANCE_RTOL * size
    sign = np.sign(b.direction @ (rot @ a.direction))
    np.testing.assert_allclose(
        sign * b.direction, rot @ a.direction, rtol=0, atol=GEOMETRY_EQUIVARIANCE_RTOL
    )
    np.testing.assert_allclose(b.point, rot @ a.point + shift, rtol=0, atol=tol)
    np.testing.assert_allclose(b.straightness, a.straightness, rtol=0, atol=2 * tol)


# --- point-order invariance -----------------------------------------------------------------


@given(seeds, counts, sizes, arcs, noise, offsets, offsets, methods)
def test_circle_point_order(seed, n, radius, arc, rel, cx, cy, method):
    pts = _circle_points(seed, n, radius, arc, rel, cx, cy)
    perm = np.random.default_rng(seed).permutation(n)
    a, b = fit_circle(pts, method=method), fit_circle(pts[perm], method=method)
    tol = GEOMETRY_EQUIVARIANCE_RTOL * radius
    np.testing.assert_allclose(b.center, a.center, rtol=0, atol=tol)
    np.testing.assert_allclose(b.radius, a.radius, rtol=0, atol=tol)
    np.testing.assert_allclose(b.residuals, a.residuals[perm], rtol=0, atol=tol)
    np.testing.assert_allclose(b.arc_span_deg, a.arc_span_deg, rtol=0, atol=1e-6)


@given(seeds, counts, sizes, noise, offsets, offsets, offsets)
def test_plane_sphere_line_point_order(seed, n, size, rel, x, y, z):
    perm = np.random.default_rng(seed).permutation(n)
    centre = np.array([x, y, z])
    tol = GEOMETRY_EQUIVARIANCE_RTOL * size
    pts = _plane_points(seed, n, size, rel, centre)
    a, b = fit_plane(pts), fit_plane(pts[perm])
    np.testing.assert_allclose(b.normal, a.normal, rtol=0, atol=GEOMETRY_EQUIVARIANCE_RTOL)
    np.testing.assert_allclose(b.offset, a.offset, rtol=0, atol=tol)
    pts = _sphere_points(seed, n, size, rel, centre)
    s, t = fit_sphere(pts), fit_sphere(pts[perm])
    np.testing.assert_allclose(t.center, s.center, rtol=0, atol=tol)
    np.testing.assert_allclose(t.radius, s.radius, rtol=0, atol=tol)
    pts = _line_points(seed, n, size, rel, centre, 3)
    k, m = fit_line(pts), fit_line(pts[perm])
    np.testing.assert_allclose(m.direction, k.direction, rtol=0, atol=GEOMETRY_EQUIVARIANCE_RTOL)


# --- exact recovery from noise-free data ----------------------------------------------------


@given(seeds, counts, sizes, arcs, offsets, offsets, methods)
def test_circle_exact_recovery_every_method(seed, n, radius, arc, cx, cy, method):
    pts = _circle_points(seed, n, radius, arc, 0.0, cx, cy)
    fit = fit_circle(pts, method=method)
    scale = max(radius, abs(cx), abs(cy))
    np.testing.assert_allclose(fit.center, [cx, cy], rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)
    np.testing.assert_allclose(fit.radius, radius, rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)


@given(seeds, counts, sizes, st.floats(20.0, 80.0), offsets, offsets)
def test_vertical_exact_recovery(seed, n, radius, half_deg, cx, cz):
    rng = np.random.default_rng(seed)
    x = radius * np.sin(np.radians(rng.uniform(-half_deg, half_deg, n)))
    x[0], x[-1] = -radius * np.sin(np.radians(half_deg)), radius * np.sin(np.radians(half_deg))
    pts = np.column_stack([cx + x, cz + np.sqrt(radius**2 - x**2)])
    fit = fit_circle(pts, residual="vertical")
    scale = max(radius, abs(cx), abs(cz))
    assert fit.branch == "upper"
    np.testing.assert_allclose(fit.center, [cx, cz], rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)
    np.testing.assert_allclose(fit.radius, radius, rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)


@given(seeds, counts, sizes, offsets, offsets, offsets)
def test_sphere_plane_line_exact_recovery(seed, n, size, x, y, z):
    centre = np.array([x, y, z])
    scale = max(size, float(np.max(np.abs(centre))))
    fit = fit_sphere(_sphere_points(seed, n, size, 0.0, centre))
    np.testing.assert_allclose(fit.center, centre, rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)
    np.testing.assert_allclose(fit.radius, size, rtol=0, atol=GEOMETRY_EXACT_RTOL * scale)
    plane = fit_plane(_plane_points(seed, n, size, 0.0, centre))
    assert plane.rms <= GEOMETRY_EXACT_RTOL * scale
    np.testing.assert_allclose(
        plane.normal @ centre, plane.offset, rtol=0, atol=GEOMETRY_EXACT_RTOL * scale
    )
    line = fit_line(_line_points(seed, n, size, 0.0, centre, 3))
    assert line.rms <= GEOMETRY_EXACT_RTOL * scale


# --- least-squares optimality ---------------------------------------------------------------


def _cost_floor(best, pts):
    """Rounding of a sum of squares evaluated at coordinates of magnitude max|pts|: each
    residual carries ~ε·max|pts|, so the sum ~2·ε·max|pts|·Σ|r_i| ≤ 2·ε·max|pts|·√(n·best)."""
    eps = np.finfo(float).eps
    magnitude = float(np.max(np.abs(pts)))
    return GEOMETRY_COST_RTOL * best + 8 * eps * magnitude * np.sqrt(len(pts) * best)


def _circle_cost(pts, c, r):
    return float(np.sum((np.linalg.norm(pts - c, axis=1) - r) ** 2))


@given(seeds, counts, sizes, arcs, st.floats(1e-4, 0.01), offsets, offsets, st.floats(1e-7, 1e-2))
def test_no_perturbed_circle_is_better(seed, n, radius, arc, rel, cx, cy, step):
    pts = _circle_points(seed, n, radius, arc, rel, cx, cy)
    fit = fit_circle(pts)
    best = _circle_cost(pts, fit.center, fit.radius)
    rng = np.random.default_rng(seed)
    floor = _cost_floor(best, pts)
    for _ in range(10):
        d = rng.normal(size=3) * step * radius
        assert _circle_cost(pts, fit.center + d[:2], fit.radius + d[2]) >= best - floor


@given(seeds, counts, sizes, st.floats(20.0, 80.0), st.floats(1e-4, 0.01), st.floats(1e-7, 1e-2))
def test_no_perturbed_vertical_circle_is_better(seed, n, radius, half_deg, rel, step):
    rng = np.random.default_rng(seed)
    x = radius * np.sin(np.radians(rng.uniform(-half_deg, half_deg, n)))
    z = np.sqrt(radius**2 - x**2) + rng.normal(0, rel * radius, n) + 700.0
    pts = np.column_stack([x - 1200.0, z])
    fit = fit_circle(pts, residual="vertical")
    # Few points on a narrow x range can look concave: the fit is then on the lower branch.
    sign = 1.0 if fit.branch == "upper" else -1.0

    def cost(c, r):
        h2 = r**2 - (pts[:, 0] - c[0]) ** 2
        if np.any(h2 <= 0):
            return np.inf
        return float(np.sum((sign * (pts[:, 1] - c[1]) - np.sqrt(h2)) ** 2))

    best = cost(fit.center, fit.radius)
    floor = _cost_floor(best, pts)
    for _ in range(10):
        d = rng.normal(size=3) * step * radius
        assert cost(fit.center + d[:2], fit.radius + d[2]) >= best - floor


@given(
    seeds, counts, sizes, st.floats(1e-4, 0.01), offsets, offsets, offsets, st.floats(1e-7, 1e-2)
)
def test_no_perturbed_sphere_or_plane_is_better(seed, n, size, rel, x, y, z, step):
    rng = np.random.default_rng(seed)
    centre = np.array([x, y, z])
    pts = _sphere_points(seed, n, size, rel, centre)
    fit = fit_sphere(pts)

    def sphere_cost(c, r):
        return float(np.sum((np.linalg.norm(pts - c, axis=1) - r) ** 2))

    best = sphere_cost(fit.center, fit.radius)
    floor = _cost_floor(best, pts)
    for _ in range(10):
        d = rng.normal(size=4) * step * size
        assert sphere_cost(fit.center + d[:3], fit.radius + d[3]) >= best - floor

    pts = _plane_points(seed, n, size, rel, centre)
    plane = fit_plane(pts)
    best = float(np.sum(plane.residuals**2))
    floor = _cost_floor(best, pts)
    for _ in range(10):
        normal = plane.normal + rng.normal(size=3) * step
        normal /= np.linalg.norm(normal)
        offset = plane.offset + rng.normal() * step * size
        # The best offset for this normal (through the centroid) is the strongest rival.
        for d in (offset, float(normal @ pts.mean(axis=0))):
            assert float(np.sum((pts @ normal - d) ** 2)) >= best - floor


@given(
    seeds, counts, sizes, st.floats(1e-4, 0.01), offsets, offsets, offsets, st.floats(1e-7, 1e-2)
)
def test_no_perturbed_line_is_better(seed, n, size, rel, x, y, z, step):
    rng = np.random.default_rng(seed)
    pts = _line_points(seed, n, size, rel, np.array([x, y, z]), 3)
    line = fit_line(pts)
    best = float(np.sum(line.residuals**2))
    floor = _cost_floor(best, pts)

    def cost(point, direction):
        d = pts - point
        perpendicular = d - np.outer(d @ direction, direction)
        return float(np.sum(perpendicular**2))

    for _ in range(10):
        direction = line.direction + rng.normal(size=3) * step
        direction /= np.linalg.norm(direction)
        point = line.point + rng.normal(size=3) * step * size
        assert cost(point, direction) >= best - floor

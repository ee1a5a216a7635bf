"""Batched numerics of the global line–arc–line hone fit (private to :mod:`honed.edge.radius`).

Every routine works on a block of profiles at once -- arrays ``(m, L)`` of positions ``x``,
heights ``z`` and a validity mask, one profile per row -- and every row is computed exactly as
if it were alone in the block:

- only element-wise operations, row reductions (``np.add.reduce`` / ``np.vecdot`` along a
  contiguous row), per-row order statistics (``np.partition``), small symmetric solves
  written out element-wise over the rows (:func:`sym_factor`) and per-matrix LAPACK calls
  (the 3×3 start circle, singular fall-backs); no product that mixes rows and no reduction
  over the block;
- each row iterates until *its own* convergence test is met (the working set is compacted as
  rows finish; a finished row is never touched again);
- a profile of n points is padded (with zero-weight points) to ``bucket_length(n)`` whatever
  the other profiles are, so its row reductions always run over the same length.

Results are therefore bitwise identical whatever profiles share a block, in whatever order
and block size (``tests/property/test_edge_radius_batch.py`` checks this).

Model (vertical residuals).  With c = (cx, cz), radius r, bisector φ and wedge angle β, the
tangent points lie at u = x - cx = r cos θ₁,₂ with θ₁,₂ = φ ∓ (π - β)/2.  Writing
uc = clip(u, r cos θ₂, r cos θ₁) and h = sqrt(r² - uc²), the whole line–arc–line profile is

    z_model(x) = cz + h - (uc / h) (u - uc),

the arc where uc = u and its tangent lines beyond the tangent points; the Jacobian is as
compact: ∂z/∂(cx, cz, r) = (uc/h, 1, r/h), ∂z/∂φ = (u - uc) r²/h² = D and ∂z/∂β = |D|/2 --
a handful of array passes and no branches per point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
AnyArray = NDArray[Any]
Residual = tuple[FloatArray, FloatArray, FloatArray | None]
"""How the conic residual is formed: (k0, k1, guard) of (v - vq)/(k0 + k1 dv/du) (vertical,
``guard`` the least denominator) or (v - vq)/sqrt(k0 + k1 (dv/du)²) (orthogonal, None)."""

COARSE_POINTS = 150
"""Bins per profile in the coarse stages of the global fit (start, Huber, first Tukey)."""

STEP_TOL = 0.1
"""Convergence: the step computed at the current estimate is below this fraction of every
standard error (Gauss–Newton converges quadratically here, so the step not taken is far
below the noise)."""

MAX_ITER = 40
"""Iterations per stage before a profile is declared not converged."""

STEP_CAP = 30.0
"""Newton (Tukey) steps are cut to at most this many standard errors."""

HUBER_TOL = 0.5
"""Convergence of the (coarse) Huber stage, which only has to bring the Tukey stages near:
steps below this fraction of every standard error."""

LAMBDA0 = 1e-7
"""Initial Levenberg–Marquardt damping (relative to diag H).  Small: the centre height and
the radius are strongly correlated, and a damping of 1e-3 already shortens the Newton step
along that direction by ~10 % (linear instead of quadratic convergence); a rejected step
multiplies it by 8."""

HUBER_C = 1.345
TUKEY_C = 4.685
MAD = 1.482602218505602

_EYE5 = np.eye(5)
_EYE2 = np.eye(2)


def bucket_length(n: int) -> int:
    """Padded row length of a profile of ``n`` points (depends on ``n`` only).

    Multiples of 32 up to 2048 points, then steps of 1/32 to 1/64 of the length, so padding
    costs at most 3 % and profiles of similar length share a block.
    """
    n = max(int(n), 1)
    if n <= 2048:
        return -(-n // 32) * 32
    quantum = 1 << (n.bit_length() - 6)
    return -(-n // quantum) * quantum


# --------------------------------------------------------------------------------------------
# Row-wise helpers (each row's result is independent of the other rows)
# --------------------------------------------------------------------------------------------


def rowsum(a: FloatArray) -> FloatArray:
    """Sum along the last axis (pairwise summation over each contiguous row)."""
    return np.add.reduce(a, axis=-1)


_BIG = 1e300


def masked_median(values: FloatArray, valid: BoolArray) -> FloatArray:
    """Row-wise median of ``values`` (finite, below 1e300) over ``valid`` (NaN: empty row).

    Exact order statistics of each row, so the result does not depend on the path taken:
    when every row has the same valid columns (padding, the face quarters of a profile without
    dropouts) those columns are partitioned together; when a few counts of valid entries
    occur, the rows of each count together, the invalid entries set to 1e300; otherwise all
    rows at once, as many of each row's invalid entries set to -1e300 as put its median at
    rank (L - 1) // 2, the rest to +1e300.  (Masked assignments such as ``np.where`` cost
    several times an arithmetic pass, so the fills are arithmetic.)
    """
    m, n = values.shape
    out = np.full(m, np.nan)
    if m == 0 or n == 0:
        return out
    if (valid == valid[:1]).all():
        cols = valid[0]
        c = int(cols.sum())
        if c == 0:
            return out
        groups = [(np.arange(m), values if c == n else values[:, cols], c)]
    else:
        count = valid.sum(axis=1)
        vf = valid.astype(float)
        counts = np.unique(count)
        if counts.size <= 4:
            filled = values * vf
            filled += (1.0 - vf) * _BIG
            groups = []
            for c in counts:
                if c > 0:
                    rows = np.flatnonzero(count == c)
                    groups.append((rows, filled[rows], int(c)))
        else:
            k = (n - 1) // 2
            below = k - (count - 1) // 2  # invalid entries of each row that go to -1e300
            rank = np.cumsum(1.0 - vf, axis=1)
            low = (rank <= below[:, None]).astype(float)
            filled = values * vf
            filled += (1.0 - vf) * (_BIG - (2.0 * _BIG) * low)
            part = np.partition(filled, [k, k + 1] if k + 1 < n else [k], axis=1)
            lo = part[:, k]
            hi = part[:, k + 1] if k + 1 < n else lo
            med = 0.5 * (lo + np.where(count % 2 == 0, hi, lo))
            return np.where(count > 0, med, np.nan)
    for rows, vals, c in groups:
        k = (c - 1) // 2
        kth = [k, k + 1] if k + 1 < vals.shape[1] else [k]
        part = np.partition(vals, kth, axis=1)
        lo = part[:, k]
        out[rows] = 0.5 * (lo + (part[:, k + 1] if c % 2 == 0 else lo))
    return out


def sym_factor(mats: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray]:
    """LDLᵀ factorization (no pivoting) of every symmetric matrix of ``mats`` (m, p, p).

    Vectorized over the m matrices (p is 2-5 here: a LAPACK call per small matrix costs more
    than the arithmetic); works for indefinite matrices too.  Returns the unit lower factor
    L (m, p, p), the pivots D (m, p) and a flag per matrix: False where a pivot is zero or
    tiny (|D_j| ≤ 1e-13 |A_jj|, a numerically singular matrix).
    """
    m, npar = mats.shape[0], mats.shape[1]
    low = np.zeros_like(mats)
    d = np.empty((m, npar))
    ok = np.ones(m, dtype=bool)
    for j in range(npar):
        dj = mats[:, j, j].copy()
        for k in range(j):
            dj -= low[:, j, k] * low[:, j, k] * d[:, k]
        ok &= np.abs(dj) > 1e-13 * np.abs(mats[:, j, j])
        d[:, j] = dj
        safe = np.where(ok, dj, 1.0)
        low[:, j, j] = 1.0
        for i in range(j + 1, npar):
            lij = mats[:, i, j].copy()
            for k in range(j):
                lij -= low[:, i, k] * low[:, j, k] * d[:, k]
            low[:, i, j] = lij / safe
    return low, d, ok


def sym_solve(low: FloatArray, d: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve L D Lᵀ x = rhs for every row (factors from :func:`sym_factor`)."""
    npar = d.shape[1]
    y = rhs.copy()
    for i in range(npar):
        for k in range(i):
            y[:, i] -= low[:, i, k] * y[:, k]
    y /= d
    for i in range(npar - 1, -1, -1):
        for k in range(i + 1, npar):
            y[:, i] -= low[:, k, i] * y[:, k]
    return y


def sym_inverse(low: FloatArray, d: FloatArray, *, diagonal: bool = False) -> FloatArray:
    """(L D Lᵀ)⁻¹ = L⁻ᵀ D⁻¹ L⁻¹ for every row, or only its diagonal (m, p)."""
    m, npar = d.shape
    inv_l = np.zeros_like(low)  # M = L⁻¹, unit lower triangular
    for i in range(npar):
        inv_l[:, i, i] = 1.0
        for j in range(i):
            acc = -low[:, i, j].copy()
            for k in range(j + 1, i):
                acc -= low[:, i, k] * inv_l[:, k, j]
            inv_l[:, i, j] = acc
    inv_d = 1.0 / d
    if diagonal:
        out_d = np.zeros((m, npar))
        for i in range(npar):
            for k in range(i, npar):
                out_d[:, i] += inv_l[:, k, i] * inv_l[:, k, i] * inv_d[:, k]
        return out_d
    out = np.zeros_like(low)
    for i in range(npar):
        for j in range(i + 1):
            acc = np.zeros(m)
            for k in range(i, npar):
                acc += inv_l[:, k, i] * inv_l[:, k, j] * inv_d[:, k]
            out[:, i, j] = out[:, j, i] = acc
    return out


def solve_rows(mats: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve ``mats[k] @ x = rhs[k]`` for every k (least squares for a singular matrix)."""
    try:
        return np.asarray(np.linalg.solve(mats, rhs[..., None])[..., 0], dtype=np.float64)
    except np.linalg.LinAlgError:
        out = np.zeros_like(rhs)
        for k in range(len(mats)):
            try:
                out[k] = np.linalg.solve(mats[k], rhs[k])
            except np.linalg.LinAlgError:
                out[k] = np.linalg.lstsq(mats[k], rhs[k], rcond=None)[0]
        return out


def damped_step(a_mat: FloatArray, g: FloatArray, lam: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Levenberg–Marquardt step (A + λ diag A)⁻¹ g and the diagonal of that inverse."""
    diag = np.maximum(np.diagonal(a_mat, axis1=1, axis2=2), 1e-12)
    npar = a_mat.shape[1]
    damped = a_mat + (lam[:, None] * diag)[:, :, None] * np.eye(npar)
    low, d, ok = sym_factor(damped)
    with np.errstate(all="ignore"):
        step = sym_solve(low, d, g)
        var = sym_inverse(low, d, diagonal=True)
    if not ok.all():  # numerically singular rows: least squares, no standard error
        bad = ~ok
        step[bad] = solve_rows(damped[bad], g[bad])
        var[bad] = np.nan
    return step, var


def inverse_sym(mats: FloatArray) -> FloatArray:
    """Inverse of every symmetric matrix; NaN for a numerically singular one."""
    low, d, ok = sym_factor(mats)
    with np.errstate(all="ignore"):
        out = sym_inverse(low, d)
    out[~ok] = np.nan
    return out


def normal_matrix(jac: FloatArray, w: FloatArray) -> FloatArray:
    """Σ w jᵢ jⱼ for every row: (m, p, p) from the Jacobian rows (m, p, n) and weights (m, n)."""
    npar = jac.shape[1]
    jw = jac * w[:, None, :]
    out = np.empty((jac.shape[0], npar, npar))
    for i in range(npar):
        for j in range(i, npar):
            out[:, i, j] = np.vecdot(jw[:, i], jac[:, j])
            out[:, j, i] = out[:, i, j]
    return out


def _normal_equations(
    jac: FloatArray, h: FloatArray, w: FloatArray, e: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(Σ h jᵢ jⱼ, Σ w jᵢ e) for every row (``h is w`` for Gauss–Newton/IRLS)."""
    npar = jac.shape[1]
    jh = jac * h[:, None, :]
    we = w * e
    a_mat = np.empty((jac.shape[0], npar, npar))
    g = np.empty((jac.shape[0], npar))
    for i in range(npar):
        g[:, i] = np.vecdot(jac[:, i], we)
        for j in range(i, npar):
            a_mat[:, i, j] = np.vecdot(jh[:, i], jac[:, j])
            a_mat[:, j, i] = a_mat[:, i, j]
    return a_mat, g


def hessian_weights(w: FloatArray, loss: str, clip: bool = False) -> FloatArray:
    """ψ′(u) from the IRLS weights: the Gauss–Newton Hessian Σ ψ′ jjᵀ of Σ ρ(e/s).

    Tukey: w = b², ψ′ = b (5b - 4), negative for 2.1 < |u|/s < 4.7 (``clip``: set to 0 there,
    which keeps the matrix positive semi-definite); Huber: ψ′ = 1 where |u| ≤ c (w = 1),
    else 0.  Near the optimum Newton steps converge quadratically where IRLS (Σ w jjᵀ)
    converges linearly; unclipped, the matrix is the A of the sandwich covariance.
    """
    if loss == "tukey":
        b = np.sqrt(w)
        h = 5.0 * w
        h -= 4.0 * b
        return np.maximum(h, 0.0, out=h) if clip else h
    return (w >= 1.0).astype(float)


# --------------------------------------------------------------------------------------------
# Robust loss: weights and cost in one pass
# --------------------------------------------------------------------------------------------


def robust(
    e: FloatArray, scale: FloatArray, vf: FloatArray, loss: str
) -> tuple[FloatArray, FloatArray]:
    """IRLS weights (zero at invalid points) and cost Σ ρ(e/s) of every row.

    Tukey: ρ = c²/6 (1 - b³), w = b², b = max(0, 1 - (u/c)²); Huber: ρ = a_c (|u| - a_c/2),
    a_c = min(|u|, c), w = a_c/|u|.
    """
    if loss == "tukey":
        a = e * (1.0 / (TUKEY_C * scale))[:, None]
        np.multiply(a, a, out=a)
        np.subtract(1.0, a, out=a)
        b = np.maximum(a, 0.0, out=a)
        w = b * b
        w *= vf
        cost = (TUKEY_C**2 / 6.0) * (rowsum(vf) - np.vecdot(w, b))
        return w, cost
    u = np.abs(e * (1.0 / scale)[:, None])
    ac = np.minimum(u, HUBER_C)
    w = np.minimum(1.0, HUBER_C / np.maximum(u, 1e-300))
    w *= vf
    rho = ac * (u - 0.5 * ac)
    return w, np.vecdot(rho, vf)


# --------------------------------------------------------------------------------------------
# Line–arc–line model; parameters p = [cx, cz, r, phi, beta] (m, 5), beta the wedge angle
# --------------------------------------------------------------------------------------------


def model(
    p: FloatArray, x: FloatArray, z: FloatArray, residual: str
) -> tuple[FloatArray, FloatArray]:
    """Residuals e (m, n) and the *negated* Jacobian K = -∂e/∂p (m, 5, n)."""
    if residual == "vertical":
        return _model_vertical(p, x, z)
    return _model_orthogonal(p, x, z)


def _model_vertical(p: FloatArray, x: FloatArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
    cx, cz, r, phi, beta = (p[:, i : i + 1] for i in range(5))
    half = 0.5 * (np.pi - beta)
    u_right = r * np.cos(phi - half)
    u_left = r * np.cos(phi + half)
    k = np.empty((x.shape[0], 5, x.shape[1]))
    u = x - cx
    uc = np.maximum(u, u_left)
    np.minimum(uc, u_right, out=uc)
    h = uc * uc
    np.subtract(r * r, h, out=h)
    np.maximum(h, 1e-300, out=h)  # h ≥ r sin θ > 1e-3 r for valid parameters
    np.sqrt(h, out=h)
    q = np.divide(1.0, h, out=k[:, 2])  # 1/h, scaled to r/h below
    t = np.multiply(uc, q, out=k[:, 0])  # uc/h = ∂z/∂cx
    du = np.subtract(u, uc, out=u)
    e = z - h
    e -= cz
    e += t * du  # z - (cz + h - (uc/h)(u - uc))
    np.multiply(q, r, out=q)  # r/h = ∂z/∂r
    k[:, 1] = 1.0
    dd = np.multiply(du, q, out=k[:, 3])
    dd *= q  # (u - uc) r²/h² = ∂z/∂φ
    np.abs(dd, out=k[:, 4])
    k[:, 4] *= 0.5
    return e, k


def _model_orthogonal(p: FloatArray, x: FloatArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
    cx, cz, r, phi, beta = (p[:, i : i + 1] for i in range(5))
    half = 0.5 * (np.pi - beta)
    th1, th2 = phi - half, phi + half
    c1, s1, c2, s2 = np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2)
    u = x - cx
    v = z - cz
    ang = np.arctan2(v, u) - phi
    ang = (ang + np.pi) % (2.0 * np.pi) - np.pi
    side1 = ang < -half
    flank = side1 | (ang > half)
    cs = np.where(side1, c1, c2)
    sn = np.where(side1, s1, s2)
    dist = np.maximum(np.hypot(u, v), 1e-300)
    e = np.where(flank, u * cs + v * sn, dist) - r
    k = np.empty((x.shape[0], 5, x.shape[1]))
    k[:, 0] = np.where(flank, cs, u / dist)
    k[:, 1] = np.where(flank, sn, v / dist)
    k[:, 2] = 1.0
    dth = np.where(flank, u * sn - v * cs, 0.0)
    k[:, 3] = dth
    k[:, 4] = dth * np.where(side1, 0.5, -0.5)
    return e, k


def valid_params(p: FloatArray, residual: str) -> BoolArray:
    """Parameters inside the model's domain (and, for vertical residuals, both faces visible)."""
    beta = p[:, 4]
    ok = np.all(np.isfinite(p), axis=1) & (p[:, 2] > 0) & (beta > 1e-3) & (beta < np.pi - 1e-3)
    if residual == "vertical":
        half = 0.5 * (np.pi - beta)
        ok &= (p[:, 3] - half > 1e-3) & (p[:, 3] + half < np.pi - 1e-3)
    return ok


# --------------------------------------------------------------------------------------------
# Start values
# --------------------------------------------------------------------------------------------


def weighted_lines(
    x: FloatArray, z: FloatArray, w: FloatArray, iterations: int = 4
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Robust total-least-squares lines, one per row: point (m, 2), direction (m, 2), scale (m,)."""
    wk = w
    inside = w > 0
    point = np.zeros((len(x), 2))
    direction = np.zeros((len(x), 2))
    scale = np.zeros(len(x))
    for it in range(iterations):
        sw = np.maximum(rowsum(wk), 1e-300)
        mx = np.vecdot(wk, x) / sw
        mz = np.vecdot(wk, z) / sw
        dx = x - mx[:, None]
        dz = z - mz[:, None]
        wdx = wk * dx
        sxx = np.vecdot(wdx, dx)
        sxz = np.vecdot(wdx, dz)
        szz = np.vecdot(wk * dz, dz)
        angle = 0.5 * np.arctan2(2.0 * sxz, sxx - szz)  # principal axis
        cos_a, sin_a = np.cos(angle), np.sin(angle)
        direction = np.column_stack([cos_a, sin_a])
        point = np.column_stack([mx, mz])
        res = dz * cos_a[:, None] - dx * sin_a[:, None]
        scale = MAD * masked_median(np.abs(res), inside)
        scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1e-12)
        if it < iterations - 1:
            u = np.abs(res) * (1.0 / scale)[:, None]
            wk = w * np.minimum(1.0, HUBER_C / np.maximum(u, 1e-300))
    return point, direction, scale


def start(
    x: FloatArray, z: FloatArray, valid: BoolArray
) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray, FloatArray]:
    """Start parameters (m, 5) from face lines + Kasa circle, two alternatives, and a flag.

    Returns ``(p_kasa, p_delta, p_big, edge_ok, face_rms)``: radius from the Kasa circle (or
    the apex distance), from the apex distance, and 4× larger; ``edge_ok`` is False where the
    outer parts do not form a wedge (parallel or diverging lines: no visible edge).
    """
    rank = np.cumsum(valid, axis=1)
    nv = rank[:, -1:]
    left = valid & (rank <= np.maximum(0.25 * nv, 3))
    right = valid & (rank > np.minimum(0.75 * nv, nv - 3))
    pl, dl, rms_l = weighted_lines(x, z, left.astype(float))
    pr, dr, rms_r = weighted_lines(x, z, right.astype(float))
    # Apex: intersection of the two face lines, pl + a dl = pr + b dr.
    cross = dl[:, 0] * dr[:, 1] - dl[:, 1] * dr[:, 0]
    diff = pr - pl
    safe = np.where(np.abs(cross) > 1e-12, cross, 1e-12)
    a = (diff[:, 0] * dr[:, 1] - diff[:, 1] * dr[:, 0]) / safe
    apex = pl + a[:, None] * dl
    # Unit vectors from the apex along each face towards its data.
    tl = dl * np.sign(np.sum((pl - apex) * dl, axis=1))[:, None]
    tr = dr * np.sign(np.sum((pr - apex) * dr, axis=1))[:, None]
    cos_beta = np.clip(np.sum(tl * tr, axis=1), -1.0, 1.0)
    beta = np.arccos(cos_beta)
    bis = -(tl + tr)
    bis_norm = np.hypot(bis[:, 0], bis[:, 1])
    phi = np.arctan2(bis[:, 1], bis[:, 0])
    # The wedge must point away from the data between the faces (a ridge, not a groove).
    mid = valid & ~left & ~right
    midf = mid.astype(float)
    n_mid = np.maximum(rowsum(midf), 1.0)
    mcx = np.vecdot(midf, x) / n_mid
    mcz = np.vecdot(midf, z) / n_mid
    toward = (apex[:, 0] - mcx) * np.cos(phi) + (apex[:, 1] - mcz) * np.sin(phi)
    edge_ok = (
        (np.abs(cross) > math.sin(math.radians(5.0)))
        & (beta < math.radians(175.0))
        & (bis_norm > 1e-9)
        & (toward >= 0.0)
    )
    s = np.sin(0.5 * beta)
    # Δr start: distance from the apex to the nearest non-face point.
    ax, az = x - apex[:, 0:1], z - apex[:, 1:2]
    dist = np.sqrt(ax * ax + az * az)
    # The 5th smallest distance: a spike near the apex does not shrink it.
    k = min(4, dist.shape[1] - 1)
    vfl = valid.astype(float)
    dist_v = dist * vfl
    dist_v += (1.0 - vfl) * _BIG
    dmin = np.partition(dist_v, k, axis=1)[:, k]
    dmin = np.where(dmin < _BIG, dmin, np.min(dist_v, axis=1))
    r_delta = np.maximum(dmin * s / np.maximum(1.0 - s, 1e-6), 1e-6)
    # Kasa circle through the points that leave both face lines (coordinates about the apex).
    dev_l = np.abs((z - pl[:, 1:2]) * dl[:, 0:1] - (x - pl[:, 0:1]) * dl[:, 1:2])
    dev_r = np.abs((z - pr[:, 1:2]) * dr[:, 0:1] - (x - pr[:, 0:1]) * dr[:, 1:2])
    thr = 4.0 * np.maximum(rms_l, rms_r)[:, None]
    hone = valid & (dev_l > thr) & (dev_r > thr) & (dist < 3.0 * (dmin[:, None] + thr))
    w = hone.astype(float)
    qq = ax * ax + az * az
    wx, wz = w * ax, w * az
    ata = np.empty((len(x), 3, 3))
    ata[:, 0, 0] = np.vecdot(wx, ax)
    ata[:, 0, 1] = ata[:, 1, 0] = np.vecdot(wx, az)
    ata[:, 0, 2] = ata[:, 2, 0] = rowsum(wx)
    ata[:, 1, 1] = np.vecdot(wz, az)
    ata[:, 1, 2] = ata[:, 2, 1] = rowsum(wz)
    ata[:, 2, 2] = rowsum(w)
    atb = -np.column_stack([np.vecdot(wx, qq), np.vecdot(wz, qq), np.vecdot(w, qq)])
    good_kasa = hone.sum(axis=1) >= 5
    ata[~good_kasa] = np.eye(3)
    atb[~good_kasa] = 0.0
    sol = solve_rows(ata, atb)
    r_kasa = np.sqrt(np.maximum(0.25 * (sol[:, 0] ** 2 + sol[:, 1] ** 2) - sol[:, 2], 0.0))
    use_kasa = good_kasa & (r_kasa > 0.3 * r_delta) & (r_kasa < 3.0 * r_delta + 3.0 * thr[:, 0])
    r_k = np.where(use_kasa, r_kasa, r_delta)

    def from_radius(r: FloatArray) -> FloatArray:
        dc = r / np.maximum(s, 1e-6)
        return np.column_stack(
            [apex[:, 0] - dc * np.cos(phi), apex[:, 1] - dc * np.sin(phi), r, phi, beta]
        )

    face_rms = np.maximum(rms_l, rms_r)
    r_big = 4.0 * np.maximum(r_k, r_delta)
    return from_radius(r_k), from_radius(r_delta), from_radius(r_big), edge_ok, face_rms


# --------------------------------------------------------------------------------------------
# Robust Levenberg–Marquardt with per-row convergence
# --------------------------------------------------------------------------------------------


@dataclass
class Stage:
    """Result of one robust LM stage for every row.

    ``e``, ``k``, ``w``: residuals, negated Jacobian and weights at ``p`` (intermediate
    stages; in the final stage only ``e`` and ``w``, and only when asked to keep them).  The
    final stage also summarizes each row when it finishes (:func:`summarize`): ``summary``.
    """

    p: FloatArray
    converged: BoolArray
    iterations: NDArray[np.int64]
    scale: FloatArray
    e: FloatArray | None = None
    k: FloatArray | None = None
    w: FloatArray | None = None
    summary: dict[str, AnyArray] | None = None


def _update(old: AnyArray, new: AnyArray, better: BoolArray) -> AnyArray:
    """Rows of ``new`` where ``better``, of ``old`` elsewhere (copying the fewer rows)."""
    n_better = int(np.count_nonzero(better))
    if n_better == better.size:
        return new
    if 2 * n_better >= better.size:
        new[~better] = old[~better]
        return new
    old[better] = new[better]
    return old


def solve_lm(
    p: FloatArray,
    x: FloatArray,
    z: FloatArray,
    valid: BoolArray,
    vf: FloatArray,
    residual: str,
    loss: str,
    *,
    newton: bool | None = None,
    max_iter: int = MAX_ITER,
    e_start: FloatArray | None = None,
    k_start: FloatArray | None = None,
    final: bool = False,
    keep: bool = False,
) -> Stage:
    """Minimize Σ ρ(e/s) by damped Newton (Levenberg–Marquardt), every row on its own.

    The scale s is 1.4826·MAD of the residuals at the start, fixed during the stage.  Steps
    solve (H + λ diag H) δ = Σ w e j with the Gauss–Newton Hessian H = Σ ψ′ jjᵀ (``newton``;
    a step is cut to at most ``STEP_CAP`` standard errors, since the points near the Tukey
    cut-off -- and the many misfit points of a strongly asymmetric hone -- can make H
    indefinite and the step leap into a distant, degenerate minimum), or the IRLS matrix
    Σ w jjᵀ (default: Newton for Tukey, IRLS for Huber).  A
    row has converged when the step computed at its current estimate is below ``STEP_TOL``
    (Huber: ``HUBER_TOL``) of every standard error s·sqrt(diag H⁻¹), or an accepted step
    changes the cost by less than 1e-9 relative; it fails when the damping passes 1e10 or
    after ``max_iter`` iterations.  Finished rows leave the working set, so
    the others iterate on as if alone.  ``e_start`` and ``k_start`` are the residuals and
    negated Jacobian at ``p`` when already known.  ``final``: summarize each row as it finishes
    (covariance, point counts, cost) instead of returning its Jacobian; ``keep``: also
    return its residuals and weights.
    """
    m = len(p)
    tol = STEP_TOL if loss == "tukey" else HUBER_TOL
    if newton is None:
        newton = loss == "tukey"
    if e_start is None or k_start is None:
        e, k = model(p, x, z, residual)
    else:  # the caller's arrays stay as they are
        e, k = e_start.copy(), k_start.copy()
    scale = MAD * masked_median(np.abs(e), valid)
    scale = np.maximum(np.where(np.isfinite(scale), scale, 1.0), 1e-9 * (1.0 + np.abs(p[:, 2])))
    w, cost = robust(e, scale, vf, loss)
    out = Stage(
        p=p.copy(),
        converged=np.zeros(m, dtype=bool),
        iterations=np.zeros(m, dtype=np.int64),
        scale=scale,
    )
    if not final:
        out.e, out.k, out.w = np.empty_like(e), np.empty_like(k), np.empty_like(w)
    elif keep:
        out.e, out.w = np.empty_like(e), np.empty_like(w)
    summary: dict[str, AnyArray] = {}
    rows = np.arange(m)
    pw, lam = p.copy(), np.full(m, LAMBDA0)
    xw, zw, vw, vfw, sw = x, z, valid, vf, scale

    def finish(sel: BoolArray, ok: BoolArray | bool) -> None:
        """Record the rows ``sel`` of the working set."""
        idx = rows[sel]
        n_sel = int(np.count_nonzero(sel))
        out.p[idx] = pw[sel]
        out.converged[idx] = ok if isinstance(ok, bool) else ok[sel]
        if not final:
            assert out.e is not None and out.k is not None and out.w is not None
            out.e[idx], out.k[idx], out.w[idx] = e[sel], k[sel], w[sel]
            return
        if 2 * n_sel >= sel.size:  # summarize the whole working set, keep the finished rows
            got = summarize(pw, e, k, w, vw, sw, cost)
            part = {key: val[sel] for key, val in got.items()} if n_sel < sel.size else got
        else:
            part = summarize(
                pw[sel],
                e[sel],
                k[sel],
                w[sel],
                vw[sel],
                sw[sel],
                cost[sel],
            )
        for key, val in part.items():
            if key not in summary:
                summary[key] = np.zeros((m,) + val.shape[1:], dtype=val.dtype)
            summary[key][idx] = val
        if keep:
            assert out.e is not None and out.w is not None
            out.e[idx], out.w[idx] = e[sel], w[sel]

    for _ in range(max_iter):
        if rows.size == 0:
            break
        out.iterations[rows] += 1
        h = hessian_weights(w, loss) if newton else w
        a_mat, g = _normal_equations(k, h, w, e)
        step, var = damped_step(a_mat, g, lam)
        with np.errstate(all="ignore"):
            se = sw[:, None] * np.sqrt(np.abs(var))
        ratio = np.max(np.abs(step) / se, axis=1)
        small = ratio <= tol
        if newton:
            # Trust region: at most STEP_CAP standard errors per step, so that a Newton step
            # on an indefinite Hessian does not leap into a distant (degenerate) minimum.
            with np.errstate(all="ignore"):
                shrink = np.where(ratio > STEP_CAP, STEP_CAP / ratio, 1.0)
            step = step * shrink[:, None]
        if small.any():
            finish(small, True)
            go = ~small
            rows, pw, lam, step = rows[go], pw[go], lam[go], step[go]
            xw, zw, vw, vfw, sw = xw[go], zw[go], vw[go], vfw[go], sw[go]
            e, k, w, cost = e[go], k[go], w[go], cost[go]
            if rows.size == 0:
                break
        trial = pw + step
        ok = valid_params(trial, residual)
        trial = np.where(ok[:, None], trial, pw)
        e_t, k_t = model(trial, xw, zw, residual)
        w_t, cost_t = robust(e_t, sw, vfw, loss)
        better = ok & (cost_t <= cost)
        rel = np.abs(cost - cost_t) / np.maximum(cost, 1e-300)
        pw = np.where(better[:, None], trial, pw)
        e = _update(e, e_t, better)
        k = _update(k, k_t, better)
        w = _update(w, w_t, better)
        cost = np.where(better, cost_t, cost)
        lam = np.where(better, np.maximum(lam / 5.0, 1e-9), lam * 8.0)
        done = better & (rel < 1e-9)
        failed = lam > 1e10
        stop = done | failed
        if stop.any():
            finish(stop, done)
            go = ~stop
            rows, pw, lam = rows[go], pw[go], lam[go]
            xw, zw, vw, vfw, sw = xw[go], zw[go], vw[go], vfw[go], sw[go]
            e, k, w, cost = e[go], k[go], w[go], cost[go]
    if rows.size:
        finish(np.ones(rows.size, dtype=bool), False)
    out.summary = summary if final else None
    return out


def summarize(
    p: FloatArray,
    e: FloatArray,
    k: FloatArray,
    w: FloatArray,
    valid: BoolArray,
    scale: FloatArray,
    cost: FloatArray,
) -> dict[str, AnyArray]:
    """What the result needs of a finished row of the final (Tukey) stage.

    ``cov``: sandwich covariance of the Tukey M-estimate, Huber & Ronchetti (2009) Eq.
    (7.81): s² n/(n - p) A⁻¹ B A⁻¹ with A = Jᵀdiag(ψ′)J (ψ′ not clipped) and B = Jᵀdiag(ψ²)J
    (a numerically singular A gives NaN, not noise); ``cost``: Σ ρ(e/s)·s²
    (to compare starts); point counts ``n_used`` (weight > 0), ``n_outliers`` (valid, weight
    0), ``n_arc`` (used points between the tangent points), ``rms`` of the used points,
    ``rejected`` = n_outliers / valid points.
    """
    u = e * (1.0 / scale)[:, None]
    psi2 = u * w
    psi2 *= psi2
    a_mat = normal_matrix(k, hessian_weights(w, "tukey"))
    a_inv = inverse_sym(a_mat)
    b_mat = normal_matrix(k, psi2)
    used = w > 0
    n_used = used.sum(axis=1)
    n_valid = valid.sum(axis=1)
    n_eff = n_used.astype(float)
    dof = np.maximum(n_eff - 5.0, 1.0)
    with np.errstate(all="ignore"):
        check = np.abs(np.matmul(a_inv, a_mat) - _EYE5).max(axis=(1, 2))
    a_inv[~(check < 1e-6)] = np.nan
    cov = np.matmul(np.matmul(a_inv, b_mat), a_inv)
    cov *= (scale**2 * n_eff / dof)[:, None, None]
    eu = e * used
    with np.errstate(all="ignore"):
        rms = np.where(n_used > 0, np.sqrt(np.vecdot(eu, eu) / np.maximum(n_used, 1)), np.nan)
    # On the arc: between the tangent points, where the model's ∂e/∂φ vanishes.
    on_arc = used & (k[:, 3] == 0.0)
    return {
        "cov": cov,
        "cost": cost * scale**2,
        "n_used": n_used,
        "n_outliers": n_valid - n_used,
        "n_arc": on_arc.sum(axis=1),
        "rms": rms,
        "rejected": (n_valid - n_used) / np.maximum(n_valid, 1),
    }


# --------------------------------------------------------------------------------------------
# The global fit of a block
# --------------------------------------------------------------------------------------------


@dataclass
class GlobalFit:
    """Everything the result builder needs, per row (``residuals``/``weights`` if kept)."""

    p: FloatArray
    cov: FloatArray
    scale: FloatArray
    converged: BoolArray
    iterations: NDArray[np.int64]
    edge_ok: BoolArray
    face_rms: FloatArray
    n_used: NDArray[np.int64]
    n_outliers: NDArray[np.int64]
    n_arc: NDArray[np.int64]
    rms: FloatArray
    residuals: FloatArray | None
    weights: FloatArray | None


def fit_global(
    x: FloatArray, z: FloatArray, valid: BoolArray, residual: str, *, keep: bool = True
) -> GlobalFit:
    """Fit the line–arc–line model to every row of (x, z) (invalid points carry no weight).

    Coarse to fine: the start and the Huber stage run on every d-th point (about
    COARSE_POINTS per profile), the Tukey stage on all points; with the Newton steps of the
    Tukey stage one step from the Huber estimate is nearly always enough (the next step is
    then below STEP_TOL of the standard errors).  A row that did not
    converge or looks like a false minimum (the radius collapsed below 30 % of its start, or
    more than 8 % of the points rejected) is refitted from the next start (the apex-distance
    radius, then 4× the larger start); the lowest robust cost wins.  ``keep``: return the
    residuals (NaN at invalid points) and weights of every point.
    """
    m, n = x.shape
    vf = valid.astype(float)
    d = max(1, n // COARSE_POINTS)
    xc, zc = np.ascontiguousarray(x[:, ::d]), np.ascontiguousarray(z[:, ::d])
    vc = np.ascontiguousarray(valid[:, ::d])
    vcf = vc.astype(float)
    p_kasa, p_delta, p_big, edge_ok, face_rms = start(xc, zc, vc)
    if residual == "vertical":
        # Keep the start inside the region where z(x) exists (both faces visible).
        half = 0.5 * (np.pi - p_kasa[:, 4])
        edge_ok &= (p_kasa[:, 3] - half > 0.0) & (p_kasa[:, 3] + half < np.pi)
    p_best = p_kasa.copy()
    conv = np.zeros(m, dtype=bool)
    iters = np.zeros(m, dtype=np.int64)
    cost = np.full(m, np.inf)
    scale = np.ones(m)
    best: dict[str, AnyArray] = {
        "cov": np.full((m, 5, 5), np.nan),
        "n_used": np.zeros(m, dtype=np.int64),
        "n_outliers": np.zeros(m, dtype=np.int64),
        "n_arc": np.zeros(m, dtype=np.int64),
        "rms": np.full(m, np.nan),
    }
    e_best = np.full((m, n), np.nan) if keep else None
    w_best = np.zeros((m, n)) if keep else None
    rows = np.flatnonzero(edge_ok)
    for p_start in (p_kasa, p_delta, p_big):
        if rows.size == 0:
            break
        sub = p_start[rows]
        xr, zr, vr, vrf = x[rows], z[rows], valid[rows], vf[rows]
        if d > 1:
            xcr, zcr, vcr, vcrf = xc[rows], zc[rows], vc[rows], vcf[rows]
            st = solve_lm(sub, xcr, zcr, vcr, vcrf, residual, "huber")
            it_r = st.iterations
            st = solve_lm(st.p, xr, zr, vr, vrf, residual, "tukey", final=True, keep=keep)
            it_r = it_r + st.iterations
        else:
            st = solve_lm(sub, xr, zr, vr, vrf, residual, "huber")
            it_r = st.iterations
            st = solve_lm(st.p, xr, zr, vr, vrf, residual, "tukey", final=True, keep=keep)
            it_r = it_r + st.iterations
        summ = st.summary
        assert summ is not None
        c_val = summ["cost"]
        c_r = st.converged
        take = c_r & ~conv[rows] | (c_r == conv[rows]) & (c_val < cost[rows])
        tr = rows[take]
        p_best[tr] = st.p[take]
        conv[tr] = c_r[take]
        iters[rows] += it_r
        cost[tr] = c_val[take]
        scale[tr] = st.scale[take]
        for key, arr in best.items():
            arr[tr] = summ[key][take]
        if e_best is not None and w_best is not None:
            assert st.e is not None and st.w is not None
            e_best[tr] = st.e[take]
            w_best[tr] = st.w[take]
        # The next start runs where this one did not converge or looks like a false minimum:
        # the radius collapsed (a sharp wedge fitted to the faces with the hone rejected) or
        # many points were rejected.
        collapsed = st.p[:, 2] < 0.3 * sub[:, 2]
        again = ~conv[rows] | (summ["rejected"] > 0.08) | collapsed
        rows = rows[again]
    if e_best is not None:
        e_best[~valid] = np.nan
    return GlobalFit(
        p=p_best,
        cov=best["cov"],
        scale=scale,
        converged=conv & edge_ok,
        iterations=iters,
        edge_ok=edge_ok,
        face_rms=face_rms,
        n_used=best["n_used"],
        n_outliers=best["n_outliers"],
        n_arc=best["n_arc"],
        rms=best["rms"],
        residuals=e_best,
        weights=w_best,
    )


# --------------------------------------------------------------------------------------------
# Form factors: conic (rational quadratic Bézier) hone between the fitted faces
# --------------------------------------------------------------------------------------------


def _pack_width(n: int) -> int:
    """Packed width of a row's hone window of ``n`` points (depends on ``n`` only): coarser
    steps than :func:`bucket_length` (at most 1/8 padding), so that windows of similar
    length share a block."""
    quantum = max(64, 1 << max(n.bit_length() - 3, 0))
    return max(-(-n // quantum) * quantum, quantum)


def _conic_constants(sg: FloatArray, sa: FloatArray, sh: FloatArray) -> dict[str, FloatArray]:
    """Per-row constants (m, 1) of the conic hone with separation distances ``sg``, ``sa``."""
    a = 0.5 / sg[:, None]  # A = a (v - u)
    g = 0.5 / sa[:, None]  # G = g (v + u)
    pp = a + g
    w2 = sh * sh  # Bézier weight w = sin(β/2)
    w2ag4 = 4.0 * w2 * (a * g)
    return {
        "a": a,
        "g": g,
        "pp": pp,
        "dga": g - a,
        "w2ag4": w2ag4,
        "aq": pp * pp - w2ag4,  # ≥ (a - g)² ≥ 0
        "root": np.sqrt(w2ag4),
        "a2": a * a,
        "g2": g * g,
        "w2a4": 4.0 * w2 * a,
        "w2g4": 4.0 * w2 * g,
        "lo": -sg[:, None],
        "hi": sa[:, None],
    }


def conic_v(
    cc: dict[str, FloatArray], u: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """v = -z/cos(β/2) of the conic-honed wedge at u = x/sin(β/2) (apex frame).

    The hone is the rational quadratic Bézier with control points P0 = Sγ t_L, P1 = 0 (the
    sharp apex, weight w = sin(β/2)) and P2 = Sα t_R, t_L,R = (∓sin(β/2), -cos(β/2)) the
    face directions.  Writing a point as α t_L + γ t_R (u = γ - α, v = α + γ), the curve is
    the conic (1 - A - G)² = 4 w² A G with A = α/Sγ, G = γ/Sα (its barycentric coordinates
    b₀/D and b₂/D, and b₁² = 4w² b₀ b₂).  At a given u that is a quadratic in v, solved in
    closed form (the root between the chord and the apex, in the stable form C/(B/2 + √…));
    beyond the separation points (u outside [-Sγ, Sα]) the faces continue it, v = |u|.

    Returns the height v, and at the clamped point uc: the conic's v there, L = 1 - A - G,
    the denominator F_v/(-2) of the implicit derivatives, and u - uc.
    """
    uc = np.maximum(u, cc["lo"])
    np.minimum(uc, cc["hi"], out=uc)
    c = cc["dga"] * uc
    np.subtract(1.0, c, out=c)  # c = 1 - (g - a) uc; 1 - A - G = c - (a + g) v
    u2 = uc * uc
    cq = c * c
    disc = cq - cc["aq"] * u2
    cq += cc["w2ag4"] * u2
    np.maximum(disc, 0.0, out=disc)
    np.sqrt(disc, out=disc)
    disc *= cc["root"]
    disc += cc["pp"] * c
    vc = np.divide(cq, disc, out=cq)
    lq = c - cc["pp"] * vc
    den = lq * cc["pp"]
    den += cc["w2ag4"] * vc
    du = u - uc
    v = np.abs(du)
    v += vc
    return v, vc, lq, den, du


@dataclass
class FormFactors:
    """Per row: Sγ, Sα (counter-clockwise face first), their covariance (m, 2, 2), Δr, the
    points on the conic hone (within the noise), and the hone's curvature test
    (:func:`hone_curvature`)."""

    s_ccw: FloatArray
    s_cw: FloatArray
    cov: FloatArray
    delta_r: FloatArray
    n_hone: NDArray[np.int64]
    curvature: FloatArray
    curvature_t: FloatArray


def form_factors(
    fit: GlobalFit, x: FloatArray, z: FloatArray, valid: BoolArray, residual: str
) -> FormFactors:
    """Form factors of the conic hone and the curvature test of every row.

    With the faces of the line–arc–line fit fixed, the conic hone is fitted (Tukey) to the
    points near the hone (|x| < 1.6 S sin(β/2) in the apex frame, room for K up to about
    2.2): each row's index range of those points (found on every d-th point, with a margin),
    padded to ``bucket_length(range)`` columns; rows are grouped by that width and each
    converges on its own.
    """
    p = fit.p
    m, n = x.shape
    cx, cz, r, phi, beta = (p[:, i] for i in range(5))
    sinh = np.maximum(np.sin(0.5 * beta), 1e-9)
    cosh = np.cos(0.5 * beta)
    apex_x = cx + r / sinh * np.cos(phi)
    apex_z = cz + r / sinh * np.sin(phi)
    rot = phi - 0.5 * np.pi  # rotate the lab frame by -rot to put the bisector on +z
    cos_r, sin_r = np.cos(rot), np.sin(rot)
    floor_all = np.maximum(fit.scale, 1e-7 * (1.0 + r))
    d = max(1, n // COARSE_POINTS)
    dxc, dzc, vc = x[:, ::d] - apex_x[:, None], z[:, ::d] - apex_z[:, None], valid[:, ::d]
    xc = cos_r[:, None] * dxc + sin_r[:, None] * dzc
    s_start = r * cosh / sinh
    bound = 1.6 * s_start * sinh
    sel = vc & (np.abs(xc) < bound[:, None])
    sel &= fit.edge_ok[:, None]
    has = sel.any(axis=1)
    nc = sel.shape[1]
    first = np.maximum(np.argmax(sel, axis=1) * d - 2 * d, 0)
    last = np.minimum((nc - 1 - np.argmax(sel[:, ::-1], axis=1)) * d + 2 * d, n - 1)
    span = np.where(has, last - first + 1, 0)
    widths = np.array([_pack_width(int(c)) for c in span])
    s_ccw = np.full(m, np.nan)
    s_cw = np.full(m, np.nan)
    ff_cov = np.full((m, 2, 2), np.nan)
    delta_r = np.full(m, np.nan)
    curv = np.full(m, np.nan)
    curv_t = np.full(m, np.nan)
    n_hone = np.zeros(m, dtype=np.int64)
    flat = np.arange(m)[:, None] * n
    for width in np.unique(widths[has]):
        rows = np.flatnonzero((widths == width) & has)
        cols = first[rows, None] + np.arange(width)
        inside = cols <= last[rows, None]
        idx = flat[rows] + np.minimum(cols, n - 1)
        dx = np.take(x, idx) - apex_x[rows, None]
        dz = np.take(z, idx) - apex_z[rows, None]
        cr, sr = cos_r[rows, None], sin_r[rows, None]
        xq = cr * dx + sr * dz
        zq = cr * dz - sr * dx
        mask = inside & np.take(valid, idx) & (np.abs(xq) < bound[rows, None])
        mf = mask.astype(float)
        sh, ch = sinh[rows, None], cosh[rows, None]
        u = xq * (mf / sh)
        vq = zq * (mf / -ch)
        if residual == "vertical":
            # Vertical residual in the lab frame: (zq - zm) n_z / (n · e_z,lab), which with
            # z = -cos(β/2) v and dz/dx = -(cos/sin)(β/2) dv/du is (v - vq)/(k0 + k1 dv/du).
            res: Residual = (cr / ch, sr / sh, 1e-3 / ch)
        else:  # orthogonal: (v - vq)/sqrt(1/cos² + (dv/du)²/sin²)
            res = (1.0 / (ch * ch), 1.0 / (sh * sh), None)
        out = _conic_fit(u, vq, mf, sh, ch, res, s_start[rows], floor_all[rows])
        s_ccw[rows], s_cw[rows], ff_cov[rows], delta_r[rows], n_hone[rows] = out
        curv[rows], curv_t[rows] = hone_curvature(u, vq, mf, sh, ch, s_start[rows], floor_all[rows])
    return FormFactors(
        s_ccw=s_ccw,
        s_cw=s_cw,
        cov=ff_cov,
        delta_r=delta_r,
        n_hone=n_hone,
        curvature=curv,
        curvature_t=curv_t,
    )


HONE_FIT_REL = 1e-3
"""A point is on the conic hone when its residual is within 4.685 noise or 0.1 % of S."""

CURVATURE_CENTRE = 0.6
"""The curvature test uses the points over the central 60 % of the edge's rounding."""

CURVATURE_MIN_POINTS = 6
"""Fewest points for the curvature test (three coefficients and a residual spread)."""


def hone_curvature(
    u: FloatArray,
    vq: FloatArray,
    mf: FloatArray,
    sh: FloatArray,
    ch: FloatArray,
    s_start: FloatArray,
    noise: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Curvature of the data over the middle of the edge's rounding, and its t value, per row.

    The rounding -- hone or notch -- is where the data leave the faces: its half-width W is
    twice the median |x| of the points more than 4 noise below the face lines (half-width S
    of the fitted hone if that is wider).  A least-squares parabola z = a + b x + c x² in the
    apex frame (bisector up) through the valid points with |x| ≤ 0.6 W -- all of them,
    whatever weight the line–arc–line fit gave them --, trimmed twice of points beyond 4
    robust σ (spikes).  A convex hone of any K has c < 0 (≈ -1/(2r) for a circle), and so has
    the Λ of a sharp wedge; a concave or notched edge has c > 0.  Returns c [1/µm] (NaN with
    fewer than 6 points) and c/se(c).  Packed coordinates as in :func:`form_factors`:
    u = x/sin(β/2) (the faces are v = |u|), vq = -z/cos(β/2).
    """
    m = len(u)
    au = np.abs(u)
    below = (vq - au) * ch > 4.0 * noise[:, None]
    below &= mf > 0
    width = 2.0 * masked_median(au, below)
    half_u = CURVATURE_CENTRE * np.fmax(s_start, width)
    sel = mf * (au <= half_u[:, None])
    u2 = u * u
    coef = np.full((m, 3), np.nan)
    resid = np.zeros_like(u)
    for it in range(3):
        su = sel * u
        su2 = sel * u2
        a_mat = np.empty((m, 3, 3))
        a_mat[:, 0, 0] = rowsum(sel)
        a_mat[:, 0, 1] = a_mat[:, 1, 0] = rowsum(su)
        a_mat[:, 0, 2] = a_mat[:, 2, 0] = a_mat[:, 1, 1] = rowsum(su2)
        a_mat[:, 1, 2] = a_mat[:, 2, 1] = np.vecdot(su2, u)
        a_mat[:, 2, 2] = np.vecdot(su2, u2)
        rhs = np.column_stack([np.vecdot(sel, vq), np.vecdot(su, vq), np.vecdot(su2, vq)])
        low, d, ok = sym_factor(a_mat)
        with np.errstate(all="ignore"):
            coef = sym_solve(low, d, rhs)
        coef[~ok] = np.nan
        resid = vq - coef[:, 0:1] - coef[:, 1:2] * u - coef[:, 2:3] * u2
        if it < 2:
            inside = sel > 0
            spread = MAD * masked_median(np.abs(resid) * inside, inside)
            with np.errstate(invalid="ignore"):
                sel = sel * (np.abs(resid) <= 4.0 * np.maximum(spread, 1e-12)[:, None])
    n_pts = rowsum(sel)
    r_sel = resid * sel
    with np.errstate(all="ignore"):
        s2 = np.vecdot(r_sel, resid) / np.maximum(n_pts - 3.0, 1.0)
        var_c = s2 * sym_inverse(low, d, diagonal=True)[:, 2]
        t_v = coef[:, 2] / np.sqrt(np.abs(var_c))
    few = ~(n_pts >= CURVATURE_MIN_POINTS) | ~ok
    # z = -cos(β/2) v, x = sin(β/2) u: c_z = -cos/sin² · c_v, and the t value changes sign.
    c_z = -coef[:, 2] * (ch[:, 0] / sh[:, 0] ** 2)
    return np.where(few, np.nan, c_z), np.where(few, np.nan, -t_v)


def _conic_eval(
    sg: FloatArray,
    sa: FloatArray,
    u: FloatArray,
    vq: FloatArray,
    mf: FloatArray,
    sh: FloatArray,
    res: Residual,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Residuals (zero off the mask), their Jacobian ∂e/∂(Sγ, Sα) and the points over the hone.

    The Jacobian by implicit differentiation of the conic at fixed u: ∂v/∂Sγ = 2a² F_a/F_v
    with F_a = -(v - u)(2L + 4w²g (v + u)), a = 1/(2Sγ), similarly for Sα; the change of the
    normal is second order in the residual and left out (Gauss–Newton).
    """
    cc = _conic_constants(sg, sa, sh)
    v, vc, lq, den, du = conic_v(cc, u)
    num = cc["w2ag4"] * (u - du)
    num -= cc["dga"] * lq
    ratio = np.divide(num, den, out=num)  # dv/du at the clamped point
    k0, k1, guard = res
    if guard is not None:
        scale = k1 * ratio
        scale += k0
        np.maximum(scale, guard, out=scale)
    else:
        ratio *= ratio
        scale = k1 * ratio
        scale += k0
        np.sqrt(scale, out=scale)
    inv = np.divide(mf, scale, out=scale)  # mask / factor
    e = v - vq
    e *= inv
    zone = du == 0.0
    jac = np.empty((u.shape[0], 2, u.shape[1]))
    uc = u - du
    vm = vc - uc
    vp = vc + uc
    jw = inv * zone
    jw /= den
    t = cc["w2g4"] * vp
    t += 2.0 * lq
    t *= vm
    t *= cc["a2"]
    np.multiply(t, jw, out=jac[:, 0])
    t = cc["w2a4"] * vm
    t += 2.0 * lq
    t *= vp
    t *= cc["g2"]
    np.multiply(t, jw, out=jac[:, 1])
    zone &= mf > 0
    return e, jac, zone


def _inverse2(mats: FloatArray) -> FloatArray:
    """Inverse of every symmetric 2×2 matrix (NaN where singular)."""
    a, b, c = mats[:, 0, 0], mats[:, 0, 1], mats[:, 1, 1]
    det = a * c - b * b
    with np.errstate(all="ignore"):
        inv_det = np.where(det != 0.0, 1.0 / det, np.nan)
    out = np.empty_like(mats)
    out[:, 0, 0] = c * inv_det
    out[:, 1, 1] = a * inv_det
    out[:, 0, 1] = out[:, 1, 0] = -b * inv_det
    return out


def _conic_fit(
    u: FloatArray,
    vq: FloatArray,
    mf: FloatArray,
    sh: FloatArray,
    ch: FloatArray,
    res: Residual,
    s_start: FloatArray,
    floor: FloatArray,
    *,
    max_iter: int = 30,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, NDArray[np.int64]]:
    """Tukey fit of (Sγ, Sα) of the conic hone, every row converging on its own.

    Gauss–Newton steps, each limited to half the current value and shrunk 4× after a step
    that does not lower the cost; the Tukey scale is re-estimated before every step: the
    circle stage's noise, or the spread of the residuals over the hone while the conic still
    misses it (so a K ≠ 1 hone is not rejected as outliers; after the first step only where
    the spread exceeds 1.5× the noise).  A row stops when its step is below 0.1 standard
    error (or 1e-9 relative); its covariance is s²·(JᵀWJ)⁻¹ there.
    """
    m = len(u)
    q = np.column_stack([s_start, s_start])
    out_q = q.copy()
    out_cov = np.full((m, 2, 2), np.nan)
    out_n = np.zeros(m, dtype=np.int64)
    rows = np.arange(m)
    uu, vv, mm, shw, fl = u, vq, mf, sh, floor
    tol = np.maximum(TUKEY_C * floor, HONE_FIT_REL * s_start)
    k0, k1, guard = res
    lo, hi = 0.05 * s_start, 20.0 * s_start + 1e-6
    e, jac, zone = _conic_eval(q[:, 0], q[:, 1], uu, vv, mm, shw, res)
    shrink = np.ones(m)

    def sub(arr: FloatArray | None, sel: BoolArray) -> FloatArray | None:
        return None if arr is None else arr[sel]

    def finish(sel: BoolArray, sc: FloatArray, w: FloatArray, a_inv: FloatArray) -> None:
        idx = rows[sel]
        out_q[idx] = q[sel]
        ws, es = w[sel], e[sel]
        # Points the conic fits to within the line–arc–line fit's noise (Tukey cut-off) or
        # 0.1 % of S (a misfit too small to matter, e.g. interpolated noise-free data): not the
        # conic's own weights, whose scale follows a hone the conic misses.
        near = np.abs(es) <= tol[sel][:, None]
        out_n[idx] = (near & zone[sel]).sum(axis=1)
        n_eff = (ws > 0).sum(axis=1)
        s2 = (
            np.vecdot(ws * es, es)
            / np.maximum(rowsum(ws), 1e-300)
            * n_eff
            / np.maximum(n_eff - 7, 1)
        )
        out_cov[idx] = a_inv[sel] * s2[:, None, None]

    sc = fl.copy()
    spread_rows = np.ones(m, dtype=bool)  # rows whose scale follows the hone's spread
    for it in range(max_iter + 1):
        if rows.size == 0:
            break
        if spread_rows.any():
            spread = MAD * masked_median(np.abs(e[spread_rows]), zone[spread_rows])
            spread = np.maximum(fl[spread_rows], np.where(np.isfinite(spread), spread, 0.0))
            sc[spread_rows] = spread
            # Re-estimate on later steps only where the spread exceeds the noise clearly.
            spread_rows[spread_rows] = spread > 1.5 * fl[spread_rows]
        w, cost = robust(e, sc, mm, "tukey")
        a_mat, g = _normal_equations(jac, w, w, e)
        a_mat += 1e-12 * _EYE2
        a_inv = _inverse2(a_mat)
        step = -(a_inv[:, :, 0] * g[:, 0:1] + a_inv[:, :, 1] * g[:, 1:2])
        with np.errstate(all="ignore"):
            se_q = np.sqrt(np.abs(np.diagonal(a_inv, axis1=1, axis2=2))) * sc[:, None]
        step = np.clip(step * shrink[:, None], -0.5 * q, 0.5 * q)
        small = np.all((np.abs(step) <= 0.1 * se_q) | (np.abs(step) <= 1e-9 * (1.0 + q)), axis=1)
        if it == max_iter:
            small[:] = True
        if small.any():
            finish(small, sc, w, a_inv)
            go = ~small
            rows, q, step, shrink, cost = rows[go], q[go], step[go], shrink[go], cost[go]
            uu, vv, mm, e, jac, zone = uu[go], vv[go], mm[go], e[go], jac[go], zone[go]
            shw, fl, lo, hi, sc, tol = shw[go], fl[go], lo[go], hi[go], sc[go], tol[go]
            spread_rows = spread_rows[go]
            res = (k0[go], k1[go], sub(guard, go))
            k0, k1, guard = res
            if rows.size == 0:
                break
        trial = np.clip(q + step, lo[:, None], hi[:, None])
        e_t, jac_t, zone_t = _conic_eval(trial[:, 0], trial[:, 1], uu, vv, mm, shw, res)
        _, cost_t = robust(e_t, sc, mm, "tukey")
        better = cost_t <= cost
        q = np.where(better[:, None], trial, q)
        e = _update(e, e_t, better)
        jac = _update(jac, jac_t, better)
        zone = _update(zone, zone_t, better)
        shrink = np.where(better, np.minimum(1.0, 2.0 * shrink), 0.25 * shrink)
    # Δr: apex to the conic along the bisector (x = 0 in the apex frame): v(0) cos(β/2).
    v0 = conic_v(_conic_constants(out_q[:, 0], out_q[:, 1], sh), np.zeros((m, 1)))[0]
    return out_q[:, 0], out_q[:, 1], out_cov, v0[:, 0] * ch[:, 0], out_n


def point_stats(
    p: FloatArray,
    x: FloatArray,
    z: FloatArray,
    valid: BoolArray,
    weights: FloatArray,
    residuals: FloatArray,
) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64]]:
    """Per row: points used (weight > 0), outliers (valid, weight 0), inlier rms, arc points."""
    used = valid & (weights > 0)
    n_used = used.sum(axis=1)
    n_out = (valid & (weights == 0)).sum(axis=1)
    cx, cz, r, phi, beta = (p[:, i : i + 1] for i in range(5))
    dx, dz = x - cx, np.where(valid, z, 0.0) - cz
    cos_half = np.cos(0.5 * (np.pi - beta))
    along = dx * np.cos(phi) + dz * np.sin(phi)
    on_arc = used & (along >= 0) & (along * along >= cos_half**2 * (dx * dx + dz * dz))
    res = np.where(used, residuals, 0.0)
    ss = np.vecdot(res, res)
    with np.errstate(all="ignore"):
        rms = np.where(n_used > 0, np.sqrt(ss / np.maximum(n_used, 1)), np.nan)
    return n_used, n_out, rms, on_arc.sum(axis=1)

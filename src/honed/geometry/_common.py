"""Numerical helpers shared by the geometry fits (private).

Everything here trusts its arguments: validation happens once, in the public ``fit_*``
functions.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from honed.errors import DegenerateError

__all__ = [
    "IDENTICAL_RTOL",
    "RANK_RTOL",
    "check_spread",
    "covariance_from_jacobian",
    "format_vector",
    "levenberg_marquardt",
    "positive_largest",
]

FloatArray = NDArray[np.float64]

# Points whose spread is below this fraction of their coordinates' magnitude are "identical":
# the spread is then at the level of a few hundred ulps of the coordinates themselves.
IDENTICAL_RTOL = 1e-12
# A singular value below this fraction of the largest one means the points span one
# dimension less than the feature needs (collinear for planes/circles, coplanar for spheres).
RANK_RTOL = 1e-10

_SPAN_WORDS = {1: "collinear", 2: "coplanar"}


def check_spread(
    centred: FloatArray, magnitude: float, *, rank: int, feature: str, fix: str
) -> FloatArray:
    """Return the singular values of ``centred``; raise if it spans fewer than ``rank`` dims.

    ``centred`` holds the points minus their centroid; ``magnitude`` is the largest absolute
    coordinate of the original points (the scale of rounding errors).  ``rank`` is the number
    of independent directions the feature needs (1 for a line, 2 for a plane or circle, 3 for
    a sphere).
    """
    n = centred.shape[0]
    s = np.linalg.svd(centred, compute_uv=False)
    spread = float(s[0]) / np.sqrt(n)
    if s[0] == 0.0 or spread <= IDENTICAL_RTOL * magnitude:
        raise DegenerateError(
            f"all {n} points for a {feature} are identical (spread {spread:.3g} mm); "
            f"measure points spread over the feature"
        )
    for k in range(1, rank):
        if s[k] <= RANK_RTOL * s[0]:
            word = _SPAN_WORDS[k]
            raise DegenerateError(
                f"the {n} points for a {feature} are {word} (their spread off the best-fit "
                f"{'line' if k == 1 else 'plane'} is {float(s[k] / s[0]):.3g} of their extent); "
                f"{fix}"
            )
    return np.asarray(s, dtype=float)


def positive_largest(vector: FloatArray) -> FloatArray:
    """Flip ``vector`` so that its largest-magnitude component is positive."""
    k = int(np.argmax(np.abs(vector)))
    return np.asarray(-vector if vector[k] < 0 else vector, dtype=float)


def covariance_from_jacobian(
    jacobian: FloatArray, residuals: FloatArray, *, dof: int | None = None
) -> tuple[FloatArray, float]:
    """Return ``(σ² (JᵀJ)⁻¹, σ²)`` with ``σ² = SSR / (n − p)`` (NaN when n ≤ p).

    ``dof`` overrides ``n − p`` (e.g. for vector residuals).  The inverse is taken through the
    SVD of J, which is more accurate than inverting JᵀJ.
    """
    n, p = jacobian.shape
    dof = n - p if dof is None else dof
    if dof <= 0:
        return np.full((p, p), np.nan), float("nan")
    sigma2 = float(residuals @ residuals) / dof
    _, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    with np.errstate(divide="ignore"):
        inv_s2 = np.where(s > 0, 1.0 / s**2, np.inf)
    cov = (vt.T * inv_s2) @ vt * sigma2
    return cov, sigma2


ResidualFunction = Callable[[FloatArray], tuple[FloatArray, FloatArray] | None]


def levenberg_marquardt(
    fun: ResidualFunction,
    start: FloatArray,
    *,
    max_iterations: int = 200,
    xtol: float = 1e-13,
) -> tuple[FloatArray, FloatArray, FloatArray, bool, int]:
    """Minimize ``|r(p)|²`` by Levenberg–Marquardt with Marquardt's diagonal scaling.

    ``fun(p)`` returns ``(residuals, jacobian)``, or ``None`` where ``p`` is outside the
    model's domain (the step is then rejected like an uphill one).  Each step solves the
    damped problem ``[J; √λ D] δ = [−r; 0]`` by least squares (QR), not the normal equations.

    Convergence is judged on the undamped Gauss–Newton step ``δ = −J⁺r`` (the distance to
    the stationary point to first order), never on a damped step, which damping alone can
    make small.  Near the minimum of an ill-conditioned problem the decrease of the cost falls
    below its rounding error, so cost comparisons can no longer steer; the iteration then
    finishes with plain Gauss–Newton steps for as long as they contract.  Returns
    ``(p, r, J, converged, iterations)``.

    References: Levenberg (1944), Q. Appl. Math. 2, 164; Marquardt (1963), J. SIAM 11, 431,
    doi:10.1137/0111030.
    """
    p = np.array(start, dtype=float)
    out = fun(p)
    if out is None:
        raise DegenerateError("the starting values are outside the model's domain")
    r, jac = out
    cost = float(r @ r)
    lam = 1e-3
    eps = float(np.finfo(float).eps)
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        gauss_newton = np.linalg.lstsq(jac, -r, rcond=None)[0]
        if _small(gauss_newton, p, xtol):
            return p, r, jac, True, iterations
        # Rounding error of the cost: each residual is a difference of numbers of size about
        # max(|p|, 1) (the data are centred and scaled), so |δcost| ≲ 2 |r| √n ε max(|p|, 1).
        noise = eps * (
            16.0 * float(np.sqrt(cost * r.size)) * max(float(np.max(np.abs(p))), 1.0) + 64.0 * cost
        )
        predicted = float(np.sum((jac @ gauss_newton) ** 2))
        if predicted <= noise:
            break  # the cost can no longer tell better from worse: polish below
        diag = np.sqrt(np.maximum(np.sum(jac * jac, axis=0), 1e-300))
        while True:
            aug = np.vstack([jac, np.diag(np.sqrt(lam) * diag)])
            rhs = np.concatenate([-r, np.zeros(p.size)])
            step = np.linalg.lstsq(aug, rhs, rcond=None)[0]
            trial = fun(p + step)
            if trial is not None and float(trial[0] @ trial[0]) < cost:
                p = p + step
                r, jac = trial
                cost = float(r @ r)
                lam = max(lam / 10.0, 1e-12)
                break
            lam *= 10.0
            if lam > 1e16:
                break
        if lam > 1e16:
            break
    return _polish(fun, p, r, jac, iterations, max_iterations, xtol)


def _small(step: NDArray[np.floating[Any]], p: FloatArray, tol: float) -> bool:
    return float(np.linalg.norm(step)) <= tol * (float(np.linalg.norm(p)) + tol)


def _polish(
    fun: ResidualFunction,
    p: FloatArray,
    r: FloatArray,
    jac: FloatArray,
    iterations: int,
    max_iterations: int,
    xtol: float,
) -> tuple[FloatArray, FloatArray, FloatArray, bool, int]:
    """Plain Gauss–Newton steps while they contract (the end game of an LM run)."""
    previous = np.inf
    root_eps = float(np.sqrt(np.finfo(float).eps))
    for _ in range(50):
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        size = float(np.linalg.norm(step))
        if _small(step, p, xtol):
            return p, r, jac, True, iterations
        trial = fun(p + step) if size < previous else None
        if trial is None or iterations >= max_iterations:
            # Not contracting any more: the rounding floor if the step is tiny.
            return p, r, jac, _small(step, p, root_eps), iterations
        iterations += 1
        previous = size
        p = p + step
        r, jac = trial
    return p, r, jac, _small(np.linalg.lstsq(jac, -r, rcond=None)[0], p, root_eps), iterations


def format_vector(values: FloatArray, digits: int = 6) -> str:
    """``[1.23, 4.56]`` with ``digits`` significant digits."""
    return "[" + ", ".join(f"{float(v):.{digits}g}" for v in values) + "]"

"""Smooth projection operator, corrected (3.25)-(3.27) (docs/model.md, Projection operator; docs/errata.md).

Convex function and gradient of (3.25)-(3.26)::

    f(θ)  = ((1 + ε)‖θ‖² − θmax²) / (ε θmax²)
    ∇f(θ) = 2 (1 + ε) θ / (ε θmax²)

Corrected (3.27), smooth form::

    Proj(θ, y) = y − (∇f ∇fᵀ / ‖∇f‖²) y f(θ)   if f(θ) > 0 and ∇fᵀy > 0
               = y                               otherwise

With θ(0) in Ω1 = {f ≤ 1} the estimate stays in ‖θ‖ ≤ θmax, and for θ* in
Ω0 = {f ≤ 0} (radius θmax / sqrt(1 + ε)) the property
(θ − θ*)ᵀ(Proj(θ, y) − y) ≤ 0 holds (F17).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def projection_convex_function(theta, theta_max, eps):
    """Return f(θ) of (3.25) for a vector estimate.

    Args:
        theta: Estimate, shape (n,).
        theta_max: Radius of the admissible ball, > 0.
        eps: Tolerance ε of the boundary layer, > 0.

    """
    sq = 0.0
    for i in range(theta.shape[0]):
        sq += theta[i] * theta[i]
    return ((1.0 + eps) * sq - theta_max * theta_max) / (eps * theta_max * theta_max)


@njit(cache=True)
def project_into(theta, y, theta_max, eps, out):
    """Write Proj(θ, y) of the corrected (3.27) into ``out``.

    Args:
        theta: Estimate θ, shape (n,).
        y: Nominal update direction, shape (n,).
        theta_max: Radius θmax of the admissible ball, > 0.
        eps: Boundary-layer tolerance ε, > 0.
        out: Output array, shape (n,); may not alias ``y``.

    """
    n = theta.shape[0]
    f = projection_convex_function(theta, theta_max, eps)
    scale = 2.0 * (1.0 + eps) / (eps * theta_max * theta_max)
    grad_y = 0.0
    grad_sq = 0.0
    for i in range(n):
        g = scale * theta[i]
        grad_y += g * y[i]
        grad_sq += g * g
    if f > 0.0 and grad_y > 0.0 and grad_sq > 0.0:
        c = grad_y * f / grad_sq
        for i in range(n):
            out[i] = y[i] - c * scale * theta[i]
    else:
        for i in range(n):
            out[i] = y[i]


@njit(cache=True)
def project_scalar(theta, y, theta_max, eps):
    """Proj(θ, y) of the corrected (3.27) for a scalar estimate (n = 1)."""
    f = ((1.0 + eps) * theta * theta - theta_max * theta_max) / (eps * theta_max * theta_max)
    g = 2.0 * (1.0 + eps) * theta / (eps * theta_max * theta_max)
    if f > 0.0 and g * y > 0.0:
        return y - y * f
    return y


@njit(cache=True)
def project_interval(theta, y, lower, upper, eps):
    """Smooth projection onto an interval [lower, upper] (used for ω̂ > 0, (8.24)).

    The interval is mapped to the ball of radius (upper − lower)/2 around its
    centre, and ``project_scalar`` is applied to the shifted estimate.
    """
    centre = 0.5 * (lower + upper)
    half = 0.5 * (upper - lower)
    return project_scalar(theta - centre, y, half, eps)


def projection(theta, y, theta_max: float, eps: float) -> np.ndarray:
    """Proj(θ, y) for numpy input; the reference implementation of corrected (3.27).

    Args:
        theta: Estimate, shape (n,).
        y: Update direction, shape (n,).
        theta_max: Ball radius θmax, > 0.
        eps: Boundary-layer tolerance ε, > 0.

    Returns:
        The projected update, shape (n,).

    Raises:
        ValueError: If ``theta_max`` or ``eps`` is not positive, or shapes differ.

    """
    theta = np.atleast_1d(np.asarray(theta, dtype=np.float64))
    y = np.atleast_1d(np.asarray(y, dtype=np.float64))
    if theta.shape != y.shape or theta.ndim != 1:
        raise ValueError(f"theta and y must be 1-D of equal shape, got {theta.shape} and {y.shape}")
    if not theta_max > 0:
        raise ValueError(f"theta_max must be > 0, got {theta_max}")
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps}")
    out = np.empty_like(y)
    project_into(theta, y, float(theta_max), float(eps), out)
    return out


@njit(cache=True)
def project3(t0, t1, t2, y0, y1, y2, theta_max, eps):
    """Proj(θ, y) of the corrected (3.27) for 3-vectors given as scalars; returns a tuple.

    Same operator as :func:`project_into`, written without arrays for the
    allocation-free closed loop.
    """
    sq = t0 * t0 + t1 * t1 + t2 * t2
    f = ((1.0 + eps) * sq - theta_max * theta_max) / (eps * theta_max * theta_max)
    grad_y = t0 * y0 + t1 * y1 + t2 * y2  # ∇f ∝ θ; positive scale drops out of the sign test
    if f > 0.0 and grad_y > 0.0 and sq > 0.0:
        c = grad_y * f / sq
        return (y0 - c * t0, y1 - c * t1, y2 - c * t2)
    return (y0, y1, y2)

"""Velocity observers from measured position, chapter 6 corrected, SPEC 3.7.

Common input ``ū = −g e3 + J1(η2) e3 u_T/m`` from the measured attitude and
the commanded thrust; ``y`` is the measured position; ``κ̂ = k_t,obs/m`` uses
the observer's own ``k_t`` (so that mismatch can be studied).

I&I reduced-order observer (corrected (6.16)-(6.17)), state ξ::

    ξ̇ = −(λ + κ̂)(ξ + λ y) + ū,   ζ̂ = ξ + λ y,   ξ(0) = −λ y(0)
    error z = ζ̂ − η̇1:  ż = −(λ + κ) z  when κ̂ = κ (F12)

Luenberger observer, state (x̂1, x̂2)::

    x̂̇1 = x̂2 + l1 (y − x̂1),   x̂̇2 = −κ̂ x̂2 + ū + l2 (y − x̂1)
    l1 = p1 + p2 − κ̂,  l2 = p1 p2 − κ̂ l1   (poles −p1, −p2, F13);  x̂(0) = (y(0), 0)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import P

_LAM = P["obs_lambda"]
_L1 = P["obs_l1"]
_L2 = P["obs_l2"]


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_observer_velocity(prm, xi, y):
    """ζ̂ = ξ + λ y (6.17)."""
    return (xi[0] + prm[_LAM] * y[0], xi[1] + prm[_LAM + 1] * y[1], xi[2] + prm[_LAM + 2] * y[2])


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_observer_derivative(prm, kappa_hat, zeta_hat, u_bar):
    """ξ̇ = −(λ + κ̂)ζ̂ + ū, corrected (6.16)."""
    return (
        -(prm[_LAM] + kappa_hat) * zeta_hat[0] + u_bar[0],
        -(prm[_LAM + 1] + kappa_hat) * zeta_hat[1] + u_bar[1],
        -(prm[_LAM + 2] + kappa_hat) * zeta_hat[2] + u_bar[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def luenberger_derivative(prm, kappa_hat, xh, y, u_bar):
    """(x̂̇1, x̂̇2) of the Luenberger observer; ``xh`` has length 6."""
    d1 = (
        xh[3] + prm[_L1] * (y[0] - xh[0]),
        xh[4] + prm[_L1 + 1] * (y[1] - xh[1]),
        xh[5] + prm[_L1 + 2] * (y[2] - xh[2]),
    )
    d2 = (
        -kappa_hat * xh[3] + u_bar[0] + prm[_L2] * (y[0] - xh[0]),
        -kappa_hat * xh[4] + u_bar[1] + prm[_L2 + 1] * (y[1] - xh[1]),
        -kappa_hat * xh[5] + u_bar[2] + prm[_L2 + 2] * (y[2] - xh[2]),
    )
    return d1, d2


def luenberger_gains(p1: float, p2: float, kappa: float) -> tuple[float, float]:
    """Closed-form gains placing eig(A − LC) at −p1, −p2 per axis (SPEC 3.7, F13).

    ``det(sI − A + LC) = s² + (l1 + κ)s + (l1 κ + l2)``, so
    ``l1 = p1 + p2 − κ`` and ``l2 = p1 p2 − κ l1``.
    """
    l1 = p1 + p2 - kappa
    return l1, p1 * p2 - kappa * l1


def luenberger_matrices(kappa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-axis (A, B, C) of the translational model ``ẍ = −κ ẋ + ū`` used by the observer."""
    A = np.array([[0.0, 1.0], [0.0, -kappa]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    return A, B, C

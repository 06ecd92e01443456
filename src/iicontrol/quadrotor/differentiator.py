"""Tracking differentiator (5.31), SPEC 3.4.

::

    Ẋ1 = X2,   Ẋ2 = −2Λ X2 − Λ² (X1 − η2d)      (X1/η2d = Λ²/(s+Λ)², F10)

The inner loops use ``η2d`` itself in their proportional errors and the
differentiator only for the derivatives: ``η̇2d* := X2``, ``η̈2d* := Ẋ2``.
Initial state: ``X1(0) = η2d(0)``, ``X2(0) = 0`` (SPEC 6.11).
"""

from __future__ import annotations

from numba import njit

from .layout import P

_LAM = P["Lambda"]


@njit(cache=True, error_model="numpy", _nrt=False)
def differentiator_acceleration(prm, X1, X2, eta_d):
    """Ẋ2 of (5.31), per axis with gains Λ_a."""
    out0 = -2.0 * prm[_LAM] * X2[0] - prm[_LAM] ** 2 * (X1[0] - eta_d[0])
    out1 = -2.0 * prm[_LAM + 1] * X2[1] - prm[_LAM + 1] ** 2 * (X1[1] - eta_d[1])
    out2 = -2.0 * prm[_LAM + 2] * X2[2] - prm[_LAM + 2] ** 2 * (X1[2] - eta_d[2])
    return out0, out1, out2

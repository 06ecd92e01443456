"""Tracking differentiator (5.31) (docs/model.md, Tracking differentiator).

::

    Ẋ1 = X2,   Ẋ2 = −2Λ X2 − Λ² (X1 − η2d)      (X1/η2d = Λ²/(s+Λ)²)

The inner loops use ``η2d`` itself in their proportional errors and the
differentiator only for the derivatives: ``η̇2d* := X2``, ``η̈2d* := Ẋ2``.
Initial state: ``X1(0) = η2d(0)``, ``X2(0) = 0`` (docs/model.md, Initial states).
"""

from __future__ import annotations

from numba import njit

from ..sim.blocks import Block, Param, Quantity

_AXES = (("phi", "roll"), ("theta", "pitch"), ("psi", "yaw"))
DIFFERENTIATOR = Block(
    "differentiator",
    "second-order tracking differentiator of η2d (5.31)",
    states=tuple(Quantity(f"X1_{a}", "rad", f"filtered desired {n}", "(5.31)") for a, n in _AXES)
    + tuple(Quantity(f"X2_{a}", "rad/s", f"derivative estimate of the desired {n}", "(5.31)") for a, n in _AXES),
    params=(Param("Lambda", "rad/s", "bandwidth Λ per axis", "(5.31)", 3, (15.0, 15.0, 15.0), "positive"),),
    logs=tuple(Quantity(f"X1_{a}", "rad", f"filtered desired {n}", "(5.31)") for a, n in _AXES)
    + tuple(Quantity(f"X2_{a}", "rad/s", f"derivative estimate of the desired {n}", "(5.31)") for a, n in _AXES),
)
#: Offsets within the differentiator parameter view.
LP = DIFFERENTIATOR.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False)
def differentiator_acceleration(tp, X1, X2, eta_d):
    """Ẋ2 of (5.31), per axis with gains Λ_a (``tp``: differentiator parameter view)."""
    out0 = -2.0 * tp[LP.Lambda] * X2[0] - tp[LP.Lambda] ** 2 * (X1[0] - eta_d[0])
    out1 = -2.0 * tp[LP.Lambda + 1] * X2[1] - tp[LP.Lambda + 1] ** 2 * (X1[1] - eta_d[1])
    out2 = -2.0 * tp[LP.Lambda + 2] * X2[2] - tp[LP.Lambda + 2] ** 2 * (X1[2] - eta_d[2])
    return out0, out1, out2

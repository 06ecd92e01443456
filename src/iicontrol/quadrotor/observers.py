"""Velocity observers from measured position, chapter 6 corrected (docs/model.md, Velocity observers).

Common input ``ū = −g e3 + J1(η2) e3 u_T/m`` from the measured attitude and
the commanded thrust; ``y`` is the measured position; ``κ̂ = k_t,obs/m`` uses
the observer's own ``k_t`` (so that mismatch can be studied).

I&I reduced-order observer (corrected (6.16)-(6.17)), state ξ::

    ξ̇ = −(λ + κ̂)(ξ + λ y) + ū,   ζ̂ = ξ + λ y,   ξ(0) = −λ y(0)
    error z = ζ̂ − η̇1:  ż = −(λ + κ) z  when κ̂ = κ 

Luenberger observer, state (x̂1, x̂2)::

    x̂̇1 = x̂2 + l1 (y − x̂1),   x̂̇2 = −κ̂ x̂2 + ū + l2 (y − x̂1)
    l1 = p1 + p2 − κ̂,  l2 = p1 p2 − κ̂ l1   (poles −p1, −p2);  x̂(0) = (y(0), 0)
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numba import njit

from ..sim.blocks import Block, Option, Param, Quantity, choice_names


class ObserverKind(IntEnum):
    """Velocity observer feeding the outer loop (``NONE``: the true velocity)."""

    NONE = 0
    II = 1
    LUENBERGER = 2


OBSERVER = Block(
    "observer",
    "velocity observer from the measured position (docs/model.md, Velocity observers)",
    states=tuple(
        Quantity(f"obs{i}", "m/s or m", f"I&I ξ_{a} (6.16), or Luenberger x̂1 position estimate, axis {a}")
        for i, a in enumerate("xyz")
    )
    + tuple(
        Quantity(f"obs{i + 3}", "m/s", f"Luenberger x̂2 velocity estimate, axis {a} (unused by the I&I observer)")
        for i, a in enumerate("xyz")
    ),
    params=(
        Param("lambda_", "1/s", "I&I observer gain λ per axis", "(6.16)", 3, (5.0, 5.0, 5.0), "positive"),
        Param("l1", "1/s", "Luenberger position gain l1 per axis (from the poles)", "(6.20)", 3),
        Param("l2", "1/s^2", "Luenberger velocity gain l2 per axis (from the poles)", "(6.20)", 3),
        Param("k_t", "N s/m", "the observer's translational drag k_t (κ̂ = k_t/m)", "(6.16)", 1, 0.95, "nonnegative"),
    ),
    options=(Option("observer", "velocity observer", choice_names(ObserverKind)),),
    logs=(
        Quantity("x_hat", "m", "position fed back to the outer loop, world x"),
        Quantity("y_hat", "m", "position fed back to the outer loop, world y"),
        Quantity("z_hat", "m", "position fed back to the outer loop, world z"),
        Quantity("vx_hat", "m/s", "velocity estimate, world x", "(6.17)"),
        Quantity("vy_hat", "m/s", "velocity estimate, world y", "(6.17)"),
        Quantity("vz_hat", "m/s", "velocity estimate, world z", "(6.17)"),
    ),
)
#: Offsets within the observer parameter view.
LB = OBSERVER.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_observer_velocity(bp, xi, y):
    """ζ̂ = ξ + λ y (6.17) (``bp``: observer parameter view)."""
    return (xi[0] + bp[LB.lambda_] * y[0], xi[1] + bp[LB.lambda_ + 1] * y[1], xi[2] + bp[LB.lambda_ + 2] * y[2])


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_observer_derivative(bp, kappa_hat, zeta_hat, u_bar):
    """ξ̇ = −(λ + κ̂)ζ̂ + ū, corrected (6.16) (``bp``: observer parameter view)."""
    return (
        -(bp[LB.lambda_] + kappa_hat) * zeta_hat[0] + u_bar[0],
        -(bp[LB.lambda_ + 1] + kappa_hat) * zeta_hat[1] + u_bar[1],
        -(bp[LB.lambda_ + 2] + kappa_hat) * zeta_hat[2] + u_bar[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def luenberger_derivative(bp, kappa_hat, xh, y, u_bar):
    """(x̂̇1, x̂̇2) of the Luenberger observer; ``xh`` has length 6 (``bp``: observer parameter view)."""
    d1 = (
        xh[3] + bp[LB.l1] * (y[0] - xh[0]),
        xh[4] + bp[LB.l1 + 1] * (y[1] - xh[1]),
        xh[5] + bp[LB.l1 + 2] * (y[2] - xh[2]),
    )
    d2 = (
        -kappa_hat * xh[3] + u_bar[0] + bp[LB.l2] * (y[0] - xh[0]),
        -kappa_hat * xh[4] + u_bar[1] + bp[LB.l2 + 1] * (y[1] - xh[1]),
        -kappa_hat * xh[5] + u_bar[2] + bp[LB.l2 + 2] * (y[2] - xh[2]),
    )
    return d1, d2


def luenberger_gains(p1: float, p2: float, kappa: float) -> tuple[float, float]:
    """Closed-form gains placing eig(A − LC) at −p1, −p2 per axis (docs/model.md, Luenberger observer).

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

"""Outer loop: PD position control and desired-attitude extraction, (5.33)-(5.43).

See docs/model.md, Outer loop: PD and attitude extraction.

::

    U   = η̈1d + K_D(η̇1d − v̂) + K_P(η1d − ŷ)
    U'  = U + g e3 + (k_t/m) v̂                               (5.38)
    θd  = atan2(U'1 cψd + U'2 sψd, U'3)                       (5.41), atan2 (docs/errata.md)
    φd  = asin((U'1 sψd − U'2 cψd)/‖U'‖)                      (5.42)
    u_T = m (J1(η2) e3)·U'                                    (5.43)

``U'3 <= 0`` means the thrust direction cannot be extracted; the engine ends
the run with status ``diverged`` (the returned ``u3`` lets it check).
"""

from __future__ import annotations

import math

from numba import njit

from ..sim.blocks import Block, Param, Quantity
from .model import thrust_axis
from .params import PI

OUTER = Block(
    "outer",
    "PD position control and desired-attitude extraction (docs/model.md, Outer loop: PD and attitude extraction)",
    params=(
        Param("kp", "1/s^2", "position gain K_P per axis", "(5.34)", 3, (4.0, 4.0, 4.0), "positive"),
        Param("kd", "1/s", "velocity gain K_D per axis", "(5.34)", 3, (4.0, 4.0, 4.0), "positive"),
    ),
    logs=(Quantity("u3_prime", "m/s^2", "vertical component U'3 of the commanded acceleration", "(5.38)"),),
)
#: Offsets within the outer-loop parameter view.
LO = OUTER.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False)
def desired_force_direction(op, nom, pos_d, vel_d, acc_d, pos_hat, vel_hat):
    """U' of (5.38) with the controller's nominal m, g, k_t.

    Args:
        op: Outer-loop parameter view (offsets :data:`LO`).
        nom: Nominal plant parameters (:data:`~iicontrol.quadrotor.params.PI` order).
        pos_d: Reference position η1d, m.
        vel_d: Reference velocity η̇1d, m/s.
        acc_d: Reference acceleration η̈1d, m/s².
        pos_hat: Position fed back ŷ, m.
        vel_hat: Velocity fed back v̂, m/s.

    Returns:
        ``(U'1, U'2, U'3)``, m/s².

    """
    m = nom[PI.m]
    kappa = nom[PI.k_t] / m
    g = nom[PI.g]
    u0 = acc_d[0] + op[LO.kd] * (vel_d[0] - vel_hat[0]) + op[LO.kp] * (pos_d[0] - pos_hat[0]) + kappa * vel_hat[0]
    u1 = (
        acc_d[1]
        + op[LO.kd + 1] * (vel_d[1] - vel_hat[1])
        + op[LO.kp + 1] * (pos_d[1] - pos_hat[1])
        + kappa * vel_hat[1]
    )
    u2 = (
        acc_d[2]
        + op[LO.kd + 2] * (vel_d[2] - vel_hat[2])
        + op[LO.kp + 2] * (pos_d[2] - pos_hat[2])
        + kappa * vel_hat[2]
        + g
    )
    return u0, u1, u2


@njit(cache=True, error_model="numpy", _nrt=False)
def extract_attitude(u0, u1, u2, psi_d):
    """(5.41)-(5.42): desired roll and pitch from U' and the desired yaw."""
    cp, sp = math.cos(psi_d), math.sin(psi_d)
    norm = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    theta_d = math.atan2(u0 * cp + u1 * sp, u2)
    if norm > 0.0:
        arg = (u0 * sp - u1 * cp) / norm
        arg = min(1.0, max(-1.0, arg))
        phi_d = math.asin(arg)
    else:
        phi_d = 0.0
    return phi_d, theta_d


@njit(cache=True, error_model="numpy", _nrt=False)
def thrust_command(nom, phi, theta, psi, u0, u1, u2):
    """(5.43): u_T = m (J1(η2) e3)·U' with the measured attitude (``nom``: nominal plant parameters)."""
    return thrust_command_axis(nom, thrust_axis(phi, theta, psi), u0, u1, u2)


@njit(cache=True, error_model="numpy", _nrt=False)
def thrust_command_axis(nom, axis, u0, u1, u2):
    """(5.43) from the thrust axis ``J1(η2) e3`` (3-tuple) already computed (``nom``: nominal parameters)."""
    return nom[PI.m] * (axis[0] * u0 + axis[1] * u1 + axis[2] * u2)

"""Outer loop: PD position control and desired-attitude extraction, (5.33)-(5.43), SPEC 3.3.

::

    U   = η̈1d + K_D(η̇1d − v̂) + K_P(η1d − ŷ)
    U'  = U + g e3 + (k_t/m) v̂                               (5.38)
    θd  = atan2(U'1 cψd + U'2 sψd, U'3)                       (5.41), atan2 per SPEC erratum
    φd  = asin((U'1 sψd − U'2 cψd)/‖U'‖)                      (5.42)
    u_T = m (J1(η2) e3)·U'                                    (5.43)

``U'3 <= 0`` means the thrust direction cannot be extracted; the engine ends
the run with status ``diverged`` (the returned ``u3`` lets it check).
"""

from __future__ import annotations

import math

from numba import njit

from .layout import P
from .model import I_G, I_KT, I_M, thrust_axis

_KP = P["kp"]
_KD = P["kd"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def desired_force_direction(prm, pos_d, vel_d, acc_d, pos_hat, vel_hat):
    """U' of (5.38) with the controller's nominal m, g, k_t."""
    m = prm[_NOM + I_M]
    kappa = prm[_NOM + I_KT] / m
    g = prm[_NOM + I_G]
    u0 = acc_d[0] + prm[_KD] * (vel_d[0] - vel_hat[0]) + prm[_KP] * (pos_d[0] - pos_hat[0]) + kappa * vel_hat[0]
    u1 = (
        acc_d[1]
        + prm[_KD + 1] * (vel_d[1] - vel_hat[1])
        + prm[_KP + 1] * (pos_d[1] - pos_hat[1])
        + kappa * vel_hat[1]
    )
    u2 = (
        acc_d[2]
        + prm[_KD + 2] * (vel_d[2] - vel_hat[2])
        + prm[_KP + 2] * (pos_d[2] - pos_hat[2])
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
def thrust_command(prm, phi, theta, psi, u0, u1, u2):
    """(5.43): u_T = m (J1(η2) e3)·U' with the measured attitude."""
    return thrust_command_axis(prm, thrust_axis(phi, theta, psi), u0, u1, u2)


@njit(cache=True, error_model="numpy", _nrt=False)
def thrust_command_axis(prm, axis, u0, u1, u2):
    """(5.43) from the thrust axis ``J1(η2) e3`` (3-tuple) already computed."""
    return prm[_NOM + I_M] * (axis[0] * u0 + axis[1] * u1 + axis[2] * u2)

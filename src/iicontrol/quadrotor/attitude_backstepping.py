"""Command-filtered backstepping attitude control, (5.20)-(5.32) corrected, SPEC 3.6.

::

    Z1 = η2 − η2d,  Z2 = ν2 − ν2d,  Z̄1 = Z1 − ε
    ν2v = J2⁻¹(η2)(X2 − Γ1 Z1)                     (5.23)
    ν̇2d = −T(ν2d − ν2v)                           (5.24) command filter
    ε̇   = −Γ1 ε + J2(η2)(ν2d − ν2v)                (5.25) compensated tracking error
    τ = ν2×I_Mν2 + I_R(ν2×e3)Ω + k_rν2 − I_M T ν2d + I_M T J2⁻¹ X2
        − I_M T J2⁻¹ Γ1 Z1 − I_M J2ᵀ Z̄1 − I_M Γ2 Z2                 (5.32), J → J2

Identities (F9): ``Z̄̇1 = −Γ1 Z̄1 + J2 Z2`` and ``V̇2 = −Z̄1ᵀΓ1Z̄1 − Z2ᵀΓ2Z2``.
States ``ν2d, ε`` start at zero (SPEC 6.11).
"""

from __future__ import annotations

from numba import njit

from .layout import P
from .attitude_ii import inertial_compensation
from .model import (
    I_IX,
    I_IY,
    I_IZ,
    body_rates_from_euler_rates_trig,
    euler_rate_matrix_transpose_times_trig,
    euler_rates_trig,
    euler_trig,
)

_G1 = P["Gamma1"]
_G2 = P["Gamma2"]
_T = P["T"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def backstepping_torque(prm, eta, nu, eta_d, rate_d, nu_d, eps):
    """τ of (5.32) without the gyroscopic term, and the derivatives (ν̇2d, ε̇)."""
    return backstepping_torque_trig(prm, euler_trig(eta[0], eta[1], 0.0), eta, nu, eta_d, rate_d, nu_d, eps)


@njit(cache=True, error_model="numpy", _nrt=False)
def backstepping_torque_trig(prm, tr, eta, nu, eta_d, rate_d, nu_d, eps):
    """:func:`backstepping_torque` with ``tr = euler_trig(η2)`` precomputed."""
    z1 = (eta[0] - eta_d[0], eta[1] - eta_d[1], eta[2] - eta_d[2])
    nu_v = body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - prm[_G1] * z1[0],
        rate_d[1] - prm[_G1 + 1] * z1[1],
        rate_d[2] - prm[_G1 + 2] * z1[2],
    )
    diff = (nu_d[0] - nu_v[0], nu_d[1] - nu_v[1], nu_d[2] - nu_v[2])
    nu_d_dot = (-prm[_T] * diff[0], -prm[_T + 1] * diff[1], -prm[_T + 2] * diff[2])
    jd = euler_rates_trig(tr, diff[0], diff[1], diff[2])
    eps_dot = (-prm[_G1] * eps[0] + jd[0], -prm[_G1 + 1] * eps[1] + jd[1], -prm[_G1 + 2] * eps[2] + jd[2])
    zb = (z1[0] - eps[0], z1[1] - eps[1], z1[2] - eps[2])
    jt = euler_rate_matrix_transpose_times_trig(tr, zb[0], zb[1], zb[2])
    c = inertial_compensation(prm, nu)
    inert = (prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ])
    t0 = inert[0] * (nu_d_dot[0] - jt[0] - prm[_G2] * (nu[0] - nu_d[0])) + c[0]
    t1 = inert[1] * (nu_d_dot[1] - jt[1] - prm[_G2 + 1] * (nu[1] - nu_d[1])) + c[1]
    t2 = inert[2] * (nu_d_dot[2] - jt[2] - prm[_G2 + 2] * (nu[2] - nu_d[2])) + c[2]
    return (t0, t1, t2), nu_d_dot, eps_dot

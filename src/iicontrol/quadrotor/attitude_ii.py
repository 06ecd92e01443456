"""I&I attitude control in Euler coordinates, SPEC 3.5A (the ``ii`` inner loop, default).

Same target and off-manifold dynamics as the thesis's (5.13)-(5.19), but exact
in the Euler angles, so the measured attitude is fed back (SPEC erratum 11)::

    η̇2 = J2(η2)ν2,  e1 = η2 − η2d,  e2 = η̇2 − X2,  z = e2 + μ e1
    a_des   = Ẋ2 − γ z − μ e2 = Ẋ2 − (γ+μ) e2 − γμ e1
    ν̇2,des = J2⁻¹(η2)(a_des − J̇2(η2, η̇2) ν2)
    τ = I_M ν̇2,des + ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2      (corrected (5.18))

Closed loop on the exact model: ``ż = −γ z`` and ``ë1 + (γ+μ) ė1 + γμ e1 = 0`` (F5).
The Ω-dependent term is added by the closed loop (it solves for Ω, SPEC 6.2);
:func:`ii_torque` returns the rest.
"""

from __future__ import annotations

from numba import njit

from .layout import P
from .model import (
    I_IX,
    I_IY,
    I_IZ,
    I_KR,
    body_rates_from_euler_rates_trig,
    euler_rate_matrix_dot_times_trig,
    euler_rates_trig,
    euler_trig,
)

_MU = P["mu"]
_GA = P["gamma"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_desired_body_acceleration(prm, eta, nu, eta_d, rate_d, acc_d):
    """ν̇2,des of SPEC 3.5A and the off-manifold coordinate z (both 3-tuples)."""
    trig = euler_trig(eta[0], eta[1], 0.0)
    return ii_desired_body_acceleration_trig(prm, trig, eta, nu, eta_d, rate_d, acc_d)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def ii_desired_body_acceleration_trig(prm, tr, eta, nu, eta_d, rate_d, acc_d):
    """:func:`ii_desired_body_acceleration` with ``tr = euler_trig(η2)`` precomputed."""
    ed = euler_rates_trig(tr, nu[0], nu[1], nu[2])
    e1_0, e1_1, e1_2 = eta[0] - eta_d[0], eta[1] - eta_d[1], eta[2] - eta_d[2]
    e2_0, e2_1, e2_2 = ed[0] - rate_d[0], ed[1] - rate_d[1], ed[2] - rate_d[2]
    a0 = acc_d[0] - (prm[_GA] + prm[_MU]) * e2_0 - prm[_GA] * prm[_MU] * e1_0
    a1 = acc_d[1] - (prm[_GA + 1] + prm[_MU + 1]) * e2_1 - prm[_GA + 1] * prm[_MU + 1] * e1_1
    a2 = acc_d[2] - (prm[_GA + 2] + prm[_MU + 2]) * e2_2 - prm[_GA + 2] * prm[_MU + 2] * e1_2
    jd = euler_rate_matrix_dot_times_trig(tr, ed[0], ed[1], nu[0], nu[1], nu[2])
    nd = body_rates_from_euler_rates_trig(tr, a0 - jd[0], a1 - jd[1], a2 - jd[2])
    z = (e2_0 + prm[_MU] * e1_0, e2_1 + prm[_MU + 1] * e1_1, e2_2 + prm[_MU + 2] * e1_2)
    return nd, z


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def inertial_compensation(prm, nu):
    """ν2 × I_M ν2 + k_r ν2 with the nominal parameters (the Ω-free part of the cancelling term)."""
    ix, iy, iz, kr = prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ], prm[_NOM + I_KR]
    p, q, r = nu
    return ((iz - iy) * q * r + kr * p, (ix - iz) * p * r + kr * q, (iy - ix) * p * q + kr * r)


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_torque(prm, eta, nu, eta_d, rate_d, acc_d):
    """τ of SPEC 3.5A without the gyroscopic term I_R(ν2×e3)Ω; also returns z."""
    return ii_torque_trig(prm, euler_trig(eta[0], eta[1], 0.0), eta, nu, eta_d, rate_d, acc_d)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def ii_torque_trig(prm, tr, eta, nu, eta_d, rate_d, acc_d):
    """:func:`ii_torque` with ``tr = euler_trig(η2)`` precomputed."""
    nd, z = ii_desired_body_acceleration_trig(prm, tr, eta, nu, eta_d, rate_d, acc_d)
    c = inertial_compensation(prm, nu)
    tau = (prm[_NOM + I_IX] * nd[0] + c[0], prm[_NOM + I_IY] * nd[1] + c[1], prm[_NOM + I_IZ] * nd[2] + c[2])
    return tau, z

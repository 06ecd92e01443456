"""Command-filtered backstepping attitude control, (5.20)-(5.32) corrected.

See docs/model.md, Command-filtered backstepping.

::

    Z1 = η2 − η2d,  Z2 = ν2 − ν2d,  Z̄1 = Z1 − ε
    ν2v = J2⁻¹(η2)(X2 − Γ1 Z1)                     (5.23)
    ν̇2d = −T(ν2d − ν2v)                           (5.24) command filter
    ε̇   = −Γ1 ε + J2(η2)(ν2d − ν2v)                (5.25) compensated tracking error
    τ = ν2×I_Mν2 + I_R(ν2×e3)Ω + k_rν2 − I_M T ν2d + I_M T J2⁻¹ X2
        − I_M T J2⁻¹ Γ1 Z1 − I_M J2ᵀ Z̄1 − I_M Γ2 Z2                 (5.32), J → J2

Identities: ``Z̄̇1 = −Γ1 Z̄1 + J2 Z2`` and ``V̇2 = −Z̄1ᵀΓ1Z̄1 − Z2ᵀΓ2Z2``.
States ``ν2d, ε`` start at zero (docs/model.md, Initial states).
"""

from __future__ import annotations

from numba import njit

from ...sim.blocks import Param, Quantity, index
from ..model import (
    body_rates_from_euler_rates_trig,
    euler_rate_matrix_transpose_times_trig,
    euler_rates_trig,
    euler_trig,
)
from ..params import PI
from .ii import inertial_compensation
from .interface import ZERO_AUX

GAINS = (
    Param("Gamma1", "1/s", "attitude-error gain Γ1 per axis", "(5.23)", 3, (6.0, 6.0, 6.0), "positive"),
    Param("Gamma2", "1/s", "body-rate-error gain Γ2 per axis", "(5.32)", 3, (20.0, 20.0, 20.0), "positive"),
    Param("T", "1/s", "command-filter bandwidth T per axis", "(5.24)", 3, (50.0, 50.0, 50.0), "positive"),
)
LOGS = (
    Quantity("nu2d_p", "rad/s", "filtered virtual body rate ν2d, p", "(5.24)"),
    Quantity("nu2d_q", "rad/s", "filtered virtual body rate ν2d, q", "(5.24)"),
    Quantity("nu2d_r", "rad/s", "filtered virtual body rate ν2d, r", "(5.24)"),
    Quantity("eps_phi", "rad", "compensated tracking error ε, phi", "(5.25)"),
    Quantity("eps_theta", "rad", "compensated tracking error ε, theta", "(5.25)"),
    Quantity("eps_psi", "rad", "compensated tracking error ε, psi", "(5.25)"),
)
STATES = LOGS
#: Offsets within the gains view.
G = index("BacksteppingGains", ((p.name, p.size) for p in GAINS))


@njit(cache=True, error_model="numpy", _nrt=False)
def torque(g, nom, eta, nu, eta_d, rate_d, nu_d, eps):
    """τ of (5.32) without the gyroscopic term, and the derivatives (ν̇2d, ε̇)."""
    return torque_trig(g, nom, euler_trig(eta[0], eta[1], 0.0), eta, nu, eta_d, rate_d, nu_d, eps)


@njit(cache=True, error_model="numpy", _nrt=False)
def torque_trig(g, nom, tr, eta, nu, eta_d, rate_d, nu_d, eps):
    """:func:`torque` with ``tr = euler_trig(η2)`` precomputed."""
    z1 = (eta[0] - eta_d[0], eta[1] - eta_d[1], eta[2] - eta_d[2])
    nu_v = body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - g[G.Gamma1] * z1[0],
        rate_d[1] - g[G.Gamma1 + 1] * z1[1],
        rate_d[2] - g[G.Gamma1 + 2] * z1[2],
    )
    diff = (nu_d[0] - nu_v[0], nu_d[1] - nu_v[1], nu_d[2] - nu_v[2])
    nu_d_dot = (-g[G.T] * diff[0], -g[G.T + 1] * diff[1], -g[G.T + 2] * diff[2])
    jd = euler_rates_trig(tr, diff[0], diff[1], diff[2])
    eps_dot = (
        -g[G.Gamma1] * eps[0] + jd[0],
        -g[G.Gamma1 + 1] * eps[1] + jd[1],
        -g[G.Gamma1 + 2] * eps[2] + jd[2],
    )
    zb = (z1[0] - eps[0], z1[1] - eps[1], z1[2] - eps[2])
    jt = euler_rate_matrix_transpose_times_trig(tr, zb[0], zb[1], zb[2])
    c = inertial_compensation(nom, nu)
    inert = (nom[PI.I_x], nom[PI.I_y], nom[PI.I_z])
    t0 = inert[0] * (nu_d_dot[0] - jt[0] - g[G.Gamma2] * (nu[0] - nu_d[0])) + c[0]
    t1 = inert[1] * (nu_d_dot[1] - jt[1] - g[G.Gamma2 + 1] * (nu[1] - nu_d[1])) + c[1]
    t2 = inert[2] * (nu_d_dot[2] - jt[2] - g[G.Gamma2 + 2] * (nu[2] - nu_d[2])) + c[2]
    return (t0, t1, t2), nu_d_dot, eps_dot


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0; writes ν̇2d and ε̇."""
    nd = (xc[0], xc[1], xc[2])
    ep = (xc[3], xc[4], xc[5])
    tau0, nd_dot, ep_dot = torque_trig(g, nom, att.trig, att.eta, att.nu, att.eta_d, att.rate_d, nd, ep)
    dxc[0], dxc[1], dxc[2] = nd_dot
    dxc[3], dxc[4], dxc[5] = ep_dot
    return tau0, ZERO_AUX


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots ν2d, ε."""
    for i in range(6):
        out[i] = xc[i]

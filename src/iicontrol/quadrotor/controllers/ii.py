"""I&I attitude control in Euler coordinates (``ii``, default) (docs/model.md, Euler-coordinate I&I law).

Same target and off-manifold dynamics as the thesis's (5.13)-(5.19), but exact
in the Euler angles, so the measured attitude is fed back (docs/errata.md)::

    η̇2 = J2(η2)ν2,  e1 = η2 − η2d,  e2 = η̇2 − X2,  z = e2 + μ e1
    a_des   = Ẋ2 − γ z − μ e2 = Ẋ2 − (γ+μ) e2 − γμ e1
    ν̇2,des = J2⁻¹(η2)(a_des − J̇2(η2, η̇2) ν2)
    τ = I_M ν̇2,des + ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2      (corrected (5.18))

Closed loop on the exact model: ``ż = −γ z`` and ``ë1 + (γ+μ) ė1 + γμ e1 = 0``.
The Ω-dependent term is added by the engine (it solves for Ω, docs/model.md, Net rotor
speed inside the controllers); :func:`torque` returns the rest.
"""

from __future__ import annotations

from numba import njit

from ...sim.blocks import Param, Quantity, index
from ..model import (
    body_rates_from_euler_rates_trig,
    euler_rate_matrix_dot_times_trig,
    euler_rates_trig,
    euler_trig,
)
from ..params import PI
from .interface import ZERO3

GAINS = (
    Param("mu", "1/s", "manifold gain μ per axis (z = e2 + μ e1)", "(5.13)", 3, (8.0, 8.0, 8.0), "positive"),
    Param("gamma", "1/s", "off-manifold decay rate γ per axis (ż = −γ z)", "(5.17)", 3, (20.0, 20.0, 20.0),
          "positive"),
)  # fmt: skip
STATES: tuple[Quantity, ...] = ()
LOGS = (
    Quantity("z_phi", "rad/s", "off-manifold coordinate z, roll", "(5.13)"),
    Quantity("z_theta", "rad/s", "off-manifold coordinate z, pitch", "(5.13)"),
    Quantity("z_psi", "rad/s", "off-manifold coordinate z, yaw", "(5.13)"),
)
#: Offsets within the gains view.
G = index("IIGains", ((p.name, p.size) for p in GAINS))


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def desired_body_acceleration_trig(g, tr, eta, nu, eta_d, rate_d, acc_d):
    """ν̇2,des and the off-manifold coordinate z (both 3-tuples), with ``tr = euler_trig(η2)``.

    ``g`` is a gains view whose first entries are :data:`GAINS` (offsets :data:`G`).
    """
    ed = euler_rates_trig(tr, nu[0], nu[1], nu[2])
    e1_0, e1_1, e1_2 = eta[0] - eta_d[0], eta[1] - eta_d[1], eta[2] - eta_d[2]
    e2_0, e2_1, e2_2 = ed[0] - rate_d[0], ed[1] - rate_d[1], ed[2] - rate_d[2]
    a0 = acc_d[0] - (g[G.gamma] + g[G.mu]) * e2_0 - g[G.gamma] * g[G.mu] * e1_0
    a1 = acc_d[1] - (g[G.gamma + 1] + g[G.mu + 1]) * e2_1 - g[G.gamma + 1] * g[G.mu + 1] * e1_1
    a2 = acc_d[2] - (g[G.gamma + 2] + g[G.mu + 2]) * e2_2 - g[G.gamma + 2] * g[G.mu + 2] * e1_2
    jd = euler_rate_matrix_dot_times_trig(tr, ed[0], ed[1], nu[0], nu[1], nu[2])
    nd = body_rates_from_euler_rates_trig(tr, a0 - jd[0], a1 - jd[1], a2 - jd[2])
    z = (e2_0 + g[G.mu] * e1_0, e2_1 + g[G.mu + 1] * e1_1, e2_2 + g[G.mu + 2] * e1_2)
    return nd, z


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def inertial_compensation(nom, nu):
    """ν2 × I_M ν2 + k_r ν2 with the nominal parameters (the Ω-free part of the cancelling term)."""
    ix, iy, iz, kr = nom[PI.I_x], nom[PI.I_y], nom[PI.I_z], nom[PI.k_r]
    p, q, r = nu
    return ((iz - iy) * q * r + kr * p, (ix - iz) * p * r + kr * q, (iy - ix) * p * q + kr * r)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def torque_trig(g, nom, tr, eta, nu, eta_d, rate_d, acc_d):
    """τ of the law without the gyroscopic term I_R(ν2×e3)Ω, and z; ``tr = euler_trig(η2)``."""
    nd, z = desired_body_acceleration_trig(g, tr, eta, nu, eta_d, rate_d, acc_d)
    c = inertial_compensation(nom, nu)
    tau = (nom[PI.I_x] * nd[0] + c[0], nom[PI.I_y] * nd[1] + c[1], nom[PI.I_z] * nd[2] + c[2])
    return tau, z


@njit(cache=True, error_model="numpy", _nrt=False)
def torque(g, nom, eta, nu, eta_d, rate_d, acc_d):
    """:func:`torque_trig` from the Euler angles (for Python callers and tests)."""
    return torque_trig(g, nom, euler_trig(eta[0], eta[1], 0.0), eta, nu, eta_d, rate_d, acc_d)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0 and ``aux = (z, 0, 0, 0)``."""
    tau0, z = torque_trig(g, nom, att.trig, att.eta, att.nu, att.eta_d, att.rate_d, att.acc_d)
    return tau0, (z, ZERO3, ZERO3, ZERO3)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots z_phi, z_theta, z_psi."""
    z = aux[0]
    for a in range(3):
        out[a] = z[a]

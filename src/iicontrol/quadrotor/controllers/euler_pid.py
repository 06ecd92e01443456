"""Euler-angle PID attitude control with computed-torque feed-forward (``euler-pid``).

The worked example of docs/extending.md.

With ``e = η2 − η2d``, ``ė = J2(η2) ν2 − η̇2d*`` and the integral state ``s = ∫ e dt``::

    a    = η̈2d* − K_D ė − K_P e − K_I s                           desired Euler-angle acceleration
    τ    = I_M J2⁻¹(η2)(a − J̇2(η2, η̇2) ν2) + ν2 × I_M ν2 + k_r ν2 + I_R (ν2 × e3) Ω
    ṡ    = e,   s(0) = 0

(the Ω term is added by the engine: ``gyroscopic=True`` in the registry). On the exact model
(nominal = true parameters, exact measurements) ``η̈2 = a``, so with the analytic attitude
reference (exact η̇2d, η̈2d) each axis obeys the designed dynamics

    e⃛ + K_D ë + K_P ė + K_I e = 0      (characteristic polynomial s³ + K_D s² + K_P s + K_I),

a triple pole at −10 rad/s with the defaults. It uses the model of docs/model.md, Quadrotor
plant ((4.5), (4.14)); it is not one of the thesis's laws.
"""

from __future__ import annotations

from numba import njit

from ...sim.blocks import Param, Quantity, index
from ..model import body_rates_from_euler_rates_trig, euler_rate_matrix_dot_times_trig, euler_rates_trig
from ..params import PI
from .interface import ZERO3

GAINS = (
    Param("kp_att", "1/s^2", "proportional gain K_P of the Euler-angle error per axis", "", 3, (300.0,) * 3,
          "positive"),
    Param("kd_att", "1/s", "derivative gain K_D of the Euler-angle error per axis", "", 3, (30.0,) * 3, "positive"),
    Param("ki_att", "1/s^3", "integral gain K_I of the Euler-angle error per axis", "", 3, (1000.0,) * 3,
          "nonnegative"),
)  # fmt: skip
_AXES = ("phi", "theta", "psi")
STATES = tuple(Quantity(f"int_e_{a}", "rad s", f"integral of the attitude error, {a}") for a in _AXES)
LOGS = STATES + tuple(Quantity(f"e_{a}", "rad", f"attitude error η2 − η2d, {a}") for a in _AXES)
#: Offsets within the gains view.
G = index("EulerPIDGains", ((p.name, p.size) for p in GAINS))


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0 (without the Ω term); writes ṡ = e; ``aux = (e, 0, 0, 0)``."""
    tr, eta, nu, eta_d = att.trig, att.eta, att.nu, att.eta_d
    ed = euler_rates_trig(tr, nu[0], nu[1], nu[2])  # η̇2 = J2 ν2
    e = (eta[0] - eta_d[0], eta[1] - eta_d[1], eta[2] - eta_d[2])
    e_dot = (ed[0] - att.rate_d[0], ed[1] - att.rate_d[1], ed[2] - att.rate_d[2])
    a0 = att.acc_d[0] - g[G.kd_att] * e_dot[0] - g[G.kp_att] * e[0] - g[G.ki_att] * xc[0]
    a1 = att.acc_d[1] - g[G.kd_att + 1] * e_dot[1] - g[G.kp_att + 1] * e[1] - g[G.ki_att + 1] * xc[1]
    a2 = att.acc_d[2] - g[G.kd_att + 2] * e_dot[2] - g[G.kp_att + 2] * e[2] - g[G.ki_att + 2] * xc[2]
    dxc[0], dxc[1], dxc[2] = e
    jd = euler_rate_matrix_dot_times_trig(tr, ed[0], ed[1], nu[0], nu[1], nu[2])
    nd = body_rates_from_euler_rates_trig(tr, a0 - jd[0], a1 - jd[1], a2 - jd[2])
    ix, iy, iz, kr = nom[PI.I_x], nom[PI.I_y], nom[PI.I_z], nom[PI.k_r]
    p, q, r = nu
    tau0 = (
        ix * nd[0] + (iz - iy) * q * r + kr * p,
        iy * nd[1] + (ix - iz) * p * r + kr * q,
        iz * nd[2] + (iy - ix) * p * q + kr * r,
    )
    return tau0, (e, ZERO3, ZERO3, ZERO3)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots ∫e (3) and e (3)."""
    for i in range(3):
        out[i] = xc[i]
        out[3 + i] = aux[0][i]

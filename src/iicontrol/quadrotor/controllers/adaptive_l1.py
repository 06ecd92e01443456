"""L1 adaptive attitude control, (7.21)-(7.34) corrected (``l1-adaptive``) (docs/model.md, L1 adaptive law).

With x = ν2, ω = I_M⁻¹ (known), A_m = −diag(a_i), B = I, Q = I, P = diag(1/(2a_i)), k_g = −A_m::

    x̂̇  = A_m x̂ + ω u_ad + θ̂ ‖x‖∞ + σ̂,            x̂(0) = x(0),  x̃ = x̂ − x
    θ̂̇  = Γ Proj(θ̂, −‖x‖∞ P x̃),   σ̂̇ = Γ Proj(σ̂, −P x̃)     (smooth Proj, corrected (3.27))
    u̇_ad = −k (ω u_ad + θ̂‖x‖∞ + σ̂ − k_g r)            (D(s) = 1/s; (7.34) in the time domain)
    r = J2⁻¹(η2)(X2 − K_η(η2 − η2d))                   desired body rate
    τ = u_ad

Controller state: (x̂, θ̂, σ̂, u_ad), 12 values. ``‖x‖∞`` is the instantaneous
sup-norm of the true (measured) state, used alike by predictor and law ((3.23), (7.24)).
"""

from __future__ import annotations

from numba import njit

from ...adaptive.projection import project3
from ...sim.blocks import Param, Quantity, index
from ..model import body_rates_from_euler_rates_trig
from ..params import PI
from .interface import ZERO3

GAINS = (
    Param("a", "1/s", "predictor poles a (A_m = −diag(a))", "", 3, (20.0, 20.0, 20.0), "positive"),
    Param("K_eta", "1/s", "attitude-error gain K_η of the desired body rate per axis", "", 3, (4.0, 4.0, 3.0),
          "positive"),
    Param("Gamma", "-", "adaptation gain Γ", "", 1, 1e4, "positive"),
    Param("k", "-", "filter gain k of C(s) = ωk/(s + ωk)", "(7.33)", 1, 2.0, "positive"),
    Param("theta_max", "-", "projection bound of θ̂", "(3.27)", 1, 50.0, "positive"),
    Param("sigma_max", "rad/s^2", "projection bound of σ̂", "(3.27)", 1, 200.0, "positive"),
    Param("eps", "-", "projection tolerance ε", "(3.27)", 1, 0.1, "positive"),
)  # fmt: skip
_AX = ("p", "q", "r")
STATES = (
    tuple(Quantity(f"x_hat_{a}", "rad/s", f"predicted body rate x̂, {a}", "(7.24)") for a in _AX)
    + tuple(Quantity(f"theta_{a}_hat", "-", f"estimate θ̂, {a}", "") for a in _AX)
    + tuple(Quantity(f"sigma_{a}_hat", "rad/s^2", f"estimate σ̂, {a}", "") for a in _AX)
    + tuple(Quantity(f"u_ad_{a}", "N m", f"adaptive control u_ad (the torque), {a}", "(7.34)") for a in _AX)
)
LOGS = (
    tuple(Quantity(f"pred_err_{a}", "rad/s", f"predictor error x̂ − x, {a}", "(7.25)") for a in _AX)
    + STATES[3:9]
    + tuple(Quantity(f"rate_ref_{a}", "rad/s", f"desired body rate r, {a}", "") for a in _AX)
)
#: Offsets within the gains view.
G = index("L1Gains", ((p.name, p.size) for p in GAINS))


@njit(cache=True, error_model="numpy", _nrt=False)
def l1_rate_reference_trig(g, tr, eta, eta_d, rate_d):
    """Desired body rate r = J2⁻¹(η2)(X2 − K_η(η2 − η2d)), with ``tr = euler_trig(η2)``."""
    return body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - g[G.K_eta] * (eta[0] - eta_d[0]),
        rate_d[1] - g[G.K_eta + 1] * (eta[1] - eta_d[1]),
        rate_d[2] - g[G.K_eta + 2] * (eta[2] - eta_d[2]),
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def l1_derivatives(g, nom, nu, xs, r):
    """Return the derivatives of (x̂, θ̂, σ̂, u_ad) and the predictor error x̃.

    Args:
        g: Gains view (offsets :data:`G`).
        nom: Nominal plant parameters.
        nu: Measured body rates x (3-tuple), rad/s.
        xs: Controller state array view of length 12 (x̂, θ̂, σ̂, u_ad).
        r: Desired body rate (3-tuple), rad/s.

    Returns:
        (x̂̇, θ̂̇, σ̂̇, u̇_ad, x̃), each a 3-tuple.

    """
    inert = (nom[PI.I_x], nom[PI.I_y], nom[PI.I_z])
    xn = max(abs(nu[0]), max(abs(nu[1]), abs(nu[2])))
    gam = g[G.Gamma]
    k = g[G.k]
    xt = (xs[0] - nu[0], xs[1] - nu[1], xs[2] - nu[2])
    pw = (0.5 / g[G.a], 0.5 / g[G.a + 1], 0.5 / g[G.a + 2])
    yt = project3(
        xs[3], xs[4], xs[5], -xn * pw[0] * xt[0], -xn * pw[1] * xt[1], -xn * pw[2] * xt[2], g[G.theta_max], g[G.eps]
    )
    ys = project3(xs[6], xs[7], xs[8], -pw[0] * xt[0], -pw[1] * xt[1], -pw[2] * xt[2], g[G.sigma_max], g[G.eps])
    drive0 = xs[9] / inert[0] + xs[3] * xn + xs[6]
    drive1 = xs[10] / inert[1] + xs[4] * xn + xs[7]
    drive2 = xs[11] / inert[2] + xs[5] * xn + xs[8]
    xhat_dot = (-g[G.a] * xs[0] + drive0, -g[G.a + 1] * xs[1] + drive1, -g[G.a + 2] * xs[2] + drive2)
    u_dot = (
        -k * (drive0 - g[G.a] * r[0]),
        -k * (drive1 - g[G.a + 1] * r[1]),
        -k * (drive2 - g[G.a + 2] * r[2]),
    )
    return (
        xhat_dot,
        (gam * yt[0], gam * yt[1], gam * yt[2]),
        (gam * ys[0], gam * ys[1], gam * ys[2]),
        u_dot,
        xt,
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0 = u_ad; writes the derivatives of (x̂, θ̂, σ̂, u_ad); ``aux = (x̃, r, 0, 0)``."""
    r_ref = l1_rate_reference_trig(g, att.trig, att.eta, att.eta_d, att.rate_d)
    xh_dot, th_dot, sg_dot, u_dot, xt = l1_derivatives(g, nom, att.nu, xc, r_ref)
    for a in range(3):
        dxc[a] = xh_dot[a]
        dxc[3 + a] = th_dot[a]
        dxc[6 + a] = sg_dot[a]
        dxc[9 + a] = u_dot[a]
    return (xc[9], xc[10], xc[11]), (xt, r_ref, ZERO3, ZERO3)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots x̃, θ̂, σ̂, r."""
    for a in range(3):
        out[a] = aux[0][a]
        out[3 + a] = xc[3 + a]
        out[6 + a] = xc[6 + a]
        out[9 + a] = aux[1][a]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def initial_state(g, nom, xc, eta, nu, X1):
    """Engine hook: x̂(0) = ν2(0); θ̂, σ̂, u_ad start at zero."""
    for a in range(3):
        xc[a] = nu[a]

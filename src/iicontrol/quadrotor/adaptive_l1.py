"""L1 adaptive attitude control, (7.21)-(7.34) corrected, SPEC 3.9 (``l1-adaptive``).

With x = ν2, ω = I_M⁻¹ (known), A_m = −diag(a_i), B = I, Q = I, P = diag(1/(2a_i)), k_g = −A_m::

    x̂̇  = A_m x̂ + ω u_ad + θ̂ ‖x‖∞ + σ̂,            x̂(0) = x(0),  x̃ = x̂ − x
    θ̂̇  = Γ Proj(θ̂, −‖x‖∞ P x̃),   σ̂̇ = Γ Proj(σ̂, −P x̃)     (smooth Proj, corrected (3.27))
    u̇_ad = −k (ω u_ad + θ̂‖x‖∞ + σ̂ − k_g r)            (D(s) = 1/s; (7.34) in the time domain)
    r = J2⁻¹(η2)(X2 − K_η(η2 − η2d))                   desired body rate
    τ = u_ad

Controller state: (x̂, θ̂, σ̂, u_ad), 12 values. ``‖x‖∞`` is the instantaneous
sup-norm of the true (measured) state, used alike by predictor and law (SPEC (3.23), (7.24)).
"""

from __future__ import annotations

from numba import njit

from ..adaptive.projection import project3
from .layout import P
from .model import I_IX, I_IY, I_IZ, body_rates_from_euler_rates_trig, euler_trig

_A = P["l1_a"]
_KE = P["l1_K_eta"]
_GAM = P["l1_Gamma"]
_K = P["l1_k"]
_TMAX = P["l1_theta_max"]
_SMAX = P["l1_sigma_max"]
_EPS = P["l1_eps"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def l1_rate_reference(prm, eta, eta_d, rate_d):
    """Desired body rate r = J2⁻¹(η2)(X2 − K_η(η2 − η2d)) (SPEC 3.9)."""
    return l1_rate_reference_trig(prm, euler_trig(eta[0], eta[1], 0.0), eta, eta_d, rate_d)


@njit(cache=True, error_model="numpy", _nrt=False)
def l1_rate_reference_trig(prm, tr, eta, eta_d, rate_d):
    """:func:`l1_rate_reference` with ``tr = euler_trig(η2)`` precomputed."""
    return body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - prm[_KE] * (eta[0] - eta_d[0]),
        rate_d[1] - prm[_KE + 1] * (eta[1] - eta_d[1]),
        rate_d[2] - prm[_KE + 2] * (eta[2] - eta_d[2]),
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def l1_derivatives(prm, nu, xs, r):
    """Return the derivatives of (x̂, θ̂, σ̂, u_ad) and the predictor error x̃.

    Args:
        prm: Parameter vector.
        nu: Measured body rates x (3-tuple), rad/s.
        xs: Controller state array view of length 12 (x̂, θ̂, σ̂, u_ad).
        r: Desired body rate (3-tuple), rad/s.

    Returns:
        (x̂̇, θ̂̇, σ̂̇, u̇_ad, x̃), each a 3-tuple.

    """
    inert = (prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ])
    xn = max(abs(nu[0]), max(abs(nu[1]), abs(nu[2])))
    gam = prm[_GAM]
    k = prm[_K]
    xt = (xs[0] - nu[0], xs[1] - nu[1], xs[2] - nu[2])
    pw = (0.5 / prm[_A], 0.5 / prm[_A + 1], 0.5 / prm[_A + 2])
    yt = project3(
        xs[3], xs[4], xs[5], -xn * pw[0] * xt[0], -xn * pw[1] * xt[1], -xn * pw[2] * xt[2], prm[_TMAX], prm[_EPS]
    )
    ys = project3(xs[6], xs[7], xs[8], -pw[0] * xt[0], -pw[1] * xt[1], -pw[2] * xt[2], prm[_SMAX], prm[_EPS])
    drive0 = xs[9] / inert[0] + xs[3] * xn + xs[6]
    drive1 = xs[10] / inert[1] + xs[4] * xn + xs[7]
    drive2 = xs[11] / inert[2] + xs[5] * xn + xs[8]
    xhat_dot = (-prm[_A] * xs[0] + drive0, -prm[_A + 1] * xs[1] + drive1, -prm[_A + 2] * xs[2] + drive2)
    u_dot = (
        -k * (drive0 - prm[_A] * r[0]),
        -k * (drive1 - prm[_A + 1] * r[1]),
        -k * (drive2 - prm[_A + 2] * r[2]),
    )
    return (
        xhat_dot,
        (gam * yt[0], gam * yt[1], gam * yt[2]),
        (gam * ys[0], gam * ys[1], gam * ys[2]),
        u_dot,
        xt,
    )

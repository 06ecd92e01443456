"""I&I adaptive attitude control, made implementable: SPEC 3.8, recommended instance (``ii-adaptive``).

The thesis's update laws use the true parameters (F15); this is the exactly
integrable alternative. Per body axis a ∈ {p, q, r} with rate ν_a and inertia I_a::

    ψ   = I_M⁻¹(−ν2×I_Mν2 − I_R,nom(ν2×e3)Ω)          nominal Euler + gyroscopic terms
    ϑ_a = (k_r,a, d_a),   φ_a(ν_a) = (−ν_a/I_a, 1)       drag + bias (unknown, constant)
    β_a = (−γ_a1 ν_a²/(2I_a), γ_a2 ν_a),   ∂β_a/∂ν_a = Γ_a φ_a
    τ_a = I_a (v_a − ψ_a − φ_aᵀ(θ̂_a + β_a))
    θ̂̇_a = −Γ_a φ_a ĥ_a,   ĥ_a = ψ_a + φ_aᵀ(θ̂_a + β_a) + τ_applied,a / I_a   (= v_a unsaturated)
    z_a = θ̂_a + β_a − ϑ_a:   ż_a = −Γ_a φ_a φ_aᵀ z_a,   V̇ = −2 Σ_a (φ_aᵀ z_a)²   (F14)

The target ``v`` is ν̇2,des of SPEC 3.5A (default) or the thesis-literal rate
target ``−K_B ν2 + K_F r`` with ``r = J2⁻¹(η2)(X2 − Γ_η(η2 − η2d))`` (SPEC section 2).
Controller state: θ̂ = (θ̂_kr,p, θ̂_kr,q, θ̂_kr,r, θ̂_d,p, θ̂_d,q, θ̂_d,r).
"""

from __future__ import annotations

from numba import njit

from .layout import P
from .model import I_IX, I_IY, I_IZ, body_rates_from_euler_rates_trig, euler_trig

_GK = P["adapt_gamma_kr"]
_GD = P["adapt_gamma_d"]
_KB = P["K_B"]
_KF = P["K_F"]
_GE = P["Gamma_eta"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def rate_target(prm, eta, nu, eta_d, rate_d):
    """Thesis-literal first-order rate target ``v = −K_B ν2 + K_F r`` (SPEC section 2, (7.7)-(7.8))."""
    return rate_target_trig(prm, euler_trig(eta[0], eta[1], 0.0), eta, nu, eta_d, rate_d)


@njit(cache=True, error_model="numpy", _nrt=False)
def rate_target_trig(prm, tr, eta, nu, eta_d, rate_d):
    """:func:`rate_target` with ``tr = euler_trig(η2)`` precomputed."""
    r = body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - prm[_GE] * (eta[0] - eta_d[0]),
        rate_d[1] - prm[_GE + 1] * (eta[1] - eta_d[1]),
        rate_d[2] - prm[_GE + 2] * (eta[2] - eta_d[2]),
    )
    return (
        -prm[_KB] * nu[0] + prm[_KF] * r[0],
        -prm[_KB + 1] * nu[1] + prm[_KF + 1] * r[1],
        -prm[_KB + 2] * nu[2] + prm[_KF + 2] * r[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_estimates(prm, nu, theta_hat):
    """θ̂ + β per axis: returns (k̂_r per axis, d̂ per axis) as two 3-tuples."""
    inert = (prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ])
    kr = (
        theta_hat[0] - prm[_GK] * nu[0] * nu[0] / (2.0 * inert[0]),
        theta_hat[1] - prm[_GK + 1] * nu[1] * nu[1] / (2.0 * inert[1]),
        theta_hat[2] - prm[_GK + 2] * nu[2] * nu[2] / (2.0 * inert[2]),
    )
    d = (theta_hat[3] + prm[_GD] * nu[0], theta_hat[4] + prm[_GD + 1] * nu[1], theta_hat[5] + prm[_GD + 2] * nu[2])
    return kr, d


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_torque(prm, nu, v, cross, est_kr, est_d):
    """τ_a = I_a(v_a − ψ_a − φ_aᵀ est_a) without the gyroscopic part of ψ.

    Args:
        prm: Parameter vector.
        nu: Body rates (3-tuple), rad/s.
        v: Target angular acceleration (3-tuple), rad/s².
        cross: ν2 × I_M ν2 with nominal inertias (3-tuple), N·m.
        est_kr: θ̂ + β, drag components (3-tuple).
        est_d: θ̂ + β, bias components (3-tuple), rad/s².

    """
    inert = (prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ])
    return (
        inert[0] * (v[0] - est_d[0]) + cross[0] + est_kr[0] * nu[0],
        inert[1] * (v[1] - est_d[1]) + cross[1] + est_kr[1] * nu[1],
        inert[2] * (v[2] - est_d[2]) + cross[2] + est_kr[2] * nu[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_update(prm, nu, h_hat):
    """θ̂̇ = −Γ_a φ_a ĥ_a per axis: returns the 6 derivatives (drag p,q,r; bias p,q,r)."""
    inert = (prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ])
    return (
        prm[_GK] * nu[0] / inert[0] * h_hat[0],
        prm[_GK + 1] * nu[1] / inert[1] * h_hat[1],
        prm[_GK + 2] * nu[2] / inert[2] * h_hat[2],
        -prm[_GD] * h_hat[0],
        -prm[_GD + 1] * h_hat[1],
        -prm[_GD + 2] * h_hat[2],
    )

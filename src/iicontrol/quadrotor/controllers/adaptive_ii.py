"""I&I adaptive attitude control, made implementable (``ii-adaptive``) (docs/model.md, I&I adaptive law).

The thesis's update laws use the true parameters (docs/errata.md); this is the exactly
integrable alternative. Per body axis a ∈ {p, q, r} with rate ν_a and inertia I_a::

    ψ   = I_M⁻¹(−ν2×I_Mν2 − I_R,nom(ν2×e3)Ω)          nominal Euler + gyroscopic terms
    ϑ_a = (k_r,a, d_a),   φ_a(ν_a) = (−ν_a/I_a, 1)       drag + bias (unknown, constant)
    β_a = (−γ_a1 ν_a²/(2I_a), γ_a2 ν_a),   ∂β_a/∂ν_a = Γ_a φ_a
    τ_a = I_a (v_a − ψ_a − φ_aᵀ(θ̂_a + β_a))
    θ̂̇_a = −Γ_a φ_a ĥ_a,   ĥ_a = ψ_a + φ_aᵀ(θ̂_a + β_a) + τ_applied,a / I_a   (= v_a unsaturated)
    z_a = θ̂_a + β_a − ϑ_a:   ż_a = −Γ_a φ_a φ_aᵀ z_a,   V̇ = −2 Σ_a (φ_aᵀ z_a)²

The target ``v`` is ν̇2,des of the ``ii`` law (default) or the thesis-literal rate
target ``−K_B ν2 + K_F r`` with ``r = J2⁻¹(η2)(X2 − Γ_η(η2 − η2d))`` ((7.7)-(7.8)).
Controller state: θ̂ = (θ̂_kr,p, θ̂_kr,q, θ̂_kr,r, θ̂_d,p, θ̂_d,q, θ̂_d,r).
"""

from __future__ import annotations

from enum import IntEnum

from numba import njit

from ...sim.blocks import Param, Quantity, index
from ..model import body_rates_from_euler_rates_trig, mixer
from ..params import PI
from . import ii


class Target(IntEnum):
    """Target angular acceleration v of the adaptive law."""

    II = 0  # ν̇2,des of the ``ii`` law
    RATE = 1  # thesis-literal first-order rate target (7.7)-(7.8)


#: ``ii``'s gains first (its law computes the default target from them), then the adaptive law's.
GAINS = ii.GAINS + (
    Param("target", "-", "target v: ν̇2,des of the ii law, or the rate target −K_B ν2 + K_F r", "(7.7)",
          default="ii", choices=("ii", "rate")),
    Param("gamma_kr", "-", "adaptation gain of the drag estimates per axis", "(7.9)", 3, (2e-3, 2e-3, 2e-3),
          "nonnegative"),
    Param("gamma_d", "-", "adaptation gain of the bias estimates per axis", "(7.9)", 3, (50.0, 50.0, 50.0),
          "nonnegative"),
    Param("K_B", "1/s", "rate-target damping K_B per axis", "(7.7)", 3, (40.0, 40.0, 40.0), "positive"),
    Param("K_F", "1/s", "rate-target feed-forward K_F per axis", "(7.7)", 3, (40.0, 40.0, 40.0), "positive"),
    Param("Gamma_eta", "1/s", "attitude-error gain Γ_η of the rate target per axis", "(7.8)", 3,
          (5.0, 5.0, 5.0), "positive"),
)  # fmt: skip
G = index("IIAdaptiveGains", ((p.name, p.size) for p in GAINS))
_AX = ("p", "q", "r")
STATES = tuple(
    Quantity(f"theta_kr_{a}_hat", "N m s/rad", f"drag estimate state θ̂_kr, {a}", "(7.9)") for a in _AX
) + tuple(Quantity(f"theta_d_{a}_hat", "rad/s^2", f"bias estimate state θ̂_d, {a}", "(7.9)") for a in _AX)
LOGS = (
    STATES
    + tuple(Quantity(f"k_r_{a}_hat", "N m s/rad", f"drag estimate θ̂_kr + β, {a}", "(7.13)") for a in _AX)
    + tuple(Quantity(f"d_{a}_hat", "rad/s^2", f"bias estimate θ̂_d + β, {a}", "(7.13)") for a in _AX)
)


@njit(cache=True, error_model="numpy", _nrt=False)
def rate_target_trig(g, tr, eta, nu, eta_d, rate_d):
    """Thesis-literal first-order rate target ``v = −K_B ν2 + K_F r`` ((7.7)-(7.8)), ``tr = euler_trig(η2)``."""
    r = body_rates_from_euler_rates_trig(
        tr,
        rate_d[0] - g[G.Gamma_eta] * (eta[0] - eta_d[0]),
        rate_d[1] - g[G.Gamma_eta + 1] * (eta[1] - eta_d[1]),
        rate_d[2] - g[G.Gamma_eta + 2] * (eta[2] - eta_d[2]),
    )
    return (
        -g[G.K_B] * nu[0] + g[G.K_F] * r[0],
        -g[G.K_B + 1] * nu[1] + g[G.K_F + 1] * r[1],
        -g[G.K_B + 2] * nu[2] + g[G.K_F + 2] * r[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_estimates(g, nom, nu, theta_hat):
    """θ̂ + β per axis: returns (k̂_r per axis, d̂ per axis) as two 3-tuples."""
    inert = (nom[PI.I_x], nom[PI.I_y], nom[PI.I_z])
    kr = (
        theta_hat[0] - g[G.gamma_kr] * nu[0] * nu[0] / (2.0 * inert[0]),
        theta_hat[1] - g[G.gamma_kr + 1] * nu[1] * nu[1] / (2.0 * inert[1]),
        theta_hat[2] - g[G.gamma_kr + 2] * nu[2] * nu[2] / (2.0 * inert[2]),
    )
    d = (
        theta_hat[3] + g[G.gamma_d] * nu[0],
        theta_hat[4] + g[G.gamma_d + 1] * nu[1],
        theta_hat[5] + g[G.gamma_d + 2] * nu[2],
    )
    return kr, d


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_torque(nom, nu, v, cross, est_kr, est_d):
    """τ_a = I_a(v_a − ψ_a − φ_aᵀ est_a) without the gyroscopic part of ψ.

    Args:
        nom: Nominal plant parameters.
        nu: Body rates (3-tuple), rad/s.
        v: Target angular acceleration (3-tuple), rad/s².
        cross: ν2 × I_M ν2 with nominal inertias (3-tuple), N·m.
        est_kr: θ̂ + β, drag components (3-tuple).
        est_d: θ̂ + β, bias components (3-tuple), rad/s².

    """
    inert = (nom[PI.I_x], nom[PI.I_y], nom[PI.I_z])
    return (
        inert[0] * (v[0] - est_d[0]) + cross[0] + est_kr[0] * nu[0],
        inert[1] * (v[1] - est_d[1]) + cross[1] + est_kr[1] * nu[1],
        inert[2] * (v[2] - est_d[2]) + cross[2] + est_kr[2] * nu[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def adaptive_update(g, nom, nu, h_hat):
    """θ̂̇ = −Γ_a φ_a ĥ_a per axis: returns the 6 derivatives (drag p,q,r; bias p,q,r)."""
    inert = (nom[PI.I_x], nom[PI.I_y], nom[PI.I_z])
    return (
        g[G.gamma_kr] * nu[0] / inert[0] * h_hat[0],
        g[G.gamma_kr + 1] * nu[1] / inert[1] * h_hat[1],
        g[G.gamma_kr + 2] * nu[2] / inert[2] * h_hat[2],
        -g[G.gamma_d] * h_hat[0],
        -g[G.gamma_d + 1] * h_hat[1],
        -g[G.gamma_d + 2] * h_hat[2],
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0 and ``aux = (ν2 × I_M ν2, k̂_r, d̂, v)``; the update waits for the applied torque."""
    nu_m = att.nu
    if int(g[G.target]) == Target.RATE:
        v_tgt = rate_target_trig(g, att.trig, att.eta, nu_m, att.eta_d, att.rate_d)
    else:
        v_tgt, _z = ii.desired_body_acceleration_trig(g, att.trig, att.eta, nu_m, att.eta_d, att.rate_d, att.acc_d)
    ix, iy, iz = nom[PI.I_x], nom[PI.I_y], nom[PI.I_z]
    p_, q_, r_ = nu_m
    cross = ((iz - iy) * q_ * r_, (ix - iz) * p_ * r_, (iy - ix) * p_ * q_)
    est_kr, est_d = adaptive_estimates(g, nom, nu_m, xc)  # θ̂ = xc[0:6]
    tau0 = adaptive_torque(nom, nu_m, v_tgt, cross, est_kr, est_d)
    return tau0, (cross, est_kr, est_d, v_tgt)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def after_actuation(g, nom, xc, dxc, att, aux, act):
    """Engine hook: θ̂̇ from ĥ = ψ + φᵀ est + τ_applied/I with ψ = I⁻¹(−ν×Iν − I_R(ν×e3)Ω_c)."""
    cross, est_kr, est_d = aux[0], aux[1], aux[2]
    nu_m = att.nu
    f = act.f
    fa = mixer(f[0], f[1], f[2], f[3], nom[PI.l], nom[PI.c_d] / nom[PI.k])
    ix, iy, iz = nom[PI.I_x], nom[PI.I_y], nom[PI.I_z]
    ir_n = nom[PI.I_R]
    omega_c = act.omega_c
    h0 = (-cross[0] - ir_n * nu_m[1] * omega_c - est_kr[0] * nu_m[0] + fa[0]) / ix + est_d[0]
    h1 = (-cross[1] + ir_n * nu_m[0] * omega_c - est_kr[1] * nu_m[1] + fa[1]) / iy + est_d[1]
    h2 = (-cross[2] - est_kr[2] * nu_m[2] + fa[2]) / iz + est_d[2]
    upd = adaptive_update(g, nom, nu_m, (h0, h1, h2))
    for i in range(6):
        dxc[i] = upd[i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots θ̂ (6), k̂_r (3), d̂ (3)."""
    for i in range(6):
        out[i] = xc[i]
    for a in range(3):
        out[6 + a] = aux[1][a]
        out[9 + a] = aux[2][a]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def initial_state(g, nom, xc, eta, nu, X1):
    """Engine hook: θ̂(0) = ϑ_nom − β(ν2(0)) (drag: nominal k_r; bias: 0)."""
    for a in range(3):
        nu_a = nu[a]
        xc[a] = nom[PI.k_r] + g[G.gamma_kr + a] * nu_a * nu_a / (2.0 * nom[PI.I_x + a])
        xc[3 + a] = -g[G.gamma_d + a] * nu_a

"""Drilling L1 adaptive controller, thesis (8.20)-(8.28), corrected (docs/model.md, Drilling L1 adaptive law).

The input is normalised, ``ū = G F_pad`` (docs/errata.md, chapter 8, (8.24): one Γ cannot
serve ω ≈ 1e-6 N⁻¹ and θ ≈ 1), so that ω = θ4 ∈ [1, 17.8]. With x = H,
A_m = −a_m, b0 = c0 = 1, P = 1/(2 a_m) (Q = 1) and k_g = a_m::

    x̂'  = −a_m x̂ + ω̂ ū + θ̂0 x + θ̂1 x(s−b) + θ̂2 x(s−d) + σ̂,     x̃ = x̂ − x      (8.23)
    θ̂0' = Γ Pr(θ̂0, −x̃ P x),  θ̂1' = Γ Pr(θ̂1, −x̃ P x(s−b)),  θ̂2' = Γ Pr(θ̂2, −x̃ P x(s−d))
    σ̂'  = Γ Pr(σ̂, −x̃ P),     ω̂' = Γ Pr(ω̂, −x̃ P ū)       (ω̂ kept in [ω_l, ω_u] > 0)    (8.24)
    ū'  = −k (η̂ − k_g r),   η̂ = ω̂ ū + θ̂0 x + θ̂1 x(s−b) + θ̂2 x(s−d) + σ̂               (8.26)
    F_pad = sat(ū / G)                                                                   (8.33)

``Pr`` is the smooth projection of the corrected (3.27) (docs/errata.md, chapter 3):
θ̂0, θ̂1, θ̂2 and σ̂ on balls of radius ``bounds[i]``, ω̂ on the interval
[ω_l, ω_u]. The true values are ω = θ4, θ0 = A0 + a_m, θ1 = A1, θ2 = A2 and
σ = (1 + C_f) V / b (the actuator-displacement term, unknown to this design).

The reference input ``k_g r`` is ``a_m H_ref`` (thesis (8.26), reference system
``H' = −a_m (H − H_ref)``, which lags, F20) or, with the exact reference law,
``a_m H_ref + H'_ref``. When the command saturates, ū is frozen in the outward
direction (anti-windup).
"""

from __future__ import annotations

from numba import njit

from ..adaptive.projection import project_interval, project_scalar


@njit(cache=True)
def l1_adaptive(H, H_b, H_d, xc, kg_r, a_m, P, k, Gamma, bounds, om_lo, om_hi, eps, G, F_max, dxc):
    """L1 law (docs/model.md, Drilling L1 adaptive law): applied force and controller derivatives.

    Args:
        H: x = H(s), m.
        H_b: x(s − b), m.
        H_d: x(s − d), m.
        xc: Controller state (x̂, θ̂0, θ̂1, θ̂2, σ̂, ω̂, ū), shape (7,).
        kg_r: Reference input k_g r (m⁻¹ · m).
        a_m: Reference-model pole a_m > 0, m⁻¹.
        P: Lyapunov solution 1/(2 a_m) for Q = 1 (8.25).
        k: Filter gain k > 0 of D(s) = 1/s (8.26).
        Gamma: Adaptation rate Γ.
        bounds: Projection radii of (θ̂0, θ̂1, θ̂2, σ̂), shape (4,).
        om_lo: Lower bound ω_l of ω̂.
        om_hi: Upper bound ω_u of ω̂.
        eps: Projection tolerance ε.
        G: Nominal input gain, N⁻¹.
        F_max: Actuator bound, N.
        dxc: Output, d(xc)/ds, shape (7,).

    Returns:
        The applied force F_pad, N.

    """
    x_hat = xc[0]
    ubar = xc[6]
    u_max = G * F_max
    u_app = ubar
    if u_app > u_max:
        u_app = u_max
    elif u_app < -u_max:
        u_app = -u_max
    eta = xc[5] * u_app + xc[1] * H + xc[2] * H_b + xc[3] * H_d + xc[4]
    x_til = x_hat - H
    dxc[0] = -a_m * x_hat + eta
    e = -x_til * P
    dxc[1] = Gamma * project_scalar(xc[1], e * H, bounds[0], eps)
    dxc[2] = Gamma * project_scalar(xc[2], e * H_b, bounds[1], eps)
    dxc[3] = Gamma * project_scalar(xc[3], e * H_d, bounds[2], eps)
    dxc[4] = Gamma * project_scalar(xc[4], e, bounds[3], eps)
    dxc[5] = Gamma * project_interval(xc[5], e * u_app, om_lo, om_hi, eps)
    du = -k * (eta - kg_r)
    if (ubar >= u_max and du > 0.0) or (ubar <= -u_max and du < 0.0):
        du = 0.0
    dxc[6] = du
    return u_app / G

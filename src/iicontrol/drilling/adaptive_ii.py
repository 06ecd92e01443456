"""Drilling I&I adaptive controller, thesis (8.3)-(8.13) made implementable (docs/model.md, Drilling I&I adaptive law).

The thesis's update laws (8.9) contain ``θ̂_j + β_j − z_j``, which is the true
θ_j (docs/errata.md, chapter 8), and its β's (8.10)-(8.11) are not functions of H alone
(erratum (8.10)/(8.11)). The implementable law with an exact z-identity is::

    φ   = (H, H_b − V, H_d, G u_f),       H_b = H(s − b), H_d = H(s − d)
    β   = (γ1 H²/2, γ2 H (H_b − V), γ3 H H_d, γ4 G u_f H),       est = θ̂ + β
    u_c = −(H/b + est1 H + est2 (H_b − V) + est3 H_d − v) / (G max(est4, θ4,min))   (8.12)
    u_f' = λ_u (sat(u_c) − u_f),          F_pad = u_f                               (actuator lag)
    ĥ   = H/b + φᵀ est
    θ̂'  = −Γ φ ĥ − (0, γ2 H (Ψ_b − V'), γ3 H Ψ_d, γ4 G H u_f')
    z   = est − θ :   z' = −Γ φ φᵀ z,   V_z = zᵀ Γ⁻¹ z,   V_z' = −2 (φᵀ z)²   (F21)

Ψ_b = Ψ(s − b) and Ψ_d = Ψ(s − d) are the derivatives of the delayed values
taken from the stored history (the derivative of its Hermite interpolant, which
is exactly the derivative of the H_b the integrator uses). β4 uses the applied,
lagged input u_f, which breaks the algebraic loop of (8.13) (erratum (8.13));
the floor θ4,min keeps the law non-singular. The actuator displacement V(s) of
(8.1) is a known input, so it enters the regressor φ2 (docs/errata.md, chapter 8).
Saturation |u_c| ≤ F_pad,max (8.33) is applied before the lag, so u_f never
leaves the bound.

Target dynamics (reference law): ``v = −K(H − H_ref) + H'_ref`` (default, exact
tracking ``e' = −K e``, F18) or the thesis-literal ``v = −K H + K H_ref`` ((8.5)
with ``K_r r = K H_ref``, which lags; F20).
"""

from __future__ import annotations

from numba import njit

REFERENCE_LAWS = ("exact", "literal")
"""Reference laws by name; the index is the integer code used in the kernels."""


@njit(cache=True)
def target_rate(law, K, H, H_ref, Psi_ref):
    """Target dH/ds of (8.6): exact ``−K(H − H_ref) + H'_ref`` (law 0) or literal ``−K(H − H_ref)``."""
    if law == 0:
        return -K * (H - H_ref) + Psi_ref
    return -K * (H - H_ref)


@njit(cache=True)
def _sat(u, umax):
    if u > umax:
        return umax
    if u < -umax:
        return -umax
    return u


@njit(cache=True)
def known_parameter_control(H, H_b, H_d, V, v, a0, a1, a2, bu, F_max):
    """Certainty-equivalence law (8.5) with the true coefficients (the exact-knowledge baseline).

    Returns ``F_pad = −(A0 H + A1 (H_b − V) + A2 H_d − v)/B_u``, saturated at ±F_max, so
    that ``dH/ds = v`` exactly (F18).
    """
    return _sat(-(a0 * H + a1 * (H_b - V) + a2 * H_d - v) / bu, F_max)


@njit(cache=True)
def ii_adaptive(H, H_b, H_d, Psi_b, Psi_d, V, V_dot, xc, v, b, G, gamma, lam_u, th4_min, F_max, dxc, est):
    """I&I adaptive law (docs/model.md, Drilling I&I adaptive law): control, controller derivatives and estimates.

    Args:
        H: Lateral displacement H(s), m.
        H_b: H(s − b), m.
        H_d: H(s − d), m.
        Psi_b: Ψ(s − b) from the stored history, rad.
        Psi_d: Ψ(s − d) from the stored history, rad.
        V: Actuator displacement V(s), m.
        V_dot: dV/ds.
        xc: Controller state (θ̂1, θ̂2, θ̂3, θ̂4, u_f), shape (5,).
        v: Target rate from :func:`target_rate`.
        b: Lower-stabiliser distance, m.
        G: Nominal input gain, N⁻¹.
        gamma: Adaptation gains (γ1, γ2, γ3, γ4), shape (4,).
        lam_u: Actuator-lag bandwidth λ_u, m⁻¹.
        th4_min: Floor θ4,min on est4 in the control law.
        F_max: Saturation of the command, N.
        dxc: Output, d(xc)/ds, shape (5,).
        est: Output, est = θ̂ + β, shape (4,).

    Returns:
        The applied force F_pad = u_f, N.

    """
    u_f = xc[4]
    phi2 = H_b - V
    gu = G * u_f
    est[0] = xc[0] + gamma[0] * H * H * 0.5
    est[1] = xc[1] + gamma[1] * H * phi2
    est[2] = xc[2] + gamma[2] * H * H_d
    est[3] = xc[3] + gamma[3] * gu * H
    den = est[3]
    if den < th4_min:
        den = th4_min
    u_c = -(H / b + est[0] * H + est[1] * phi2 + est[2] * H_d - v) / (G * den)
    u_c = _sat(u_c, F_max)
    du = lam_u * (u_c - u_f)
    h_hat = H / b + est[0] * H + est[1] * phi2 + est[2] * H_d + est[3] * gu
    dxc[0] = -gamma[0] * H * h_hat
    dxc[1] = -gamma[1] * phi2 * h_hat - gamma[1] * H * (Psi_b - V_dot)
    dxc[2] = -gamma[2] * H_d * h_hat - gamma[2] * H * Psi_d
    dxc[3] = -gamma[3] * gu * h_hat - gamma[3] * G * H * du
    dxc[4] = du
    return u_f

"""I&I attitude control as printed in the thesis, (5.10)-(5.18), SPEC 3.5B (``ii-literal``).

Kept to reproduce the thesis; it never feeds back the measured attitude and so
leaves attitude offsets after an initial attitude error (SPEC erratum 11, F6)::

    ν2d = J2⁻¹(X1) X2,   ν̇2d = J2⁻¹(X1)(Ẋ2 − J̇2(X1, X2) ν2d)
    ẋ1 = ν2,   ẋ1d = ν2d,   e1 = x1 − x1d,   e2 = ν2 − ν2d
    τ = I_M(−γμ e1 − (γ+μ) e2 + ν̇2d) + ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2   (γ1 = γμ, erratum 3)

States ``x1, x1d`` with ``x1(0) = η2(0)``, ``x1d(0) = X1(0)``.
"""

from __future__ import annotations

from numba import njit

from .layout import P
from .attitude_ii import inertial_compensation
from .model import (
    I_IX,
    I_IY,
    I_IZ,
    body_rates_from_euler_rates_trig,
    euler_rate_matrix_dot_times_trig,
    euler_trig,
)

_MU = P["mu"]
_GA = P["gamma"]
_NOM = P["plant_nom"]


@njit(cache=True, error_model="numpy", _nrt=False)
def ii_literal_torque(prm, nu, x1, x1d, X1, X2, X2dot):
    """τ of SPEC 3.5B without the gyroscopic term; returns (τ, ν2d) (ν2d = ẋ1d)."""
    tr = euler_trig(X1[0], X1[1], 0.0)
    nu_d = body_rates_from_euler_rates_trig(tr, X2[0], X2[1], X2[2])
    jd = euler_rate_matrix_dot_times_trig(tr, X2[0], X2[1], nu_d[0], nu_d[1], nu_d[2])
    nu_d_dot = body_rates_from_euler_rates_trig(tr, X2dot[0] - jd[0], X2dot[1] - jd[1], X2dot[2] - jd[2])
    c = inertial_compensation(prm, nu)
    t0 = prm[_NOM + I_IX] * _axis_law(prm[_GA], prm[_MU], x1[0] - x1d[0], nu[0] - nu_d[0], nu_d_dot[0]) + c[0]
    t1 = prm[_NOM + I_IY] * _axis_law(prm[_GA + 1], prm[_MU + 1], x1[1] - x1d[1], nu[1] - nu_d[1], nu_d_dot[1])
    t2 = prm[_NOM + I_IZ] * _axis_law(prm[_GA + 2], prm[_MU + 2], x1[2] - x1d[2], nu[2] - nu_d[2], nu_d_dot[2])
    return (t0, t1 + c[1], t2 + c[2]), nu_d


@njit(cache=True, error_model="numpy", _nrt=False)
def _axis_law(gamma, mu, e1, e2, nu_d_dot):
    """−γμ e1 − (γ+μ) e2 + ν̇2d for one axis (corrected (5.18), γ1 = γμ)."""
    return -gamma * mu * e1 - (gamma + mu) * e2 + nu_d_dot

"""I&I attitude control as printed in the thesis, (5.10)-(5.18) (``ii-literal``) (docs/model.md, Literal I&I law).

Kept to reproduce the thesis; it never feeds back the measured attitude and so
leaves attitude offsets after an initial attitude error (docs/errata.md)::

    ν2d = J2⁻¹(X1) X2,   ν̇2d = J2⁻¹(X1)(Ẋ2 − J̇2(X1, X2) ν2d)
    ẋ1 = ν2,   ẋ1d = ν2d,   e1 = x1 − x1d,   e2 = ν2 − ν2d
    τ = I_M(−γμ e1 − (γ+μ) e2 + ν̇2d) + ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2   (γ1 = γμ)

States ``x1, x1d`` with ``x1(0) = η2(0)``, ``x1d(0) = X1(0)`` (docs/model.md, Initial states).
"""

from __future__ import annotations

from numba import njit

from ...sim.blocks import Quantity
from ...sim.views import block_view
from ..model import body_rates_from_euler_rates_trig, euler_rate_matrix_dot_times_trig, euler_trig
from ..params import PI
from .ii import GAINS, G, inertial_compensation
from .interface import ZERO_AUX

__all__ = ["GAINS", "LOGS", "STATES", "initial_state", "log", "output", "torque"]

_AXES = ("phi", "theta", "psi")
STATES = tuple(Quantity(f"x1_{a}", "rad", f"integrated body rate x1, {a}", "(5.10)") for a in _AXES) + tuple(
    Quantity(f"x1d_{a}", "rad", f"integrated desired body rate x1d, {a}", "(5.10)") for a in _AXES
)
LOGS = STATES


@njit(cache=True, error_model="numpy", _nrt=False)
def torque(g, nom, nu, x1, x1d, X1, X2, X2dot):
    """τ of the literal law without the gyroscopic term; returns (τ, ν2d) (ν2d = ẋ1d)."""
    tr = euler_trig(X1[0], X1[1], 0.0)
    nu_d = body_rates_from_euler_rates_trig(tr, X2[0], X2[1], X2[2])
    jd = euler_rate_matrix_dot_times_trig(tr, X2[0], X2[1], nu_d[0], nu_d[1], nu_d[2])
    nu_d_dot = body_rates_from_euler_rates_trig(tr, X2dot[0] - jd[0], X2dot[1] - jd[1], X2dot[2] - jd[2])
    c = inertial_compensation(nom, nu)
    t0 = nom[PI.I_x] * _axis_law(g[G.gamma], g[G.mu], x1[0] - x1d[0], nu[0] - nu_d[0], nu_d_dot[0]) + c[0]
    t1 = nom[PI.I_y] * _axis_law(g[G.gamma + 1], g[G.mu + 1], x1[1] - x1d[1], nu[1] - nu_d[1], nu_d_dot[1])
    t2 = nom[PI.I_z] * _axis_law(g[G.gamma + 2], g[G.mu + 2], x1[2] - x1d[2], nu[2] - nu_d[2], nu_d_dot[2])
    return (t0, t1 + c[1], t2 + c[2]), nu_d


@njit(cache=True, error_model="numpy", _nrt=False)
def _axis_law(gamma, mu, e1, e2, nu_d_dot):
    """−γμ e1 − (γ+μ) e2 + ν̇2d for one axis (corrected (5.18), γ1 = γμ)."""
    return -gamma * mu * e1 - (gamma + mu) * e2 + nu_d_dot


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: τ0; writes ẋ1 = ν2, ẋ1d = ν2d."""
    tau0, nu_d = torque(g, nom, att.nu, xc, block_view(xc, 3), att.X1, att.X2, att.X2dot)  # x1 = xc[0:3], x1d = xc[3:6]
    dxc[0], dxc[1], dxc[2] = att.nu
    dxc[3], dxc[4], dxc[5] = nu_d
    return tau0, ZERO_AUX


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log(xc, aux, out):
    """Engine hook: slots x1, x1d."""
    for i in range(6):
        out[i] = xc[i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def initial_state(g, nom, xc, eta, nu, X1):
    """Engine hook: x1(0) = η2(0), x1d(0) = X1(0)."""
    for a in range(3):
        xc[a] = eta[a]
        xc[3 + a] = X1[a]

"""The quadrotor L1 design condition ``‖G‖_L1 L < 1`` (thesis (7.21)-(7.22), as corrected in docs/errata.md).

Per axis ``G_a = H_a (C_a − 1)`` with ``H_a = 1/(s + a)`` (a = a_m) and
``C_a = (k/I_a)/(s + k/I_a)``; L is a Lipschitz bound (∞-norm) of
``f(ν2) = F(ν2, Ω) − A_m ν2`` over ``‖ν2‖∞ ≤ ρ``, ``|Ω| ≤ Ω_max``
(:func:`quadrotor_lipschitz`). :func:`l1_condition_for` evaluates it for the gains,
nominal inertias and uncertainty of a validated configuration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..adaptive.l1_norm import check_positive, first_order_l1_norm
from ..errors import ConfigError

GAUSS_CLIP = 3.0
"""``|w| <= 3`` in the bounded Gaussian process of :mod:`iicontrol.sim.signals`."""
DEFAULT_RATE_BOUND = 3.0
"""Default rate bound ρ, rad/s."""
DEFAULT_OMEGA_MAX = 400.0
"""Default bound on ``|Ω|``, rad/s (about twice the hover rotor speed)."""


def _interval(name: str, value: float | Sequence[float]) -> tuple[float, float]:
    if isinstance(value, (int, float)):
        v = float(value)
        return v, v
    lo, hi = (float(x) for x in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise ConfigError(f"{name}: expected a value or an interval 0 <= lo <= hi, got {value!r}")
    return lo, hi


def quadrotor_lipschitz(
    *,
    a: float = 20.0,
    inertia: Sequence[float] = (0.0069, 0.0069, 0.0129),
    k_r: float | Sequence[float] = 0.105,
    I_R: float | Sequence[float] = 3.36e-5,
    rho: float = 3.0,
    Omega_max: float = 400.0,
) -> dict[str, Any]:
    """∞-norm Lipschitz bound of ``f(ν2) = F(ν2, Ω) − A_m ν2`` on ``‖ν2‖∞ ≤ ρ`` (thesis (7.21)).

    ``F(ν2, Ω) = I_M⁻¹(−ν2 × I_M ν2 − I_R (ν2 × e3) Ω − k_r ν2)`` (4.14), A_m = −a I.
    The bound is ``L = max_i sup_box Σ_j |∂f_i/∂ν_j|`` (the mean-value theorem on
    the convex box), evaluated in closed form: the diagonal entries are the
    constants ``a − k_r/I_i`` (taken at the worse end of the k_r interval), and the
    off-diagonal ones are bounded by ``|I_j − I_k|/I_i · ρ`` and ``I_R Ω_max/I_i``.
    Ω is treated as an exogenous signal bounded by Ω_max (it depends on the
    control through the mixer). This is sharper than the bound ``a + k_r/I_x + …``,
    which adds |a| and |k_r/I_x| instead of taking |a − k_r/I_x|.

    Args:
        a: Reference-model pole a_m (A_m = −a I), 1/s.
        inertia: (I_x, I_y, I_z), kg m².
        k_r: Rotational drag, N m s (a value or an uncertainty interval).
        I_R: Rotor inertia, kg m² (a value or an interval).
        rho: Rate bound ρ, rad/s.
        Omega_max: Bound on |Ω| = |Ω1 − Ω2 + Ω3 − Ω4|, rad/s.

    Returns:
        ``{"L", "L_axes" (per row), "jacobian_bound" (3×3)}``.

    """
    a = check_positive("a", a)
    ix, iy, iz = (check_positive(f"inertia[{i}]", v) for i, v in enumerate(inertia))
    rho = check_positive("rho", rho)
    if not (Omega_max >= 0 and math.isfinite(Omega_max)):
        raise ConfigError(f"Omega_max: must be a finite number >= 0, got {Omega_max!r}")
    kr_lo, kr_hi = _interval("k_r", k_r)
    _, ir_hi = _interval("I_R", I_R)
    inert = (ix, iy, iz)
    jac = np.zeros((3, 3))
    for i in range(3):
        jac[i, i] = max(abs(a - kr_lo / inert[i]), abs(a - kr_hi / inert[i]))
    gyro = ir_hi * Omega_max
    # row p: ((I_y − I_z)/I_x) q r − I_R Ω q / I_x
    jac[0, 1] = abs(iy - iz) / ix * rho + gyro / ix
    jac[0, 2] = abs(iy - iz) / ix * rho
    # row q: ((I_z − I_x)/I_y) p r + I_R Ω p / I_y
    jac[1, 0] = abs(iz - ix) / iy * rho + gyro / iy
    jac[1, 2] = abs(iz - ix) / iy * rho
    # row r: ((I_x − I_y)/I_z) p q
    jac[2, 0] = abs(ix - iy) / iz * rho
    jac[2, 1] = abs(ix - iy) / iz * rho
    rows = jac.sum(axis=1)
    return {"L": float(rows.max()), "L_axes": rows.tolist(), "jacobian_bound": jac.tolist()}


def quadrotor_l1_condition(
    *,
    a: float = 20.0,
    k: float = 2.0,
    inertia: Sequence[float] = (0.0069, 0.0069, 0.0129),
    k_r: float | Sequence[float] = 0.105,
    I_R: float | Sequence[float] = 3.36e-5,
    rho: float = 3.0,
    Omega_max: float = 400.0,
) -> dict[str, Any]:
    """L1 design condition ``‖G‖_L1 L < 1`` of the quadrotor L1 inner loop (thesis (7.21)-(7.22)).

    Per axis ``G_a = H_a (C_a − 1)`` with ``H_a = 1/(s + a)`` and
    ``C_a = (k/I_a)/(s + k/I_a)`` (erratum (7.22): ω = I_M⁻¹ known). For the
    diagonal MIMO system the ∞-induced L1 norm is the largest axis norm.

    Args:
        a: a_m, 1/s (> 0).
        k: Filter gain k (> 0); the bandwidths are k/I_a.
        inertia: (I_x, I_y, I_z), kg m².
        k_r: Rotational drag (value or interval).
        I_R: Rotor inertia (value or interval).
        rho: Rate bound ρ, rad/s.
        Omega_max: Bound on |Ω|, rad/s.

    Returns:
        ``{"norms": {"p", "q", "r"}, "bandwidths", "norm", "L", "L_axes", "product", "satisfied", ...}``.

    Raises:
        ConfigError: On a non-positive a, k, inertia or ρ.

    """
    a = check_positive("a", a)
    k = check_positive("k", k)
    lip = quadrotor_lipschitz(a=a, inertia=inertia, k_r=k_r, I_R=I_R, rho=rho, Omega_max=Omega_max)
    bands = [k / float(i) for i in inertia]
    norms = [first_order_l1_norm(a, c) for c in bands]
    norm = max(norms)
    product = norm * lip["L"]
    return {
        "norms": dict(zip(("p", "q", "r"), norms, strict=True)),
        "bandwidths": dict(zip(("p", "q", "r"), bands, strict=True)),
        "norm": norm,
        "L": lip["L"],
        "L_axes": lip["L_axes"],
        "rho": float(rho),
        "Omega_max": float(Omega_max),
        "product": product,
        "satisfied": bool(product < 1.0),
    }


def parameter_interval(cfg: Any, name: str) -> tuple[float, float]:
    """Range ``[lo, hi]`` the true plant parameter ``name`` can take under ``cfg``'s uncertainty.

    sine: ``p0 (1 ± A)`` (relative) or ``p0 ± A``; gauss: amplitude times the clip
    bound 3 (the process is a convex combination of clipped samples); offset: the
    shifted value; none: ``p0``. Negative lower ends are clipped to 0.

    Args:
        cfg: Validated :class:`~iicontrol.quadrotor.config.QuadrotorConfig`.
        name: Plant parameter name (``k_r``, ``I_R``, ...).

    """
    p0 = float(getattr(cfg.plant, name))
    unc = cfg.uncertainty.get(name)
    if unc is None or unc.kind == "none":
        return p0, p0
    if unc.kind == "sine":
        dev = abs(unc.amplitude)
    elif unc.kind == "gauss":
        dev = GAUSS_CLIP * abs(unc.amplitude)
    else:
        v = p0 * (1.0 + unc.amplitude) if unc.relative else p0 + unc.amplitude
        return max(v, 0.0), max(v, 0.0)
    span = p0 * dev if unc.relative else dev
    return max(p0 - span, 0.0), p0 + span


def l1_condition_for(
    cfg: Any, *, rho: float = DEFAULT_RATE_BOUND, omega_max: float = DEFAULT_OMEGA_MAX
) -> dict[str, Any]:
    """Evaluate ``‖G‖_L1 L < 1`` for the L1 gains of a configuration (thesis (7.21)-(7.22)).

    Args:
        cfg: Validated quadrotor configuration (any controller; the L1 gains are read).
        rho: Rate bound ρ, rad/s.
        omega_max: Bound on ``|Ω|``, rad/s.

    Returns:
        The dict of :func:`quadrotor_l1_condition` for the axis pole ``a`` that gives the
        largest product (all equal in the shipped scenario), plus ``a``, ``k``,
        ``k_r_interval`` and ``I_R_interval``.

    """
    nominal = cfg.plant.params()._replace(**cfg.inner.nominal)
    inertia = (nominal.I_x, nominal.I_y, nominal.I_z)
    k_r = parameter_interval(cfg, "k_r")
    i_r = parameter_interval(cfg, "I_R")
    best: dict[str, Any] = {}
    for a in sorted(set(cfg.inner.a)):
        cond = quadrotor_l1_condition(
            a=a, k=cfg.inner.k, inertia=inertia, k_r=k_r, I_R=i_r, rho=rho, Omega_max=omega_max
        )
        if not best or cond["product"] > best["product"]:
            best = {**cond, "a": a}
    return {**best, "k": cfg.inner.k, "k_r_interval": list(k_r), "I_R_interval": list(i_r)}

"""L1-norm design tools of the L1 adaptive controllers: ‖G‖_L1, Lipschitz bounds, conditions.

For ``H(s) = 1/(s + a)`` and a first-order filter ``C(s) = c/(s + c)``,
``G(s) = H(s)(C(s) − 1) = −s/((s + a)(s + c))`` (thesis (3.29), (8.30)). Its
impulse response ``g(t) = (c e^{−ct} − a e^{−at})/(c − a)`` changes sign once,
at ``t* = ln(c/a)/(c − a)``, so (F16, SPEC erratum (8.35))::

    ‖G‖_L1 = ∫|g| dt = 2 (e^{−a t*} − e^{−c t*}) / (c − a)        (→ 2/(e a) as c → a)

:func:`l1_norm_numeric` integrates the impulse response of any stable LTI system
(``(num, den)``, a scipy ``lti``/``TransferFunction`` or a python-control
``TransferFunction``) and is used to cross-check the closed form.

Conditions evaluated here:

* quadrotor L1 (SPEC 3.9, erratum (7.21)-(7.22)): ``max_a ‖G_a‖_L1 · L < 1`` with
  a = a_m per axis, c = k/I_a, and L a Lipschitz bound (∞-norm) of
  ``f(ν2) = F(ν2, Ω) − A_m ν2`` over ``‖ν2‖∞ ≤ ρ``, |Ω| ≤ Ω_max (see
  :func:`quadrotor_lipschitz`);
* drilling L1 (8.29) as SPEC 6.8 binds it: ``max_{ω ∈ [ω_l, ω_u]} ‖G_ω‖_L1 ·
  (θmax,0 + θmax,1 + θmax,2) < 1`` with c = ω k, [ω_l, ω_u] the range of the true
  ω = θ4 over the parameter box and θmax,i the largest |θ_i| over that box.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError

THESIS_835_VALUE = 9.0181e-17
"""The value the thesis prints for (8.35); SPEC erratum (8.35) shows it is implausible."""


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a number > 0, got {value!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise ConfigError(f"{name}: must be a finite number > 0, got {value!r}")
    return v


def first_order_l1_norm(a: float, c: float) -> float:
    """Closed-form ‖H(C − 1)‖_L1 for H = 1/(s + a), C = c/(s + c) (F16).

    Args:
        a: Reference-model pole a > 0 (e.g. a_m), 1/unit of the independent variable.
        c: Filter bandwidth c > 0 (ω k).

    Returns:
        The L1 norm (unit of the independent variable).

    Raises:
        ConfigError: If a or c is not positive.

    """
    a = _positive("a", a)
    c = _positive("c", c)
    if abs(c - a) <= 1e-9 * max(a, c):
        return 2.0 / (math.e * a)
    t_star = math.log(c / a) / (c - a)
    return 2.0 * (math.exp(-a * t_star) - math.exp(-c * t_star)) / (c - a)


def _as_num_den(system: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(system, tuple) and len(system) == 2:
        num, den = system
    elif hasattr(system, "num") and hasattr(system, "den"):
        num, den = system.num, system.den
        # python-control keeps SISO data as [[array]]
        while isinstance(num, (list, tuple)) or (isinstance(num, np.ndarray) and num.dtype == object):
            num = num[0]
        while isinstance(den, (list, tuple)) or (isinstance(den, np.ndarray) and den.dtype == object):
            den = den[0]
    else:
        raise ConfigError(f"system: expected (num, den) or a transfer function, got {type(system).__name__}")
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=np.float64)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=np.float64)), "f")
    if den.size == 0 or num.size == 0:
        raise ConfigError("system: numerator and denominator must be non-zero polynomials")
    if num.size > den.size:
        raise ConfigError("system: transfer function must be proper (deg num <= deg den)")
    return num, den


def l1_norm_numeric(system: Any, *, n_points: int = 4001, t_end: float | None = None) -> float:
    """‖G‖_L1 of a stable SISO LTI system by integrating |impulse response|.

    The impulse response ``g(t) = C e^{At} B`` of a realisation is sampled on a
    uniform grid to bracket its sign changes; each crossing is refined by Brent's
    method, and g is integrated *exactly* between consecutive crossings
    (``∫ g = C A⁻¹ (e^{A t2} − e^{A t1}) B``), including the tail beyond the grid.
    A direct feedthrough D contributes |D| (the impulse).

    Args:
        system: ``(num, den)`` coefficient sequences (highest power first), a scipy
            ``lti``/``TransferFunction`` or a python-control ``TransferFunction``.
        n_points: Minimum number of grid points used to bracket the sign changes (refined so
            that the grid step is at most 0.02 / max|pole|).
        t_end: Grid horizon; default 40 / (slowest pole's decay rate).

    Returns:
        The L1 norm.

    Raises:
        ConfigError: If the system is improper or not asymptotically stable.

    """
    from scipy import signal
    from scipy.linalg import expm
    from scipy.optimize import brentq

    num, den = _as_num_den(system)
    poles = np.roots(den)
    if poles.size and np.max(poles.real) >= 0:
        raise ConfigError(f"system: not asymptotically stable (pole with real part {np.max(poles.real):.3g})")
    a_ss, b_ss, c_ss, d_ss = signal.tf2ss(num, den)
    feed = float(abs(np.asarray(d_ss).ravel()[0])) if np.size(d_ss) else 0.0
    if a_ss.size == 0:
        return feed
    slow = float(np.min(-poles.real))
    fast = float(np.max(np.abs(poles)))
    horizon = t_end if t_end is not None else 40.0 / slow
    n = int(max(n_points, 1000))
    dt = horizon / (n - 1)
    if dt * fast > 0.02:  # resolve the fastest mode (and any oscillation) when bracketing sign changes
        n = int(math.ceil(horizon * fast / 0.02)) + 1
        dt = horizon / (n - 1)
    b_vec = b_ss[:, 0]
    c_vec = c_ss[0]
    phi = expm(a_ss * dt)
    xs = np.empty((n, b_vec.size))
    x = b_vec.copy()
    for i in range(n):
        xs[i] = x
        x = phi @ x
    g = xs @ c_vec

    def state(t: float) -> np.ndarray:
        return expm(a_ss * t) @ b_vec

    def gt(t: float) -> float:
        return float(c_vec @ state(t))

    crossings = []
    for i in np.nonzero(g[:-1] * g[1:] < 0)[0]:
        t0, t1 = i * dt, (i + 1) * dt
        f0, f1 = gt(t0), gt(t1)
        if f0 * f1 < 0:
            crossings.append(brentq(gt, t0, t1, xtol=1e-15, rtol=4 * np.finfo(float).eps))
        else:  # the crossing is at a grid point to rounding
            crossings.append(t0 if abs(f0) <= abs(f1) else t1)
    ca_inv = np.linalg.solve(a_ss.T, c_vec)  # (C A⁻¹)ᵀ
    points = [b_vec] + [state(t) for t in crossings] + [np.zeros_like(b_vec)]  # x(0), x(t_k), x(∞) = 0
    total = sum(abs(float(ca_inv @ (x2 - x1))) for x1, x2 in zip(points[:-1], points[1:], strict=True))
    return total + feed


def filter_l1_norm(a: float, filter_tf: Any, **kwargs: Any) -> float:
    """‖H (C − 1)‖_L1 for H = 1/(s + a) and any stable, strictly proper low-pass C(s) with C(0) = 1.

    Args:
        a: Reference-model pole a > 0.
        filter_tf: C(s) as ``(num, den)``, a scipy or a python-control transfer function.
        **kwargs: Passed to :func:`l1_norm_numeric`.

    Returns:
        The L1 norm of G(s) = (num − den) / ((s + a) den) (thesis (8.30), (3.29)).

    Raises:
        ConfigError: If a ≤ 0, C is not strictly proper, or C(0) ≠ 1.

    """
    a = _positive("a", a)
    num, den = _as_num_den(filter_tf)
    if num.size >= den.size:
        raise ConfigError("filter: C(s) must be strictly proper (deg num < deg den)")
    dc = num[-1] / den[-1] if den[-1] != 0 else math.inf
    if not abs(dc - 1.0) < 1e-9:
        raise ConfigError(f"filter: C(0) must be 1 (DC gain of the L1 filter), got {dc:.6g}")
    num_g = np.polysub(num, den)
    den_g = np.polymul([1.0, a], den)
    return l1_norm_numeric((num_g, den_g), **kwargs)


# ----------------------------------------------------------------------------------------------
# Quadrotor (SPEC 3.9)
# ----------------------------------------------------------------------------------------------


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
    """∞-norm Lipschitz bound of ``f(ν2) = F(ν2, Ω) − A_m ν2`` on ``‖ν2‖∞ ≤ ρ`` (SPEC 3.9, (7.21)).

    ``F(ν2, Ω) = I_M⁻¹(−ν2 × I_M ν2 − I_R (ν2 × e3) Ω − k_r ν2)`` (4.14), A_m = −a I.
    The bound is ``L = max_i sup_box Σ_j |∂f_i/∂ν_j|`` (the mean-value theorem on
    the convex box), evaluated in closed form: the diagonal entries are the
    constants ``a − k_r/I_i`` (taken at the worse end of the k_r interval), and the
    off-diagonal ones are bounded by ``|I_j − I_k|/I_i · ρ`` and ``I_R Ω_max/I_i``.
    Ω is treated as an exogenous signal bounded by Ω_max (it depends on the
    control through the mixer). This is sharper than ``a + k_r/I_x + …`` of SPEC
    section 2, which adds |a| and |k_r/I_x| instead of taking |a − k_r/I_x|.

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
    a = _positive("a", a)
    ix, iy, iz = (_positive(f"inertia[{i}]", v) for i, v in enumerate(inertia))
    rho = _positive("rho", rho)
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
    """L1 design condition ``‖G‖_L1 L < 1`` of the quadrotor L1 inner loop (SPEC 3.9, section 2).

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
    a = _positive("a", a)
    k = _positive("k", k)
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


# ----------------------------------------------------------------------------------------------
# Drilling (8.29), SPEC 6.8
# ----------------------------------------------------------------------------------------------


def drilling_l1_condition(
    *,
    a_m: float = 2.0,
    k: float = 20.0,
    omega_range: Sequence[float] | None = None,
    theta_max: Sequence[float] | None = None,
    K_anis_range: Sequence[float] = (1.0, 10.0),
    WOB_range: Sequence[float] = (5e4, 8.9e4),
    cf_formula: str = "regularized",
    params: Any = None,
    n_omega: int = 801,
) -> dict[str, Any]:
    """Chapter 8's L1 condition (8.29) evaluated as SPEC 6.8 binds it.

    ``max_{ω ∈ [ω_l, ω_u]} ‖G_ω‖_L1 · Σ_i θmax,i < 1`` with
    ``G_ω = −s/((s + a_m)(s + ω k))`` (8.28), (8.30).

    Args:
        a_m: Reference-model pole a_m > 0, 1/m.
        k: Filter gain k > 0.
        omega_range: [ω_l, ω_u]; default the range of the true θ4 over the box ([1, 17.8]).
        theta_max: (θmax,0, θmax,1, θmax,2); default the largest |θ_i| over the box.
        K_anis_range: Parameter box in K_anis.
        WOB_range: Parameter box in WOB, N.
        cf_formula: C_f reading (for the default box).
        params: :class:`~iicontrol.drilling.model.DrillingParams` (geometry, nominal point).
        n_omega: Grid size for the maximum over ω (end points included).

    Returns:
        ``{"norm_max", "omega_at_max", "norm_at_bounds", "theta_max", "theta_max_sum", "product",
        "satisfied", "omega_range", "singular", "thesis_value", "filter_bandwidth_for_thesis_value"}``.

    Raises:
        ConfigError: On a non-positive a_m, k or an empty ω range.

    """
    a_m = _positive("a_m", a_m)
    k = _positive("k", k)
    if theta_max is None or omega_range is None:
        # the parameter box is the drilling model's (lazy import: the only use of a plant here)
        from ..drilling.model import theta_box

        box = theta_box(
            a_m=a_m, K_anis_range=K_anis_range, WOB_range=WOB_range, cf_formula=cf_formula, params=params
        )
    else:
        box = {"theta_max": [], "omega_range": None, "C_f_range": None, "singular": False}
    if theta_max is not None:
        tm = [float(v) for v in theta_max]
        if len(tm) != 3 or any(not (v >= 0) for v in tm):
            raise ConfigError(f"theta_max: expected 3 values >= 0, got {theta_max!r}")
        box["theta_max"] = tm
    wl, wu = (float(v) for v in (omega_range if omega_range is not None else box["omega_range"]))
    if not (0 < wl <= wu and math.isfinite(wu)):
        raise ConfigError(f"omega_range: need 0 < omega_l <= omega_u, got {[wl, wu]}")
    grid = np.unique(np.concatenate([np.geomspace(wl, wu, max(int(n_omega), 2)), [wl, wu]]))
    norms = np.array([first_order_l1_norm(a_m, w * k) for w in grid])
    i = int(np.argmax(norms))
    total = float(sum(box["theta_max"]))
    product = float(norms[i] * total)
    # filter bandwidth c that the thesis's (8.35) value would need (‖G‖ ≈ 2/c for c >> a)
    c_needed = 2.0 * total / THESIS_835_VALUE if math.isfinite(total) else math.inf
    return {
        "norm_max": float(norms[i]),
        "omega_at_max": float(grid[i]),
        "norm_at_bounds": [first_order_l1_norm(a_m, wl * k), first_order_l1_norm(a_m, wu * k)],
        "theta_max": box["theta_max"],
        "theta_max_sum": total,
        "product": product,
        "satisfied": bool(product < 1.0),
        "omega_range": [wl, wu],
        "C_f_range": box["C_f_range"],
        "singular": box["singular"],
        "cf_formula": cf_formula,
        "thesis_value": THESIS_835_VALUE,
        "filter_bandwidth_for_thesis_value": c_needed,
    }

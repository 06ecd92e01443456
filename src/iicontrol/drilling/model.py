"""EFFSZM directional-drilling plant, thesis (8.1)-(8.4), corrected (docs/model.md, Drilling plant).

The independent variable is the drilled distance ``s`` (m), called ``m`` in the
thesis. The lateral borehole displacement H (m) obeys the retarded DDE::

    dH/ds = A0 H(s) + A1 (H(s − b) − V(s)) + A2 H(s − d) + B_u F_pad(s)
    A0 = (1 + C_f)/b − C_f/d,   A1 = −(1 + C_f)/b,   A2 = C_f/d,   B_u = (b − a)/(b WOB K_anis)
    Ψ(s) = dH/ds                       (borehole propagation angle, rad)

which is (8.1) with the actuator-displacement term ``(1 + C_f)/b · V`` kept
(docs/errata.md, chapter 8: the thesis drops it, i.e. V ≡ 0). The history is
H = 0 on [−d, 0] (docs/model.md, Delays and history).

``C_f`` (dimensionless) is printed in a dimensionally inconsistent way
(docs/model.md, Readings of the flex coefficient); both readings are selectable:

* reading B, ``cf_formula = "regularized"`` (default)::

      C_f = (c − b) / (K_anis − r K_flex/WOB) · d / (b (d − c)),   r = (d − b)/(d − c)

  free of singularities over the parameter range; C_f = −0.229 at the nominal
  point and −0.0549 at (K_anis, WOB) = (1, 5e4);
* reading A, ``cf_formula = "literal"`` (the LaTeX as printed)::

      C_f = (c − b)/(K_anis − r) · (K_flex/WOB) · d/(b (d − c))

  singular at K_anis = r = 1.7656, inside the range; C_f = 1.880 nominal.

Whatever C_f is, ``A0 + A1 + A2 = 0`` and ``A1 b + A2 d = −1`` (F18).

Parameter ranges: the thesis states them once with strict inequalities (8.2)
and once with non-strict ones (8.31), and its own cases use the end points
(K_anis, WOB) = (1, 5e4) and (10, 8.9e4); the closed ranges of (8.31) are
therefore used (erratum to (8.2)).

Linear parameterisation used by the I&I design (8.3)-(8.4), with the θ's the thesis
never defines (docs/errata.md, chapter 8)::

    θ1 = C_f (1/b − 1/d),  θ2 = −(1 + C_f)/b,  θ3 = C_f/d,
    θ4 = (WOB_n K_anis,n)/(WOB K_anis),  G = (b − a)/(b WOB_n K_anis,n)

so that ``dH/ds = H/b + θ1 H + θ2 (H_b − V) + θ3 H_d + G θ4 F_pad``.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

from numba import njit

from ..errors import ConfigError

CF_FORMULAS = ("regularized", "literal")
"""Readings of C_f by name; the index is the integer code used in the kernels."""

CF_SINGULAR_THRESHOLD = 1e3
"""Default |C_f| above which a parameter point counts as *at* the singularity of a C_f reading.

Over the box (8.31) the literal reading's |C_f| is 36 at most at the corners and
exceeds 1e3 only within about 0.03 of K_anis = 1.7656; there the plant rate
|A0| ≈ 0.55 |C_f| m⁻¹ is so fast that RK4 at Δs = 1e-3 m loses stability near
|C_f| ≈ 5e3 and the run would otherwise end as a spurious tracking divergence.
Configurable as ``plant.cf_singular_threshold``.
"""

F_PAD_MAX = 1e7
"""Actuator saturation |F_pad| ≤ 1e7 N, thesis (8.33)."""


class DrillingParams(NamedTuple):
    """Known geometry and parameter box of the EFFSZM model, thesis (8.31)-(8.33). SI units.

    Attributes:
        a: Distance force actuator to bit, m.
        b: Distance lower stabiliser to bit, m (delay τ1).
        c: Position of the flex joint relative to the bit, m.
        d: Position of the upper stabiliser relative to the bit, m (delay τ2).
        K_flex: Angular spring rate of the flex joint, N m/rad.
        K_anis_nominal: Nominal anisotropy ratio (dimensionless).
        WOB_nominal: Nominal weight on bit, N.
        K_anis_range: Closed range (lo, hi) of K_anis, (8.31).
        WOB_range: Closed range (lo, hi) of WOB in N, (8.31).
        F_pad_max: Actuator bound, N, (8.33).

    """

    a: float = 0.305
    b: float = 0.953
    c: float = 1.407
    d: float = 2.0
    K_flex: float = 8.577e5
    K_anis_nominal: float = 10.0
    WOB_nominal: float = 8.9e4
    K_anis_range: tuple[float, float] = (1.0, 10.0)
    WOB_range: tuple[float, float] = (5e4, 8.9e4)
    F_pad_max: float = F_PAD_MAX


def cf_code(cf_formula: str) -> int:
    """Integer code of a C_f reading (0 regularized, 1 literal).

    Raises:
        ConfigError: For an unknown reading.

    """
    try:
        return CF_FORMULAS.index(cf_formula)
    except ValueError:
        raise ConfigError(
            f"plant.cf_formula: unknown reading {cf_formula!r}; allowed: {', '.join(CF_FORMULAS)}"
        ) from None


@njit(cache=True)
def cf_denominator(mode, K_anis, WOB, b, c, d, K_flex):
    """Denominator of C_f: ``K − r`` (literal) or ``K − r K_flex/WOB`` (regularized)."""
    r = (d - b) / (d - c)
    if mode == 1:
        return K_anis - r
    return K_anis - r * K_flex / WOB


@njit(cache=True)
def cf_value(mode, K_anis, WOB, b, c, d, K_flex):
    """C_f of (8.1) under reading ``mode`` (0 regularized = B, 1 literal = A); inf at the pole."""
    den = cf_denominator(mode, K_anis, WOB, b, c, d, K_flex)
    q = d / (b * (d - c))
    num = (c - b) * q
    if mode == 1:
        num *= K_flex / WOB
    if den == 0.0:
        return math.inf
    return num / den


@njit(cache=True)
def plant_coefficients(mode, K_anis, WOB, a, b, c, d, K_flex):
    """Coefficients of (8.1): (C_f, A0, A1, A2, B_u) with B_u in m/N.

    Args:
        mode: C_f reading code (0 regularized, 1 literal).
        K_anis: Anisotropy ratio.
        WOB: Weight on bit, N.
        a: Geometry, m.
        b: Geometry, m.
        c: Geometry, m.
        d: Geometry, m.
        K_flex: Flex-joint spring rate, N m/rad.

    """
    cf = cf_value(mode, K_anis, WOB, b, c, d, K_flex)
    a1 = -(1.0 + cf) / b
    a2 = cf / d
    a0 = -a1 - a2
    bu = (b - a) / (b * WOB * K_anis)
    return cf, a0, a1, a2, bu


@njit(cache=True)
def plant_rhs(H, H_b, H_d, F_pad, V, a0, a1, a2, bu):
    """dH/ds of (8.1) with V restored: ``A0 H + A1 (H_b − V) + A2 H_d + B_u F_pad`` (rad)."""
    return a0 * H + a1 * (H_b - V) + a2 * H_d + bu * F_pad


def coefficients(
    K_anis: float, WOB: float, cf_formula: str = "regularized", params: DrillingParams | None = None
) -> dict[str, float]:
    """C_f, A0, A1, A2 and B_u of (8.1) at one parameter point (Python convenience).

    Args:
        K_anis: Anisotropy ratio.
        WOB: Weight on bit, N.
        cf_formula: ``"regularized"`` (reading B) or ``"literal"`` (reading A).
        params: Geometry (default: thesis (8.32)).

    Returns:
        ``{"C_f", "A0", "A1", "A2", "B_u"}``.

    """
    p = params or DrillingParams()
    cf, a0, a1, a2, bu = plant_coefficients(cf_code(cf_formula), K_anis, WOB, p.a, p.b, p.c, p.d, p.K_flex)
    return {"C_f": cf, "A0": a0, "A1": a1, "A2": a2, "B_u": bu}


def input_gain(params: DrillingParams | None = None) -> float:
    """``G = (b − a)/(b WOB_n K_anis,n)`` of (8.4), N⁻¹ (7.640e-7 for the thesis values, F19)."""
    p = params or DrillingParams()
    return (p.b - p.a) / (p.b * p.WOB_nominal * p.K_anis_nominal)


def ii_parameters(
    K_anis: float, WOB: float, cf_formula: str = "regularized", params: DrillingParams | None = None
) -> tuple[float, float, float, float]:
    """Return the true (θ1, θ2, θ3, θ4) of the I&I parameterisation (8.3)-(8.4) (docs/model.md, Drilling plant)."""
    p = params or DrillingParams()
    co = coefficients(K_anis, WOB, cf_formula, p)
    theta4 = p.WOB_nominal * p.K_anis_nominal / (WOB * K_anis)
    return co["A0"] - 1.0 / p.b, co["A1"], co["A2"], theta4


def l1_parameters(
    K_anis: float,
    WOB: float,
    a_m: float,
    cf_formula: str = "regularized",
    params: DrillingParams | None = None,
) -> tuple[float, float, float, float]:
    """Return the true (θ0, θ1, θ2, ω) of the L1 form (8.20) with ū = G F_pad (docs/model.md, Drilling L1 adaptive law).

    ``θ0 = A0 + a_m``, ``θ1 = A1``, ``θ2 = A2``, ``ω = θ4``.
    """
    th = ii_parameters(K_anis, WOB, cf_formula, params)
    co = coefficients(K_anis, WOB, cf_formula, params)
    return co["A0"] + a_m, co["A1"], co["A2"], th[3]


def singular_K_anis(
    cf_formula: Literal["regularized", "literal"], WOB: float, params: DrillingParams
) -> float:
    """K_anis at which the C_f reading is singular (1.7656 for reading A, F19)."""
    r = (params.d - params.b) / (params.d - params.c)
    return r if cf_formula == "literal" else r * params.K_flex / WOB


def check_constant_point(
    K_anis: float,
    WOB: float,
    cf_formula: str,
    params: DrillingParams,
    where: str,
    threshold: float = CF_SINGULAR_THRESHOLD,
) -> None:
    """Reject a constant parameter point at (or numerically at) a C_f singularity.

    Raises:
        ConfigError: If |C_f| exceeds ``threshold`` or the denominator is 0.

    """
    cf = coefficients(K_anis, WOB, cf_formula, params)["C_f"]
    if not math.isfinite(cf) or abs(cf) > threshold:
        ks = singular_K_anis(cf_formula, WOB, params)  # type: ignore[arg-type]
        raise ConfigError(
            f"{where}: K_anis = {K_anis} is at the singularity of the {cf_formula!r} C_f reading "
            f"(K_anis = {ks:.6g}, |C_f| = {abs(cf):.3g} > plant.cf_singular_threshold = {threshold:g}); "
            "choose another K_anis or cf_formula = 'regularized'"
        )


def theta_box(
    *,
    a_m: float = 2.0,
    K_anis_range: tuple[float, float] | list[float] = (1.0, 10.0),
    WOB_range: tuple[float, float] | list[float] = (5e4, 8.9e4),
    cf_formula: str = "regularized",
    params: DrillingParams | None = None,
) -> dict:
    """Ranges of the true L1 parameters (θ0, θ1, θ2, ω) over a parameter box (docs/model.md, Drilling condition).

    C_f's denominator increases in K_anis and in WOB under both readings, so
    where it has no pole C_f is monotone in each variable, and θ0, θ1, θ2 are
    affine in C_f: their extremes lie at the four corners. A pole inside the box
    (the literal reading's K_anis = 1.7656) makes them unbounded (inf).

    Returns:
        ``{"theta_max": [θmax0, θmax1, θmax2], "omega_range": [ω_l, ω_u], "C_f_range", "singular"}``.

    Raises:
        ConfigError: On an empty or non-positive box.

    """
    p = params or DrillingParams()
    kl, kh = (float(v) for v in K_anis_range)
    wl, wh = (float(v) for v in WOB_range)
    if not (0 < kl <= kh and 0 < wl <= wh):
        raise ConfigError(
            f"parameter box: need 0 < K_anis lo <= hi and 0 < WOB lo <= hi, got {K_anis_range}, {WOB_range}"
        )
    mode = cf_code(cf_formula)
    corners = [(kk, ww) for kk in (kl, kh) for ww in (wl, wh)]
    dens = [cf_denominator(mode, kk, ww, p.b, p.c, p.d, p.K_flex) for kk, ww in corners]
    singular = min(dens) <= 0.0 <= max(dens)
    thetas = [l1_parameters(kk, ww, a_m, cf_formula, p) for kk, ww in corners]
    omegas = [t[3] for t in thetas]
    if singular:
        theta_max = [math.inf, math.inf, math.inf]
        cf_range = [-math.inf, math.inf]
    else:
        theta_max = [max(abs(t[i]) for t in thetas) for i in range(3)]
        cfs = [coefficients(kk, ww, cf_formula, p)["C_f"] for kk, ww in corners]
        cf_range = [min(cfs), max(cfs)]
    return {
        "theta_max": theta_max,
        "omega_range": [min(omegas), max(omegas)],
        "C_f_range": cf_range,
        "singular": bool(singular),
    }

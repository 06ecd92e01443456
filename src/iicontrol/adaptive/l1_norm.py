"""Generic L1-norm tools of the L1 adaptive controllers: ‖G‖_L1 of first-order and general LTI systems.

For ``H(s) = 1/(s + a)`` and a first-order filter ``C(s) = c/(s + c)``,
``G(s) = H(s)(C(s) − 1) = −s/((s + a)(s + c))`` (thesis (3.29), (8.30)). Its
impulse response ``g(t) = (c e^{−ct} − a e^{−at})/(c − a)`` changes sign once,
at ``t* = ln(c/a)/(c − a)``, so (docs/errata.md, chapter 8, (8.35))::

    ‖G‖_L1 = ∫|g| dt = 2 (e^{−a t*} − e^{−c t*}) / (c − a)        (→ 2/(e a) as c → a)

:func:`l1_norm_numeric` integrates the impulse response of any stable LTI system
(``(num, den)``, a scipy ``lti``/``TransferFunction`` or a python-control
``TransferFunction``) and is used to cross-check the closed form.

The plants' design conditions built on these norms live with the plants:
:mod:`iicontrol.quadrotor.l1_condition` (``‖G‖_L1 L < 1``, thesis (7.21)-(7.22)) and
:mod:`iicontrol.drilling.l1_condition` (thesis (8.29)).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ConfigError


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, checked finite and > 0.

    Raises:
        ConfigError: Naming ``name``.

    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a number > 0, got {value!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise ConfigError(f"{name}: must be a finite number > 0, got {value!r}")
    return v


def first_order_l1_norm(a: float, c: float) -> float:
    """Closed-form ‖H(C − 1)‖_L1 for H = 1/(s + a), C = c/(s + c) (thesis (3.29), (8.30)).

    Args:
        a: Reference-model pole a > 0 (e.g. a_m), 1/unit of the independent variable.
        c: Filter bandwidth c > 0 (ω k).

    Returns:
        The L1 norm (unit of the independent variable).

    Raises:
        ConfigError: If a or c is not positive.

    """
    a = check_positive("a", a)
    c = check_positive("c", c)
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
    a = check_positive("a", a)
    num, den = _as_num_den(filter_tf)
    if num.size >= den.size:
        raise ConfigError("filter: C(s) must be strictly proper (deg num < deg den)")
    dc = num[-1] / den[-1] if den[-1] != 0 else math.inf
    if not abs(dc - 1.0) < 1e-9:
        raise ConfigError(f"filter: C(0) must be 1 (DC gain of the L1 filter), got {dc:.6g}")
    num_g = np.polysub(num, den)
    den_g = np.polymul([1.0, a], den)
    return l1_norm_numeric((num_g, den_g), **kwargs)

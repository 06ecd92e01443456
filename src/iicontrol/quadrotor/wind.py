"""Wind velocity w(t) acting through the translational drag (docs/model.md, Wind).

The drag of (4.10) acts on the air-relative velocity, ``−(k_t/m)(η̇1 − w(t))``. Per ``[wind]``
``kind`` (block :data:`WIND`), with ``W̄`` the mean wind ``velocity`` in the world frame::

    none      w = 0
    constant  w = W̄
    sine      w_i = W̄_i + A_i sin(ω_i t + φ_i)            per world axis i
    dryden    w = W̄ + u_g e_u + v_g e_v − w_g e3          Dryden turbulence, MIL-F-8785C low altitude

The Dryden components come from the forming filters of MIL-F-8785C (equivalently MIL-HDBK-1797,
whose scale lengths are half these with the filters rewritten to match), for a vehicle that moves
at speed ``V`` through a frozen turbulence field (Taylor's hypothesis; for a hovering vehicle ``V``
is the mean wind speed), driven by unit-intensity white noise ``ξ``::

    H_u(s) = σ_u sqrt(2 L_u/(π V)) / (1 + (L_u/V) s)
    H_v(s) = σ_v sqrt(L_v/(π V)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)²     (the same for w with L_w, σ_w)

(PSD of the input 1 on ω ∈ [0, ∞), i.e. the gains above times √π on unit white noise), with the
low-altitude scale lengths and intensities, ``h`` in ft::

    L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    σ_w = 0.1 W20,  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4      W20: wind speed at 20 ft (6.096 m)

``e_u = (cos χ, sin χ, 0)`` is the horizontal direction of ``W̄`` (world x when ``W̄`` has no
horizontal part), ``e_v = (sin χ, −cos χ, 0)`` completes the standard's right-handed axes
``(e_u, e_v, −e3)`` (z down), and ``w_g`` is positive down as in the standard.

The filters are integrated exactly as linear systems driven by white noise held over a sample
interval ``Δ`` (``sample_interval``): the input on ``[kΔ, (k+1)Δ)`` is ``n_k = g_k/√Δ`` with
``g_k`` standard normal from the counter-based stream ``wind`` (docs/model.md, Random streams),
the filter states at the knots ``kΔ`` are computed once per run (:func:`wind_knots`), and the
wind at any stage time is the exact response from the preceding knot (:func:`wind_velocity`).
The wind is therefore a function of time, seed and configuration only: the same for every
integrator, step and controller, with no states added to the joint state. The states start from
the filters' stationary distribution, so the turbulence is stationary from ``t = 0``; holding the
input changes the stationary variance by a factor ``tanh(aΔ/2)/(aΔ/2) ≈ 1 − (aΔ)²/12``
(``a = V/L``), 2e-6 at the defaults.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Any

import numpy as np
from numba import njit

from ..sim.blocks import Block, Option, Param, Quantity, choice_names
from ..sim.signals import KEY_WIND, standard_normal

#: Feet per metre conversion of the low-altitude model (1 ft = 0.3048 m).
FOOT = 0.3048
#: Altitude range of the MIL-F-8785C low-altitude model, m (10 ft to 1000 ft).
LOW_ALTITUDE_RANGE = (10.0 * FOOT, 1000.0 * FOOT)
_SQRT3 = math.sqrt(3.0)


class WindKind(IntEnum):
    """Kind of wind of ``[wind]``."""

    NONE = 0
    CONSTANT = 1
    SINE = 2
    DRYDEN = 3


_AXES = ("x", "y", "z")
WIND = Block(
    "wind",
    "wind velocity acting through the translational drag of (4.10) (docs/model.md, Wind)",
    params=(
        Param("velocity", "m/s", "mean wind W̄ in the world frame", "(4.10)", 3, 0.0),
        Param("amplitude", "m/s", "sine: amplitude A per world axis", "", 3, 0.0),
        Param("frequency", "rad/s", "sine: angular frequency ω per world axis", "", 3, 0.0),
        Param("phase", "rad", "sine: phase φ per world axis", "", 3, 0.0),
        Param("sample_interval", "s", "dryden: hold interval Δ of the white noise", "", 1, 0.01, "positive"),
        Param("rate_u", "1/s", "dryden: V/L_u = V/L_v, pole of the u and v filters", "", 1, 1.0, "positive"),
        Param("rate_w", "1/s", "dryden: V/L_w, pole of the w filter", "", 1, 1.0, "positive"),
        Param("gain_u", "m/s^0.5", "dryden: σ_u sqrt(2 L_u/V), u filter gain on unit white noise", "", 1, 0.0),
        Param("gain_v", "m/s^0.5", "dryden: σ_v sqrt(L_v/V), v filter gain on unit white noise", "", 1, 0.0),
        Param("gain_w", "m/s^0.5", "dryden: σ_w sqrt(L_w/V), w filter gain on unit white noise", "", 1, 0.0),
        Param("heading_cos", "-", "dryden: cos χ of the mean-wind direction e_u", "", 1, 1.0),
        Param("heading_sin", "-", "dryden: sin χ of the mean-wind direction e_u", "", 1, 0.0),
    ),
    options=(Option("wind", "kind of wind", choice_names(WindKind)),),
    logs=tuple(Quantity(f"wind_{a}", "m/s", f"wind velocity w(t), world {a}", "(4.10)") for a in _AXES),
)
#: Offsets within the wind parameter view.
LW = WIND.param_offsets()
#: Columns of a knot row: held inputs (n_u, n_v, n_w), then the filter states (x_u, x_v1, x_v2, x_w1, x_w2).
KNOT_WIDTH = 8


def dryden_scales(altitude: float, speed_6m: float) -> tuple[float, float, float, float]:
    """Low-altitude scale lengths and intensities of MIL-F-8785C (docs/model.md, Wind).

    Args:
        altitude: h, m (the model holds for 10 ft to 1000 ft, :data:`LOW_ALTITUDE_RANGE`).
        speed_6m: W20, the wind speed at 20 ft (6.096 m), m/s.

    Returns:
        ``(L_u, L_w, σ_u, σ_w)`` in m and m/s; ``L_v = L_u`` and ``σ_v = σ_u``.

    """
    h_ft = altitude / FOOT
    base = 0.177 + 0.000823 * h_ft
    length_u = h_ft / base**1.2 * FOOT
    sigma_w = 0.1 * speed_6m
    return length_u, altitude, sigma_w / base**0.4, sigma_w


def wind_record(section: Any) -> dict[str, Any]:
    """Parameter record of :data:`WIND` from a ``[wind]`` section (attributes as in the scenario file).

    Args:
        section: An object with the ``[wind]`` fields (``kind``, ``velocity``, ``amplitude``,
            ``frequency``, ``phase``, ``mean_speed``, ``altitude``, ``speed_6m``, ``sample_interval``).

    """
    velocity = [float(v) for v in section.velocity] if section.kind != "none" else [0.0, 0.0, 0.0]
    length_u, length_w, sigma_u, sigma_w = dryden_scales(section.altitude, section.speed_6m)
    speed = float(section.mean_speed)
    horizontal = math.hypot(velocity[0], velocity[1])
    cos_chi, sin_chi = (velocity[0] / horizontal, velocity[1] / horizontal) if horizontal > 0.0 else (1.0, 0.0)
    return {
        "velocity": velocity,
        "amplitude": section.amplitude,
        "frequency": section.frequency,
        "phase": section.phase,
        "sample_interval": section.sample_interval,
        "rate_u": speed / length_u,
        "rate_w": speed / length_w,
        "gain_u": sigma_u * math.sqrt(2.0 * length_u / speed),
        "gain_v": sigma_u * math.sqrt(length_u / speed),
        "gain_w": sigma_w * math.sqrt(length_w / speed),
        "heading_cos": cos_chi,
        "heading_sin": sin_chi,
    }


def knot_count(duration: float, sample_interval: float) -> int:
    """Return the number of knot rows :func:`wind_knots` allocates for a ``dryden`` wind over ``[0, duration]``."""
    return int(duration / sample_interval) + 3


@njit(cache=True, error_model="numpy")
def wind_knots(wp, kind, seed, duration):
    """Held inputs and filter states of the Dryden filters at the knots ``kΔ``, shape (n, KNOT_WIDTH).

    The states start from the filters' stationary distribution (continuous-time covariance:
    ``x_u ~ N(0, a/2)``; ``(x1, x2)`` of a second-order filter with covariance
    ``a [[1/2, 1/4], [1/4, 1/4]]``) and advance by the exact response to the held input
    (:func:`_lag`, :func:`_lag2`). Any other kind gets one row of zeros.

    Args:
        wp: Wind parameter view (offsets :data:`LW`).
        kind: :class:`WindKind`.
        seed: Element seed.
        duration: Simulated time, s.

    """
    if kind != WindKind.DRYDEN:
        return np.zeros((1, KNOT_WIDTH))
    out = np.zeros((int(duration / wp[LW.sample_interval]) + 3, KNOT_WIDTH))
    fill_wind_knots(wp, seed, out)
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def fill_wind_knots(wp, seed, out):
    """Write the Dryden knots of :func:`wind_knots` into ``out`` (shape (n, KNOT_WIDTH), n >= 1) in place.

    Used where no array may be allocated (the environments' compiled reset); the first ``n``
    rows equal those of :func:`wind_knots` for the same parameters and seed.
    """
    dt = wp[LW.sample_interval]
    n = out.shape[0]
    au, aw = wp[LW.rate_u], wp[LW.rate_w]
    z0 = standard_normal(seed, KEY_WIND, 3, 0)
    z1 = standard_normal(seed, KEY_WIND, 4, 0)
    z2 = standard_normal(seed, KEY_WIND, 5, 0)
    z3 = standard_normal(seed, KEY_WIND, 6, 0)
    z4 = standard_normal(seed, KEY_WIND, 7, 0)
    xu = math.sqrt(0.5 * au) * z0
    xv1 = math.sqrt(0.5 * au) * z1
    xv2 = math.sqrt(0.125 * au) * (z1 + z2)
    xw1 = math.sqrt(0.5 * aw) * z3
    xw2 = math.sqrt(0.125 * aw) * (z3 + z4)
    scale = 1.0 / math.sqrt(dt)
    decay_u, decay_w = math.exp(-au * dt), math.exp(-aw * dt)
    for k in range(n):
        nu = scale * standard_normal(seed, KEY_WIND, 0, k)
        nv = scale * standard_normal(seed, KEY_WIND, 1, k)
        nw = scale * standard_normal(seed, KEY_WIND, 2, k)
        out[k, 0], out[k, 1], out[k, 2] = nu, nv, nw
        out[k, 3], out[k, 4], out[k, 5], out[k, 6], out[k, 7] = xu, xv1, xv2, xw1, xw2
        xu = _lag(xu, nu, decay_u)
        xv1, xv2 = _lag2(xv1, xv2, nv, au * dt, decay_u)
        xw1, xw2 = _lag2(xw1, xw2, nw, aw * dt, decay_w)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _lag(x, n, decay):
    """Exact response of ``ẋ = a (n − x)`` to a held input ``n`` after time s, with ``decay = e^{−a s}``."""
    return n + (x - n) * decay


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _lag2(x1, x2, n, a_s, decay):
    """Exact response of the cascade ``ẋ1 = a (n − x1)``, ``ẋ2 = a (x1 − x2)`` to a held input after time s.

    With ``e_i = x_i − n``: ``e1(s) = e^{−as} e1``, ``e2(s) = e^{−as} (e2 + a s e1)``; ``a_s = a s``.
    """
    e1 = x1 - n
    return n + e1 * decay, n + (x2 - n + a_s * e1) * decay


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def wind_velocity(t, wp, kind, knots):
    """Wind velocity w(t) in the world frame, m/s (3-tuple; docs/model.md, Wind).

    Args:
        t: Time, s (the wind is continuous in time; stage times are used as they are).
        wp: Wind parameter view (offsets :data:`LW`).
        kind: :class:`WindKind`.
        knots: :func:`wind_knots` of the element.

    """
    if kind == WindKind.NONE:
        return 0.0, 0.0, 0.0
    v = LW.velocity
    w0, w1, w2 = wp[v], wp[v + 1], wp[v + 2]
    if kind == WindKind.SINE:
        a, f, p = LW.amplitude, LW.frequency, LW.phase
        w0 += wp[a] * math.sin(wp[f] * t + wp[p])
        w1 += wp[a + 1] * math.sin(wp[f + 1] * t + wp[p + 1])
        w2 += wp[a + 2] * math.sin(wp[f + 2] * t + wp[p + 2])
    elif kind == WindKind.DRYDEN:
        dt = wp[LW.sample_interval]
        k = int(math.floor(t / dt + 1e-9))  # the knot at or before t (held_index's boundary tolerance)
        k = min(max(k, 0), knots.shape[0] - 1)
        s = t - k * dt
        row = knots[k]
        au, aw = wp[LW.rate_u], wp[LW.rate_w]
        eu, ew = math.exp(-au * s), math.exp(-aw * s)
        xu = _lag(row[3], row[0], eu)
        xv1, xv2 = _lag2(row[4], row[5], row[1], au * s, eu)
        xw1, xw2 = _lag2(row[6], row[7], row[2], aw * s, ew)
        ug = wp[LW.gain_u] * xu
        vg = wp[LW.gain_v] * (_SQRT3 * xv1 + (1.0 - _SQRT3) * xv2)
        wg = wp[LW.gain_w] * (_SQRT3 * xw1 + (1.0 - _SQRT3) * xw2)
        c, sn = wp[LW.heading_cos], wp[LW.heading_sin]
        w0 += c * ug + sn * vg
        w1 += sn * ug - c * vg
        w2 -= wg
    return w0, w1, w2


def wind_series(times: np.ndarray, section: Any, seed: int = 0, duration: float | None = None) -> np.ndarray:
    """Evaluate the wind of a ``[wind]`` section at ``times`` as the closed loop sees it (numpy helper).

    Args:
        times: Times, s, shape (n,), within ``[0, duration]``.
        section: A ``[wind]`` section (:class:`~iicontrol.quadrotor.config.WindSection`).
        seed: Element seed (docs/model.md, Random streams).
        duration: Horizon of the knots, s (default: the largest time).

    Returns:
        Wind velocities in the world frame, m/s, shape (n, 3).

    """
    t = np.asarray(times, dtype=np.float64)
    horizon = float(t.max(initial=0.0)) if duration is None else float(duration)
    wp = np.zeros(WIND.n_params)
    offset = 0
    record = wind_record(section)
    for p in WIND.params:
        wp[offset : offset + p.size] = record[p.name]
        offset += p.size
    kind = int(WindKind[section.kind.upper()])
    knots = wind_knots(wp, kind, int(seed), horizon)
    out = np.empty((t.size, 3))
    _evaluate(np.ascontiguousarray(t.reshape(-1)), wp, kind, knots, out)
    return out


@njit(cache=True, error_model="numpy")
def _evaluate(times, wp, kind, knots, out):
    for i in range(times.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = wind_velocity(times[i], wp, kind, knots)

"""Time-varying true plant parameters and the disturbance d(t) (docs/model.md, Uncertainty and disturbances).

The plant sees its true parameters ``p(t)``, the controllers the nominal ones. Per plant
parameter ``p0`` (block :data:`UNCERTAINTY`), with ``v(t)`` one of::

    none     v = 0
    sine     v = A sin(ω t + φ)
    gauss    bounded low-pass-filtered Gaussian process (iicontrol.sim.signals)
    offset   v = A
    p(t) = p0 (1 + v)  (relative)   or   p0 + v  (absolute)

The disturbance d(t) of (5.45) (block :data:`DISTURBANCE`) adds to the body angular
acceleration: ``offset`` (constant) plus, for ``uniform``, a sample uniform in
``[−bound, bound]`` per axis held for ``hold`` seconds. Random samples come from the
counter-based streams of docs/model.md, Random streams.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from ..sim.blocks import Block, Option, Param, Quantity, choice_names
from ..sim.signals import KEY_DISTURBANCE, gauss_knots, gauss_value, held_index, signal_key, uniform01
from .params import N_PLANT, PLANT_PARAMS


class UncertaintyKind(IntEnum):
    """Time variation of one true plant parameter."""

    NONE = 0
    SINE = 1
    GAUSS = 2
    OFFSET = 3


class DisturbanceKind(IntEnum):
    """Angular-acceleration disturbance d(t) of (5.45)."""

    NONE = 0
    UNIFORM = 1
    CONSTANT = 2


_PER = "per plant parameter (order of PLANT_PARAM_NAMES)"
UNCERTAINTY = Block(
    "uncertainty",
    "time variation of the true plant parameters (docs/model.md, Uncertainty and disturbances)",
    params=(
        Param("amplitude", "relative or SI", f"A of sine, gauss and offset, {_PER}", size=N_PLANT),
        Param("frequency", "rad/s", f"ω of sine, {_PER}", size=N_PLANT),
        Param("phase", "rad", f"φ of sine, {_PER}", size=N_PLANT),
        Param("relative", "-", f"1: p0 (1 + v), 0: p0 + v, {_PER}", size=N_PLANT),
        Param("interval", "s", f"gauss resampling interval, {_PER}", size=N_PLANT),
        Param("tau", "s", f"gauss low-pass time constant, {_PER}", size=N_PLANT),
    ),
    options=(Option("uncertainty_kind", f"kind of variation, {_PER}", choice_names(UncertaintyKind), N_PLANT),),
    logs=tuple(Quantity(f"{p.name}_true", p.unit, f"true {p.description}", p.thesis_ref) for p in PLANT_PARAMS),
)
#: Offsets within the uncertainty parameter view (each field has N_PLANT entries).
LU = UNCERTAINTY.param_offsets()

DISTURBANCE = Block(
    "disturbance",
    "angular-acceleration disturbance d(t) of (5.45)",
    params=(
        Param("bound", "rad/s^2", "half-width of the uniform disturbance per axis", "(5.45)", 3, 0.5, "nonnegative"),
        Param("hold", "s", "hold time of each uniform sample", "(5.45)", 1, 0.01, "positive"),
        Param("offset", "rad/s^2", "constant disturbance per axis", "(5.45)", 3, 0.0),
    ),
    options=(Option("disturbance", "kind of disturbance", choice_names(DisturbanceKind)),),
    logs=(
        Quantity("d_p", "rad/s^2", "disturbance on the body x angular acceleration", "(5.45)"),
        Quantity("d_q", "rad/s^2", "disturbance on the body y angular acceleration", "(5.45)"),
        Quantity("d_r", "rad/s^2", "disturbance on the body z angular acceleration", "(5.45)"),
    ),
)
#: Offsets within the disturbance parameter view.
LD = DISTURBANCE.param_offsets()

#: Stream keys of the uncertain parameters' Gaussian processes, shape (N_PLANT,).
UNCERTAINTY_KEYS = np.array([signal_key(f"uncertainty.{p.name}") for p in PLANT_PARAMS], dtype=np.int64)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def true_parameters(t, base, up, kinds, knots, out):
    """Write the plant's true parameters at time ``t`` into ``out``.

    Args:
        t: Time, s.
        base: Plant parameters before variation (the plant block's view), shape (>= N_PLANT,).
        up: Uncertainty parameter view (offsets :data:`LU`).
        kinds: :class:`UncertaintyKind` per plant parameter, shape (>= N_PLANT,).
        knots: Gaussian-process knots, shape (N_PLANT, n, 2).
        out: Output, shape (N_PLANT,).

    """
    for j in range(N_PLANT):
        p0 = base[j]
        kind = kinds[j]
        if kind == UncertaintyKind.NONE:
            out[j] = p0
            continue
        if kind == UncertaintyKind.SINE:
            v = up[LU.amplitude + j] * math.sin(up[LU.frequency + j] * t + up[LU.phase + j])
        elif kind == UncertaintyKind.GAUSS:
            v = gauss_value(t, knots[j], up[LU.interval + j], up[LU.tau + j])
        else:
            v = up[LU.amplitude + j]
        out[j] = p0 * (1.0 + v) if up[LU.relative + j] != 0.0 else p0 + v


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def disturbance(t_held, dp, kind, seed):
    """Angular-acceleration disturbance d(t) of (5.45), rad/s² (3-tuple).

    Args:
        t_held: Left-limit time of the held sample, s.
        dp: Disturbance parameter view (offsets :data:`LD`).
        kind: :class:`DisturbanceKind`.
        seed: Element seed.

    """
    d0, d1, d2 = dp[LD.offset], dp[LD.offset + 1], dp[LD.offset + 2]
    if kind == DisturbanceKind.UNIFORM:
        b = LD.bound
        k = held_index(t_held, dp[LD.hold])
        d0 += dp[b] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 0, k) - 1.0)
        d1 += dp[b + 1] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 1, k) - 1.0)
        d2 += dp[b + 2] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 2, k) - 1.0)
    return d0, d1, d2


@njit(cache=True, error_model="numpy")
def uncertainty_knots(up, kinds, seed, duration):
    """Knots of every ``gauss`` parameter process over ``[0, duration]``, shape (N_PLANT, n, 2).

    Args:
        up: Uncertainty parameter view (offsets :data:`LU`).
        kinds: :class:`UncertaintyKind` per plant parameter, shape (>= N_PLANT,).
        seed: Element seed.
        duration: Simulated time, s.

    """
    nk = 2
    for j in range(N_PLANT):
        if kinds[j] == UncertaintyKind.GAUSS:
            nk = max(nk, int(duration / up[LU.interval + j]) + 3)
    knots = np.zeros((N_PLANT, nk, 2))
    for j in range(N_PLANT):
        if kinds[j] == UncertaintyKind.GAUSS:
            gauss_knots(
                seed, UNCERTAINTY_KEYS[j], up[LU.amplitude + j], up[LU.interval + j], up[LU.tau + j], knots[j]
            )
    return knots

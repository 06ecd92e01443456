"""Uncertainty, noise and disturbance signals, seeded per docs/model.md, Random streams.

Every random signal of a batch element draws from a stream keyed by
``(element seed, stable hash of the signal's name)``. The streams are
counter-based (SplitMix64 of the key and the sample index), so a sample can be
drawn at any time inside compiled code without stored state, and an element's
signals depend only on its own config and seed: not on batch size, order,
chunking, executor or threads.

Signals:
    * sinusoid ``A sin(ω t + φ)``, relative (``p = p0 (1 + ·)``) or absolute (``p = p0 + ·``);
    * bounded Gaussian process (docs/model.md, Uncertainty and disturbances): ``w_k = A·clip(N(0,1), −3, 3)``
      resampled every ``interval`` seconds, then a first-order low-pass filter of
      time constant ``tau`` starting from 0, evaluated exactly between samples;
    * bounded disturbance ``d(t)``: uniform in ``[−bound, bound]`` per axis, held for ``hold`` s;
    * constant offsets;
    * the white noise driving the Dryden turbulence filters (stream ``wind``,
      :mod:`iicontrol.quadrotor.wind`).
"""

from __future__ import annotations

import math
import zlib

import numpy as np
from numba import njit

_MASK = (1 << 64) - 1


def signal_key(name: str) -> int:
    """Stable 32-bit hash of a signal name (CRC-32), part of every stream key."""
    return zlib.crc32(name.encode("utf-8"))


#: Stream keys of the built-in signals.
KEY_POSITION_NOISE = signal_key("sensor.position")
KEY_ATTITUDE_NOISE = signal_key("sensor.attitude")
KEY_RATE_NOISE = signal_key("sensor.body_rates")
KEY_DISTURBANCE = signal_key("disturbance")
KEY_WIND = signal_key("wind")


@njit(cache=True)
def splitmix64(x):
    """SplitMix64 finaliser on a uint64 (wrapping arithmetic)."""
    x = (x + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")  # inlined: callers pass literal channels, one specialisation each otherwise
def uniform01(seed, key, channel, index):
    """Uniform sample in (0, 1) of stream (seed, key), channel ``channel``, sample ``index``."""
    h = splitmix64(np.uint64(seed) ^ (np.uint64(key) << np.uint64(32)))
    h = splitmix64(h ^ np.uint64(channel))
    h = splitmix64(h ^ np.uint64(index))
    return ((h >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740994.0)


@njit(cache=True, inline="always")  # inlined, as uniform01
def standard_normal(seed, key, channel, index):
    """Draw a standard normal sample (Box-Muller on two counter-based uniforms)."""
    u1 = uniform01(seed, key, 2 * channel, index)
    u2 = uniform01(seed, key, 2 * channel + 1, index)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def held_index(t_held, interval):
    """Index of the sample held at time ``t_held`` for a sample interval ``interval``."""
    return int(math.floor(t_held / interval + 1e-9))


@njit(cache=True)
def gauss_knots(seed, key, amplitude, interval, tau, out):
    """Fill ``out[k] = (w_k, y_k)``: held sample and filter value at ``t = k·interval``.

    ``w_k = amplitude·clip(N(0,1), −3, 3)`` on ``[k·interval, (k+1)·interval)``;
    the low-pass filter ``y' = (w − y)/tau`` starts at ``y(0) = 0``.
    """
    decay = math.exp(-interval / tau) if tau > 0.0 else 0.0
    y = 0.0
    for k in range(out.shape[0]):
        w = amplitude * min(3.0, max(-3.0, standard_normal(seed, key, 0, k)))
        out[k, 0] = w
        out[k, 1] = y
        y = w + (y - w) * decay


@njit(cache=True, error_model="numpy", _nrt=False)  # called per stage: no refcounting (kernel.py)
def gauss_value(t, knots, interval, tau):
    """Bounded low-pass-filtered Gaussian process at ``t`` from its knots (exact between samples)."""
    if t <= 0.0:
        return 0.0
    k = int(math.floor(t / interval + 1e-9))  # same boundary tolerance as held_index
    if k >= knots.shape[0]:
        k = knots.shape[0] - 1
    w = knots[k, 0]
    if tau <= 0.0:
        return w
    return w + (knots[k, 1] - w) * math.exp(-(t - k * interval) / tau)


def gauss_process(times: np.ndarray, seed: int, name: str, amplitude: float, interval: float, tau: float):
    """Evaluate the bounded Gaussian process of signal ``name`` at ``times`` (numpy helper)."""
    times = np.asarray(times, dtype=np.float64)
    n = int(math.floor(float(times.max(initial=0.0)) / interval)) + 2
    knots = np.empty((n, 2))
    gauss_knots(seed, signal_key(name), amplitude, interval, tau, knots)
    return np.array([gauss_value(float(t), knots, interval, tau) for t in times])


def uniform_disturbance(times: np.ndarray, seed: int, bound, hold: float) -> np.ndarray:
    """Evaluate the held uniform disturbance d(t), shape (len(times), 3) (numpy helper)."""
    bound = np.broadcast_to(np.asarray(bound, dtype=np.float64), (3,))
    out = np.empty((len(times), 3))
    for i, t in enumerate(times):
        k = held_index(float(t), hold)
        for a in range(3):
            out[i, a] = bound[a] * (2.0 * uniform01(seed, KEY_DISTURBANCE, a, k) - 1.0)
    return out


def uncertain_parameter(
    times: np.ndarray,
    nominal: float,
    *,
    kind: str = "sine",
    amplitude: float = 0.0,
    frequency: float = 0.0,
    phase: float = 0.0,
    relative: bool = True,
    interval: float = 1.0,
    tau: float = 0.2,
    seed: int = 0,
    name: str = "k_r",
) -> np.ndarray:
    """Return the true value of a plant parameter over ``times``, as the plant sees it (numpy helper).

    The same signal as ``[uncertainty.<name>]`` gives inside the compiled closed loop
    (:func:`iicontrol.quadrotor.closed_loop.true_parameters`): ``kind`` ``sine``
    (``A sin(ω t + φ)``), ``gauss`` (bounded Gaussian process of stream
    ``"uncertainty.<name>"``), ``offset`` (constant ``A``) or ``none``; a relative
    variation gives ``p0 (1 + v)``, an absolute one ``p0 + v``.

    Args:
        times: Times, s, shape (n,).
        nominal: Nominal value ``p0`` (SI).
        kind: ``none``, ``sine``, ``gauss`` or ``offset``.
        amplitude: ``A`` (relative, or in the parameter's unit when ``relative`` is false).
        frequency: ω of ``sine``, rad/s.
        phase: φ of ``sine``, rad.
        relative: Relative (``p0 (1 + v)``) or absolute (``p0 + v``) variation.
        interval: ``gauss`` resampling interval, s.
        tau: ``gauss`` low-pass time constant, s.
        seed: Element seed (docs/model.md, Random streams).
        name: Plant parameter name (selects the random stream).

    Returns:
        The parameter's true values, shape (n,).

    """
    t = np.asarray(times, dtype=np.float64)
    if kind == "none":
        v = np.zeros_like(t)
    elif kind == "sine":
        v = amplitude * np.sin(frequency * t + phase)
    elif kind == "gauss":
        v = gauss_process(t, seed, f"uncertainty.{name}", amplitude, interval, tau)
    elif kind == "offset":
        v = np.full_like(t, amplitude)
    else:
        from ..errors import ConfigError

        raise ConfigError(f"kind: unknown uncertainty kind {kind!r}; allowed: none, sine, gauss, offset")
    return nominal * (1.0 + v) if relative else nominal + v

"""Parameter and reference signals of the drilling scenarios (SPEC section 2, 6.10).

Random parameters ("gaussian" in the thesis, §8.4) follow SPEC section 2: a
held sample ``w_k = clip(N(mean, sd²), lo, hi)`` drawn every ``hold`` metres,
passed through a first-order low-pass filter of distance constant ``tau``::

    y' = (w_k − y)/tau  on [k·hold, (k+1)·hold),   y(0) = w_0

The filter of a held input is solved exactly, ``y(s) = w_k + (y_k − w_k)
exp(−(s − k·hold)/tau)`` with the knot values ``y_k`` precomputed, so nothing
random is integrated and the signal is bounded in [lo, hi] with a bounded
derivative (Assumption 8.1). Each random signal draws from its own generator
seeded by (element seed, CRC-32 of the signal name) (SPEC 6.10), so a run's
parameters depend only on its own seed and the signal's name.

References: ``sine-ramp`` ``H_ref = A sin(ω s) + slope·s`` (thesis §8.4) and
``piecewise-psi``: a piecewise-constant Ψ_ref with ``H_ref = ∫Ψ_ref``.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit


class HeldSignal(NamedTuple):
    """A held-and-filtered signal in compiled form.

    Attributes:
        w: Held input values per knot, shape (n_knots,).
        y0: Filter output at the knots, shape (n_knots,).
        hold: Knot spacing (m); a very large value for a constant.
        tau: Low-pass distance constant (m); 0 for no filter.

    """

    w: np.ndarray
    y0: np.ndarray
    hold: float
    tau: float


def stream(seed: int, name: str) -> np.random.Generator:
    """Return the generator of signal ``name`` in batch element ``seed`` (SPEC 6.10)."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode())])


def constant_signal(value: float) -> HeldSignal:
    """Return a constant signal."""
    v = np.array([float(value)])
    return HeldSignal(v, v.copy(), 1e300, 0.0)


def gauss_signal(
    seed: int,
    name: str,
    *,
    mean: float,
    sd: float,
    lo: float,
    hi: float,
    hold: float,
    tau: float,
    length: float,
) -> HeldSignal:
    """Clipped Gaussian samples held every ``hold`` metres and low-pass filtered (exactly).

    Args:
        seed: Element seed.
        name: Signal name (e.g. ``"K_anis"``), hashed into the stream.
        mean: Mean of the normal distribution.
        sd: Standard deviation, ≥ 0.
        lo: Lower clip.
        hi: Upper clip.
        hold: Resampling distance, m.
        tau: Low-pass distance constant, m (0: no filter).
        length: Distance to cover, m.

    """
    n = int(math.floor(length / hold)) + 2
    w = np.clip(stream(seed, name).normal(mean, sd, n), lo, hi)
    y0 = np.empty(n)
    y0[0] = w[0]
    decay = math.exp(-hold / tau) if tau > 0 else 0.0
    for k in range(n - 1):
        y0[k + 1] = w[k] + (y0[k] - w[k]) * decay
    return HeldSignal(w, y0, float(hold), float(tau))


@njit(cache=True)
def signal_eval(w, y0, hold, tau, s):
    """Value of a :class:`HeldSignal` at distance ``s`` (exact first-order filter of a held input)."""
    k = int(s / hold)
    if k < 0:
        k = 0
    if k > w.shape[0] - 1:
        k = w.shape[0] - 1
    if tau > 0.0:
        return w[k] + (y0[k] - w[k]) * math.exp(-(s - k * hold) / tau)
    return w[k]


def evaluate(signal: HeldSignal, s) -> np.ndarray:
    """Vectorised evaluation of a signal at distances ``s`` (Python convenience)."""
    s = np.atleast_1d(np.asarray(s, dtype=np.float64))
    return np.array([signal_eval(signal.w, signal.y0, signal.hold, signal.tau, float(v)) for v in s])


class PiecewisePsi(NamedTuple):
    """Piecewise-constant Ψ_ref in compiled form.

    Attributes:
        starts: Segment starts (m), first 0, shape (n,).
        values: Ψ_ref on each segment (rad), shape (n,).
        h_start: H_ref at each segment start (m), shape (n,).

    """

    starts: np.ndarray
    values: np.ndarray
    h_start: np.ndarray


def piecewise_psi(breakpoints: Sequence[float], values: Sequence[float], h0: float = 0.0) -> PiecewisePsi:
    """Build a piecewise-constant Ψ_ref: ``values[i]`` on [breakpoints[i−1], breakpoints[i])."""
    starts = np.concatenate([[0.0], np.asarray(breakpoints, dtype=np.float64)])
    vals = np.asarray(values, dtype=np.float64)
    hs = np.empty_like(starts)
    hs[0] = h0
    for i in range(1, starts.shape[0]):
        hs[i] = hs[i - 1] + vals[i - 1] * (starts[i] - starts[i - 1])
    return PiecewisePsi(starts, vals, hs)


@njit(cache=True)
def reference_eval(kind, amp, freq, slope, offset, starts, values, h_start, s):
    """(H_ref, Ψ_ref) at ``s``: kind 0 sine-ramp, kind 1 piecewise-Ψ (right-continuous)."""
    if kind == 0:
        return amp * math.sin(freq * s) + slope * s + offset, amp * freq * math.cos(freq * s) + slope
    i = 0
    for q in range(1, starts.shape[0]):
        if s >= starts[q]:
            i = q
    return h_start[i] + values[i] * (s - starts[i]), values[i]

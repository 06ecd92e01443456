"""Parameter and reference signals of the drilling scenarios (thesis §8.4).

Random parameters (the "gaussian" K_anis and WOB of thesis §8.4; docs/model.md,
Drilling references and random parameters) are bounded Gaussian processes of the
drilled distance ``s``: a held sample ``w_k = clip(N(mean, sd²), lo, hi)`` drawn
every ``hold`` metres, passed through a first-order low-pass filter of distance
constant ``tau`` that starts at the first sample::

    y' = (w_k − y)/tau  on [k·hold, (k+1)·hold),   y(0) = w_0

The filter of a held input is solved exactly between samples, so nothing random
is integrated, and the signal stays in [lo, hi] (a convex combination of the
samples) with a bounded derivative (Assumption 8.1).

The samples come from the package's one counter-based random scheme
(:mod:`iicontrol.sim.signals`; docs/model.md, Random streams): sample k of a
signal is ``standard_normal(seed, key, 0, k)`` with ``key`` the CRC-32 of the
stream name ``"uncertainty.<parameter>"``, so a run's parameters depend only on
its own seed and the signal's name, never on batch size, order or threads. The
knots hold the samples and the filter values at the knots as deviations from
the start value ``y(0)``, the layout that
:func:`iicontrol.sim.signals.gauss_value` evaluates (it is 0 at ``s = 0``).

References: ``sine-ramp`` ``H_ref = A sin(ω s) + slope·s`` (thesis §8.4) and
``piecewise-psi``: a piecewise-constant Ψ_ref with ``H_ref = ∫Ψ_ref``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim.signals import gauss_value, signal_key, standard_normal


class HeldSignal(NamedTuple):
    """A parameter signal in compiled form: ``centre + gauss_value(s, knots, hold, tau)``.

    Attributes:
        centre: Value at s = 0, which the knots are deviations from (the first sample ``w_0``;
            the value of a constant).
        knots: Per knot k, the held sample ``w_k`` and the filter value ``y_k`` at
            ``s = k·hold``, both minus ``centre``, shape (n_knots, 2); all zero for a constant.
        hold: Knot spacing, m (a very large value for a constant).
        tau: Low-pass distance constant, m (0: no filter).

    """

    centre: float
    knots: np.ndarray
    hold: float
    tau: float


def stream_name(parameter: str) -> str:
    """Name of the random stream of a drilling parameter (``"K_anis"`` -> ``"uncertainty.K_anis"``)."""
    return f"uncertainty.{parameter}"


def constant_signal(value: float) -> HeldSignal:
    """Return a constant signal."""
    return HeldSignal(float(value), np.zeros((1, 2)), 1e300, 0.0)


@njit(cache=True)
def clipped_gauss_knots(seed, key, mean, sd, lo, hi, hold, tau, out):
    """Fill ``out[k] = (w_k − w_0, y_k − w_0)`` for the process of the module docstring; return ``w_0``.

    Args:
        seed: Element seed (non-negative integer).
        key: Stream key, :func:`iicontrol.sim.signals.signal_key` of the stream name.
        mean: Mean of the normal distribution.
        sd: Standard deviation, ≥ 0.
        lo: Lower clip.
        hi: Upper clip.
        hold: Resampling distance, m.
        tau: Low-pass distance constant, m (0: no filter).
        out: Output, shape (n_knots, 2).

    Returns:
        The first sample ``w_0`` (the value at s = 0).

    """
    decay = math.exp(-hold / tau) if tau > 0.0 else 0.0
    w0 = min(hi, max(lo, mean + sd * standard_normal(seed, key, 0, 0)))
    y = 0.0
    for k in range(out.shape[0]):
        w = min(hi, max(lo, mean + sd * standard_normal(seed, key, 0, k))) - w0
        out[k, 0] = w
        out[k, 1] = y
        y = w + (y - w) * decay
    return w0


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
        name: Parameter name (e.g. ``"K_anis"``); its stream is :func:`stream_name`.
        mean: Mean of the normal distribution.
        sd: Standard deviation, ≥ 0.
        lo: Lower clip.
        hi: Upper clip.
        hold: Resampling distance, m.
        tau: Low-pass distance constant, m (0: no filter).
        length: Distance to cover, m.

    Returns:
        The signal; beyond ``length`` it keeps its last sample.

    """
    knots = np.empty((int(math.floor(length / hold)) + 2, 2))
    w0 = clipped_gauss_knots(
        int(seed), signal_key(stream_name(name)), float(mean), float(sd), float(lo), float(hi),
        float(hold), float(tau), knots,
    )
    return HeldSignal(float(w0), knots, float(hold), float(tau))


@njit(cache=True)
def signal_eval(centre, knots, hold, tau, s):
    """Value of a :class:`HeldSignal` at distance ``s`` ≥ 0 (exact first-order filter of a held input)."""
    return centre + gauss_value(s, knots, hold, tau)


@njit(cache=True)
def _signal_values(centre, knots, hold, tau, s, out):
    for i in range(s.shape[0]):
        out[i] = signal_eval(centre, knots, hold, tau, s[i])


def evaluate(signal: HeldSignal, s) -> np.ndarray:
    """Values of a signal at distances ``s`` ≥ 0 (m), shape (n,) (Python convenience)."""
    s = np.ascontiguousarray(np.atleast_1d(np.asarray(s, dtype=np.float64)))
    out = np.empty(s.shape[0])
    _signal_values(signal.centre, signal.knots, signal.hold, signal.tau, s, out)
    return out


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

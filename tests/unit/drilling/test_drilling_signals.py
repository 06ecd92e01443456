"""Random drilling parameters: counter-based streams, and the statistics of the process they define.

The process (thesis §8.4, "gaussian" K_anis and WOB): ``w_k = clip(N(mean, sd²), lo, hi)`` held on
``[k·hold, (k+1)·hold)``, low-pass filtered ``y' = (w_k − y)/tau`` from ``y(0) = w_0``. With
``ρ = exp(−hold/tau)``, ``e(u) = exp(−u/tau)`` and the stationary knot variance
``V_y = V_w (1 − ρ)/(1 + ρ)``, the covariance of ``y(s1)``, ``y(s2)`` (s1 ≤ s2, phases u1, u2 in their
segments, m segments apart) is::

    m = 0:  (1 − e(u1))(1 − e(u2)) V_w + e(u1) e(u2) V_y
    m ≥ 1:  e(u2) [ (1 − ρ) ρ^(m−1) (1 − e(u1)) V_w + ρ^m e(u1) V_y ]

The tests compare mean, standard deviation, autocovariance and correlation time over many seeds
with these formulas and the moments of the clipped normal, away from the start (where the phase of
the knots has been forgotten) and at the start (``y(0) = w_0``, a clipped normal sample).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from iicontrol.drilling.signals import constant_signal, evaluate, gauss_signal, stream_name
from iicontrol.sim.signals import signal_key, standard_normal

K_ANIS = {"mean": 5.5, "sd": 1.5, "lo": 1.0, "hi": 10.0, "hold": 5.0, "tau": 1.0}
# an asymmetric clip and another hold/tau, so the general clip and filter formulas are exercised
WOB = {"mean": 6.95e4, "sd": 6.5e3, "lo": 6.2e4, "hi": 8.9e4, "hold": 2.0, "tau": 0.5}


def clipped_normal_moments(mean: float, sd: float, lo: float, hi: float) -> tuple[float, float]:
    """Mean and variance of clip(X, lo, hi) for X ~ N(mean, sd²)."""
    a, b = (lo - mean) / sd, (hi - mean) / sd

    def cdf(z: float) -> float:
        return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))

    def pdf(z: float) -> float:
        return math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)

    inside = cdf(b) - cdf(a)
    m1 = lo * cdf(a) + hi * (1 - cdf(b)) + mean * inside + sd * (pdf(a) - pdf(b))
    m2 = (
        lo**2 * cdf(a) + hi**2 * (1 - cdf(b)) + (mean**2 + sd**2) * inside
        + 2 * mean * sd * (pdf(a) - pdf(b)) + sd**2 * (a * pdf(a) - b * pdf(b))
    )
    return m1, m2 - m1 * m1


def exact_covariance(s1: np.ndarray, s2: np.ndarray, var_w: float, hold: float, tau: float) -> np.ndarray:
    """Stationary covariance of y(s1), y(s2) for s1 <= s2 (module docstring), elementwise."""
    k1, k2 = np.floor(s1 / hold), np.floor(s2 / hold)
    m = k2 - k1
    e1, e2 = np.exp(-(s1 - k1 * hold) / tau), np.exp(-(s2 - k2 * hold) / tau)
    rho = math.exp(-hold / tau)
    var_y = var_w * (1 - rho) / (1 + rho)
    same = (1 - e1) * (1 - e2) * var_w + e1 * e2 * var_y
    later = e2 * ((1 - rho) * rho ** np.maximum(m - 1, 0) * (1 - e1) * var_w + rho**m * e1 * var_y)
    return np.where(m == 0, same, later)


def realisations(name: str, process: dict, seeds: int, s: np.ndarray) -> np.ndarray:
    """Values of the signal at ``s`` for seeds 0 … seeds − 1, shape (seeds, len(s))."""
    return np.array([evaluate(gauss_signal(seed, name, length=float(s[-1]), **process), s) for seed in range(seeds)])


@pytest.mark.parametrize(("name", "process"), [("K_anis", K_ANIS), ("WOB", WOB)])
def test_realisations_have_the_moments_and_correlation_of_the_definition(name, process):
    ds, seeds = 0.1, 1500
    s = np.arange(200, 2001) * ds  # [20, 200] m: the start is forgotten (rho^4 < 1e-8 at 20 m)
    y = realisations(name, process, seeds, s)
    mean, var_w = clipped_normal_moments(process["mean"], process["sd"], process["lo"], process["hi"])
    hold, tau = process["hold"], process["tau"]
    lags = np.arange(0, int(4 * hold / ds) + 1)
    exact = np.array([np.mean(exact_covariance(s[: s.size - L], s[L:], var_w, hold, tau)) for L in lags])
    yc = y - mean
    empirical = np.array([np.mean(yc[:, : s.size - L] * yc[:, L:]) for L in lags])
    t_corr_exact = np.trapezoid(exact, dx=ds) / exact[0]
    t_corr = np.trapezoid(empirical, dx=ds) / empirical[0]
    # standard error of the pooled mean: variance x 2 T_corr / (seeds x window length)
    se_mean = math.sqrt(exact[0] * 2 * t_corr_exact / (seeds * (s[-1] - s[0])))
    assert abs(y.mean() - mean) < 4 * se_mean, (y.mean(), mean, se_mean)
    assert y.std() == pytest.approx(math.sqrt(exact[0]), rel=0.015)
    assert np.max(np.abs(empirical - exact)) < 0.02 * exact[0]
    assert t_corr == pytest.approx(t_corr_exact, rel=0.03)
    assert np.all((y >= process["lo"]) & (y <= process["hi"]))


@pytest.mark.parametrize(("name", "process"), [("K_anis", K_ANIS), ("WOB", WOB)])
def test_the_process_starts_at_a_clipped_normal_sample(name, process):
    seeds = 4000
    start = realisations(name, process, seeds, np.array([0.0, 0.5 * process["hold"]]))
    mean, var_w = clipped_normal_moments(process["mean"], process["sd"], process["lo"], process["hi"])
    assert abs(start[:, 0].mean() - mean) < 4 * math.sqrt(var_w / seeds)
    assert start[:, 0].std() == pytest.approx(math.sqrt(var_w), rel=0.05)
    # the filter starts at the held sample, so the first segment is constant
    assert np.array_equal(start[:, 0], start[:, 1])


def test_parameters_are_independent_streams():
    s = np.arange(200, 2001) * 0.1
    k = realisations("K_anis", K_ANIS, 400, s)
    w = realisations("WOB", WOB, 400, s)
    corr = np.mean((k - k.mean()) * (w - w.mean())) / (k.std() * w.std())
    # about 400 x 180 m / (2 x 3 m) = 1.2e4 independent pairs: |corr| ~ 1e-2 at most
    assert abs(corr) < 0.04, corr
    # and one seed's realisation is no shifted copy of another's
    assert abs(np.corrcoef(k[0], k[1])[0, 1]) < 0.5


def test_knots_are_the_counter_based_draws_of_the_named_stream():
    process = dict(K_ANIS)
    a = gauss_signal(3, "K_anis", length=100.0, **process)
    b = gauss_signal(3, "K_anis", length=300.0, **process)
    c = gauss_signal(3, "WOB", length=100.0, **process)
    other_seed = gauss_signal(4, "K_anis", length=100.0, **process)
    assert np.array_equal(a.knots, b.knots[: a.knots.shape[0]])  # depends on seed and name only
    assert not np.array_equal(a.knots, c.knots)
    assert not np.array_equal(a.knots, other_seed.knots)
    key = signal_key(stream_name("K_anis"))
    assert stream_name("K_anis") == "uncertainty.K_anis"
    draws = np.array([standard_normal(3, key, 0, k) for k in range(a.knots.shape[0])])
    samples = np.minimum(10.0, np.maximum(1.0, 5.5 + 1.5 * draws))
    assert a.centre == samples[0]
    w = samples - samples[0]
    assert np.array_equal(a.knots[:, 0], w)
    # exact filter of the held samples, starting at the first one (deviation 0)
    y = a.knots[:, 1]
    assert y[0] == 0.0 and w[0] == 0.0
    assert np.allclose(y[1:], w[:-1] + (y[:-1] - w[:-1]) * math.exp(-5.0), rtol=0, atol=1e-14)
    assert evaluate(a, [0.0, 2.5])[0] == samples[0]
    # continuous at the knots, exact between them
    knot = 3 * 5.0
    left = evaluate(a, [knot - 1e-7])[0]
    assert left == pytest.approx(a.centre + y[3], abs=1e-6)
    mid = evaluate(a, [knot + 0.4])[0]
    assert mid == pytest.approx(samples[3] + (y[3] - w[3]) * math.exp(-0.4), abs=1e-13)


def test_constant_signal_is_exactly_its_value():
    sig = constant_signal(8.9e4)
    assert np.array_equal(evaluate(sig, [0.0, 1e-3, 57.3, 1e4]), np.full(4, 8.9e4))


def test_unfiltered_signal_is_the_held_sample():
    a = gauss_signal(1, "K_anis", length=50.0, **{**K_ANIS, "tau": 0.0})
    s = np.array([0.0, 4.9, 5.0, 12.0])
    assert np.array_equal(evaluate(a, s), a.centre + a.knots[[0, 0, 1, 2], 0])

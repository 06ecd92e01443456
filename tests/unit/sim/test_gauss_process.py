r"""The bounded Gaussian uncertainty process checked against its definition (docs/model.md, thesis section 7.3).

Definition: held samples ``w_k = A clip(Z_k, -3, 3)``, ``Z_k ~ N(0, 1)`` i.i.d., on ``[k I, (k+1) I)``
(sigma = amplitude ``A``, clipped at 3 sigma), passed through the low-pass filter ``v' = (w_k - v)/tau``
with ``v(0) = 0``. Every expected value below is a closed form of that definition (scipy.stats gives the
normal tail), never an earlier output of the code:

* unclipped draws (``|w| < 3A``) are ``A`` times a normal truncated to (-3, 3), whose standard deviation is
  ``A sqrt(1 - 2 c phi(c) / (1 - 2 Phi(-c)))`` with ``c = 3`` (0.98659 A);
* the clipped fraction ``P(|Z| >= 3) = 2 Phi(-3)`` (0.0027), and ``max |w| = 3A`` is attained;
* with ``sigma_c^2 = A^2 Var(clip(Z, -3, 3)) = A^2 [1 - 2 Phi(-c) - 2 c phi(c) + 2 c^2 Phi(-c)]`` and the knot
  decay ``d = exp(-I/tau)``, the filter at the knots ``y_{k+1} = w_k + (y_k - w_k) d`` is, after the start-up
  transient (``d^{2k}`` < 1e-40 from k = 10), stationary with ``Var(y_k) = sigma_c^2 (1 - d)/(1 + d)``;
* inside an interval ``v(kI + s) = w_k + (y_k - w_k) e^{-s/tau}``, and ``y_k`` is independent of ``w_k``, so
  the correlation of ``v(kI)`` and ``v(kI + tau)`` (lag tau from the knot) is, with ``r = (1 - d)/(1 + d)``,
  ``e^{-1} sqrt(r) / sqrt((1 - e^{-1})^2 + e^{-2} r)`` (0.5005 for I = 1 s, tau = 0.2 s);
* pathwise, ``v`` is continuous at the knots and obeys ``v' = (w_k - v)/tau`` between them.

Tolerances are 5 standard errors of the estimator over n draws (false-alarm probability below 1e-6 each):
mean ``sigma/sqrt(n)``; sample standard deviation (relative) ``sqrt((kappa - 1)/(4 n))``, bounded with the
normal kurtosis ``kappa = 3`` (the truncated and clipped normals have kappa < 3); sample variance
(relative) ``sqrt((kappa - 1)/n)``; a proportion ``sqrt(p (1 - p)/n)``; a correlation
``(1 - rho^2)/sqrt(n)``. The knot values are a first-order autoregression with coefficient d = 0.0067,
whose effect on these standard errors (a factor ``1 + O(d^2)``) is negligible; consecutive pairs of the
correlation test share a draw, and 40 independent replicates of 20 seeds gave a spread of the sample
correlation of 0.0033 against the i.i.d. formula's 0.0038, so that formula stays a safe bound.
With n = 200 000 draws the checks separate the definition from each of these errors: sigma halved
(std 0.49 A), clipping at 2 sigma (no draw at 3A, 4.6 % clipped), tau doubled (knot variance ratio 0.848
instead of 0.987, lag-tau correlation 0.82 or 0.47 instead of 0.50, derivative off by a factor 2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

AMPLITUDE = 0.2  # relative amplitude A of ch7-adaptive's k_r(t), I_R(t)
INTERVAL = 1.0  # resampling interval I, s
TAU = 0.2  # low-pass time constant, s
N_SEEDS = 100
N_KNOTS = 2000  # per seed: N_SEEDS * N_KNOTS = 200 000 draws
BURN_IN = 10  # knots skipped before the filter is stationary (d^(2k) < 1e-40)
C = 3.0  # clip at C sigma
Z5 = 5.0  # tolerance in standard errors


def _signals():
    """The module under test (the one import to update if it moves)."""
    from iicontrol.sim import signals

    return signals


def _knots(seed: int, amplitude: float = AMPLITUDE, n: int = N_KNOTS) -> np.ndarray:
    sig = _signals()
    out = np.empty((n, 2))
    sig.gauss_knots(seed, sig.signal_key("uncertainty.k_r"), amplitude, INTERVAL, TAU, out)
    return out


def _process(times: np.ndarray, seed: int) -> np.ndarray:
    return _signals().gauss_process(times, seed, "uncertainty.k_r", AMPLITUDE, INTERVAL, TAU)


@pytest.fixture(scope="module")
def draws() -> np.ndarray:
    """Held samples w_k of N_SEEDS seeds, shape (N_SEEDS * N_KNOTS,)."""
    return np.concatenate([_knots(seed)[:, 0] for seed in range(N_SEEDS)])


def test_unclipped_draws_have_standard_deviation_amplitude(draws: np.ndarray) -> None:
    z = draws / AMPLITUDE
    inside = z[np.abs(z) < C * (1 - 1e-12)]
    truncated_var = 1.0 - 2.0 * C * stats.norm.pdf(C) / (1.0 - 2.0 * stats.norm.sf(C))
    n = inside.size
    assert abs(inside.mean()) < Z5 * math.sqrt(truncated_var / n)
    rel_se = math.sqrt((3.0 - 1.0) / (4.0 * n))
    assert abs(inside.std(ddof=1) / math.sqrt(truncated_var) - 1.0) < Z5 * rel_se


def test_draws_are_clipped_at_three_sigma_with_the_normal_tail_fraction(draws: np.ndarray) -> None:
    bound = C * AMPLITUDE
    assert np.abs(draws).max() == pytest.approx(bound, rel=1e-12)  # attained, never exceeded
    assert np.all(np.abs(draws) <= bound * (1 + 1e-12))
    clipped = np.isclose(np.abs(draws), bound, rtol=1e-12, atol=0.0)
    p = 2.0 * stats.norm.sf(C)
    n = draws.size
    assert abs(clipped.mean() - p) < Z5 * math.sqrt(p * (1 - p) / n)
    assert abs(np.mean(draws[clipped] > 0) - 0.5) < Z5 * math.sqrt(0.25 / clipped.sum())  # symmetric tails


def test_process_stays_within_three_sigma() -> None:
    t = np.linspace(0.0, 400.0, 40_001)
    for seed in range(5):
        assert np.abs(_process(t, seed)).max() <= C * AMPLITUDE * (1 + 1e-12)


def _clipped_variance(c: float) -> float:
    tail = stats.norm.sf(c)
    return 1.0 - 2.0 * tail - 2.0 * c * stats.norm.pdf(c) + 2.0 * c**2 * tail


def test_filter_variance_at_the_knots() -> None:
    k = np.arange(BURN_IN, N_KNOTS)
    y = np.concatenate([_process(k * INTERVAL, seed) for seed in range(N_SEEDS)])
    d = math.exp(-INTERVAL / TAU)
    expected = AMPLITUDE**2 * _clipped_variance(C) * (1 - d) / (1 + d)
    n = y.size
    assert abs(np.mean(y)) < Z5 * math.sqrt(expected / n)
    assert abs(y.var(ddof=1) / expected - 1.0) < Z5 * math.sqrt((3.0 - 1.0) / n)


def test_correlation_at_lag_tau_after_a_knot() -> None:
    k = np.arange(BURN_IN, N_KNOTS)
    at_knot, after = [], []
    for seed in range(N_SEEDS):
        v = _process(np.concatenate([k * INTERVAL, k * INTERVAL + TAU]), seed)
        at_knot.append(v[: k.size])
        after.append(v[k.size :])
    rho_hat = np.corrcoef(np.concatenate(at_knot), np.concatenate(after))[0, 1]
    r = math.tanh(INTERVAL / (2 * TAU))  # (1 - d)/(1 + d), d = exp(-I/tau)
    e1 = math.exp(-1.0)
    rho = e1 * math.sqrt(r) / math.sqrt((1 - e1) ** 2 + e1**2 * r)
    n = k.size * N_SEEDS
    assert abs(rho_hat - rho) < Z5 * (1 - rho**2) / math.sqrt(n)


def test_filter_obeys_its_differential_equation_between_knots() -> None:
    """Central differences (error h^2 max|v'''| / 6 < 1e-10 here) against v' = (w_k - v)/tau."""
    seed, h = 3, 1e-5
    w = _knots(seed, n=60)[:, 0]
    k = np.repeat(np.arange(1, 50), 4)
    s = np.tile([0.05, 0.2, 0.5, 0.9], 49) * INTERVAL
    t = k * INTERVAL + s
    v = _process(t, seed)
    dv = (_process(t + h, seed) - _process(t - h, seed)) / (2 * h)
    np.testing.assert_allclose(dv, (w[k] - v) / TAU, rtol=1e-6, atol=1e-9)


def test_filter_is_continuous_at_the_knots() -> None:
    """|v(kI) - v(kI - delta)| <= delta max|v'| with max|v'| <= 2 * 3A / tau (|w - v| <= 6A)."""
    seed, delta = 4, 1e-6
    k = np.arange(1, 200)
    jump = _process(k * INTERVAL, seed) - _process(k * INTERVAL - delta, seed)
    assert np.abs(jump).max() <= delta * 2 * C * AMPLITUDE / TAU

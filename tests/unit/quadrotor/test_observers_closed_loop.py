"""Observers inside the compiled closed loop: F12, F13, noise gains, status, determinism.

The observers are those of docs/model.md, Velocity observers, wired as in Closed-loop wiring.

Noise statistics are compared with the exact stationary variance of the error
equations driven by the held (zero-order-hold) measurement noise, computed here
independently by discretising the error dynamics over one sensor period:

* I&I: with ``z = ζ̂ − η̇1`` and ``y = η1 + n``, ``z = w + λn`` where
  ``ẇ = −(λ+κ)w − λ(λ+κ)n``: the error is driven by the noise alone, whatever the
  closed loop does (ū from the commanded thrust and exact attitude equals the plant's
  input when no rotor force is clipped). At step points ``std(z) = λσ·sqrt(2/(1+q))``,
  ``q = e^{−(λ+κ)T_s}``, i.e. ``≈ λσ`` (F12: 1.0017 λσ at the defaults).
* Luenberger: ``ė = (A − LC)e + L n``; the velocity error is ``e2`` (no feedthrough).

Statistical tolerance: the in-loop metrics use every step point with ``t >= 5 s``
(N ≈ 25 000 at dt = 1e-3 s, 30 s). For the I&I error, whose samples are dominated by
the independent term λn_k, the relative standard error of a sample standard
deviation is ``1/sqrt(2N) ≈ 0.45 %``; the 2.5 % tolerance is above 5 standard errors.
The Luenberger error is correlated over about ``1/p1`` s, leaving a few hundred
independent samples (standard error ≈ 3 % per axis); the three axes are pooled and
compared with a 10 % tolerance (above 5 standard errors of the pooled estimate).
The runs are seeded, so these tests are deterministic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_lyapunov

from iicontrol.quadrotor.observers import luenberger_gains
from iicontrol.quadrotor.simulate import run_kernel, simulate

KAPPA = 0.95 / 0.52
SIGMA = 0.01


def held_noise_variance(F, b, c, d, sigma, period, dt):
    """Mean variance over the step points of ``c x + d n`` for ``ẋ = F x + b n``, n held per ``period``.

    The noise sample n_k is held on [k T, (k+1) T); the steps of length ``dt`` divide T.
    Returns the average over the ``T/dt`` phases of the stationary variance.
    """
    F = np.atleast_2d(F)
    b = np.asarray(b, dtype=float).reshape(-1, 1)
    c = np.asarray(c, dtype=float).reshape(1, -1)
    n = F.shape[0]

    def discretise(h):
        big = np.zeros((n + 1, n + 1))
        big[:n, :n] = F * h
        big[:n, n:] = b * h
        e = expm(big)
        return e[:n, :n], e[:n, n:]

    phi, gam = discretise(period)
    P = solve_discrete_lyapunov(phi, sigma**2 * gam @ gam.T)
    phases = int(round(period / dt))
    total = 0.0
    for m in range(phases):
        pm, gm = discretise(m * dt) if m else (np.eye(n), np.zeros((n, 1)))
        total += (c @ pm @ P @ pm.T @ c.T).item() + sigma**2 * ((c @ gm).item() + d) ** 2
    return total / phases


def _noisy(make_short_config, kind, **extra):
    dotted = {"observer.kind": kind, "sensor.position_sigma": SIGMA, "sensor.rate": 1000.0, **extra}
    return make_short_config(30.0, **dotted)


def _metrics(cfgs):
    from iicontrol.quadrotor.simulate import metrics_from_row

    out = run_kernel(cfgs, keep_timeseries=False)
    return [metrics_from_row(m, c) for m, c in zip(out.metrics, cfgs, strict=True)]


def test_f12_error_decays_exactly_in_closed_loop(make_short_config):
    v0 = np.array([0.3, -0.2, 0.1])
    cfg = make_short_config(2.0, **{"observer.kind": "ii", "initial.velocity": v0.tolist()})
    res = simulate([cfg])[0]
    t = res["t"]
    decay = np.exp(-(5.0 + KAPPA) * t)
    assert res.metrics["clipped_steps"] == 0
    for i, axis in enumerate(("vx", "vy", "vz")):
        z = res[f"{axis}_hat"] - res[axis]
        np.testing.assert_allclose(z, -v0[i] * decay, atol=1e-10)


@pytest.mark.parametrize("kind", ["ii", "luenberger"])
def test_observer_input_uses_the_attitude_flown_with_the_ideal_inner_loop(make_short_config, kind):
    """With ``inner.controller = "ideal"`` (η2 := η2d) ū must use η2d, not the frozen attitude state."""
    v0 = np.array([0.3, -0.2, 0.1])
    cfg = make_short_config(
        3.0, **{"inner.controller": "ideal", "observer.kind": kind, "initial.velocity": v0.tolist()}
    )  # fmt: skip
    res = simulate([cfg])[0]
    t = res["t"][::30]
    if kind == "ii":
        expected = -v0[:, None] * np.exp(-(5.0 + KAPPA) * t)[None, :]
    else:
        l1, l2 = luenberger_gains(8.0, 12.0, KAPPA)
        F = np.array([[-l1, 1.0], [-l2, -KAPPA]])
        expected = np.array([[(expm(F * s) @ [0.0, -v])[1] for s in t] for v in v0])
    for i, axis in enumerate(("vx", "vy", "vz")):
        np.testing.assert_allclose((res[f"{axis}_hat"] - res[axis])[::30], expected[i], atol=1e-9)


def test_f13_luenberger_error_follows_its_poles_in_closed_loop(make_short_config):
    v0 = np.array([0.3, -0.2, 0.1])
    cfg = make_short_config(2.0, **{"observer.kind": "luenberger", "initial.velocity": v0.tolist()})
    res = simulate([cfg])[0]
    l1, l2 = luenberger_gains(8.0, 12.0, KAPPA)
    F = np.array([[-l1, 1.0], [-l2, -KAPPA]])
    t = res["t"][::50]
    for i, axis in enumerate(("vx", "vy", "vz")):
        expected = np.array([(expm(F * s) @ np.array([0.0, -v0[i]]))[1] for s in t])
        z = (res[f"{axis}_hat"] - res[axis])[::50]
        np.testing.assert_allclose(z, expected, atol=1e-10)


def test_f12_bias_under_a_drag_mismatch_in_a_constant_climb(make_short_config):
    """Vertical climb at v_z (helix of radius 0): steady state ``z = (κ − κ̂) v_z / (λ + κ̂)``."""
    k_t_obs, v_z, lam = 0.5, 0.5, 5.0
    cfg = make_short_config(
        25.0,
        **{
            "observer.kind": "ii", "observer.k_t": k_t_obs, "reference.radius": 0.0,
            "reference.climb_rate": v_z, "initial.position": [0.0, 0.0, 0.0],
        },
    )  # fmt: skip
    res = simulate([cfg])[0]
    kappa_hat = k_t_obs / 0.52
    z_ss = (KAPPA - kappa_hat) * v_z / (lam + kappa_hat)
    assert res["vz"][-1] == pytest.approx(v_z, rel=1e-6)
    assert (res["vz_hat"] - res["vz"])[-1] == pytest.approx(z_ss, rel=1e-6)
    assert abs(z_ss) > 0.05  # the bias is not small: κ̂ must come from the plant, not a guess


def test_f12_noise_gain_is_lambda_sigma(make_short_config):
    lam = 5.0
    (m,) = _metrics([_noisy(make_short_config, "ii")])
    a = lam + KAPPA
    exact = math.sqrt(held_noise_variance(-a, -lam * a, 1.0, lam, SIGMA, 1e-3, 1e-3))
    q = math.exp(-a * 1e-3)
    assert exact == pytest.approx(lam * SIGMA * math.sqrt(2.0 / (1.0 + q)), rel=1e-9)
    assert exact == pytest.approx(lam * SIGMA, rel=0.005)  # F12: ≈ λσ
    for std, mean in zip(m["vel_est_err_std"], m["vel_est_err_mean"], strict=True):
        assert std == pytest.approx(exact, rel=0.025)
        assert abs(mean) < 5.0 * exact / math.sqrt(25_000)


@pytest.mark.parametrize("rate", [1000.0, 250.0])
def test_luenberger_noise_gain_matches_the_held_noise_variance(make_short_config, rate):
    (m,) = _metrics([_noisy(make_short_config, "luenberger", **{"sensor.rate": rate})])
    l1, l2 = luenberger_gains(8.0, 12.0, KAPPA)
    F = np.array([[-l1, 1.0], [-l2, -KAPPA]])
    exact = held_noise_variance(F, [l1, l2], [0.0, 1.0], 0.0, SIGMA, 1.0 / rate, 1e-3)
    pooled = float(np.mean(np.square(m["vel_est_err_std"])))
    assert math.sqrt(pooled) == pytest.approx(math.sqrt(exact), rel=0.10)


def test_luenberger_error_std_scales_with_the_root_of_the_sample_period(make_short_config):
    """docs/model.md, Position sensor: Luenberger error std ∝ sqrt(T_s); the I&I error std ≈ λσ does not change."""
    cfgs = [
        _noisy(make_short_config, kind, **{"sensor.rate": rate})
        for kind in ("luenberger", "ii")
        for rate in (1000.0, 250.0)
    ]
    lu_fast, lu_slow, ii_fast, ii_slow = (float(np.mean(m["vel_est_err_std"])) for m in _metrics(cfgs))
    assert lu_slow / lu_fast == pytest.approx(2.0, rel=0.15)
    assert ii_slow / ii_fast == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("kind", ["ii", "luenberger"])
def test_observers_keep_the_loop_ok_and_bounded(make_short_config, kind):
    (m,) = _metrics([_noisy(make_short_config, kind)])
    assert m["status"] == "ok"
    assert m["clipped_steps"] == 0
    assert m["pos_err_max_20_30"] < 5e-3  # state feedback: 1.3e-3 m (docs/model.md, Tracking differentiator)
    assert max(m["vel_est_err_rms"]) < 0.06


def test_noise_is_deterministic_per_seed_and_independent_of_the_batch(make_short_config):
    a = _noisy(make_short_config, "ii")
    b = _noisy(make_short_config, "luenberger")
    c = _noisy(make_short_config, "ii", **{"sim.seed": 1})
    together = run_kernel([a, b, c], keep_timeseries=False).metrics
    again = run_kernel([c, a], keep_timeseries=False).metrics
    alone = run_kernel([a], keep_timeseries=False).metrics
    np.testing.assert_array_equal(together[0], alone[0])
    np.testing.assert_array_equal(together[0], again[1])
    np.testing.assert_array_equal(together[2], again[0])
    assert not np.array_equal(together[0], together[2])  # another seed, another realisation


def test_measurements_are_held_at_the_sensor_rate(make_short_config):
    cfg = make_short_config(
        4.0, **{"observer.kind": "ii", "sensor.position_sigma": SIGMA, "sensor.rate": 250.0}
    )  # fmt: skip
    res = simulate([cfg])[0]
    noise = res["x_meas"] - res["x"]
    held = res["x_meas"][1:] - res["x_meas"][:-1]
    changes = np.flatnonzero(np.abs(noise[1:] - noise[:-1]) > 1e-12) + 1
    # a new sample every 4 steps of 1 ms (250 Hz), held in between
    assert np.all(np.diff(changes) == 4)
    assert held.size and np.std(noise) == pytest.approx(SIGMA, rel=0.1)
    assert "y_meas" in res.columns and "vx_hat" in res.columns

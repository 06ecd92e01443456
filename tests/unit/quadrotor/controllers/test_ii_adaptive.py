"""I&I adaptive inner loop (recommended instance) in the closed loop: F14, PE convergence, target.

The law is the one of docs/model.md, I&I adaptive law.

With per-axis unknowns ``ϑ_a = (k_r,a, d_a)``, regressor ``φ_a = (−ν_a/I_a, 1)`` and
``Γ_a = diag(γ_kr, γ_d)``, the off-manifold coordinate ``z_a = θ̂_a + β_a − ϑ_a`` obeys
``ż_a = −Γ_a φ_a φ_aᵀ z_a`` whatever the control does (the law uses the applied torque),
so with ``V = Σ_a z_aᵀ Γ_a⁻¹ z_a``: ``V(0) − V(T) = 2 ∫ Σ_a (φ_aᵀ z_a)² dt`` (F14).
The logged ``k_r_*_hat``, ``d_*_hat`` columns are ``θ̂ + β``.
"""

from __future__ import annotations

import numpy as np
import pytest

from iicontrol.experiments.adaptive import ESTIMATE_NAMES, adaptive_metrics
from iicontrol.quadrotor.simulate import simulate

INERTIA = (0.0069, 0.0069, 0.0129)
AXES = ("p", "q", "r")


def _lyapunov(res, k_r_true, d_true, gamma_kr, gamma_d):
    """(V(t), Σ_a (φ_aᵀ z_a)²(t)) from a run's time series."""
    V = np.zeros_like(res["t"])
    dissipation = np.zeros_like(res["t"])
    for i, ax in enumerate(AXES):
        z_kr = res[f"k_r_{ax}_hat"] - k_r_true
        z_d = res[f"d_{ax}_hat"] - d_true[i]
        V += z_kr**2 / gamma_kr + z_d**2 / gamma_d
        dissipation += (-res[ax] / INERTIA[i] * z_kr + z_d) ** 2
    return V, dissipation


def test_f14_on_the_manifold_z_stays_zero_and_the_loop_equals_ii(make_short_config):
    """θ̂(0) = ϑ − β(ν2(0)) with exact nominal parameters: z ≡ 0, identical to the `ii` loop."""
    start = {"initial.position": [1.2, -0.1, 0.0], "initial.attitude": [0.1, -0.1, 0.05]}
    adaptive, plain = simulate(
        [
            make_short_config(8.0, **{"inner.controller": "ii-adaptive", **start}),
            make_short_config(8.0, **{"inner.controller": "ii", **start}),
        ]
    )
    for ax in AXES:
        np.testing.assert_allclose(adaptive[f"k_r_{ax}_hat"], 0.105, atol=1e-8)
        np.testing.assert_allclose(adaptive[f"d_{ax}_hat"], 0.0, atol=1e-5)
    for col in ("x", "y", "z", "phi", "theta", "psi", "tau_p", "tau_q", "tau_r"):
        np.testing.assert_allclose(adaptive[col], plain[col], atol=1e-7)


@pytest.mark.parametrize("target", ["ii", "rate"])
def test_f14_lyapunov_identity_and_monotone_v(make_short_config, target):
    off = [0.3, -0.2, 0.1]
    cfg = make_short_config(
        10.0,
        **{
            "inner.controller": "ii-adaptive", "inner.target": target, "plant.k_r": 0.15,
            "inner.nominal": {"k_r": 0.105}, "disturbance.kind": "constant", "disturbance.offset": off,
            "initial.position": [1.2, 0.0, 0.0], "initial.attitude": [0.05, -0.05, 0.02],
        },
    )  # fmt: skip
    res = simulate([cfg])[0]
    assert res.status == "ok"
    assert res.metrics["clipped_steps"] == 0
    V, diss = _lyapunov(res, 0.15, off, 2e-3, 50.0)
    released = V[0] - V[-1]
    dissipated = 2.0 * np.trapezoid(diss, res["t"])
    assert released > 0.1 * V[0]
    # trapezoid rule at dt = 1e-3 (F14: 2.831787 vs 2.831735)
    assert released == pytest.approx(dissipated, rel=5e-4)
    assert np.all(np.diff(V) <= 1e-12 * V[0])


def test_estimates_converge_to_constant_true_parameters_under_persistent_excitation(make_short_config):
    """Analytic multi-frequency attitude reference (rates PE for φ_a = (−ν_a/I_a, 1)): θ̂ + β → ϑ."""
    off = [0.3, -0.2, 0.1]
    cfg = make_short_config(
        20.0,
        **{
            "inner.controller": "ii-adaptive", "plant.k_r": 0.15, "inner.nominal": {"k_r": 0.105},
            "inner.gamma_kr": 1e-2, "inner.gamma_d": 2.0,
            "disturbance.kind": "constant", "disturbance.offset": off,
            "inner.attitude_reference": "analytic", "inner.att_amplitude": 0.3,
            "inner.att_frequency": [2.0, 2.6, 1.4], "inner.att_thrust": 0.52 * 9.8,
            "limits.position_error": 1e6,
        },
    )  # fmt: skip
    res = simulate([cfg])[0]
    assert res.status == "ok"
    for i, ax in enumerate(AXES):
        assert res[f"k_r_{ax}_hat"][-1] == pytest.approx(0.15, rel=2e-3)
        assert res[f"d_{ax}_hat"][-1] == pytest.approx(off[i], abs=2e-3)
        early = np.searchsorted(res["t"], 2.0)
        assert abs(res[f"k_r_{ax}_hat"][early] - 0.15) > abs(res[f"k_r_{ax}_hat"][-1] - 0.15)


def test_thesis_literal_rate_target_stays_selectable_and_tracks(make_short_config):
    cfg = make_short_config(30.0, **{"inner.controller": "ii-adaptive", "inner.target": "rate"})
    res = simulate([cfg])[0]
    assert res.status == "ok"
    assert res.metrics["pos_err_max_20_30"] < 0.05


def test_runner_metrics_name_the_estimates_and_true_values(make_short_config):
    cfg = make_short_config(
        12.0,
        **{
            "inner.controller": "ii-adaptive",
            "uncertainty.k_r": {"kind": "gauss", "amplitude": 0.2, "interval": 1.0, "tau": 0.2},
        },
    )
    res = simulate([cfg])[0]
    extra = adaptive_metrics(res, cfg)
    assert set(extra["estimates_final"]) == set(ESTIMATE_NAMES["ii-adaptive"])
    assert extra["estimates_final"]["k_r_q"] == res["k_r_q_hat"][-1]
    assert set(extra["true_final"]) == {"k_r_p", "k_r_q", "k_r_r"}
    assert extra["true_final"]["k_r_p"] == pytest.approx(res["k_r_true"][-1])
    assert extra["tau_max"] == pytest.approx(max(np.abs(res[c]).max() for c in ("tau_p", "tau_q", "tau_r")))
    assert "l1_condition" not in extra

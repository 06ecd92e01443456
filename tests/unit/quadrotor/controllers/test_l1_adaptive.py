"""L1 adaptive inner loop (corrected (7.21)-(7.34), docs/model.md, L1 adaptive law): F16 design relations,
Lyapunov identity, predictor-error bound, projection (F17) on the compiled 3-vector operator, step-size convergence
(docs/model.md, Integrators).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_lyapunov

from iicontrol.adaptive.projection import project3, projection
from iicontrol.experiments.adaptive import ESTIMATE_NAMES, adaptive_metrics
from iicontrol.quadrotor import layout as L
from iicontrol.quadrotor.controllers.adaptive_l1 import G as L1_GAINS
from iicontrol.quadrotor.controllers.adaptive_l1 import l1_derivatives
from iicontrol.quadrotor.l1_condition import l1_condition_for, quadrotor_l1_condition
from iicontrol.quadrotor.simulate import build_element, run_kernel, simulate
from iicontrol.scenarios.registry import load_scenario

INERTIA = np.array([0.0069, 0.0069, 0.0129])


def _prm(make_short_config, **dotted):
    return build_element(make_short_config(**{"inner.controller": "l1-adaptive", **dotted}))[1]


# ------------------------------------------------------------------------------------------ F16
@pytest.mark.parametrize("a", [20.0, 28.0, 5.0])
def test_f16_p_kg_and_unit_dc_gain_of_the_reference_system(make_short_config, a):
    A_m = -a * np.eye(3)
    P = solve_continuous_lyapunov(A_m.T, -np.eye(3))
    np.testing.assert_allclose(P, np.eye(3) / (2 * a), rtol=1e-12)
    k_g = -np.linalg.inv(np.eye(3) @ np.linalg.inv(A_m) @ np.eye(3))
    np.testing.assert_allclose(k_g, a * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(-np.linalg.inv(A_m) @ k_g, np.eye(3), rtol=1e-12)  # DC gain I
    # the compiled law has the same equilibrium: x = x̂ = r, θ̂ = σ̂ = 0, ω u_ad = k_g r
    prm = _prm(make_short_config, **{"inner.a": a})
    r = (0.3, -0.2, 0.1)
    xs = np.zeros(12)
    xs[0:3] = r
    xs[9:12] = INERTIA * a * np.array(r)
    xhat_dot, th_dot, sg_dot, u_dot, xt = l1_derivatives(prm[L.P.controller :], prm[L.P.nominal :], r, xs, r)
    for v in (xhat_dot, th_dot, sg_dot, u_dot, xt):
        np.testing.assert_allclose(v, 0.0, atol=1e-12)


def test_f16_filter_bandwidths_and_norms_of_the_shipped_gains():
    cfg = load_scenario("ch7-adaptive").validate("l1-adaptive")
    cond = l1_condition_for(cfg)
    for axis, inertia in zip("pqr", INERTIA, strict=True):
        c = cfg.inner.k / inertia
        assert cond["bandwidths"][axis] == pytest.approx(c)
        G = control.tf([-1.0, 0.0], np.polymul([1.0, 20.0], [1.0, c]))  # H(C − 1) = −s/((s+a)(s+c))
        t = np.linspace(0.0, 1.0, 100_001)
        _, g = control.impulse_response(G, t)
        assert np.trapezoid(np.abs(g), t) == pytest.approx(cond["norms"][axis], rel=1e-4)
    # docs/model.md, Quadrotor condition (F16 closed form, a = 20, c = 290 roll/pitch, 155 yaw)
    assert cond["norms"]["p"] == pytest.approx(0.00566, abs=5e-6)
    assert cond["norms"]["r"] == pytest.approx(0.00952, abs=5e-6)


def test_l1_condition_uses_the_uncertainty_intervals_of_the_scenario():
    cfg = load_scenario("ch7-adaptive").validate("l1-adaptive")
    cond = l1_condition_for(cfg)
    # gauss amplitude 0.2 clipped at 3 sigma: k_r, I_R within nominal (1 ± 0.6)
    np.testing.assert_allclose(cond["k_r_interval"], [0.105 * 0.4, 0.105 * 1.6])
    np.testing.assert_allclose(cond["I_R_interval"], [3.36e-5 * 0.4, 3.36e-5 * 1.6])
    ref = quadrotor_l1_condition(
        a=20.0,
        k=2.0,
        inertia=tuple(INERTIA),
        k_r=(0.042, 0.168),
        I_R=(1.344e-5, 5.376e-5),
        rho=3.0,
        Omega_max=400.0,
    )
    assert cond["product"] == pytest.approx(ref["product"])
    assert cond["satisfied"] and cond["product"] < 1.0


# ------------------------------------------------------------------------------------------ Lyapunov, bound
def _synthetic(prm, theta_star, sigma_star, T=2.0):
    """Plant ẋ = A_m x + ω u_ad + θ*‖x‖∞ + σ* (constant θ*, σ*) under the compiled L1 law; scipy solver."""
    a = prm[L.P.controller + L1_GAINS.a : L.P.controller + L1_GAINS.a + 3]

    def r_of(t):
        return np.array([0.5 * np.sin(3 * t), 0.3 * np.cos(2 * t), 0.2 * np.sin(t + 1)])

    def rhs(t, s):
        x, xs = s[:3], s[3:]
        dxh, dth, dsg, du, _ = l1_derivatives(prm[L.P.controller :], prm[L.P.nominal :], tuple(x), xs, tuple(r_of(t)))
        xdot = -a * x + xs[9:12] / INERTIA + theta_star * np.max(np.abs(x)) + sigma_star
        xt = xs[0:3] - x
        return np.concatenate([xdot, dxh, dth, dsg, du, [xt @ xt]])

    x0 = np.array([0.2, -0.1, 0.05])
    s0 = np.concatenate([x0, x0, np.zeros(10)])  # x̂(0) = x(0), θ̂ = σ̂ = u_ad = 0; last: ∫x̃ᵀx̃
    sol = solve_ivp(rhs, (0, T), s0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, T, 4001))
    return sol


@pytest.mark.parametrize("gamma", [1e2, 1e3, 1e4])
def test_f16_lyapunov_identity_and_predictor_error_bound(make_short_config, gamma):
    """V = x̃ᵀPx̃ + Γ⁻¹(‖θ̃‖² + ‖σ̃‖²): V(t) = V(0) − ∫x̃ᵀx̃ and ‖x̃‖ ≤ sqrt(V(0)/(λmin(P) Γ'))."""
    prm = _prm(make_short_config, **{"inner.Gamma": gamma})
    theta_star = np.array([1.5, -2.0, 0.5])
    sigma_star = np.array([3.0, -1.0, 2.0])
    sol = _synthetic(prm, theta_star, sigma_star)
    assert sol.success
    x, xh, th, sg = sol.y[:3], sol.y[3:6], sol.y[6:9], sol.y[9:12]
    assert np.max(np.linalg.norm(th, axis=0)) < 50.0 / math.sqrt(1.1)  # projection inactive
    xt = xh - x
    P = 1.0 / (2 * 20.0)
    V = P * np.sum(xt**2, axis=0) + (np.sum((th - theta_star[:, None]) ** 2, axis=0)
                                     + np.sum((sg - sigma_star[:, None]) ** 2, axis=0)) / gamma  # fmt: skip
    np.testing.assert_allclose(V, V[0] - sol.y[15], atol=1e-7 * V[0])
    bound = math.sqrt(V[0] / P)  # x̃(0) = 0: V(0) = Γ⁻¹(‖θ*‖² + ‖σ*‖²)
    assert V[0] == pytest.approx((theta_star @ theta_star + sigma_star @ sigma_star) / gamma)
    assert np.max(np.linalg.norm(xt, axis=0)) <= bound


def test_predictor_error_shrinks_as_gamma_grows_in_closed_loop():
    """ch7 gains with constant nominal parameters: max |x̃| over t >= 1 s decreases with Γ."""
    scn = load_scenario("ch7-adaptive")
    fixed = {"uncertainty.k_r.kind": "none", "uncertainty.I_R.kind": "none", "disturbance.kind": "none"}
    gammas = (1e3, 1e4, 1e5)
    runs = simulate(
        [scn.validate("l1-adaptive", {**fixed, "sim.duration": 10.0, "inner.Gamma": g}) for g in gammas]
    )
    errors = []
    for res in runs:
        assert res.status == "ok"
        late = res["t"] >= 1.0
        errors.append(max(np.abs(res[f"pred_err_{a}"][late]).max() for a in "pqr"))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.2 * errors[0]


# ------------------------------------------------------------------------------------------ projection (F17)
finite = st.floats(-100, 100, allow_nan=False, allow_infinity=False)


@settings(max_examples=400, deadline=None)
@given(
    theta=st.lists(finite, min_size=3, max_size=3),
    y=st.lists(finite, min_size=3, max_size=3),
    theta_max=st.floats(0.1, 60),
    eps=st.floats(0.01, 1.0),
    frac=st.floats(0, 1),
    direction=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
)
def test_f17_compiled_three_vector_projection(theta, y, theta_max, eps, frac, direction):
    """project3 (closed loop) equals the reference operator and satisfies (θ−θ*)ᵀ(Proj − y) ≤ 0."""
    got = np.array(project3(*theta, *y, theta_max, eps))
    np.testing.assert_allclose(
        got, projection(np.array(theta), np.array(y), theta_max, eps), rtol=1e-9, atol=1e-9
    )
    d = np.array(direction)
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.array([0.0, 0.0, 1.0])
    theta_star = d * frac * theta_max / math.sqrt(1.0 + eps)
    assert (np.array(theta) - theta_star) @ (got - np.array(y)) <= 1e-9 * (
        1 + np.abs(theta).sum() * np.abs(y).sum()
    )


def test_estimates_stay_in_their_sets_in_closed_loop():
    scn = load_scenario("ch7-adaptive")
    tmax, smax = 0.5, 0.2
    res = simulate([scn.validate("l1-adaptive", {"inner.theta_max": tmax, "inner.sigma_max": smax})])[0]
    assert res.status == "ok"
    theta = np.linalg.norm(np.stack([res[f"theta_{a}_hat"] for a in "pqr"]), axis=0)
    sigma = np.linalg.norm(np.stack([res[f"sigma_{a}_hat"] for a in "pqr"]), axis=0)
    assert theta.max() <= tmax * (1 + 1e-6)
    assert sigma.max() <= smax * (1 + 1e-6)
    assert sigma.max() > smax / math.sqrt(1.1)  # the boundary layer was reached: projection acted


# ------------------------------------------------------------------------------------------ step size
def test_l1_scenario_step_size_convergence():
    """L1 at dt = 1e-4 unless a larger step gives the same metrics within 1 % (docs/model.md, Integrators)."""
    scn = load_scenario("ch7-adaptive")
    keys = ("pos_err_max_20_30", "pos_err_rms", "att_err_rms", "att_err_max", "effort_tau", "tv_tau",
            "rotor_force_min", "rotor_force_max")  # fmt: skip
    from iicontrol.quadrotor.simulate import metrics_from_row

    variants = ("l1-adaptive", "l1-adaptive-offset")
    coarse_cfg = [scn.validate(v) for v in variants]
    assert {c.sim.dt for c in coarse_cfg} == {1e-3}
    fine_cfg = [scn.validate(v, {"sim.dt": 1e-4}) for v in variants]
    coarse = run_kernel(coarse_cfg, keep_timeseries=False).metrics
    fine = run_kernel(fine_cfg, keep_timeseries=False).metrics
    for cc, fc, mc, mf in zip(coarse_cfg, fine_cfg, coarse, fine, strict=True):
        a, b = metrics_from_row(mc, cc), metrics_from_row(mf, fc)
        assert a["status"] == b["status"] == "ok"
        for k in keys:
            assert a[k] == pytest.approx(b[k], rel=0.01), k
        # clipping counts steps; its duration converges
        assert a["clipped_steps"] * 1e-3 == pytest.approx(b["clipped_steps"] * 1e-4, rel=0.05, abs=2e-3)


def test_runner_metrics_of_an_l1_run():
    cfg = load_scenario("ch7-adaptive").validate("l1-adaptive", {"sim.duration": 5.0})
    res = simulate([cfg])[0]
    extra = adaptive_metrics(res, cfg)
    assert set(extra["estimates_final"]) == set(ESTIMATE_NAMES["l1-adaptive"])
    assert "true_final" not in extra  # L1's θ, σ have no unique true value
    assert extra["l1_condition"] == pytest.approx(l1_condition_for(cfg)["product"])
    assert extra["l1_check"]["within_rate_set"] is True
    assert extra["pred_err_max"] == pytest.approx(max(np.abs(res[f"pred_err_{a}"]).max() for a in "pqr"))

"""Drilling controllers: F18, F20, F21, the documented default tunings, projection, one-integrator consistency."""

from __future__ import annotations

import numpy as np
import pytest

from iicontrol.drilling import kernel as kn
from iicontrol.drilling.config import validate_config
from iicontrol.drilling.model import ii_parameters, input_gain, l1_parameters
from iicontrol.drilling.simulate import build_kernel_inputs, simulate_drilling
from iicontrol.scenarios.registry import load_scenario
from iicontrol.sim.history import integrate_dde

DRILLING_SCENARIOS = (
    "ch8-ii-case1", "ch8-ii-case2", "ch8-ii-case3", "ch8-l1-nominal", "ch8-l1-case1", "ch8-l1-case2", "ch8-l1-case3",
)

AMP, OMEGA, SLOPE = 0.1, 0.05, 1.0 / 200.0


def steady_error_literal(s: np.ndarray, K: float) -> np.ndarray:
    """F20: steady state of e' = -K e - H_ref', H_ref = 0.1 sin(0.05 s) + s/200."""
    return -SLOPE / K + np.real(-AMP * OMEGA * np.exp(1j * OMEGA * s) / (K + 1j * OMEGA))


def run(data: dict, name: str = "run"):
    return simulate_drilling(validate_config(data), name)


@pytest.mark.parametrize("reading", ["regularized", "literal"])
def test_f18_exact_knowledge_controller_error_decays_exactly(reading):
    # H(0) = 0.05 with a zero history (a jump at 0): e(s) = e(0) exp(-K s) whatever the delays do
    res = run(
        {
            "plant": {"cf_formula": reading},
            "inner": {"controller": "known-parameters", "K": 1.0},
            "initial": {"H": 0.05},
            "sim": {"duration": 20.0, "save_every": 5},
        }
    )
    assert np.max(np.abs(res["H_err"] - 0.05 * np.exp(-res["s"]))) < 1e-12


@pytest.mark.parametrize("K", [1.0, 2.0])
def test_f20_literal_law_error_formula(K):
    res = run(
        {
            "inner": {"controller": "known-parameters", "K": K, "reference_law": "literal"},
            "sim": {"duration": 200.0, "save_every": 20},
        }
    )
    s = res["s"]
    e0 = 0.0 - steady_error_literal(np.array([0.0]), K)[0]
    exact = steady_error_literal(s, K) + e0 * np.exp(-K * s)
    assert np.max(np.abs(res["H_err"] - exact)) < 1e-11
    win = (s >= 150) & (s <= 200)
    if K == 2.0:
        assert np.max(np.abs(exact[win])) == pytest.approx(3.4246e-3, abs=1e-7)
    assert np.max(np.abs(exact)) == pytest.approx(5.0e-3 if K == 2.0 else 9.99e-3, rel=2e-3)


def test_f20_matched_ii_variant_and_l1_share_the_reference_system_lag():
    s = np.linspace(150, 200, 50001)
    bound = np.max(np.abs(steady_error_literal(s, 2.0)))
    matched = run(
        {
            "plant": {"K_anis": 1.0, "WOB": 5e4},
            "inner": {"controller": "ii-adaptive", "K": 2.0, "reference_law": "literal"},
        }
    )
    l1 = run({"plant": {"K_anis": 10.0, "WOB": 8.9e4}, "inner": {"controller": "l1-adaptive"}})
    assert matched.metrics["H_err_max_150_200"] == pytest.approx(bound, rel=1e-3)
    assert l1.metrics["H_err_max_150_200"] == pytest.approx(bound, rel=1e-3)


@pytest.mark.parametrize("M", [50.0])
def test_f21_lyapunov_identity(M):
    # (K_anis, WOB) = (10, 8.9e4), reading A, consistent history H(0) = 0 (F21)
    res = run(
        {
            "plant": {"cf_formula": "literal", "K_anis": 10.0, "WOB": 8.9e4},
            "inner": {"controller": "ii-adaptive"},
            "sim": {"duration": M, "save_every": 1},
        }
    )
    theta = np.array(ii_parameters(10.0, 8.9e4, "literal"))
    gamma = np.array([5.0, 5.0, 5.0, 0.5])
    z = np.stack([res[f"theta{i}_hat"] for i in range(1, 5)], axis=1) - theta
    V = np.sum(z**2 / gamma, axis=1)
    phi = np.stack([res["H"], res["H_b"], res["H_d"], input_gain() * res["F_pad"]], axis=1)
    dissipation = 2.0 * np.trapezoid(np.sum(phi * z, axis=1) ** 2, res["s"])
    assert V[0] - V[-1] == pytest.approx(dissipation, rel=1e-8)
    assert np.all(np.diff(V) <= 1e-12)


@pytest.mark.parametrize("reading", ["regularized", "literal"])
@pytest.mark.parametrize("point", [(1.0, 5e4), (10.0, 8.9e4)])
def test_ii_tracking_claim_of_the_default_tuning(reading, point):
    res = run(
        {
            "plant": {"cf_formula": reading, "K_anis": point[0], "WOB": point[1]},
            "inner": {"controller": "ii-adaptive"},
            "sim": {"save_every": 1000},
        }
    )
    assert res.status == "ok"
    assert res.metrics["H_err_max_150_200"] <= 5e-5


def test_l1_lyapunov_function_with_inactive_projection():
    # constant parameters, sigma = 0, projection never active: V(0) - V(M) = ∫ x̃² ds (Q = 1)
    a_m, Gamma = 2.0, 2e4
    res = run(
        {
            "plant": {"K_anis": 10.0, "WOB": 8.9e4},
            "inner": {"controller": "l1-adaptive", "bounds": 1e3, "omega_bounds": [0.01, 100.0]},
            "sim": {"duration": 30.0, "save_every": 1},
        }
    )
    true = np.array(l1_parameters(10.0, 8.9e4, a_m))
    est = np.stack([res[n] for n in ("theta0_hat", "theta1_hat", "theta2_hat", "omega_hat")], axis=1)
    x_til = res["x_hat"] - res["H"]
    V = x_til**2 / (2 * a_m) + (np.sum((est - true) ** 2, axis=1) + res["sigma_hat"] ** 2) / Gamma
    assert V[0] - V[-1] == pytest.approx(np.trapezoid(x_til**2, res["s"]), rel=1e-5)


def test_l1_projection_keeps_estimates_in_their_sets():
    bounds, lo, hi = 2.0, 0.5, 5.0
    res = run(
        {
            "plant": {"K_anis": 1.0, "WOB": 5e4},
            "inner": {"controller": "l1-adaptive", "bounds": bounds, "omega_bounds": [lo, hi]},
            "sim": {"duration": 40.0, "save_every": 1},
        }
    )
    for n in ("theta0_hat", "theta1_hat", "theta2_hat", "sigma_hat"):
        assert np.max(np.abs(res[n])) <= bounds * (1 + 1e-9)
    assert np.min(res["omega_hat"]) >= lo - 1e-9
    assert np.max(res["omega_hat"]) <= hi + 1e-9
    # true omega = 17.8 lies outside [0.5, 5]: the estimate is pushed against the upper bound
    assert np.max(res["omega_hat"]) > 0.95 * hi


def test_python_path_equals_compiled_kernel():
    cfg = validate_config({"plant": {"K_anis": 1.0, "WOB": 5e4}, "inner": {"controller": "ii-adaptive"},
                           "sim": {"duration": 3.0, "save_every": 1}})
    compiled = simulate_drilling(cfg)
    p, x0 = build_kernel_inputs(cfg)
    aux = np.zeros(kn.N_AUX)

    def rhs(s, x, xd, dxd):
        dx = np.zeros(kn.N_STATE)
        kn.closed_loop_rhs(s, x, xd[0, 0], xd[1, 0], dxd[0, 0], dxd[1, 0], p, dx, aux)
        return dx

    generic = integrate_dde(rhs, x0, h=1e-3, n_steps=3000, delays=[0.953, 2.0], delayed=[0], history=0.0)
    assert np.max(np.abs(generic.y[:, 0] - compiled["H"])) < 1e-12
    assert np.max(np.abs(generic.y[:, 5] - compiled["F_pad"])) < 1e-6


def test_same_seed_same_run_and_other_seed_other_run():
    base = {"uncertainty": {"K_anis": {"kind": "gauss"}, "WOB": {"kind": "gauss"}},
            "inner": {"controller": "ii-adaptive"}, "sim": {"duration": 20.0}}
    r1 = run(base)
    r2 = run(base)
    r3 = run({**base, "sim": {"duration": 20.0, "seed": 1}})
    assert np.array_equal(r1["H"], r2["H"])
    assert not np.array_equal(r1["K_anis"], r3["K_anis"])
    assert np.all((r1["K_anis"] >= 1.0) & (r1["K_anis"] <= 10.0))
    assert np.all((r1["WOB"] >= 5e4) & (r1["WOB"] <= 8.9e4))


@pytest.mark.parametrize("scenario", DRILLING_SCENARIOS)
def test_chapter_8_cases_run_ok(scenario):
    scn = load_scenario(scenario)
    results = {v: simulate_drilling(scn.validate(v, {"sim.save_every": 1000}), v) for v in scn.variant_names()}
    expected = {"ii-adaptive", "matched"} if "-ii-" in scenario else {"l1-adaptive"}
    assert set(results) == expected
    for name, res in results.items():
        m = res.metrics
        assert m["status"] == "ok", (scenario, name, m["diverged_reason"])
        for key in ("H_err_max_150_200", "effort_F_pad", "F_pad_max", "estimates_final", "true_final"):
            assert key in m
        assert m["diverged_at"] is None
        if name == "ii-adaptive":
            assert m["H_err_max_150_200"] < 5e-5
        if name == "l1-adaptive":
            assert m["l1_condition"] == pytest.approx(0.319, abs=5e-4)  # docs/model.md, Drilling condition
            assert m["l1_condition_satisfied"] is True
        assert m["F_pad_max"] <= 1e7

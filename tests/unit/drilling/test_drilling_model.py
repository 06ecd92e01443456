"""EFFSZM plant (8.1): F18, F19, C_f readings, open loop against an independent method of steps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from iicontrol.drilling.config import validate_config
from iicontrol.drilling.model import (
    DrillingParams,
    coefficients,
    ii_parameters,
    input_gain,
    singular_K_anis,
    theta_box,
)
from iicontrol.drilling.simulate import simulate_drilling
from iicontrol.errors import ConfigError
from iicontrol.sim.history import integrate_linear_dde

P = DrillingParams()


def test_f19_numbers():
    assert input_gain() == pytest.approx(7.640e-7, rel=5e-4)
    assert (P.d - P.b) / (P.d - P.c) == pytest.approx(1.76560, abs=5e-6)
    assert singular_K_anis("literal", 5e4, P) == pytest.approx(1.76560, abs=5e-6)
    box = theta_box()
    assert box["omega_range"] == pytest.approx([1.0, 17.8])
    assert ii_parameters(10.0, 8.9e4)[3] == pytest.approx(1.0)
    assert ii_parameters(1.0, 5e4)[3] == pytest.approx(17.8)


@pytest.mark.parametrize(
    ("K", "WOB", "reading", "cf"),
    [
        (10.0, 8.9e4, "literal", 1.880),
        (1.0, 5e4, "literal", -36.0),
        (10.0, 8.9e4, "regularized", -0.229),
        (1.0, 5e4, "regularized", -0.0549),
    ],
)
def test_cf_readings_match_the_documented_values(K, WOB, reading, cf):
    """The closed forms and printed values of docs/model.md, Readings of the flex coefficient."""
    r = (P.d - P.b) / (P.d - P.c)
    scale = P.d / (P.b * (P.d - P.c))
    if reading == "literal":
        closed = (P.c - P.b) / (K - r) * (P.K_flex / WOB) * scale
    else:
        closed = (P.c - P.b) / (K - r * P.K_flex / WOB) * scale
    assert coefficients(K, WOB, reading)["C_f"] == pytest.approx(closed, rel=1e-12)
    assert closed == pytest.approx(cf, rel=2e-3)


@settings(max_examples=200, deadline=None)
@given(
    K=st.floats(1.0, 10.0),
    WOB=st.floats(5e4, 8.9e4),
    reading=st.sampled_from(["regularized", "literal"]),
)
def test_f18_coefficient_identities(K, WOB, reading):
    co = coefficients(K, WOB, reading)
    if not math.isfinite(co["C_f"]):
        return
    scale = max(1.0, abs(co["C_f"]))
    assert abs(co["A0"] + co["A1"] + co["A2"]) < 1e-13 * scale
    assert abs(co["A1"] * P.b + co["A2"] * P.d + 1.0) < 1e-13 * scale


@pytest.mark.parametrize("reading", ["regularized", "literal"])
@pytest.mark.parametrize("slope", [0.01, -0.3])
def test_f18_straight_lines_solve_the_unforced_plant(reading, slope):
    co = coefficients(1.0, 5e4, reading)
    sol = integrate_linear_dde(
        [[co["A0"]]], [[[co["A1"]]], [[co["A2"]]]], [P.b, P.d], [0.0], h=1e-3, n_steps=6000,
        history=lambda s: slope * s, history_derivative=lambda s: slope,
    )
    assert np.max(np.abs(sol.y[:, 0] - slope * sol.grid)) < 1e-12


def method_of_steps(co: dict, force, s_end: float, *, V=lambda t: 0.0, b: float = P.b, d: float = P.d):
    """Independent reference for (8.1) with zero history: solve_ivp between the breakpoints.

    The derivatives of H may jump only at s = i b + j d (a jump at s = 0 travels along the delays), so
    the interval is cut there (and into pieces no longer than b / 2, so that the delayed values of a
    piece come from finished pieces), and DOP853 integrates each smooth piece to 1e-13.
    """
    cuts = {i * b + j * d for i in range(int(s_end / b) + 1) for j in range(int(s_end / d) + 1)}
    points = [0.0]
    for cut in sorted(c for c in cuts if 0.0 < c < s_end) + [s_end]:
        while cut - points[-1] > b / 2:
            points.append(points[-1] + b / 2)
        if cut > points[-1] + 1e-12:
            points.append(cut)
    pieces: list = []

    def H(t: float) -> float:
        if t <= 0.0:
            return 0.0
        for lo, hi, dense in pieces:
            if lo - 1e-12 <= t <= hi + 1e-12:
                return float(dense(t)[0])
        raise AssertionError(t)

    y0 = 0.0
    for lo, hi in zip(points[:-1], points[1:], strict=True):

        def rhs(t, y):
            return [co["A0"] * y[0] + co["A1"] * (H(t - b) - V(t)) + co["A2"] * H(t - d) + co["B_u"] * force(t)]

        sol = solve_ivp(rhs, (lo, hi), [y0], method="DOP853", rtol=1e-13, atol=1e-16, dense_output=True)
        pieces.append((lo, hi, sol.sol))
        y0 = float(sol.y[0, -1])
    return np.vectorize(H)


@pytest.mark.parametrize("reading", ["regularized", "literal"])
def test_open_loop_matches_a_method_of_steps_solution(reading):
    F0, F1, w = 100.0, 2000.0, 1.3
    cfg = validate_config(
        {
            "plant": {"K_anis": 1.0, "WOB": 5e4, "cf_formula": reading},
            "inner": {"controller": "open-loop", "F_offset": F0, "F_amplitude": F1, "F_frequency": w},
            "sim": {"duration": 8.0, "save_every": 50},
        }
    )
    res = simulate_drilling(cfg, "open-loop")
    co = coefficients(1.0, 5e4, reading)
    ref = method_of_steps(co, lambda t: F0 + F1 * math.sin(w * t), 8.0)
    H_ref = ref(res["s"])
    scale = np.max(np.abs(H_ref))
    # stated tolerance 1e-11 m (measured about 2e-13 m: RK4 at 1e-3 m with Hermite delays vs DOP853)
    assert np.max(np.abs(res["H"] - H_ref)) < 1e-11 * max(scale, 1.0)
    assert np.allclose(res["F_pad"], F0 + F1 * np.sin(w * res["s"]), rtol=0, atol=1e-9)
    assert res.status == "ok"


def test_kernel_with_non_integer_delays_converges_with_order_four():
    """The compiled drilling loop with b/h and d/h no whole numbers: RK4 order 4 against the method of steps.

    Open loop with d = 2.1 b and h = b / (N + 0.3), N = 10, 20, 40, 80: every delayed point lies inside
    a step, at the same fraction of it at every h, and comes from the cubic Hermite interpolant of the
    stored history (O(h^4) values, so RK4 keeps order 4 where the solution is smooth). A jump of the
    k-th derivative of H at s = 0 reappears at s = b, d, ... inside a step, and that one step's
    quadrature error O(h^(k+1)) caps the global order at k + 1 (a constant F_pad(0) != 0 makes H'
    jump: order 2, see tests/unit/sim/test_history.py). The forcing here, F_pad = F sin(w_F s) with
    the actuator displacement V = v sin(w_V s) and v w_V A1 = B_u F w_F, vanishes with its first two
    derivatives at s = 0, so H and its first three derivatives are continuous there and the
    breakpoints cost O(h^5) per step: the measured order is 4.
    """
    b = P.b
    d = 2.1 * b
    geometry = DrillingParams(d=d)
    co = coefficients(1.0, 5e4, params=geometry)
    F, w_F, w_V = 1e5, 1.3, 2.1
    v = co["B_u"] * F * w_F / (co["A1"] * w_V)
    reference = method_of_steps(
        co, lambda t: F * math.sin(w_F * t), 5.0, V=lambda t: v * math.sin(w_V * t), b=b, d=d
    )
    steps, errors = [], []
    for n in (10, 20, 40, 80):
        h = b / (n + 0.3)
        assert min(abs(q - round(q)) for q in (b / h, d / h)) > 0.25
        cfg = validate_config(
            {
                "plant": {"K_anis": 1.0, "WOB": 5e4, "d": d, "V_amplitude": v, "V_frequency": w_V},
                "inner": {"controller": "open-loop", "F_amplitude": F, "F_frequency": w_F},
                "sim": {"duration": math.floor(5.0 / h) * h, "ds": h, "save_every": 1},
            }
        )
        res = simulate_drilling(cfg, "open-loop")
        steps.append(h)
        errors.append(float(np.max(np.abs(res["H"] - reference(res["s"])))))
    h, e = np.array(steps), np.array(errors)
    orders = np.log(e[:-1] / e[1:]) / np.log(h[:-1] / h[1:])
    assert np.all(np.abs(orders - 4.0) < 0.2), (orders, errors)
    assert errors[-1] < 1e-9


def test_actuator_displacement_term_is_restored():
    # with F_pad = 0 and a constant V, H is driven by -A1 V = (1 + C_f) V / b (docs/errata.md, chapter 8)
    V = 0.01
    cfg = validate_config(
        {
            "plant": {"K_anis": 1.0, "WOB": 5e4, "V_offset": V},
            "inner": {"controller": "open-loop"},
            "sim": {"duration": 0.9, "save_every": 1},
        }
    )
    res = simulate_drilling(cfg)
    co = coefficients(1.0, 5e4)
    # on [0, b) the delayed terms are the zero history: H' = A0 H - A1 V, H(0) = 0
    s = res["s"]
    exact = -co["A1"] * V / co["A0"] * np.expm1(co["A0"] * s)
    assert np.max(np.abs(res["H"] - exact)) < 1e-12


def test_constant_point_at_the_literal_singularity_is_a_config_error():
    ks = (P.d - P.b) / (P.d - P.c)
    with pytest.raises(ConfigError, match=r"plant.K_anis: K_anis = 1.76559\d* is at the singularity"):
        validate_config({"plant": {"K_anis": ks, "cf_formula": "literal"}})
    # the regularized reading has no pole there
    validate_config({"plant": {"K_anis": ks, "cf_formula": "regularized"}})


def test_time_varying_parameter_reaching_the_singularity_diverges():
    cfg = validate_config(
        {
            "plant": {"cf_formula": "literal"},
            "uncertainty": {"K_anis": {"kind": "gauss", "mean": 1.8, "sd": 0.4, "lo": 1.0, "hi": 3.0}},
            "inner": {"controller": "ii-adaptive"},
            # seed 2: a realisation whose K_anis starts above the pole and crosses it mid-run
            # (others start next to it and lose tracking at once, or start on it)
            "sim": {"duration": 200.0, "save_every": 100, "seed": 2},
        }
    )
    res = simulate_drilling(cfg, "ii-adaptive")
    assert res.status == "diverged"
    assert "C_f singularity of the 'literal' reading" in res.metrics["diverged_reason"]
    at = res.diverged_at
    assert at is not None and 0 < at < 200
    # the data up to divergence are kept, ending at the divergence point
    assert res["s"][-1] == pytest.approx(at)
    assert np.all(np.isfinite(res["s"]))
    # the K_anis trace crosses 1.7656 at the last step
    k = res["K_anis"]
    assert (k[-2] - 1.76560) * (k[-1] - 1.76560) <= 0 or abs(res["C_f"][-1]) > 1e3


def test_tracking_divergence_keeps_data_and_reason():
    cfg = validate_config(
        {"inner": {"controller": "open-loop", "F_offset": 1e6}, "sim": {"duration": 50.0, "save_every": 7}}
    )
    res = simulate_drilling(cfg)
    assert res.status == "diverged"
    assert res.metrics["diverged_reason"] == "|H - H_ref| > 1 m"
    assert abs(res["H_err"][-1]) > 1.0
    assert np.all(np.abs(res["H_err"][:-1]) <= 1.0)
    assert res.diverged_at == pytest.approx(res["s"][-1])
    assert "H_err_max_150_200" not in res.metrics


def test_non_finite_state_diverges():
    cfg = validate_config(
        {
            "plant": {"cf_formula": "literal", "K_anis": 1.7657, "cf_singular_threshold": 1e6},
            "inner": {"controller": "open-loop", "F_offset": 1.0},
            "sim": {"duration": 20.0, "divergence_error": 1e300},
        }
    )
    res = simulate_drilling(cfg)
    assert res.status == "diverged"
    assert res.metrics["diverged_reason"] == "non-finite state"

"""Stability analysis against closed forms: F7, a drag offset with an analytic boundary, and A* bisection.

Linearised at hover with the analytic attitude reference (η2d ≡ 0, thrust m g), the I&I
law (`ii`) with the true drag ``k_r (1 + A)`` and the nominal ``k_r`` in the controller
gives, per roll/pitch axis, ``ë1 + (γ + μ + A k_r / I_x) ė1 + γμ e1 = 0`` (the drag error
enters as ``α = −Δk_r I_M⁻¹``, corrected (5.47)): unstable exactly when
``A < −(γ + μ) I_x / k_r`` (−1.84 for γ = 20, μ = 8).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from iicontrol.analysis.stability import find_a_star, stability_map, uncertainty_overrides, vary
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.config import validate_quadrotor
from iicontrol.quadrotor.simulate import simulate

K_R, I_X, MU = 0.105, 0.0069, 8.0

HOVER = {
    "sim": {"duration": 8.0},
    "reference": {"kind": "setpoint", "position": [1.0, 0.0, 0.0]},
    "initial": {"attitude": [0.1, -0.1, 0.0]},
    "inner": {"controller": "ii", "attitude_reference": "analytic", "att_thrust": 0.52 * 9.8},
}


def hover(gamma: float = 20.0, **uncertainty) -> dict:
    data = {**HOVER, "inner": {**HOVER["inner"], "gamma": gamma}}
    if uncertainty:
        data["uncertainty"] = {"k_r": uncertainty}
    return data


def analytic_stable(amplitude: float, gamma: float) -> bool:
    return gamma + MU + amplitude * K_R / I_X > 0


def j2(phi: float, theta: float) -> np.ndarray:
    s, c, t = math.sin(phi), math.cos(phi), math.tan(theta)
    return np.array([[1, s * t, c * t], [0, c, -s], [0, s / math.cos(theta), c / math.cos(theta)]])


def test_f7_constant_disturbance_steady_state() -> None:
    """F7: constant d in ν̇2 gives e1 = J2(η2) d/(γμ) (`ii`) and x1 − x1d = d/(γμ) (`ii-literal`)."""
    d = np.array([0.3, -0.2, 0.1])
    base = {"sim": {"duration": 8.0}, "reference": {"kind": "setpoint", "position": [1.0, 0.0, 0.0]},
            "disturbance": {"kind": "constant", "offset": d.tolist()}}  # fmt: skip
    ii, lit = simulate(
        [validate_quadrotor({**base, "inner": {"controller": c}}) for c in ("ii", "ii-literal")]
    )
    assert ii.status == lit.status == "ok"
    eta = np.array([ii[a][-1] for a in ("phi", "theta", "psi")])
    eta_d = np.array([ii[f"{a}_ref"][-1] for a in ("phi", "theta", "psi")])
    np.testing.assert_allclose(eta - eta_d, j2(eta[0], eta[1]) @ d / 160.0, rtol=1e-6, atol=1e-12)
    x1 = np.array([lit[f"x1_{a}"][-1] for a in ("phi", "theta", "psi")])
    x1d = np.array([lit[f"x1d_{a}"][-1] for a in ("phi", "theta", "psi")])
    np.testing.assert_allclose(x1 - x1d, d / 160.0, rtol=1e-9, atol=1e-15)


def test_drag_offset_map_matches_the_analytic_boundary() -> None:
    gammas = (15.0, 20.0, 30.0)  # boundaries A = −1.511, −1.840, −2.497
    amplitudes = [-1.3, -1.7, -2.1, -2.7]
    configs = {f"gamma={g:g}": validate_quadrotor(hover(g, kind="offset", relative=True)) for g in gammas}
    table = stability_map(configs, amplitudes=amplitudes, multipliers=[1.0], parameters=("k_r",))
    assert len(table) == len(gammas) * len(amplitudes)
    for g in gammas:
        rows = table[table["controller"] == f"gamma={g:g}"]
        for a, stable, status in zip(rows["amplitude"], rows["stable"], rows["status"], strict=True):
            assert stable == analytic_stable(a, g), (g, a)
            assert (status == "ok") == stable
    assert table["diverged_at"].isna().tolist() == table["stable"].tolist()


def test_a_star_bisection_finds_the_analytic_threshold() -> None:
    # k_r(t) = k_r (1 + A sin(ε t − π/2)) ≈ k_r (1 − A) over the run: unstable for A > (γ+μ) I_x / k_r.
    cfg = validate_quadrotor(hover(kind="sine", frequency=1e-9, phase=-math.pi / 2, relative=True))
    threshold = (20.0 + MU) * I_X / K_R  # 1.84
    res = find_a_star(cfg, controller="ii", parameters=("k_r",), rel_tol=0.01, use_cache=False)
    assert res.a_star is not None and res.a_stable is not None
    assert (res.a_star - res.a_stable) <= 0.01 * res.a_star
    # growth is slow just above the threshold, so a finite run flags it a little later
    assert threshold <= res.a_star <= 1.05 * threshold
    assert not res.non_monotone and not res.stable_up_to_a_max
    assert all(e["stable"] == (e["amplitude"] < res.a_star) for e in res.evaluations)


def test_a_star_reports_when_nothing_is_unstable() -> None:
    cfg = validate_quadrotor(hover(kind="sine", frequency=1e-9, phase=-math.pi / 2, relative=True))
    res = find_a_star(
        cfg, controller="ii", parameters=("k_r",), a_min=0.1, a_max=1.0, coarse=3, use_cache=False
    )
    assert res.a_star is None and res.stable_up_to_a_max
    assert len(res.evaluations) == 4  # A = 0 and the coarse grid


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"a_max": 0.001}, r"^a_max: need 0 < a_min < a_max"), ({"rel_tol": 1.5}, r"^rel_tol: must be in \(0, 1\)")],
)
def test_a_star_rejects_bad_settings(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        find_a_star(validate_quadrotor(hover()), **kwargs)


def test_uncertainty_overrides_scale_both_frequencies() -> None:
    cfg = validate_quadrotor({})
    ov = uncertainty_overrides(cfg, 0.7, 2.0)  # no entries: default frequencies 2 and 3 rad/s
    varied = vary(cfg, ov)
    assert varied.uncertainty["k_r"].frequency == 4.0 and varied.uncertainty["I_R"].frequency == 6.0
    assert varied.uncertainty["k_r"].amplitude == varied.uncertainty["I_R"].amplitude == 0.7
    with pytest.raises(ConfigError, match=r"uncertainty.m: no entry to vary"):
        uncertainty_overrides(cfg, 0.1, parameters=("m",))

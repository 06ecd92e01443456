"""Control laws against the closed forms of docs/model.md, Exact checks: F2-F6, F9, F10."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from iicontrol.api import simulate
from iicontrol.quadrotor import model
from iicontrol.quadrotor.controllers import backstepping
from iicontrol.quadrotor.differentiator import differentiator_acceleration
from iicontrol.quadrotor.layout import P
from iicontrol.quadrotor.position import desired_force_direction, extract_attitude, thrust_command
from iicontrol.quadrotor.simulate import build_element

ANGLES = ("phi", "theta", "psi")
#: A vehicle with a longer arm and yaw lever: large attitude errors then need no rotor force below 0.
#: F5/F6 are properties of the exact model, which clipping (a saturation) would break.
STRONG_VEHICLE = {"plant.l": 1.0, "plant.c_d": 2e-5}


def second_order_error(t, e0, z0, mu, gamma):
    """e1(t) of F5: e0 e^{−μt} + z0 (e^{−γt} − e^{−μt})/(μ − γ), or (e0 + z0 t) e^{−μt} when μ = γ."""
    if mu == gamma:
        return (e0 + z0 * t) * np.exp(-mu * t)
    return e0 * np.exp(-mu * t) + z0 * (np.exp(-gamma * t) - np.exp(-mu * t)) / (mu - gamma)


# --------------------------------------------------------------------------- F2
def test_extracted_attitude_points_the_thrust_along_u_prime(make_short_config):
    prm = build_element(make_short_config())[1]
    m = 0.52
    rng = np.random.default_rng(2)
    for _ in range(200):
        u = rng.normal(size=3) * (3.0, 3.0, 2.0)
        u[2] = abs(u[2]) + 1e-3
        psi_d = rng.uniform(-math.pi, math.pi)
        phi_d, theta_d = extract_attitude(*u, psi_d)
        axis = model.rotation_matrix(phi_d, theta_d, psi_d) @ np.array([0.0, 0.0, 1.0])
        np.testing.assert_allclose(axis, u / np.linalg.norm(u), atol=1e-12)
        assert thrust_command(prm[P.nominal :], phi_d, theta_d, psi_d, *u) == pytest.approx(
            m * np.linalg.norm(u), rel=1e-12
        )


def test_hover_command_is_level_with_weight_thrust(make_short_config):
    prm = build_element(make_short_config())[1]
    p = (0.2, -0.4, 3.0)
    u = desired_force_direction(prm[P.outer :], prm[P.nominal :], p, (0.0,) * 3, (0.0,) * 3, p, (0.0,) * 3)
    assert extract_attitude(*u, 0.0) == (0.0, 0.0)
    assert thrust_command(prm[P.nominal :], 0.0, 0.0, 0.0, *u) == pytest.approx(5.096, abs=1e-12)


# --------------------------------------------------------------------------- F3
class StraightLine:
    """η1d = (v t, 0, 1), constant velocity along x."""

    def __init__(self, speed: float) -> None:
        self.speed = speed

    def position(self, t):
        return (self.speed * t, 0.0, 1.0)

    def velocity(self, t):
        return (self.speed, 0.0, 0.0)

    def acceleration(self, t):
        return (0.0, 0.0, 0.0)

    def yaw(self, t):
        return 0.0


@pytest.mark.parametrize("speed", [0.5, -1.2, 3.0])
def test_steady_level_flight_pitch_and_thrust(make_short_config, speed):
    """F3: tan θd = κ v_x / g, u_T = m sqrt(g² + (κ v_x)²); v_x = 0.5: θd = 5.325°, u_T = 5.1181 N."""
    cfg = make_short_config(
        2.0,
        **{"inner.controller": "ideal", "initial.position": [0, 0, 1.0], "initial.velocity": [speed, 0, 0]},
    )
    res = simulate(cfg, trajectory=StraightLine(speed))
    assert res.status == "ok"
    kappa, g, m = 0.95 / 0.52, 9.8, 0.52
    np.testing.assert_allclose(res["theta_ref"], math.atan2(kappa * speed, g), atol=1e-13)
    np.testing.assert_allclose(res["phi_ref"], 0.0, atol=1e-13)
    np.testing.assert_allclose(res["thrust"], m * math.hypot(g, kappa * speed), rtol=1e-13)
    np.testing.assert_allclose(res["x"], speed * res["t"], atol=1e-12)
    if speed == 0.5:
        assert math.degrees(res["theta_ref"][0]) == pytest.approx(5.325, abs=5e-4)
        assert res["thrust"][0] == pytest.approx(5.1181, abs=5e-5)


# --------------------------------------------------------------------------- F4
@pytest.mark.parametrize(
    ("position", "velocity", "yaw"),
    [([1.3, -0.2, 0.4], [0.1, 0.3, -0.2], 0.7), ([0.0, 0.5, -1.0], [0.0, 0.0, 0.0], 0.0)],
)
def test_ideal_inner_loop_position_error_is_critically_damped(make_short_config, position, velocity, yaw):
    """F4: with η2 := η2d, η1e(t) = (e0 + (ė0 + 2e0) t) e^{−2t} per axis (K_P = K_D = 4)."""
    cfg = make_short_config(
        3.0,
        **{"inner.controller": "ideal", "initial.position": position, "initial.velocity": velocity},
        **{"reference.yaw": yaw},
    )
    res = simulate(cfg)
    t = res["t"]
    helix0 = np.array([1.0, 0.0, 0.0])  # the helix at t = 0 and its velocity (R = 1, ω = 0.5, v_z = 0.1)
    helix_v0 = np.array([0.0, 0.5, 0.1])
    for a, axis in enumerate("xyz"):
        e0 = position[a] - helix0[a]
        ed0 = velocity[a] - helix_v0[a]
        expected = (e0 + (ed0 + 2 * e0) * t) * np.exp(-2 * t)
        np.testing.assert_allclose(res[axis] - res[f"{axis}_ref"], expected, atol=1e-9)


# --------------------------------------------------------------------------- F5
@pytest.mark.parametrize(("mu", "gamma"), [(8.0, 20.0), (10.0, 10.0), (12.0, 5.0)])
def test_ii_attitude_error_follows_the_target_dynamics(make_short_config, mu, gamma):
    """F5: I&I 3.5A with an analytic reference: z(t) = z0 e^{−γt} and e1(t) of (5.19) corrected."""
    offset = np.array([0.05, -0.03, 0.01])
    amp = np.array([0.1, 0.08, 0.02])
    freq = np.array([1.0, 1.5, 0.7])
    phase = np.array([0.0, 0.5, 1.0])
    eta0 = np.array([0.12, -0.06, 0.03])
    nu0 = np.array([0.1, 0.2, -0.05])
    cfg = make_short_config(
        3.0,
        **{"inner.attitude_reference": "analytic", "inner.att_offset": offset.tolist()},
        **{"inner.att_amplitude": amp.tolist(), "inner.att_frequency": freq.tolist()},
        **{
            "inner.att_phase": phase.tolist(),
            "inner.att_thrust": 5.096,
            "inner.mu": mu,
            "inner.gamma": gamma,
        },
        **{"initial.attitude": eta0.tolist(), "initial.body_rates": nu0.tolist()},
    )
    res = simulate(cfg)
    assert res.status == "ok"
    assert res.metrics["clipped_steps"] == 0
    t = res["t"]
    eta_d = offset[:, None] + amp[:, None] * np.sin(np.outer(freq, t) + phase[:, None])
    np.testing.assert_allclose([res[f"{a}_ref"] for a in ANGLES], eta_d, atol=1e-15)
    e0 = eta0 - eta_d[:, 0]
    e0_dot = model.euler_rate_matrix(eta0[0], eta0[1]) @ nu0 - amp * freq * np.cos(phase)
    z0 = e0_dot + mu * e0
    for a, name in enumerate(ANGLES):
        np.testing.assert_allclose(res[f"z_{name}"], z0[a] * np.exp(-gamma * t), atol=1e-8)
        e1 = res[name] - res[f"{name}_ref"]
        np.testing.assert_allclose(e1, second_order_error(t, e0[a], z0[a], mu, gamma), atol=1e-9)


# --------------------------------------------------------------------------- F6
def test_literal_ii_keeps_an_attitude_offset_that_ii_removes(make_short_config):
    """F6: in 3.5B x1 − x1d obeys F5 exactly but η2 − η2d does not converge; 3.5A does converge."""
    start = make_short_config(1e-3, **STRONG_VEHICLE)
    eta_d0 = np.array([simulate(start)[f"{a}_ref"][0] for a in ANGLES])
    eta0 = eta_d0 + np.array([0.3, -0.2, 0.4])
    finals = {}
    for controller in ("ii-literal", "ii"):
        cfg = make_short_config(
            10.0, **STRONG_VEHICLE, **{"inner.controller": controller, "initial.attitude": eta0.tolist()}
        )
        res = simulate(cfg)
        assert res.status == "ok"
        assert res.metrics["clipped_steps"] == 0
        finals[controller] = np.array([res[a][-1] - res[f"{a}_ref"][-1] for a in ANGLES])
        if controller == "ii-literal":
            t = res["t"]
            for a, name in enumerate(ANGLES):
                e1 = res[f"x1_{name}"] - res[f"x1d_{name}"]
                e0 = eta0[a] - eta_d0[a]  # x1(0) = η2(0), x1d(0) = X1(0) = η2d(0); ν2(0) = ν2d(0) = 0
                np.testing.assert_allclose(e1, second_order_error(t, e0, 8.0 * e0, 8.0, 20.0), atol=1e-8)
    assert np.linalg.norm(finals["ii-literal"]) > 0.03
    assert np.abs(finals["ii-literal"][0]) > 0.02
    assert np.linalg.norm(finals["ii"]) < 1e-3


# --------------------------------------------------------------------------- F7
def test_constant_disturbance_leaves_the_predicted_offset(make_short_config):
    """F7: constant d in ν̇2: ii settles at e1 = J2(η2) d/(γμ); ii-literal at x1 − x1d = d/(γμ)."""
    d = np.array([0.5, -0.3, 0.2])
    offset = np.array([0.1, -0.05, 0.02])
    common = {"disturbance.kind": "constant", "disturbance.offset": d.tolist(), "reference.kind": "setpoint"}
    common |= {"inner.attitude_reference": "analytic", "inner.att_offset": offset.tolist()}
    common |= {"inner.att_thrust": 5.096, "initial.attitude": offset.tolist()}
    ii, literal = (
        simulate(make_short_config(4.0, **common, **{"inner.controller": c})) for c in ("ii", "ii-literal")
    )
    assert ii.status == literal.status == "ok"
    eta = np.array([ii[a][-1] for a in ANGLES])
    e1 = eta - np.array([ii[f"{a}_ref"][-1] for a in ANGLES])
    np.testing.assert_allclose(e1, model.euler_rate_matrix(eta[0], eta[1]) @ d / 160.0, atol=1e-9)
    x1e = np.array([literal[f"x1_{a}"][-1] - literal[f"x1d_{a}"][-1] for a in ANGLES])
    np.testing.assert_allclose(x1e, d / 160.0, atol=1e-9)


# --------------------------------------------------------------------------- F9
@pytest.mark.parametrize("seed", range(5))
def test_backstepping_lyapunov_identities_hold_pointwise(make_short_config, seed):
    """F9: Z̄̇1 = −Γ1 Z̄1 + J2 Z2 and V̇2 = −Z̄1ᵀΓ1Z̄1 − Z2ᵀΓ2Z2 at random states, with the J2 of (5.29)/(5.32)."""
    rng = np.random.default_rng(100 + seed)
    g1, g2, tt = rng.uniform(1, 30, 3), rng.uniform(1, 30, 3), rng.uniform(5, 80, 3)
    cfg = make_short_config(
        **{"inner.controller": "backstepping", "inner.Gamma1": g1.tolist(), "inner.Gamma2": g2.tolist()},
        **{"inner.T": tt.tolist()},
    )
    prm = build_element(cfg)[1]
    p = cfg.plant
    inertia = np.array([p.I_x, p.I_y, p.I_z])
    for _ in range(50):
        eta = rng.uniform(-1, 1, 3) * (1.0, 1.2, 3.0)
        nu, eta_d, eta_d_dot, nu_d, eps = (rng.normal(size=3) for _ in range(5))
        omega = rng.uniform(-400, 400)
        tau0, nu_d_dot, eps_dot = (
            np.array(v)
            for v in backstepping.torque(prm[P.controller :], prm[P.nominal :], eta, nu, eta_d, eta_d_dot, nu_d, eps)
        )
        tau = tau0 + p.I_R * omega * np.array([nu[1], -nu[0], 0.0])  # gyroscopic term added by the loop
        drift = np.array(model.rotational_drift(*nu, omega, p.I_x, p.I_y, p.I_z, p.I_R, p.k_r))
        nu_dot = drift + tau / inertia
        j2 = model.euler_rate_matrix(eta[0], eta[1])
        z1 = eta - eta_d
        z1bar = z1 - eps
        z2 = nu - nu_d
        z1bar_dot = (j2 @ nu - eta_d_dot) - eps_dot
        z2_dot = nu_dot - nu_d_dot
        np.testing.assert_allclose(
            z1bar_dot, -g1 * z1bar + j2 @ z2, atol=1e-12 * (1 + np.abs(z1bar_dot).max())
        )
        v_dot = z1bar @ z1bar_dot + z2 @ z2_dot
        target = -(z1bar * g1) @ z1bar - (z2 * g2) @ z2
        assert v_dot == pytest.approx(target, rel=1e-10, abs=1e-10)


# --------------------------------------------------------------------------- F10
LAMBDAS = np.array([15.0, 8.0, 40.0])


def _td_trajectory(prm, command, t):
    def rhs(tt, s):
        return np.concatenate([s[3:], differentiator_acceleration(prm[P.differentiator :], s[:3], s[3:], command(tt))])

    return solve_ivp(rhs, (0, t[-1]), np.zeros(6), t_eval=t, rtol=1e-12, atol=1e-13).y


def test_tracking_differentiator_step_and_ramp(make_short_config):
    """F10: X1/η2d = Λ²/(s+Λ)²: step 1 − (1+λt)e^{−λt}; ramp v t: X1 − vt → −2v/λ, X2 → v."""
    prm = build_element(make_short_config(**{"inner.Lambda": LAMBDAS.tolist()}))[1]
    t = np.linspace(0.0, 1.5, 301)
    lam = LAMBDAS[:, None]
    step = _td_trajectory(prm, lambda _t: (1.0, 1.0, 1.0), t)
    np.testing.assert_allclose(step[:3], 1 - (1 + lam * t) * np.exp(-lam * t), atol=1e-10)
    np.testing.assert_allclose(step[3:], lam**2 * t * np.exp(-lam * t), atol=1e-9)
    v = np.array([0.3, -0.2, 1.0])[:, None]
    ramp = _td_trajectory(prm, lambda tt: tuple(v[:, 0] * tt), t)
    lag = -2 * v / lam + (2 * v / lam + v * t) * np.exp(-lam * t)  # exact X1 − vt from X1(0) = X2(0) = 0
    np.testing.assert_allclose(ramp[:3] - v * t, lag, atol=1e-10)
    np.testing.assert_allclose(ramp[:3, -1] - v[:, 0] * t[-1], -2 * v[:, 0] / LAMBDAS, atol=1e-5)
    np.testing.assert_allclose(ramp[3:, -1], v[:, 0], atol=1e-4)

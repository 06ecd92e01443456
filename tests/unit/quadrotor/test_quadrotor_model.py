"""Physics of the quadrotor model ((4.1)-(4.15); checks F1, F2): equilibria, closed forms, invariants, mixer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from iicontrol.api import simulate
from iicontrol.quadrotor import model
from iicontrol.quadrotor.params import QuadrotorParams

P0 = QuadrotorParams()
RNG_SEED = 20130501


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def skew(v) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def random_attitudes(n: int, seed: int = RNG_SEED) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-math.pi, math.pi, n), rng.uniform(-1.4, 1.4, n), rng.uniform(-math.pi, math.pi, n)]
    )


def derivative_5pt(f, h: float = 1e-3):
    """Fourth-order central difference of a function of one scalar at 0."""
    return (f(-2 * h) - 8 * f(-h) + 8 * f(h) - f(2 * h)) / (12 * h)


# --------------------------------------------------------------------------- hover (F2)
def test_hover_equilibrium_is_exact():
    f_hover = P0.m * P0.g / 4
    state = np.array([0.3, -1.2, 2.0, 0, 0, 0, 0, 0, 0.7, 0, 0, 0])  # any position and yaw
    xdot = model.plant_derivative(state, [f_hover] * 4, P0)
    np.testing.assert_allclose(xdot, 0.0, atol=1e-14)
    assert f_hover == pytest.approx(1.274, abs=1e-12)
    assert 4 * f_hover == pytest.approx(5.096, abs=1e-12)
    omega_i = model.rotor_speed(f_hover, P0.k)
    assert omega_i == pytest.approx(math.sqrt(1.274 / 3.13e-5), rel=1e-14)
    assert omega_i == pytest.approx(201.7, abs=0.06)
    assert model.net_rotor_speed(f_hover, f_hover, f_hover, f_hover, P0.k, 1.0) == 0.0


def test_hover_is_a_fixed_point_of_the_closed_loop(make_short_config):
    """Set-point at the start, at rest: every logged signal keeps its hover value (F2 numbers)."""
    cfg = make_short_config(2.0, **{"reference.kind": "setpoint", "reference.position": [1.0, 0.0, 0.0]})
    res = simulate(cfg)
    assert res.status == "ok"
    for name in ("x", "y", "z"):
        np.testing.assert_allclose(res[name], [1.0, 0.0, 0.0]["xyz".index(name)], atol=1e-14)
    for name in ("vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r", "tau_p", "tau_q", "tau_r", "Omega"):
        np.testing.assert_allclose(res[name], 0.0, atol=1e-14)
    np.testing.assert_allclose(res["thrust"], 5.096, rtol=1e-14)
    for i in range(1, 5):
        np.testing.assert_allclose(res[f"f{i}"], 1.274, rtol=1e-14)
        np.testing.assert_allclose(res[f"omega{i}"], math.sqrt(1.274 / 3.13e-5), rtol=1e-14)


# --------------------------------------------------------------------------- free fall
@pytest.mark.parametrize("k_t", [0.0, 0.95, 3.0])
def test_free_fall_matches_closed_form(k_t):
    """Zero rotor forces: ẍ = −κẋ, z̈ = −g − κż (4.10); κ = 0 gives z0 + v0 t − g t²/2."""
    p = P0._replace(k_t=k_t)
    kap = p.kappa
    x0 = np.array([0.5, -0.2, 10.0, 0.4, -0.3, 1.5, 0.3, -0.2, 0.1, 0.0, 0.0, 0.0])
    t = np.linspace(0.0, 2.0, 41)
    sol = solve_ivp(
        lambda _t, s: model.plant_derivative(s, [0.0] * 4, p), (0, 2.0), x0, t_eval=t, rtol=1e-12, atol=1e-12
    )
    vz0, g = x0[5], p.g
    if kap == 0.0:
        z = x0[2] + vz0 * t - 0.5 * g * t**2
        x = x0[0] + x0[3] * t
    else:
        decay = np.exp(-kap * t)
        z = x0[2] - g * t / kap + (vz0 + g / kap) * (1 - decay) / kap
        x = x0[0] + x0[3] * (1 - decay) / kap
    np.testing.assert_allclose(sol.y[2], z, atol=1e-9)
    np.testing.assert_allclose(sol.y[0], x, atol=1e-9)
    np.testing.assert_allclose(sol.y[6:9], x0[6:9, None] * np.ones_like(t), atol=1e-12)  # no torque, no rate


# --------------------------------------------------------------------------- torque-free rotation
@pytest.mark.parametrize("nu0", [(0.3, -0.2, 1.5), (1.0, 0.4, -0.3), (-0.5, 0.8, 0.2)])
def test_torque_free_rotation_conserves_momentum_and_energy(nu0):
    """k_r = 0, I_R = 0, no forces: world-frame angular momentum J1 I_M ν2 and ½ν2ᵀI_Mν2 are constant."""
    p = P0._replace(k_r=0.0, I_R=0.0, I_y=0.0093)  # three distinct inertias
    inertia = p.inertia
    x0 = np.zeros(12)
    x0[6:9] = (0.2, -0.1, 0.4)
    x0[9:12] = nu0
    t = np.linspace(0.0, 1.0, 201)
    sol = solve_ivp(
        lambda _t, s: model.plant_derivative(s, [0.0] * 4, p), (0, 1.0), x0, t_eval=t, rtol=1e-12, atol=1e-13
    )
    assert sol.success
    assert np.max(np.abs(sol.y[7])) < 1.3  # away from the Euler singularity
    moments = np.array([model.rotation_matrix(*s[6:9]) @ inertia @ s[9:12] for s in sol.y.T])
    energy = np.array([0.5 * s[9:12] @ inertia @ s[9:12] for s in sol.y.T])
    np.testing.assert_allclose(moments, np.broadcast_to(moments[0], moments.shape), atol=1e-11)
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)
    assert np.ptp(sol.y[9:12], axis=1).max() > 1e-2  # the rates do change (not a trivial spin)


# --------------------------------------------------------------------------- rotations (F1)
@pytest.mark.parametrize("eta", random_attitudes(12))
def test_rotation_matrix_is_zyx_and_orthonormal(eta):
    phi, theta, psi = eta
    r = model.rotation_matrix(phi, theta, psi)
    np.testing.assert_allclose(r, rz(psi) @ ry(theta) @ rx(phi), atol=1e-15)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(model.thrust_axis(phi, theta, psi), r[:, 2], atol=1e-15)


@pytest.mark.parametrize("eta", random_attitudes(10, seed=3))
def test_corrected_euler_rate_matrix_gives_body_rates(eta):
    """R^T Ṙ = [ν2]× along η̇2 = J2(η2) ν2 with the corrected J2 (erratum 1); the printed one fails."""
    rng = np.random.default_rng(int(1e6 * abs(eta[0])))
    nu = rng.normal(size=3)
    phi, theta, psi = eta
    j2 = model.euler_rate_matrix(phi, theta)
    eta_dot = j2 @ nu
    rdot = derivative_5pt(lambda h: model.rotation_matrix(*(eta + h * eta_dot)))
    r = model.rotation_matrix(phi, theta, psi)
    np.testing.assert_allclose(r.T @ rdot, skew(nu), atol=1e-9 * max(1.0, np.abs(eta_dot).max()))
    np.testing.assert_allclose(model.euler_rates(phi, theta, *nu), eta_dot, rtol=1e-14, atol=1e-14)
    printed = j2.copy()
    printed[2, 1] = math.cos(phi) / math.cos(theta)  # thesis (4.5) as printed
    rdot_printed = derivative_5pt(lambda h: model.rotation_matrix(*(eta + h * printed @ nu)))
    assert np.abs(r.T @ rdot_printed - skew(nu)).max() > 1e-3


@pytest.mark.parametrize("eta", random_attitudes(10, seed=5))
def test_euler_rate_matrix_inverse_determinant_and_derivative(eta):
    phi, theta, _ = eta
    rng = np.random.default_rng(int(1e6 * abs(eta[2])))
    nu, rates, a = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    j2 = model.euler_rate_matrix(phi, theta)
    assert np.linalg.det(j2) == pytest.approx(1.0 / math.cos(theta), rel=1e-12)
    np.testing.assert_allclose(model.body_rates_from_euler_rates(phi, theta, *(j2 @ a)), a, atol=1e-12)
    np.testing.assert_allclose(
        j2 @ np.array(model.body_rates_from_euler_rates(phi, theta, *a)), a, atol=1e-12
    )
    np.testing.assert_allclose(model.euler_rate_matrix_transpose_times(phi, theta, *a), j2.T @ a, atol=1e-12)
    # J̇2 ν2 along (φ̇, θ̇) against a finite difference of J2
    j2dot = derivative_5pt(
        lambda h: model.euler_rate_matrix(phi + h * rates[0], theta + h * rates[1]), h=1e-4
    )
    scale = max(1.0, np.abs(j2dot).max())
    np.testing.assert_allclose(
        model.euler_rate_matrix_dot_times(phi, theta, rates[0], rates[1], *nu), j2dot @ nu, atol=1e-8 * scale
    )


# --------------------------------------------------------------------------- quaternions
@pytest.mark.parametrize("eta", random_attitudes(8, seed=11))
def test_quaternion_helpers_match_zyx_rotation(eta):
    w, x, y, z = model.quaternion_from_euler(*eta)
    assert w * w + x * x + y * y + z * z == pytest.approx(1.0, abs=1e-15)
    r_quat = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(r_quat, model.rotation_matrix(*eta), atol=1e-14)
    np.testing.assert_allclose(model.euler_from_quaternion(w, x, y, z), eta, atol=1e-12)
    # q̇ = ½ q ⊗ (0, ν) is the derivative of q(η(t)) along η̇ = J2 ν
    nu = np.array([0.4, -0.7, 0.25])
    eta_dot = model.euler_rate_matrix(eta[0], eta[1]) @ nu
    qdot_fd = derivative_5pt(lambda h: np.array(model.quaternion_from_euler(*(eta + h * eta_dot))))
    np.testing.assert_allclose(model.quaternion_derivative(w, x, y, z, *nu), qdot_fd, atol=1e-9)


def test_quaternion_and_euler_plants_agree_to_integration_accuracy(make_short_config):
    """Same closed loop with the attitude integrated as Euler angles or as a unit quaternion."""
    names = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r", "tau_p", "tau_q", "tau_r")
    start = {"initial.attitude": [0.05, -0.05, 0.01], "initial.position": [1.05, 0.05, -0.05]}
    start["initial.body_rates"] = [0.2, -0.1, 0.02]
    diffs = []
    for dt in (2e-3, 1e-3):
        runs = [
            make_short_config(2.0, **start, **{"plant.attitude": a, "sim.dt": dt})
            for a in ("euler", "quaternion")
        ]
        euler, quat = simulate(runs)
        assert euler.status == quat.status == "ok"
        assert euler.metrics["clipped_steps"] == 0
        diffs.append(max(np.abs(euler[n] - quat[n]).max() for n in names))
    assert diffs[1] < 1e-9
    assert diffs[0] / diffs[1] > 8  # the difference is RK4 error: it shrinks like dt⁴


@pytest.mark.parametrize(("yaw0", "yaw_ref"), [(3.1, 3.2), (-3.1, -3.2), (6.2, 6.35)])
def test_quaternion_plant_keeps_yaw_continuous_across_pi(make_short_config, yaw0, yaw_ref):
    """A yaw reference beyond ±π: the quaternion's angles are unwrapped, so both plant models still agree."""
    runs = [
        make_short_config(
            2.0,
            **{"plant.attitude": a, "reference.kind": "setpoint", "reference.position": [1.0, 0.0, 0.0]},
            **{"reference.yaw": yaw_ref, "initial.attitude": [0.0, 0.0, yaw0]},
        )  # fmt: skip
        for a in ("euler", "quaternion")
    ]
    euler, quat = simulate(runs)
    assert euler.status == quat.status == "ok"
    for name in ("phi", "theta", "psi", "x", "y", "z", "tau_r"):
        np.testing.assert_allclose(quat[name], euler[name], atol=1e-9, err_msg=name)
    assert quat["psi"][-1] == pytest.approx(yaw_ref, abs=1e-3)


# --------------------------------------------------------------------------- mixer (4.15)
def test_mixer_inverse_is_the_inverse():
    rng = np.random.default_rng(RNG_SEED)
    for f in rng.uniform(-2, 3, size=(20, 4)):
        np.testing.assert_allclose(
            model.mixer_inverse(*model.mixer(*f, P0.l, P0.d_y), P0.l, P0.d_y), f, atol=1e-12
        )
    for u in rng.uniform(-1, 6, size=(20, 4)):
        np.testing.assert_allclose(
            model.mixer(*model.mixer_inverse(*u, P0.l, P0.d_y), P0.l, P0.d_y), u, atol=1e-12
        )
    mix = np.column_stack([model.mixer(*e, P0.l, P0.d_y) for e in np.eye(4)])
    assert np.linalg.det(mix) == pytest.approx(-8 * P0.d_y * P0.l**2, rel=1e-12)


def test_mixer_spec_example_and_literal_table_value():
    """Erratum 2: τ = (0.05, −0.05, 0.01) N m, u_T = mg: d_y = c_d/k gives feasible forces, d = 7.5e-7 not."""
    assert P0.d_y == pytest.approx(0.02396, abs=5e-6)
    thrust = P0.m * P0.g
    f = model.mixer_inverse(0.05, -0.05, 0.01, thrust, P0.l, P0.d_y)
    # (4.15) by hand: f = u_T/4 ∓ τ_p,q/(2l) ± τ_r/(4 d_y) = 1.274 ∓ 0.122 ± 0.104 N
    np.testing.assert_allclose(f, (1.256, 1.292, 1.500, 1.048), atol=6e-4)
    literal = model.mixer_inverse(0.05, -0.05, 0.01, thrust, P0.l, 7.5e-7)
    np.testing.assert_allclose(literal, (3334, -3332, 3335, -3332), atol=0.6)


def test_rotational_drift_and_compensation_match_vector_form():
    rng = np.random.default_rng(7)
    for _ in range(10):
        nu = rng.normal(size=3)
        omega = rng.uniform(-300, 300)
        inertia = np.diag([P0.I_x, P0.I_y, P0.I_z])
        e3 = np.array([0.0, 0.0, 1.0])
        expected = np.linalg.solve(
            inertia, -np.cross(nu, inertia @ nu) - P0.I_R * np.cross(nu, e3) * omega - P0.k_r * nu
        )
        args = (*nu, omega, P0.I_x, P0.I_y, P0.I_z, P0.I_R, P0.k_r)
        np.testing.assert_allclose(model.rotational_drift(*args), expected, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(
            model.torque_compensation(*args), -inertia @ expected, rtol=1e-12, atol=1e-15
        )

"""Observer equations (docs/model.md, Velocity observers) in open loop, against solvers and closed forms (F12, F13).

The compiled right-hand sides of :mod:`iicontrol.quadrotor.observers` are driven by
a known translational motion ``ẍ = ū − κ ẋ`` (per axis) and integrated by scipy's
adaptive Runge-Kutta, independently of the closed-loop engine.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from iicontrol.quadrotor.observers import (
    ii_observer_derivative,
    ii_observer_velocity,
    luenberger_derivative,
    luenberger_gains,
    luenberger_matrices,
)
from iicontrol.quadrotor.simulate import build_element

KAPPA = 0.95 / 0.52  # k_t/m of Table 4.1, 1/s (1.827)


def _prm(make_short_config, **dotted):
    """The observer block's parameter view of a configuration."""
    from iicontrol.quadrotor.layout import P

    return build_element(make_short_config(**dotted))[1][P.observer :]


def _u_bar(t: float) -> np.ndarray:
    """An arbitrary smooth input (m/s²), different on each axis."""
    return np.array([0.7 * np.sin(1.3 * t), -0.4 + 0.2 * np.cos(0.7 * t), 0.3 * np.sin(2.1 * t + 0.4)])


@pytest.mark.parametrize(
    ("p1", "p2", "l1", "l2"), [(8.0, 12.0, 18.1731, 62.7992), (6.8269, 10.2404, None, None)]
)
def test_f13_closed_form_gains_place_the_poles(p1, p2, l1, l2):
    g1, g2 = luenberger_gains(p1, p2, KAPPA)
    if l1 is not None:
        assert g1 == pytest.approx(l1, abs=5e-5)
        assert g2 == pytest.approx(l2, abs=5e-5)
    A, _, C = luenberger_matrices(KAPPA)
    L = np.array([[g1], [g2]])
    eig = np.sort(np.linalg.eigvals(A - L @ C).real)
    np.testing.assert_allclose(eig, [-p2, -p1], rtol=1e-12)
    # characteristic polynomial s² + (l1 + κ)s + (l1 κ + l2)
    np.testing.assert_allclose(np.poly(A - L @ C), [1.0, g1 + KAPPA, g1 * KAPPA + g2], rtol=1e-12)


@pytest.mark.parametrize("poles", [(8.0, 12.0), (3.0, 4.5), (50.0, 75.0)])
def test_f13_gains_agree_with_python_control_place(poles):
    A, _, C = luenberger_matrices(KAPPA)
    placed = control.place(A.T, C.T, [-poles[0], -poles[1]]).T  # observer gain by duality
    np.testing.assert_allclose(placed.ravel(), luenberger_gains(*poles, KAPPA), rtol=1e-9)


def test_config_fills_the_luenberger_gains_from_the_poles(make_short_config):
    from iicontrol.quadrotor.observers import LB

    prm = _prm(make_short_config, **{"observer.kind": "luenberger", "observer.poles": [8.0, 12.0]})
    l1, l2 = luenberger_gains(8.0, 12.0, KAPPA)
    np.testing.assert_allclose(prm[LB.l1 : LB.l1 + 3], l1)
    np.testing.assert_allclose(prm[LB.l2 : LB.l2 + 3], l2)


def _ii_open_loop(prm, kappa_true, kappa_hat, x0, v0, T, u_fun):
    """Integrate plant (x, v) and I&I observer ξ with scipy; returns (t, ζ̂ − v)."""
    lam = np.asarray(prm[_lam_slice()])

    def rhs(t, s):
        x, v, xi = s[0:3], s[3:6], s[6:9]
        u = u_fun(t)
        zeta = np.array(ii_observer_velocity(prm, xi, x))
        dxi = np.array(ii_observer_derivative(prm, kappa_hat, zeta, u))
        return np.concatenate([v, u - kappa_true * v, dxi])

    s0 = np.concatenate([x0, v0, -lam * x0])  # ξ(0) = −λ y(0): ζ̂(0) = 0 (docs/model.md, Initial states)
    t_eval = np.linspace(0.0, T, 201)
    sol = solve_ivp(rhs, (0.0, T), s0, t_eval=t_eval, rtol=1e-11, atol=1e-12, method="DOP853")
    zeta = sol.y[6:9] + lam[:, None] * sol.y[0:3]
    return sol.t, zeta - sol.y[3:6]


def _lam_slice():
    from iicontrol.quadrotor.observers import LB

    return slice(LB.lambda_, LB.lambda_ + 3)


@pytest.mark.parametrize("lam", [5.0, 1.0, 20.0])
def test_f12_error_decays_exactly_at_lambda_plus_kappa_for_any_input(make_short_config, lam):
    prm = _prm(make_short_config, **{"observer.kind": "ii", "observer.lambda": lam})
    v0 = np.array([0.3, -0.2, 0.5])
    t, z = _ii_open_loop(prm, KAPPA, KAPPA, np.array([1.0, 0.0, 0.0]), v0, 2.0, _u_bar)
    expected = -v0[:, None] * np.exp(-(lam + KAPPA) * t)[None, :]
    np.testing.assert_allclose(z, expected, atol=1e-9)


def test_f12_printed_observer_would_be_biased_but_the_corrected_one_is_not(make_short_config):
    """Erratum (6.16) (docs/errata.md): the printed law ξ̇ = −(1 + κ)(ξ + λy) + ū leaves ż = −(1+κ)z + (λ−1)ζ."""
    prm = _prm(make_short_config, **{"observer.kind": "ii", "observer.lambda": 5.0})
    v = np.array([0.4, -0.3, 0.2])
    t, z = _ii_open_loop(prm, KAPPA, KAPPA, np.zeros(3), v, 8.0, lambda t: KAPPA * v)  # constant velocity
    assert np.max(np.abs(z[:, -1])) < 1e-9
    printed_bias = (5.0 - 1.0) * v / (1.0 + KAPPA)  # steady state of the printed error equation
    assert np.min(np.abs(printed_bias)) > 0.1


@pytest.mark.parametrize("k_t_obs", [0.5, 1.4])
def test_f12_bias_under_a_drag_mismatch_at_constant_velocity(make_short_config, k_t_obs):
    lam = 5.0
    prm = _prm(make_short_config, **{"observer.kind": "ii", "observer.lambda": lam})
    kappa_hat = k_t_obs / 0.52
    zeta = np.array([0.5, -0.25, 0.1])
    t, z = _ii_open_loop(prm, KAPPA, kappa_hat, np.zeros(3), zeta, 8.0, lambda t: KAPPA * zeta)
    z_ss = (KAPPA - kappa_hat) * zeta / (lam + kappa_hat)
    np.testing.assert_allclose(z[:, -1], z_ss, rtol=1e-7, atol=1e-10)


def test_f13_luenberger_error_follows_the_matrix_exponential(make_short_config):
    p1, p2 = 8.0, 12.0
    prm = _prm(make_short_config, **{"observer.kind": "luenberger", "observer.poles": [p1, p2]})
    x0, v0 = np.array([1.0, 0.0, 0.0]), np.array([0.3, -0.2, 0.5])

    def rhs(t, s):
        x, v, xh = s[0:3], s[3:6], s[6:12]
        u = _u_bar(t)
        d1, d2 = luenberger_derivative(prm, KAPPA, xh, x, u)
        return np.concatenate([v, u - KAPPA * v, d1, d2])

    s0 = np.concatenate([x0, v0, x0, np.zeros(3)])  # x̂(0) = (y(0), 0) (docs/model.md, Initial states)
    T = 1.5
    sol = solve_ivp(rhs, (0.0, T), s0, t_eval=np.linspace(0, T, 61), rtol=1e-11, atol=1e-12, method="DOP853")
    A, _, C = luenberger_matrices(KAPPA)
    F = A - np.array([[luenberger_gains(p1, p2, KAPPA)[0]], [luenberger_gains(p1, p2, KAPPA)[1]]]) @ C
    for axis in range(3):
        e0 = np.array([0.0, -v0[axis]])
        expected = np.array([expm(F * t) @ e0 for t in sol.t])
        got = np.stack([sol.y[6 + axis] - sol.y[axis], sol.y[9 + axis] - sol.y[3 + axis]], axis=1)
        np.testing.assert_allclose(got, expected, atol=1e-9)


def test_transfer_functions_of_the_chapter_6_observers():
    """y → ζ̂ of I&I is λs/(s + λ + κ) (direct feedthrough λ); Luenberger's y → x̂2 is strictly proper."""
    lam = 5.0
    s = 1j * np.array([0.1, 1.0, 10.0, 1e3, 1e6])
    ii = lam * s / (s + lam + KAPPA)
    assert abs(ii[-1] - lam) < 1e-4 * lam  # high-frequency gain λ: noise passes with gain λ
    l1, l2 = luenberger_gains(8.0, 12.0, KAPPA)
    lu = l2 * s / (s**2 + (l1 + KAPPA) * s + (l1 * KAPPA + l2))
    assert abs(lu[-1]) < 1e-4  # rolls off
    # state-space check of the Luenberger velocity transfer function
    A, _, C = luenberger_matrices(KAPPA)
    L = np.array([[l1], [l2]])
    sys = control.ss(A - L @ C, L, np.array([[0.0, 1.0]]), 0.0)
    np.testing.assert_allclose(np.squeeze(sys(s[:3])), lu[:3], rtol=1e-10)

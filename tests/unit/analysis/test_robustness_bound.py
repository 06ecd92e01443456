"""Theorem 5.2 as corrected in SPEC section 1: Lyapunov matrix (F8), ‖α‖, admissible δ1 and the bound b."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from iicontrol.analysis.robustness import (
    alpha_norm,
    bound_report,
    error_matrix,
    lyapunov_matrix,
    simulated_error_bound,
    weight_matrix,
)
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.params import QuadrotorParams


def f8_closed_form(mu: float, gamma: float) -> np.ndarray:
    """SPEC §4 F8: P of the corrected (5.50) per axis for Q = I."""
    g1, g2 = gamma * mu, gamma + mu
    return np.array(
        [[(g1**2 + g1 + g2**2) / (2 * g1 * g2), 1 / (2 * g1)], [1 / (2 * g1), (g1 + 1) / (2 * g1 * g2)]]
    )


@pytest.mark.parametrize(("mu", "gamma"), [(8.0, 20.0), (1.0, 1.0), (3.0, 50.0), (12.5, 4.0)])
def test_lyapunov_matrix_matches_f8_and_scipy(mu: float, gamma: float) -> None:
    P = lyapunov_matrix(mu, gamma)
    np.testing.assert_allclose(P, f8_closed_form(mu, gamma), rtol=1e-12)
    E = error_matrix(mu, gamma)
    np.testing.assert_allclose(P, scipy.linalg.solve_continuous_lyapunov(E.T, -np.eye(2)), rtol=1e-10)
    np.testing.assert_allclose(P @ E + E.T @ P, -np.eye(2), atol=1e-12)


def test_spec_numbers_for_default_gains() -> None:
    rep = bound_report(8.0, 20.0)
    assert rep.gamma1 == 160.0 and rep.gamma2 == 28.0  # erratum 3: γ1 = γμ, not γ
    assert rep.lambda_max_P == pytest.approx(2.9625, rel=1e-4)
    assert rep.lambda_min_P == pytest.approx(0.017965, rel=1e-4)
    assert rep.delta1_admissible == pytest.approx(1 / (2 * rep.lambda_max_P))
    assert 0.168 < rep.delta1_admissible < 0.169


def test_hand_computed_bound_mu_gamma_one() -> None:
    # μ = γ = 1: γ1 = 1, γ2 = 2, P = [[3/2, 1/2], [1/2, 1/2]], eigenvalues 1 ± 1/√2.
    lam_max, lam_min = 1 + 1 / math.sqrt(2), 1 - 1 / math.sqrt(2)
    delta1, delta2, theta = 0.1, 0.5, 0.5
    lam_M = 1 - 2 * lam_max * delta1  # 0.658579
    kappa = 2 * lam_max * delta2 / (theta * lam_M)  # 5.18421
    b = kappa * (math.sqrt(2) + 1)  # sqrt(λmax/λmin) = 1 + √2
    rep = bound_report(1.0, 1.0, delta1=delta1, delta2=delta2, theta=theta)
    np.testing.assert_allclose(rep.P, [[1.5, 0.5], [0.5, 0.5]], rtol=1e-12)
    assert rep.lambda_max_P == pytest.approx(lam_max, rel=1e-12)
    assert rep.lambda_min_P == pytest.approx(lam_min, rel=1e-12)
    assert rep.delta1_admissible == pytest.approx(1 / (2 + math.sqrt(2)), rel=1e-12)
    assert rep.certified
    assert rep.kappa == pytest.approx(kappa, rel=1e-12) and rep.kappa == pytest.approx(5.18421, rel=1e-5)
    assert rep.b == pytest.approx(b, rel=1e-12) and rep.b == pytest.approx(12.5158, rel=1e-5)
    # the thesis's printed (5.58) is a different number (α1 built on Q instead of P)
    assert rep.b_thesis == pytest.approx(lam_max**1.5 * delta2 / (theta * lam_M) * math.sqrt(2.0), rel=1e-12)
    assert rep.b_thesis != pytest.approx(rep.b, rel=0.1)


def test_bound_is_the_radius_of_the_level_set() -> None:
    # b = max ‖e‖ over {eᵀPe ≤ λmax κ²}: attained along the eigenvector of λmin(P).
    rep = bound_report(8.0, 20.0, delta1=0.05, delta2=1.0)
    P = np.array(rep.P)
    w, v = np.linalg.eigh(P)
    level = rep.lambda_max_P * rep.kappa**2
    e_far = v[:, 0] * math.sqrt(level / w[0])
    assert e_far @ P @ e_far == pytest.approx(level)
    assert np.linalg.norm(e_far) == pytest.approx(rep.b, rel=1e-12)
    rng = np.random.default_rng(1)
    d = rng.normal(size=(2000, 2))
    d /= np.sqrt(np.einsum("ni,ij,nj->n", d, P, d))[:, None] / math.sqrt(level)
    assert np.linalg.norm(d, axis=1).max() <= rep.b * (1 + 1e-12)


def test_perturbed_error_system_stays_within_the_bound() -> None:
    # ė = E e + [0; α(t) e2 + w(t)] with ‖α‖ = δ1 < admissible and ‖w‖ ≤ δ2, per axis (3 axes).
    mu, gamma = 1.0, 1.0
    rep = bound_report(mu, gamma, delta1=0.2, delta2=0.3, theta=0.5)
    assert rep.certified
    E = np.kron(error_matrix(mu, gamma), np.eye(3))

    def rhs(t, e):
        c, s = math.cos(3 * t), math.sin(3 * t)
        a = rep.delta1 * np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # orthogonal: ‖a‖ = δ1
        w = rep.delta2 * np.array([math.sin(t), math.cos(t), 0.0])
        de = E @ e
        de[3:] += a @ e[3:] + w
        return de

    sol = solve_ivp(rhs, (0.0, 60.0), np.array([5.0, -3.0, 2.0, 0.0, 1.0, 0.0]), max_step=0.01, rtol=1e-9)
    norms = np.linalg.norm(sol.y, axis=0)
    assert norms[sol.t > 40.0].max() <= rep.b


def test_alpha_norm_hand_cases() -> None:
    p = QuadrotorParams()
    # SPEC §1 Theorem 5.2: a 50 % k_r uncertainty gives ‖α‖ ≥ 7.6 1/s (Ω = 0: ‖α‖ = A k_r / I_x)
    assert alpha_norm(0.5, 0.5, 0.0, p) == pytest.approx(0.5 * 0.105 / 0.0069, rel=1e-12)
    # With Ω: I_x = I_y, so the roll/pitch block is -a I + b J and ‖α‖ = sqrt(a² + b²)
    a = 0.5 * p.k_r / p.I_x
    b = 0.5 * p.I_R * 40.0 / p.I_x
    assert alpha_norm(0.5, 0.5, 40.0, p) == pytest.approx(math.hypot(a, b), rel=1e-12)
    rep = bound_report(8.0, 20.0, amplitude=0.5, omega_max=0.0)
    assert rep.alpha_norm == pytest.approx(7.6087, rel=1e-4)
    assert not rep.certified and rep.b is None and rep.kappa is None
    assert rep.certified_amplitude == pytest.approx(rep.delta1_admissible / (p.k_r / p.I_x), rel=1e-12)


def test_certified_amplitude_is_the_threshold() -> None:
    rep = bound_report(8.0, 20.0, omega_max=50.0)
    below = bound_report(8.0, 20.0, amplitude=0.99 * rep.certified_amplitude, omega_max=50.0)
    above = bound_report(8.0, 20.0, amplitude=1.01 * rep.certified_amplitude, omega_max=50.0)
    assert below.certified and not above.certified
    # computed δ2 = ‖α‖ ν2d_max + ζ sqrt(3)
    assert below.delta2 == pytest.approx(below.alpha_norm * 1.0 + 0.5 * math.sqrt(3.0))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mu": 0.0}, r"--mu: must be > 0"),
        ({"gamma": -1.0}, r"--gamma: must be > 0"),
        ({"theta": 1.0}, r"--theta: must be in \(0, 1\)"),
        ({"amplitude": -0.1}, r"--amplitude: must be >= 0"),
        ({"omega_max": float("nan")}, r"--omega-max: must be >= 0 and finite"),
        ({"delta2": -1.0}, r"--delta2: must be >= 0"),
        ({"amplitude": 0.1, "delta1": 0.1}, r"--delta1: give either --amplitude or --delta1"),
        ({"Q": [[1.0, 2.0], [2.0, 1.0]]}, r"--Q: must be positive definite"),
        ({"Q": [[1.0, 0.0, 0.0]]}, r"--Q: must be a number, a 2x2 or a 6x6 matrix"),
        ({"Q": np.diag([1.0, 2, 3, 4, 5, 6])}, r"--Q: a 6x6 Q must be Q2 \(x\) I3"),
    ],
)
def test_bad_input_names_the_option(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        bound_report(**{"mu": 8.0, "gamma": 20.0, **kwargs})


def test_weight_matrix_forms() -> None:
    np.testing.assert_allclose(weight_matrix(2.0), 2.0 * np.eye(2))
    q2 = np.array([[2.0, 0.5], [0.5, 1.0]])
    np.testing.assert_allclose(weight_matrix(np.kron(q2, np.eye(3))), q2)
    rep = bound_report(8.0, 20.0, Q=2.0)
    # P is linear in Q
    np.testing.assert_allclose(rep.P, 2.0 * f8_closed_form(8.0, 20.0), rtol=1e-12)
    assert rep.delta1_admissible == pytest.approx(bound_report(8.0, 20.0).delta1_admissible, rel=1e-12)


def test_simulated_error_bound_on_synthetic_columns() -> None:
    # e1 = 0.01 sin t on roll, hover attitude, no rates: limsup over the last 10 s is 0.01 at most.
    t = np.linspace(0.0, 20.0, 20001)
    zeros = np.zeros_like(t)
    cols = {name: zeros for name in ("theta", "psi", "phi_ref", "theta_ref", "psi_ref", "p", "q", "r")}
    cols |= {name: zeros for name in ("X2_phi", "X2_theta", "X2_psi")}
    cols |= {
        "t": t,
        "phi": 0.01 * np.sin(t),
        "Omega": np.full_like(t, 30.0),
        "I_R_true": np.full_like(t, 3.36e-5),
    }
    cols["k_r_true"] = 0.105 * (1 + 0.5 * np.sin(2 * t))
    out = simulated_error_bound(cols)
    assert out["limsup_e"] == pytest.approx(0.01, rel=1e-6)
    assert out["alpha_norm_max"] == pytest.approx(0.5 * 0.105 / 0.0069, rel=1e-6)
    assert out["omega_abs_max"] == 30.0
    assert out["delta2_realised"] == 0.0

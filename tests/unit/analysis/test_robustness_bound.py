"""Theorem 5.2, corrected (docs/model.md, Robustness bound of Theorem 5.2), checked by what it claims.

Nothing here re-evaluates the theorem's formulas (5.57)-(5.58). Instead:

* ``P`` must solve the Lyapunov equation (5.55) of the error matrix ``E`` of the corrected (5.50), built here
  from the docs and solved independently by scipy, and match the closed form F8 (docs/model.md, Exact checks);
* the admissible ``δ1`` must make ``V = eᵀPe`` decrease for the worst perturbation of the class
  ``‖H(e)‖ ≤ δ1 ‖e‖`` (evaluated pointwise on a dense set of directions);
* ``κ`` must enclose every point where the worst-case ``V̇`` is not below ``−(1 − θ) λ_M ‖e‖²``, and ``b`` must be
  the radius of the smallest ball holding the level set of ``V`` that contains the ``κ``-ball (both found by
  sampling, not by eigenvalue formulas);
* simulated members of the class, including the worst case (perturbations aligned with ``Pe``), end inside
  the ball of radius ``b``;
* ``‖α‖`` is the largest spectral norm of α of the corrected (5.47) over the uncertainty box, found on a
  grid of the box.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from iicontrol.analysis.robustness import (
    alpha_norm,
    bound_report,
    lyapunov_matrix,
    simulated_error_bound,
    weight_matrix,
)
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.params import QuadrotorParams

ANGLES = np.linspace(0.0, 2.0 * math.pi, 4001)
UNIT = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)  # directions in the per-axis (e1, e2) plane


def error_matrix_of_5_50(mu: float, gamma: float) -> np.ndarray:
    """Per-axis ``E`` of the corrected (5.50): ``ė1 = e2``, ``ė2 = −γμ e1 − (γ + μ) e2``."""
    return np.array([[0.0, 1.0], [-gamma * mu, -(gamma + mu)]])


def f8_closed_form(mu: float, gamma: float) -> np.ndarray:
    """docs/model.md, Exact checks F8: P of the corrected (5.50) per axis for Q = I."""
    g1, g2 = gamma * mu, gamma + mu
    return np.array(
        [[(g1**2 + g1 + g2**2) / (2 * g1 * g2), 1 / (2 * g1)], [1 / (2 * g1), (g1 + 1) / (2 * g1 * g2)]]
    )


Q_CASES = [np.eye(2), np.array([[2.0, 0.5], [0.5, 1.0]])]


@pytest.mark.parametrize("Q", Q_CASES, ids=["identity", "coupled"])
@pytest.mark.parametrize(("mu", "gamma"), [(8.0, 20.0), (1.0, 1.0), (3.0, 50.0), (12.5, 4.0)])
def test_lyapunov_matrix_solves_5_55(mu: float, gamma: float, Q: np.ndarray) -> None:
    P = lyapunov_matrix(mu, gamma, Q)
    E = error_matrix_of_5_50(mu, gamma)
    np.testing.assert_allclose(P, scipy.linalg.solve_continuous_lyapunov(E.T, -Q), rtol=1e-10)
    np.testing.assert_allclose(P, P.T, rtol=0, atol=0)
    assert np.linalg.eigvalsh(P).min() > 0
    if np.array_equal(Q, np.eye(2)):
        np.testing.assert_allclose(P, f8_closed_form(mu, gamma), rtol=1e-12)


def test_default_gains_give_the_documented_numbers() -> None:
    """docs/model.md (Robustness bound, F8): γ = 20, μ = 8, Q = I: λmax 2.9625, λmin 0.017965, δ1 < 0.169."""
    rep = bound_report(8.0, 20.0)
    assert rep.gamma1 == 160.0 and rep.gamma2 == 28.0  # γ1 = γμ, γ2 = γ + μ (corrected (5.50))
    assert rep.lambda_max_P == pytest.approx(2.9625, rel=1e-4)
    assert rep.lambda_min_P == pytest.approx(0.017965, rel=1e-4)
    assert 0.168 < rep.delta1_admissible < 0.169


def test_hand_solved_lyapunov_matrix_for_unit_gains() -> None:
    # μ = γ = 1: E = [[0, 1], [−1, −2]]; PE + EᵀP = −I by hand gives P = [[3/2, 1/2], [1/2, 1/2]],
    # eigenvalues 1 ± 1/√2
    rep = bound_report(1.0, 1.0)
    np.testing.assert_allclose(rep.P, [[1.5, 0.5], [0.5, 0.5]], rtol=1e-12)
    assert rep.lambda_max_P == pytest.approx(1 + 1 / math.sqrt(2), rel=1e-12)
    assert rep.lambda_min_P == pytest.approx(1 - 1 / math.sqrt(2), rel=1e-12)


def _worst_vdot(P: np.ndarray, Q: np.ndarray, e: np.ndarray, delta1: float, delta2: float) -> np.ndarray:
    """max of V̇ = eᵀ(PE + EᵀP)e + 2eᵀP(H(e) + β) over ‖H(e)‖ ≤ δ1‖e‖, ‖β‖ ≤ δ2 (Cauchy-Schwarz, attained)."""
    pe = np.linalg.norm(e @ P, axis=1)
    return -np.einsum("ni,ij,nj->n", e, Q, e) + 2.0 * delta1 * np.linalg.norm(e, axis=1) * pe + 2.0 * delta2 * pe


@pytest.mark.parametrize("Q", Q_CASES, ids=["identity", "coupled"])
@pytest.mark.parametrize(("mu", "gamma"), [(8.0, 20.0), (1.0, 1.0)])
def test_admissible_delta1_makes_v_decrease_for_the_worst_perturbation(mu, gamma, Q) -> None:
    rep = bound_report(mu, gamma, Q=Q)
    P = np.array(rep.P)
    assert np.all(_worst_vdot(P, Q, UNIT, 0.999 * rep.delta1_admissible, 0.0) < 0)


CASES = [  # (mu, gamma, Q, delta1 as a fraction of the admissible one, delta2, theta)
    (1.0, 1.0, np.eye(2), 0.7, 0.3, 0.5),
    (8.0, 20.0, np.eye(2), 0.5, 0.87, 0.5),
    (1.0, 1.0, np.array([[2.0, 0.5], [0.5, 1.0]]), 0.3, 1.0, 0.8),
]


@pytest.mark.parametrize(("mu", "gamma", "Q", "frac", "delta2", "theta"), CASES)
def test_kappa_encloses_where_v_may_not_decrease_fast_enough(mu, gamma, Q, frac, delta2, theta) -> None:
    adm = bound_report(mu, gamma, Q=Q).delta1_admissible
    rep = bound_report(mu, gamma, Q=Q, delta1=frac * adm, delta2=delta2, theta=theta)
    assert rep.certified
    P = np.array(rep.P)
    radii = rep.kappa * np.geomspace(1e-3, 10.0, 200)
    e = (radii[:, None, None] * UNIT[None, :, :]).reshape(-1, 2)
    r = np.linalg.norm(e, axis=1)
    slow = _worst_vdot(P, Q, e, rep.delta1, delta2) > -(1 - theta) * rep.lambda_M * r**2
    assert slow.any()  # the check is not vacuous: near the origin V may grow
    assert r[slow].max() <= rep.kappa * (1 + 1e-12)


@pytest.mark.parametrize(("mu", "gamma", "Q", "frac", "delta2", "theta"), CASES)
def test_b_is_the_radius_of_the_level_set_around_the_kappa_ball(mu, gamma, Q, frac, delta2, theta) -> None:
    adm = bound_report(mu, gamma, Q=Q).delta1_admissible
    rep = bound_report(mu, gamma, Q=Q, delta1=frac * adm, delta2=delta2, theta=theta)
    P = np.array(rep.P)
    ring = rep.kappa * UNIT
    level = np.einsum("ni,ij,nj->n", ring, P, ring).max()  # smallest level set of V holding the κ-ball
    boundary = np.sqrt(level) * UNIT @ np.linalg.inv(scipy.linalg.sqrtm(P)).real  # {eᵀPe = level}
    np.testing.assert_allclose(np.einsum("ni,ij,nj->n", boundary, P, boundary), level, rtol=1e-9)
    assert np.linalg.norm(boundary, axis=1).max() == pytest.approx(rep.b, rel=1e-6)


def _settled_norm(rhs, e0: np.ndarray, t_end: float, t_settled: float) -> float:
    sol = solve_ivp(rhs, (0.0, t_end), e0, max_step=0.05, rtol=1e-9, atol=1e-12)
    assert sol.success
    return float(np.linalg.norm(sol.y, axis=0)[sol.t > t_settled].max())


@pytest.mark.parametrize(("mu", "gamma", "Q", "frac", "delta2", "theta"), CASES)
def test_worst_case_member_of_the_class_ends_inside_b(mu, gamma, Q, frac, delta2, theta) -> None:
    """ė = E e + (δ1‖e‖ + δ2) Pe/‖Pe‖: both perturbations at their bounds, aligned to raise V fastest."""
    adm = bound_report(mu, gamma, Q=Q).delta1_admissible
    rep = bound_report(mu, gamma, Q=Q, delta1=frac * adm, delta2=delta2, theta=theta)
    P, E = np.array(rep.P), error_matrix_of_5_50(mu, gamma)

    def rhs(t, e):
        pe = P @ e
        return E @ e + (rep.delta1 * np.linalg.norm(e) + delta2) * pe / np.linalg.norm(pe)

    settled = _settled_norm(rhs, np.array([5.0, -3.0]), 40.0, 30.0)
    assert settled <= rep.b
    assert settled > 0.0


def test_structured_perturbation_of_three_axes_ends_inside_b() -> None:
    # ė = E e + [0; α(t) e2 + w(t)] with orthogonal α (‖α‖ = δ1 < admissible) and ‖w‖ = δ2, three axes
    mu, gamma = 1.0, 1.0
    rep = bound_report(mu, gamma, delta1=0.2, delta2=0.3, theta=0.5)
    assert rep.certified
    E = np.kron(error_matrix_of_5_50(mu, gamma), np.eye(3))

    def rhs(t, e):
        c, s = math.cos(3 * t), math.sin(3 * t)
        a = rep.delta1 * np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        w = rep.delta2 * np.array([math.sin(t), math.cos(t), 0.0])
        de = E @ e
        de[3:] += a @ e[3:] + w
        return de

    assert _settled_norm(rhs, np.array([5.0, -3.0, 2.0, 0.0, 1.0, 0.0]), 60.0, 40.0) <= rep.b


def _alpha_of_5_47(dk_r: float, dI_R: float, omega: float, p: QuadrotorParams) -> np.ndarray:
    """α = ΔI_RR + ΔK_RR of the corrected (5.47) (docs/model.md, Robustness bound of Theorem 5.2), 1/s."""
    dI_RR = np.array([[0.0, -dI_R * omega / p.I_x, 0.0], [dI_R * omega / p.I_y, 0.0, 0.0], [0.0, 0.0, 0.0]])
    dK_RR = -dk_r * np.diag([1 / p.I_x, 1 / p.I_y, 1 / p.I_z])
    return dI_RR + dK_RR


@pytest.mark.parametrize(("a_kr", "a_ir", "omega_max"), [(0.5, 0.5, 0.0), (0.5, 0.5, 40.0), (0.1, 2.0, 400.0)])
def test_alpha_norm_is_the_largest_norm_over_the_box(a_kr: float, a_ir: float, omega_max: float) -> None:
    p = QuadrotorParams()
    grid = [
        np.linalg.norm(_alpha_of_5_47(dk, di, om, p), 2)
        for dk in np.linspace(-a_kr * p.k_r, a_kr * p.k_r, 21)
        for di in np.linspace(-a_ir * p.I_R, a_ir * p.I_R, 21)
        for om in np.linspace(-omega_max, omega_max, 5)
    ]
    assert alpha_norm(a_kr, a_ir, omega_max, p) == pytest.approx(max(grid), rel=1e-12)
    if omega_max == 0.0:  # diagonal α: the largest |Δk_r|/I (docs/model.md: ‖α‖ ≥ 7.6 1/s for 50 % k_r)
        assert alpha_norm(a_kr, a_ir, 0.0, p) == pytest.approx(a_kr * p.k_r / min(p.I_x, p.I_y, p.I_z), rel=1e-12)
        assert alpha_norm(0.5, 0.5, 0.0, p) > 7.6


def test_a_large_uncertainty_is_not_certified() -> None:
    p = QuadrotorParams()
    rep = bound_report(8.0, 20.0, amplitude=0.5, omega_max=0.0)
    assert rep.alpha_norm == pytest.approx(alpha_norm(0.5, 0.5, 0.0, p), rel=1e-12)
    assert not rep.certified and rep.b is None and rep.kappa is None


def test_certified_amplitude_is_the_threshold() -> None:
    rep = bound_report(8.0, 20.0, omega_max=50.0)
    below = bound_report(8.0, 20.0, amplitude=0.99 * rep.certified_amplitude, omega_max=50.0)
    above = bound_report(8.0, 20.0, amplitude=1.01 * rep.certified_amplitude, omega_max=50.0)
    assert below.certified and not above.certified
    # computed δ2 = ‖α‖ ν2d_max + ζ sqrt(3): the defaults ν2d_max = 1 rad/s, ζ = 0.5 rad/s² per axis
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
    # (5.55) is linear in Q, and δ1_adm = λmin(Q)/(2 λmax(P)) is invariant under scaling Q
    np.testing.assert_allclose(rep.P, 2.0 * f8_closed_form(8.0, 20.0), rtol=1e-12)
    assert rep.delta1_admissible == pytest.approx(bound_report(8.0, 20.0).delta1_admissible, rel=1e-12)


def test_simulated_error_bound_on_synthetic_columns() -> None:
    # e1 = 0.01 sin t on roll, hover attitude, no rates: limsup over the last 10 s is 0.01;
    # k_r(t) = k_r (1 + 0.5 sin 2t) with I_R constant gives max ‖α(t)‖ = 0.5 k_r / I_x
    t = np.linspace(0.0, 20.0, 20001)
    zeros = np.zeros_like(t)
    cols = {name: zeros for name in ("theta", "psi", "phi_ref", "theta_ref", "psi_ref", "p", "q", "r")}
    cols |= {name: zeros for name in ("X2_phi", "X2_theta", "X2_psi")}
    p = QuadrotorParams()
    cols |= {
        "t": t,
        "phi": 0.01 * np.sin(t),
        "Omega": np.full_like(t, 30.0),
        "I_R_true": np.full_like(t, p.I_R),
    }
    cols["k_r_true"] = p.k_r * (1 + 0.5 * np.sin(2 * t))
    out = simulated_error_bound(cols)
    assert out["limsup_e"] == pytest.approx(0.01, rel=1e-6)
    assert out["alpha_norm_max"] == pytest.approx(0.5 * p.k_r / p.I_x, rel=1e-6)
    assert out["omega_abs_max"] == 30.0
    assert out["delta2_realised"] == 0.0

"""Theorem 5.2, corrected: ultimate bound of the I&I attitude error under uncertainty (thesis §5.3.1).

With true parameters ``k̄_r = k_r + Δk_r`` and ``Ī_R = I_R + ΔI_R`` the rotational
dynamics (5.45) (``I`` read as ``I_M``; ``d(t)`` an angular acceleration, docs/errata.md)
give, under the I&I law (5.18), the error system (5.50)-(5.51) as corrected (docs/model.md,
Robustness bound of Theorem 5.2)::

    ė1 = e2
    ė2 = −γ1 e1 − γ2 e2 + α e2 + (α ν2d + d(t)),        γ1 = γμ,  γ2 = γ + μ     (5.50, docs/errata.md)
    α  = ΔI_RR + ΔK_RR,
    ΔI_RR = [[0, −ΔI_R Ω/I_x, 0], [+ΔI_R Ω/I_y, 0, 0], [0, 0, 0]],  ΔK_RR = −Δk_r I_M⁻¹     (5.47, docs/errata.md)

so that ``e = (e1, e2)`` obeys ``ė = E e + H(e) + β`` with ``E = [[0, I], [−γ1 I, −γ2 I]]``,
``H(e) = [0; α e2]`` and ``β = [0; α ν2d + d]`` (5.51, corrected). With ``V = eᵀPe``,
``PE + EᵀP = −Q`` (5.55), ``‖H(e)‖ ≤ δ1 ‖e‖`` (5.52) and ``‖α ν2d + d‖₂ ≤ δ2`` (5.53 with
the 2-norm), the corrected conclusion ((5.58) and Theorem 5.2, docs/errata.md) is::

    λ_M = λmin(Q) − 2 λmax(P) δ1 > 0      ⇔  δ1 < λmin(Q) / (2 λmax(P))     (admissible δ1)
    κ   = 2 λmax(P) δ2 / (θ λ_M),          0 < θ < 1                          (5.57)
    b   = κ sqrt(λmax(P)/λmin(P)) = 2 λmax(P)^{3/2} δ2 / (θ λ_M λmin(P)^{1/2})  (5.58, corrected)

The thesis prints ``b = λmax(P)^{3/2} δ2/(θ λ_M) sqrt(2/λmin(Q))`` (α1 built on Q instead
of P); :attr:`BoundReport.b_thesis` keeps that value for comparison only. Since
``‖α e2‖ ≤ ‖α‖ ‖e‖``, an uncertainty box implies ``δ1 = max ‖α‖`` over the box; the
theorem also needs ``Ω`` bounded (α contains Ω), hence ``omega_max``.

:func:`bound_report` evaluates all of it; :func:`simulated_error_bound` measures the
matching quantities (``limsup ‖e‖``, the realised ``max ‖α(t)‖`` and
``max ‖α ν2d + d‖``) from a simulated run of the Euler-coordinate I&I loop (docs/model.md, Euler-coordinate I&I law),
whose errors are ``e1 = η2 − η2d`` and ``e2 = η̇2 − X2`` (equal to (5.50)'s to first
order about hover, where ``J2 ≈ I``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..quadrotor.params import QuadrotorParams

#: Default bound on |Ω|, rad/s: about 1.5 × the largest |Ω| of the nominal helix runs (35 rad/s).
DEFAULT_OMEGA_MAX = 50.0
#: Default bound on ‖ν2d‖, rad/s: the nominal helix runs peak at 0.94 rad/s (start-up transient).
DEFAULT_NU2D_MAX = 1.0
#: Default per-axis disturbance bound ζ, rad/s² (docs/model.md, Uncertainty and disturbances).
DEFAULT_DISTURBANCE_BOUND = 0.5


@dataclass(frozen=True)
class BoundReport:
    """Everything Theorem 5.2 (corrected) says for one set of gains and one uncertainty.

    Attributes:
        mu: μ of (5.13), 1/s.
        gamma: γ of (5.16), 1/s.
        gamma1: ``γ1 = γμ`` (corrected (5.50)), 1/s².
        gamma2: ``γ2 = γ + μ``, 1/s.
        Q: Per-axis weight ``Q`` (2, 2) of (5.55) (the 6 × 6 matrix is ``Q ⊗ I3``).
        P: Per-axis solution ``P`` (2, 2) of ``PE + EᵀP = −Q`` (closed form for Q = I in :func:`lyapunov_matrix`).
        lambda_min_P: ``λmin(P)``.
        lambda_max_P: ``λmax(P)``.
        lambda_min_Q: ``λmin(Q)``.
        delta1_admissible: ``λmin(Q)/(2 λmax(P))``: the theorem needs δ1 strictly below it, 1/s.
        theta: θ of (5.57), in (0, 1).
        amplitude: Relative amplitude A of the ``k_r`` and ``I_R`` variations, or None.
        omega_max: Bound on |Ω| used for α, rad/s.
        alpha_norm: ``max ‖α‖₂`` over the uncertainty box (None without an amplitude), 1/s.
        alpha_norm_per_amplitude: ``max ‖α‖₂`` for A = 1 (α is linear in A), 1/s.
        certified_amplitude: Largest A the theorem can certify, ``δ1_adm / ‖α(A=1)‖``.
        delta1: δ1 used (``alpha_norm``, or the given value, or 0), 1/s.
        delta2: δ2 used, rad/s² (given, or ``‖α‖ ν2d_max + ζ sqrt(3)``).
        delta2_source: ``"given"`` or ``"computed"``.
        nu2d_max: Bound on ‖ν2d‖ used for a computed δ2, rad/s.
        disturbance_bound: Per-axis bound ζ on d(t) used for a computed δ2, rad/s².
        lambda_M: ``λmin(Q) − 2 λmax(P) δ1``.
        certified: Whether the hypotheses hold (``δ1 < δ1_adm``).
        kappa: κ of (5.57), or None when not certified.
        b: Corrected ultimate bound (5.58), or None when not certified.
        b_thesis: The bound as printed in the thesis (wrong; for comparison), or None.

    """

    mu: float
    gamma: float
    gamma1: float
    gamma2: float
    Q: list[list[float]]
    P: list[list[float]]
    lambda_min_P: float
    lambda_max_P: float
    lambda_min_Q: float
    delta1_admissible: float
    theta: float
    amplitude: float | None
    omega_max: float
    alpha_norm: float | None
    alpha_norm_per_amplitude: float
    certified_amplitude: float
    delta1: float
    delta2: float
    delta2_source: str
    nu2d_max: float
    disturbance_bound: float
    lambda_M: float
    certified: bool
    kappa: float | None
    b: float | None
    b_thesis: float | None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-serialisable content."""
        return asdict(self)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{name}: must be > 0 and finite (got {value!r})")
    return value


def _nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ConfigError(f"{name}: must be >= 0 and finite (got {value!r})")
    return value


def error_matrix(mu: float, gamma: float) -> np.ndarray:
    """Per-axis matrix ``E = [[0, 1], [−γμ, −(γ+μ)]]`` of the corrected (5.50)-(5.51)."""
    return np.array([[0.0, 1.0], [-gamma * mu, -(gamma + mu)]])


def weight_matrix(Q: float | Sequence[Sequence[float]] | np.ndarray | None) -> np.ndarray:
    """Per-axis weight of (5.55) from a scalar (``q I``), a 2 × 2 or a 6 × 6 matrix.

    A 6 × 6 ``Q`` (ordering ``(e1, e2)`` with three axes each) must be ``Q2 ⊗ I3``: the
    same weight on every axis, so that the bound is one per-axis computation.

    Raises:
        ConfigError: If Q is not symmetric positive definite or has another shape.

    """
    if Q is None:
        return np.eye(2)
    arr = np.asarray(Q, dtype=float)
    if arr.ndim == 0:
        _positive("--Q", float(arr))
        return float(arr) * np.eye(2)
    if arr.shape == (6, 6):
        per_axis = arr[::3, ::3]
        if not np.allclose(arr, np.kron(per_axis, np.eye(3)), rtol=0, atol=1e-12 * max(1.0, abs(arr).max())):
            raise ConfigError("--Q: a 6x6 Q must be Q2 (x) I3 (the same 2x2 weight on every axis)")
        arr = per_axis
    if arr.shape != (2, 2):
        raise ConfigError(f"--Q: must be a number, a 2x2 or a 6x6 matrix (got shape {arr.shape})")
    if not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T, rtol=0, atol=1e-12):
        raise ConfigError("--Q: must be a finite symmetric matrix")
    if np.linalg.eigvalsh(arr).min() <= 0:
        raise ConfigError("--Q: must be positive definite (all eigenvalues > 0)")
    return arr


def lyapunov_matrix(mu: float, gamma: float, Q: np.ndarray | None = None) -> np.ndarray:
    """Per-axis ``P`` solving ``PE + EᵀP = −Q`` (5.55), by a direct linear solve.

    For ``Q = I`` this equals the closed form:
    ``P = [[(γ1² + γ1 + γ2²)/(2γ1γ2), 1/(2γ1)], [1/(2γ1), (γ1 + 1)/(2γ1γ2)]]``.
    """
    E = error_matrix(mu, gamma)
    Qm = np.eye(2) if Q is None else np.asarray(Q, dtype=float)
    n = E.shape[0]
    # vec(PE + EᵀP) = (Eᵀ ⊗ I + I ⊗ Eᵀ) vec(P)
    K = np.kron(E.T, np.eye(n)) + np.kron(np.eye(n), E.T)
    P = np.linalg.solve(K, -Qm.reshape(-1)).reshape(n, n)
    return 0.5 * (P + P.T)


def alpha_matrix(dk_r: float, dI_R_omega: float, params: QuadrotorParams) -> np.ndarray:
    """α of (5.48) with the corrected ΔI_RR of (5.47): ``ΔI_RR + ΔK_RR``, 1/s.

    Args:
        dk_r: Δk_r, N m s/rad.
        dI_R_omega: ``ΔI_R · Ω``, kg m²/s.
        params: Nominal plant parameters (inertias), SI.

    """
    ix, iy, iz = params.I_x, params.I_y, params.I_z
    return np.array(
        [
            [-dk_r / ix, -dI_R_omega / ix, 0.0],
            [dI_R_omega / iy, -dk_r / iy, 0.0],
            [0.0, 0.0, -dk_r / iz],
        ]
    )


def alpha_norm(
    amplitude_kr: float, amplitude_ir: float, omega_max: float, params: QuadrotorParams | None = None
) -> float:
    """``max ‖α‖₂`` over ``|Δk_r| ≤ A_kr k_r``, ``|ΔI_R| ≤ A_IR I_R``, ``|Ω| ≤ Ω_max``, 1/s.

    α is affine in ``(Δk_r, ΔI_R Ω)`` and the spectral norm is convex, so the maximum
    over the box is attained at one of its four vertices.
    """
    p = params or QuadrotorParams()
    dk = amplitude_kr * p.k_r
    dg = amplitude_ir * p.I_R * omega_max
    return max(
        float(np.linalg.norm(alpha_matrix(sk * dk, sg * dg, p), 2))
        for sk, sg in itertools.product((-1, 1), repeat=2)
    )


def ultimate_bound(
    lambda_min_P: float, lambda_max_P: float, lambda_min_Q: float, delta1: float, delta2: float, theta: float
) -> tuple[float, float, float] | None:
    """``(λ_M, κ, b)`` of (5.56)-(5.58), corrected; None when ``λ_M ≤ 0`` (not certified)."""
    lam_M = lambda_min_Q - 2.0 * lambda_max_P * delta1
    if lam_M <= 0:
        return None
    kappa = 2.0 * lambda_max_P * delta2 / (theta * lam_M)
    return lam_M, kappa, kappa * math.sqrt(lambda_max_P / lambda_min_P)


def bound_report(
    mu: float = 8.0,
    gamma: float = 20.0,
    *,
    Q: float | Sequence[Sequence[float]] | np.ndarray | None = None,
    amplitude: float | None = None,
    amplitude_ir: float | None = None,
    omega_max: float = DEFAULT_OMEGA_MAX,
    delta1: float | None = None,
    delta2: float | None = None,
    theta: float = 0.5,
    nu2d_max: float = DEFAULT_NU2D_MAX,
    disturbance_bound: float = DEFAULT_DISTURBANCE_BOUND,
    params: QuadrotorParams | None = None,
) -> BoundReport:
    """Evaluate Theorem 5.2 (corrected, docs/errata.md) for I&I gains and an uncertainty level.

    Args:
        mu: μ > 0 (per axis, the same on every axis), 1/s.
        gamma: γ > 0, 1/s.
        Q: Weight of (5.55): a number, 2 × 2 or 6 × 6 matrix (default I).
        amplitude: Relative amplitude A of ``k_r(t)`` (and of ``I_R(t)`` unless ``amplitude_ir``);
            gives ``δ1 = max ‖α‖``.
        amplitude_ir: Relative amplitude of ``I_R(t)`` when it differs from ``amplitude``.
        omega_max: Bound on |Ω| in α, rad/s.
        delta1: δ1 to use when no amplitude is given (default 0: disturbance only), 1/s.
        delta2: δ2 of (5.53) (2-norm); default ``‖α‖ ν2d_max + ζ sqrt(3)``, rad/s².
        theta: θ in (0, 1) of (5.57).
        nu2d_max: Bound on ‖ν2d‖ for a computed δ2, rad/s.
        disturbance_bound: Per-axis disturbance bound ζ for a computed δ2, rad/s².
        params: Nominal plant parameters (default Table 4.1).

    Raises:
        ConfigError: On a value outside its range (naming the option).

    """
    mu = _positive("--mu", mu)
    gamma = _positive("--gamma", gamma)
    theta = float(theta)
    if not (0.0 < theta < 1.0):
        raise ConfigError(f"--theta: must be in (0, 1) (got {theta!r})")
    omega_max = _nonnegative("--omega-max", omega_max)
    nu2d_max = _nonnegative("--nu2d-max", nu2d_max)
    disturbance_bound = _nonnegative("--disturbance-bound", disturbance_bound)
    if amplitude is not None:
        amplitude = _nonnegative("--amplitude", amplitude)
        if delta1 is not None:
            raise ConfigError("--delta1: give either --amplitude or --delta1, not both")
    if amplitude_ir is not None:
        amplitude_ir = _nonnegative("--amplitude-ir", amplitude_ir)
    if delta1 is not None:
        delta1 = _nonnegative("--delta1", delta1)
    if delta2 is not None:
        delta2 = _nonnegative("--delta2", delta2)
    p = params or QuadrotorParams()
    Qm = weight_matrix(Q)
    P = lyapunov_matrix(mu, gamma, Qm)
    eig_P = np.linalg.eigvalsh(P)
    lam_min_P, lam_max_P = float(eig_P[0]), float(eig_P[-1])
    lam_min_Q = float(np.linalg.eigvalsh(Qm)[0])
    d1_adm = lam_min_Q / (2.0 * lam_max_P)
    ratio_ir = (
        1.0 if amplitude_ir is None or amplitude is None or amplitude == 0 else amplitude_ir / amplitude
    )
    per_amp = alpha_norm(1.0, ratio_ir, omega_max, p)
    a_norm = None
    if amplitude is not None:
        a_norm = alpha_norm(amplitude, amplitude if amplitude_ir is None else amplitude_ir, omega_max, p)
        d1 = a_norm
    else:
        d1 = 0.0 if delta1 is None else delta1
    if delta2 is None:
        d2 = d1 * nu2d_max + disturbance_bound * math.sqrt(3.0)
        source = "computed"
    else:
        d2, source = delta2, "given"
    res = ultimate_bound(lam_min_P, lam_max_P, lam_min_Q, d1, d2, theta)
    lam_M = lam_min_Q - 2.0 * lam_max_P * d1
    kappa = b = b_thesis = None
    if res is not None:
        lam_M, kappa, b = res
        b_thesis = lam_max_P**1.5 * d2 / (theta * lam_M) * math.sqrt(2.0 / lam_min_Q)
    return BoundReport(
        mu=mu, gamma=gamma, gamma1=gamma * mu, gamma2=gamma + mu, Q=Qm.tolist(), P=P.tolist(),
        lambda_min_P=lam_min_P, lambda_max_P=lam_max_P, lambda_min_Q=lam_min_Q, delta1_admissible=d1_adm,
        theta=theta, amplitude=amplitude, omega_max=omega_max, alpha_norm=a_norm,
        alpha_norm_per_amplitude=per_amp, certified_amplitude=d1_adm / per_amp if per_amp > 0 else math.inf,
        delta1=d1, delta2=d2, delta2_source=source, nu2d_max=nu2d_max, disturbance_bound=disturbance_bound,
        lambda_M=lam_M, certified=res is not None, kappa=kappa, b=b, b_thesis=b_thesis,
    )  # fmt: skip


def _j2_inverse_apply(phi: np.ndarray, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``J2(η2)⁻¹ v`` row-wise (corrected J2 of (4.5)); v shape (n, 3)."""
    sp, cp, ct, st = np.sin(phi), np.cos(phi), np.cos(theta), np.sin(theta)
    # J2⁻¹ = [[1, 0, −sθ], [0, cφ, sφ cθ], [0, −sφ, cφ cθ]]
    return np.stack(
        [v[:, 0] - st * v[:, 2], cp * v[:, 1] + sp * ct * v[:, 2], -sp * v[:, 1] + cp * ct * v[:, 2]], axis=1
    )


def _j2_apply(phi: np.ndarray, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``J2(η2) v`` row-wise (corrected (4.5)); v shape (n, 3)."""
    sp, cp, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    return np.stack(
        [v[:, 0] + sp * tt * v[:, 1] + cp * tt * v[:, 2], cp * v[:, 1] - sp * v[:, 2],
         sp / ct * v[:, 1] + cp / ct * v[:, 2]], axis=1,
    )  # fmt: skip


def simulated_error_bound(
    columns: Mapping[str, np.ndarray], nominal: QuadrotorParams | None = None, *, t_from: float | None = None
) -> dict[str, float]:
    """Quantities of Theorem 5.2 measured on one simulated run (time-series columns).

    Args:
        columns: Result columns (``t``, Euler angles and references, body rates, ``X2_*``,
            ``Omega``, optional ``k_r_true``, ``I_R_true``, ``d_p``...).
        nominal: The controller's nominal parameters (default Table 4.1).
        t_from: Start of the "limsup" window, s (default: the last 10 s).

    Returns:
        ``limsup_e`` (max ‖e‖₂ over the window, e = (η2 − η2d, η̇2 − X2)), ``max_e``
        (whole run), ``alpha_norm_max`` (realised max ‖α(t)‖₂), ``delta2_realised``
        (max ‖α ν2d + d‖₂ with ν2d = J2⁻¹ X2), ``omega_abs_max`` (max |Ω|) and
        ``nu2d_max`` (max ‖ν2d‖₂).

    """
    p = nominal or QuadrotorParams()
    t = np.asarray(columns["t"], dtype=float)
    if t.size == 0:
        raise ConfigError("simulated_error_bound: the run has no time series (keep_timeseries = false?)")
    eta = np.stack([np.asarray(columns[c], float) for c in ("phi", "theta", "psi")], axis=1)
    eta_d = np.stack([np.asarray(columns[f"{c}_ref"], float) for c in ("phi", "theta", "psi")], axis=1)
    nu = np.stack([np.asarray(columns[c], float) for c in ("p", "q", "r")], axis=1)
    X2 = np.stack([np.asarray(columns[f"X2_{c}"], float) for c in ("phi", "theta", "psi")], axis=1)
    e1 = eta - eta_d
    e2 = _j2_apply(eta[:, 0], eta[:, 1], nu) - X2
    e_norm = np.sqrt((e1**2).sum(axis=1) + (e2**2).sum(axis=1))
    start = t[-1] - 10.0 if t_from is None else t_from
    window = t >= start - 1e-9
    n = t.size
    dk = np.asarray(columns.get("k_r_true", np.full(n, p.k_r)), float) - p.k_r
    dI = np.asarray(columns.get("I_R_true", np.full(n, p.I_R)), float) - p.I_R
    omega = np.asarray(columns.get("Omega", np.zeros(n)), float)
    nu2d = _j2_inverse_apply(eta[:, 0], eta[:, 1], X2)
    d = np.stack([np.asarray(columns.get(c, np.zeros(n)), float) for c in ("d_p", "d_q", "d_r")], axis=1)
    g = dI * omega
    a_nu = np.stack(
        [-dk / p.I_x * nu2d[:, 0] - g / p.I_x * nu2d[:, 1], g / p.I_y * nu2d[:, 0] - dk / p.I_y * nu2d[:, 1],
         -dk / p.I_z * nu2d[:, 2]], axis=1,
    )  # fmt: skip
    alpha_t = np.zeros((n, 3, 3))
    alpha_t[:, 0, 0], alpha_t[:, 0, 1] = -dk / p.I_x, -g / p.I_x
    alpha_t[:, 1, 0], alpha_t[:, 1, 1] = g / p.I_y, -dk / p.I_y
    alpha_t[:, 2, 2] = -dk / p.I_z
    alpha_norms = np.linalg.norm(alpha_t, ord=2, axis=(1, 2))
    return {
        "limsup_e": float(e_norm[window].max()),
        "max_e": float(e_norm.max()),
        "alpha_norm_max": float(alpha_norms.max()),
        "delta2_realised": float(np.sqrt(((a_nu + d) ** 2).sum(axis=1)).max()),
        "omega_abs_max": float(np.abs(omega).max()),
        "nu2d_max": float(np.sqrt((nu2d**2).sum(axis=1)).max()),
    }

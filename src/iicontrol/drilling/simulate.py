"""Run one drilling variant: config → compiled closed loop → :class:`~iicontrol.sim.result.Result`.

Columns (SI; ``s`` is the drilled distance in m):

* ``s, H, H_ref, Psi, Psi_ref, F_pad, H_err`` (H_err = H − H_ref), ``H_b, H_d``
  (H(s − b), H(s − d)), true ``K_anis, WOB, C_f``;
* ``ii-adaptive``: estimates ``theta1_hat … theta4_hat`` = θ̂ + β (the estimate
  of θ, docs/model.md, Drilling I&I adaptive law) and true ``theta1 … theta4``
  of (8.3)-(8.4);
* ``l1-adaptive``: ``theta0_hat, theta1_hat, theta2_hat, sigma_hat, omega_hat,
  x_hat`` and true ``theta0, theta1, theta2, sigma, omega`` of (8.20)
  (docs/model.md, Drilling L1 adaptive law).

Metrics (docs/model.md, Drilling metrics): ``status``, ``diverged_at`` (m),
``diverged_reason``, ``H_err_max_150_200`` (max |H − H_ref| over
s ∈ [150, 200] m; absent when the run does not reach the window),
``effort_F_pad`` (∫F_pad² ds, trapezoid over every step, N² m), ``F_pad_max``
(N), ``l1_condition`` (L1 runs, (8.29), docs/model.md, Drilling condition),
``estimates_final`` / ``true_final``; also ``H_err_max``, ``H_err_rms``,
``tv_F_pad`` (Σ|ΔF_pad|, smoothness) and ``s_end``. All are accumulated at
every step inside the kernel, independent of ``save_every``.

Divergence (:class:`~iicontrol.sim.status.ExitStatus`, docs/model.md, Exit
status): a C_f singularity met by a time-varying parameter (|C_f| >
``plant.cf_singular_threshold`` = 1e3, or a sign change of C_f's denominator
between two steps), a non-finite state, or |H − H_ref| > ``sim.divergence_error``
(1 m); the data up to that step are kept.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..sim.history import delay_steps, make_history
from ..sim.result import Result
from ..sim.status import ExitStatus
from ..sim.tableau import get_tableau
from . import kernel as kn
from .adaptive_ii import REFERENCE_LAWS
from .config import DrillingConfig, IIInner, KnownInner, L1Inner, OpenLoopInner, steps_of
from .model import CF_FORMULAS, input_gain, l1_parameters, singular_K_anis
from .quantities import column_quantities, metric_quantities, window_metric
from .signals import constant_signal, gauss_signal, piecewise_psi

II_ESTIMATES = ("theta1", "theta2", "theta3", "theta4")
L1_ESTIMATES = ("theta0", "theta1", "theta2", "sigma", "omega")


def _signal(cfg: DrillingConfig, name: str, length: float):
    proc = getattr(cfg.uncertainty, name)
    if proc.kind == "constant":
        value = proc.value if proc.value is not None else getattr(cfg.plant, name)
        return constant_signal(value)
    g = cfg.process(name)
    return gauss_signal(cfg.sim.seed, name, length=length, **g)


def build_kernel_inputs(cfg: DrillingConfig) -> tuple[kn.KernelParams, np.ndarray]:
    """Compiled parameters and initial joint state of a validated config."""
    pl = cfg.plant
    prm = pl.params()
    inner = cfg.inner
    G = input_gain(prm)
    length = cfg.sim.duration + 10.0
    kan = _signal(cfg, "K_anis", length)
    wob = _signal(cfg, "WOB", length)
    ref = cfg.reference
    psi = piecewise_psi(ref.psi_breakpoints, ref.psi_values, ref.offset)
    x0 = np.zeros(kn.N_STATE)
    x0[0] = cfg.initial.H
    fields: dict[str, Any] = {  # neutral values for the fields a controller does not use
        "controller": kn.CONTROLLERS.index(inner.controller),
        "law": 0, "K": 1.0, "gamma": np.ones(4), "lambda_u": 1.0, "theta4_min": 1.0,
        "a_m": 1.0, "k_g": 1.0, "P": 0.5, "k_filter": 1.0, "Gamma": 0.0, "bounds": np.ones(4),
        "omega_lo": 0.5, "omega_hi": 2.0, "eps": 0.1, "F_offset": 0.0, "F_amplitude": 0.0, "F_frequency": 0.0,
    }
    if isinstance(inner, (IIInner, KnownInner)):
        fields["law"] = REFERENCE_LAWS.index(inner.reference_law)
        fields["K"] = inner.K
    if isinstance(inner, IIInner):
        fields.update(gamma=np.array(inner.gamma, dtype=np.float64), lambda_u=inner.lambda_u,
                      theta4_min=inner.theta4_min)
        th0 = inner.theta_hat0 if inner.theta_hat0 is not None else (0.0, -1.0 / pl.b, 0.0, 1.0)
        x0[1:5] = th0
        x0[5] = 0.0
    elif isinstance(inner, L1Inner):
        kg = inner.k_g if inner.k_g is not None else inner.a_m
        fields.update(
            law=REFERENCE_LAWS.index(inner.reference_law), a_m=inner.a_m, P=inner.Q / (2.0 * inner.a_m),
            k_filter=inner.k, Gamma=inner.Gamma, bounds=np.array(inner.bounds, dtype=np.float64),
            omega_lo=inner.omega_bounds[0], omega_hi=inner.omega_bounds[1], eps=inner.eps,
        )
        fields["k_g"] = kg
        if inner.theta_hat0 is not None:
            th = inner.theta_hat0
        else:
            t0, t1, t2, om = l1_parameters(pl.K_anis_nominal, pl.WOB_nominal, inner.a_m, pl.cf_formula, prm)
            om = min(max(om, inner.omega_bounds[0]), inner.omega_bounds[1])
            clip = [min(max(v, -b), b) for v, b in zip((t0, t1, t2), inner.bounds, strict=False)]
            th = (*clip, 0.0, om)
        x0[1] = cfg.initial.H
        x0[2:7] = th
        x0[7] = 0.0
    elif isinstance(inner, OpenLoopInner):
        fields.update(F_offset=inner.F_offset, F_amplitude=inner.F_amplitude, F_frequency=inner.F_frequency)
    p = kn.make_params(
        cf_mode=CF_FORMULAS.index(pl.cf_formula), a=pl.a, b=pl.b, c=pl.c, d=pl.d, K_flex=pl.K_flex, G=G,
        wk_nominal=pl.WOB_nominal * pl.K_anis_nominal, F_max=pl.F_pad_max,
        cf_threshold=pl.cf_singular_threshold,
        kan_centre=kan.centre, kan_knots=kan.knots, kan_hold=kan.hold, kan_tau=kan.tau,
        wob_centre=wob.centre, wob_knots=wob.knots, wob_hold=wob.hold, wob_tau=wob.tau,
        V_offset=pl.V_offset, V_amplitude=pl.V_amplitude, V_frequency=pl.V_frequency,
        ref_kind=0 if ref.kind == "sine-ramp" else 1, ref_amplitude=ref.amplitude,
        ref_frequency=ref.frequency, ref_slope=ref.slope, ref_offset=ref.offset,
        psi_starts=psi.starts, psi_values=psi.values, psi_h=psi.h_start,
        **fields,
    )
    return p, x0


def derivative_breaks(cfg: DrillingConfig, tau_steps: np.ndarray) -> np.ndarray:
    """Grid indices where dH/ds may jump, so the kernel stores both derivative limits there.

    A jump H(0) ≠ H(0⁻) makes dH/ds jump at s = b and s = d; a piecewise-Ψ
    reference makes it jump at its breakpoints under a law without actuator lag.
    Only breakpoints on the grid are listed (others fall inside a step).
    """
    h = cfg.sim.ds
    idx: list[int] = []
    if cfg.initial.H != cfg.initial.history:
        idx += [int(q) for q in tau_steps if q == round(q)]
    if cfg.reference.kind == "piecewise-psi":
        for bp in cfg.reference.psi_breakpoints:
            q = bp / h
            if abs(q - round(q)) < 1e-9 * max(1.0, q):
                idx.append(int(round(q)))
    return np.array(sorted(set(idx)), dtype=np.int64)


def l1_condition_of(cfg: DrillingConfig) -> dict[str, Any]:
    """Condition (8.29) for an L1 config (docs/model.md, Drilling condition).

    The box is the plant's parameter ranges and ``[ω_l, ω_u]`` the range of the true θ4 over it.
    """
    from .l1_condition import drilling_l1_condition

    inner = cfg.inner
    if not isinstance(inner, L1Inner):
        raise TypeError("l1_condition_of needs an l1-adaptive config")
    pl = cfg.plant
    return drilling_l1_condition(
        a_m=inner.a_m, k=inner.k, K_anis_range=pl.K_anis_range, WOB_range=pl.WOB_range,
        cf_formula=pl.cf_formula, params=pl.params(),
    )


def simulate_drilling(config: DrillingConfig, name: str = "run") -> Result:
    """Simulate one drilling variant.

    Args:
        config: A validated :class:`~iicontrol.drilling.config.DrillingConfig`.
        name: Variant name (the run directory's name), e.g. ``"ii-adaptive"``.

    Returns:
        The :class:`Result` with the columns and metrics of the module docstring.

    Raises:
        ConfigError: If the step exceeds the smallest delay b.

    """
    cfg = config
    pl = cfg.plant
    h = cfg.sim.ds
    tau = delay_steps([pl.b, pl.d], h, names=["plant.b", "plant.d"])
    hist = make_history(1, h, pl.d, cfg.initial.history)
    tab = get_tableau(cfg.sim.integrator)
    p, x0 = build_kernel_inputs(cfg)
    n_steps = steps_of(cfg)
    lo, hi = cfg.sim.metrics_window
    out, m, xf = kn.run_kernel(
        p, x0, hist, tau, float(h), int(n_steps), int(cfg.sim.save_every), tab.a, tab.b, tab.c,
        float(lo), float(hi), float(cfg.sim.divergence_error), derivative_breaks(cfg, tau),
    )
    columns = {nm: out[:, i].copy() for i, nm in enumerate(kn.COL_NAMES)}
    ctrl = cfg.inner.controller
    est_names: tuple[str, ...] = ()
    if ctrl == "ii-adaptive":
        est_names = II_ESTIMATES
    elif ctrl == "l1-adaptive":
        est_names = L1_ESTIMATES
    for i, nm in enumerate(est_names):
        columns[f"{nm}_hat"] = out[:, kn.COL_EST + i].copy()
    if ctrl == "l1-adaptive":
        columns["x_hat"] = out[:, kn.COL_XHAT].copy()
    for i, nm in enumerate(est_names):
        columns[nm] = out[:, kn.COL_TRUE + i].copy()
    status = ExitStatus(int(m[kn.M_STATUS]))
    metrics: dict[str, Any] = {"status": "ok" if status == ExitStatus.OK else "diverged"}
    if status == ExitStatus.OK:
        metrics["diverged_at"] = None
        metrics["diverged_reason"] = None
    else:
        metrics["diverged_at"] = float(m[kn.M_STEP] * h)
        wob_end = float(columns["WOB"][-1]) if columns["WOB"].size else pl.WOB
        ks = singular_K_anis(pl.cf_formula, wob_end, pl.params())  # type: ignore[arg-type]
        metrics["diverged_reason"] = status.describe(
            limit=cfg.sim.divergence_error, cf=pl.cf_formula, ks=f"{ks:.5g}", thr=pl.cf_singular_threshold
        )
    s_end = float(m[kn.M_LAST] * h)
    if m[kn.M_NWIN] > 0:
        metrics[f"H_err_max_{lo:g}_{hi:g}"] = float(m[kn.M_ERRWIN])
    metrics["H_err_max"] = float(m[kn.M_ERRMAX])
    metrics["H_err_rms"] = math.sqrt(m[kn.M_ERRSQ] / s_end) if s_end > 0 else float(m[kn.M_ERRMAX])
    metrics["effort_F_pad"] = float(m[kn.M_EFFORT])
    metrics["F_pad_max"] = float(m[kn.M_FMAX])
    metrics["tv_F_pad"] = float(m[kn.M_TV])
    metrics["s_end"] = s_end
    if ctrl == "l1-adaptive":
        cond = l1_condition_of(cfg)
        metrics["l1_condition"] = cond["product"]
        metrics["l1_condition_satisfied"] = cond["satisfied"]
    if est_names and columns["s"].size:
        metrics["estimates_final"] = {nm: float(columns[f"{nm}_hat"][-1]) for nm in est_names}
        metrics["true_final"] = {nm: float(columns[nm][-1]) for nm in est_names}
    extras = {"final_state": xf}
    quantities = column_quantities(ctrl) | metric_quantities()
    quantities |= {k: q for k in metrics if (q := window_metric(k)) is not None}
    return Result(
        name=name, config=cfg.resolved(), columns=columns, metrics=metrics, extras=extras, quantities=quantities
    )

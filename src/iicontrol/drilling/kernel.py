"""Compiled closed loop of the drilling case: one joint state, one integrator, compiled.

Joint state ``x`` (size :data:`N_STATE`, unused entries stay 0)::

    x[0]      H, the plant (8.1)
    x[1:6]    I&I:  θ̂1, θ̂2, θ̂3, θ̂4, u_f        (docs/model.md, Drilling I&I adaptive law)
    x[1:8]    L1:   x̂, θ̂0, θ̂1, θ̂2, σ̂, ω̂, ū      (docs/model.md, Drilling L1 adaptive law)

The right-hand side :func:`closed_loop_rhs` evaluates the reference, the
time-varying parameters, the control law and every derivative at each RK stage
(continuous control); only H has a delay history (values and derivatives at
the step points, Hermite lookups, :mod:`iicontrol.sim.history`). The stage
states and the update are the shared routines of :mod:`iicontrol.sim.rk`.
:func:`run_kernel` is the fixed-step loop with the drilling metrics
(docs/model.md, Drilling metrics) accumulated at every step and the divergence
rules of docs/model.md, Exit status, reported as
:class:`~iicontrol.sim.status.ExitStatus` codes. There is one compiled
specialisation for all controllers, readings and references (integer codes).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim.history import delay_location, history_lookup, history_store, history_store_left
from ..sim.rk import combine, stage_state
from ..sim.status import ExitStatus
from .adaptive_ii import ii_adaptive, known_parameter_control, target_rate
from .adaptive_l1 import l1_adaptive
from .model import plant_coefficients, plant_rhs
from .signals import reference_eval, signal_eval

N_STATE = 8
CONTROLLERS = ("open-loop", "known-parameters", "ii-adaptive", "l1-adaptive")
"""Controllers by name; the index is the integer code of the kernel."""

# auxiliary outputs of the right-hand side
AUX_F, AUX_HREF, AUX_PSIREF, AUX_KAN, AUX_WOB, AUX_CF, AUX_DEN = 0, 1, 2, 3, 4, 5, 6
AUX_TRUE, AUX_EST, AUX_XHAT = 7, 12, 17
N_AUX = 18

# kernel output columns
COL_NAMES = ("s", "H", "H_ref", "Psi", "Psi_ref", "F_pad", "H_err", "H_b", "H_d", "K_anis", "WOB", "C_f")
COL_TRUE, COL_EST, COL_XHAT = 12, 17, 22
N_COLS = 23

# metric slots returned by run_kernel
M_STATUS, M_STEP, M_ERRWIN, M_NWIN, M_EFFORT, M_FMAX, M_TV, M_ERRMAX, M_ERRSQ, M_LAST = range(10)
N_METRICS = 10


class KernelParams(NamedTuple):
    """Everything the compiled closed loop needs (built from a validated config; SI units)."""

    cf_mode: int
    a: float
    b: float
    c: float
    d: float
    K_flex: float
    G: float
    wk_nominal: float
    F_max: float
    cf_threshold: float
    kan_centre: float
    kan_knots: np.ndarray
    kan_hold: float
    kan_tau: float
    wob_centre: float
    wob_knots: np.ndarray
    wob_hold: float
    wob_tau: float
    V_offset: float
    V_amplitude: float
    V_frequency: float
    ref_kind: int
    ref_amplitude: float
    ref_frequency: float
    ref_slope: float
    ref_offset: float
    psi_starts: np.ndarray
    psi_values: np.ndarray
    psi_h: np.ndarray
    controller: int
    law: int
    K: float
    gamma: np.ndarray
    lambda_u: float
    theta4_min: float
    a_m: float
    k_g: float
    P: float
    k_filter: float
    Gamma: float
    bounds: np.ndarray
    omega_lo: float
    omega_hi: float
    eps: float
    F_offset: float
    F_amplitude: float
    F_frequency: float


def make_params(**values) -> KernelParams:
    """Build :class:`KernelParams` with every field cast to its declared type.

    Casting keeps the compiled specialisation unique (an int where a float is
    declared would compile a second version of the kernel).
    """
    out = {}
    for name, kind in KernelParams.__annotations__.items():
        v = values[name]
        kind = getattr(kind, "__forward_arg__", kind)
        if kind in ("int", int):
            out[name] = int(v)
        elif kind in ("float", float):
            out[name] = float(v)
        else:
            out[name] = np.ascontiguousarray(v, dtype=np.float64)
    return KernelParams(**out)


@njit(cache=True)
def closed_loop_rhs(s, x, H_b, H_d, Psi_b, Psi_d, p, dx, aux):
    """Joint derivative of plant and controller at one stage.

    Args:
        s: Drilled distance, m.
        x: Joint state, shape (N_STATE,).
        H_b: H(s − b) from the history, m.
        H_d: H(s − d), m.
        Psi_b: Ψ(s − b), rad.
        Psi_d: Ψ(s − d), rad.
        p: :class:`KernelParams`.
        dx: Output, dx/ds, shape (N_STATE,).
        aux: Output, auxiliary signals, shape (N_AUX,).

    """
    H = x[0]
    K_anis = signal_eval(p.kan_centre, p.kan_knots, p.kan_hold, p.kan_tau, s)
    WOB = signal_eval(p.wob_centre, p.wob_knots, p.wob_hold, p.wob_tau, s)
    cf, a0, a1, a2, bu = plant_coefficients(p.cf_mode, K_anis, WOB, p.a, p.b, p.c, p.d, p.K_flex)
    r = (p.d - p.b) / (p.d - p.c)
    if p.cf_mode == 1:
        den = K_anis - r
    else:
        den = K_anis - r * p.K_flex / WOB
    H_ref, Psi_ref = reference_eval(
        p.ref_kind, p.ref_amplitude, p.ref_frequency, p.ref_slope, p.ref_offset,
        p.psi_starts, p.psi_values, p.psi_h, s,
    )
    V = p.V_offset + p.V_amplitude * math.sin(p.V_frequency * s)
    V_dot = p.V_amplitude * p.V_frequency * math.cos(p.V_frequency * s)
    theta4 = p.wk_nominal / (WOB * K_anis)
    for q in range(N_STATE):
        dx[q] = 0.0
    for q in range(5):
        aux[AUX_TRUE + q] = 0.0
        aux[AUX_EST + q] = 0.0
    aux[AUX_XHAT] = 0.0
    ctrl = p.controller
    if ctrl == 0:
        F = p.F_offset + p.F_amplitude * math.sin(p.F_frequency * s)
        F = min(max(F, -p.F_max), p.F_max)
    elif ctrl == 1:
        v = target_rate(p.law, p.K, H, H_ref, Psi_ref)
        F = known_parameter_control(H, H_b, H_d, V, v, a0, a1, a2, bu, p.F_max)
    elif ctrl == 2:
        v = target_rate(p.law, p.K, H, H_ref, Psi_ref)
        est = aux[AUX_EST:AUX_EST + 4]
        F = ii_adaptive(
            H, H_b, H_d, Psi_b, Psi_d, V, V_dot, x[1:6], v, p.b, p.G, p.gamma,
            p.lambda_u, p.theta4_min, p.F_max, dx[1:6], est,
        )
        aux[AUX_TRUE + 0] = a0 - 1.0 / p.b
        aux[AUX_TRUE + 1] = a1
        aux[AUX_TRUE + 2] = a2
        aux[AUX_TRUE + 3] = theta4
    else:
        # k_g r with r = H_ref (literal, (8.26)) or r = H_ref + H'_ref/a_m (exact tracking)
        kg_r = p.k_g * H_ref
        if p.law == 0:
            kg_r += p.k_g * Psi_ref / p.a_m
        F = l1_adaptive(
            H, H_b, H_d, x[1:8], kg_r, p.a_m, p.P, p.k_filter, p.Gamma, p.bounds,
            p.omega_lo, p.omega_hi, p.eps, p.G, p.F_max, dx[1:8],
        )
        for q in range(5):
            aux[AUX_EST + q] = x[2 + q]
        aux[AUX_XHAT] = x[1]
        aux[AUX_TRUE + 0] = a0 + p.a_m
        aux[AUX_TRUE + 1] = a1
        aux[AUX_TRUE + 2] = a2
        aux[AUX_TRUE + 3] = -a1 * V
        aux[AUX_TRUE + 4] = theta4
    dx[0] = plant_rhs(H, H_b, H_d, F, V, a0, a1, a2, bu)
    aux[AUX_F] = F
    aux[AUX_HREF] = H_ref
    aux[AUX_PSIREF] = Psi_ref
    aux[AUX_KAN] = K_anis
    aux[AUX_WOB] = WOB
    aux[AUX_CF] = cf
    aux[AUX_DEN] = den


@njit(cache=True)
def _record(out, row, s, x, k0, aux, H_b, H_d):
    out[row, 0] = s
    out[row, 1] = x[0]
    out[row, 2] = aux[AUX_HREF]
    out[row, 3] = k0[0]
    out[row, 4] = aux[AUX_PSIREF]
    out[row, 5] = aux[AUX_F]
    out[row, 6] = x[0] - aux[AUX_HREF]
    out[row, 7] = H_b
    out[row, 8] = H_d
    out[row, 9] = aux[AUX_KAN]
    out[row, 10] = aux[AUX_WOB]
    out[row, 11] = aux[AUX_CF]
    for q in range(5):
        out[row, COL_TRUE + q] = aux[AUX_TRUE + q]
        out[row, COL_EST + q] = aux[AUX_EST + q]
    out[row, COL_XHAT] = aux[AUX_XHAT]


@njit(cache=True)
def run_kernel(p, x0, hist, tau_steps, h, n_steps, save_every, ta, tb, tc, win_lo, win_hi, err_limit, breaks):
    """Integrate the closed loop over ``n_steps`` steps of size ``h``.

    A stage at the end of a step (c = 1) is evaluated just before the grid point
    (``s_{n+1} − 1e-9 h``) so that an input breakpoint on the grid is seen from
    the step it ends. At the grid points listed in ``breaks`` the left-limit
    derivative of H is evaluated and stored beside the right one (see
    :mod:`iicontrol.sim.history`).

    Args:
        p: :class:`KernelParams`.
        x0: Initial joint state, shape (N_STATE,).
        hist: :class:`~iicontrol.sim.history.DelayHistory` of H (one component).
        tau_steps: Delays (b, d) in steps, shape (2,).
        h: Step Δs, m.
        n_steps: Number of steps.
        save_every: Keep every ``save_every``-th step point (plus the last one).
        ta: Butcher matrix.
        tb: Butcher weights.
        tc: Butcher nodes.
        win_lo: Start of the H_err_max window (default 150 m).
        win_hi: End of the window (200 m).
        err_limit: Divergence bound on |H − H_ref| (default 1 m).
        breaks: Sorted grid indices with a possible derivative jump, int64, shape (n_breaks,).

    Returns:
        (samples of shape (n_rec, N_COLS), metrics of shape (N_METRICS,), final state).

    """
    n_stage = tb.shape[0]
    n_out = n_steps // save_every + 2
    out = np.full((n_out, N_COLS), np.nan)
    metrics = np.zeros(N_METRICS)
    metrics[M_STEP] = -1.0
    x = x0.copy()
    k = np.zeros((n_stage, N_STATE))
    xs = np.empty(N_STATE)
    acc = np.empty(N_STATE)
    aux = np.zeros(N_AUX)
    aux_left = np.zeros(N_AUX)
    dx_left = np.zeros(N_STATE)
    left = 0.0
    has_left = False
    i_break = 0
    while i_break < breaks.shape[0] and breaks[i_break] < 1:
        i_break += 1
    row = 0
    F_prev = 0.0
    err_prev = 0.0
    den_prev = 0.0
    status = ExitStatus.OK
    err_win = 0.0
    n_win = 0
    effort = 0.0
    F_abs = 0.0
    tv = 0.0
    err_max = 0.0
    err_sq = 0.0
    last = 0
    for step in range(n_steps + 1):
        s_n = step * h
        for i in range(n_stage):
            if i == 0:
                for q in range(N_STATE):
                    xs[q] = x[q]
            else:
                stage_state(x, k, ta, i, h, N_STATE, xs)
            jb, thb = delay_location(step, tc[i], tau_steps[0])
            H_b, Psi_b = history_lookup(hist, 0, jb, thb)
            jd, thd = delay_location(step, tc[i], tau_steps[1])
            H_d, Psi_d = history_lookup(hist, 0, jd, thd)
            s_i = s_n + tc[i] * h
            if tc[i] == 1.0:
                s_i = (step + 1) * h - 1e-9 * h
            closed_loop_rhs(s_i, xs, H_b, H_d, Psi_b, Psi_d, p, k[i], aux)
            if i == 0:
                history_store(hist, step, 0, x[0], k[0, 0])
                if has_left:
                    history_store_left(hist, step, 0, left)
                    has_left = False
                F = aux[AUX_F]
                err = x[0] - aux[AUX_HREF]
                den = aux[AUX_DEN]
                finite = math.isfinite(F) and math.isfinite(err)
                for q in range(N_STATE):
                    finite = finite and math.isfinite(x[q]) and math.isfinite(k[0, q])
                if abs(aux[AUX_CF]) > p.cf_threshold or (step > 0 and den * den_prev <= 0.0):
                    status = ExitStatus.SINGULAR
                elif not finite:
                    status = ExitStatus.NON_FINITE
                elif abs(err) > err_limit:
                    status = ExitStatus.TRACKING
                if finite:
                    if step > 0:
                        effort += 0.5 * h * (F * F + F_prev * F_prev)
                        tv += abs(F - F_prev)
                        err_sq += 0.5 * h * (err * err + err_prev * err_prev)
                    F_abs = max(F_abs, abs(F))
                    err_max = max(err_max, abs(err))
                    if s_n >= win_lo - 1e-9 and s_n <= win_hi + 1e-9:
                        err_win = max(err_win, abs(err))
                        n_win += 1
                F_prev = F
                err_prev = err
                den_prev = den
                last = step
                if step % save_every == 0 or step == n_steps or status != ExitStatus.OK:
                    _record(out, row, s_n, x, k[0], aux, H_b, H_d)
                    row += 1
                if status != ExitStatus.OK or step == n_steps:
                    break
        if status != ExitStatus.OK or step == n_steps:
            break
        combine(x, k, tb, h, N_STATE, acc)
        if i_break < breaks.shape[0] and breaks[i_break] == step + 1:
            # left-limit derivative at the next grid point, from this step's delayed segment
            jb, thb = delay_location(step, 1.0, tau_steps[0])
            H_b, Psi_b = history_lookup(hist, 0, jb, thb)
            jd, thd = delay_location(step, 1.0, tau_steps[1])
            H_d, Psi_d = history_lookup(hist, 0, jd, thd)
            closed_loop_rhs((step + 1) * h - 1e-9 * h, x, H_b, H_d, Psi_b, Psi_d, p, dx_left, aux_left)
            left = dx_left[0]
            has_left = True
            i_break += 1
    metrics[M_STATUS] = status.value
    if status != ExitStatus.OK:
        metrics[M_STEP] = last
    metrics[M_ERRWIN] = err_win
    metrics[M_NWIN] = n_win
    metrics[M_EFFORT] = effort
    metrics[M_FMAX] = F_abs
    metrics[M_TV] = tv
    metrics[M_ERRMAX] = err_max
    metrics[M_ERRSQ] = err_sq
    metrics[M_LAST] = last
    return out[:row], metrics, x

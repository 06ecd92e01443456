"""Compiled fixed-step loop of the quadrotor closed loop: batch, exit status, in-loop metrics.

One code path for any batch size B >= 1 (DESIGN principle 3): ``run_batch``
runs each element in its own ``prange`` iteration, so elements may differ in
parameters, initial conditions and seeds and never interact. Each element
stops on its own at divergence (SPEC 6.3), keeping its data up to that point.
Metrics (SPEC 6.9, 6.12) are accumulated inside the loop by the trapezoid rule,
so memory does not grow with B × steps when time series are not kept.

Numba keys each cached function on its own source file only; the package
therefore caches in one folder per fingerprint of all compiled sources
(``iicontrol/__init__.py``), so an edited callee never reuses a stale kernel.

Hot-path conventions (issue 8; measured in ``benchmarks/bench_engine.py``): everything the
step loop calls is compiled with ``error_model="numpy"`` (a division by zero gives inf/NaN,
which the divergence check turns into status ``diverged``, instead of a Python exception
path in every division) and, where it allocates nothing, ``_nrt=False``: without it numba
wraps every array argument and view in atomic reference-count updates, which cost more
than the arithmetic and, on views of the shared batch arrays, serialise the ``prange``
threads on one cache line. :func:`run_element` allocates its work arrays once; the step
loop :func:`_integrate` then runs without the runtime. A hot-path function that needs to
allocate fails to compile ("NRT required but not enabled") rather than silently slowing down.
Small per-call helpers are inlined at numba IR level (``inline="always"``: the call overhead
with array arguments was about a tenth of a step); ``closed_loop_rhs`` itself is not (it
would be inlined twice and make the first compilation about five times longer).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import layout as L
from ..sim.signals import gauss_knots
from .closed_loop import CTRL_STATES, attitude_of, closed_loop_rhs

_M = L.M
_C = L.C
NPL = L.N_PLANT


@njit(cache=True, error_model="numpy")
def initialise(x, prm, opt, knots, table, half_dt, ptrue, scratch, log):
    """Set observer, differentiator and controller initial states (SPEC 6.11).

    Observers first (``ξ(0) = −λ y(0)``; Luenberger ``(y(0), 0)``), then one evaluation
    of the closed loop at t = 0 gives ``η2d(0)``: ``X1(0) = η2d(0)``, ``X2(0) = 0``;
    ``ii-literal``: ``x1(0) = η2(0)``, ``x1d(0) = X1(0)``; L1: ``x̂(0) = ν2(0)``;
    ``ii-adaptive``: ``θ̂(0) = ϑ_nom − β(ν2(0))``.
    """
    hold = np.zeros(5)
    # first pass: measured position at t = 0
    closed_loop_rhs(0.0, 0.0, x, prm, opt, knots, table, half_dt, hold, ptrue, scratch, log, True)
    obs = opt[L.OPT_OBSERVER]
    lam = L.P_obs_lambda
    for a in range(3):
        y0 = log[L.C_x_meas + a]
        if obs == 1:
            x[L.OBS + a] = -prm[lam + a] * y0
        elif obs == 2:
            x[L.OBS + a] = y0
            x[L.OBS + 3 + a] = 0.0
    hold[4] = 0.0
    closed_loop_rhs(0.0, 0.0, x, prm, opt, knots, table, half_dt, hold, ptrue, scratch, log, True)
    for a in range(3):
        x[L.TD + a] = log[L.C_phi_ref + a]
        x[L.TD + 3 + a] = 0.0
    eta = attitude_of(x, opt)  # after X1(0): quaternion angles are unwrapped near X1
    ctrl = opt[L.OPT_CONTROLLER]
    nom = L.P_plant_nom
    for a in range(3):
        nu_a = x[L.RATE + a]
        if ctrl == 2:
            x[L.CTRL + a] = eta[a]
            x[L.CTRL + 3 + a] = x[L.TD + a]
        elif ctrl == 4:
            inert = prm[nom + 4 + a]
            x[L.CTRL + a] = prm[nom + 3] + prm[L.P_adapt_gamma_kr + a] * nu_a * nu_a / (2.0 * inert)
            x[L.CTRL + 3 + a] = -prm[L.P_adapt_gamma_d + a] * nu_a
        elif ctrl == 5:
            x[L.CTRL + a] = nu_a


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _norm3(a0, a1, a2):
    return math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def accumulate_metrics(n, t, dt, log, prev, met, duration, observer):
    """Update the in-loop metrics with the log row at step point ``n`` (time ``t``)."""
    e_pos = _norm3(log[L.C_x_ref] - log[L.C_x], log[L.C_y_ref] - log[L.C_y], log[L.C_z_ref] - log[L.C_z])
    e_att = _norm3(
        log[L.C_phi_ref] - log[L.C_phi],
        log[L.C_theta_ref] - log[L.C_theta],
        log[L.C_psi_ref] - log[L.C_psi],
    )
    tau2 = log[L.C_tau_p] ** 2 + log[L.C_tau_q] ** 2 + log[L.C_tau_r] ** 2
    thr2 = log[L.C_thrust] ** 2
    if n > 0:
        met[L.M_pos_err_sq_int] += 0.5 * dt * (prev[0] + e_pos * e_pos)
        if t - dt >= 10.0 - 1e-9:
            met[L.M_pos_err_sq_int_after_10] += 0.5 * dt * (prev[0] + e_pos * e_pos)
        met[L.M_att_err_sq_int] += 0.5 * dt * (prev[1] + e_att * e_att)
        met[L.M_effort_tau] += 0.5 * dt * (prev[2] + tau2)
        met[L.M_effort_thrust] += 0.5 * dt * (prev[3] + thr2)
        met[L.M_tv_tau] += _norm3(
            log[L.C_tau_p] - prev[4], log[L.C_tau_q] - prev[5], log[L.C_tau_r] - prev[6]
        )
    prev[0] = e_pos * e_pos
    prev[1] = e_att * e_att
    prev[2] = tau2
    prev[3] = thr2
    prev[4], prev[5], prev[6] = log[L.C_tau_p], log[L.C_tau_q], log[L.C_tau_r]
    if 20.0 - 1e-9 <= t <= 30.0 + 1e-9:
        met[L.M_pos_err_max_20_30] = max(met[L.M_pos_err_max_20_30], e_pos)
    if t >= duration - 10.0 - 1e-9:
        met[L.M_pos_err_max_last_10] = max(met[L.M_pos_err_max_last_10], e_pos)
        met[L.M_att_err_max_last_10] = max(met[L.M_att_err_max_last_10], e_att)
    met[L.M_pos_err_max] = max(met[L.M_pos_err_max], e_pos)
    met[L.M_att_err_max] = max(met[L.M_att_err_max], e_att)
    for i in range(4):
        f = log[L.C_f1 + i]
        met[L.M_rotor_force_min] = min(met[L.M_rotor_force_min], f)
        met[L.M_rotor_force_max] = max(met[L.M_rotor_force_max], f)
    met[L.M_clipped_steps] += log[L.C_clipped]
    if observer != 0 and t >= 5.0 - 1e-9:
        met[L.M_vel_n] += 1.0
        cnt = met[L.M_vel_n]
        for a in range(3):
            err = log[L.C_vx_hat + a] - log[L.C_vx + a]
            mean = met[L.M_vel_mean_x + a]
            delta = err - mean
            mean += delta / cnt
            met[L.M_vel_mean_x + a] = mean
            met[L.M_vel_m2_x + a] += delta * (err - mean)
    return e_pos


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def divergence_code(x, log, prm, e_pos):
    """Exit status of SPEC 6.3 at a step point: 0 ok, else the reason code of ``layout.STATUS_REASONS``.

    The finiteness scans have no early exit (so they vectorise); the checks keep their order.
    """
    bad = False
    for i in range(x.shape[0]):
        bad |= not math.isfinite(x[i])
    for i in range(log.shape[0]):
        bad |= not math.isfinite(log[i])
    lim = prm[L.P_limit_rotor_force]
    over = False
    for i in range(4):
        over |= log[L.C_f1 + i] > lim
    if bad:
        return 1
    if abs(log[L.C_theta]) >= prm[L.P_limit_theta]:
        return 2
    if e_pos > prm[L.P_limit_pos_err]:
        return 3
    if over:
        return 4
    if log[L.C_u3_prime] <= 0.0:
        return 5
    return 0


@njit(cache=True, error_model="numpy")
def run_element(x0, prm, opt, keys, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, ts, met):
    """Integrate one batch element for ``n_steps`` fixed steps; fill ``ts`` rows and ``met``.

    Args:
        x0: Initial joint state, shape (STATE_SIZE,) (plant block set; the rest is initialised here).
        prm: Parameters, shape (PARAM_SIZE,).
        opt: Integer options, shape (OPT_SIZE,).
        keys: Stream keys of the uncertainty signals, shape (N_PLANT,).
        table: Tabulated reference, shape (n, 10).
        half_dt: Half step of the reference table, s.
        dt: Step, s.
        n_steps: Number of steps.
        A: Butcher matrix, shape (s, s).
        bw: Butcher weights, shape (s,).
        cc: Butcher nodes, shape (s,).
        sampled: Hold the control over each step (SPEC 6.5) when true.
        save_every: Save every k-th step point into ``ts``.
        ts: Output rows, shape (n_save, LOG_SIZE); n_save may be 0.
        met: Output metrics, shape (METRIC_SIZE,).

    """
    ns = bw.shape[0]
    nx = x0.shape[0]
    x = x0.copy()
    xs = np.zeros(nx)
    k = np.zeros((ns, nx))
    log = np.zeros(L.LOG_SIZE)
    scratch_log = np.zeros(L.LOG_SIZE)
    ptrue = np.zeros(NPL)
    hold = np.zeros(5)
    prev = np.zeros(8)
    duration = prm[L.P_duration]
    # Gaussian-process knots of every parameter with kind 2
    nk = 2
    for j in range(NPL):
        if opt[L.OPT_UNC_KIND + j] == 2:
            nk = max(nk, int(duration / prm[L.P_unc_interval + j]) + 3)
    knots = np.zeros((NPL, nk, 2))
    seed = opt[L.OPT_SEED]
    for j in range(NPL):
        if opt[L.OPT_UNC_KIND + j] == 2:
            gauss_knots(
                seed, keys[j], prm[L.P_unc_amplitude + j], prm[L.P_unc_interval + j],
                prm[L.P_unc_tau + j], knots[j],
            )  # fmt: skip
    for i in range(L.METRIC_SIZE):
        met[i] = 0.0
    met[L.M_rotor_force_min] = np.inf
    met[L.M_rotor_force_max] = -np.inf
    met[L.M_pos_err_max_20_30] = -1.0
    met[L.M_diverged_at] = np.nan
    initialise(x, prm, opt, knots, table, half_dt, ptrue, xs, log)
    _integrate(
        x, xs, k, log, scratch_log, ptrue, hold, prev, knots, prm, opt, table, half_dt, dt, n_steps,
        A, bw, cc, sampled, save_every, ts, met,
    )  # fmt: skip


@njit(cache=True, error_model="numpy", _nrt=False)
def _integrate(
    x, xs, k, log, scratch_log, ptrue, hold, prev, knots, prm, opt, table, half_dt, dt, n_steps, A, bw, cc,
    sampled, save_every, ts, met,
):  # fmt: skip
    ns = bw.shape[0]
    duration = prm[L.P_duration]
    observer = opt[L.OPT_OBSERVER]
    # The RK combinations run over the blocks in use only: plant, TD, this controller's states and,
    # with an observer, the rest. Unused blocks have zero derivative, so they keep their values.
    nx = x.shape[0] if observer != 0 else L.CTRL + CTRL_STATES[opt[L.OPT_CONTROLLER]]
    for i in range(x.shape[0]):
        xs[i] = x[i]
    quat = opt[L.OPT_ATT_MODEL] == 1
    rows = 0
    n_save = ts.shape[0]
    next_save = 0  # next step point saved into ts (every save_every-th)
    t = 0.0
    for n in range(n_steps + 1):
        t = n * dt
        hold[4] = 0.0
        closed_loop_rhs(t, t, x, prm, opt, knots, table, half_dt, hold, ptrue, k[0], log, True)
        e_pos = accumulate_metrics(n, t, dt, log, prev, met, duration, observer)
        code = divergence_code(x, log, prm, e_pos)
        if n == next_save or code != 0:
            if rows < n_save and (code != 1):
                for i in range(L.LOG_SIZE):
                    ts[rows, i] = log[i]
                rows += 1
            if n == next_save:
                next_save += save_every
        met[L.M_steps] = n
        if code != 0:
            met[L.M_status] = code
            met[L.M_diverged_at] = t
            break
        if n == n_steps:
            break
        if sampled:
            hold[4] = 1.0
        # stage states x + dt Σ_j a_sj k_j, summed in the same order as a scalar loop (j inner),
        # but as contiguous loops over the state (vectorised); xs holds the running sum
        for s in range(1, ns):
            ts_stage = t + cc[s] * dt
            for i in range(nx):
                xs[i] = 0.0
            for j in range(s):
                a_sj = A[s, j]
                kj = k[j]
                for i in range(nx):
                    xs[i] += a_sj * kj[i]
            for i in range(nx):
                xs[i] = x[i] + dt * xs[i]
            closed_loop_rhs(
                ts_stage, t + cc[s] * dt * (1.0 - 1e-6), xs, prm, opt, knots, table, half_dt, hold, ptrue, k[s],
                scratch_log, False,
            )  # fmt: skip
        for i in range(nx):
            xs[i] = 0.0
        for j in range(ns):
            b_j = bw[j]
            kj = k[j]
            for i in range(nx):
                xs[i] += b_j * kj[i]
        for i in range(nx):
            x[i] += dt * xs[i]
        if quat:
            qn = math.sqrt(x[L.ATT] ** 2 + x[L.ATT + 1] ** 2 + x[L.ATT + 2] ** 2 + x[L.ATT + 3] ** 2)
            if qn > 0.0:
                for i in range(4):
                    x[L.ATT + i] /= qn
    met[L.M_t_end] = t
    met[L.M_rows] = rows


@njit(cache=True, error_model="numpy")
def run_batch_serial(
    X0, PRM, OPT, keys, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS, MET
):  # fmt: skip
    """:func:`run_batch` on the calling thread: for B = 1 or one thread.

    A ``prange`` region ends in a barrier that waits for every worker thread; on a loaded
    machine a descheduled worker holds a one-element batch for a scheduler time slice
    (milliseconds), so batches that cannot use a second thread skip the region.
    """
    for b in range(X0.shape[0]):
        run_element(
            X0[b], PRM[b], OPT[b], keys, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every,
            TS[b], MET[b],
        )  # fmt: skip


@njit(parallel=True, cache=True, error_model="numpy")
def run_batch(X0, PRM, OPT, keys, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS, MET):
    """Run every batch element in parallel (``prange``); see :func:`run_element`.

    Shapes: X0 (B, STATE_SIZE), PRM (B, PARAM_SIZE), OPT (B, OPT_SIZE), TS (B, n_save, LOG_SIZE),
    MET (B, METRIC_SIZE).
    """
    for b in prange(X0.shape[0]):
        run_element(
            X0[b], PRM[b], OPT[b], keys, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS[b], MET[b]
        )

"""Compiled fixed-step loop of the quadrotor closed loop: batch, exit status, in-loop metrics.

One code path for any batch size B >= 1 (a batch is a leading axis): ``run_batch``
runs each element in its own ``prange`` iteration, so elements may differ in
parameters, initial conditions and seeds and never interact. Each element
stops on its own at divergence (docs/model.md, Exit status), keeping its data up to that point.
Metrics (docs/model.md, Metrics) are accumulated inside the loop by the trapezoid rule,
so memory does not grow with B × steps when time series are not kept.

Numba keys each cached function on its own source file only; the package
therefore caches in one folder per fingerprint of all compiled sources
(``iicontrol/compile_cache.py``), so an edited callee never reuses a stale kernel.

Hot-path conventions (measured in ``benchmarks/bench_engine.py``): everything the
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

from ..sim.rk import combine, stage_state
from ..sim.status import ExitStatus
from ..sim.views import block_view
from .closed_loop import LoopInputs, LoopWork, attitude_of, closed_loop_rhs
from .controllers.registry import STATE_SIZES, inner_initial_state
from .layout import ATT, LOG_SIZE, METRIC_SIZE, RATE, C, M, O, P, S
from .limits import LL, exit_status
from .model import AttitudeModel
from .observers import LB, ObserverKind
from .params import N_PLANT
from .uncertainty import uncertainty_knots
from .wind import wind_knots


@njit(cache=True, error_model="numpy")
def initialise(x, inp, work, scratch, log):
    """Set observer, differentiator and controller initial states (docs/model.md, Initial states).

    Observers first (``ξ(0) = −λ y(0)``; Luenberger ``(y(0), 0)``), then one evaluation
    of the closed loop at t = 0 gives ``η2d(0)``: ``X1(0) = η2d(0)``, ``X2(0) = 0``; then the
    controller's own rule (its registry row), e.g. ``ii-literal``: ``x1(0) = η2(0)``,
    ``x1d(0) = X1(0)``; L1: ``x̂(0) = ν2(0)``; ``ii-adaptive``: ``θ̂(0) = ϑ_nom − β(ν2(0))``.

    Args:
        x: Joint state with the plant block set, shape (STATE_SIZE,); completed in place.
        inp: :class:`~iicontrol.quadrotor.closed_loop.LoopInputs`.
        work: :class:`~iicontrol.quadrotor.closed_loop.LoopWork` (its hold is used and left inactive).
        scratch: Derivative scratch, shape (STATE_SIZE,).
        log: Log-row scratch, shape (LOG_SIZE,).

    """
    prm, opt = inp.prm, inp.opt
    work.hold[4] = 0.0
    # first pass: measured position at t = 0 (bool(): see _integrate)
    closed_loop_rhs(0.0, 0.0, x, inp, work, scratch, log, bool(True))  # noqa: UP018
    obs = opt[O.observer]
    lam = P.observer + LB.lambda_
    for a in range(3):
        y0 = log[C.x_meas + a]
        if obs == ObserverKind.II:
            x[S.OBS + a] = -prm[lam + a] * y0
        elif obs == ObserverKind.LUENBERGER:
            x[S.OBS + a] = y0
            x[S.OBS + 3 + a] = 0.0
    work.hold[4] = 0.0
    closed_loop_rhs(0.0, 0.0, x, inp, work, scratch, log, bool(True))  # noqa: UP018
    for a in range(3):
        x[S.TD + a] = log[C.phi_ref + a]
        x[S.TD + 3 + a] = 0.0
    eta = attitude_of(x, opt[O.attitude_model] == AttitudeModel.QUATERNION)  # quaternion angles unwrapped near X1
    nu = (x[RATE], x[RATE + 1], x[RATE + 2])
    X1 = (x[S.TD], x[S.TD + 1], x[S.TD + 2])
    g, nom = block_view(prm, P.controller), block_view(prm, P.nominal)
    inner_initial_state(opt[O.controller], g, nom, block_view(x, S.CTRL), eta, nu, X1)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def renormalise_quaternion(x):
    """Project the quaternion block ``x[ATT:ATT + 4]`` of a joint state back onto the unit sphere (after a step)."""
    qn = math.sqrt(x[ATT] ** 2 + x[ATT + 1] ** 2 + x[ATT + 2] ** 2 + x[ATT + 3] ** 2)
    if qn > 0.0:
        for i in range(4):
            x[ATT + i] /= qn


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _norm3(a0, a1, a2):
    return math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def accumulate_metrics(n, t, dt, log, prev, met, duration, observer):
    """Update the in-loop metrics with the log row at step point ``n`` (time ``t``)."""
    e_pos = _norm3(log[C.x_ref] - log[C.x], log[C.y_ref] - log[C.y], log[C.z_ref] - log[C.z])
    e_att = _norm3(
        log[C.phi_ref] - log[C.phi],
        log[C.theta_ref] - log[C.theta],
        log[C.psi_ref] - log[C.psi],
    )
    tau2 = log[C.tau_p] ** 2 + log[C.tau_q] ** 2 + log[C.tau_r] ** 2
    thr2 = log[C.thrust] ** 2
    if n > 0:
        met[M.pos_err_sq_int] += 0.5 * dt * (prev[0] + e_pos * e_pos)
        if t - dt >= 10.0 - 1e-9:
            met[M.pos_err_sq_int_after_10] += 0.5 * dt * (prev[0] + e_pos * e_pos)
        met[M.att_err_sq_int] += 0.5 * dt * (prev[1] + e_att * e_att)
        met[M.effort_tau] += 0.5 * dt * (prev[2] + tau2)
        met[M.effort_thrust] += 0.5 * dt * (prev[3] + thr2)
        met[M.tv_tau] += _norm3(
            log[C.tau_p] - prev[4], log[C.tau_q] - prev[5], log[C.tau_r] - prev[6]
        )
    prev[0] = e_pos * e_pos
    prev[1] = e_att * e_att
    prev[2] = tau2
    prev[3] = thr2
    prev[4], prev[5], prev[6] = log[C.tau_p], log[C.tau_q], log[C.tau_r]
    if 20.0 - 1e-9 <= t <= 30.0 + 1e-9:
        met[M.pos_err_max_20_30] = max(met[M.pos_err_max_20_30], e_pos)
    if t >= duration - 10.0 - 1e-9:
        met[M.pos_err_max_last_10] = max(met[M.pos_err_max_last_10], e_pos)
        met[M.att_err_max_last_10] = max(met[M.att_err_max_last_10], e_att)
    met[M.pos_err_max] = max(met[M.pos_err_max], e_pos)
    met[M.att_err_max] = max(met[M.att_err_max], e_att)
    for i in range(4):
        f = log[C.f1 + i]
        met[M.rotor_force_min] = min(met[M.rotor_force_min], f)
        met[M.rotor_force_max] = max(met[M.rotor_force_max], f)
    met[M.clipped_steps] += log[C.clipped]
    if observer != 0 and t >= 5.0 - 1e-9:
        met[M.vel_n] += 1.0
        cnt = met[M.vel_n]
        for a in range(3):
            err = log[C.vx_hat + a] - log[C.vx + a]
            mean = met[M.vel_mean_x + a]
            delta = err - mean
            mean += delta / cnt
            met[M.vel_mean_x + a] = mean
            met[M.vel_m2_x + a] += delta * (err - mean)
    return e_pos


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def divergence_code(x, log, prm, e_pos):
    """Exit status at a step point (:class:`~iicontrol.sim.status.ExitStatus`; docs/model.md, Exit status).

    The finiteness scans have no early exit (so they vectorise); the checks keep their order
    (:func:`~iicontrol.quadrotor.limits.exit_status`).
    """
    bad = False
    for i in range(x.shape[0]):
        bad |= not math.isfinite(x[i])
    for i in range(log.shape[0]):
        bad |= not math.isfinite(log[i])
    lp = block_view(prm, P.run)
    lim = lp[LL.limit_rotor_force]
    over = False
    for i in range(4):
        over |= log[C.f1 + i] > lim
    return exit_status(bad, over, log[C.theta], e_pos, log[C.u3_prime], lp)


@njit(cache=True, error_model="numpy")
def run_element(x0, prm, opt, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, ts, met):
    """Integrate one batch element for ``n_steps`` fixed steps; fill ``ts`` rows and ``met``.

    Args:
        x0: Initial joint state, shape (STATE_SIZE,) (plant block set; the rest is initialised here).
        prm: Parameters, shape (PARAM_SIZE,).
        opt: Integer options, shape (OPT_SIZE,).
        table: Tabulated reference, shape (n, 10).
        half_dt: Half step of the reference table, s.
        dt: Step, s.
        n_steps: Number of steps.
        A: Butcher matrix, shape (s, s).
        bw: Butcher weights, shape (s,).
        cc: Butcher nodes, shape (s,).
        sampled: Hold the control over each step (docs/model.md, Sampled and continuous control) when true.
        save_every: Save every k-th step point into ``ts``.
        ts: Output rows, shape (n_save, LOG_SIZE); n_save may be 0.
        met: Output metrics, shape (METRIC_SIZE,).

    """
    ns = bw.shape[0]
    nx = x0.shape[0]
    x = x0.copy()
    xs = np.zeros(nx)
    k = np.zeros((ns, nx))
    log = np.zeros(LOG_SIZE)
    scratch_log = np.zeros(LOG_SIZE)
    prev = np.zeros(8)
    up, kinds = block_view(prm, P.uncertainty), block_view(opt, O.uncertainty_kind)
    knots = uncertainty_knots(up, kinds, opt[O.seed], prm[P.run + LL.duration])
    wind = wind_knots(block_view(prm, P.wind), opt[O.wind], opt[O.seed], prm[P.run + LL.duration])
    inp = LoopInputs(prm, opt, knots, table, half_dt, wind)
    for i in range(METRIC_SIZE):
        met[i] = 0.0
    met[M.rotor_force_min] = np.inf
    met[M.rotor_force_max] = -np.inf
    met[M.pos_err_max_20_30] = -1.0
    met[M.diverged_at] = np.nan
    initialise(x, inp, LoopWork(np.zeros(5), np.zeros(N_PLANT)), xs, log)
    work = LoopWork(np.zeros(5), np.zeros(N_PLANT))
    _integrate(x, xs, k, log, scratch_log, inp, work, prev, dt, n_steps, A, bw, cc, sampled, save_every, ts, met)


@njit(cache=True, error_model="numpy", _nrt=False)
def _integrate(x, xs, k, log, scratch_log, inp, work, prev, dt, n_steps, A, bw, cc, sampled, save_every, ts, met):
    ns = bw.shape[0]
    prm, opt = inp.prm, inp.opt
    duration = prm[P.run + LL.duration]
    observer = opt[O.observer]
    hold = work.hold
    # The RK combinations run over the blocks in use only: plant, TD, this controller's states and,
    # with an observer, the rest. Unused blocks have zero derivative, so they keep their values.
    nx = x.shape[0] if observer != ObserverKind.NONE else S.CTRL + STATE_SIZES[opt[O.controller]]
    for i in range(x.shape[0]):
        xs[i] = x[i]
    quat = opt[O.attitude_model] == AttitudeModel.QUATERNION
    rows = 0
    n_save = ts.shape[0]
    next_save = 0  # next step point saved into ts (every save_every-th)
    t = 0.0
    for n in range(n_steps + 1):
        t = n * dt
        hold[4] = 0.0
        # bool(): a run-time flag, not a literal; numba would compile closed_loop_rhs (the largest
        # function) once for the constant True and once more for False
        closed_loop_rhs(t, t, x, inp, work, k[0], log, bool(True))  # noqa: UP018
        e_pos = accumulate_metrics(n, t, dt, log, prev, met, duration, observer)
        code = divergence_code(x, log, prm, e_pos)
        if n == next_save or code != ExitStatus.OK:
            if rows < n_save and (code != ExitStatus.NON_FINITE):
                for i in range(LOG_SIZE):
                    ts[rows, i] = log[i]
                rows += 1
            if n == next_save:
                next_save += save_every
        met[M.steps] = n
        if code != ExitStatus.OK:
            met[M.status] = code.value
            met[M.diverged_at] = t
            break
        if n == n_steps:
            break
        if sampled:
            hold[4] = 1.0
        # stage states x + dt Σ_j a_sj k_j (sim.rk: j outer, the state inner, over the blocks in use)
        for s in range(1, ns):
            stage_state(x, k, A, s, dt, nx, xs)
            closed_loop_rhs(
                t + cc[s] * dt, t + cc[s] * dt * (1.0 - 1e-6), xs, inp, work, k[s], scratch_log, bool(False)  # noqa: UP018
            )
        combine(x, k, bw, dt, nx, xs)
        if quat:
            renormalise_quaternion(x)
    met[M.t_end] = t
    met[M.rows] = rows


@njit(cache=True, error_model="numpy")
def run_batch_serial(
    X0, PRM, OPT, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS, MET
):  # fmt: skip
    """:func:`run_batch` on the calling thread: for B = 1 or one thread.

    A ``prange`` region ends in a barrier that waits for every worker thread; on a loaded
    machine a descheduled worker holds a one-element batch for a scheduler time slice
    (milliseconds), so batches that cannot use a second thread skip the region.
    """
    for b in range(X0.shape[0]):
        run_element(
            X0[b], PRM[b], OPT[b], table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every,
            TS[b], MET[b],
        )  # fmt: skip


@njit(parallel=True, cache=True, error_model="numpy")
def run_batch(X0, PRM, OPT, table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS, MET):
    """Run every batch element in parallel (``prange``); see :func:`run_element`.

    Shapes: X0 (B, STATE_SIZE), PRM (B, PARAM_SIZE), OPT (B, OPT_SIZE), TS (B, n_save, LOG_SIZE),
    MET (B, METRIC_SIZE).
    """
    for b in prange(X0.shape[0]):
        run_element(
            X0[b], PRM[b], OPT[b], table, half_dt, dt, n_steps, A, bw, cc, sampled, save_every, TS[b], MET[b]
        )

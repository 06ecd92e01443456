"""Where the compiled step spends its time: nanoseconds per call of each stage of the closed loop.

Each stage of one closed-loop right-hand-side evaluation (docs/model.md, Closed-loop wiring) and
of one RK4 step is timed by a small compiled loop that calls the project's own compiled function
(no copy of the physics) ``--calls`` times, its inputs perturbed at each call (the stage time
moves by 1 ns) so that the compiler cannot hoist the work out of the loop; the cost of the empty
loop with the same perturbation is reported and subtracted. Stages (case ``ch5-nominal``, RK4,
``dt = 1e-3 s``, the state after 1 s of flight):

* signals: true parameters, disturbance, wind (:mod:`iicontrol.quadrotor.uncertainty`, ``wind``);
* measurement: attitude, trigonometry, sensor (:func:`iicontrol.quadrotor.sensor.measure`);
* reference, outer loop (5.33)-(5.43), differentiator (5.31), the whole stage 1 (``before_inner``);
* inner-loop laws ``ii`` and ``backstepping`` (the registry's dispatch);
* actuation: Ω fixed point, inverse mixer, clipping (``actuate``); plant (4.10)/(4.14)
  (``plant_rates``); stage 4 (``after_inner``); the log row;
* the whole ``closed_loop_rhs`` with and without the log row;
* per step: metrics accumulation, status checks, the RK4 stage states and combination (over all
  the joint state's components; the engine forms only the blocks in use, 19 of 37 for ``ii``
  without an observer), and the engine's whole step (``_integrate``, B = 1, and ``run_batch`` at
  B = 1024 per vehicle-step);
* the bare-PD yardstick (``benchmarks/baseline_pd.py``): its right-hand side and whole step;
* the environment (:mod:`iicontrol.interop.env_kernel`): ``env_rates`` and ``advance`` per physics
  step with zero and random actions, ``env_batch`` at N = 1024 per physics step.

Stage and B = 1 numbers are CPU time of the calling thread (``time.thread_time``: a shared
machine deschedules the process, which wall time would count), the median of ``--repeats``
timings with the minimum beside it; the batched numbers (B = 1024, N = 1024) are wall time on
all threads. The JSON records the load before and after. Usage::

    python benchmarks/profile_kernel.py [--calls 200000] [--repeats 5] [--out benchmarks/results/kernel_profile.json]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import baseline_pd  # noqa: E402
from machine import load_average, machine_info  # noqa: E402

from iicontrol.interop import env_kernel as ek  # noqa: E402
from iicontrol.quadrotor import closed_loop as cl  # noqa: E402
from iicontrol.quadrotor import kernel as kn  # noqa: E402
from iicontrol.quadrotor.controllers.interface import Actuation, AttitudeInputs  # noqa: E402
from iicontrol.quadrotor.controllers.registry import GYROSCOPIC, inner_log, inner_output  # noqa: E402
from iicontrol.quadrotor.differentiator import differentiator_acceleration  # noqa: E402
from iicontrol.quadrotor.layout import LOG_SIZE, METRIC_SIZE, RATE, C, O, P, S  # noqa: E402
from iicontrol.quadrotor.model import LP as PLANT_P  # noqa: E402
from iicontrol.quadrotor.model import euler_trig, plant_rates, thrust_axis_trig  # noqa: E402
from iicontrol.quadrotor.position import desired_force_direction, extract_attitude, thrust_command_axis  # noqa: E402
from iicontrol.quadrotor.references import reference_at  # noqa: E402
from iicontrol.quadrotor.sensor import measure  # noqa: E402
from iicontrol.quadrotor.uncertainty import disturbance, true_parameters  # noqa: E402
from iicontrol.quadrotor.wind import wind_velocity  # noqa: E402
from iicontrol.sim.rk import combine, stage_state  # noqa: E402
from iicontrol.sim.views import block_view  # noqa: E402

DT = 1e-3
EPS = 1e-9  # time perturbation per call, s


# --------------------------------------------------------------------------- stage loops (one per stage)
@njit(error_model="numpy", _nrt=False)
def _empty(n, t0, x, inp, work, dx, log):
    acc = 0.0
    for i in range(n):
        acc += (t0 + i * EPS) * x[0]
    return acc


@njit(error_model="numpy", _nrt=False)
def _signals(n, t0, x, inp, work, dx, log):
    prm, opt = inp.prm, inp.opt
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        true_parameters(
            t, block_view(prm, P.plant), block_view(prm, P.uncertainty), block_view(opt, O.uncertainty_kind),
            inp.knots, work.ptrue,
        )  # fmt: skip
        d = disturbance(t, block_view(prm, P.disturbance), opt[O.disturbance], opt[O.seed])
        w = wind_velocity(t, block_view(prm, P.wind), opt[O.wind], inp.wind)
        acc += work.ptrue[0] + d[0] + w[0]
    return acc


@njit(error_model="numpy", _nrt=False)
def _measurement(n, t0, x, inp, work, dx, log):
    prm, opt = inp.prm, inp.opt
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        pos = (x[0] + t, x[1], x[2])
        eta = cl.attitude_of(x, False)
        eta = (eta[0] + t, eta[1], eta[2])
        trig = euler_trig(eta[0], eta[1], eta[2])
        nu = (x[RATE], x[RATE + 1], x[RATE + 2])
        y, eta_m, trig_m, nu_m = measure(t, block_view(prm, P.sensor), opt[O.seed], pos, eta, trig, nu)
        acc += y[0] + trig_m[0] + nu_m[0] + eta_m[0]
    return acc


@njit(error_model="numpy", _nrt=False)
def _reference(n, t0, x, inp, work, dx, log):
    rp = block_view(inp.prm, P.reference)
    acc = 0.0
    for i in range(n):
        pos_d, vel_d, acc_d, psi_d = reference_at(t0 + i * EPS, rp, inp.opt[O.reference], inp.table, inp.half_dt)
        acc += pos_d[0] + vel_d[1] + acc_d[2] + psi_d
    return acc


@njit(error_model="numpy", _nrt=False)
def _outer(n, t0, x, inp, work, dx, log):
    prm = inp.prm
    op, nom = block_view(prm, P.outer), block_view(prm, P.nominal)
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        pos_d, vel_d, acc_d = (1.0 + t, 0.1, 0.2), (0.0, 0.5, 0.1), (-0.25, 0.0, 0.0)
        y, v = (x[0], x[1], x[2]), (x[3], x[4], x[5])
        u0, u1, u2 = desired_force_direction(op, nom, pos_d, vel_d, acc_d, y, v)
        phi_d, theta_d = extract_attitude(u0, u1, u2, 0.0)
        thrust = thrust_command_axis(nom, (0.01, -0.02, 0.999), u0, u1, u2)
        acc += phi_d + theta_d + thrust
    return acc


@njit(error_model="numpy", _nrt=False)
def _differentiator(n, t0, x, inp, work, dx, log):
    tp = block_view(inp.prm, P.differentiator)
    X1 = (x[S.TD], x[S.TD + 1], x[S.TD + 2])
    X2 = (x[S.TD + 3], x[S.TD + 4], x[S.TD + 5])
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        a = differentiator_acceleration(tp, X1, X2, (0.01 + t, -0.02, 0.0))
        acc += a[0] + a[1] + a[2]
    return acc


@njit(error_model="numpy", _nrt=False)
def _before(n, t0, x, inp, work, dx, log):
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        pre = cl.before_inner(t, t, x, inp, work, False)
        acc += pre.thrust + pre.att.X2dot[0]
    return acc


@njit(error_model="numpy", _nrt=False)
def _inner(n, t0, x, inp, work, dx, log):
    prm = inp.prm
    ctrl = inp.opt[O.controller]
    pre = cl.before_inner(t0, t0, x, inp, work, False)
    g, nom = block_view(prm, P.controller), block_view(prm, P.nominal)
    xc, dxc = block_view(x, S.CTRL), block_view(dx, S.CTRL)
    a = pre.att
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        att = AttitudeInputs(a.trig, a.eta, a.nu, (a.eta_d[0] + t, a.eta_d[1], a.eta_d[2]), a.rate_d, a.acc_d, a.X1,
                             a.X2, a.X2dot)  # fmt: skip
        tau0, _aux = inner_output(ctrl, g, nom, xc, dxc, att)
        acc += tau0[0] + tau0[1] + tau0[2]
    return acc


@njit(error_model="numpy", _nrt=False)
def _actuation(n, t0, x, inp, work, dx, log):
    ctrl = inp.opt[O.controller]
    pre = cl.before_inner(t0, t0, x, inp, work, False)
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        act = cl.actuate(inp, work, pre, (1e-3 + t, -2e-3, 1e-4), GYROSCOPIC[ctrl], False)
        acc += act.f[0] + act.tau[2]
    return acc


@njit(error_model="numpy", _nrt=False)
def _plant(n, t0, x, inp, work, dx, log):
    prm = inp.prm
    pre = cl.before_inner(t0, t0, x, inp, work, False)
    sign = prm[P.plant + PLANT_P.omega_sign]
    xp, dxp = block_view(x, S.PLANT), block_view(dx, S.PLANT)
    f = 0.25 * pre.thrust
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        axis = thrust_axis_trig(pre.trig)
        w = plant_rates(xp, pre.trig, axis, f + t, f, f, f, work.ptrue, sign, pre.d, pre.wind, False, False, dxp)
        acc += w[0] + dxp[3]
    return acc


@njit(error_model="numpy", _nrt=False)
def _after(n, t0, x, inp, work, dx, log):
    ctrl = inp.opt[O.controller]
    pre = cl.before_inner(t0, t0, x, inp, work, False)
    act = cl.actuate(inp, work, pre, (1e-3, -2e-3, 1e-4), GYROSCOPIC[ctrl], False)
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        f = (act.f[0] + t, act.f[1], act.f[2], act.f[3])
        a = Actuation(act.thrust + t, act.tau, act.f_cmd, f, act.clipped, act.omega_c)
        w = cl.after_inner(x, inp, work, pre, a, False, dx)
        acc += w[0] + dx[3]
    return acc


@njit(error_model="numpy", _nrt=False)
def _log(n, t0, x, inp, work, dx, log):
    ctrl = inp.opt[O.controller]
    pre = cl.before_inner(t0, t0, x, inp, work, False)
    act = cl.actuate(inp, work, pre, (1e-3, -2e-3, 1e-4), GYROSCOPIC[ctrl], False)
    prm = inp.prm
    xc, dxc = block_view(x, S.CTRL), block_view(dx, S.CTRL)
    _tau0, aux = inner_output(ctrl, block_view(prm, P.controller), block_view(prm, P.nominal), xc, dxc, pre.att)
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        cl.log_row(t, x, work, pre, act, (t, 0.0, 0.0, 1.0, 0.0), False, log)
        inner_log(ctrl, xc, aux, block_view(log, C.ctrl0))
        acc += log[C.t] + log[C.omega1]
    return acc


@njit(error_model="numpy", _nrt=False)
def _rhs_log(n, t0, x, inp, work, dx, log):
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        cl.closed_loop_rhs(t, t, x, inp, work, dx, log, bool(True))  # noqa: UP018
        acc += dx[3]
    return acc


@njit(error_model="numpy", _nrt=False)
def _rhs_nolog(n, t0, x, inp, work, dx, log):
    acc = 0.0
    for i in range(n):
        t = t0 + i * EPS
        cl.closed_loop_rhs(t, t, x, inp, work, dx, log, bool(False))  # noqa: UP018
        acc += dx[3]
    return acc


@njit(error_model="numpy")
def _metrics(n, t0, x, inp, work, dx, log):
    met = np.empty(METRIC_SIZE)
    prev = np.zeros(8)
    for i in range(METRIC_SIZE):
        met[i] = 0.0
    acc = 0.0
    for i in range(n):
        t = 15.0 + i * EPS
        log[C.x] = t
        acc += kn.accumulate_metrics(i + 1, t, DT, log, prev, met, 30.0, 0)
    return acc + met[0]


@njit(error_model="numpy", _nrt=False)
def _status(n, t0, x, inp, work, dx, log):
    acc = 0
    for i in range(n):
        log[C.x] = t0 + i * EPS
        acc += kn.divergence_code(x, log, inp.prm, 0.01 + i * EPS).value
    return float(acc)


@njit(error_model="numpy")
def _rk_combination(n, t0, x, inp, work, dx, log):
    nx = x.shape[0]
    k = np.empty((4, nx))
    xs = np.empty(nx)
    xw = np.empty(nx)
    for i in range(nx):
        xw[i] = x[i]
        for s in range(4):
            k[s, i] = 1e-3 * (s + 1)
    A = np.zeros((4, 4))
    A[1, 0], A[2, 1], A[3, 2] = 0.5, 0.5, 1.0
    bw = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    h = t0 * 0.0 + 1e-9
    for _i in range(n):
        for s in range(1, 4):
            stage_state(xw, k, A, s, h, nx, xs)
        combine(xw, k, bw, h, nx, xs)
    return xw[0]


STAGES = {
    "loop_overhead": _empty,
    "signals (true parameters, disturbance, wind)": _signals,
    "measurement (attitude, trigonometry, sensor)": _measurement,
    "reference": _reference,
    "outer loop + extraction + thrust (5.33)-(5.43)": _outer,
    "differentiator (5.31)": _differentiator,
    "stage 1 whole (before_inner)": _before,
    "inner law": _inner,
    "actuation (Omega fixed point, mixer^-1, clip)": _actuation,
    "plant_rates (4.10)/(4.14)": _plant,
    "stage 4 whole (after_inner: plant, TD, observer)": _after,
    "log row": _log,
    "closed_loop_rhs with log row": _rhs_log,
    "closed_loop_rhs without log row": _rhs_nolog,
    "metrics accumulation (per step)": _metrics,
    "status checks (per step)": _status,
    "RK4 stage states + combination, all states (per step)": _rk_combination,
}


# --------------------------------------------------------------------------- environment loops
@njit(error_model="numpy", _nrt=False)
def _env_rates(n, f, iv, knots, wknots, prm, cfg, icfg, k, scratch):
    s = f[ek.EF.state : ek.EF.state + ek.N_STATE]
    cmd = f[ek.EF.command : ek.EF.command + 4]
    plant = f[ek.EF.plant : ek.EF.plant + ek.N_PLANT_BLOCK]
    opt = iv[ek.EI.opt :]
    forces = scratch[0:4]
    hold = scratch[4:9]
    ptrue = scratch[9:]
    acc = 0.0
    for i in range(n):
        t = 1.0 + i * EPS
        ek.env_rates(t, t, s, cmd, icfg[ek.EO.mode], icfg[ek.EO.yaw_rate] != 0, prm, plant, opt, knots, wknots, ptrue,
                     hold, k[0], forces)  # fmt: skip
        acc += k[0, 3]
    return acc


@njit(error_model="numpy", _nrt=False)
def _advance(n, f, iv, knots, wknots, prm, cfg, icfg, table, A, bw, cc, k, xs, scratch, s0):
    acc = 0.0
    for i in range(n):
        for j in range(ek.N_STATE):  # the same state at every call (a copy of N_STATE floats is included)
            f[ek.EF.state + j] = s0[j]
        f[ek.EF.state] += i * EPS
        steps, code = ek.advance(1.0, 1, f, iv[ek.EI.opt :], knots, wknots, prm, cfg, icfg[ek.EO.mode],
                                 icfg[ek.EO.yaw_rate] != 0, table, A, bw, cc, k, xs, scratch)  # fmt: skip
        acc += f[ek.EF.state + 3] + steps + code
    return acc


def _time(fn, args, calls: int, repeats: int) -> tuple[float, float]:
    """Median and minimum CPU nanoseconds per call of ``fn(calls, *args)`` (this thread's CPU time)."""
    fn(10, *args)  # compile
    times = []
    for _ in range(repeats):
        t0 = time.thread_time()
        fn(calls, *args)
        times.append((time.thread_time() - t0) / calls * 1e9)
    return statistics.median(times), min(times)


def loop_inputs(variant: str):
    """Joint state after 1 s of ``ch5-nominal`` (variant), loop inputs and scratch."""
    from iicontrol import api
    from iicontrol.quadrotor.simulate import build_element
    from iicontrol.sim.tableau import get_tableau

    cfg = api.make_config("ch5-nominal", variant, sim__dt=DT)
    x0, prm, opt = build_element(cfg)
    inp = cl.make_inputs(prm, opt, 0.5 * DT)
    x = x0.copy()
    log = np.zeros(LOG_SIZE)
    xs = np.zeros_like(x)
    kn.initialise(x, inp, cl.make_work(), xs, log)
    tab = get_tableau("rk4")
    k = np.zeros((4, x.shape[0]))
    met = np.zeros(METRIC_SIZE)
    kn._integrate(x, xs, k, log, np.zeros(LOG_SIZE), inp, cl.make_work(), np.zeros(8), DT, 1000, tab.a, tab.b,
                  tab.c, False, 1, np.zeros((0, LOG_SIZE)), met)  # fmt: skip
    return cfg, x, inp, tab


def engine_step(variant: str, calls: int, repeats: int) -> dict:
    """The engine's whole step: ``_integrate`` at B = 1 (ns/step) and ``run_kernel`` at B = 1024."""
    from iicontrol.quadrotor.simulate import run_kernel

    cfg, x, inp, tab = loop_inputs(variant)
    n_steps = max(1000, calls // 10)
    walls = []
    for _ in range(repeats + 1):
        xx = x.copy()
        args = (xx, np.zeros_like(xx), np.zeros((4, xx.shape[0])), np.zeros(LOG_SIZE), np.zeros(LOG_SIZE), inp,
                cl.make_work(), np.zeros(8), DT, n_steps, tab.a, tab.b, tab.c, False, 1, np.zeros((0, LOG_SIZE)),
                np.zeros(METRIC_SIZE))  # fmt: skip
        t0 = time.thread_time()
        kn._integrate(*args)
        walls.append((time.thread_time() - t0) / n_steps * 1e9)
    walls = walls[1:]
    batch = []
    from iicontrol import api

    big = api.make_config("ch5-nominal", variant, sim__dt=DT, sim__duration=1.0)
    run_kernel([big] * 2, keep_timeseries=False)
    for _ in range(repeats):
        res = run_kernel([big] * 1024, keep_timeseries=False)
        batch.append(res.wall_seconds / (1024 * 1000) * 1e9)
    return {
        "integrate_B1_ns_per_step": statistics.median(walls),
        "integrate_B1_ns_per_step_min": min(walls),
        "run_batch_B1024_wall_ns_per_vehicle_step": statistics.median(batch),
        "run_batch_B1024_vehicle_steps_per_s": 1e9 / statistics.median(batch),
        "run_batch_B1024_best_wall_ns_per_vehicle_step": min(batch),
    }


def yardstick(calls: int, repeats: int) -> dict:
    """The bare-PD yardstick: its right-hand side, whole step (B = 1) and B = 1024 (``run_pd``)."""

    @njit(error_model="numpy", _nrt=False)
    def rhs_loop(n, s, out):
        acc = 0.0
        for i in range(n):
            acc += baseline_pd._rhs(1.0 + i * EPS, s, out) + out[3]
        return acc

    s = baseline_pd.initial_states(1)[0]
    rhs = _time(rhs_loop, (s, np.zeros(12)), calls, repeats)
    walls = []
    n_steps = max(1000, calls // 10)
    work = np.zeros((5, 12))
    baseline_pd._run_one(s.copy(), work[0], work[1], work[2], work[3], work[4], DT, 10)
    for _ in range(repeats):
        ss = s.copy()
        t0 = time.thread_time()
        baseline_pd._run_one(ss, work[0], work[1], work[2], work[3], work[4], DT, n_steps)
        walls.append((time.thread_time() - t0) / n_steps * 1e9)
    batch = baseline_pd.measure(1024, 1.0, DT, repeats)
    return {
        "rhs_ns_per_call": rhs[0],
        "rhs_ns_per_call_min": rhs[1],
        "step_B1_ns_per_step": statistics.median(walls),
        "step_B1_ns_per_step_min": min(walls),
        "B1024_best_vehicle_steps_per_s": batch["vehicle_steps_per_s"],
        "B1024_best_wall_ns_per_vehicle_step": 1e9 / batch["vehicle_steps_per_s"],
    }


def environment(calls: int, repeats: int) -> dict:
    """``env_rates`` per call and ``env_batch`` per physics step (N = 1024), zero and random actions."""
    from iicontrol.interop.vector_env import QuadrotorTrackVectorEnv

    out: dict = {}
    for label, zero in (("zero_actions", True), ("random_actions", False)):
        n = 1024
        env = QuadrotorTrackVectorEnv(n)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        pool = np.zeros((16, n, 4), np.float32) if zero else rng.uniform(-1, 1, (16, n, 4)).astype(np.float32)
        for j in range(20):  # 0.2 s of flight so that the states are not the reset ones
            env.step(pool[j % 16])
        b = env._batch
        i = 0
        args = (b.F[i], b.I[i], b.KNOTS[i], b.WKNOTS[i], b.prm, b.cfg, b.icfg, np.zeros((4, ek.N_STATE)),
                np.zeros(9 + ek.N_PLANT))  # fmt: skip
        rates = _time(_env_rates, args, calls, repeats)
        f_saved = b.F[i].copy()
        adv = _time(_advance, (b.F[i], b.I[i], b.KNOTS[i], b.WKNOTS[i], b.prm, b.cfg, b.icfg, b.table, b.A, b.bw,
                               b.cc, np.zeros((4, ek.N_STATE)), np.zeros(ek.N_STATE), np.zeros(9 + ek.N_PLANT),
                               f_saved[ek.EF.state : ek.EF.state + ek.N_STATE].copy()),
                    calls, repeats)  # fmt: skip
        b.F[i] = f_saved
        steps = 60
        walls = []
        for r in range(repeats):
            t0 = time.perf_counter()
            for j in range(steps):
                env.step(pool[(r * steps + j) % 16])
            walls.append((time.perf_counter() - t0) / (steps * n * env.frame_skip) * 1e9)
        med = statistics.median(walls)
        out[label] = {
            "env_rates_ns_per_call": rates[0],
            "env_rates_ns_per_call_min": rates[1],
            "advance_ns_per_physics_step": adv[0],
            "advance_ns_per_physics_step_min": adv[1],
            "vector_N1024_wall_ns_per_physics_step": med,
            "vector_N1024_physics_steps_per_s": 1e9 / med,
            "frame_skip": env.frame_skip,
        }
    return out


def main() -> None:
    from iicontrol.io import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "kernel_profile.json")
    ap.add_argument("--env-only", action="store_true", help="only the environment part, merged into --out")
    a = ap.parse_args()
    if a.env_only:
        import json

        report = json.loads(a.out.read_text())
        report["environment"] = environment(a.calls // 4, a.repeats)
        report["environment"]["machine"] = {**machine_info(), "load_average_end": load_average()}
        write_json(a.out, report)
        print(json.dumps(report["environment"], indent=1))
        return
    report: dict = {
        "benchmark": "ns per call of each stage of the ch5-nominal closed loop (RK4, dt = 1e-3 s, state after 1 s), "
        "compiled microbenchmark loops calling the project's functions; median (min) of repeats; "
        "loop_overhead subtracted in *_net",
        "machine": machine_info(),
        "calls": a.calls,
        "repeats": a.repeats,
        "stages": {},
    }
    for variant in ("ii", "backstepping"):
        _cfg, x, inp, _tab = loop_inputs(variant)
        rows = {}
        for name, fn in STAGES.items():
            args = (1.0, x.copy(), inp, cl.make_work(), np.zeros_like(x), np.zeros(LOG_SIZE))
            med, lo = _time(fn, args, a.calls, a.repeats)
            rows[name] = {"ns": med, "ns_min": lo}
        over = rows["loop_overhead"]["ns"]
        for name, row in rows.items():
            if name != "loop_overhead":
                row["ns_net"] = row["ns"] - over
        rows["engine step"] = engine_step(variant, a.calls, a.repeats)
        report["stages"][variant] = rows
        print(variant, {k: round(v.get("ns_net", v.get("ns", 0)), 1) for k, v in rows.items() if "ns" in v})
    report["yardstick"] = yardstick(a.calls, a.repeats)
    report["environment"] = environment(a.calls // 4, a.repeats)
    ii = report["stages"]["ii"]
    rhs = ii["closed_loop_rhs without log row"]["ns_net"]
    rhs_log = ii["closed_loop_rhs with log row"]["ns_net"]
    per_step_parts = 3 * rhs + rhs_log + sum(
        ii[k]["ns_net"] for k in ("metrics accumulation (per step)", "status checks (per step)",
                                  "RK4 stage states + combination, all states (per step)")
    )  # fmt: skip
    report["summary"] = {
        "ii_rhs_ns": rhs,
        "ii_rhs_with_log_ns": rhs_log,
        "ii_sum_of_parts_per_step_ns": per_step_parts,
        "ii_engine_step_B1_ns": ii["engine step"]["integrate_B1_ns_per_step"],
        "yardstick_rhs_ns": report["yardstick"]["rhs_ns_per_call"],
        "yardstick_step_B1_ns": report["yardstick"]["step_B1_ns_per_step"],
        "engine_to_yardstick_step_ratio_B1": report["yardstick"]["step_B1_ns_per_step"]
        / ii["engine step"]["integrate_B1_ns_per_step"],
        "engine_to_yardstick_B1024_best_of_repeats": report["yardstick"]["B1024_best_wall_ns_per_vehicle_step"]
        / ii["engine step"]["run_batch_B1024_best_wall_ns_per_vehicle_step"],
    }
    report["machine"]["load_average_end"] = load_average()
    write_json(a.out, report)
    import json

    print(json.dumps(report["summary"], indent=1))


if __name__ == "__main__":
    main()

"""The quadrotor closed loop, wired once from its blocks' stages (docs/model.md, Closed-loop wiring).

::

    reference ─► outer PD + extraction (5.33)-(5.43) ─► η2d ─► TD (5.31) ─► inner loop ─► τ0
        ▲              ▲ v̂ (true, ζ̂ or x̂2)              │ u_T                        │
        │        observer (6.16)/(6.20) ◄── ū ◄───────────┘        Ω fixed point, mixer⁻¹ (4.15), clip ≥ 0
        └──── y = η1 + noise ◄──────────────────────────────────── plant (4.10), (4.14) ◄──┘

:func:`closed_loop_rhs` evaluates the joint state derivative of plant, tracking
differentiator, inner-loop controller and observer as a sequence of stages:

1. :func:`before_inner`: signals (true parameters, disturbance, wind), measurement, observer
   output, outer loop, attitude reference and differentiator, thrust (:class:`Pre`);
2. the inner loop of the registry row selected by ``opt[O.controller]``
   (:func:`~iicontrol.quadrotor.controllers.registry.inner_output`);
3. actuation: Ω fixed point on the controller's own (τ, u_T), sampled hold, rotor clipping
   (:mod:`~iicontrol.quadrotor.actuation`, :class:`~.controllers.interface.Actuation`);
4. :func:`after_inner`: plant, differentiator and observer derivatives;
5. the controller's update that needs the applied command, and on request the log row.

Stages 1 and 4 are callable on their own, so another inner loop (a Python controller, an
agent's torque) replaces stage 2 only. The plant sees the true, possibly time-varying
parameters; controllers and observers use the nominal ones. Held signals (sensor samples,
disturbance) are indexed by ``t_held``, the left limit within the current step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..sim.views import block_view
from .actuation import apply_command, omega_fixed_point
from .controllers.interface import Actuation, AttitudeInputs
from .controllers.registry import EXACT_ATTITUDE, GYROSCOPIC, inner_after_actuation, inner_log, inner_output
from .differentiator import differentiator_acceleration
from .layout import ATT, OBS_SIZE, POS, RATE, VEL, C, O, P, S
from .limits import LL
from .model import LP as PLANT_P
from .model import AttitudeModel, euler_from_quaternion, euler_trig, plant_rates, thrust_axis_trig
from .observers import LB as OBS_P
from .observers import ObserverKind, ii_observer_derivative, ii_observer_velocity, luenberger_derivative
from .params import N_PLANT, PI
from .position import desired_force_direction, extract_attitude, thrust_command_axis
from .references import LA as ATT_REF_P
from .references import AttitudeReferenceKind, analytic_attitude, reference_at
from .sensor import LS as SENSOR_P
from .sensor import measure
from .uncertainty import disturbance, true_parameters, uncertainty_knots
from .wind import wind_knots, wind_velocity

Vec3 = tuple[float, float, float]


class LoopInputs(NamedTuple):
    """What the closed loop of one element reads and never changes.

    Attributes:
        prm: Parameter vector, shape (PARAM_SIZE,) (layout :data:`~iicontrol.quadrotor.layout.P`).
        opt: Integer options, shape (OPT_SIZE,) (layout :data:`~iicontrol.quadrotor.layout.O`).
        knots: Gaussian-process knots of the uncertain parameters, shape (N_PLANT, n, 2).
        table: Tabulated position reference on the half-step grid, shape (n, 10).
        half_dt: Half the step, s (the table's spacing).
        wind: Dryden filter knots of the wind (:func:`~iicontrol.quadrotor.wind.wind_knots`), shape (n, 8).

    """

    prm: np.ndarray
    opt: np.ndarray
    knots: np.ndarray
    table: np.ndarray
    half_dt: float
    wind: np.ndarray


class LoopWork(NamedTuple):
    """Scratch the closed loop writes.

    Attributes:
        hold: Held command ``(u_T, τ_p, τ_q, τ_r, active)`` for sampled control, shape (5,).
        ptrue: True plant parameters at the current stage, shape (N_PLANT,).

    """

    hold: np.ndarray
    ptrue: np.ndarray


class Pre(NamedTuple):
    """Everything the loop computes before the inner loop (3-tuples of floats unless stated).

    Attributes:
        pos: True position, m.
        vel: True velocity, m/s.
        eta: True Euler angles (quaternion model: unwrapped near X1), rad.
        trig: :func:`~iicontrol.quadrotor.model.euler_trig` of ``eta`` (8-tuple).
        nu: True body rates, rad/s.
        y: Measured position, m.
        att: The inner loop's inputs (:class:`~.controllers.interface.AttitudeInputs`).
        y_hat: Position fed back to the outer loop, m.
        v_hat: Velocity fed back (true, or the observer's estimate), m/s.
        pos_d: Reference position η1d, m.
        vel_d: Reference velocity η̇1d, m/s.
        u: U' of (5.38), m/s².
        axis_cmd: Thrust axis J1(η2) e3 of the measured attitude (η2d for the ideal inner loop).
        axis_plant: Thrust axis of the true attitude (η2d for the ideal inner loop).
        thrust: Commanded thrust u_T of (5.43), N (float).
        d: Angular-acceleration disturbance d(t) of (5.45), rad/s².
        wind: Wind velocity w(t) in the world frame, m/s (docs/model.md, Wind).

    """

    pos: Vec3
    vel: Vec3
    eta: Vec3
    trig: tuple[float, float, float, float, float, float, float, float]
    nu: Vec3
    y: Vec3
    att: AttitudeInputs
    y_hat: Vec3
    v_hat: Vec3
    pos_d: Vec3
    vel_d: Vec3
    u: Vec3
    axis_cmd: Vec3
    axis_plant: Vec3
    thrust: float
    d: Vec3
    wind: Vec3


def make_inputs(prm: np.ndarray, opt: np.ndarray, half_dt: float, table: np.ndarray | None = None) -> LoopInputs:
    """Loop inputs of one element: its knots drawn from ``prm``/``opt``, the tabulated reference or none."""
    tab = np.zeros((1, 10)) if table is None else np.ascontiguousarray(table, dtype=np.float64)
    return LoopInputs(prm, opt, element_knots(prm, opt), tab, float(half_dt), element_wind_knots(prm, opt))


def make_work() -> LoopWork:
    """Fresh scratch for :func:`closed_loop_rhs` (control not held)."""
    return LoopWork(np.zeros(5), np.zeros(N_PLANT))


def element_knots(prm: np.ndarray, opt: np.ndarray) -> np.ndarray:
    """Knots of the element's Gaussian parameter processes over ``[0, duration]`` (as the kernel draws them)."""
    return uncertainty_knots(prm[P.uncertainty :], opt[O.uncertainty_kind :], opt[O.seed], prm[P.run + LL.duration])


def element_wind_knots(prm: np.ndarray, opt: np.ndarray) -> np.ndarray:
    """Knots of the element's Dryden wind filters over ``[0, duration]`` (as the kernel draws them)."""
    return wind_knots(prm[P.wind :], opt[O.wind], opt[O.seed], prm[P.run + LL.duration])


# --------------------------------------------------------------------------- stage 1: before the inner loop
@njit(cache=True, error_model="numpy", _nrt=False)
def _unwrap_near(angle, centre):
    """``angle + 2πk`` with the integer k that puts it within π of ``centre``."""
    return angle - 2.0 * math.pi * math.floor((angle - centre) / (2.0 * math.pi) + 0.5)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def attitude_of(x, quaternion):
    """Euler angles (φ, θ, ψ) from the plant block (Euler or quaternion model).

    A quaternion's ZYX angles lie in (−π, π]. φ and ψ are shifted by a multiple of 2π to lie
    within π of the differentiator's X1 (which follows η2d continuously), so that they do not
    jump at ±π and agree with the Euler model; otherwise a yaw reference near ±π makes the
    controller see a 2π error and turn the vehicle round.
    """
    a = ATT
    if quaternion:
        phi, theta, psi = euler_from_quaternion(x[a], x[a + 1], x[a + 2], x[a + 3])
        return _unwrap_near(phi, x[S.TD]), theta, _unwrap_near(psi, x[S.TD + 2])
    return x[a], x[a + 1], x[a + 2]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def before_inner(t, t_held, x, inp, work, exact):
    """Stage 1: signals, measurement, observer output, outer loop, attitude reference, thrust.

    Args:
        t: Stage time, s.
        t_held: Left-limit time within the current step for held signals, s.
        x: Joint state, shape (STATE_SIZE,).
        inp: :class:`LoopInputs`.
        work: :class:`LoopWork`; ``work.ptrue`` receives the true parameters at ``t``.
        exact: The ideal inner loop (η2 := η2d): the thrust acts along J1(η2d) e3.

    Returns:
        :class:`Pre`.

    """
    prm, opt = inp.prm, inp.opt
    seed = opt[O.seed]
    nom = block_view(prm, P.nominal)
    kinds = block_view(opt, O.uncertainty_kind)
    true_parameters(t, block_view(prm, P.plant), block_view(prm, P.uncertainty), kinds, inp.knots, work.ptrue)
    d = disturbance(t_held, block_view(prm, P.disturbance), opt[O.disturbance], seed)
    wind = wind_velocity(t, block_view(prm, P.wind), opt[O.wind], inp.wind)

    # plant state and measurements
    pos = (x[POS], x[POS + 1], x[POS + 2])
    vel = (x[VEL], x[VEL + 1], x[VEL + 2])
    eta = attitude_of(x, opt[O.attitude_model] == AttitudeModel.QUATERNION)
    trig = euler_trig(eta[0], eta[1], eta[2])  # trigonometry of η2, evaluated once per call
    nu = (x[RATE], x[RATE + 1], x[RATE + 2])
    sp = block_view(prm, P.sensor)
    y, eta_m, trig_m, nu_m = measure(t_held, sp, seed, pos, eta, trig, nu)

    # observer outputs
    obs = opt[O.observer]
    if obs == ObserverKind.II:
        v_hat = ii_observer_velocity(block_view(prm, P.observer), x[S.OBS : S.OBS + 3], y)
        y_hat = y
    elif obs == ObserverKind.LUENBERGER:
        y_hat = (x[S.OBS], x[S.OBS + 1], x[S.OBS + 2])
        v_hat = (x[S.OBS + 3], x[S.OBS + 4], x[S.OBS + 5])
    else:
        y_hat = y
        v_hat = vel

    # outer loop (5.33)-(5.42)
    rp = block_view(prm, P.reference)
    pos_d, vel_d, acc_d, psi_d = reference_at(t, rp, opt[O.reference], inp.table, inp.half_dt)
    u0, u1, u2 = desired_force_direction(block_view(prm, P.outer), nom, pos_d, vel_d, acc_d, y_hat, v_hat)
    phi_d, theta_d = extract_attitude(u0, u1, u2, psi_d)
    eta_d = (phi_d, theta_d, psi_d)

    # attitude reference (5.31)
    X1 = (x[S.TD], x[S.TD + 1], x[S.TD + 2])
    X2 = (x[S.TD + 3], x[S.TD + 4], x[S.TD + 5])
    X2dot = differentiator_acceleration(block_view(prm, P.differentiator), X1, X2, eta_d)
    analytic = opt[O.attitude_reference] == AttitudeReferenceKind.ANALYTIC
    ap = block_view(prm, P.attitude_reference)
    if analytic:
        eta_d, rate_d, acc_att_d = analytic_attitude(t, ap)
    else:
        rate_d = X2
        acc_att_d = X2dot

    # thrust (5.43) along the thrust axis the controller sees
    if exact:
        trig_d = euler_trig(eta_d[0], eta_d[1], eta_d[2])  # η2 := η2d
        axis_cmd = thrust_axis_trig(trig_d)
        axis_plant = axis_cmd
    else:
        axis_cmd = thrust_axis_trig(trig_m)
        axis_plant = axis_cmd if sp[SENSOR_P.attitude_sigma] <= 0.0 else thrust_axis_trig(trig)
    thrust = thrust_command_axis(nom, axis_cmd, u0, u1, u2)
    if analytic and ap[ATT_REF_P.att_thrust] > 0.0:
        thrust = ap[ATT_REF_P.att_thrust]
    att = AttitudeInputs(trig_m, eta_m, nu_m, eta_d, rate_d, acc_att_d, X1, X2, X2dot)
    u = (u0, u1, u2)
    return Pre(pos, vel, eta, trig, nu, y, att, y_hat, v_hat, pos_d, vel_d, u, axis_cmd, axis_plant, thrust, d, wind)


# --------------------------------------------------------------------------- stages 3-4: after the inner loop
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def actuate(inp, work, pre, tau0, gyro, store):
    """Stage 3 for a compiled inner loop: Ω fixed point, sampled hold and clipping.

    Args:
        inp: :class:`LoopInputs`.
        work: :class:`LoopWork` (``work.hold``).
        pre: :class:`Pre`.
        tau0: Inner-loop torque without the Ω term, N·m.
        gyro: 1.0 when the inner loop cancels ``I_R (ν2 × e3) Ω``.
        store: Write the command into the hold (first stage of a step).

    Returns:
        :class:`~.controllers.interface.Actuation`.

    """
    prm = inp.prm
    nom = block_view(prm, P.nominal)
    tau, f_cmd, omega_c = omega_fixed_point(
        block_view(prm, P.actuation), nom, prm[P.plant + PLANT_P.omega_sign], pre.thrust, tau0, gyro, pre.att.nu
    )
    thrust, tau, f_cmd, f, clipped = apply_command(nom, work.hold, pre.thrust, tau, f_cmd, store)
    return Actuation(thrust, tau, f_cmd, f, clipped, omega_c)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def after_inner(x, inp, work, pre, act, exact, dx):
    """Stage 4: derivatives of plant (4.10)/(4.14), differentiator (5.31) and observer (6.16)/(6.20).

    Writes ``dx[S.PLANT:S.CTRL]`` and ``dx[S.OBS:]``; the controller block is the inner loop's.

    Args:
        x: Joint state, shape (STATE_SIZE,).
        inp: :class:`LoopInputs`.
        work: :class:`LoopWork` (``work.ptrue`` as stage 1 left it).
        pre: :class:`Pre` of stage 1.
        act: :class:`~.controllers.interface.Actuation` of stage 3.
        exact: The ideal inner loop: attitude and body rates are frozen.
        dx: Output derivative, shape (STATE_SIZE,).

    Returns:
        ``(τ_p, τ_q, τ_r, u_T, Ω)`` applied by the rotors (N·m, N, rad/s).

    """
    prm, opt = inp.prm, inp.opt
    f = act.f
    quat = opt[O.attitude_model] == AttitudeModel.QUATERNION
    sign = prm[P.plant + PLANT_P.omega_sign]
    wrench = plant_rates(
        block_view(x, S.PLANT), pre.trig, pre.axis_plant, f[0], f[1], f[2], f[3], work.ptrue, sign, pre.d, pre.wind,
        quat, exact, block_view(dx, S.PLANT),
    )  # fmt: skip
    for a in range(3):
        dx[S.TD + a] = pre.att.X2[a]
        dx[S.TD + 3 + a] = pre.att.X2dot[a]

    # observers: ū = −g e3 + J1(η2) e3 u_T/m with the measured η2 (η2d for the ideal inner loop)
    nom = block_view(prm, P.nominal)
    bp = block_view(prm, P.observer)
    m_n = nom[PI.m]
    kappa_obs = bp[OBS_P.k_t] / m_n
    ub_axis = pre.axis_cmd
    s_th = act.thrust / m_n
    u_bar = (ub_axis[0] * s_th, ub_axis[1] * s_th, ub_axis[2] * s_th - nom[PI.g])
    obs = opt[O.observer]
    if obs == ObserverKind.II:
        dxi = ii_observer_derivative(bp, kappa_obs, pre.v_hat, u_bar)
        dx[S.OBS], dx[S.OBS + 1], dx[S.OBS + 2] = dxi
        dx[S.OBS + 3], dx[S.OBS + 4], dx[S.OBS + 5] = 0.0, 0.0, 0.0
    elif obs == ObserverKind.LUENBERGER:
        d1, d2 = luenberger_derivative(bp, kappa_obs, x[S.OBS : S.OBS + 6], pre.y, u_bar)
        dx[S.OBS], dx[S.OBS + 1], dx[S.OBS + 2] = d1
        dx[S.OBS + 3], dx[S.OBS + 4], dx[S.OBS + 5] = d2
    else:
        for i in range(S.OBS, S.OBS + OBS_SIZE):
            dx[i] = 0.0
    return wrench


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def log_row(t, x, work, pre, act, wrench, exact, log):
    """Write the log row of docs/model.md, Run directories, except the controller slots (left as they are).

    Args:
        t: Stage time, s.
        x: Joint state.
        work: :class:`LoopWork` (true parameters).
        pre: :class:`Pre`.
        act: :class:`~.controllers.interface.Actuation`.
        wrench: ``(τ_p, τ_q, τ_r, u_T, Ω)`` of :func:`after_inner`.
        exact: The ideal inner loop (the logged attitude is η2d).
        log: Output row, shape (LOG_SIZE,).

    """
    att = pre.att
    log[C.t] = t
    for a in range(3):
        log[C.x + a] = pre.pos[a]
        log[C.vx + a] = pre.vel[a]
        log[C.phi + a] = att.eta_d[a] if exact else pre.eta[a]
        log[C.p + a] = pre.nu[a]
        log[C.x_ref + a] = pre.pos_d[a]
        log[C.vx_ref + a] = pre.vel_d[a]
        log[C.phi_ref + a] = att.eta_d[a]
        log[C.X1_phi + a] = att.X1[a]
        log[C.X2_phi + a] = att.X2[a]
        log[C.x_hat + a] = pre.y_hat[a]
        log[C.vx_hat + a] = pre.v_hat[a]
        log[C.x_meas + a] = pre.y[a]
        log[C.d_p + a] = pre.d[a]
        log[C.wind_x + a] = pre.wind[a]
    tp, tq, tr, thrust_applied, omega_p = wrench
    log[C.thrust] = thrust_applied
    log[C.tau_p] = tp
    log[C.tau_q] = tq
    log[C.tau_r] = tr
    ptrue = work.ptrue
    k_t = ptrue[PI.k]
    f = act.f
    log[C.omega1] = math.sqrt(f[0] / k_t)
    log[C.omega2] = math.sqrt(f[1] / k_t)
    log[C.omega3] = math.sqrt(f[2] / k_t)
    log[C.omega4] = math.sqrt(f[3] / k_t)
    f_cmd = act.f_cmd
    log[C.f1] = f_cmd[0]
    log[C.f2] = f_cmd[1]
    log[C.f3] = f_cmd[2]
    log[C.f4] = f_cmd[3]
    log[C.Omega] = omega_p
    log[C.u3_prime] = pre.u[2]
    for j in range(N_PLANT):
        log[C.m_true + j] = ptrue[j]
    log[C.clipped] = act.clipped


# --------------------------------------------------------------------------- the one wiring
@njit(cache=True, error_model="numpy", _nrt=False)
def closed_loop_rhs(t, t_held, x, inp, work, dx, log, do_log):
    """Joint derivative of the quadrotor closed loop at (t, x).

    Args:
        t: Stage time, s.
        t_held: Left-limit time within the current step for held (sampled) signals, s.
        x: Joint state, shape (STATE_SIZE,).
        inp: :class:`LoopInputs`.
        work: :class:`LoopWork`; with sampled control ``work.hold`` is written when it is not
            active and ``do_log`` is set (the first stage of a step).
        dx: Output derivative, shape (STATE_SIZE,).
        log: Output log row, shape (LOG_SIZE,), written when ``do_log``.
        do_log: Whether to fill ``log``.

    """
    prm = inp.prm
    ctrl = inp.opt[O.controller]
    exact = EXACT_ATTITUDE[ctrl]
    pre = before_inner(t, t_held, x, inp, work, exact)
    g = block_view(prm, P.controller)
    nom = block_view(prm, P.nominal)
    xc = block_view(x, S.CTRL)
    dxc = block_view(dx, S.CTRL)
    tau0, aux = inner_output(ctrl, g, nom, xc, dxc, pre.att)
    act = actuate(inp, work, pre, tau0, GYROSCOPIC[ctrl], do_log)
    wrench = after_inner(x, inp, work, pre, act, exact, dx)
    inner_after_actuation(ctrl, g, nom, xc, dxc, pre.att, aux, act)
    if not do_log:
        return
    log_row(t, x, work, pre, act, wrench, exact, log)
    inner_log(ctrl, xc, aux, block_view(log, C.ctrl0))


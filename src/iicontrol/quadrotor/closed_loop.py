"""The quadrotor closed loop as one compiled right-hand side (SPEC 3.13, DESIGN principle 2).

::

    reference ─► outer PD + extraction (3.3) ─► η2d ─► TD (3.4) ─► inner loop ─► τ
        ▲              ▲ v̂ (true, ζ̂ or x̂2)     │ u_T                         │
        │        observer (3.7) ◄── ū ◄─────────┘                  mixer⁻¹ → f_i (clipped ≥ 0) → plant (3.1)
        └──── y = η1 + noise ◄───────────────────────────────────────────────────────┘

:func:`closed_loop_rhs` evaluates the joint state derivative of plant, tracking
differentiator, inner-loop controller and observer. The plant sees the true,
possibly time-varying parameters; controllers and observers use the nominal ones.
``Ω`` inside the control law is found by fixed-point iteration on the
controller's own (τ, u_T) (SPEC 6.2); the plant computes Ω from the rotor
forces it applies. Held signals (sensor samples, disturbance) are indexed by
``t_held``, the left limit within the current step.
"""

from __future__ import annotations

import math

from numba import njit

from . import layout as L
from ..sim.signals import (
    KEY_ATTITUDE_NOISE,
    KEY_DISTURBANCE,
    KEY_POSITION_NOISE,
    KEY_RATE_NOISE,
    gauss_value,
    held_index,
    standard_normal,
    uniform01,
)
from .adaptive_ii import adaptive_estimates, adaptive_torque, adaptive_update, rate_target_trig
from .adaptive_l1 import l1_derivatives, l1_rate_reference_trig
from .attitude_backstepping import backstepping_torque_trig
from .attitude_ii import ii_desired_body_acceleration_trig, ii_torque_trig
from .attitude_ii_literal import ii_literal_torque
from .differentiator import differentiator_acceleration
from .model import (
    I_CD,
    I_G,
    I_IR,
    I_IX,
    I_IY,
    I_IZ,
    I_K,
    I_KR,
    I_KT,
    I_L,
    I_M,
    euler_from_quaternion,
    euler_rates_trig,
    euler_trig,
    mixer,
    mixer_inverse,
    net_rotor_speed,
    quaternion_derivative,
    rotational_drift,
    rotor_speed_sum,
    thrust_axis_trig,
    translational_acceleration,
)
from .observers import ii_observer_derivative, ii_observer_velocity, luenberger_derivative
from .position import desired_force_direction, extract_attitude, thrust_command_axis
from .references import helix, setpoint, tabulated

NPL = L.N_PLANT
_TRUE = L.P_plant_true
_NOM = L.P_plant_nom
_UA = L.P_unc_amplitude
_UF = L.P_unc_frequency
_UP = L.P_unc_phase
_UR = L.P_unc_relative
_UI = L.P_unc_interval
_UT = L.P_unc_tau

C_IDEAL, C_II, C_LIT, C_BS, C_IIA, C_L1 = 0, 1, 2, 3, 4, 5
GYRO_COMPENSATED = (False, True, True, True, True, False)
#: Controller states each inner loop uses at the start of the CTRL block (the rest keep zero derivative).
CTRL_STATES = (0, 0, 6, 6, 6, 12)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def true_parameters(t, prm, opt, knots, out):
    """Write the plant's true parameters at time ``t`` into ``out`` (length N_PLANT).

    Kinds: 0 none, 1 sine ``A sin(ωt + φ)``, 2 bounded Gaussian process, 3 constant offset;
    relative variations scale the nominal value (``p0 (1 + ·)``), absolute ones add to it.
    """
    for j in range(NPL):
        base = prm[_TRUE + j]
        kind = opt[L.OPT_UNC_KIND + j]
        if kind == 0:
            out[j] = base
            continue
        if kind == 1:
            v = prm[_UA + j] * math.sin(prm[_UF + j] * t + prm[_UP + j])
        elif kind == 2:
            v = gauss_value(t, knots[j], prm[_UI + j], prm[_UT + j])
        else:
            v = prm[_UA + j]
        out[j] = base * (1.0 + v) if prm[_UR + j] != 0.0 else base + v


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def disturbance(t_held, prm, opt):
    """Angular-acceleration disturbance d(t) of (5.45), rad/s² (uniform held, or constant)."""
    kind = opt[L.OPT_DISTURBANCE]
    off = L.P_dist_offset
    d0, d1, d2 = prm[off], prm[off + 1], prm[off + 2]
    if kind == 1:
        b = L.P_dist_bound
        k = held_index(t_held, prm[L.P_dist_hold])
        seed = opt[L.OPT_SEED]
        d0 += prm[b] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 0, k) - 1.0)
        d1 += prm[b + 1] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 1, k) - 1.0)
        d2 += prm[b + 2] * (2.0 * uniform01(seed, KEY_DISTURBANCE, 2, k) - 1.0)
    return d0, d1, d2


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _noise3(seed, key, sigma, k, a0, a1, a2):
    if sigma <= 0.0:
        return a0, a1, a2
    return (
        a0 + sigma * standard_normal(seed, key, 0, k),
        a1 + sigma * standard_normal(seed, key, 1, k),
        a2 + sigma * standard_normal(seed, key, 2, k),
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _analytic_axis(t, offset, amplitude, w, phase):
    """Analytic attitude reference of one axis: ``offset + A sin(wt + phase)`` and its two derivatives."""
    s, c = math.sin(w * t + phase), math.cos(w * t + phase)
    return offset + amplitude * s, amplitude * w * c, -amplitude * w * w * s


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def attitude_of(x, opt):
    """Euler angles (φ, θ, ψ) from the plant block (Euler or quaternion model).

    A quaternion's ZYX angles lie in (−π, π]. φ and ψ are shifted by a multiple of 2π to lie
    within π of the differentiator's X1 (which follows η2d continuously), so that they do not jump
    at ±π and agree with the Euler model (SPEC 6.3); otherwise a yaw reference near ±π makes the
    controller see a 2π error and turn the vehicle round.
    """
    if opt[L.OPT_ATT_MODEL] == 1:
        phi, theta, psi = euler_from_quaternion(x[L.ATT], x[L.ATT + 1], x[L.ATT + 2], x[L.ATT + 3])
        return _unwrap_near(phi, x[L.TD]), theta, _unwrap_near(psi, x[L.TD + 2])
    return x[L.ATT], x[L.ATT + 1], x[L.ATT + 2]


@njit(cache=True, error_model="numpy", _nrt=False)
def _unwrap_near(angle, centre):
    """``angle + 2πk`` with the integer k that puts it within π of ``centre``."""
    return angle - 2.0 * math.pi * math.floor((angle - centre) / (2.0 * math.pi) + 0.5)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def reference_at(t, prm, opt, table, half_dt):
    """(η1d, η̇1d, η̈1d, ψd) of the configured reference."""
    kind = opt[L.OPT_REFERENCE]
    if kind == 0:
        return helix(t, prm)
    if kind == 1:
        return setpoint(t, prm)
    return tabulated(t, table, half_dt)


@njit(cache=True, error_model="numpy", _nrt=False)
def closed_loop_rhs(t, t_held, x, prm, opt, knots, table, half_dt, hold, ptrue, dx, log, do_log):
    """Joint derivative of the quadrotor closed loop at (t, x).

    Args:
        t: Stage time, s.
        t_held: Left-limit time within the current step for held (sampled) signals, s.
        x: Joint state, shape (STATE_SIZE,).
        prm: Parameter vector, shape (PARAM_SIZE,).
        opt: Integer options, shape (OPT_SIZE,).
        knots: Gaussian-process knots, shape (N_PLANT, n_knots, 2).
        table: Tabulated reference on the half-step grid, shape (n, 10).
        half_dt: Half the step, s.
        hold: Held control ``(u_T, τ_p, τ_q, τ_r, active)`` for sampled control; written when
            ``active`` is 0 and ``do_log`` is set.
        ptrue: Scratch array for the true parameters, shape (N_PLANT,).
        dx: Output derivative, shape (STATE_SIZE,).
        log: Output log row, shape (LOG_SIZE,), written when ``do_log``.
        do_log: Whether to fill ``log``.

    """
    ctrl = opt[L.OPT_CONTROLLER]
    obs = opt[L.OPT_OBSERVER]
    seed = opt[L.OPT_SEED]
    true_parameters(t, prm, opt, knots, ptrue)

    # ---------------------------------------------------------------- plant state and measurements
    pos = (x[L.POS], x[L.POS + 1], x[L.POS + 2])
    vel = (x[L.VEL], x[L.VEL + 1], x[L.VEL + 2])
    eta = attitude_of(x, opt)
    trig = euler_trig(eta[0], eta[1], eta[2])  # trigonometry of η2, evaluated once per call
    nu = (x[L.RATE], x[L.RATE + 1], x[L.RATE + 2])
    rate = prm[L.P_sensor_rate]
    k_s = held_index(t_held, 1.0 / rate)
    y = _noise3(seed, KEY_POSITION_NOISE, prm[L.P_sensor_sigma_pos], k_s, pos[0], pos[1], pos[2])
    if prm[L.P_sensor_sigma_att] > 0.0:
        eta_m = _noise3(seed, KEY_ATTITUDE_NOISE, prm[L.P_sensor_sigma_att], k_s, eta[0], eta[1], eta[2])
        trig_m = euler_trig(eta_m[0], eta_m[1], eta_m[2])
    else:
        eta_m = eta
        trig_m = trig
    nu_m = _noise3(seed, KEY_RATE_NOISE, prm[L.P_sensor_sigma_rate], k_s, nu[0], nu[1], nu[2])

    # ---------------------------------------------------------------- observer outputs (SPEC 3.3 inputs)
    m_n = prm[_NOM + I_M]
    kappa_obs = prm[L.P_obs_k_t] / m_n
    if obs == 1:
        v_hat = ii_observer_velocity(prm, x[L.OBS : L.OBS + 3], y)
        y_hat = y
    elif obs == 2:
        y_hat = (x[L.OBS], x[L.OBS + 1], x[L.OBS + 2])
        v_hat = (x[L.OBS + 3], x[L.OBS + 4], x[L.OBS + 5])
    else:
        y_hat = y
        v_hat = vel

    # ---------------------------------------------------------------- outer loop (3.3)
    pos_d, vel_d, acc_d, psi_d = reference_at(t, prm, opt, table, half_dt)
    u0, u1, u2 = desired_force_direction(prm, pos_d, vel_d, acc_d, y_hat, v_hat)
    phi_d, theta_d = extract_attitude(u0, u1, u2, psi_d)
    eta_d = (phi_d, theta_d, psi_d)

    # ---------------------------------------------------------------- attitude reference (3.4)
    X1 = (x[L.TD], x[L.TD + 1], x[L.TD + 2])
    X2 = (x[L.TD + 3], x[L.TD + 4], x[L.TD + 5])
    X2dot = differentiator_acceleration(prm, X1, X2, eta_d)
    if opt[L.OPT_ATT_REF] == 1:
        off, amp = L.P_att_ref_offset, L.P_att_ref_amplitude
        fr, ph = L.P_att_ref_frequency, L.P_att_ref_phase
        e0, r0, a0 = _analytic_axis(t, prm[off], prm[amp], prm[fr], prm[ph])
        e1, r1, a1 = _analytic_axis(t, prm[off + 1], prm[amp + 1], prm[fr + 1], prm[ph + 1])
        e2, r2, a2 = _analytic_axis(t, prm[off + 2], prm[amp + 2], prm[fr + 2], prm[ph + 2])
        eta_d = (e0, e1, e2)
        rate_d = (r0, r1, r2)
        acc_att_d = (a0, a1, a2)
    else:
        rate_d = X2
        acc_att_d = X2dot

    if ctrl == C_IDEAL:
        trig_d = euler_trig(eta_d[0], eta_d[1], eta_d[2])  # η2 := η2d
        axis_cmd = thrust_axis_trig(trig_d)
        axis_plant = axis_cmd
    else:
        axis_cmd = thrust_axis_trig(trig_m)
        axis_plant = axis_cmd if prm[L.P_sensor_sigma_att] <= 0.0 else thrust_axis_trig(trig)
    thrust = thrust_command_axis(prm, axis_cmd, u0, u1, u2)
    if opt[L.OPT_ATT_REF] == 1 and prm[L.P_att_ref_thrust] > 0.0:
        thrust = prm[L.P_att_ref_thrust]

    # ---------------------------------------------------------------- inner loop
    tau0 = (0.0, 0.0, 0.0)
    z_log = (0.0, 0.0, 0.0)
    cross = (0.0, 0.0, 0.0)
    est_kr = (0.0, 0.0, 0.0)
    est_d = (0.0, 0.0, 0.0)
    v_tgt = (0.0, 0.0, 0.0)
    r_ref = (0.0, 0.0, 0.0)
    if ctrl == C_II:
        tau0, z_log = ii_torque_trig(prm, trig_m, eta_m, nu_m, eta_d, rate_d, acc_att_d)
    elif ctrl == C_LIT:
        xs = x[L.CTRL : L.CTRL + 3]
        xd = x[L.CTRL + 3 : L.CTRL + 6]
        tau0, nu_d = ii_literal_torque(prm, nu_m, xs, xd, X1, X2, X2dot)
        dx[L.CTRL], dx[L.CTRL + 1], dx[L.CTRL + 2] = nu_m
        dx[L.CTRL + 3], dx[L.CTRL + 4], dx[L.CTRL + 5] = nu_d
    elif ctrl == C_BS:
        nd = (x[L.CTRL], x[L.CTRL + 1], x[L.CTRL + 2])
        ep = (x[L.CTRL + 3], x[L.CTRL + 4], x[L.CTRL + 5])
        tau0, nd_dot, ep_dot = backstepping_torque_trig(prm, trig_m, eta_m, nu_m, eta_d, rate_d, nd, ep)
        dx[L.CTRL], dx[L.CTRL + 1], dx[L.CTRL + 2] = nd_dot
        dx[L.CTRL + 3], dx[L.CTRL + 4], dx[L.CTRL + 5] = ep_dot
    elif ctrl == C_IIA:
        if opt[L.OPT_TARGET] == 1:
            v_tgt = rate_target_trig(prm, trig_m, eta_m, nu_m, eta_d, rate_d)
        else:
            v_tgt, z_log = ii_desired_body_acceleration_trig(
                prm, trig_m, eta_m, nu_m, eta_d, rate_d, acc_att_d
            )
        ix, iy, iz = prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ]
        p_, q_, r_ = nu_m
        cross = ((iz - iy) * q_ * r_, (ix - iz) * p_ * r_, (iy - ix) * p_ * q_)
        est_kr, est_d = adaptive_estimates(prm, nu_m, x[L.CTRL : L.CTRL + 6])
        tau0 = adaptive_torque(prm, nu_m, v_tgt, cross, est_kr, est_d)
    elif ctrl == C_L1:
        r_ref = l1_rate_reference_trig(prm, trig_m, eta_m, eta_d, rate_d)
        xh_dot, th_dot, sg_dot, u_dot, xt = l1_derivatives(prm, nu_m, x[L.CTRL : L.CTRL + 12], r_ref)
        for a in range(3):
            dx[L.CTRL + a] = xh_dot[a]
            dx[L.CTRL + 3 + a] = th_dot[a]
            dx[L.CTRL + 6 + a] = sg_dot[a]
            dx[L.CTRL + 9 + a] = u_dot[a]
        tau0 = (x[L.CTRL + 9], x[L.CTRL + 10], x[L.CTRL + 11])
        z_log = xt

    # ---------------------------------------------------------------- Ω by fixed-point iteration (SPEC 6.2)
    l_n = prm[_NOM + I_L]
    dy_n = prm[_NOM + I_CD] / prm[_NOM + I_K]
    sign = prm[L.P_omega_sign]
    ir_n = prm[_NOM + I_IR]
    omega_c = 0.0
    gyro = 1.0 if (ctrl == C_II or ctrl == C_LIT or ctrl == C_BS or ctrl == C_IIA) else 0.0
    gq = gyro * ir_n * nu_m[1]
    gp = -gyro * ir_n * nu_m[0]
    # (4.15)⁻¹ is linear: the rotor forces of τ0 + (g_q Ω, g_p Ω, 0) are f0 + Ω fg, so each pass
    # below costs four multiply-adds and four square roots
    f0 = mixer_inverse(tau0[0], tau0[1], tau0[2], thrust, l_n, dy_n)
    fg = mixer_inverse(gq, gp, 0.0, 0.0, l_n, dy_n)
    if gyro != 0.0:
        n_iter = int(prm[L.P_omega_iterations])
        tol = prm[L.P_omega_tolerance]
        # Ω ← s Σ±sqrt(max(f0_i + Ω fg_i, 0)/k) (4.14); iterate on S = sΩ (s = ±1), with
        # a_i = f0_i/k and b_i = s fg_i/k, so that a pass is S ← Σ±sqrt(max(a_i + S b_i, 0))
        inv_k_n = 1.0 / prm[_NOM + I_K]
        sk = sign * inv_k_n
        ga = (f0[0] * inv_k_n, f0[1] * inv_k_n, f0[2] * inv_k_n, f0[3] * inv_k_n)
        gb = (fg[0] * sk, fg[1] * sk, fg[2] * sk, fg[3] * sk)
        s_c = 0.0
        for _ in range(n_iter):
            c = s_c
            s_new = rotor_speed_sum(
                ga[0] + c * gb[0], ga[1] + c * gb[1], ga[2] + c * gb[2], ga[3] + c * gb[3]
            )
            done = abs(s_new - s_c) < tol
            s_c = s_new
            if done:
                break
        omega_c = sign * s_c
    tau = (tau0[0] + gq * omega_c, tau0[1] + gp * omega_c, tau0[2])
    if hold[4] != 0.0:
        thrust = hold[0]
        tau = (hold[1], hold[2], hold[3])
        f_cmd = mixer_inverse(tau[0], tau[1], tau[2], thrust, l_n, dy_n)
    else:
        if do_log:
            hold[0], hold[1], hold[2], hold[3] = thrust, tau[0], tau[1], tau[2]
        w = omega_c
        f_cmd = (f0[0] + w * fg[0], f0[1] + w * fg[1], f0[2] + w * fg[2], f0[3] + w * fg[3])

    # ---------------------------------------------------------------- mixer, rotor clipping, plant (3.1)
    f1, f2, f3, f4 = max(f_cmd[0], 0.0), max(f_cmd[1], 0.0), max(f_cmd[2], 0.0), max(f_cmd[3], 0.0)
    clipped = 1.0 if (f_cmd[0] < 0.0 or f_cmd[1] < 0.0 or f_cmd[2] < 0.0 or f_cmd[3] < 0.0) else 0.0
    l_t = ptrue[I_L]
    dy_t = ptrue[I_CD] / ptrue[I_K]
    tp, tq, tr, thrust_applied = mixer(f1, f2, f3, f4, l_t, dy_t)
    omega_p = net_rotor_speed(f1, f2, f3, f4, ptrue[I_K], sign)
    d = disturbance(t_held, prm, opt)

    ax, ay, az = axis_plant
    acc = translational_acceleration(
        vel[0], vel[1], vel[2], ax, ay, az, thrust_applied, ptrue[I_M], ptrue[I_G], ptrue[I_KT]
    )
    dx[L.POS], dx[L.POS + 1], dx[L.POS + 2] = vel
    dx[L.VEL], dx[L.VEL + 1], dx[L.VEL + 2] = acc
    if ctrl == C_IDEAL:
        for i in range(L.ATT, L.RATE + 3):
            dx[i] = 0.0
    else:
        fx, fy, fz = rotational_drift(
            nu[0], nu[1], nu[2], omega_p, ptrue[I_IX], ptrue[I_IY], ptrue[I_IZ], ptrue[I_IR], ptrue[I_KR]
        )
        dx[L.RATE] = fx + tp / ptrue[I_IX] + d[0]
        dx[L.RATE + 1] = fy + tq / ptrue[I_IY] + d[1]
        dx[L.RATE + 2] = fz + tr / ptrue[I_IZ] + d[2]
        if opt[L.OPT_ATT_MODEL] == 1:
            qd = quaternion_derivative(x[L.ATT], x[L.ATT + 1], x[L.ATT + 2], x[L.ATT + 3], nu[0], nu[1], nu[2])
            dx[L.ATT], dx[L.ATT + 1], dx[L.ATT + 2], dx[L.ATT + 3] = qd
        else:
            er = euler_rates_trig(trig, nu[0], nu[1], nu[2])
            dx[L.ATT], dx[L.ATT + 1], dx[L.ATT + 2] = er
            dx[L.ATT + 3] = 0.0

    # ---------------------------------------------------------------- adaptive law needs the applied torque
    if ctrl == C_IIA:
        fa = mixer(
            max(f_cmd[0], 0.0), max(f_cmd[1], 0.0), max(f_cmd[2], 0.0), max(f_cmd[3], 0.0), l_n, dy_n
        )
        ix, iy, iz = prm[_NOM + I_IX], prm[_NOM + I_IY], prm[_NOM + I_IZ]
        # ĥ = ψ + φᵀ est + τ_applied/I with ψ = I⁻¹(−ν×Iν − I_R(ν×e3)Ω_c)
        h0 = (-cross[0] - ir_n * nu_m[1] * omega_c - est_kr[0] * nu_m[0] + fa[0]) / ix + est_d[0]
        h1 = (-cross[1] + ir_n * nu_m[0] * omega_c - est_kr[1] * nu_m[1] + fa[1]) / iy + est_d[1]
        h2 = (-cross[2] - est_kr[2] * nu_m[2] + fa[2]) / iz + est_d[2]
        upd = adaptive_update(prm, nu_m, (h0, h1, h2))
        for i in range(6):
            dx[L.CTRL + i] = upd[i]
    elif ctrl == C_II or ctrl == C_IDEAL:
        for i in range(L.CTRL, L.CTRL + L.CTRL_SIZE):
            dx[i] = 0.0

    # ---------------------------------------------------------------- tracking differentiator (3.4)
    dx[L.TD], dx[L.TD + 1], dx[L.TD + 2] = X2
    dx[L.TD + 3], dx[L.TD + 4], dx[L.TD + 5] = X2dot

    # ---------------------------------------------------------------- observers (3.7)
    g_n = prm[_NOM + I_G]
    ub_axis = axis_cmd  # J1 e3 of the measured η2 (η2d for the ideal inner loop)
    s_th = thrust / m_n
    u_bar = (ub_axis[0] * s_th, ub_axis[1] * s_th, ub_axis[2] * s_th - g_n)
    if obs == 1:
        dxi = ii_observer_derivative(prm, kappa_obs, v_hat, u_bar)
        dx[L.OBS], dx[L.OBS + 1], dx[L.OBS + 2] = dxi
        dx[L.OBS + 3], dx[L.OBS + 4], dx[L.OBS + 5] = 0.0, 0.0, 0.0
    elif obs == 2:
        d1, d2 = luenberger_derivative(prm, kappa_obs, x[L.OBS : L.OBS + 6], y, u_bar)
        dx[L.OBS], dx[L.OBS + 1], dx[L.OBS + 2] = d1
        dx[L.OBS + 3], dx[L.OBS + 4], dx[L.OBS + 5] = d2
    else:
        for i in range(L.OBS, L.OBS + L.OBS_SIZE):
            dx[i] = 0.0

    if not do_log:
        return
    # ---------------------------------------------------------------- log row
    log[L.C_t] = t
    for a in range(3):
        log[L.C_x + a] = pos[a]
        log[L.C_vx + a] = vel[a]
        log[L.C_phi + a] = eta_d[a] if ctrl == C_IDEAL else eta[a]
        log[L.C_p + a] = nu[a]
        log[L.C_x_ref + a] = pos_d[a]
        log[L.C_vx_ref + a] = vel_d[a]
        log[L.C_phi_ref + a] = eta_d[a]
        log[L.C_X1_phi + a] = X1[a]
        log[L.C_X2_phi + a] = X2[a]
        log[L.C_x_hat + a] = y_hat[a]
        log[L.C_vx_hat + a] = v_hat[a]
        log[L.C_x_meas + a] = y[a]
        log[L.C_d_p + a] = d[a]
    log[L.C_thrust] = thrust_applied
    log[L.C_tau_p] = tp
    log[L.C_tau_q] = tq
    log[L.C_tau_r] = tr
    k_t = ptrue[I_K]
    log[L.C_omega1] = math.sqrt(f1 / k_t)
    log[L.C_omega2] = math.sqrt(f2 / k_t)
    log[L.C_omega3] = math.sqrt(f3 / k_t)
    log[L.C_omega4] = math.sqrt(f4 / k_t)
    log[L.C_f1] = f_cmd[0]
    log[L.C_f2] = f_cmd[1]
    log[L.C_f3] = f_cmd[2]
    log[L.C_f4] = f_cmd[3]
    log[L.C_Omega] = omega_p
    log[L.C_u3_prime] = u2
    base = L.L_CTRL
    for i in range(L.N_CTRL_LOG):
        log[base + i] = 0.0
    if ctrl == C_II:
        for a in range(3):
            log[base + a] = z_log[a]
    elif ctrl == C_LIT or ctrl == C_BS:
        for i in range(6):
            log[base + i] = x[L.CTRL + i]
    elif ctrl == C_IIA:
        for i in range(6):
            log[base + i] = x[L.CTRL + i]
        for a in range(3):
            log[base + 6 + a] = est_kr[a]
            log[base + 9 + a] = est_d[a]
    elif ctrl == C_L1:
        for a in range(3):
            log[base + a] = z_log[a]
            log[base + 3 + a] = x[L.CTRL + 3 + a]
            log[base + 6 + a] = x[L.CTRL + 6 + a]
            log[base + 9 + a] = r_ref[a]
    for j in range(NPL):
        log[L.L_TRUE + j] = ptrue[j]
    log[L.C_clipped] = clipped

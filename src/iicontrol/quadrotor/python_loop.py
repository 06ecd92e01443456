"""Python-controller path: user attitude controllers in a plain-Python fixed-step loop (DESIGN principle 4).

The built-in inner loops are compiled into :func:`~iicontrol.quadrotor.closed_loop.closed_loop_rhs`.
A user's own attitude law enters here instead, through the :class:`AttitudeController`
protocol, which follows python-control's ``updfcn``/``outfcn`` split
(``control/nlsys.py``): ``derivative`` is the state update, ``output`` the torque.
:func:`simulate_python` advances the same joint state as the compiled engine
(plant, tracking differentiator (5.31), observer, and the controller's own state
appended after the engine's blocks) with the same fixed-step Runge-Kutta scheme
(RK4 by default), and reuses the compiled pieces of the loop for everything but
the inner loop: reference (SPEC 3.2), outer PD and attitude extraction (3.3),
differentiator (3.4), observers (3.7), sensor noise, disturbance, uncertainty,
mixer (4.15) with rotor clipping, the Ω fixed point (SPEC 6.2) and the plant
(3.1). Divergence rules (SPEC 6.3), in-loop metrics (6.9) and output columns are
those of the compiled engine, so results are directly comparable; a Python
wrapper of the built-in ``ii`` law reproduces the compiled time series to about
1e-10. It is slower (roughly 10³ steps/s): use it for designs, not sweeps.

Signals passed to the controller (plain tuples of floats):

* ``y`` (:class:`Measurement`): measured attitude ``eta = η2`` (rad, with the configured
  attitude noise), measured body rates ``nu = ν2`` (rad/s) and the net rotor speed
  ``Omega = Ω`` (rad/s) of (4.14).
* ``ref`` (:class:`AttitudeReference`): the desired attitude ``eta_d = η2d`` from the
  outer loop (5.41)-(5.42), and its rate and acceleration from the tracking
  differentiator, ``rate = X2`` and ``acceleration = Ẋ2`` (SPEC 3.4; analytic
  derivatives with ``inner.attitude_reference = "analytic"``); ``filtered = X1``.

``Ω`` depends on the torque through the mixer (an algebraic loop). As in the
compiled engine, it is found by fixed-point iteration on the controller's own
torque: ``output`` is called with ``Omega = 0``, the rotor speeds of the
resulting (τ, u_T) give the next ``Omega``, and so on (at most
``inner.omega_iterations`` passes, until ``|ΔΩ| < inner.omega_tolerance``). So
``output`` must be a pure function, and it must include any gyroscopic
compensation ``I_R (ν2 × e3) Ω`` itself. ``cfg.inner.controller`` is ignored.

Example (a PID law on the Euler angles with the integral as controller state; near hover
``e⃛ + k_d ë + k_p ė + k_i e ≈ 0``, default gains a triple pole at −10 rad/s)::

    import numpy as np
    from iicontrol.api import make_config
    from iicontrol.quadrotor.model import euler_rates
    from iicontrol.quadrotor.python_loop import simulate_python

    class EulerPID:
        '''τ = I_M(η̈2d − K_D ė − K_P e − K_I ∫e) + ν2 × I_M ν2 + I_R(ν2 × e3)Ω + k_r ν2.'''

        state_names = ("int_phi", "int_theta", "int_psi")

        def __init__(self, kp=300.0, kd=30.0, ki=1000.0, inertia=(0.0069, 0.0069, 0.0129),
                     k_r=0.105, I_R=3.36e-5):
            self.kp, self.kd, self.ki, self.k_r, self.I_R = kp, kd, ki, k_r, I_R
            self.inertia = np.asarray(inertia)

        def initial_state(self, x0):
            return np.zeros(3)  # ∫e dt starts at zero

        def _error(self, y, ref):
            e = np.subtract(y.eta, ref.eta_d)
            e_dot = np.subtract(euler_rates(y.eta[0], y.eta[1], *y.nu), ref.rate)
            return e, e_dot

        def output(self, t, xc, y, ref):
            e, e_dot = self._error(y, ref)
            acc = np.asarray(ref.acceleration) - self.kd * e_dot - self.kp * e - self.ki * xc
            nu = np.asarray(y.nu)
            gyro = self.I_R * y.Omega * np.array([nu[1], -nu[0], 0.0])
            return self.inertia * acc + np.cross(nu, self.inertia * nu) + gyro + self.k_r * nu

        def derivative(self, t, xc, y, ref):
            return self._error(y, ref)[0]

    result = simulate_python(make_config("ch5-nominal", "ii", sim__duration=5.0), EulerPID())
    print(result.status, result.metrics["att_err_rms"])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from . import layout as L
from ..errors import ConfigError
from .config import QuadrotorConfig
from ..sim.signals import (
    KEY_ATTITUDE_NOISE,
    KEY_POSITION_NOISE,
    KEY_RATE_NOISE,
    gauss_knots,
    held_index,
)
from ..sim.result import Result
from ..sim.tableau import get_tableau
from .closed_loop import _noise3, attitude_of, disturbance, reference_at, true_parameters
from .differentiator import differentiator_acceleration
from .kernel import accumulate_metrics, divergence_code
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
    euler_rates,
    mixer,
    mixer_inverse,
    net_rotor_speed,
    quaternion_derivative,
    rotational_drift,
    thrust_axis,
    translational_acceleration,
)
from .observers import ii_observer_derivative, ii_observer_velocity, luenberger_derivative
from .position import desired_force_direction, extract_attitude, thrust_command
from .references import Trajectory, tabulate_trajectory
from .simulate import UNCERTAINTY_KEYS, build_element, columns_from_rows, metrics_from_row

__all__ = ["AttitudeController", "AttitudeReference", "Measurement", "simulate_python"]

Vec3 = tuple[float, float, float]
_NOM = L.P_plant_nom
#: Index of the first controller state in the Python joint state (after every engine block).
XC = L.STATE_SIZE


class Measurement(NamedTuple):
    """What the attitude controller measures.

    Attributes:
        eta: Measured Euler angles η2 = (φ, θ, ψ), rad.
        nu: Measured body rates ν2 = (p, q, r), rad/s.
        Omega: Net rotor speed Ω of (4.14), rad/s (current fixed-point iterate, SPEC 6.2).

    """

    eta: Vec3
    nu: Vec3
    Omega: float


class AttitudeReference(NamedTuple):
    """The attitude command and its derivatives.

    Attributes:
        eta_d: Desired attitude η2d of (5.41)-(5.42) (or the analytic reference), rad.
        rate: η̇2d* = X2 of the tracking differentiator (5.31), rad/s.
        acceleration: η̈2d* = Ẋ2, rad/s².
        filtered: The differentiator's X1 (η2d low-pass filtered), rad.

    """

    eta_d: Vec3
    rate: Vec3
    acceleration: Vec3
    filtered: Vec3


@runtime_checkable
class AttitudeController(Protocol):
    """A dynamic attitude controller: state xc, torque output, state derivative (pure functions)."""

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """Return the controller state at t = 0, shape (n_c,) with n_c >= 0, from the plant state.

        Args:
            x0: Initial plant state ``(x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r)``, shape (12,), SI units.

        """
        ...

    def output(self, t: float, xc: np.ndarray, y: Measurement, ref: AttitudeReference) -> Sequence[float]:
        """Body torque τ = (τ_p, τ_q, τ_r) in N·m (before the mixer and rotor clipping)."""
        ...

    def derivative(self, t: float, xc: np.ndarray, y: Measurement, ref: AttitudeReference) -> np.ndarray:
        """ẋc, shape (n_c,)."""
        ...


def _check_controller(controller: object) -> None:
    missing = [
        m for m in ("initial_state", "output", "derivative") if not callable(getattr(controller, m, None))
    ]
    if missing:
        raise ConfigError(
            f"controller: {type(controller).__name__} lacks {', '.join(missing)}; "
            "an AttitudeController needs initial_state(x0), output(t, xc, y, ref), derivative(t, xc, y, ref)"
        )


def uncertainty_knots(prm: np.ndarray, opt: np.ndarray, duration: float) -> np.ndarray:
    """Knots of the bounded Gaussian parameter processes, as the compiled kernel draws them."""
    kinds = [j for j in range(L.N_PLANT) if opt[L.OPT_UNC_KIND + j] == 2]
    n_knots = max([2] + [int(duration / prm[L.P_unc_interval + j]) + 3 for j in kinds])
    knots = np.zeros((L.N_PLANT, n_knots, 2))
    for j in kinds:
        gauss_knots(
            int(opt[L.OPT_SEED]), UNCERTAINTY_KEYS[j], prm[L.P_unc_amplitude + j], prm[L.P_unc_interval + j],
            prm[L.P_unc_tau + j], knots[j],
        )  # fmt: skip
    return knots


class _Loop:
    """The closed loop of SPEC 3.13 with a Python inner loop: right-hand side and log row."""

    def __init__(self, cfg: QuadrotorConfig, controller: AttitudeController, table: np.ndarray | None):
        self.x0, self.prm, self.opt = build_element(cfg)
        if table is not None:
            self.opt[L.OPT_REFERENCE] = 2
            self.table = np.ascontiguousarray(table, dtype=np.float64)
        else:
            self.table = np.zeros((1, 10))
        self.half_dt = 0.5 * cfg.sim.dt
        self.controller = controller
        self.knots = uncertainty_knots(self.prm, self.opt, cfg.sim.duration)
        self.ptrue = np.zeros(L.N_PLANT)
        self.n_c = 0
        self._checked = False

    # ------------------------------------------------------------------ signals ahead of the inner loop
    def signals(self, t: float, t_held: float, x: np.ndarray):
        """Measurements, observer outputs, outer loop and attitude reference at (t, x)."""
        prm, opt = self.prm, self.opt
        true_parameters(t, prm, opt, self.knots, self.ptrue)
        pos = (x[L.POS], x[L.POS + 1], x[L.POS + 2])
        vel = (x[L.VEL], x[L.VEL + 1], x[L.VEL + 2])
        eta = attitude_of(x, opt)
        nu = (x[L.RATE], x[L.RATE + 1], x[L.RATE + 2])
        seed = opt[L.OPT_SEED]
        k_s = held_index(t_held, 1.0 / prm[L.P_sensor_rate])
        y = _noise3(seed, KEY_POSITION_NOISE, prm[L.P_sensor_sigma_pos], k_s, *pos)
        eta_m = _noise3(seed, KEY_ATTITUDE_NOISE, prm[L.P_sensor_sigma_att], k_s, *eta)
        nu_m = _noise3(seed, KEY_RATE_NOISE, prm[L.P_sensor_sigma_rate], k_s, *nu)
        obs = opt[L.OPT_OBSERVER]
        if obs == 1:
            v_hat = ii_observer_velocity(prm, x[L.OBS : L.OBS + 3], y)
            y_hat = y
        elif obs == 2:
            y_hat = (x[L.OBS], x[L.OBS + 1], x[L.OBS + 2])
            v_hat = (x[L.OBS + 3], x[L.OBS + 4], x[L.OBS + 5])
        else:
            y_hat, v_hat = y, vel
        pos_d, vel_d, acc_d, psi_d = reference_at(t, prm, opt, self.table, self.half_dt)
        u = desired_force_direction(prm, pos_d, vel_d, acc_d, y_hat, v_hat)
        phi_d, theta_d = extract_attitude(u[0], u[1], u[2], psi_d)
        eta_d = (phi_d, theta_d, psi_d)
        X1 = (x[L.TD], x[L.TD + 1], x[L.TD + 2])
        X2 = (x[L.TD + 3], x[L.TD + 4], x[L.TD + 5])
        X2dot = differentiator_acceleration(prm, X1, X2, eta_d)
        if opt[L.OPT_ATT_REF] == 1:
            ref_eta, rate_d, acc_att = self._analytic_attitude(t)
        else:
            ref_eta, rate_d, acc_att = eta_d, X2, X2dot
        thrust = thrust_command(prm, eta_m[0], eta_m[1], eta_m[2], u[0], u[1], u[2])
        if opt[L.OPT_ATT_REF] == 1 and prm[L.P_att_ref_thrust] > 0.0:
            thrust = prm[L.P_att_ref_thrust]
        return {
            "pos": pos, "vel": vel, "eta": eta, "nu": nu, "y": y, "eta_m": eta_m, "nu_m": nu_m,
            "y_hat": y_hat, "v_hat": v_hat, "pos_d": pos_d, "vel_d": vel_d, "u": u, "X1": X1, "X2": X2,
            "X2dot": X2dot, "ref": AttitudeReference(ref_eta, rate_d, acc_att, X1), "thrust": thrust,
        }  # fmt: skip

    def _analytic_attitude(self, t: float) -> tuple[Vec3, Vec3, Vec3]:
        """η2d(t) = offset + A sin(ωt + φ) and its analytic derivatives (``inner.attitude_reference``)."""
        prm = self.prm
        e_d, r_d, a_d = [0.0] * 3, [0.0] * 3, [0.0] * 3
        for a in range(3):
            w = prm[L.P_att_ref_frequency + a]
            amp = prm[L.P_att_ref_amplitude + a]
            arg = w * t + prm[L.P_att_ref_phase + a]
            s, c = math.sin(arg), math.cos(arg)
            e_d[a] = prm[L.P_att_ref_offset + a] + amp * s
            r_d[a] = amp * w * c
            a_d[a] = -amp * w * w * s
        return (e_d[0], e_d[1], e_d[2]), (r_d[0], r_d[1], r_d[2]), (a_d[0], a_d[1], a_d[2])

    # ------------------------------------------------------------------ inner loop and Ω fixed point
    def _torque(self, t: float, xc: np.ndarray, sig: dict) -> tuple[Vec3, Measurement]:
        prm = self.prm
        l_n = prm[_NOM + I_L]
        dy_n = prm[_NOM + I_CD] / prm[_NOM + I_K]
        k_n = prm[_NOM + I_K]
        sign = prm[L.P_omega_sign]
        tol = prm[L.P_omega_tolerance]
        thrust, ref = sig["thrust"], sig["ref"]
        eta_m, nu_m = sig["eta_m"], sig["nu_m"]
        omega_c = 0.0
        for _ in range(int(prm[L.P_omega_iterations])):
            tau = self._output(t, xc, Measurement(eta_m, nu_m, omega_c), ref)
            fc = mixer_inverse(tau[0], tau[1], tau[2], thrust, l_n, dy_n)
            omega_new = net_rotor_speed(fc[0], fc[1], fc[2], fc[3], k_n, sign)
            done = abs(omega_new - omega_c) < tol
            omega_c = omega_new
            if done:
                break
        meas = Measurement(eta_m, nu_m, omega_c)
        return self._output(t, xc, meas, ref), meas

    def _output(self, t: float, xc: np.ndarray, y: Measurement, ref: AttitudeReference) -> Vec3:
        tau = self.controller.output(t, xc, y, ref)
        if not self._checked:
            arr = np.asarray(tau, dtype=np.float64)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ConfigError(f"controller.output: must return 3 finite torques (N m), got {tau!r}")
        return (float(tau[0]), float(tau[1]), float(tau[2]))

    def _derivative(self, t: float, xc: np.ndarray, y: Measurement, ref: AttitudeReference) -> np.ndarray:
        dxc = np.asarray(self.controller.derivative(t, xc, y, ref), dtype=np.float64)
        if not self._checked:
            if dxc.shape != (self.n_c,):
                shape = (self.n_c,)
                raise ConfigError(
                    f"controller.derivative: must return shape {shape} as initial_state, got {dxc.shape}"
                )
            self._checked = True
        return dxc

    # ------------------------------------------------------------------ joint right-hand side
    def rhs(
        self, t: float, t_held: float, x: np.ndarray, hold: np.ndarray, log: np.ndarray | None
    ) -> np.ndarray:
        """Joint derivative at (t, x); fills ``log`` (LOG_SIZE,) when given. ``hold`` as in the kernel."""
        prm, opt, ptrue = self.prm, self.opt, self.ptrue
        sig = self.signals(t, t_held, x)
        xc = x[XC:]
        tau, meas = self._torque(t, xc, sig)
        dxc = self._derivative(t, xc, meas, sig["ref"])
        thrust = sig["thrust"]
        if hold[4] != 0.0:
            thrust, tau = hold[0], (hold[1], hold[2], hold[3])
        elif log is not None:
            hold[0], hold[1], hold[2], hold[3] = thrust, tau[0], tau[1], tau[2]
        l_n = prm[_NOM + I_L]
        dy_n = prm[_NOM + I_CD] / prm[_NOM + I_K]
        f_cmd = mixer_inverse(tau[0], tau[1], tau[2], thrust, l_n, dy_n)
        f1, f2, f3, f4 = (max(f, 0.0) for f in f_cmd)
        tp, tq, tr, thrust_applied = mixer(f1, f2, f3, f4, ptrue[I_L], ptrue[I_CD] / ptrue[I_K])
        omega_p = net_rotor_speed(f1, f2, f3, f4, ptrue[I_K], prm[L.P_omega_sign])
        d = disturbance(t_held, prm, opt)
        eta, nu, vel = sig["eta"], sig["nu"], sig["vel"]
        ax, ay, az = thrust_axis(eta[0], eta[1], eta[2])
        acc = translational_acceleration(
            vel[0], vel[1], vel[2], ax, ay, az, thrust_applied, ptrue[I_M], ptrue[I_G], ptrue[I_KT]
        )
        dx = np.zeros_like(x)
        dx[L.POS : L.POS + 3] = vel
        dx[L.VEL : L.VEL + 3] = acc
        drift = rotational_drift(
            nu[0], nu[1], nu[2], omega_p, ptrue[I_IX], ptrue[I_IY], ptrue[I_IZ], ptrue[I_IR], ptrue[I_KR]
        )
        dx[L.RATE] = drift[0] + tp / ptrue[I_IX] + d[0]
        dx[L.RATE + 1] = drift[1] + tq / ptrue[I_IY] + d[1]
        dx[L.RATE + 2] = drift[2] + tr / ptrue[I_IZ] + d[2]
        if opt[L.OPT_ATT_MODEL] == 1:
            a0 = L.ATT
            dx[a0 : a0 + 4] = quaternion_derivative(
                x[a0], x[a0 + 1], x[a0 + 2], x[a0 + 3], nu[0], nu[1], nu[2]
            )
        else:
            dx[L.ATT : L.ATT + 3] = euler_rates(eta[0], eta[1], nu[0], nu[1], nu[2])
        dx[L.TD : L.TD + 3] = sig["X2"]
        dx[L.TD + 3 : L.TD + 6] = sig["X2dot"]
        self._observer_derivative(x, sig, thrust, dx)
        dx[XC:] = dxc
        if log is not None:
            self._log(t, sig, f_cmd, (f1, f2, f3, f4), (tp, tq, tr, thrust_applied), omega_p, d, log)
        return dx

    def _observer_derivative(self, x: np.ndarray, sig: dict, thrust: float, dx: np.ndarray) -> None:
        """ξ̇ (I&I) or the Luenberger derivative, with ū = −g e3 + J1(η2) e3 u_T/m (SPEC 3.7)."""
        prm, obs = self.prm, self.opt[L.OPT_OBSERVER]
        if obs == 0:
            return
        m_n = prm[_NOM + I_M]
        kappa_obs = prm[L.P_obs_k_t] / m_n
        eta_m = sig["eta_m"]
        axis = thrust_axis(eta_m[0], eta_m[1], eta_m[2])
        s = thrust / m_n
        u_bar = (axis[0] * s, axis[1] * s, axis[2] * s - prm[_NOM + I_G])
        if obs == 1:
            dx[L.OBS : L.OBS + 3] = ii_observer_derivative(prm, kappa_obs, sig["v_hat"], u_bar)
        else:
            d1, d2 = luenberger_derivative(prm, kappa_obs, x[L.OBS : L.OBS + 6], sig["y"], u_bar)
            dx[L.OBS : L.OBS + 3] = d1
            dx[L.OBS + 3 : L.OBS + 6] = d2

    def _log(self, t, sig, f_cmd, f_applied, wrench, omega_p, d, log) -> None:
        """Fill the log row of the compiled engine (controller slots left at zero)."""
        log[:] = 0.0
        log[L.C_t] = t
        for a in range(3):
            log[L.C_x + a] = sig["pos"][a]
            log[L.C_vx + a] = sig["vel"][a]
            log[L.C_phi + a] = sig["eta"][a]
            log[L.C_p + a] = sig["nu"][a]
            log[L.C_x_ref + a] = sig["pos_d"][a]
            log[L.C_vx_ref + a] = sig["vel_d"][a]
            log[L.C_phi_ref + a] = sig["ref"].eta_d[a]
            log[L.C_X1_phi + a] = sig["X1"][a]
            log[L.C_X2_phi + a] = sig["X2"][a]
            log[L.C_x_hat + a] = sig["y_hat"][a]
            log[L.C_vx_hat + a] = sig["v_hat"][a]
            log[L.C_x_meas + a] = sig["y"][a]
            log[L.C_d_p + a] = d[a]
        log[L.C_tau_p], log[L.C_tau_q], log[L.C_tau_r], log[L.C_thrust] = wrench
        k = self.ptrue[I_K]
        for i in range(4):
            log[L.C_omega1 + i] = math.sqrt(f_applied[i] / k)
            log[L.C_f1 + i] = f_cmd[i]
        log[L.C_Omega] = omega_p
        log[L.C_u3_prime] = sig["u"][2]
        log[L.L_TRUE : L.L_TRUE + L.N_PLANT] = self.ptrue
        log[L.C_clipped] = 1.0 if min(f_cmd) < 0.0 else 0.0

    # ------------------------------------------------------------------ initial state (SPEC 6.11)
    def initial_state(self) -> np.ndarray:
        """Joint initial state: observers, then X1(0) = η2d(0), X2(0) = 0, then the controller's state."""
        x = self.x0.copy()
        sig = self.signals(0.0, 0.0, x)
        for a in range(3):
            if self.opt[L.OPT_OBSERVER] == 1:
                x[L.OBS + a] = -self.prm[L.P_obs_lambda + a] * sig["y"][a]
            elif self.opt[L.OPT_OBSERVER] == 2:
                x[L.OBS + a] = sig["y"][a]
                x[L.OBS + 3 + a] = 0.0
        sig = self.signals(0.0, 0.0, x)
        for a in range(3):
            x[L.TD + a] = sig["ref"].eta_d[a]
            x[L.TD + 3 + a] = 0.0
        plant = np.concatenate([x[L.POS : L.POS + 6], attitude_of(x, self.opt), x[L.RATE : L.RATE + 3]])
        xc0 = np.atleast_1d(np.asarray(self.controller.initial_state(plant), dtype=np.float64))
        if xc0.ndim != 1 or not np.all(np.isfinite(xc0)):
            raise ConfigError(f"controller.initial_state: must return a finite vector (n_c,), got {xc0!r}")
        self.n_c = xc0.size
        return np.concatenate([x, xc0])


def simulate_python(
    cfg: QuadrotorConfig,
    controller: AttitudeController,
    *,
    trajectory: Trajectory | None = None,
    name: str | None = None,
) -> Result:
    """Simulate ``cfg`` with a user attitude controller in a plain-Python fixed-step loop.

    Args:
        cfg: Validated configuration (``sim``, plant, reference, outer loop, differentiator,
            observer, sensor, uncertainty, disturbance, limits); ``inner.controller`` is ignored,
            ``inner.omega_iterations``/``omega_tolerance`` set the Ω fixed point.
        controller: An :class:`AttitudeController`.
        trajectory: Optional user :class:`~iicontrol.quadrotor.references.Trajectory` instead of
            ``[reference]``.
        name: Result name (default ``cfg.scenario.name``).

    Returns:
        A :class:`~iicontrol.sim.result.Result` with the compiled engine's columns and metrics,
        plus the controller state as columns ``controller.state_names`` (default ``xc0``, ``xc1``, ...).

    Raises:
        ConfigError: If the controller does not implement the protocol or returns bad shapes.

    """
    _check_controller(controller)
    sim = cfg.sim
    n_steps = int(round(sim.duration / sim.dt))
    if abs(n_steps * sim.dt - sim.duration) > 1e-9 * max(1.0, sim.duration):
        raise ConfigError(f"sim.dt: duration {sim.duration} is not a whole number of steps of {sim.dt}")
    table = tabulate_trajectory(trajectory, sim.duration, sim.dt) if trajectory is not None else None
    loop = _Loop(cfg, controller, table)
    tab = get_tableau(sim.integrator)
    x = loop.initial_state()
    n_c = loop.n_c
    names = tuple(getattr(controller, "state_names", ())) or tuple(f"xc{i}" for i in range(n_c))
    if len(names) != n_c:
        raise ConfigError(f"controller.state_names: {len(names)} names for a state of size {n_c}")
    dt, ns = sim.dt, tab.stages
    k = np.zeros((ns, x.size))
    log = np.zeros(L.LOG_SIZE)
    met = np.zeros(L.METRIC_SIZE)
    met[L.M_rotor_force_min], met[L.M_rotor_force_max] = np.inf, -np.inf
    met[L.M_pos_err_max_20_30] = -1.0
    met[L.M_diverged_at] = np.nan
    prev = np.zeros(8)
    hold = np.zeros(5)
    observer = int(loop.opt[L.OPT_OBSERVER])
    rows: list[np.ndarray] = []
    states: list[np.ndarray] = []
    t = 0.0
    for n in range(n_steps + 1):
        t = n * dt
        hold[4] = 0.0
        k[0] = loop.rhs(t, t, x, hold, log)
        e_pos = accumulate_metrics(n, t, dt, log, prev, met, sim.duration, observer)
        code = divergence_code(x, log, loop.prm, e_pos)
        if (n % sim.save_every == 0 or code != 0) and code != 1:
            rows.append(log.copy())
            states.append(x[XC:].copy())
        met[L.M_steps] = n
        if code != 0:
            met[L.M_status] = code
            met[L.M_diverged_at] = t
            break
        if n == n_steps:
            break
        if sim.control == "sampled":
            hold[4] = 1.0
        for s in range(1, ns):
            xs = x + dt * (tab.a[s, :s] @ k[:s])
            k[s] = loop.rhs(t + tab.c[s] * dt, t + tab.c[s] * dt * (1.0 - 1e-6), xs, hold, None)
        x = x + dt * (tab.b @ k)
        if loop.opt[L.OPT_ATT_MODEL] == 1:
            x[L.ATT : L.ATT + 4] /= np.linalg.norm(x[L.ATT : L.ATT + 4])
    met[L.M_t_end] = t
    met[L.M_rows] = len(rows)
    table_rows = np.array(rows) if rows else np.zeros((0, L.LOG_SIZE))
    plain = cfg.model_copy(update={"inner": cfg.inner.model_copy(update={"controller": "ideal"})})
    columns = columns_from_rows(table_rows, plain)
    state_rows = np.array(states) if states else np.zeros((0, n_c))
    for i, col in enumerate(names):
        columns[col] = state_rows[:, i].copy()
    config = cfg.to_dict()
    config.setdefault("extra", {})["python_controller"] = (
        f"{type(controller).__module__}.{type(controller).__name__}"
    )
    return Result(
        name=name or cfg.scenario.name, config=config, columns=columns, metrics=metrics_from_row(met, cfg)
    )

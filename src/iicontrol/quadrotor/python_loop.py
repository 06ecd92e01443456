"""Python-controller path: a user's attitude controller in the engine's closed loop (docs/model.md, Closed-loop wiring).

The built-in inner loops are compiled into :func:`~iicontrol.quadrotor.closed_loop.closed_loop_rhs`.
A user's own attitude law enters here instead, through the :class:`AttitudeController`
protocol, which follows python-control's ``updfcn``/``outfcn`` split
(``control/nlsys.py``): ``derivative`` is the state update, ``output`` the torque.
:func:`simulate_python` advances the engine's joint state (plant, tracking differentiator
(5.31), observer) with the controller's own state appended after it, by the same fixed-step
Runge-Kutta scheme (:mod:`iicontrol.sim.rk`, RK4 by default). Only the inner-loop stage is
the user's: every other stage is the compiled engine's own, called from Python —
:func:`~iicontrol.quadrotor.closed_loop.before_inner` (true parameters, disturbance,
measurement, observer output, reference, outer loop (5.33)-(5.43), differentiator) and
:func:`~iicontrol.quadrotor.closed_loop.after_inner` (sampled hold and rotor clipping of
:mod:`~iicontrol.quadrotor.actuation`, plant (4.10)/(4.14), differentiator and observer
derivatives), the log row, the initial states (docs/model.md, Initial states), the exit rules
(docs/model.md, Exit status) and the in-loop metrics. Results are directly comparable with
the compiled engine's: a Python wrapper of the built-in ``ii`` law reproduces its time series
to 1e-12. It is slower (roughly 10³ steps/s): use it for designs, not sweeps.

Signals passed to the controller (plain tuples of floats):

* ``y`` (:class:`Measurement`): measured attitude ``eta = η2`` (rad, with the configured
  attitude noise), measured body rates ``nu = ν2`` (rad/s) and the net rotor speed
  ``Omega = Ω`` (rad/s) of (4.14).
* ``ref`` (:class:`AttitudeReference`): the desired attitude ``eta_d = η2d`` from the
  outer loop (5.41)-(5.42), and its rate and acceleration from the tracking
  differentiator, ``rate = X2`` and ``acceleration = Ẋ2`` (5.31) (analytic
  derivatives with ``inner.attitude_reference = "analytic"``); ``filtered = X1``.

``Ω`` depends on the torque through the mixer (an algebraic loop, docs/model.md, Net rotor
speed inside the controllers). It is found by fixed-point iteration on the controller's own
torque: ``output`` is called with ``Omega = 0``, the rotor speeds of the resulting (τ, u_T)
give the next ``Omega``, and so on (at most ``inner.omega_iterations`` passes, until
``|ΔΩ| < inner.omega_tolerance``). So ``output`` must be a pure function, and it must include
any gyroscopic compensation ``I_R (ν2 × e3) Ω`` itself. ``cfg.inner.controller`` is ignored.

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

from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from ..errors import ConfigError
from ..sim.result import Result
from ..sim.rk import combine, stage_state
from ..sim.status import ExitStatus
from ..sim.tableau import get_tableau
from .actuation import apply_command, omega_fixed_point_of, rotor_command
from .closed_loop import after_inner, attitude_of, before_inner, log_row, make_inputs, make_work
from .config import QuadrotorConfig
from .controllers.interface import Actuation
from .controllers.registry import Controller
from .kernel import accumulate_metrics, divergence_code, initialise, renormalise_quaternion
from .layout import LOG_SIZE, METRIC_SIZE, POS, RATE, STATE_SIZE, M, O, P, S
from .model import LP as PLANT_P
from .model import AttitudeModel
from .quantities import column_quantities
from .references import ReferenceKind, Trajectory, tabulate_trajectory
from .simulate import METRICS, build_element, columns_from_rows, metrics_from_row

__all__ = ["AttitudeController", "AttitudeReference", "Measurement", "simulate_python"]

Vec3 = tuple[float, float, float]
#: Index of the first controller state in the Python joint state (after every engine block).
XC = STATE_SIZE


class Measurement(NamedTuple):
    """What the attitude controller measures.

    Attributes:
        eta: Measured Euler angles η2 = (φ, θ, ψ), rad.
        nu: Measured body rates ν2 = (p, q, r), rad/s.
        Omega: Net rotor speed Ω of (4.14), rad/s (current fixed-point iterate).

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


class _Loop:
    """The engine's closed loop with the user's controller as its inner-loop stage."""

    def __init__(self, cfg: QuadrotorConfig, controller: AttitudeController, table: np.ndarray | None):
        self.x0, prm, opt = build_element(cfg, table)
        if table is not None:
            opt[O.reference] = ReferenceKind.TABLE
        # the engine's own inner loop is unused: the ideal row (no gains, no states) leaves its block at zero
        opt[O.controller] = Controller.IDEAL
        self.inp = make_inputs(prm, opt, 0.5 * cfg.sim.dt, table)
        self.work = make_work()
        self.nom = prm[P.nominal :]
        self.actuation = prm[P.actuation :]
        self.sign = float(prm[P.plant + PLANT_P.omega_sign])
        self.quaternion = bool(opt[O.attitude_model] == AttitudeModel.QUATERNION)
        self.controller = controller
        self.n_c = 0
        self._checked = False

    # ------------------------------------------------------------------ inner-loop stage: the user's law
    def _torque(self, t: float, xc: np.ndarray, y: Measurement, ref: AttitudeReference, thrust: float):
        """Return the controller's torque and the Ω it was evaluated at (fixed point on its own command)."""
        tau, omega_c = omega_fixed_point_of(
            lambda omega: self._output(t, xc, y._replace(Omega=omega), ref), self.actuation, self.nom, self.sign, thrust
        )
        return tau, y._replace(Omega=omega_c)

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
    def rhs(self, t: float, t_held: float, x: np.ndarray, dx: np.ndarray, log: np.ndarray | None) -> None:
        """Write the joint derivative at (t, x) into ``dx``; fill ``log`` (LOG_SIZE,) when given.

        With ``log`` (the first stage of a step) an inactive sampled hold stores this command.
        """
        inp, work = self.inp, self.work
        pre = before_inner(t, t_held, x, inp, work, False)
        att = pre.att
        ref = AttitudeReference(att.eta_d, att.rate_d, att.acc_d, att.X1)
        xc = x[XC:]
        tau, meas = self._torque(t, xc, Measurement(att.eta, att.nu, 0.0), ref, pre.thrust)
        dxc = self._derivative(t, xc, meas, ref)
        f_cmd = rotor_command(self.nom, pre.thrust, tau)
        held = apply_command(self.nom, work.hold, pre.thrust, tau, f_cmd, log is not None)
        act = Actuation(*held, meas.Omega)
        wrench = after_inner(x, inp, work, pre, act, False, dx)
        dx[S.CTRL : S.OBS] = 0.0
        dx[XC:] = dxc
        if log is not None:
            log_row(t, x, work, pre, act, wrench, False, log)  # the controller slots stay at zero

    # ------------------------------------------------------------------ initial state (docs/model.md, Initial states)
    def initial_state(self) -> np.ndarray:
        """Joint initial state: the engine's rules for its blocks, then the controller's own state."""
        x = self.x0.copy()
        initialise(x, self.inp, self.work, np.zeros(STATE_SIZE), np.zeros(LOG_SIZE))
        eta = attitude_of(x, self.quaternion)
        plant = np.concatenate([x[POS : POS + 6], eta, x[RATE : RATE + 3]])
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
            ``[reference]``; it sets the initial position as in the compiled engine
            (:func:`~iicontrol.quadrotor.simulate.initial_position`).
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
    dt, ns, nx = sim.dt, tab.stages, x.size
    k = np.zeros((ns, nx))
    xs = np.zeros(nx)
    log = np.zeros(LOG_SIZE)
    met = np.zeros(METRIC_SIZE)
    met[M.rotor_force_min], met[M.rotor_force_max] = np.inf, -np.inf
    met[M.pos_err_max_20_30] = -1.0
    met[M.diverged_at] = np.nan
    prev = np.zeros(8)
    hold = loop.work.hold
    prm = loop.inp.prm
    observer = int(loop.inp.opt[O.observer])
    rows: list[np.ndarray] = []
    states: list[np.ndarray] = []
    t = 0.0
    for n in range(n_steps + 1):
        t = n * dt
        hold[4] = 0.0
        loop.rhs(t, t, x, k[0], log)
        e_pos = accumulate_metrics(n, t, dt, log, prev, met, sim.duration, observer)
        code = divergence_code(x, log, prm, e_pos)
        if (n % sim.save_every == 0 or code != ExitStatus.OK) and code != ExitStatus.NON_FINITE:
            rows.append(log.copy())
            states.append(x[XC:].copy())
        met[M.steps] = n
        if code != ExitStatus.OK:
            met[M.status] = code
            met[M.diverged_at] = t
            break
        if n == n_steps:
            break
        if sim.control == "sampled":
            hold[4] = 1.0
        for s in range(1, ns):
            stage_state(x, k, tab.a, s, dt, nx, xs)
            loop.rhs(t + tab.c[s] * dt, t + tab.c[s] * dt * (1.0 - 1e-6), xs, k[s], None)
        combine(x, k, tab.b, dt, nx, xs)
        if loop.quaternion:
            renormalise_quaternion(x)
    met[M.t_end] = t
    met[M.rows] = len(rows)
    table_rows = np.array(rows) if rows else np.zeros((0, LOG_SIZE))
    plain = cfg.model_copy(update={"inner": cfg.inner.model_copy(update={"controller": "ideal"})})
    columns = columns_from_rows(table_rows, plain)
    state_rows = np.array(states) if states else np.zeros((0, n_c))
    for i, col in enumerate(names):
        columns[col] = state_rows[:, i].copy()
    return Result(
        name=name or cfg.scenario.name, config=cfg.to_dict(), columns=columns, metrics=metrics_from_row(met, cfg),
        extras={"python_controller": f"{type(controller).__module__}.{type(controller).__name__}"},
        quantities=column_quantities("ideal") | {q.name: q for q in METRICS},  # the user's states have none
    )

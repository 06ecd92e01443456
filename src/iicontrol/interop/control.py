"""python-control systems of the quadrotor plant and of the compiled closed loop (docs/model.md).

:func:`plant_system` is the open-loop plant of thesis chapter 4 (docs/model.md, Quadrotor plant)
in its 12-state Euler form, with the corrected J2 of (4.5) and the mixer (4.15) with the yaw
lever ``d_y = c_d/k`` (docs/errata.md)::

    states   x y z vx vy vz phi theta psi p q r                 (m, m/s, rad, rad/s)
    inputs   thrust tau_p tau_q tau_r   (N, N·m; default)  or  f1 f2 f3 f4 (N; ``inputs="rotor_forces"``)
    outputs  the state

    η̈1 = −g e3 + J1(η2) e3 u_T/m − (k_t/m) η̇1                                   (4.10)
    η̇2 = J2(η2) ν2,   ν̇2 = I_M⁻¹(−ν2 × I_M ν2 − I_R (ν2 × e3) Ω − k_r ν2 + τ)   (4.5), (4.14)

Thrust and torques are turned into rotor forces by the inverse of (4.15), forces below zero are
clipped (docs/model.md, Rotor mixer), and the plant applies what the rotors produce, exactly as
the compiled engine does: the right-hand side is the engine's own
:func:`~iicontrol.quadrotor.model.plant_rates` (through its numpy wrapper
:func:`~iicontrol.quadrotor.model.plant_derivative`), the inverse mixer
:func:`~iicontrol.quadrotor.actuation.rotor_command`. At
hover (``u_T = m g``, ``τ = 0``) the net rotor speed is ``Ω = 0``, so the linearisation has six
integrators (position, Euler angles), the translational drag poles ``−k_t/m`` and the
rotational drag poles ``−k_r/I_x``, ``−k_r/I_y``, ``−k_r/I_z``.

:func:`closed_loop_system` wraps the compiled joint right-hand side
:func:`iicontrol.quadrotor.closed_loop.closed_loop_rhs` of a scenario configuration (plant,
outer loop, tracking differentiator, inner loop, observer; joint state of
:mod:`iicontrol.quadrotor.layout`) as a system without inputs, so that an adaptive solver
(``control.input_output_response``) can integrate exactly the closed loop that the engine
integrates with fixed-step RK4 (``sim.control = "continuous"``, docs/model.md, Sampled and
continuous control).

python-control is imported when a system is built, not when this module is imported.

Examples:
    >>> import control
    >>> from iicontrol.interop.control import hover_equilibrium, plant_system
    >>> sys = plant_system()
    >>> x_eq, u_eq = hover_equilibrium()
    >>> lin = control.linearize(sys, x_eq, u_eq)     # doctest: +SKIP

"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..quadrotor import layout as L
from ..quadrotor.actuation import rotor_command
from ..quadrotor.closed_loop import LoopInputs
from ..quadrotor.model import plant_derivative
from ..quadrotor.params import PLANT_PARAM_NAMES, QuadrotorParams

__all__ = [
    "PLANT_STATES",
    "THRUST_INPUTS",
    "ROTOR_INPUTS",
    "DEFAULT_CLOSED_LOOP_OUTPUTS",
    "CompiledLoop",
    "as_config",
    "closed_loop_system",
    "compile_closed_loop",
    "hover_equilibrium",
    "joint_state_names",
    "plant_system",
]

#: States of the 12-state Euler form of the plant (the column names of the engine's output).
PLANT_STATES: tuple[str, ...] = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")
#: Inputs of :func:`plant_system` with ``inputs="thrust"``: u_T (N) and τ (N·m).
THRUST_INPUTS: tuple[str, ...] = ("thrust", "tau_p", "tau_q", "tau_r")
#: Inputs of :func:`plant_system` with ``inputs="rotor_forces"`` (N).
ROTOR_INPUTS: tuple[str, ...] = ("f1", "f2", "f3", "f4")
#: Default outputs of :func:`closed_loop_system` (engine column names, :data:`iicontrol.quadrotor.layout.COLUMNS`).
DEFAULT_CLOSED_LOOP_OUTPUTS: tuple[str, ...] = PLANT_STATES + (
    "x_ref", "y_ref", "z_ref", "phi_ref", "theta_ref", "psi_ref", "thrust", "tau_p", "tau_q", "tau_r",
)  # fmt: skip

_OMEGA_SIGNS = {"thesis": 1.0, "physical": -1.0}
_INPUT_KINDS = {"thrust": THRUST_INPUTS, "rotor_forces": ROTOR_INPUTS}


def _as_params(params: QuadrotorParams | Mapping[str, float] | None) -> QuadrotorParams:
    if params is None:
        return QuadrotorParams()
    if isinstance(params, QuadrotorParams):
        return params.validated()
    unknown = set(params) - set(PLANT_PARAM_NAMES)
    if unknown:
        raise ConfigError(
            f"params: unknown plant parameter(s) {', '.join(sorted(unknown))}; allowed: {', '.join(PLANT_PARAM_NAMES)}"
        )
    return QuadrotorParams(**{k: float(v) for k, v in params.items()}).validated()


def _choice(value: str, allowed: Mapping[str, Any], field: str) -> Any:
    try:
        return allowed[value]
    except (KeyError, TypeError):
        raise ConfigError(f"{field}: unknown value {value!r}; allowed: {', '.join(allowed)}") from None


def hover_equilibrium(
    params: QuadrotorParams | Mapping[str, float] | None = None,
    *,
    inputs: str = "thrust",
    position: Sequence[float] = (0.0, 0.0, 0.0),
    yaw: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Hover equilibrium ``(x*, u*)`` of :func:`plant_system`: ``f(x*, u*) = 0``.

    Args:
        params: Plant parameters (default Table 4.1 + k, docs/model.md, Pinned defaults).
        inputs: ``"thrust"`` (``u* = (m g, 0, 0, 0)``) or ``"rotor_forces"`` (``u* = m g/4`` each).
        position: Hover position, m, shape (3,).
        yaw: Hover yaw ψ, rad (any yaw is an equilibrium).

    Returns:
        State, shape (12,), and input, shape (4,).

    """
    p = _as_params(params)
    _choice(inputs, _INPUT_KINDS, "inputs")
    x = np.zeros(12)
    x[0:3] = np.asarray(position, dtype=np.float64)
    x[8] = float(yaw)
    weight = p.m * p.g
    u = np.array([weight, 0.0, 0.0, 0.0]) if inputs == "thrust" else np.full(4, weight / 4.0)
    return x, u


def plant_system(
    params: QuadrotorParams | Mapping[str, float] | None = None,
    *,
    inputs: str = "thrust",
    omega_sign: str = "thesis",
    name: str = "quadrotor",
):
    """Return the quadrotor plant (docs/model.md, Quadrotor plant) as a :class:`control.NonlinearIOSystem`.

    The system's ``params`` are the plant parameters by their :data:`PLANT_PARAM_NAMES`
    (defaults from ``params``); pass ``params={"k_r": 0.2}`` to ``control.linearize`` or
    ``control.input_output_response`` to change them for one call.

    Args:
        params: Plant parameters (default Table 4.1 + k, docs/model.md, Pinned defaults).
        inputs: ``"thrust"``: ``(u_T, τ_p, τ_q, τ_r)`` in N and N·m, mixed to rotor forces by the
            inverse of (4.15); ``"rotor_forces"``: ``(f1, f2, f3, f4)`` in N. Forces below zero
            are clipped.
        omega_sign: Sign convention of the net rotor speed Ω in the gyroscopic term (4.14):
            ``"thesis"`` (default) or ``"physical"`` (docs/model.md, Rotor speeds and the sign of Omega).
        name: System name.

    Returns:
        ``control.NonlinearIOSystem`` with 4 inputs, 12 states and the state as output.

    Raises:
        ConfigError: For an unknown ``inputs`` or ``omega_sign`` or an invalid parameter.

    """
    import control

    p = _as_params(params)
    in_names = _choice(inputs, _INPUT_KINDS, "inputs")
    sign = _choice(omega_sign, _OMEGA_SIGNS, "omega_sign")
    mixed = inputs == "thrust"

    def updfcn(t, x, u, prm):
        pr = QuadrotorParams(*(float(prm[n]) for n in PLANT_PARAM_NAMES))
        forces = rotor_command(pr.to_array(), float(u[0]), (float(u[1]), float(u[2]), float(u[3]))) if mixed else u
        return plant_derivative(x, forces, pr, sign)

    def outfcn(t, x, u, prm):
        return np.array(x, dtype=np.float64)

    return control.NonlinearIOSystem(
        updfcn, outfcn, params=dict(p._asdict()), inputs=list(in_names), outputs=list(PLANT_STATES),
        states=list(PLANT_STATES), name=name,
    )  # fmt: skip


# --------------------------------------------------------------------------- closed loop
def joint_state_names(attitude: str = "euler") -> tuple[str, ...]:
    """Names of the joint closed-loop state of :mod:`iicontrol.quadrotor.layout` (``STATE_SIZE`` entries).

    The state names the blocks declare, in layout order: plant (position, velocity, attitude,
    body rates; the attitude slots named ``phi theta psi att_pad`` for the Euler model,
    ``qw qx qy qz`` for the quaternion model), tracking differentiator ``X1_*``, ``X2_*`` (5.31),
    controller slots ``ctrl0..``, observer slots ``obs0..``.
    """
    att = ("phi", "theta", "psi", "att_pad") if attitude == "euler" else ("qw", "qx", "qy", "qz")
    rename = dict(zip(("att0", "att1", "att2", "att3"), att, strict=True))
    return tuple(rename.get(q.name, q.name) for b in L.BLOCKS for q in b.states)


@dataclass(frozen=True)
class CompiledLoop:
    """The compiled closed loop of one configuration (see ``closed_loop_rhs``).

    Attributes:
        x0: Initial joint state with differentiator, controller and observer states set as the
            engine sets them (docs/model.md, Initial states), shape (STATE_SIZE,).
        inputs: :class:`~iicontrol.quadrotor.closed_loop.LoopInputs`: parameters, options,
            Gaussian-process knots, reference table (unused: the config's reference is built in)
            and half step.

    """

    x0: np.ndarray
    inputs: LoopInputs


def as_config(cfg):
    """Return a validated :class:`~iicontrol.quadrotor.config.QuadrotorConfig` from a config or a mapping.

    ``None`` gives the defaults; a mapping is validated like a scenario file (docs/model.md, Scenario files).

    Raises:
        ConfigError: For an invalid mapping or an object of another type.

    """
    from ..quadrotor.config import QuadrotorConfig, validate_quadrotor

    if cfg is None:
        return QuadrotorConfig()
    if isinstance(cfg, QuadrotorConfig):
        return cfg
    if isinstance(cfg, Mapping):
        return validate_quadrotor(dict(cfg))
    raise ConfigError(f"config: expected a QuadrotorConfig or a mapping, got {type(cfg).__name__}")


def compile_closed_loop(cfg) -> CompiledLoop:
    """Build the compiled inputs and the initial joint state of one configuration.

    Args:
        cfg: A validated :class:`~iicontrol.quadrotor.config.QuadrotorConfig`.

    Raises:
        ConfigError: If ``sim.control`` is ``"sampled"`` (a held control is not a vector field).

    """
    from ..quadrotor.closed_loop import make_inputs, make_work
    from ..quadrotor.kernel import initialise
    from ..quadrotor.simulate import build_element

    if cfg.sim.control != "continuous":
        raise ConfigError(
            f"sim.control: closed_loop_system needs 'continuous' (got {cfg.sim.control!r}); "
            "a sampled control law is not a vector field"
        )
    x0, prm, opt = build_element(cfg)
    inputs = make_inputs(prm, opt, 0.5 * cfg.sim.dt)
    x = x0.copy()
    initialise(x, inputs, make_work(), np.zeros(L.STATE_SIZE), np.zeros(L.LOG_SIZE))
    return CompiledLoop(x, inputs)


def closed_loop_system(
    cfg=None,
    *,
    outputs: Sequence[str] = DEFAULT_CLOSED_LOOP_OUTPUTS,
    name: str = "iicontrol_closed_loop",
):
    """Return the closed loop of a configuration as a :class:`control.NonlinearIOSystem` without inputs.

    The update function is the compiled ``closed_loop_rhs`` (docs/model.md, Closed-loop wiring)
    with the control law evaluated at every solver stage (``sim.control = "continuous"``), so
    ``control.input_output_response`` integrates the same vector field the engine integrates with
    fixed-step RK4. Held signals (sensor samples, the held disturbance of (5.45)) are piecewise
    constant in time; with them, give the solver ``max_step`` no larger than the hold interval.
    Gaussian parameter processes are defined over ``[0, sim.duration]``.

    The initial state the engine uses (differentiator, controller and observer states of
    docs/model.md, Initial states) is the system's attribute ``x0`` (also ``sys.compiled.x0``).

    Args:
        cfg: Validated :class:`~iicontrol.quadrotor.config.QuadrotorConfig`, or a plain mapping
            validated like a scenario file (default: the defaults).
        outputs: Engine column names to output (any of :data:`iicontrol.quadrotor.layout.COLUMNS`).
        name: System name.

    Returns:
        ``control.NonlinearIOSystem`` with 0 inputs, ``STATE_SIZE`` states named by
        :func:`joint_state_names`, and the requested outputs.

    Raises:
        ConfigError: For an unknown output name or ``sim.control = "sampled"``.

    """
    import control

    from ..quadrotor.closed_loop import closed_loop_rhs, make_work

    cfg = as_config(cfg)
    unknown = [o for o in outputs if o not in L.COLUMNS]
    if unknown or not outputs:
        raise ConfigError(
            f"outputs: unknown column(s) {', '.join(unknown) or '(none given)'}; allowed: {', '.join(L.COLUMNS)}"
        )
    loop = compile_closed_loop(cfg)
    idx = np.array([L.COLUMNS.index(o) for o in outputs], dtype=np.int64)
    inp = loop.inputs
    work = make_work()  # work.hold[4] = 0: the control is never held
    log = np.zeros(L.LOG_SIZE)

    def updfcn(t, x, u, params):
        dx = np.empty(L.STATE_SIZE)
        xs = np.ascontiguousarray(x, dtype=np.float64)
        closed_loop_rhs(float(t), float(t), xs, inp, work, dx, log, False)
        return dx

    def outfcn(t, x, u, params):
        dx = np.empty(L.STATE_SIZE)
        xs = np.ascontiguousarray(x, dtype=np.float64)
        closed_loop_rhs(float(t), float(t), xs, inp, work, dx, log, True)
        return log[idx].copy()

    sys = control.NonlinearIOSystem(
        updfcn, outfcn, inputs=0, outputs=list(outputs), states=list(joint_state_names(cfg.plant.attitude)),
        name=name,
    )  # fmt: skip
    sys.compiled = loop
    sys.x0 = loop.x0.copy()
    return sys

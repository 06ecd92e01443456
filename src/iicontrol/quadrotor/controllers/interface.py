"""What a compiled inner-loop controller receives and returns (docs/extending.md).

A controller module declares, beside its law:

* ``GAINS``: its gains record (:class:`~iicontrol.sim.blocks.Param` entries; each becomes a
  key of the ``[inner]`` configuration section, validated by its ``bound``/``choices``);
* ``STATES``: its state names (hence its size; at most ``CTRL_SIZE`` of the layout);
* ``LOGS``: the names of its log slots, in slot order;

and compiled functions (``@njit(cache=True, error_model="numpy", _nrt=False, inline="always")``):

* ``output(g, nom, xc, dxc, att) -> (tau0, aux)`` (required): the body torque without the
  gyroscopic term ``I_R (ν2 × e3) Ω`` (the engine adds it, with Ω from the fixed point, when
  the registry row says ``gyroscopic=True``), and an :data:`Aux` of values kept for the other
  hooks. It writes the derivative of its own states into ``dxc`` when it can;
* ``after_actuation(g, nom, xc, dxc, att, aux, act)`` (optional): for laws whose state
  derivative needs the applied command (:class:`Actuation`);
* ``log(xc, aux, out)`` (optional): writes its log slots ``out[0:len(LOGS)]``;
* ``initial_state(g, nom, xc, eta, nu, X1)`` (optional): writes its states at t = 0
  (default: zero).

A controller without an optional hook is simply left out of that hook's dispatch.

Arguments: ``g`` its gains (a view with the offsets of ``GAINS``), ``nom`` the nominal plant
parameters (:data:`~iicontrol.quadrotor.params.PI`), ``xc``/``dxc`` views of its states and
their derivatives, ``att`` the :class:`AttitudeInputs`.
"""

from __future__ import annotations

from typing import NamedTuple

Vec3 = tuple[float, float, float]
#: Values a controller's ``output`` hands to its other hooks: four 3-tuples of floats.
Aux = tuple[Vec3, Vec3, Vec3, Vec3]
ZERO3 = (0.0, 0.0, 0.0)
ZERO_AUX = (ZERO3, ZERO3, ZERO3, ZERO3)


class AttitudeInputs(NamedTuple):
    """The inner loop's inputs (measured attitude and body rates, and the attitude reference).

    Attributes:
        trig: :func:`~iicontrol.quadrotor.model.euler_trig` of ``eta``.
        eta: Measured Euler angles η2 = (φ, θ, ψ), rad.
        nu: Measured body rates ν2 = (p, q, r), rad/s.
        eta_d: Desired attitude η2d of (5.41)-(5.42) (or the analytic reference), rad.
        rate_d: η̇2d* = X2 of the tracking differentiator (5.31) (or analytic), rad/s.
        acc_d: η̈2d* = Ẋ2 (or analytic), rad/s².
        X1: Differentiator state X1 (η2d low-pass filtered), rad.
        X2: Differentiator state X2, rad/s.
        X2dot: Ẋ2 of (5.31), rad/s².

    """

    trig: tuple[float, float, float, float, float, float, float, float]
    eta: Vec3
    nu: Vec3
    eta_d: Vec3
    rate_d: Vec3
    acc_d: Vec3
    X1: Vec3
    X2: Vec3
    X2dot: Vec3


class Actuation(NamedTuple):
    """The command in force after the Ω fixed point and the sampled hold.

    Attributes:
        thrust: Commanded thrust u_T, N.
        tau: Commanded torque (with the gyroscopic compensation), N·m.
        f_cmd: Its rotor forces before clipping, N.
        f: Rotor forces after clipping at zero, N (what the plant applies).
        clipped: 1.0 when a force was clipped.
        omega_c: The controller's net rotor speed Ω from the fixed point, rad/s.

    """

    thrust: float
    tau: Vec3
    f_cmd: tuple[float, float, float, float]
    f: tuple[float, float, float, float]
    clipped: float
    omega_c: float

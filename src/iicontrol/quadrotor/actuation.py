"""From the controller's (u_T, τ) to the rotor forces the plant applies (docs/model.md, Rotor mixer).

The inner loops that cancel the gyroscopic torque ``I_R (ν2 × e3) Ω`` need the net rotor speed
Ω, which depends on the torque through the inverse mixer (4.15) and (4.14): an algebraic
loop. It is solved by fixed-point iteration on the controller's own command with the nominal
parameters (docs/model.md, Net rotor speed inside the controllers)::

    τ(Ω) = τ0 + (g_q Ω, g_p Ω, 0),   g_q = I_R q,  g_p = −I_R p
    f(Ω) = M⁻¹[τ(Ω); u_T] = f0 + Ω f_g                      (4.15)⁻¹ is linear
    Ω ← s Σ±sqrt(max(f_i(Ω), 0)/k)                           (4.14), at most n passes, until |ΔΩ| < tol

The commanded rotor forces are then clipped at zero; with sampled control (docs/model.md,
Sampled and continuous control) the command of the step's first stage is held.
"""

from __future__ import annotations

from numba import njit

from ..sim.blocks import Block, Param, Quantity
from .model import mixer_inverse, net_rotor_speed, rotor_speed_sum
from .params import PI

ACTUATION = Block(
    "actuation",
    "Ω fixed point, inverse mixer and rotor-force clipping (docs/model.md, Rotor mixer)",
    params=(
        Param("omega_iterations", "-", "passes of the Ω fixed-point iteration", "(4.14)", default=5.0,
              bound="positive"),
        Param("omega_tolerance", "rad/s", "stop when |ΔΩ| is below this", "(4.14)", default=1e-9, bound="positive"),
    ),
    logs=(
        Quantity("thrust", "N", "applied total thrust u_T", "(4.15)"),
        Quantity("tau_p", "N m", "applied torque about body x", "(4.15)"),
        Quantity("tau_q", "N m", "applied torque about body y", "(4.15)"),
        Quantity("tau_r", "N m", "applied torque about body z", "(4.15)"),
        Quantity("omega1", "rad/s", "speed of rotor 1", "(4.14)"),
        Quantity("omega2", "rad/s", "speed of rotor 2", "(4.14)"),
        Quantity("omega3", "rad/s", "speed of rotor 3", "(4.14)"),
        Quantity("omega4", "rad/s", "speed of rotor 4", "(4.14)"),
        Quantity("f1", "N", "commanded force of rotor 1 (before clipping at 0)", "(4.15)"),
        Quantity("f2", "N", "commanded force of rotor 2 (before clipping at 0)", "(4.15)"),
        Quantity("f3", "N", "commanded force of rotor 3 (before clipping at 0)", "(4.15)"),
        Quantity("f4", "N", "commanded force of rotor 4 (before clipping at 0)", "(4.15)"),
        Quantity("Omega", "rad/s", "net rotor speed Ω the plant sees", "(4.14)"),
        Quantity("clipped", "-", "1 when a commanded rotor force was below zero", "(4.15)"),
    ),
)  # fmt: skip
#: Offsets within the actuation parameter view.
LC = ACTUATION.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def omega_fixed_point(cp, nom, sign, thrust, tau0, gyro, nu):
    """Ω of the controller's command and the torque with its gyroscopic compensation.

    Args:
        cp: Actuation parameter view (offsets :data:`LC`).
        nom: Nominal plant parameters (:data:`~iicontrol.quadrotor.params.PI` order).
        sign: Ω sign convention, +1 thesis, −1 physical.
        thrust: Commanded thrust u_T, N.
        tau0: The inner loop's torque without the Ω term, N·m, 3-tuple.
        gyro: 1.0 if the inner loop cancels ``I_R (ν2 × e3) Ω`` (then Ω is iterated), else 0.0.
        nu: Measured body rates, rad/s, 3-tuple.

    Returns:
        ``(τ, f, Ω_c)``: the commanded torque (3-tuple, N·m), its rotor forces ``f0 + Ω_c f_g``
        (4-tuple, N) and the controller's Ω (rad/s, 0 without gyroscopic compensation).

    """
    l_n = nom[PI.l]
    dy_n = nom[PI.c_d] / nom[PI.k]
    ir_n = nom[PI.I_R]
    omega_c = 0.0
    gq = gyro * ir_n * nu[1]
    gp = -gyro * ir_n * nu[0]
    # (4.15)⁻¹ is linear: the rotor forces of τ0 + (g_q Ω, g_p Ω, 0) are f0 + Ω fg, so each pass
    # below costs four multiply-adds and four square roots
    f0 = mixer_inverse(tau0[0], tau0[1], tau0[2], thrust, l_n, dy_n)
    fg = mixer_inverse(gq, gp, 0.0, 0.0, l_n, dy_n)
    if gyro != 0.0:
        n_iter = int(cp[LC.omega_iterations])
        tol = cp[LC.omega_tolerance]
        # Ω ← s Σ±sqrt(max(f0_i + Ω fg_i, 0)/k) (4.14); iterate on S = sΩ (s = ±1), with
        # a_i = f0_i/k and b_i = s fg_i/k, so that a pass is S ← Σ±sqrt(max(a_i + S b_i, 0))
        inv_k_n = 1.0 / nom[PI.k]
        sk = sign * inv_k_n
        ga = (f0[0] * inv_k_n, f0[1] * inv_k_n, f0[2] * inv_k_n, f0[3] * inv_k_n)
        gb = (fg[0] * sk, fg[1] * sk, fg[2] * sk, fg[3] * sk)
        s_c = 0.0
        for _ in range(n_iter):
            c = s_c
            s_new = rotor_speed_sum(ga[0] + c * gb[0], ga[1] + c * gb[1], ga[2] + c * gb[2], ga[3] + c * gb[3])
            done = abs(s_new - s_c) < tol
            s_c = s_new
            if done:
                break
        omega_c = sign * s_c
    tau = (tau0[0] + gq * omega_c, tau0[1] + gp * omega_c, tau0[2])
    w = omega_c
    f_cmd = (f0[0] + w * fg[0], f0[1] + w * fg[1], f0[2] + w * fg[2], f0[3] + w * fg[3])
    return tau, f_cmd, omega_c


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def rotor_command(nom, thrust, tau):
    """Rotor forces of (u_T, τ) by the inverse mixer (4.15) with the nominal parameters, N (4-tuple)."""
    return mixer_inverse(tau[0], tau[1], tau[2], thrust, nom[PI.l], nom[PI.c_d] / nom[PI.k])


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def commanded_speed(nom, sign, f_cmd):
    """Net rotor speed Ω of commanded rotor forces with the nominal k (4.14), rad/s."""
    return net_rotor_speed(f_cmd[0], f_cmd[1], f_cmd[2], f_cmd[3], nom[PI.k], sign)


def omega_fixed_point_of(torque_at, cp, nom, sign, thrust):
    """Solve the Ω fixed point for a torque law given as a Python function of Ω (a user's controller).

    Same iteration as :func:`omega_fixed_point`, for laws whose dependence on Ω is not known to be affine:
    ``Ω ← s Σ±sqrt(max(f_i, 0)/k)`` with ``f = M⁻¹[τ(Ω); u_T]`` (4.14), (4.15), starting at Ω = 0, at most
    ``cp[LC.omega_iterations]`` passes, until ``|ΔΩ| < cp[LC.omega_tolerance]``.

    Args:
        torque_at: Callable ``Ω -> τ`` (3 floats, N·m).
        cp: Actuation parameter view, shape (len(LC),).
        nom: Nominal plant parameters, shape (N_PLANT,).
        sign: Ω sign convention s (+1 thesis, −1 physical).
        thrust: Commanded thrust u_T, N.

    Returns:
        ``(tau, omega_c)``: the torque at the final iterate and that iterate, rad/s.

    """
    tol = cp[LC.omega_tolerance]
    omega_c = 0.0
    for _ in range(int(cp[LC.omega_iterations])):
        omega_new = commanded_speed(nom, sign, rotor_command(nom, thrust, torque_at(omega_c)))
        done = abs(omega_new - omega_c) < tol
        omega_c = omega_new
        if done:
            break
    return torque_at(omega_c), omega_c


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def apply_command(nom, hold, thrust, tau, f_cmd, store):
    """Hold the command for sampled control, then clip the rotor forces at zero (4.15).

    Args:
        nom: Nominal plant parameters.
        hold: ``(u_T, τ_p, τ_q, τ_r, active)``: when ``active`` is non-zero the held command
            replaces this one; otherwise, with ``store``, this command is written into it.
        thrust: Commanded thrust, N.
        tau: Commanded torque, N·m, 3-tuple.
        f_cmd: Rotor forces of (thrust, τ), N, 4-tuple.
        store: Write the command into ``hold`` (at the first stage of a step).

    Returns:
        ``(u_T, τ, f_cmd, f, clipped)``: the command in force (held or not), its rotor forces
        before and after clipping, and 1.0 when a force was clipped.

    """
    if hold[4] != 0.0:
        thrust = hold[0]
        tau = (hold[1], hold[2], hold[3])
        f_cmd = rotor_command(nom, thrust, tau)
    elif store:
        hold[0], hold[1], hold[2], hold[3] = thrust, tau[0], tau[1], tau[2]
    f = (max(f_cmd[0], 0.0), max(f_cmd[1], 0.0), max(f_cmd[2], 0.0), max(f_cmd[3], 0.0))
    clipped = 1.0 if (f_cmd[0] < 0.0 or f_cmd[1] < 0.0 or f_cmd[2] < 0.0 or f_cmd[3] < 0.0) else 0.0
    return thrust, tau, f_cmd, f, clipped

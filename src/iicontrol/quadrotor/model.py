"""Quadrotor rigid-body model, rotations and rotor mixer (thesis ch. 4; docs/model.md, Quadrotor plant).

Equations (corrected as in docs/errata.md, chapter 4)::

    J1(η2) = Rz(ψ) Ry(θ) Rx(φ)                                  (4.3)
    J2(η2) = [[1, sφ tθ, cφ tθ], [0, cφ, −sφ], [0, sφ/cθ, cφ/cθ]]   (4.5), entry (3,2) corrected
    η̈1 = −g e3 + J1(η2) e3 u_T/m − (k_t/m) (η̇1 − w)             (4.10), w: wind (docs/model.md, Wind)
    η̇2 = J2(η2) ν2
    ν̇2 = I_M⁻¹(−ν2 × I_M ν2 − I_R (ν2 × e3) Ω − k_r ν2 + τ) + d(t)  (4.14)
    [τ; u_T] = M f,  M = [[0,l,0,−l],[l,0,−l,0],[d_y,−d_y,d_y,−d_y],[1,1,1,1]]  (4.15), d_y = c_d/k
    Ω_i = sqrt(max(f_i, 0)/k),  Ω = s·(Ω1 − Ω2 + Ω3 − Ω4)      s = +1 thesis, −1 physical

All functions are compiled with numba and work on scalars and tuples, so that
the closed loop allocates nothing per step. Parameter vectors follow
:data:`iicontrol.quadrotor.params.PLANT_PARAM_NAMES`.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from ..sim.blocks import Block, Option, Param, Quantity, choice_names
from .params import PI, PLANT_PARAMS


class AttitudeModel(IntEnum):
    """How the plant block holds the attitude: Euler angles (φ, θ, ψ) or a unit quaternion (w, x, y, z)."""

    EULER = 0
    QUATERNION = 1


#: Position and velocity in the world frame: the first six plant states and log columns.
TRANSLATION = (
    Quantity("x", "m", "position, world x", "(4.10)"),
    Quantity("y", "m", "position, world y", "(4.10)"),
    Quantity("z", "m", "position, world z (up)", "(4.10)"),
    Quantity("vx", "m/s", "velocity, world x", "(4.10)"),
    Quantity("vy", "m/s", "velocity, world y", "(4.10)"),
    Quantity("vz", "m/s", "velocity, world z", "(4.10)"),
)

#: The rigid-body plant of docs/model.md, Quadrotor plant: state, true parameters, options, logged columns.
PLANT = Block(
    "plant",
    "quadrotor rigid body driven by four rotor forces, (4.10), (4.14), (4.15)",
    states=TRANSLATION
    + (
        Quantity("att0", "rad or -", "roll φ (Euler model) or quaternion w", "(4.3)"),
        Quantity("att1", "rad or -", "pitch θ (Euler model) or quaternion x", "(4.3)"),
        Quantity("att2", "rad or -", "yaw ψ (Euler model) or quaternion y", "(4.3)"),
        Quantity("att3", "-", "unused (Euler model, zero derivative) or quaternion z", "(4.3)"),
        Quantity("p", "rad/s", "body rate about body x", "(4.14)"),
        Quantity("q", "rad/s", "body rate about body y", "(4.14)"),
        Quantity("r", "rad/s", "body rate about body z", "(4.14)"),
    ),
    params=PLANT_PARAMS
    + (Param("omega_sign", "-", "sign s of Ω = s(Ω1 − Ω2 + Ω3 − Ω4): +1 thesis, −1 physical", "(4.14)", default=1.0),),
    options=(Option("attitude_model", "attitude representation of the plant state", choice_names(AttitudeModel)),),
    logs=TRANSLATION
    + (
        Quantity("phi", "rad", "roll φ (ZYX Euler angles)", "(4.3)"),
        Quantity("theta", "rad", "pitch θ", "(4.3)"),
        Quantity("psi", "rad", "yaw ψ", "(4.3)"),
        Quantity("p", "rad/s", "body rate about body x", "(4.14)"),
        Quantity("q", "rad/s", "body rate about body y", "(4.14)"),
        Quantity("r", "rad/s", "body rate about body z", "(4.14)"),
    ),
)
#: Offsets of the plant states within the plant block (``X.vx``, ``X.att0``, ``X.p``).
X = PLANT.state_offsets()
#: Offsets within the plant's parameter view (true parameters, then the Ω sign).
LP = PLANT.param_offsets()

# Plant-parameter indices under their former names (derived from :data:`~iicontrol.quadrotor.params.PI`).
I_M, I_G, I_KT, I_KR, I_IX, I_IY, I_IZ = PI.m, PI.g, PI.k_t, PI.k_r, PI.I_x, PI.I_y, PI.I_z
I_L, I_IR, I_K, I_CD = PI.l, PI.I_R, PI.k, PI.c_d


@njit(cache=True, error_model="numpy")
def rotation_matrix(phi, theta, psi):
    """J1(η2) = Rz(ψ)Ry(θ)Rx(φ) of (4.3) as a (3, 3) array (body to world)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    out = np.empty((3, 3))
    out[0, 0] = cp * ct
    out[0, 1] = cp * st * sf - sp * cf
    out[0, 2] = cp * st * cf + sp * sf
    out[1, 0] = sp * ct
    out[1, 1] = sp * st * sf + cp * cf
    out[1, 2] = sp * st * cf - cp * sf
    out[2, 0] = -st
    out[2, 1] = ct * sf
    out[2, 2] = ct * cf
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_trig(phi, theta, psi):
    """Trigonometric values of η2 shared by every function of it: ``(cφ, sφ, cθ, sθ, cψ, sψ, tθ, 1/cθ)``.

    The closed loop evaluates them once per right-hand side and passes the tuple to the
    ``*_trig`` forms below (one source of truth per equation; the angle forms wrap them).
    ``tθ = sθ/cθ`` and the secant replace a ``tan`` call and the divisions by ``cθ``.
    """
    ct, st = math.cos(theta), math.sin(theta)
    sec = 1.0 / ct
    return (math.cos(phi), math.sin(phi), ct, st, math.cos(psi), math.sin(psi), st * sec, sec)


@njit(cache=True, error_model="numpy", _nrt=False)
def thrust_axis_trig(tr):
    """J1(η2) e3 of (4.3) from :func:`euler_trig` values."""
    cf, sf, ct, st, cp, sp = tr[0], tr[1], tr[2], tr[3], tr[4], tr[5]
    return (cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf)


@njit(cache=True, error_model="numpy", _nrt=False)
def thrust_axis(phi, theta, psi):
    """J1(η2) e3, the body z-axis in world coordinates (third column of (4.3))."""
    return thrust_axis_trig(euler_trig(phi, theta, psi))


@njit(cache=True, error_model="numpy")
def euler_rate_matrix(phi, theta):
    """Corrected J2(η2) of (4.5) as a (3, 3) array; η̇2 = J2 ν2."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    out = np.empty((3, 3))
    out[0, 0] = 1.0
    out[0, 1] = sf * tt
    out[0, 2] = cf * tt
    out[1, 0] = 0.0
    out[1, 1] = cf
    out[1, 2] = -sf
    out[2, 0] = 0.0
    out[2, 1] = sf / ct
    out[2, 2] = cf / ct
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rates_trig(tr, p, q, r):
    """η̇2 = J2(η2) ν2 with the corrected J2 of (4.5), from :func:`euler_trig` values."""
    cf, sf, tt, sec = tr[0], tr[1], tr[6], tr[7]
    return (p + sf * tt * q + cf * tt * r, cf * q - sf * r, (sf * q + cf * r) * sec)


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rates(phi, theta, p, q, r):
    """η̇2 = J2(η2) ν2 with the corrected J2 of (4.5)."""
    return euler_rates_trig(euler_trig(phi, theta, 0.0), p, q, r)


@njit(cache=True, error_model="numpy", _nrt=False)
def body_rates_from_euler_rates_trig(tr, a0, a1, a2):
    """ν2 = J2⁻¹(η2) a from :func:`euler_trig` values (see :func:`body_rates_from_euler_rates`)."""
    cf, sf, ct, st = tr[0], tr[1], tr[2], tr[3]
    return (a0 - st * a2, cf * a1 + sf * ct * a2, -sf * a1 + cf * ct * a2)


@njit(cache=True, error_model="numpy", _nrt=False)
def body_rates_from_euler_rates(phi, theta, a0, a1, a2):
    """ν2 = J2⁻¹(η2) a, with J2⁻¹ = [[1, 0, −sθ], [0, cφ, sφcθ], [0, −sφ, cφcθ]]."""
    return body_rates_from_euler_rates_trig(euler_trig(phi, theta, 0.0), a0, a1, a2)


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rate_matrix_dot_times_trig(tr, phid, thetad, p, q, r):
    """J̇2(η2, η̇2) ν2 from :func:`euler_trig` values (see :func:`euler_rate_matrix_dot_times`)."""
    cf, sf, tt, sec = tr[0], tr[1], tr[6], tr[7]
    sec2 = sec * sec
    # d/dphi rows
    r0 = (cf * tt * q - sf * tt * r) * phid + (sf * sec2 * q + cf * sec2 * r) * thetad
    r1 = (-sf * q - cf * r) * phid
    r2 = (cf * sec * q - sf * sec * r) * phid + (sf * tt * sec * q + cf * tt * sec * r) * thetad
    return (r0, r1, r2)


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rate_matrix_dot_times(phi, theta, phid, thetad, p, q, r):
    """J̇2(η2, η̇2) ν2, with J̇2 = (∂J2/∂φ) φ̇ + (∂J2/∂θ) θ̇ (docs/model.md, Quadrotor plant)."""
    return euler_rate_matrix_dot_times_trig(euler_trig(phi, theta, 0.0), phid, thetad, p, q, r)


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rate_matrix_transpose_times_trig(tr, a0, a1, a2):
    """J2(η2)ᵀ a from :func:`euler_trig` values (see :func:`euler_rate_matrix_transpose_times`)."""
    cf, sf, tt, sec = tr[0], tr[1], tr[6], tr[7]
    return (a0, sf * tt * a0 + cf * a1 + sf * sec * a2, cf * tt * a0 - sf * a1 + cf * sec * a2)


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_rate_matrix_transpose_times(phi, theta, a0, a1, a2):
    """J2(η2)ᵀ a (used by backstepping (5.32))."""
    return euler_rate_matrix_transpose_times_trig(euler_trig(phi, theta, 0.0), a0, a1, a2)


@njit(cache=True, error_model="numpy", _nrt=False)
def mixer(f1, f2, f3, f4, arm, d_y):
    """(4.15): rotor forces -> (τ_p, τ_q, τ_r, u_T)."""
    return (arm * (f2 - f4), arm * (f1 - f3), d_y * (f1 - f2 + f3 - f4), f1 + f2 + f3 + f4)


@njit(cache=True, error_model="numpy", _nrt=False)
def mixer_inverse(tau_p, tau_q, tau_r, thrust, arm, d_y):
    """Inverse of (4.15) (docs/model.md, Rotor mixer): (τ, u_T) -> rotor forces (f1, f2, f3, f4), N."""
    a = 0.25 * thrust
    b = tau_r / (4.0 * d_y)
    return (
        a + b + tau_q / (2.0 * arm),
        a - b + tau_p / (2.0 * arm),
        a + b - tau_q / (2.0 * arm),
        a - b - tau_p / (2.0 * arm),
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def rotor_speed(force, k):
    """Ω_i = sqrt(max(f_i, 0)/k), rad/s (docs/model.md, Rotor speeds and the sign of Omega)."""
    return math.sqrt(force / k) if force > 0.0 else 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def net_rotor_speed(f1, f2, f3, f4, k, sign):
    """Ω = sign·(Ω1 − Ω2 + Ω3 − Ω4) of (4.14); sign +1 thesis, −1 physical.

    See docs/model.md, Rotor speeds and the sign of Omega.
    """
    return net_rotor_speed_inv(f1, f2, f3, f4, 1.0 / k, sign)


@njit(cache=True, error_model="numpy", _nrt=False)
def net_rotor_speed_inv(f1, f2, f3, f4, inv_k, sign):
    """:func:`net_rotor_speed` with ``1/k`` given: ``Ω_i = sqrt(max(f_i, 0)·(1/k))``, summed pairwise.

    The closed loop evaluates Ω several times per call (docs/model.md, Net rotor speed inside
    the controllers); a product and a
    balanced sum shorten that dependency chain (same value to rounding).
    """
    return sign * rotor_speed_sum(f1 * inv_k, f2 * inv_k, f3 * inv_k, f4 * inv_k)


@njit(cache=True, error_model="numpy", _nrt=False)
def rotor_speed_sum(g1, g2, g3, g4):
    """``(Ω1 − Ω2) + (Ω3 − Ω4)`` from ``g_i = f_i/k``, ``Ω_i = sqrt(max(g_i, 0))``: (4.14) before the sign."""
    w1 = math.sqrt(g1) if g1 > 0.0 else 0.0
    w2 = math.sqrt(g2) if g2 > 0.0 else 0.0
    w3 = math.sqrt(g3) if g3 > 0.0 else 0.0
    w4 = math.sqrt(g4) if g4 > 0.0 else 0.0
    return (w1 - w2) + (w3 - w4)


@njit(cache=True, error_model="numpy", _nrt=False)
def rotational_drift(p, q, r, Omega, I_x, I_y, I_z, I_R, k_r):
    """F(ν2, Ω) = I_M⁻¹(−ν2 × I_M ν2 − I_R (ν2 × e3) Ω − k_r ν2) of (4.14), rad/s²."""
    return (
        ((I_y - I_z) * q * r - I_R * q * Omega - k_r * p) / I_x,
        ((I_z - I_x) * p * r + I_R * p * Omega - k_r * q) / I_y,
        ((I_x - I_y) * p * q - k_r * r) / I_z,
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def torque_compensation(p, q, r, Omega, I_x, I_y, I_z, I_R, k_r):
    """ν2 × I_M ν2 + I_R (ν2 × e3) Ω + k_r ν2 = −I_M F(ν2, Ω), N·m (the cancelling term of (5.18))."""
    return (
        (I_z - I_y) * q * r + I_R * q * Omega + k_r * p,
        (I_x - I_z) * p * r - I_R * p * Omega + k_r * q,
        (I_y - I_x) * p * q + k_r * r,
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def translational_acceleration(vx, vy, vz, ax_b, ay_b, az_b, thrust, m, g, k_t):
    """η̈1 = −g e3 + (J1 e3) u_T/m − (k_t/m) v of (4.10); (ax_b, ay_b, az_b) = J1 e3.

    ``v = (vx, vy, vz)`` is the velocity relative to the air, η̇1 − w (docs/model.md, Wind).
    """
    s = thrust / m
    kappa = k_t / m
    return (ax_b * s - kappa * vx, ay_b * s - kappa * vy, az_b * s - g - kappa * vz)


# --------------------------------------------------------------------------- quaternions
@njit(cache=True, error_model="numpy", _nrt=False)
def quaternion_from_euler(phi, theta, psi):
    """Return the unit quaternion (w, x, y, z) of the ZYX rotation Rz(ψ)Ry(θ)Rx(φ)."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def euler_from_quaternion(w, x, y, z):
    """ZYX Euler angles (φ, θ, ψ) of a unit quaternion."""
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    s = min(1.0, max(-1.0, s))
    theta = math.asin(s)
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (phi, theta, psi)


@njit(cache=True, error_model="numpy", _nrt=False)
def quaternion_derivative(w, x, y, z, p, q, r):
    """q̇ = ½ q ⊗ (0, ν2) for body rates ν2 = (p, q, r)."""
    return (
        0.5 * (-x * p - y * q - z * r),
        0.5 * (w * p + y * r - z * q),
        0.5 * (w * q - x * r + z * p),
        0.5 * (w * r + x * q - y * p),
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def plant_rates(xp, trig, axis, f1, f2, f3, f4, ptrue, sign, d, wind, quaternion, frozen, dxp):
    """Evaluate the plant right-hand side (docs/model.md, Quadrotor plant): (4.10), (4.14), (4.15).

    The one copy of the rigid-body equations: the compiled closed loop, the numpy reference
    :func:`plant_derivative` and the environments call it.

    Args:
        xp: Plant state (block :data:`PLANT`), shape (>= 13,): position, velocity, attitude
            (Euler angles and a pad, or a quaternion), body rates.
        trig: :func:`euler_trig` of the Euler angles (used by the Euler model).
        axis: Thrust axis J1(η2) e3, 3-tuple.
        f1: Applied force of rotor 1, N (>= 0).
        f2: Applied force of rotor 2, N (>= 0).
        f3: Applied force of rotor 3, N (>= 0).
        f4: Applied force of rotor 4, N (>= 0).
        ptrue: True plant parameters (:data:`~iicontrol.quadrotor.params.PI` order), shape (N_PLANT,).
        sign: Ω sign convention, +1 thesis, −1 physical.
        d: Angular-acceleration disturbance d(t) of (5.45), rad/s², 3-tuple.
        wind: Wind velocity w(t) in the world frame, m/s, 3-tuple: the drag acts on η̇1 − w
            (docs/model.md, Wind).
        quaternion: Whether the attitude block holds a quaternion.
        frozen: Hold attitude and body rates (the ideal inner loop, η2 := η2d).
        dxp: Output derivative, shape (>= 13,).

    Returns:
        ``(τ_p, τ_q, τ_r, u_T, Ω)``: the applied wrench (N·m, N) and net rotor speed (rad/s).

    """
    tp, tq, tr, thrust = mixer(f1, f2, f3, f4, ptrue[PI.l], ptrue[PI.c_d] / ptrue[PI.k])
    omega = net_rotor_speed(f1, f2, f3, f4, ptrue[PI.k], sign)
    vx, vy, vz = xp[X.vx], xp[X.vy], xp[X.vz]
    m, g, k_t = ptrue[PI.m], ptrue[PI.g], ptrue[PI.k_t]
    ax, ay, az = axis
    acc = translational_acceleration(vx - wind[0], vy - wind[1], vz - wind[2], ax, ay, az, thrust, m, g, k_t)
    dxp[X.x], dxp[X.y], dxp[X.z] = vx, vy, vz
    dxp[X.vx], dxp[X.vy], dxp[X.vz] = acc
    if frozen:
        for i in range(X.att0, X.r + 1):
            dxp[i] = 0.0
        return tp, tq, tr, thrust, omega
    p, q, r = xp[X.p], xp[X.q], xp[X.r]
    ix, iy, iz = ptrue[PI.I_x], ptrue[PI.I_y], ptrue[PI.I_z]
    fx, fy, fz = rotational_drift(p, q, r, omega, ix, iy, iz, ptrue[PI.I_R], ptrue[PI.k_r])
    dxp[X.p] = fx + tp / ptrue[PI.I_x] + d[0]
    dxp[X.q] = fy + tq / ptrue[PI.I_y] + d[1]
    dxp[X.r] = fz + tr / ptrue[PI.I_z] + d[2]
    if quaternion:
        qd = quaternion_derivative(xp[X.att0], xp[X.att1], xp[X.att2], xp[X.att3], p, q, r)
        dxp[X.att0], dxp[X.att1], dxp[X.att2], dxp[X.att3] = qd
    else:
        dxp[X.att0], dxp[X.att1], dxp[X.att2] = euler_rates_trig(trig, p, q, r)
        dxp[X.att3] = 0.0
    return tp, tq, tr, thrust, omega


def plant_derivative(
    state, forces, params, omega_sign: float = 1.0, disturbance=(0.0, 0.0, 0.0), wind=(0.0, 0.0, 0.0)
):
    """12-state Euler form of docs/model.md, Quadrotor plant, driven by rotor forces (numpy, wraps :func:`plant_rates`).

    Args:
        state: ``(x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r)``, shape (12,), SI units, rad.
        forces: Rotor forces ``(f1, f2, f3, f4)`` in N, shape (4,); negative values are clipped to 0.
        params: :class:`~iicontrol.quadrotor.params.QuadrotorParams`.
        omega_sign: +1 thesis convention, −1 physical (docs/model.md, Quadrotor plant).
        disturbance: Angular-acceleration disturbance d, rad/s², shape (3,).
        wind: Wind velocity w in the world frame, m/s, shape (3,) (docs/model.md, Wind).

    Returns:
        The state derivative, shape (12,).

    """
    s = np.asarray(state, dtype=np.float64)
    f = np.maximum(np.asarray(forces, dtype=np.float64), 0.0)
    xp = np.zeros(PLANT.n_states)
    xp[X.x : X.att0 + 3] = s[0:9]
    xp[X.p : X.r + 1] = s[9:12]
    trig = euler_trig(s[6], s[7], s[8])
    d = (float(disturbance[0]), float(disturbance[1]), float(disturbance[2]))
    w = (float(wind[0]), float(wind[1]), float(wind[2]))
    dxp = np.empty(PLANT.n_states)
    plant_rates(
        xp, trig, thrust_axis_trig(trig), f[0], f[1], f[2], f[3], params.to_array(), float(omega_sign), d, w,
        False, False, dxp,
    )  # fmt: skip
    return np.concatenate([dxp[X.x : X.att0 + 3], dxp[X.p : X.r + 1]])

"""Bare-PD numba yardstick: the cheapest honest quadrotor closed loop this machine can run.

12 states (position, velocity, Euler angles, body rates), the Table 4.1 rigid body of
(4.10), (4.14) with the corrected J2 (4.5) (docs/model.md#quadrotor-plant) without rotors
(thrust and torques applied directly), a PD position loop on the default helix
(docs/model.md#reference-trajectories) with the attitude extraction (5.41)-(5.42), a PD attitude
loop with the same error dynamics as the I&I law (``γμ``, ``γ+μ``), classical RK4 at a
fixed step, and ``prange`` over the batch. No tracking differentiator, no Ω, no mixer,
no observers, no per-step metrics or logging: it is what ``benchmarks/bench_engine.py``
measures the full engine against (the "fraction of the yardstick" target).

Usage::

    python benchmarks/baseline_pd.py --batch 1 --duration 30 --dt 1e-3
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from numba import njit, prange

from iicontrol.quadrotor.params import QuadrotorParams

_P = QuadrotorParams()  # Table 4.1
M, G, KT, KR, IX, IY, IZ = _P.m, _P.g, _P.k_t, _P.k_r, _P.I_x, _P.I_y, _P.I_z
KP_POS, KD_POS = 4.0, 4.0
KP_ATT, KD_ATT = 160.0, 28.0  # γμ and γ + μ with μ = 8, γ = 20
RADIUS, OMEGA, CLIMB = 1.0, 0.5, 0.1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rhs(t, s, out):
    """Derivative of the 12-state closed loop at (t, s) into ``out``."""
    x, y, z, vx, vy, vz = s[0], s[1], s[2], s[3], s[4], s[5]
    phi, theta, psi, p, q, r = s[6], s[7], s[8], s[9], s[10], s[11]
    c, sn = math.cos(OMEGA * t), math.sin(OMEGA * t)
    kappa = KT / M
    u0 = -RADIUS * OMEGA * OMEGA * c + KD_POS * (-RADIUS * OMEGA * sn - vx) + KP_POS * (RADIUS * c - x) + kappa * vx
    u1 = -RADIUS * OMEGA * OMEGA * sn + KD_POS * (RADIUS * OMEGA * c - vy) + KP_POS * (RADIUS * sn - y) + kappa * vy
    u2 = KD_POS * (CLIMB - vz) + KP_POS * (CLIMB * t - z) + kappa * vz + G
    norm = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    theta_d = math.atan2(u0, u2)
    phi_d = math.asin(-u1 / norm)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    ax, ay, az = cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf
    thrust = M * (ax * u0 + ay * u1 + az * u2)
    tt = st / ct
    out[0], out[1], out[2] = vx, vy, vz
    out[3] = ax * thrust / M - kappa * vx
    out[4] = ay * thrust / M - kappa * vy
    out[5] = az * thrust / M - G - kappa * vz
    out[6] = p + sf * tt * q + cf * tt * r
    out[7] = cf * q - sf * r
    out[8] = (sf * q + cf * r) / ct
    tau_p = IX * (KP_ATT * (phi_d - phi) - KD_ATT * p) - (IY - IZ) * q * r + KR * p
    tau_q = IY * (KP_ATT * (theta_d - theta) - KD_ATT * q) - (IZ - IX) * p * r + KR * q
    tau_r = IZ * (KP_ATT * (0.0 - psi) - KD_ATT * r) - (IX - IY) * p * q + KR * r
    out[9] = ((IY - IZ) * q * r - KR * p + tau_p) / IX
    out[10] = ((IZ - IX) * p * r - KR * q + tau_q) / IY
    out[11] = ((IX - IY) * p * q - KR * r + tau_r) / IZ
    ex, ey, ez = RADIUS * c - x, RADIUS * sn - y, CLIMB * t - z
    return math.sqrt(ex * ex + ey * ey + ez * ez)


@njit(cache=True, error_model="numpy", _nrt=False)
def _run_one(s, k1, k2, k3, k4, w, dt, n_steps):
    """Classical RK4 for ``n_steps``; returns the largest position error at the step points."""
    e_max = 0.0
    for n in range(n_steps):
        t = n * dt
        e = _rhs(t, s, k1)
        e_max = max(e_max, e)
        for i in range(12):
            w[i] = s[i] + 0.5 * dt * k1[i]
        _rhs(t + 0.5 * dt, w, k2)
        for i in range(12):
            w[i] = s[i] + 0.5 * dt * k2[i]
        _rhs(t + 0.5 * dt, w, k3)
        for i in range(12):
            w[i] = s[i] + dt * k3[i]
        _rhs(t + dt, w, k4)
        for i in range(12):
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return e_max


@njit(cache=True, error_model="numpy")
def run_pd_serial(S, dt, n_steps, out):
    """:func:`run_pd` on the calling thread (B = 1: no parallel-region start-up, as in the engine)."""
    for b in range(S.shape[0]):
        work = np.empty((5, 12))
        out[b] = _run_one(S[b], work[0], work[1], work[2], work[3], work[4], dt, n_steps)


@njit(cache=True, parallel=True, error_model="numpy")
def run_pd(S, dt, n_steps, out):
    """Integrate every row of ``S`` (shape (B, 12), changed in place); ``out[b]`` = max position error."""
    for b in prange(S.shape[0]):
        work = np.empty((5, 12))
        out[b] = _run_one(S[b], work[0], work[1], work[2], work[3], work[4], dt, n_steps)


def initial_states(batch: int) -> np.ndarray:
    """Start at (1, 0, 0), at rest and level (the default initial state), shape (B, 12)."""
    S = np.zeros((batch, 12))
    S[:, 0] = 1.0
    return S


def measure(batch: int, duration: float, dt: float, repeats: int = 1) -> dict:
    """Compile, then time ``repeats`` runs; returns the best run's throughput."""
    import numba

    n_steps = int(round(duration / dt))
    runner = run_pd if batch > 1 and numba.get_num_threads() > 1 else run_pd_serial
    t0 = time.perf_counter()
    runner(initial_states(2), dt, 1, np.zeros(2))
    compile_s = time.perf_counter() - t0
    best, cpu = math.inf, math.inf
    err = np.zeros(batch)
    for _ in range(repeats):
        S = initial_states(batch)
        t0, c0 = time.perf_counter(), time.process_time()
        runner(S, dt, n_steps, err)
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return {
        "B": batch,
        "dt": dt,
        "sim_seconds": duration,
        "wall_seconds": best,
        "steps_per_s": n_steps / best,
        "vehicle_steps_per_s": batch * n_steps / best,
        "cpu_seconds": cpu,
        "vehicle_steps_per_cpu_s": batch * n_steps / cpu,
        "compile_s": compile_s,
        "pos_err_max": float(err.max()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=1)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print(json.dumps(measure(a.batch, a.duration, a.dt, a.repeats), indent=2))


if __name__ == "__main__":
    main()

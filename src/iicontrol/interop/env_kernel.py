"""Compiled step of the tracking environments: one call advances every element of a batch.

The single environment (:class:`~iicontrol.interop.gym_env.QuadrotorTrackEnv`) is the batch of
one element of the same code as the vector environment
(:class:`~iicontrol.interop.vector_env.QuadrotorTrackVectorEnv`). Per element the call either
steps (clips the action, maps it to the physical command, integrates ``frame_skip`` steps of
``sim.dt`` with the Runge-Kutta scheme of the config, applies the exit rules, computes the
observation and the reward) or resets (draws the initial offsets, the episode's signal seed,
the randomised plant parameters and the Gaussian-process knots, and computes the first
observation). The physics is the engine's (docs/model.md, Quadrotor plant; Closed-loop wiring):
the signals of :mod:`~iicontrol.quadrotor.uncertainty`, the tracking differentiator (5.31), the
``ii`` inner loop, the Ω fixed point, inverse mixer (4.15) and rotor clipping of
:mod:`~iicontrol.quadrotor.actuation`, :func:`~iicontrol.quadrotor.model.plant_rates` and the
exit rules of :mod:`~iicontrol.quadrotor.limits`.

Randomness comes from the counter-based streams of docs/model.md, Random streams, keyed by the
element's key (the reset seed; ``seed + i`` for element i of a vector environment) and its
episode number, so an element's episodes depend on nothing else: not on the batch size, the
chunking or the number of threads.

Batch data (rows are elements):

* ``F`` (B, :data:`F_SIZE`) float64, columns :data:`EF`: environment state (offsets :data:`E`),
  plant parameter block of the episode, last commanded rotor forces, physical command,
  observation, reward, position error, reference position;
* ``I`` (B, :data:`I_SIZE`) int64, columns :data:`EI`: frame, episode, key, done, status,
  integration steps of the last action, terminated, truncated, and the element's options
  (layout :data:`~iicontrol.quadrotor.layout.O`; ``O.seed`` is the episode's signal seed);
* ``KNOTS`` (B, N_PLANT, n, 2): Gaussian-process knots of the episode.
* ``WKNOTS`` (B, m, 8): Dryden wind-filter knots of the episode (m = 1 without a ``dryden`` wind).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..quadrotor.actuation import apply_command, omega_fixed_point, rotor_command
from ..quadrotor.controllers import ii
from ..quadrotor.controllers.registry import controller_row
from ..quadrotor.differentiator import DIFFERENTIATOR, differentiator_acceleration
from ..quadrotor.layout import OPT_SIZE, O, P
from ..quadrotor.limits import LL, exit_status
from ..quadrotor.model import LP as PLANT_P
from ..quadrotor.model import PLANT, X, euler_trig, plant_rates, thrust_axis_trig
from ..quadrotor.params import N_PLANT
from ..quadrotor.references import reference_at
from ..quadrotor.uncertainty import LU, UncertaintyKind, disturbance, true_parameters
from ..quadrotor.wind import WindKind, fill_wind_knots, wind_velocity
from ..sim.blocks import extent, index
from ..sim.rk import combine, stage_state
from ..sim.signals import gauss_knots, signal_key, splitmix64, standard_normal, uniform01
from ..sim.status import ExitStatus
from ..sim.views import block_view

MODE_TORQUE, MODE_ATTITUDE = 0, 1
#: Joint state of an element: the plant block (Euler model), the differentiator X1, X2 (5.31), ψd.
E = index("EnvState", (("plant", PLANT.n_states), ("td", DIFFERENTIATOR.n_states), ("psi_d", 1)))
N_STATE = E.psi_d + 1
#: Size of the plant parameter block (true parameters and the Ω sign).
N_PLANT_BLOCK = PLANT.n_params
#: Plant-block indices of the 12-state form ``x y z vx vy vz φ θ ψ p q r`` (observation and ``info["state"]``).
PLANT12 = np.array([X.x, X.y, X.z, X.vx, X.vy, X.vz, X.att0, X.att1, X.att2, X.p, X.q, X.r]) + E.plant
#: The attitude mode's inner loop cancels the gyroscopic torque (its registry row).
_II_GYRO = 1.0 if controller_row("ii").gyroscopic else 0.0

_F_FIELDS = (
    ("state", N_STATE), ("plant", N_PLANT_BLOCK), ("forces", 4), ("command", 4), ("obs", 12), ("reward", 1),
    ("error", 1), ("reference", 3),
)  # fmt: skip
#: Float columns of an element (``F``).
EF = index("EnvFloats", _F_FIELDS)
F_SIZE = extent(_F_FIELDS)
_I_FIELDS = (
    ("frame", 1), ("episode", 1), ("key", 1), ("done", 1), ("status", 1), ("steps", 1), ("terminated", 1),
    ("truncated", 1), ("opt", OPT_SIZE),
)  # fmt: skip
#: Integer columns of an element (``I``).
EI = index("EnvInts", _I_FIELDS)
I_SIZE = extent(_I_FIELDS)
_C_FIELDS = (
    ("dt", 1), ("weight", 1), ("max_tilt", 1), ("max_yaw_rate", 1), ("max_torque", 3), ("control_cost", 1),
    ("max_velocity_error", 1), ("max_body_rate", 1), ("position_range", 1), ("attitude_range", 1),
    ("initial", 12), ("sigma", 3), ("obs_high", 12), ("randomize", N_PLANT),
)  # fmt: skip
#: Real settings shared by the elements (``cfg``): action scales, bounds, reset ranges, noise, randomisation.
EC = index("EnvConfig", _C_FIELDS)
C_SIZE = extent(_C_FIELDS)
#: Integer settings (``icfg``): action mode, yaw-rate command, integration steps per action, frames per episode.
EO = index("EnvOptions", (("mode", 1), ("yaw_rate", 1), ("frame_skip", 1), ("n_frames", 1)))
O_SIZE = 4
#: What a call does: step every element and reset the finished ones first (next-step autoreset);
#: reset every element with random initial states; reset every element to ``X12``.
PHASE_STEP, PHASE_RESET, PHASE_RESET_GIVEN = 0, 1, 2
#: Keys (reset seeds) are taken modulo 2**63.
KEY_MASK = (1 << 63) - 1
#: Chunk of consecutive elements per parallel iteration (one scratch set each).
CHUNK = 16
#: Stream keys of the environment's own random draws (docs/model.md, Random streams).
KEY_EPISODE = signal_key("env.episode")
KEY_RESET = signal_key("env.reset")
KEY_RANDOMIZE = signal_key("env.randomize")
KEY_OBSERVATION = signal_key("env.observation")


# --------------------------------------------------------------------------- physics
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def env_rates(t, t_held, s, cmd, mode, yaw_rate, prm, plant, opt, knots, wknots, ptrue, hold, ds, forces):
    """Joint derivative of an element's state at one Runge-Kutta stage; writes ``ds`` (N_STATE,).

    Torque mode applies ``cmd = (u_T, τ)``. Attitude mode runs the ``ii`` inner loop for
    ``η2d = (cmd0, cmd1, ψd)`` behind the tracking differentiator (5.31), with the gyroscopic
    term and Ω from the engine's fixed point, and applies ``u_T = cmd3``. Inlined into
    :func:`advance` (``inline="always"``), its views taken by ``block_view``: together 1.15 to 1.3
    times the physics steps per second of a call with numpy slices
    (``benchmarks/results/throughput_experiments.json``).

    Args:
        t: Stage time, s.
        t_held: Left-limit time within the step for held signals, s.
        s: Element state, shape (N_STATE,) (offsets :data:`E`).
        cmd: Physical command, shape (4,).
        mode: ``MODE_TORQUE`` or ``MODE_ATTITUDE``.
        yaw_rate: Attitude mode: ``cmd2`` is ψ̇d (else ψd).
        prm: Parameter vector (layout :data:`~iicontrol.quadrotor.layout.P`).
        plant: The element's plant parameter block (base of the true parameters), shape (PLANT.n_params,).
        opt: The element's options (layout :data:`~iicontrol.quadrotor.layout.O`).
        knots: Gaussian-process knots, shape (N_PLANT, n, 2).
        wknots: Dryden wind-filter knots (:func:`~iicontrol.quadrotor.wind.fill_wind_knots`), shape (m, 8).
        ptrue: Scratch for the true parameters, shape (N_PLANT,).
        hold: Inactive command hold, zeros of shape (5,).
        ds: Output derivative, shape (N_STATE,).
        forces: Output commanded rotor forces (before clipping), N, shape (4,).

    """
    nom = block_view(prm, P.nominal)
    sign = plant[PLANT_P.omega_sign]
    true_parameters(t, plant, block_view(prm, P.uncertainty), block_view(opt, O.uncertainty_kind), knots, ptrue)
    d = disturbance(t_held, block_view(prm, P.disturbance), opt[O.disturbance], opt[O.seed])
    wind = wind_velocity(t, block_view(prm, P.wind), opt[O.wind], wknots)
    xp = block_view(s, E.plant)
    eta = (xp[X.att0], xp[X.att1], xp[X.att2])
    trig = euler_trig(eta[0], eta[1], eta[2])
    if mode == MODE_TORQUE:
        thrust = cmd[0]
        tau = (cmd[1], cmd[2], cmd[3])
        f_cmd = rotor_command(nom, thrust, tau)
        for i in range(E.td, N_STATE):
            ds[i] = 0.0
    else:
        nu = (xp[X.p], xp[X.q], xp[X.r])
        eta_d = (cmd[0], cmd[1], s[E.psi_d] if yaw_rate else cmd[2])
        X1 = (s[E.td], s[E.td + 1], s[E.td + 2])
        X2 = (s[E.td + 3], s[E.td + 4], s[E.td + 5])
        X2dot = differentiator_acceleration(block_view(prm, P.differentiator), X1, X2, eta_d)
        tau0, _z = ii.torque_trig(block_view(prm, P.controller), nom, trig, eta, nu, eta_d, X2, X2dot)
        thrust = cmd[3]
        tau, f_cmd, _omega_c = omega_fixed_point(block_view(prm, P.actuation), nom, sign, thrust, tau0, _II_GYRO, nu)
        for a in range(3):
            ds[E.td + a] = X2[a]
            ds[E.td + 3 + a] = X2dot[a]
        ds[E.psi_d] = cmd[2] if yaw_rate else 0.0
    for i in range(4):
        forces[i] = f_cmd[i]
    f = apply_command(nom, hold, thrust, tau, f_cmd, False)[3]
    dxp = block_view(ds, E.plant)
    plant_rates(xp, trig, thrust_axis_trig(trig), f[0], f[1], f[2], f[3], ptrue, sign, d, wind, False, False, dxp)


@njit(cache=True, error_model="numpy", _nrt=False)
def step_status(t, s, forces, prm, opt, table, half_dt, cfg):
    """Exit status code after a step: the engine's rules, then the observation box (``STATE_BOUND``).

    The agent commands the attitude, so the engine's ``U'3 <= 0`` rule of the outer loop does not
    apply. Returns the :class:`~iicontrol.sim.status.ExitStatus` value as an int.
    """
    bad = False
    for i in range(N_STATE):
        bad |= not math.isfinite(s[i])
    pos_d, vel_d, _acc, _psi = reference_at(t, block_view(prm, P.reference), opt[O.reference], table, half_dt)
    e2 = 0.0
    for a in range(3):
        e2 += (s[E.plant + X.x + a] - pos_d[a]) ** 2
    over = False
    for i in range(4):
        over |= forces[i] > prm[P.run + LL.limit_rotor_force]
    code = exit_status(bad, over, s[E.plant + X.att1], math.sqrt(e2), 1.0, block_view(prm, P.run))
    if code != ExitStatus.OK:
        return code.value
    for a in range(3):
        if (
            abs(s[E.plant + X.vx + a] - vel_d[a]) > cfg[EC.max_velocity_error]
            or abs(s[E.plant + X.p + a]) > cfg[EC.max_body_rate]
        ):
            return ExitStatus.STATE_BOUND.value
    return ExitStatus.OK.value


@njit(cache=True, error_model="numpy", _nrt=False)
def advance(t0, n, f, opt, knots, wknots, prm, cfg, mode, yaw_rate, table, A, bw, cc, k, xs, scratch):
    """Advance an element's state ``f[EF.state:]`` in place by up to ``n`` steps of ``dt`` with its command held.

    Args:
        t0: Time of the state, s.
        n: Number of steps.
        f: The element's float row (columns :data:`EF`); the commanded rotor forces of the last
            step's first stage are written to ``f[EF.forces:]``.
        opt: The element's options.
        knots: The element's knots, shape (N_PLANT, n, 2).
        wknots: The element's wind-filter knots, shape (m, 8).
        prm: Parameter vector.
        cfg: Real settings (offsets :data:`EC`).
        mode: ``MODE_TORQUE`` or ``MODE_ATTITUDE``.
        yaw_rate: Attitude mode: ``cmd2`` is ψ̇d.
        table: Reference table (unused by the built-in references), shape (m, 10).
        A: Butcher matrix, shape (stages, stages).
        bw: Butcher weights, shape (stages,).
        cc: Butcher nodes, shape (stages,).
        k: Stage-derivative scratch, shape (stages, N_STATE).
        xs: Stage-state scratch, shape (N_STATE,).
        scratch: Scratch, shape (9 + N_PLANT,): stage rotor forces, inactive hold, true parameters.

    Returns:
        ``(steps taken, exit status code)``; the state is kept at the step where the run diverged.

    """
    dt = cfg[EC.dt]
    half_dt = 0.5 * dt
    s = f[EF.state : EF.state + N_STATE]
    cmd = f[EF.command : EF.command + 4]
    plant = f[EF.plant : EF.plant + N_PLANT_BLOCK]
    forces = f[EF.forces : EF.forces + 4]
    stage_forces = scratch[0:4]
    hold = scratch[4:9]  # never active: the agent's command is the control
    ptrue = scratch[9:]
    ns = bw.shape[0]
    for step in range(n):
        t = t0 + step * dt
        env_rates(t, t, s, cmd, mode, yaw_rate, prm, plant, opt, knots, wknots, ptrue, hold, k[0], forces)
        for st in range(1, ns):
            stage_state(s, k, A, st, dt, N_STATE, xs)
            t_held = t + cc[st] * dt * (1.0 - 1e-6)  # left limit for held signals, as the engine
            env_rates(
                t + cc[st] * dt, t_held, xs, cmd, mode, yaw_rate, prm, plant, opt, knots, wknots, ptrue, hold,
                k[st], stage_forces,
            )  # fmt: skip
        combine(s, k, bw, dt, N_STATE, xs)
        code = step_status(t + dt, s, forces, prm, opt, table, half_dt, cfg)
        if code != ExitStatus.OK:
            return step + 1, code
    return n, ExitStatus.OK.value


# --------------------------------------------------------------------------- observation, reset, step
@njit(cache=True, error_model="numpy", _nrt=False)
def _wrap(angle):
    """Angle wrapped to [−π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, error_model="numpy", _nrt=False)
def observe(t, frame, f, opt, prm, cfg, table):
    """Write the observation (and η1d) at time ``t`` into ``f``; return the noise-free position error, m.

    Observation ``(η1 − η1d, η̇1 − η̇1d, φ, θ, ψ, p, q, r)`` with φ and ψ wrapped to [−π, π), plus
    Gaussian noise of ``sensor.*_sigma`` (stream ``env.observation`` of the episode's seed, sample
    index ``frame``); NaN becomes 0 and every entry is clipped to the observation box.
    """
    s = block_view(f, EF.state)
    pos_d, vel_d, _acc, _psi = reference_at(t, block_view(prm, P.reference), opt[O.reference], table, 0.5 * cfg[EC.dt])
    o = f[EF.obs : EF.obs + 12]
    e2 = 0.0
    for a in range(3):
        f[EF.reference + a] = pos_d[a]
        e = s[E.plant + X.x + a] - pos_d[a]
        e2 += e * e
        o[a] = e
        o[3 + a] = s[E.plant + X.vx + a] - vel_d[a]
        o[9 + a] = s[E.plant + X.p + a]
    o[6] = _wrap(s[E.plant + X.att0])
    o[7] = s[E.plant + X.att1]
    o[8] = _wrap(s[E.plant + X.att2])
    seed = opt[O.seed]
    for group in range(3):
        sigma = cfg[EC.sigma + group]
        if sigma > 0.0:
            start = (0, 6, 9)[group]
            for a in range(3):
                o[start + a] += sigma * standard_normal(seed, KEY_OBSERVATION, start + a, frame)
    for j in range(12):
        v = o[j]
        if math.isnan(v):
            v = 0.0
        high = cfg[EC.obs_high + j]
        o[j] = min(max(v, -high), high)
    return math.sqrt(e2)


@njit(cache=True, error_model="numpy", _nrt=False)
def episode_seed(key, episode):
    """Signal seed (31 bits) of episode ``episode`` of the element with key ``key``."""
    h = splitmix64(np.uint64(key) ^ (np.uint64(KEY_EPISODE) << np.uint64(32)))
    h = splitmix64(h ^ np.uint64(episode))
    return np.int64(h >> np.uint64(33))


@njit(cache=True, error_model="numpy", _nrt=False)
def reset_element(f, iv, knots, wknots, x12, given, prm, plant_base, opt0, ukeys, cfg, table):
    """Start an element's episode number ``iv[EI.episode]``; ``x12`` is used when ``given``.

    Draws, from the episode's seed: the initial offsets (uniform in ``±position_range`` and
    ``±attitude_range``), the randomised plant parameters ``p0 (1 + w u)`` with ``u`` uniform in
    [−1, 1] and ``w = randomize[p]``, the knots of the ``gauss`` parameter processes and those of
    a ``dryden`` wind (``wknots``, left at zero for the other kinds, which need none).
    """
    seed = episode_seed(iv[EI.key], iv[EI.episode])
    for j in range(OPT_SIZE):
        iv[EI.opt + j] = opt0[j]
    opt = iv[EI.opt :]
    opt[O.seed] = seed
    for j in range(N_PLANT_BLOCK):
        value = plant_base[j]
        if j < N_PLANT and cfg[EC.randomize + j] > 0.0:
            value *= 1.0 + cfg[EC.randomize + j] * (2.0 * uniform01(seed, KEY_RANDOMIZE, j, 0) - 1.0)
        f[EF.plant + j] = value
    up = prm[P.uncertainty :]
    for j in range(N_PLANT):
        if opt[O.uncertainty_kind + j] == UncertaintyKind.GAUSS:
            gauss_knots(seed, ukeys[j], up[LU.amplitude + j], up[LU.interval + j], up[LU.tau + j], knots[j])
        else:
            for m in range(knots.shape[1]):
                knots[j, m, 0] = 0.0
                knots[j, m, 1] = 0.0
    if opt[O.wind] == WindKind.DRYDEN:
        fill_wind_knots(prm[P.wind :], seed, wknots)
    s = f[EF.state : EF.state + N_STATE]
    for i in range(N_STATE):
        s[i] = 0.0
    for group in range(4):  # position, velocity, attitude, body rates
        start = (E.plant + X.x, E.plant + X.vx, E.plant + X.att0, E.plant + X.p)[group]
        for a in range(3):
            j = 3 * group + a
            if given:
                value = x12[j]
            else:
                value = cfg[EC.initial + j]
                if group == 0:
                    value += (2.0 * uniform01(seed, KEY_RESET, j, 0) - 1.0) * cfg[EC.position_range]
                elif group == 2:
                    value += (2.0 * uniform01(seed, KEY_RESET, j, 0) - 1.0) * cfg[EC.attitude_range]
            s[start + a] = value
    for a in range(3):
        s[E.td + a] = s[E.plant + X.att0 + a]  # differentiator starts at the current attitude, X2(0) = 0
    s[E.psi_d] = s[E.plant + X.att2]  # yaw command starts at the current yaw
    for i in range(4):
        f[EF.forces + i] = 0.25 * cfg[EC.weight]
        f[EF.command + i] = 0.0
    iv[EI.frame] = 0
    iv[EI.done] = 0
    iv[EI.status] = ExitStatus.OK.value
    iv[EI.steps] = 0
    iv[EI.terminated] = 0
    iv[EI.truncated] = 0
    f[EF.reward] = 0.0
    f[EF.error] = observe(0.0, iv[EI.frame], f, opt, prm, cfg, table)  # a run-time frame: one specialisation


@njit(cache=True, error_model="numpy", _nrt=False)
def step_element(a_in, f, iv, knots, wknots, prm, cfg, icfg, table, A, bw, cc, k, xs, scratch):
    """Apply the action ``a_in`` (shape (4,), clipped to [−1, 1]) to one element for one frame.

    The reward is ``−‖η1 − η1d‖₂ − control_cost·‖a‖²`` after the frame (``−limit_position_error``
    when the error is not finite); the element is terminated on an exit status other than OK and
    truncated after ``n_frames`` frames.
    """
    a0 = min(max(a_in[0], -1.0), 1.0)
    a1 = min(max(a_in[1], -1.0), 1.0)
    a2 = min(max(a_in[2], -1.0), 1.0)
    a3 = min(max(a_in[3], -1.0), 1.0)
    mode = icfg[EO.mode]
    yaw_rate = icfg[EO.yaw_rate] != 0
    cmd = f[EF.command : EF.command + 4]
    weight = cfg[EC.weight]
    if mode == MODE_TORQUE:
        cmd[0] = weight * (1.0 + a0)
        cmd[1] = cfg[EC.max_torque] * a1
        cmd[2] = cfg[EC.max_torque + 1] * a2
        cmd[3] = cfg[EC.max_torque + 2] * a3
    else:
        cmd[0] = cfg[EC.max_tilt] * a0
        cmd[1] = cfg[EC.max_tilt] * a1
        cmd[2] = cfg[EC.max_yaw_rate] * a2 if yaw_rate else math.pi * a2
        cmd[3] = weight * (1.0 + a3)
    skip = icfg[EO.frame_skip]
    dt = cfg[EC.dt]
    frame = iv[EI.frame]
    opt = block_view(iv, EI.opt)
    steps, code = advance(frame * skip * dt, skip, f, opt, knots, wknots, prm, cfg, mode, yaw_rate, table, A, bw,
                          cc, k, xs, scratch)  # fmt: skip
    frame += 1
    iv[EI.frame] = frame
    err = observe(frame * skip * dt, frame, f, opt, prm, cfg, table)
    terminated = code != ExitStatus.OK.value
    truncated = (not terminated) and frame >= icfg[EO.n_frames]
    if math.isfinite(err):
        reward = -err - cfg[EC.control_cost] * (a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3)
    else:
        reward = -prm[P.run + LL.limit_position_error]
    f[EF.error] = err
    f[EF.reward] = reward
    iv[EI.status] = code
    iv[EI.steps] = steps
    iv[EI.terminated] = terminated
    iv[EI.truncated] = truncated
    iv[EI.done] = terminated or truncated


@njit(cache=True, error_model="numpy", _nrt=False)
def run_range(phase, lo, hi, ACT, X12, F, I, KNOTS, WKNOTS, prm, plant_base, opt0, ukeys, cfg, icfg, table, A, bw,
              cc, k, xs, scratch):  # fmt: skip
    """Apply ``phase`` to elements ``lo <= i < hi`` (see :func:`env_batch`)."""
    for i in range(lo, hi):
        f, iv, knots, wknots = F[i], I[i], KNOTS[i], WKNOTS[i]
        if phase == PHASE_STEP and iv[EI.done] == 0:
            step_element(ACT[i], f, iv, knots, wknots, prm, cfg, icfg, table, A, bw, cc, k, xs, scratch)
            continue
        if phase == PHASE_STEP:
            iv[EI.episode] += 1  # next-step autoreset: the finished element starts its next episode
        reset_element(
            f, iv, knots, wknots, X12[i], phase == PHASE_RESET_GIVEN, prm, plant_base, opt0, ukeys, cfg, table
        )


@njit(parallel=True, cache=True, error_model="numpy")
def env_batch(phase, ACT, X12, F, I, KNOTS, WKNOTS, prm, plant_base, opt0, ukeys, cfg, icfg, table, A, bw, cc, K, XS,
              SCR):  # fmt: skip
    """Advance every element of a batch in one call, chunks of :data:`CHUNK` elements in parallel (``prange``).

    Args:
        phase: ``PHASE_STEP`` (step; an element that finished at the previous call is reset
            instead, its episode number incremented), ``PHASE_RESET`` (reset every element with
            random initial offsets) or ``PHASE_RESET_GIVEN`` (reset every element to ``X12``).
        ACT: Actions, shape (B, 4).
        X12: Given initial 12-states (``PHASE_RESET_GIVEN``), shape (B, 12).
        F: Float rows, shape (B, F_SIZE) (columns :data:`EF`).
        I: Integer rows, shape (B, I_SIZE) (columns :data:`EI`).
        KNOTS: Knots, shape (B, N_PLANT, n, 2).
        WKNOTS: Wind-filter knots, shape (B, m, 8) (m = 1 without a ``dryden`` wind).
        prm: Parameter vector (layout :data:`~iicontrol.quadrotor.layout.P`).
        plant_base: Plant parameter block before randomisation, shape (PLANT.n_params,).
        opt0: Options of the config, shape (OPT_SIZE,).
        ukeys: Stream keys of the parameter processes, shape (N_PLANT,).
        cfg: Real settings, shape (C_SIZE,) (offsets :data:`EC`).
        icfg: Integer settings, shape (O_SIZE,) (offsets :data:`EO`).
        table: Reference table, shape (m, 10).
        A: Butcher matrix.
        bw: Butcher weights.
        cc: Butcher nodes.
        K: Stage-derivative scratch per chunk, shape (n_chunks, stages, N_STATE).
        XS: Stage-state scratch per chunk, shape (n_chunks, N_STATE).
        SCR: Scratch per chunk, shape (n_chunks, 9 + N_PLANT), zero-initialised.

    """
    n = F.shape[0]
    for c in prange((n + CHUNK - 1) // CHUNK):
        lo = c * CHUNK
        run_range(phase, lo, min(n, lo + CHUNK), ACT, X12, F, I, KNOTS, WKNOTS, prm, plant_base, opt0, ukeys, cfg,
                  icfg, table, A, bw, cc, K[c], XS[c], SCR[c])  # fmt: skip


@njit(cache=True, error_model="numpy")
def env_batch_serial(phase, ACT, X12, F, I, KNOTS, WKNOTS, prm, plant_base, opt0, ukeys, cfg, icfg, table, A, bw, cc,
                     K, XS, SCR):  # fmt: skip
    """:func:`env_batch` on the calling thread (one element, or one thread: no parallel region to wait for)."""
    run_range(phase, 0, F.shape[0], ACT, X12, F, I, KNOTS, WKNOTS, prm, plant_base, opt0, ukeys, cfg, icfg, table, A,
              bw, cc, K[0], XS[0], SCR[0])  # fmt: skip

"""Measurements with sampled noise (docs/model.md, Position sensor).

Position, attitude and body rates are measured with Gaussian noise of standard deviation
``sigma`` per sample; a sample is drawn at each sensor tick ``k = floor(t·rate)`` and held
until the next (counter-based streams of docs/model.md, Random streams, so the value at any
stage time is known without stored state). With ``sigma = 0`` a channel is exact.
"""

from __future__ import annotations

from numba import njit

from ..sim.blocks import Block, Param, Quantity
from ..sim.signals import KEY_ATTITUDE_NOISE, KEY_POSITION_NOISE, KEY_RATE_NOISE, held_index, standard_normal
from .model import euler_trig

SENSOR = Block(
    "sensor",
    "sampled position, attitude and body-rate measurements (docs/model.md, Position sensor)",
    params=(
        Param("position_sigma", "m", "standard deviation of the position noise per sample", default=0.0,
              bound="nonnegative"),
        Param("attitude_sigma", "rad", "standard deviation of the attitude noise per sample", default=0.0,
              bound="nonnegative"),
        Param("body_rate_sigma", "rad/s", "standard deviation of the body-rate noise per sample", default=0.0,
              bound="nonnegative"),
        Param("rate", "Hz", "sensor sample rate", default=1000.0, bound="positive"),
    ),
    logs=(
        Quantity("x_meas", "m", "measured position, world x"),
        Quantity("y_meas", "m", "measured position, world y"),
        Quantity("z_meas", "m", "measured position, world z"),
    ),
)  # fmt: skip
#: Offsets within the sensor parameter view.
LS = SENSOR.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def noise3(seed, key, sigma, k, a0, a1, a2):
    """Add ``σ n_k`` per axis, standard normal samples of stream ``key`` at tick ``k`` (nothing if σ <= 0)."""
    if sigma <= 0.0:
        return a0, a1, a2
    return (
        a0 + sigma * standard_normal(seed, key, 0, k),
        a1 + sigma * standard_normal(seed, key, 1, k),
        a2 + sigma * standard_normal(seed, key, 2, k),
    )


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def measure(t_held, sp, seed, pos, eta, trig, nu):
    """Measured position, attitude (with its trigonometry) and body rates at the held tick of ``t_held``.

    Args:
        t_held: Left-limit time, s (samples are held between ticks).
        sp: Sensor parameter view (offsets :data:`LS`).
        seed: Element seed.
        pos: True position, m, 3-tuple.
        eta: True Euler angles, rad, 3-tuple.
        trig: :func:`~iicontrol.quadrotor.model.euler_trig` of ``eta``.
        nu: True body rates, rad/s, 3-tuple.

    Returns:
        ``(y, η_m, trig_m, ν_m)``; without attitude noise ``η_m`` and ``trig_m`` are ``eta`` and ``trig``.

    """
    k_s = held_index(t_held, 1.0 / sp[LS.rate])
    y = noise3(seed, KEY_POSITION_NOISE, sp[LS.position_sigma], k_s, pos[0], pos[1], pos[2])
    if sp[LS.attitude_sigma] > 0.0:
        eta_m = noise3(seed, KEY_ATTITUDE_NOISE, sp[LS.attitude_sigma], k_s, eta[0], eta[1], eta[2])
        trig_m = euler_trig(eta_m[0], eta_m[1], eta_m[2])
    else:
        eta_m = eta
        trig_m = trig
    nu_m = noise3(seed, KEY_RATE_NOISE, sp[LS.body_rate_sigma], k_s, nu[0], nu[1], nu[2])
    return y, eta_m, trig_m, nu_m

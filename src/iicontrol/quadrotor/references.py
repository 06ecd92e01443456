"""Position references: the helix, set-points and user trajectories (docs/model.md, Reference trajectories).

Built-in references are compiled and return ``(η1d, η̇1d, η̈1d, ψd)``:

* helix ``η1d = c + (R cos ωt, R sin ωt, v_z t)`` with analytic derivatives (default
  ``R = 1 m, ω = 0.5 rad/s, v_z = 0.1 m/s, ψd = 0``);
* set-point (hover) ``η1d = p``, zero derivatives.

User trajectories implement :class:`Trajectory` (position, velocity, acceleration
and yaw as functions of time). The compiled engine samples them on the
half-step grid ``t = j·dt/2``: every stage of the Euler, Heun and RK4 schemes
falls on that grid, so the samples are exact at every stage.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

from ..sim.blocks import Block, Option, Param, Quantity, choice_names


class ReferenceKind(IntEnum):
    """Position reference: built-in helix or set-point, or a user trajectory sampled into a table."""

    HELIX = 0
    SETPOINT = 1
    TABLE = 2


class AttitudeReferenceKind(IntEnum):
    """Where the inner loop's η2d and its derivatives come from."""

    DIFFERENTIATOR = 0  # η2d of (5.41)-(5.42), derivatives from the tracking differentiator (5.31)
    ANALYTIC = 1  # η2d(t) = offset + A sin(ωt + φ), analytic derivatives


REFERENCE = Block(
    "reference",
    "position reference η1d(t) and its derivatives (docs/model.md, Reference trajectories)",
    params=(
        Param("radius", "m", "helix radius R", default=1.0, bound="nonnegative"),
        Param("omega", "rad/s", "helix angular rate ω", default=0.5),
        Param("climb_rate", "m/s", "helix climb rate v_z", default=0.1),
        Param("yaw", "rad", "desired yaw ψd", default=0.0),
        Param("center", "m", "helix centre c", size=3, default=(0.0, 0.0, 0.0)),
        Param("position", "m", "set-point p", size=3, default=(1.0, 0.0, 0.0)),
    ),
    options=(Option("reference", "kind of position reference", choice_names(ReferenceKind)),),
    logs=(
        Quantity("x_ref", "m", "reference position, world x"),
        Quantity("y_ref", "m", "reference position, world y"),
        Quantity("z_ref", "m", "reference position, world z"),
        Quantity("vx_ref", "m/s", "reference velocity, world x"),
        Quantity("vy_ref", "m/s", "reference velocity, world y"),
        Quantity("vz_ref", "m/s", "reference velocity, world z"),
    ),
)
#: Offsets within the position-reference parameter view.
LR = REFERENCE.param_offsets()

ATTITUDE_REFERENCE = Block(
    "attitude_reference",
    "desired attitude η2d the inner loop tracks: outer loop + differentiator, or analytic",
    params=(
        Param("att_offset", "rad", "analytic η2d offset per axis", size=3, default=(0.0, 0.0, 0.0)),
        Param("att_amplitude", "rad", "analytic η2d amplitude A per axis", size=3, default=(0.0, 0.0, 0.0)),
        Param("att_frequency", "rad/s", "analytic η2d angular frequency ω per axis", size=3, default=(0.0, 0.0, 0.0)),
        Param("att_phase", "rad", "analytic η2d phase φ per axis", size=3, default=(0.0, 0.0, 0.0)),
        Param("att_thrust", "N", "thrust held with the analytic reference (0: outer loop)", default=0.0,
              bound="nonnegative"),
    ),
    options=(
        Option("attitude_reference", "source of η2d and its derivatives", choice_names(AttitudeReferenceKind)),
    ),
    logs=(
        Quantity("phi_ref", "rad", "desired roll φd", "(5.42)"),
        Quantity("theta_ref", "rad", "desired pitch θd", "(5.41)"),
        Quantity("psi_ref", "rad", "desired yaw ψd"),
    ),
)  # fmt: skip
#: Offsets within the attitude-reference parameter view.
LA = ATTITUDE_REFERENCE.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False)
def helix(t, rp):
    """Helix reference and its analytic derivatives at time ``t`` (``rp``: reference parameter view)."""
    R = rp[LR.radius]
    w = rp[LR.omega]
    c, s = math.cos(w * t), math.sin(w * t)
    pos = (rp[LR.center] + R * c, rp[LR.center + 1] + R * s, rp[LR.center + 2] + rp[LR.climb_rate] * t)
    vel = (-R * w * s, R * w * c, rp[LR.climb_rate])
    acc = (-R * w * w * c, -R * w * w * s, 0.0)
    return pos, vel, acc, rp[LR.yaw]


@njit(cache=True, error_model="numpy", _nrt=False)
def setpoint(t, rp):
    """Constant set-point (hover) reference (``rp``: reference parameter view)."""
    pos = (rp[LR.position], rp[LR.position + 1], rp[LR.position + 2])
    zero = (0.0, 0.0, 0.0)
    return pos, zero, zero, rp[LR.yaw]


@njit(cache=True, error_model="numpy", _nrt=False)
def tabulated(t, table, half_dt):
    """Return the reference sampled on the half-step grid: row ``j`` holds t = j·half_dt.

    Row layout: ``x, y, z, vx, vy, vz, ax, ay, az, yaw``.
    """
    j = int(math.floor(t / half_dt + 0.5))
    if j >= table.shape[0]:
        j = table.shape[0] - 1
    row = table[j]
    return (row[0], row[1], row[2]), (row[3], row[4], row[5]), (row[6], row[7], row[8]), row[9]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def reference_at(t, rp, kind, table, half_dt):
    """(η1d, η̇1d, η̈1d, ψd) of the reference of :class:`ReferenceKind` ``kind``."""
    if kind == ReferenceKind.HELIX:
        return helix(t, rp)
    if kind == ReferenceKind.SETPOINT:
        return setpoint(t, rp)
    return tabulated(t, table, half_dt)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _analytic_axis(t, offset, amplitude, w, phase):
    """Analytic attitude reference of one axis: ``offset + A sin(wt + phase)`` and its two derivatives."""
    s, c = math.sin(w * t + phase), math.cos(w * t + phase)
    return offset + amplitude * s, amplitude * w * c, -amplitude * w * w * s


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def analytic_attitude(t, ap):
    """Analytic η2d(t) = offset + A sin(ωt + φ) per axis and its two derivatives (``ap``: attitude-reference view)."""
    off, amp, fr, ph = LA.att_offset, LA.att_amplitude, LA.att_frequency, LA.att_phase
    e0, r0, a0 = _analytic_axis(t, ap[off], ap[amp], ap[fr], ap[ph])
    e1, r1, a1 = _analytic_axis(t, ap[off + 1], ap[amp + 1], ap[fr + 1], ap[ph + 1])
    e2, r2, a2 = _analytic_axis(t, ap[off + 2], ap[amp + 2], ap[fr + 2], ap[ph + 2])
    return (e0, e1, e2), (r0, r1, r2), (a0, a1, a2)


@runtime_checkable
class Trajectory(Protocol):
    """A user trajectory: position, velocity, acceleration (m, m/s, m/s²) and yaw (rad) of time (s).

    Each method takes a float time and returns a length-3 sequence (``yaw``: a float).
    Velocity and acceleration must be the exact derivatives of the position.
    """

    def position(self, t: float): ...  # noqa: D102

    def velocity(self, t: float): ...  # noqa: D102

    def acceleration(self, t: float): ...  # noqa: D102

    def yaw(self, t: float) -> float: ...  # noqa: D102


def tabulate_trajectory(trajectory: Trajectory, duration: float, dt: float) -> np.ndarray:
    """Sample a user trajectory on the half-step grid for the compiled engine.

    Returns:
        Array of shape (2·n_steps + 3, 10): ``x, y, z, vx, vy, vz, ax, ay, az, yaw``.

    """
    n = int(round(duration / dt))
    rows = 2 * n + 3
    table = np.empty((rows, 10))
    for j in range(rows):
        t = j * 0.5 * dt
        table[j, 0:3] = np.asarray(trajectory.position(t), dtype=np.float64)
        table[j, 3:6] = np.asarray(trajectory.velocity(t), dtype=np.float64)
        table[j, 6:9] = np.asarray(trajectory.acceleration(t), dtype=np.float64)
        table[j, 9] = float(trajectory.yaw(t))
    if not np.all(np.isfinite(table)):
        raise ValueError("trajectory: returned a non-finite value")
    return table


class Helix:
    """The default helix (docs/model.md, Reference trajectories) as a :class:`Trajectory` (Python API, tests)."""

    def __init__(self, radius: float = 1.0, omega: float = 0.5, climb_rate: float = 0.1, yaw: float = 0.0):
        self.radius, self.omega, self.climb_rate, self._yaw = radius, omega, climb_rate, yaw

    def position(self, t: float):  # noqa: D102
        w = self.omega
        return (self.radius * math.cos(w * t), self.radius * math.sin(w * t), self.climb_rate * t)

    def velocity(self, t: float):  # noqa: D102
        w, R = self.omega, self.radius
        return (-R * w * math.sin(w * t), R * w * math.cos(w * t), self.climb_rate)

    def acceleration(self, t: float):  # noqa: D102
        w, R = self.omega, self.radius
        return (-R * w * w * math.cos(w * t), -R * w * w * math.sin(w * t), 0.0)

    def yaw(self, t: float) -> float:  # noqa: D102
        return self._yaw

"""Position references: the helix, set-points and user trajectories (SPEC 3.2, section 2).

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
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

from .layout import P

_R = P["ref_radius"]
_W = P["ref_omega"]
_VZ = P["ref_climb"]
_YAW = P["ref_yaw"]
_C = P["ref_center"]
_SP = P["ref_setpoint"]


@njit(cache=True, error_model="numpy", _nrt=False)
def helix(t, prm):
    """Helix reference and its analytic derivatives at time ``t`` (parameters from ``prm``)."""
    R = prm[_R]
    w = prm[_W]
    c, s = math.cos(w * t), math.sin(w * t)
    pos = (prm[_C] + R * c, prm[_C + 1] + R * s, prm[_C + 2] + prm[_VZ] * t)
    vel = (-R * w * s, R * w * c, prm[_VZ])
    acc = (-R * w * w * c, -R * w * w * s, 0.0)
    return pos, vel, acc, prm[_YAW]


@njit(cache=True, error_model="numpy", _nrt=False)
def setpoint(t, prm):
    """Constant set-point (hover) reference."""
    pos = (prm[_SP], prm[_SP + 1], prm[_SP + 2])
    zero = (0.0, 0.0, 0.0)
    return pos, zero, zero, prm[_YAW]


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
    """The helix of SPEC section 2 as a :class:`Trajectory` (for the Python API and tests)."""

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

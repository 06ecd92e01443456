"""Quadrotor physical parameters: thesis Table 4.1 plus the thrust coefficient k (SPEC 6.1).

Table 4.1's ``d = 7.5e-7`` is the rotor drag-torque coefficient ``c_d``
(N·m·s²), not the length the mixer (4.15) needs; the yaw lever of the mixer is
``d_y = c_d / k`` (SPEC section 1, chapter 4, and section 2). ``k`` is assumed
(``3.13e-5 N·s²``), so that ``d_y = 0.02396 m``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import ConfigError

#: Order of the plant parameters in compiled parameter vectors.
PLANT_PARAM_NAMES: tuple[str, ...] = ("m", "g", "k_t", "k_r", "I_x", "I_y", "I_z", "l", "I_R", "k", "c_d")

#: Parameters that must be strictly positive.
_POSITIVE = {"m", "g", "I_x", "I_y", "I_z", "l", "k", "c_d"}


class QuadrotorParams(NamedTuple):
    """Immutable quadrotor parameters (SI units). Validate with :meth:`validated`.

    Attributes:
        m: Mass, kg (Table 4.1: 0.52).
        g: Gravitational acceleration, m/s² (9.8).
        k_t: Translational drag coefficient, N·s/m (0.95); enters as ``k_t/m`` in (4.10).
        k_r: Rotational drag coefficient, N·m·s/rad (0.105), (4.14).
        I_x: Inertia about body x, kg·m² (0.0069).
        I_y: Inertia about body y, kg·m² (0.0069).
        I_z: Inertia about body z, kg·m² (0.0129).
        l: Arm length, m (0.205).
        I_R: Propeller (rotor) inertia, kg·m² (3.36e-5).
        k: Rotor thrust coefficient in ``f_i = k Ω_i²``, N·s²/rad² (assumed 3.13e-5, SPEC 6.1).
        c_d: Rotor drag-torque coefficient, N·m·s²/rad² (Table 4.1's ``d`` = 7.5e-7).

    """

    m: float = 0.52
    g: float = 9.8
    k_t: float = 0.95
    k_r: float = 0.105
    I_x: float = 0.0069
    I_y: float = 0.0069
    I_z: float = 0.0129
    l: float = 0.205
    I_R: float = 3.36e-5
    k: float = 3.13e-5
    c_d: float = 7.5e-7

    @property
    def d_y(self) -> float:
        """Yaw lever of the mixer (4.15), ``c_d / k`` in m (0.02396 m by default)."""
        return self.c_d / self.k

    @property
    def kappa(self) -> float:
        """Translational drag rate ``κ = k_t/m`` in 1/s (1.827)."""
        return self.k_t / self.m

    @property
    def inertia(self) -> np.ndarray:
        """``I_M = diag(I_x, I_y, I_z)`` as a (3, 3) array, kg·m²."""
        return np.diag([self.I_x, self.I_y, self.I_z])

    def validated(self) -> QuadrotorParams:
        """Return ``self`` after checking every field; raise ConfigError otherwise."""
        for name in PLANT_PARAM_NAMES:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"plant.{name}: must be a finite number, got {value!r}")
            if name in _POSITIVE and value <= 0:
                raise ConfigError(f"plant.{name}: must be > 0, got {value!r}")
            if name not in _POSITIVE and value < 0:
                raise ConfigError(f"plant.{name}: must be >= 0, got {value!r}")
        return self

    def to_array(self) -> np.ndarray:
        """Parameters as a float64 vector in :data:`PLANT_PARAM_NAMES` order."""
        return np.array([float(getattr(self, n)) for n in PLANT_PARAM_NAMES], dtype=np.float64)


def make_params(**values: float) -> QuadrotorParams:
    """Construct and validate :class:`QuadrotorParams`; unknown names raise ConfigError."""
    unknown = set(values) - set(PLANT_PARAM_NAMES)
    if unknown:
        raise ConfigError(
            f"plant: unknown parameter(s) {', '.join(sorted(unknown))}; allowed: {', '.join(PLANT_PARAM_NAMES)}"
        )
    return QuadrotorParams(**{k: float(v) for k, v in values.items()}).validated()

"""Quadrotor physical parameters: thesis Table 4.1 plus the thrust coefficient k (docs/model.md, Pinned defaults).

Table 4.1's ``d = 7.5e-7`` is the rotor drag-torque coefficient ``c_d``
(N·m·s²), not the length the mixer (4.15) needs; the yaw lever of the mixer is
``d_y = c_d / k`` (docs/errata.md, chapter 4; docs/model.md, Rotor mixer). ``k`` is assumed
(``3.13e-5 N·s²``), so that ``d_y = 0.02396 m``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import ConfigError
from ..sim.blocks import Block, Param, index

#: The plant parameters (Table 4.1 plus k): name, unit, description, default (SI).
PLANT_PARAMS: tuple[Param, ...] = (
    Param("m", "kg", "mass", "Table 4.1", default=0.52, bound="positive"),
    Param("g", "m/s^2", "gravitational acceleration", "(4.10)", default=9.8, bound="positive"),
    Param("k_t", "N s/m", "translational drag coefficient (enters as k_t/m)", "(4.10)", default=0.95,
          bound="nonnegative"),
    Param("k_r", "N m s/rad", "rotational drag coefficient", "(4.14)", default=0.105, bound="nonnegative"),
    Param("I_x", "kg m^2", "inertia about body x", "Table 4.1", default=0.0069, bound="positive"),
    Param("I_y", "kg m^2", "inertia about body y", "Table 4.1", default=0.0069, bound="positive"),
    Param("I_z", "kg m^2", "inertia about body z", "Table 4.1", default=0.0129, bound="positive"),
    Param("l", "m", "arm length", "(4.15)", default=0.205, bound="positive"),
    Param("I_R", "kg m^2", "propeller (rotor) inertia", "(4.14)", default=3.36e-5, bound="nonnegative"),
    Param("k", "N s^2/rad^2", "rotor thrust coefficient in f_i = k Omega_i^2 (assumed)", "(4.14)",
          default=3.13e-5, bound="positive"),
    Param("c_d", "N m s^2/rad^2", "rotor drag-torque coefficient (Table 4.1's d)", "(4.15)", default=7.5e-7,
          bound="positive"),
)  # fmt: skip

#: Order of the plant parameters in compiled parameter vectors.
PLANT_PARAM_NAMES: tuple[str, ...] = tuple(p.name for p in PLANT_PARAMS)
#: Offset of each plant parameter in a plant parameter vector (true or nominal), for compiled code.
PI = index("PlantParamIndex", ((p.name, p.size) for p in PLANT_PARAMS))
N_PLANT = len(PLANT_PARAMS)

#: Parameters that must be strictly positive.
_POSITIVE = {p.name for p in PLANT_PARAMS if p.bound == "positive"}

#: The parameters the controllers, the outer loop and the observers assume (the nominal model).
NOMINAL = Block(
    "nominal",
    "plant parameters the controllers, the outer loop and the observers assume (docs/model.md, Quadrotor plant)",
    params=PLANT_PARAMS,
)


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
        k: Rotor thrust coefficient in ``f_i = k Ω_i²``, N·s²/rad² (assumed 3.13e-5, docs/model.md, Pinned defaults).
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


"""Scenario configuration: pydantic models of the quadrotor scenario TOML (docs/model.md, Scenario files).

Every section forbids unknown keys (a near miss gets a "did you mean"); every error names the
dotted field and the allowed range, also when a field of a validated configuration is assigned
(``cfg.plant.m = -1`` raises :class:`~iicontrol.errors.ConfigError`). Numbers and booleans do not
stand in for each other (:mod:`iicontrol.validation`). Vectors of three gains accept a scalar
(the same on every axis).
Dotted paths (``inner.mu``, ``uncertainty.k_r.amplitude``) address every key
for ``--set`` and ``--grid`` (:func:`iicontrol.overrides.apply_overrides`).
"""

from __future__ import annotations

import math
import numbers
from functools import partial
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, ValidationError, create_model, field_validator, model_validator
from pydantic.functional_validators import AfterValidator, BeforeValidator

from ..sim.blocks import Param
from ..validation import ConfigTable, Flag, Integer, Real, config_error, name_tables
from .controllers.registry import controller_names, gain_records
from .params import PLANT_PARAM_NAMES, QuadrotorParams
from .wind import KNOT_WIDTH, LOW_ALTITUDE_RANGE, dryden_scales, knot_count


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)  # numpy scalars too


def _vec3(value: Any) -> list[float]:
    if _is_number(value):
        return [float(value)] * 3
    if isinstance(value, (list, tuple)) and len(value) == 3 and all(_is_number(v) for v in value):
        return [float(v) for v in value]
    raise ValueError("must be a number or a list of 3 numbers")


Vec3 = Annotated[list[float], BeforeValidator(_vec3)]


def _positive3(v: list[float], name: str) -> list[float]:
    if any(not (x > 0 and math.isfinite(x)) for x in v):
        raise ValueError(f"{name} must be > 0 and finite on every axis")
    return v


def _nonnegative3(v: list[float], name: str) -> list[float]:
    if any(x < 0 for x in v):
        raise ValueError(f"{name} must be >= 0 on every axis")
    return v


class Section(ConfigTable):
    """Base of every section: unknown keys are errors, values are validated on assignment (ConfigError)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, populate_by_name=True)

    @model_validator(mode="after")
    def _finite(self):
        for name, value in self:
            vals = value if isinstance(value, list) else [value]
            for v in vals:
                if isinstance(v, float) and not math.isfinite(v):
                    raise ValueError(f"{name} must be finite")
        return self


class ScenarioMeta(Section):
    """``[scenario]``: identity and how the scenario is run."""

    name: str = "custom"
    description: str = ""
    thesis: str = ""
    plant: Literal["quadrotor", "drilling"] = "quadrotor"
    runner: str = "variants"
    figures: str = "chapter5_comparison"
    chapter: Integer = Field(5, ge=4, le=8)


class SimSection(Section):
    """``[sim]``: integration (docs/model.md, Integrators; Sampled and continuous control)."""

    duration: Real = Field(30.0, gt=0, le=1e5, description="simulated time, s")
    dt: Real = Field(1e-3, gt=0, le=0.1, description="fixed step, s")
    integrator: Literal["rk4", "heun", "euler"] = "rk4"
    control: Literal["continuous", "sampled"] = "continuous"
    seed: Integer = Field(0, ge=0, lt=2**63)
    save_every: Integer = Field(1, ge=1)
    keep_timeseries: Flag | None = Field(
        None, description="keep time series (default: only for batches of at most 100)"
    )

    @model_validator(mode="after")
    def _steps(self):
        if self.dt > self.duration:
            raise ValueError("dt must not exceed duration")
        n_steps = round(self.duration / self.dt)
        if abs(n_steps * self.dt - self.duration) > 1e-9 * max(1.0, self.duration):
            # checked here, before any output directory is created (the kernel checks it again)
            raise ValueError(f"duration {self.duration} must be a whole number of steps dt = {self.dt}")
        return self


class PlantSection(Section):
    """``[plant]``: Table 4.1 + k, c_d (SI units), Ω sign convention and attitude model."""

    m: Real = Field(0.52, gt=0)
    g: Real = Field(9.8, gt=0)
    k_t: Real = Field(0.95, ge=0)
    k_r: Real = Field(0.105, ge=0)
    I_x: Real = Field(0.0069, gt=0)
    I_y: Real = Field(0.0069, gt=0)
    I_z: Real = Field(0.0129, gt=0)
    l: Real = Field(0.205, gt=0)
    I_R: Real = Field(3.36e-5, ge=0)
    k: Real = Field(3.13e-5, gt=0)
    c_d: Real = Field(7.5e-7, gt=0)
    omega_sign: Literal["thesis", "physical"] = "thesis"
    attitude: Literal["euler", "quaternion"] = "euler"

    def params(self) -> QuadrotorParams:
        """Return the plant parameters as :class:`QuadrotorParams`."""
        return QuadrotorParams(**{n: getattr(self, n) for n in PLANT_PARAM_NAMES})


class ReferenceSection(Section):
    """``[reference]``: helix (default) or set-point (docs/model.md, Reference trajectories)."""

    kind: Literal["helix", "setpoint"] = "helix"
    radius: Real = Field(1.0, ge=0)
    omega: Real = 0.5
    climb_rate: Real = 0.1
    yaw: Real = 0.0
    center: Vec3 = [0.0, 0.0, 0.0]
    position: Vec3 = [1.0, 0.0, 0.0]


class InitialSection(Section):
    """``[initial]``: plant initial state (m, m/s, rad, rad/s)."""

    position: Vec3 = [1.0, 0.0, 0.0]
    velocity: Vec3 = [0.0, 0.0, 0.0]
    attitude: Vec3 = [0.0, 0.0, 0.0]
    body_rates: Vec3 = [0.0, 0.0, 0.0]

    @field_validator("attitude")
    @classmethod
    def _pitch(cls, v: list[float]) -> list[float]:
        if abs(v[1]) >= math.radians(89.0):
            raise ValueError("pitch attitude[1] must satisfy |theta| < 89 deg (Euler singularity)")
        return v


class OuterSection(Section):
    """``[outer]``: PD gains K_P, K_D of (5.34)."""

    kp: Vec3 = [4.0, 4.0, 4.0]
    kd: Vec3 = [4.0, 4.0, 4.0]

    @field_validator("kp", "kd")
    @classmethod
    def _pos(cls, v, info):
        return _positive3(v, info.field_name)


CONTROLLER_NAMES = controller_names()


def _gain_field(p: Param) -> tuple[Any, Any]:
    """Pydantic field of a controller gain declared in the registry (bound and choices checked)."""
    info = f"{p.description} ({p.unit}{', ' + p.thesis_ref if p.thesis_ref else ''})"
    if p.choices:
        return Literal[p.choices], Field(p.default, description=info)
    if p.size == 3:
        check = _positive3 if p.bound == "positive" else _nonnegative3 if p.bound == "nonnegative" else None
        validators = [BeforeValidator(_vec3)] + ([AfterValidator(partial(check, name=p.name))] if check else [])
        return Annotated[list[float], *validators], Field(list(p.default), description=info)
    bounds = {"positive": {"gt": 0}, "nonnegative": {"ge": 0}}.get(p.bound, {})
    return Real, Field(p.default, description=info, **bounds)


class _InnerBase(Section):
    """Fields of ``[inner]`` that belong to no controller (the controllers' gains come from the registry)."""

    controller: Literal[CONTROLLER_NAMES] = "ii"
    attitude_reference: Literal["differentiator", "analytic"] = "differentiator"
    Lambda: Vec3 = [15.0] * 3
    # Ω fixed-point iteration (docs/model.md, Net rotor speed inside the controllers)
    omega_iterations: Integer = Field(5, ge=1, le=100)
    omega_tolerance: Real = Field(1e-9, gt=0)
    # analytic attitude reference η2d(t) = offset + amplitude sin(frequency t + phase)
    att_offset: Vec3 = [0.0] * 3
    att_amplitude: Vec3 = [0.0] * 3
    att_frequency: Vec3 = [0.0] * 3
    att_phase: Vec3 = [0.0] * 3
    att_thrust: Real = Field(
        0.0, ge=0, description="thrust held with the analytic reference, N (0: outer loop)"
    )
    # parameters the controllers assume, where they differ from the plant's
    nominal: dict[str, Real] = {}

    @field_validator("Lambda")
    @classmethod
    def _pos(cls, v, info):
        return _positive3(v, info.field_name)

    @field_validator("nominal")
    @classmethod
    def _names(cls, v: dict[str, float]) -> dict[str, float]:
        for name, value in v.items():
            if name not in PLANT_PARAM_NAMES:
                raise ValueError(f"unknown plant parameter {name!r}; allowed: {', '.join(PLANT_PARAM_NAMES)}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be finite and >= 0")
        return v


InnerSection = create_model(
    "InnerSection",
    __base__=_InnerBase,
    __doc__="``[inner]``: inner-loop controller, differentiator, Ω iteration and every controller's gains.",
    __module__=__name__,
    **{name: _gain_field(p) for name, p in gain_records().items()},
)


class ObserverSection(Section):
    """``[observer]``: velocity observer (thesis (6.16) corrected; docs/model.md, Velocity observers)."""

    kind: Literal["none", "ii", "luenberger"] = "none"
    lambda_: Vec3 = Field([5.0] * 3, alias="lambda")
    poles: list[Real] = [8.0, 12.0]
    k_t: Real | None = Field(None, ge=0, description="observer's k_t (default: the controllers' nominal)")

    @field_validator("lambda_")
    @classmethod
    def _lam(cls, v):
        return _positive3(v, "lambda")

    @field_validator("poles")
    @classmethod
    def _poles(cls, v: list[float]) -> list[float]:
        if len(v) != 2 or any(not (p > 0) for p in v):
            raise ValueError("poles must be two positive numbers p1, p2 (eigenvalues -p1, -p2)")
        return [float(p) for p in v]


class SensorSection(Section):
    """``[sensor]``: measurement noise (docs/model.md, Position sensor); samples held between sensor ticks."""

    position_sigma: Real = Field(0.0, ge=0, description="m per sample")
    attitude_sigma: Real = Field(0.0, ge=0, description="rad per sample")
    body_rate_sigma: Real = Field(0.0, ge=0, description="rad/s per sample")
    rate: Real = Field(1000.0, gt=0, le=1e7, description="sensor sample rate, Hz")


class UncertaintyEntry(Section):
    """``[uncertainty.<plant parameter>]``: time variation of a true plant parameter."""

    kind: Literal["none", "sine", "gauss", "offset"] = "sine"
    amplitude: Real = 0.0
    frequency: Real = 0.0
    phase: Real = 0.0
    relative: Flag = True
    interval: Real = Field(1.0, gt=0, description="gauss: resampling interval, s")
    tau: Real = Field(0.2, ge=0, description="gauss: low-pass time constant, s")


class DisturbanceSection(Section):
    """``[disturbance]``: angular-acceleration disturbance d(t) of (5.45), rad/s²."""

    kind: Literal["none", "uniform", "constant"] = "none"
    bound: Vec3 = [0.5, 0.5, 0.5]
    hold: Real = Field(0.01, gt=0)
    offset: Vec3 = [0.0, 0.0, 0.0]

    @field_validator("bound")
    @classmethod
    def _b(cls, v):
        if any(x < 0 for x in v):
            raise ValueError("bound must be >= 0 on every axis")
        return v


class WindSection(Section):
    """``[wind]``: wind velocity acting through the translational drag (docs/model.md, Wind), m/s, world frame.

    ``velocity`` is the mean wind of every kind; ``sine`` adds ``amplitude sin(frequency t + phase)``
    per axis; ``dryden`` adds MIL-F-8785C low-altitude turbulence generated at ``mean_speed`` and
    ``altitude``, with intensities from ``speed_6m``.
    """

    kind: Literal["none", "constant", "sine", "dryden"] = "none"
    velocity: Vec3 = Field([0.0, 0.0, 0.0], description="mean wind W̄, m/s")
    amplitude: Vec3 = Field([0.0, 0.0, 0.0], description="sine: amplitude per axis, m/s")
    frequency: Vec3 = Field([0.0, 0.0, 0.0], description="sine: angular frequency per axis, rad/s")
    phase: Vec3 = Field([0.0, 0.0, 0.0], description="sine: phase per axis, rad")
    mean_speed: float = Field(
        5.0, gt=0, description="dryden: V, speed through the frozen turbulence (the mean wind speed in hover), m/s"
    )
    altitude: float = Field(
        10.0, ge=LOW_ALTITUDE_RANGE[0], le=LOW_ALTITUDE_RANGE[1], description="dryden: h (10 ft to 1000 ft), m"
    )
    speed_6m: float = Field(5.0, ge=0, description="dryden: W20, wind speed at 6.096 m (20 ft), m/s")
    sample_interval: float = Field(0.01, gt=0, description="dryden: hold interval of the white noise, s")

    @model_validator(mode="after")
    def _hold_short(self):
        if self.kind != "dryden":
            return self
        _length_u, length_w, _sigma_u, _sigma_w = dryden_scales(self.altitude, self.speed_6m)
        longest = MAX_HOLD_FRACTION * length_w / self.mean_speed  # L_w <= L_u: the w filter is the fastest
        if self.sample_interval > longest:
            raise ValueError(
                f"sample_interval must be <= {MAX_HOLD_FRACTION} L_w/V = {longest:.4g} s at altitude "
                f"{self.altitude} m and mean_speed {self.mean_speed} m/s (got {self.sample_interval})"
            )
        return self


#: Largest Δ·V/L of the Dryden filters' held white noise (docs/model.md, Wind).
MAX_HOLD_FRACTION = 0.1
#: Largest Dryden knot table one element may allocate, bytes.
MAX_WIND_KNOT_BYTES = 2**30


class LimitsSection(Section):
    """``[limits]``: divergence rules of docs/model.md, Exit status."""

    theta_deg: Real = Field(89.0, gt=0, le=90)
    position_error: Real = Field(100.0, gt=0)
    rotor_force: Real = Field(100.0, gt=0)


class QuadrotorConfig(Section):
    """A complete quadrotor scenario (one variant, fully resolved)."""

    scenario: ScenarioMeta = ScenarioMeta()
    sim: SimSection = SimSection()
    plant: PlantSection = PlantSection()
    reference: ReferenceSection = ReferenceSection()
    initial: InitialSection = InitialSection()
    outer: OuterSection = OuterSection()
    inner: InnerSection = InnerSection()
    observer: ObserverSection = ObserverSection()
    sensor: SensorSection = SensorSection()
    uncertainty: dict[str, UncertaintyEntry] = {}
    disturbance: DisturbanceSection = DisturbanceSection()
    wind: WindSection = WindSection()
    limits: LimitsSection = LimitsSection()

    @field_validator("uncertainty")
    @classmethod
    def _unc(cls, v: dict[str, UncertaintyEntry]) -> dict[str, UncertaintyEntry]:
        for name in v:
            if name not in PLANT_PARAM_NAMES:
                raise ValueError(f"unknown plant parameter {name!r}; allowed: {', '.join(PLANT_PARAM_NAMES)}")
        return v

    @model_validator(mode="after")
    def _wind_knots(self):
        if self.wind.kind == "dryden":
            need = knot_count(self.sim.duration, self.wind.sample_interval) * KNOT_WIDTH * 8
            if need > MAX_WIND_KNOT_BYTES:
                raise ValueError(
                    f"wind.sample_interval: {self.wind.sample_interval} s over sim.duration {self.sim.duration} s "
                    f"needs {need / 2**30:.1f} GiB of turbulence knots (limit {MAX_WIND_KNOT_BYTES / 2**30:.0f} GiB); "
                    "raise wind.sample_interval or shorten the run"
                )
        return self

    def to_dict(self) -> dict[str, Any]:
        """Plain, TOML-serialisable resolved configuration (aliases used)."""
        return self.model_dump(by_alias=True, mode="json")


# --------------------------------------------------------------------------- validation
def validate_quadrotor(data: dict[str, Any]) -> QuadrotorConfig:
    """Validate a plain configuration dict; raise ConfigError naming every bad field."""
    try:
        return QuadrotorConfig.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, model=QuadrotorConfig) from None


name_tables(QuadrotorConfig)

"""Scenario configuration: pydantic models of the TOML schema of SPEC 6.13 (quadrotor).

Every section forbids unknown keys; every error names the dotted field and the
allowed range. Vectors of three gains accept a scalar (the same on every axis).
Dotted paths (``inner.mu``, ``uncertainty.k_r.amplitude``) address every key
for ``--set`` and ``--grid`` (:func:`apply_overrides`).
"""

from __future__ import annotations

import copy
import math
import tomllib
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic.functional_validators import BeforeValidator

from ..errors import ConfigError
from .params import PLANT_PARAM_NAMES, QuadrotorParams


def _vec3(value: Any) -> list[float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)] * 3
    if isinstance(value, (list, tuple)) and len(value) == 3:
        return [float(v) for v in value]
    raise ValueError("must be a number or a list of 3 numbers")


Vec3 = Annotated[list[float], BeforeValidator(_vec3)]


def _positive3(v: list[float], name: str) -> list[float]:
    if any(not (x > 0 and math.isfinite(x)) for x in v):
        raise ValueError(f"{name} must be > 0 and finite on every axis")
    return v


class Section(BaseModel):
    """Base of every section: unknown keys are errors, values are validated on assignment."""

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
    chapter: int = Field(5, ge=4, le=8)


class SimSection(Section):
    """``[sim]``: integration (SPEC 6.5, 6.6)."""

    duration: float = Field(30.0, gt=0, le=1e5, description="simulated time, s")
    dt: float = Field(1e-3, gt=0, le=0.1, description="fixed step, s")
    integrator: Literal["rk4", "heun", "euler"] = "rk4"
    control: Literal["continuous", "sampled"] = "continuous"
    seed: int = Field(0, ge=0, lt=2**63)
    save_every: int = Field(1, ge=1)
    keep_timeseries: bool | None = Field(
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

    m: float = Field(0.52, gt=0)
    g: float = Field(9.8, gt=0)
    k_t: float = Field(0.95, ge=0)
    k_r: float = Field(0.105, ge=0)
    I_x: float = Field(0.0069, gt=0)
    I_y: float = Field(0.0069, gt=0)
    I_z: float = Field(0.0129, gt=0)
    l: float = Field(0.205, gt=0)
    I_R: float = Field(3.36e-5, ge=0)
    k: float = Field(3.13e-5, gt=0)
    c_d: float = Field(7.5e-7, gt=0)
    omega_sign: Literal["thesis", "physical"] = "thesis"
    attitude: Literal["euler", "quaternion"] = "euler"

    def params(self) -> QuadrotorParams:
        """Return the plant parameters as :class:`QuadrotorParams`."""
        return QuadrotorParams(**{n: getattr(self, n) for n in PLANT_PARAM_NAMES})


class ReferenceSection(Section):
    """``[reference]``: helix (default) or set-point (SPEC 3.2)."""

    kind: Literal["helix", "setpoint"] = "helix"
    radius: float = Field(1.0, ge=0)
    omega: float = 0.5
    climb_rate: float = 0.1
    yaw: float = 0.0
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


CONTROLLER_NAMES = ("ii", "ii-literal", "backstepping", "ideal", "ii-adaptive", "l1-adaptive")


class InnerSection(Section):
    """``[inner]``: inner-loop controller and its gains by their SPEC names."""

    controller: Literal["ii", "ii-literal", "backstepping", "ideal", "ii-adaptive", "l1-adaptive"] = "ii"
    attitude_reference: Literal["differentiator", "analytic"] = "differentiator"
    mu: Vec3 = [8.0] * 3
    gamma: Vec3 = [20.0] * 3
    Lambda: Vec3 = [15.0] * 3
    Gamma1: Vec3 = [6.0] * 3
    Gamma2: Vec3 = [20.0] * 3
    T: Vec3 = [50.0] * 3
    # I&I adaptive (SPEC 3.8, section 2)
    target: Literal["ii", "rate"] = "ii"
    gamma_kr: Vec3 = [2e-3] * 3
    gamma_d: Vec3 = [50.0] * 3
    K_B: Vec3 = [40.0] * 3
    K_F: Vec3 = [40.0] * 3
    Gamma_eta: Vec3 = [5.0] * 3
    # L1 adaptive (SPEC 3.9, section 2)
    a: Vec3 = [20.0] * 3
    K_eta: Vec3 = [4.0, 4.0, 3.0]
    Gamma: float = Field(1e4, gt=0)
    k: float = Field(2.0, gt=0)
    theta_max: float = Field(50.0, gt=0)
    sigma_max: float = Field(200.0, gt=0)
    eps: float = Field(0.1, gt=0)
    # Ω fixed-point iteration (SPEC 6.2)
    omega_iterations: int = Field(5, ge=1, le=100)
    omega_tolerance: float = Field(1e-9, gt=0)
    # analytic attitude reference η2d(t) = offset + amplitude sin(frequency t + phase)
    att_offset: Vec3 = [0.0] * 3
    att_amplitude: Vec3 = [0.0] * 3
    att_frequency: Vec3 = [0.0] * 3
    att_phase: Vec3 = [0.0] * 3
    att_thrust: float = Field(
        0.0, ge=0, description="thrust held with the analytic reference, N (0: outer loop)"
    )
    # parameters the controllers assume, where they differ from the plant's
    nominal: dict[str, float] = {}

    @field_validator(
        "mu", "gamma", "Lambda", "Gamma1", "Gamma2", "T", "a", "K_eta", "K_B", "K_F", "Gamma_eta"
    )
    @classmethod
    def _pos(cls, v, info):
        return _positive3(v, info.field_name)

    @field_validator("gamma_kr", "gamma_d")
    @classmethod
    def _nonneg(cls, v, info):
        if any(x < 0 for x in v):
            raise ValueError(f"{info.field_name} must be >= 0 on every axis")
        return v

    @field_validator("nominal")
    @classmethod
    def _names(cls, v: dict[str, float]) -> dict[str, float]:
        for name, value in v.items():
            if name not in PLANT_PARAM_NAMES:
                raise ValueError(f"unknown plant parameter {name!r}; allowed: {', '.join(PLANT_PARAM_NAMES)}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be finite and >= 0")
        return v


class ObserverSection(Section):
    """``[observer]``: velocity observer (SPEC 3.7)."""

    kind: Literal["none", "ii", "luenberger"] = "none"
    lambda_: Vec3 = Field([5.0] * 3, alias="lambda")
    poles: list[float] = [8.0, 12.0]
    k_t: float | None = Field(None, ge=0, description="observer's k_t (default: the controllers' nominal)")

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
    """``[sensor]``: measurement noise (SPEC section 2); samples held between sensor ticks."""

    position_sigma: float = Field(0.0, ge=0, description="m per sample")
    attitude_sigma: float = Field(0.0, ge=0, description="rad per sample")
    body_rate_sigma: float = Field(0.0, ge=0, description="rad/s per sample")
    rate: float = Field(1000.0, gt=0, le=1e7, description="sensor sample rate, Hz")


class UncertaintyEntry(Section):
    """``[uncertainty.<plant parameter>]``: time variation of a true plant parameter."""

    kind: Literal["none", "sine", "gauss", "offset"] = "sine"
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    relative: bool = True
    interval: float = Field(1.0, gt=0, description="gauss: resampling interval, s")
    tau: float = Field(0.2, ge=0, description="gauss: low-pass time constant, s")


class DisturbanceSection(Section):
    """``[disturbance]``: angular-acceleration disturbance d(t) of (5.45), rad/s²."""

    kind: Literal["none", "uniform", "constant"] = "none"
    bound: Vec3 = [0.5, 0.5, 0.5]
    hold: float = Field(0.01, gt=0)
    offset: Vec3 = [0.0, 0.0, 0.0]

    @field_validator("bound")
    @classmethod
    def _b(cls, v):
        if any(x < 0 for x in v):
            raise ValueError("bound must be >= 0 on every axis")
        return v


class LimitsSection(Section):
    """``[limits]``: divergence rules of SPEC 6.3."""

    theta_deg: float = Field(89.0, gt=0, le=90)
    position_error: float = Field(100.0, gt=0)
    rotor_force: float = Field(100.0, gt=0)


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
    limits: LimitsSection = LimitsSection()
    extra: dict[str, Any] = Field({}, description="scenario-runner settings (e.g. bisection ranges)")

    @field_validator("uncertainty")
    @classmethod
    def _unc(cls, v: dict[str, UncertaintyEntry]) -> dict[str, UncertaintyEntry]:
        for name in v:
            if name not in PLANT_PARAM_NAMES:
                raise ValueError(f"unknown plant parameter {name!r}; allowed: {', '.join(PLANT_PARAM_NAMES)}")
        return v

    def to_dict(self) -> dict[str, Any]:
        """Plain, TOML-serialisable resolved configuration (aliases used)."""
        return self.model_dump(by_alias=True, mode="json")


# --------------------------------------------------------------------------- errors and overrides
def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """One line per problem: ``dotted.field: message (got value)``."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"] if p != "__root__")
        where = f"{prefix}{loc}" if loc else prefix.rstrip(".") or "config"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        got = err.get("input")
        shown = (
            ""
            if err["type"] in ("extra_forbidden", "missing") or isinstance(got, dict)
            else f" (got {got!r})"
        )
        lines.append(f"{where}: {msg}{shown}")
    return "; ".join(lines)


def validate_quadrotor(data: dict[str, Any]) -> QuadrotorConfig:
    """Validate a plain configuration dict; raise ConfigError naming every bad field."""
    try:
        return QuadrotorConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None


def parse_value(text: str) -> Any:
    """Parse a ``--set`` value as a TOML literal; bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_assignment(item: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value (ConfigError if malformed)."""
    if "=" not in item:
        raise ConfigError(f"--set: expected dotted.key=value, got {item!r}")
    key, _, value = item.partition("=")
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set: malformed key {key!r}")
    return key, parse_value(value.strip())


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Return a deep copy of ``data`` with dotted-path overrides applied.

    Unknown paths are not rejected here; validation rejects them with the field name.
    """
    out = copy.deepcopy(data)
    for key, value in overrides.items():
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            nxt = node.get(part)
            if nxt is None:
                nxt = {}
                node[part] = nxt
            elif not isinstance(nxt, dict):
                raise ConfigError(f"{key}: {part!r} is a value, not a section")
            node = nxt
        node[parts[-1]] = value
    return out

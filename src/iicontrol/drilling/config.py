"""Validated configuration of one drilling variant (TOML data; pydantic v2).

Sections: ``[scenario]``, ``[sim]``, ``[plant]``, ``[initial]``,
``[reference]``, ``[inner]`` (a tagged union on ``controller``),
``[uncertainty.K_anis]`` and ``[uncertainty.WOB]``. A scenario file's
``[variants.<name>]`` tables and ``--set`` overrides are applied before
validation by the scenario registry (:mod:`iicontrol.scenarios.registry`, with
:func:`iicontrol.overrides.apply_overrides`), the same loader as the quadrotor's.
Units are SI; the independent variable is the drilled distance ``s`` in m, so
``sim.duration`` and the step ``sim.ds`` (alias ``sim.dt``) are in m, and the duration
must be a whole number of steps. Unknown keys are errors (a near miss gets a "did you
mean"); every error names the dotted field and the allowed range. A validated
configuration is immutable: assigning a field raises :class:`~iicontrol.errors.ConfigError`.

Defaults: thesis §8.4 ((8.31)-(8.34)) where it gives numbers, otherwise the
documented choices of docs/errata.md (chapter 8): the regularized C_f reading,
the exact-tracking reference law, step 1e-3 m (b and d whole numbers of steps),
zero history, the I&I and L1 gains below.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, ValidationError, field_validator, model_validator

from ..validation import ConfigTable, Integer, Real, config_error, name_tables
from .model import CF_SINGULAR_THRESHOLD, DrillingParams, check_constant_point

Positive = Annotated[Real, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[Real, Field(allow_inf_nan=False)]
NonNegative = Annotated[Real, Field(ge=0, allow_inf_nan=False)]


class _Model(ConfigTable):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ScenarioSection(_Model):
    """``[scenario]``: identity and how the scenario is run (names checked by the scenario registry)."""

    name: str = "drilling"
    description: str = ""
    thesis: str = ""
    plant: Literal["drilling"] = "drilling"
    runner: str = "variants"
    figures: str = "drilling_comparison"
    chapter: Annotated[Integer, Field(ge=4, le=8)] = 8


class SimSection(_Model):
    """``[sim]``: fixed-step integration over the drilled distance (classical RK4 by default)."""

    duration: Annotated[Real, Field(gt=0, le=1e5, allow_inf_nan=False)] = 200.0
    ds: Annotated[Real, Field(gt=0, le=10.0, allow_inf_nan=False)] = 1e-3
    integrator: Literal["rk4", "heun", "euler"] = "rk4"
    control: Literal["continuous"] = "continuous"
    seed: Annotated[Integer, Field(ge=0)] = 0
    save_every: Annotated[Integer, Field(ge=1)] = 10
    metrics_window: tuple[Finite, Finite] = (150.0, 200.0)
    divergence_error: Positive = 1.0

    @model_validator(mode="before")
    @classmethod
    def _dt_alias(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and "dt" in data:
            data = dict(data)
            if "ds" in data:
                raise ValueError("give the step as sim.ds or sim.dt, not both")
            data["ds"] = data.pop("dt")
        return data

    @model_validator(mode="after")
    def _check(self) -> SimSection:
        if self.metrics_window[0] > self.metrics_window[1]:
            raise ValueError(f"sim.metrics_window: need lo <= hi, got {list(self.metrics_window)}")
        steps = self.duration / self.ds
        if steps > 5e7:
            raise ValueError(f"sim.ds: duration/ds = {steps:.3g} steps; allowed <= 5e7")
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            # checked here, before any output directory is created: the distance is never rounded
            raise ValueError(
                f"duration {self.duration} must be a whole number of steps ds = {self.ds} "
                f"(got {steps:.6g} steps; e.g. sim.duration = {max(1, round(steps)) * self.ds:.10g})"
            )
        return self


_DEFAULTS = DrillingParams()  # one source of truth for the geometry defaults (8.32)


class PlantSection(_Model):
    """``[plant]``: EFFSZM geometry (8.32), parameters (8.31), C_f reading of (8.1) and the bound (8.33)."""

    a: Positive = _DEFAULTS.a
    b: Positive = _DEFAULTS.b
    c: Positive = _DEFAULTS.c
    d: Positive = _DEFAULTS.d
    K_flex: Positive = _DEFAULTS.K_flex
    K_anis: Positive = 1.0
    WOB: Positive = 5e4
    K_anis_nominal: Positive = _DEFAULTS.K_anis_nominal
    WOB_nominal: Positive = _DEFAULTS.WOB_nominal
    K_anis_range: tuple[Positive, Positive] = _DEFAULTS.K_anis_range
    WOB_range: tuple[Positive, Positive] = _DEFAULTS.WOB_range
    cf_formula: Literal["regularized", "literal"] = "regularized"
    cf_singular_threshold: Positive = CF_SINGULAR_THRESHOLD
    F_pad_max: Positive = _DEFAULTS.F_pad_max
    V_offset: Finite = 0.0
    V_amplitude: Finite = 0.0
    V_frequency: NonNegative = 0.0

    @model_validator(mode="after")
    def _check(self) -> PlantSection:
        if not (self.a < self.b < self.c < self.d):
            raise ValueError(
                f"plant geometry: need 0 < a < b < c < d, got a={self.a}, b={self.b}, c={self.c}, d={self.d}"
            )
        for name in ("K_anis", "WOB"):
            lo, hi = getattr(self, f"{name}_range")
            if lo > hi:
                raise ValueError(f"plant.{name}_range: need lo <= hi, got [{lo}, {hi}]")
            for key in (name, f"{name}_nominal"):
                v = getattr(self, key)
                if not lo <= v <= hi:
                    raise ValueError(f"plant.{key} = {v} outside the allowed range [{lo:g}, {hi:g}] (8.31)")
        return self

    def params(self) -> DrillingParams:
        """Return the immutable model parameters."""
        return DrillingParams(
            a=self.a, b=self.b, c=self.c, d=self.d, K_flex=self.K_flex,
            K_anis_nominal=self.K_anis_nominal, WOB_nominal=self.WOB_nominal,
            K_anis_range=tuple(self.K_anis_range), WOB_range=tuple(self.WOB_range),
            F_pad_max=self.F_pad_max,
        )


class InitialSection(_Model):
    """``[initial]``: H(0) and the constant history H on [−d, 0) (default both 0: a consistent history)."""

    H: Finite = 0.0
    history: Finite = 0.0


class ReferenceSection(_Model):
    """``[reference]``: ``sine-ramp`` H_ref = A sin(ω s) + slope·s + offset, or ``piecewise-psi``."""

    kind: Literal["sine-ramp", "piecewise-psi"] = "sine-ramp"
    amplitude: Finite = 0.1
    frequency: NonNegative = 0.05
    slope: Finite = 0.005
    offset: Finite = 0.0
    psi_breakpoints: list[Positive] = Field(default_factory=lambda: [50.0, 120.0])
    psi_values: list[Finite] = Field(default_factory=lambda: [0.0, 0.02, 0.01])

    @model_validator(mode="after")
    def _check(self) -> ReferenceSection:
        bp = self.psi_breakpoints
        if any(b2 <= b1 for b1, b2 in zip(bp, bp[1:], strict=False)):
            raise ValueError(f"reference.psi_breakpoints: must be strictly increasing, got {bp}")
        if len(self.psi_values) != len(bp) + 1:
            raise ValueError(
                f"reference.psi_values: need len(psi_breakpoints) + 1 = {len(bp) + 1} values, "
                f"got {len(self.psi_values)}"
            )
        return self


class IIInner(_Model):
    """``[inner]`` for ``ii-adaptive``: (8.12) made implementable (:mod:`iicontrol.drilling.adaptive_ii`)."""

    controller: Literal["ii-adaptive"]
    K: Positive = 1.0
    gamma: tuple[Positive, Positive, Positive, Positive] = (5.0, 5.0, 5.0, 0.5)
    lambda_u: Positive = 50.0
    theta4_min: Positive = 0.3
    theta_hat0: tuple[Finite, Finite, Finite, Finite] | None = None
    reference_law: Literal["exact", "literal"] = "exact"


class L1Inner(_Model):
    """``[inner]`` for ``l1-adaptive``: (8.23)-(8.28) with the normalised input (:mod:`iicontrol.drilling.adaptive_l1`).

    ``theta_hat0`` is (θ̂0, θ̂1, θ̂2, σ̂, ω̂) at s = 0; default the nominal values.
    ``reference_law`` defaults to the thesis's ``literal`` k_g r = a_m H_ref (8.26).
    """

    controller: Literal["l1-adaptive"]
    a_m: Positive = 2.0
    Q: Positive = 1.0
    k_g: Positive | None = None
    k: Positive = 20.0
    Gamma: Positive = 2e4
    bounds: tuple[Positive, Positive, Positive, Positive] = (60.0, 60.0, 60.0, 60.0)
    omega_bounds: tuple[Positive, Positive] = (0.5, 20.0)
    eps: Positive = 0.1
    theta_hat0: tuple[Finite, Finite, Finite, Finite, Finite] | None = None
    reference_law: Literal["exact", "literal"] = "literal"

    @field_validator("bounds", mode="before")
    @classmethod
    def _scalar_bound(cls, v: Any) -> Any:
        return (v, v, v, v) if isinstance(v, (int, float)) else v

    @model_validator(mode="after")
    def _check(self) -> L1Inner:
        lo, hi = self.omega_bounds
        if not lo < hi:
            raise ValueError(f"inner.omega_bounds: need 0 < omega_l < omega_u, got [{lo}, {hi}]")
        if self.theta_hat0 is not None:
            th = self.theta_hat0
            for i, name in enumerate(("theta0", "theta1", "theta2", "sigma")):
                if abs(th[i]) > self.bounds[i]:
                    b = self.bounds[i]
                    raise ValueError(f"inner.theta_hat0: {name} = {th[i]} outside [-{b}, {b}]")
            if not lo <= th[4] <= hi:
                raise ValueError(f"inner.theta_hat0: omega = {th[4]} outside inner.omega_bounds [{lo}, {hi}]")
        return self


class KnownInner(_Model):
    """``[inner]`` for ``known-parameters``: (8.5) with the true parameters (baseline, F18)."""

    controller: Literal["known-parameters"]
    K: Positive = 1.0
    reference_law: Literal["exact", "literal"] = "exact"


class OpenLoopInner(_Model):
    """``[inner]`` for ``open-loop``: F_pad(s) = F_offset + F_amplitude sin(F_frequency s), N."""

    controller: Literal["open-loop"]
    F_offset: Finite = 0.0
    F_amplitude: Finite = 0.0
    F_frequency: NonNegative = 0.0


Inner = Annotated[IIInner | L1Inner | KnownInner | OpenLoopInner, Field(discriminator="controller")]

_GAUSS_DEFAULTS = {
    "K_anis": {"mean": 5.5, "sd": 1.5},
    "WOB": {"mean": 6.95e4, "sd": 6.5e3},
}


class ParameterProcess(_Model):
    """``[uncertainty.<K_anis|WOB>]``: ``constant`` or ``gauss`` (the "gaussian" parameters of thesis §8.4).

    ``gauss``: clip(N(mean, sd²), lo, hi) resampled every ``hold`` m and low-pass
    filtered with distance constant ``tau`` m, starting at the first sample
    (:mod:`iicontrol.drilling.signals`); lo/hi default to the plant range.
    """

    kind: Literal["constant", "gauss"] = "constant"
    value: Positive | None = None
    mean: Positive | None = None
    sd: NonNegative | None = None
    lo: Positive | None = None
    hi: Positive | None = None
    hold: Positive = 5.0
    tau: NonNegative = 1.0


class UncertaintySection(_Model):
    """``[uncertainty]``: processes of the unknown parameters."""

    K_anis: ParameterProcess = ParameterProcess()
    WOB: ParameterProcess = ParameterProcess()


class DrillingConfig(_Model):
    """A complete drilling configuration (one variant, fully resolved)."""

    scenario: ScenarioSection = ScenarioSection()
    sim: SimSection = SimSection()
    plant: PlantSection = PlantSection()
    initial: InitialSection = InitialSection()
    reference: ReferenceSection = ReferenceSection()
    inner: Inner = Field(default_factory=lambda: IIInner(controller="ii-adaptive"))
    uncertainty: UncertaintySection = UncertaintySection()

    @field_validator("inner", mode="before")
    @classmethod
    def _default_controller(cls, v: Any) -> Any:
        # an [inner] table without ``controller`` holds gains of the default controller
        if isinstance(v, Mapping) and "controller" not in v:
            return {"controller": "ii-adaptive", **v}
        return v

    @model_validator(mode="after")
    def _check(self) -> DrillingConfig:
        pl = self.plant
        for name in ("K_anis", "WOB"):
            proc: ParameterProcess = getattr(self.uncertainty, name)
            lo_r, hi_r = getattr(pl, f"{name}_range")
            if proc.kind == "constant":
                v = proc.value if proc.value is not None else getattr(pl, name)
                if not lo_r <= v <= hi_r:
                    raise ValueError(
                        f"uncertainty.{name}.value = {v} outside the allowed range [{lo_r:g}, {hi_r:g}]"
                    )
            else:
                lo = proc.lo if proc.lo is not None else lo_r
                hi = proc.hi if proc.hi is not None else hi_r
                if not (lo_r <= lo <= hi <= hi_r):
                    raise ValueError(
                        f"uncertainty.{name}: clip interval [{lo:g}, {hi:g}] must lie in the plant range "
                        f"[{lo_r:g}, {hi_r:g}]"
                    )
        if self.uncertainty.K_anis.kind == "constant" and self.uncertainty.WOB.kind == "constant":
            K, W = self.constant_point()
            check_constant_point(K, W, pl.cf_formula, pl.params(), "plant.K_anis", pl.cf_singular_threshold)
        return self

    def constant_point(self) -> tuple[float, float]:
        """(K_anis, WOB) used when the processes are constant."""
        u = self.uncertainty
        K = u.K_anis.value if u.K_anis.value is not None else self.plant.K_anis
        W = u.WOB.value if u.WOB.value is not None else self.plant.WOB
        return K, W

    def process(self, name: str) -> dict[str, float]:
        """Return the resolved gauss parameters (mean, sd, lo, hi, hold, tau) of ``uncertainty.<name>``."""
        proc: ParameterProcess = getattr(self.uncertainty, name)
        lo_r, hi_r = getattr(self.plant, f"{name}_range")
        d = _GAUSS_DEFAULTS[name]
        return {
            "mean": proc.mean if proc.mean is not None else d["mean"],
            "sd": proc.sd if proc.sd is not None else d["sd"],
            "lo": proc.lo if proc.lo is not None else lo_r,
            "hi": proc.hi if proc.hi is not None else hi_r,
            "hold": proc.hold,
            "tau": proc.tau,
        }

    def resolved(self) -> dict[str, Any]:
        """Plain data of this config (what a run directory's config.toml holds)."""
        return self.model_dump(mode="json")


INNER_CONTROLLERS = ("ii-adaptive", "l1-adaptive", "known-parameters", "open-loop")
"""Values of ``inner.controller``, the tag of the ``[inner]`` union."""

_TAG_IN_PATH = re.compile(r"\binner\.(?:" + "|".join(re.escape(t) for t in INNER_CONTROLLERS) + r")(?=[.:])")


def validate_config(data: Mapping[str, Any]) -> DrillingConfig:
    """Validate plain data (a parsed TOML, variant and overrides applied) into a :class:`DrillingConfig`.

    Raises:
        ConfigError: One entry per problem, each naming the dotted field and the allowed values
            (:func:`iicontrol.overrides.format_validation_error`; the union tag that pydantic puts in
            the path of an ``[inner]`` error is left out, so the path is the one ``--set`` takes).

    """
    try:
        return DrillingConfig.model_validate(dict(data))
    except ValidationError as exc:
        error = config_error(exc, model=DrillingConfig)
        raise type(error)(_TAG_IN_PATH.sub("inner", str(error))) from None


def steps_of(cfg: DrillingConfig) -> int:
    """Return the number of steps of ``sim.duration`` (a whole number of ``sim.ds``, checked by validation)."""
    return int(round(cfg.sim.duration / cfg.sim.ds))


name_tables(DrillingConfig)

"""The scenario file's runner settings: runner names, figure-set names and one typed section per runner.

``[scenario] runner`` names how a scenario is run (default ``variants``: every variant simulated,
saved and compared in figures); ``[scenario] figures`` names the comparison figure set. Both are
checked against :data:`RUNNER_NAMES` and :data:`FIGURE_SETS` when the scenario is loaded, so a
bad name is a :class:`~iicontrol.errors.ConfigError` before anything runs; the functions behind
the names are bound in :mod:`iicontrol.experiments.registry` and :mod:`iicontrol.plots.sets`.

A runner's settings live in its own table (:data:`RUNNER_SECTIONS`), e.g. ``[uncertain]`` for
``runner = "uncertain"``, addressable with ``--set uncertain.a_max=20``. Every section forbids
unknown keys, so a mistyped key is an error that names it and the allowed ones.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, ValidationError, model_validator

from ..errors import ConfigError, UnknownNameError, did_you_mean
from ..validation import ConfigTable, Flag, Integer, Real, config_error

RUNNER_NAMES = (
    "variants",
    "uncertain",
    "stability_map",
    "robustness_bound",
    "k_sensitivity",
    "observers",
    "adaptive",
    "drilling-cf-table",
)
"""Every runner a scenario can name in ``[scenario] runner``."""

FIGURE_SETS: dict[str, tuple[str, ...]] = {
    "quadrotor": ("chapter5_comparison", "chapter5_uncertain", "chapter6_observers", "chapter7_adaptive"),
    "drilling": ("drilling_comparison",),
}
"""Comparison figure sets a scenario of each plant can name in ``[scenario] figures`` (first: the default)."""


Number = Annotated[Real, Field(allow_inf_nan=False)]
Positive = Annotated[Number, Field(gt=0)]
NonNegative = Annotated[Number, Field(ge=0)]


class RunnerSection(ConfigTable):
    """Base of every runner section: unknown keys are errors, the settings are immutable once validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=True)


class UncertainSection(RunnerSection):
    """``[uncertain]``: the ``A*`` search by bisection and the amplitude the variants run at (thesis 5.4.2).

    ``A*`` is the smallest relative amplitude of ``k_r(t)``, ``I_R(t)`` at which
    ``a_star_controller`` is not stable; every variant then runs at ``amplitude_factor · A*``,
    or at ``fallback_amplitude`` (default ``a_max``) when no ``A* <= a_max`` exists.
    ``amplitude`` skips the search.
    """

    amplitude_factor: Positive = 1.0
    a_star_controller: str = "backstepping"
    a_min: Positive = 0.01
    a_max: Positive = 50.0
    rel_tol: Annotated[Positive, Field(le=0.5)] = 0.01
    fallback_amplitude: NonNegative | None = None
    coarse: Annotated[Integer, Field(ge=2)] = 16
    per_round: Annotated[Integer, Field(ge=1)] = 3
    amplitude: NonNegative | None = None

    @model_validator(mode="after")
    def _range(self) -> UncertainSection:
        if self.a_max <= self.a_min:
            raise ValueError(f"a_max must be > a_min = {self.a_min:g} (got {self.a_max!r})")
        from ..quadrotor.controllers.registry import controller_names

        if self.a_star_controller not in controller_names():
            raise ValueError(
                f"a_star_controller: unknown controller {self.a_star_controller!r}"
                f"{did_you_mean(self.a_star_controller, controller_names())}; allowed: {', '.join(controller_names())}"
            )
        return self

    @property
    def fallback(self) -> float:
        """Amplitude used when no ``A*`` exists up to ``a_max``."""
        return self.a_max if self.fallback_amplitude is None else self.fallback_amplitude


class StabilityMapSection(RunnerSection):
    """``[stability_map]``: log-spaced amplitudes × frequency multipliers (thesis 5.4.2, beyond)."""

    amplitude_min: Positive = 0.1
    amplitude_max: Positive = 50.0
    n_amplitudes: Annotated[Integer, Field(ge=2)] = 30
    frequency_multipliers: Annotated[list[Positive], Field(min_length=1)] = [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0]

    @model_validator(mode="after")
    def _range(self) -> StabilityMapSection:
        if self.amplitude_max <= self.amplitude_min:
            raise ValueError(f"amplitude_max must be > amplitude_min = {self.amplitude_min:g}")
        return self


class RobustnessBoundSection(RunnerSection):
    """``[robustness_bound]``: Theorem 5.2 (corrected) beside simulations at these amplitudes.

    ``theta`` is θ of (5.57); ``Q`` the weight of (5.55): a number, a 2 × 2 or a 6 × 6 matrix.
    """

    amplitudes: Annotated[list[NonNegative], Field(min_length=1)] = [0.0, 0.01, 0.1, 1.0]
    theta: Annotated[Positive, Field(le=1.0)] = 0.5
    Q: Number | list[list[Number]] = 1.0


class KSensitivitySection(RunnerSection):
    """``[k_sensitivity]``: factors on the plant's thrust coefficient k, controllers consistent or mismatched."""

    k_factors: Annotated[list[Positive], Field(min_length=1)] = [0.5, 1.0, 2.0]
    assumptions: Annotated[list[Literal["consistent", "mismatched"]], Field(min_length=1)] = [
        "consistent",
        "mismatched",
    ]


class ObserversSection(RunnerSection):
    """``[observers]``: matched tuning and the trade-off sweep of the chapter 6 comparison (thesis 6.4).

    ``pole_ratio``: faster / slower Luenberger pole (the thesis's 12/8); ``tradeoff_lambda``:
    I&I gains of the sweep, 1/s; ``tradeoff_slow_poles``: Luenberger slower poles of the sweep,
    1/s (empty: the matched poles of every ``tradeoff_lambda`` plus the thesis's slower pole);
    ``compare``: run the matched-tuning comparison and the sweep when both variants run.
    """

    pole_ratio: Annotated[Number, Field(gt=1.0)] = 1.5
    tradeoff_lambda: list[Positive] = [1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0, 30.0, 50.0]
    tradeoff_slow_poles: list[Positive] = []
    compare: Flag = True


class AdaptiveSection(RunnerSection):
    """``[adaptive]``: the rate set of the L1 condition and the L1 adaptation gains of the sweep (thesis 7.3).

    ``l1_rate_bound`` ρ (rad/s) and ``l1_omega_max`` (rad/s): the set ``‖ν2‖∞ <= ρ``,
    ``|Ω| <= Ω_max`` over which the Lipschitz bound L of ``‖G‖_L1 L < 1`` is evaluated;
    ``l1_gamma_sweep``: adaptation gains Γ of the smoothness sensitivity (metrics only; empty: none).
    """

    l1_rate_bound: Positive = 3.0
    l1_omega_max: Positive = 400.0
    l1_gamma_sweep: list[Positive] = [1e3, 1e4, 1e5, 1e6]


class CfReadingsSection(RunnerSection):
    """``[cf_readings]``: the chapter 8 cases run under each reading of ``C_f`` (8.1)."""

    cases: list[str] = []
    readings: Annotated[list[Literal["regularized", "literal"]], Field(min_length=1)] = ["regularized", "literal"]


RUNNER_SECTIONS: dict[str, tuple[str, type[RunnerSection]]] = {
    "uncertain": ("uncertain", UncertainSection),
    "stability_map": ("stability_map", StabilityMapSection),
    "robustness_bound": ("robustness_bound", RobustnessBoundSection),
    "k_sensitivity": ("k_sensitivity", KSensitivitySection),
    "observers": ("observers", ObserversSection),
    "adaptive": ("adaptive", AdaptiveSection),
    "drilling-cf-table": ("cf_readings", CfReadingsSection),
}
"""Runner name -> (table name, section model) for the runners that take settings."""


def section_name(runner: str) -> str | None:
    """Table holding ``runner``'s settings (None: the runner takes none)."""
    entry = RUNNER_SECTIONS.get(runner)
    return entry[0] if entry else None


def validate_section(runner: str, data: Any) -> RunnerSection | None:
    """Validate the settings table of ``runner`` (None for a runner without settings).

    Raises:
        ConfigError: Naming ``<table>.<key>`` and the problem (an unknown key names the allowed ones).

    """
    entry = RUNNER_SECTIONS.get(runner)
    if entry is None:
        return None
    name, model = entry
    if not isinstance(data, dict):
        raise ConfigError(f"{name}: must be a table of settings (got {data!r})")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, prefix=f"{name}.", model=model) from None


def check_names(meta: Any, plant: str) -> None:
    """Check ``[scenario] runner`` and ``[scenario] figures`` against the known names.

    Raises:
        ConfigError: For an unknown runner or figure set, naming the allowed ones.

    """
    if not isinstance(meta, dict):
        raise ConfigError(f"scenario: must be a table (got {meta!r})")
    runner = meta.get("runner", "variants")
    if runner not in RUNNER_NAMES:
        raise UnknownNameError(
            f"scenario.runner: unknown runner {runner!r}{did_you_mean(runner, RUNNER_NAMES)}; "
            f"allowed: {', '.join(RUNNER_NAMES)}"
        )
    sets = FIGURE_SETS.get(plant, ())
    figures = meta.get("figures", sets[0] if sets else None)
    if sets and figures not in sets:
        raise UnknownNameError(
            f"scenario.figures: unknown figure set {figures!r} for a {plant} scenario"
            f"{did_you_mean(figures, sets)}; allowed: {', '.join(sets)}"
        )


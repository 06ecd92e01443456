"""The scenario registry: one loader for both plants, runner and figure names checked at load, typed settings."""

from __future__ import annotations

from pathlib import Path

import pytest

from iicontrol.drilling.config import DrillingConfig
from iicontrol.errors import ConfigError, UnknownNameError
from iicontrol.quadrotor.config import QuadrotorConfig
from iicontrol.scenarios.registry import load_scenario, scenario_names
from iicontrol.scenarios.runner_options import (
    FIGURE_SETS,
    RUNNER_NAMES,
    RUNNER_SECTIONS,
    AdaptiveSection,
    ObserversSection,
    UncertainSection,
)


def test_one_loader_validates_both_plants() -> None:
    quad = load_scenario("ch5-nominal").validate("ii", {"sim.duration": 2.0})
    drill = load_scenario("ch8-ii-case1").validate("matched", {"sim.duration": 5.0})
    assert isinstance(quad, QuadrotorConfig) and quad.inner.controller == "ii"
    assert isinstance(drill, DrillingConfig) and drill.inner.reference_law == "literal" and drill.inner.K == 2.0
    assert drill.sim.duration == 5.0 and drill.scenario.name == "ch8-ii-case1"


@pytest.mark.parametrize("name", scenario_names())
def test_every_shipped_scenario_loads_and_validates(name: str) -> None:
    scn = load_scenario(name)
    assert scn.runner in RUNNER_NAMES and scn.figures in FIGURE_SETS[scn.plant]
    if scn.runner != "drilling-cf-table":  # a table of other scenarios, with no configuration of its own
        for variant in scn.variant_names():
            scn.validate(variant)
    options = scn.options()
    assert (options is None) == (scn.section is None)


def test_runner_settings_are_typed_and_overridable() -> None:
    scn = load_scenario("ch5-uncertain-below")
    opts = scn.options()
    assert isinstance(opts, UncertainSection)
    assert (opts.amplitude_factor, opts.a_max, opts.fallback, opts.coarse) == (0.8, 50.0, 50.0, 16)
    assert scn.options({"uncertain.a_max": 20, "uncertain.amplitude": 0.3}).a_max == 20.0
    assert isinstance(load_scenario("ch6-observers").options(), ObserversSection)
    assert load_scenario("ch7-adaptive").options() == AdaptiveSection(l1_gamma_sweep=[1e3, 1e4, 1e5, 1e6])
    assert load_scenario("ch5-nominal").options() is None
    # the runner's table is not part of the plant configuration
    assert "uncertain" not in scn.validate("ii").to_dict()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"uncertain.a_maxx": 1.0}, r"uncertain\.a_maxx: unknown key \(allowed keys of \[uncertain\]: amplitude_"),
        ({"uncertain.rel_tol": 0.9}, r"uncertain\.rel_tol: Input should be less than or equal to 0\.5"),
        ({"uncertain.a_max": 0.001}, r"uncertain: a_max must be > a_min = 0\.01 \(got 0\.001\)"),
        ({"uncertain.coarse": 2.5}, r"uncertain\.coarse: Input should be a valid integer"),
        ({"uncertain.amplitude_factor": True}, r"uncertain\.amplitude_factor: .*not a boolean"),
        ({"uncertain.a_star_controller": "pid"}, r"a_star_controller: unknown controller 'pid'"),
    ],
)
def test_bad_settings_name_the_key(overrides: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenario("ch5-uncertain-below").options(overrides)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ('runner = "bisect"', r"scenario\.runner: unknown runner 'bisect'; allowed: variants, uncertain"),
        ('figures = "chapter9"', r"scenario\.figures: unknown figure set 'chapter9' for a quadrotor scenario"),
        ('plant = "boat"', r"scenario\.plant: unknown plant 'boat'; allowed: quadrotor, drilling"),
    ],
)
def test_names_are_checked_when_the_file_is_loaded(tmp_path: Path, table: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(f"[scenario]\n{table}\n")
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)


def test_a_section_of_another_runner_is_an_unknown_key(tmp_path: Path) -> None:
    path = tmp_path / "mixed.toml"
    path.write_text('[scenario]\nrunner = "uncertain"\n[stability_map]\nn_amplitudes = 3\n')
    scn = load_scenario(path)
    with pytest.raises(ConfigError, match=r"^mixed/ii: stability_map: unknown key .*of runner 'stability_map'"):
        scn.validate("ii")
    with pytest.raises(ConfigError, match=r"figures: unknown figure set 'x'"):
        scn.validate("ii", {"scenario.figures": "x"})


def test_unknown_names() -> None:
    with pytest.raises(UnknownNameError, match=r"unknown scenario 'nope'; allowed: ch5-k-sensitivity"):
        load_scenario("nope")
    with pytest.raises(UnknownNameError, match=r"--controller: unknown controller 'pid'"):
        load_scenario("ch5-nominal").with_controller_variant("pid")


def test_runner_and_figure_names_are_bound_to_functions() -> None:
    from iicontrol.experiments.registry import RUNNERS
    from iicontrol.plots.sets import COMPARISON_SETS

    assert tuple(RUNNERS) == RUNNER_NAMES
    assert set(RUNNER_SECTIONS) <= set(RUNNER_NAMES)
    assert set(COMPARISON_SETS) == {name for sets in FIGURE_SETS.values() for name in sets}

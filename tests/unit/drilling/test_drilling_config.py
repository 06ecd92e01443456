"""Drilling scenario configuration: validation errors name the field and the allowed range."""

from __future__ import annotations

import tomllib

import pytest
from pydantic import ValidationError

from iicontrol.drilling.config import DrillingConfig, validate_config
from iicontrol.drilling.simulate import simulate_drilling
from iicontrol.errors import ConfigError, UnknownNameError
from iicontrol.scenarios.registry import load_scenario, scenario_names

DRILLING_SCENARIOS = (
    "ch8-ii-case1", "ch8-ii-case2", "ch8-ii-case3", "ch8-l1-nominal", "ch8-l1-case1", "ch8-l1-case2", "ch8-l1-case3",
)


def test_defaults_are_the_documented_values():
    cfg = validate_config({})
    assert cfg.sim.ds == 1e-3 and cfg.sim.duration == 200.0 and cfg.sim.integrator == "rk4"
    assert cfg.plant.cf_formula == "regularized"
    inner = cfg.inner
    assert inner.controller == "ii-adaptive"
    assert inner.K == 1.0 and inner.gamma == (5.0, 5.0, 5.0, 0.5) and inner.lambda_u == 50.0
    assert inner.theta4_min == 0.3 and inner.reference_law == "exact"
    l1 = validate_config({"inner": {"controller": "l1-adaptive"}}).inner
    assert (l1.a_m, l1.k, l1.Gamma, l1.bounds, l1.omega_bounds) == (2.0, 20.0, 2e4, (60.0,) * 4, (0.5, 20.0))


def test_unknown_key_is_an_error():
    with pytest.raises(ConfigError, match=r"plant.K_anys: unknown key"):
        validate_config({"plant": {"K_anys": 2.0}})
    with pytest.raises(ValidationError, match=r"Extra inputs are not permitted"):
        DrillingConfig.model_validate({"inner": {"controller": "l1-adaptive", "gamma": [1, 1, 1, 1]}})


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        ({"plant": {"K_anis": 12.0}}, r"plant.K_anis = 12.0 outside the allowed range \[1, 10\]"),
        ({"plant": {"WOB": 1e4}}, r"plant.WOB = 10000.0 outside the allowed range \[50000, 89000\]"),
        ({"plant": {"a": 1.0}}, r"need 0 < a < b < c < d"),
        ({"sim": {"ds": -1.0}}, r"sim.ds: Input should be greater than 0 \(got -1.0\)"),
        ({"sim": {"integrator": "rk45"}}, r"sim.integrator: Input should be 'rk4', 'heun' or 'euler'"),
        ({"inner": {"controller": "pid"}}, r"inner: Input tag 'pid' found using 'controller' does not match"),
        ({"inner": {"controller": "ii-adaptive", "K": 0.0}}, r"^inner.K: Input should be greater than 0"),
        ({"inner": {"controller": "l1-adaptive", "Gamma": -1}}, r"^inner.Gamma: Input should be greater than 0"),
        ({"inner": {"controller": "l1-adaptive", "omega_bounds": [5.0, 1.0]}}, r"need 0 < omega_l < omega_u"),
        (
            {"reference": {"kind": "piecewise-psi", "psi_values": [0.1]}},
            r"need len\(psi_breakpoints\) \+ 1 = 3",
        ),
        (
            {"uncertainty": {"K_anis": {"kind": "gauss", "lo": 0.5}}},
            r"uncertainty.K_anis: clip interval \[0.5, 10\]",
        ),
        ({"sim": {"ds": 1e-3, "dt": 1e-3}}, r"give the step as sim.ds or sim.dt, not both"),
    ],
)
def test_invalid_values_name_the_field(data, pattern):
    with pytest.raises(ConfigError, match=pattern):
        validate_config(data)


def test_dt_is_an_alias_of_ds():
    assert validate_config({"sim": {"dt": 5e-4}}).sim.ds == 5e-4


def test_step_larger_than_the_delay_is_reported_by_the_run():
    cfg = validate_config({"sim": {"ds": 1.0, "duration": 10.0}})
    with pytest.raises(ConfigError, match=r"sim.ds: step 1.0 exceeds the smallest delay \(plant.b = 0.953\)"):
        simulate_drilling(cfg)


def test_the_registry_ships_these_drilling_cases():
    loaded = [load_scenario(n) for n in scenario_names()]
    shipped = {s.name for s in loaded if s.plant == "drilling" and s.runner == "variants"}
    assert shipped == set(DRILLING_SCENARIOS)


@pytest.mark.parametrize("name", DRILLING_SCENARIOS)
def test_shipped_scenarios_validate_in_every_variant(name):
    scn = load_scenario(name)
    assert scn.name == name and scn.plant == "drilling"
    for variant in scn.variant_names():
        cfg = scn.validate(variant)
        assert isinstance(cfg, DrillingConfig)
        assert cfg.scenario.plant == "drilling" and cfg.scenario.name == name
        # the resolved config round-trips (it is what config.toml holds)
        assert validate_config(cfg.resolved()) == cfg


def test_matched_variant_is_the_thesis_literal_law_with_k_equal_a_m():
    scn = load_scenario("ch8-ii-case1")
    cfg = scn.validate("matched")
    assert cfg.inner.reference_law == "literal" and cfg.inner.K == 2.0
    main = scn.validate("ii-adaptive")
    assert main.inner.reference_law == "exact" and main.inner.K == 1.0


def test_overrides_and_unknown_variants():
    scn = load_scenario("ch8-l1-case1")
    cfg = scn.validate("l1-adaptive", {"sim.duration": 5.0, "plant.cf_formula": "literal"})
    assert cfg.sim.duration == 5.0 and cfg.plant.cf_formula == "literal"
    with pytest.raises(UnknownNameError, match=r"unknown variant 'matched' of ch8-l1-case1; allowed: l1-adaptive"):
        scn.validate("matched")
    with pytest.raises(ConfigError, match=r"ch8-l1-case1/l1-adaptive: inner.k: Input should be greater than 0"):
        scn.validate("l1-adaptive", {"inner.k": -2.0})
    with pytest.raises(UnknownNameError, match=r"unknown scenario 'ch8-foo'"):
        load_scenario("ch8-foo")


def test_a_drilling_scenario_file_is_plain_toml(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(
        '[scenario]\nname = "mine"\nplant = "drilling"\n[sim]\nduration = 3.0\n'
        '[variants.slow]\n"inner.K" = 0.5\n'
    )
    with open(path, "rb") as fh:
        assert tomllib.load(fh)["sim"]["duration"] == 3.0
    cfg = load_scenario(path).validate("slow")
    assert cfg.scenario.name == "mine" and cfg.sim.duration == 3.0 and cfg.inner.K == 0.5
    bad = tmp_path / "bad.toml"
    bad.write_text("[sim\n")
    with pytest.raises(ConfigError, match=r"invalid TOML"):
        load_scenario(bad)

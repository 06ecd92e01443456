"""Scenario schema: errors name the field, scalar vectors, dotted overrides, TOML literals."""

from __future__ import annotations

import math
import tomllib

import pytest

from iicontrol.errors import ConfigError
from iicontrol.overrides import apply_overrides, parse_assignment, parse_value
from iicontrol.quadrotor.config import QuadrotorConfig, validate_quadrotor
from iicontrol.scenarios.registry import load_scenario
from iicontrol.sim.result import write_config_toml


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"inner": {"mu": -1}}, r"^inner\.mu: mu must be > 0 and finite on every axis \(got -1\)$"),
        ({"inner": {"gamma": [1.0, 0.0, 2.0]}}, r"^inner\.gamma: gamma must be > 0"),
        ({"sim": {"dt": 0}}, r"^sim\.dt: Input should be greater than 0"),
        ({"sim": {"dt": 0.5}}, r"^sim\.dt: Input should be less than or equal to 0\.1"),
        (
            {"sim": {"duration": 2.0, "dt": 0.003}},
            r"^sim: duration 2\.0 must be a whole number of steps dt = 0\.003",
        ),
        ({"inner": {"foo": 1}}, r"^inner\.foo: unknown key \(allowed keys of \[inner\]: controller, [^)]*\)$"),
        ({"simulation": {}}, r"^simulation: unknown key \(allowed keys of the configuration: scenario, sim, "),
        (
            {"uncertainty": {"k_r": {"amplitud": 0.5}}},
            r"^uncertainty\.k_r\.amplitud: unknown key .*\(did you mean 'uncertainty\.k_r\.amplitude'\?\)$",
        ),
        (
            {"uncertainty": {"mass": {"amplitude": 0.5}}},
            r"^uncertainty: unknown plant parameter 'mass'; allowed: m, g",
        ),
        (
            {"inner": {"controller": "pid"}},
            r"^inner\.controller: Input should be 'ii', 'ii-literal', 'backstepping'",
        ),
        (
            {"inner": {"mu": [1.0, 2.0]}},
            r"^inner\.mu: must be a number or a list of 3 numbers \(got \[1\.0, 2\.0\]\)$",
        ),
        (
            {"initial": {"attitude": [0, 1.6, 0]}},
            r"^initial\.attitude: pitch attitude\[1\] must satisfy \|theta\| < 89 deg",
        ),
        ({"reference": {"omega": math.inf}}, r"^reference: omega must be finite$"),
        ({"observer": {"poles": [8.0]}}, r"^observer\.poles: poles must be two positive numbers"),
        ({"sensor": {"rate": 0}}, r"^sensor\.rate: Input should be greater than 0"),
        ({"plant": {"m": -0.5}}, r"^plant\.m: Input should be greater than 0"),
        ({"inner": {"nominal": {"mass": 1.0}}}, r"^inner\.nominal: unknown plant parameter 'mass'"),
    ],
)
def test_schema_errors_name_the_field_on_one_line(data, message):
    with pytest.raises(ConfigError, match=message) as info:
        validate_quadrotor(data)
    assert "\n" not in str(info.value)


def test_several_errors_are_reported_together():
    with pytest.raises(ConfigError, match=r"sim\.dt: .*; inner\.mu: ") as info:
        validate_quadrotor({"inner": {"mu": -1}, "sim": {"dt": -1}})
    assert "\n" not in str(info.value)


def test_defaults_are_the_pinned_defaults():
    cfg = validate_quadrotor({})
    assert (cfg.sim.duration, cfg.sim.dt, cfg.sim.integrator, cfg.sim.control) == (
        30.0,
        1e-3,
        "rk4",
        "continuous",
    )
    assert cfg.outer.kp == cfg.outer.kd == [4.0] * 3
    assert (cfg.inner.mu, cfg.inner.gamma, cfg.inner.Lambda) == ([8.0] * 3, [20.0] * 3, [15.0] * 3)
    assert (cfg.inner.Gamma1, cfg.inner.Gamma2, cfg.inner.T) == ([6.0] * 3, [20.0] * 3, [50.0] * 3)
    assert cfg.observer.lambda_ == [5.0] * 3 and cfg.observer.poles == [8.0, 12.0]
    assert (cfg.reference.radius, cfg.reference.omega, cfg.reference.climb_rate) == (1.0, 0.5, 0.1)
    assert cfg.initial.position == [1.0, 0.0, 0.0]
    assert cfg.plant.params().d_y == pytest.approx(0.02396, abs=5e-6)


@pytest.mark.parametrize("field", ["mu", "gamma", "Lambda", "Gamma1", "Gamma2", "T"])
def test_vectors_accept_scalars(field):
    cfg = validate_quadrotor({"inner": {field: 12}})
    assert getattr(cfg.inner, field) == [12.0, 12.0, 12.0]
    cfg = validate_quadrotor({"inner": {field: [1, 2.5, 3]}})
    assert getattr(cfg.inner, field) == [1.0, 2.5, 3.0]


def test_observer_lambda_is_addressed_by_its_toml_name():
    cfg = validate_quadrotor({"observer": {"kind": "ii", "lambda": 7}})
    assert cfg.observer.lambda_ == [7.0] * 3
    assert cfg.to_dict()["observer"]["lambda"] == [7.0] * 3


def test_dotted_overrides_create_and_replace_nested_keys():
    base = {"inner": {"mu": 1.0}, "sim": {"duration": 5.0}}
    out = apply_overrides(base, {"inner.gamma": 3, "uncertainty.k_r.amplitude": 0.5, "sim.duration": 2.0})
    assert out == {
        "inner": {"mu": 1.0, "gamma": 3},
        "sim": {"duration": 2.0},
        "uncertainty": {"k_r": {"amplitude": 0.5}},
    }
    assert base == {"inner": {"mu": 1.0}, "sim": {"duration": 5.0}}  # not mutated
    cfg = validate_quadrotor(out)
    assert cfg.uncertainty["k_r"].amplitude == 0.5 and cfg.uncertainty["k_r"].kind == "sine"


def test_override_below_a_value_is_an_error():
    with pytest.raises(ConfigError, match=r"^inner\.mu\.x: 'mu' is a value, not a section$"):
        apply_overrides({"inner": {"mu": 1.0}}, {"inner.mu.x": 3})


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("10", 10),
        ("1e-3", 1e-3),
        ("-0.5", -0.5),
        ("[0.5, 0, 0]", [0.5, 0, 0]),
        ("true", True),
        ('"ii"', "ii"),
        ("backstepping", "backstepping"),  # bare words are strings
        ("ii-literal", "ii-literal"),
        ("{ kind = 'sine', amplitude = 0.5 }", {"kind": "sine", "amplitude": 0.5}),
    ],
)
def test_set_values_are_toml_literals(text, value):
    assert parse_value(text) == value
    assert parse_assignment(f"a.b={text}") == ("a.b", value)


def test_assignment_splits_at_the_first_equals_sign():
    assert parse_assignment(" inner.mu = [1, 2, 3] ") == ("inner.mu", [1, 2, 3])
    assert parse_assignment("scenario.description=a=b") == ("scenario.description", "a=b")


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("inner.mu", r"^--set: expected dotted\.key=value, got 'inner\.mu'$"),
        ("=3", r"^--set: malformed key ''$"),
        (".mu=3", r"^--set: malformed key '\.mu'$"),
        ("inner..mu=3", r"^--set: malformed key 'inner\.\.mu'$"),
    ],
)
def test_malformed_assignments_are_rejected(item, message):
    with pytest.raises(ConfigError, match=message):
        parse_assignment(item)


def test_resolved_config_round_trips_through_toml(tmp_path):
    scn = load_scenario("ch5-nominal")
    cfg = scn.validate(
        "backstepping", {"sim.duration": 2.0, "inner.mu": [7.0, 8.0, 9.0], "observer.lambda": 6}
    )
    write_config_toml(tmp_path / "config.toml", cfg.to_dict())
    again = validate_quadrotor(tomllib.loads((tmp_path / "config.toml").read_text()))
    assert again == cfg
    assert isinstance(again, QuadrotorConfig)


def test_resolution_order_is_file_then_variant_then_set():
    scn = load_scenario("ch5-nominal")
    assert scn.validate("ii").inner.controller == "ii"
    assert scn.validate("backstepping").inner.controller == "backstepping"
    cfg = scn.validate("backstepping", {"inner.controller": "ii-literal", "inner.T": 40})
    assert cfg.inner.controller == "ii-literal" and cfg.inner.T == [40.0] * 3
    assert cfg.scenario.name == "ch5-nominal"


def test_scenario_validation_errors_name_scenario_and_variant():
    scn = load_scenario("ch5-nominal")
    with pytest.raises(ConfigError, match=r"^ch5-nominal/ii: inner\.mu: mu must be > 0"):
        scn.validate("ii", {"inner.mu": -1})
    with pytest.raises(
        ConfigError, match=r"^--variant: unknown variant 'pid' of ch5-nominal; allowed: ii, backstepping"
    ):
        scn.validate("pid")

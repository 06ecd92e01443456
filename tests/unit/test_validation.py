"""Bad configuration values and API arguments are one-line ConfigErrors naming the field, the value and what is allowed.

Booleans are not numbers, a mistyped key of any table (plant, runner settings, the old ``extra``
table) is an error with the closest key, the drilling distance is never rounded to a whole number
of steps, assigning to a validated configuration is checked, and API misuse names the argument.
"""

from __future__ import annotations

import pytest

import iicontrol
from iicontrol import api
from iicontrol.drilling.config import validate_config
from iicontrol.errors import ConfigError, UnknownNameError, did_you_mean
from iicontrol.quadrotor.config import validate_quadrotor
from iicontrol.scenarios.registry import load_scenario


def one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


# --------------------------------------------------------------------------- booleans are not numbers
@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"plant": {"m": True}}, "plant.m"),
        ({"inner": {"mu": False}}, "inner.mu"),
        ({"inner": {"mu": [1.0, True, 1.0]}}, "inner.mu"),
        ({"sim": {"seed": True}}, "sim.seed"),
        ({"observer": {"poles": [True, 12.0]}}, "observer.poles.0"),
        ({"inner": {"nominal": {"m": True}}}, "inner.nominal.m"),
    ],
)
def test_a_boolean_is_not_a_quadrotor_number(data: dict, field: str) -> None:
    with pytest.raises(ConfigError) as exc:
        validate_quadrotor(data)
    text = one_line(exc)
    assert text.startswith(f"{field}: ") and ("boolean" in text or "must be a number" in text), text


def test_a_number_is_not_a_boolean_and_a_string_not_a_number() -> None:
    with pytest.raises(ConfigError, match=r"^uncertainty\.k_r\.relative: Input should be a valid boolean \(got 1\)"):
        validate_quadrotor({"uncertainty": {"k_r": {"relative": 1}}})
    with pytest.raises(ConfigError, match=r"^plant\.m: Input should be a valid number \(got '0\.6'\)"):
        validate_quadrotor({"plant": {"m": "0.6"}})


def test_a_boolean_is_not_a_drilling_number() -> None:
    with pytest.raises(ConfigError, match=r"^plant\.K_anis: must be a number, not a boolean \(got True\)"):
        validate_config({"plant": {"K_anis": True}})
    with pytest.raises(ConfigError, match=r"^sim\.seed: must be an integer, not a boolean"):
        validate_config({"sim": {"seed": False}})


def test_integral_values_still_pass() -> None:
    cfg = validate_quadrotor({"plant": {"m": 1}, "sim": {"seed": 3.0, "duration": 2}})
    assert (cfg.plant.m, cfg.sim.seed, cfg.sim.duration) == (1.0, 3, 2.0)
    assert isinstance(cfg.sim.seed, int)


# --------------------------------------------------------------------------- did you mean
@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            {"plant.mm": 1.0},
            r"plant\.mm: unknown key \(allowed keys of \[plant\]: m, g, .*\(did you mean 'plant\.m'\?\)",
        ),
        ({"observer.lamda": 3.0}, r"observer\.lamda: unknown key .*\(did you mean 'observer\.lambda'\?\)"),
        (
            {"uncertainty.k_r.amplitud": 0.3},
            r"uncertainty\.k_r\.amplitud: unknown key \(allowed keys of \[uncertainty\.k_r\]: .*"
            r"\(did you mean 'uncertainty\.k_r\.amplitude'\?\)",
        ),
        ({"plnt.m": 1.0}, r"plnt: unknown key \(allowed keys of the configuration: .*\(did you mean 'plant'\?\)"),
    ],
)
def test_a_near_miss_of_a_quadrotor_key_is_named(overrides: dict, message: str) -> None:
    with pytest.raises(UnknownNameError, match=message) as exc:
        load_scenario("ch5-nominal").validate("ii", overrides)
    assert one_line(exc).startswith("ch5-nominal/ii: ")


def test_a_near_miss_of_a_drilling_key_is_named_without_the_union_tag() -> None:
    with pytest.raises(ConfigError, match=r"inner\.Gama: unknown key \(allowed keys of \[inner\]: controller, a_m, "):
        load_scenario("ch8-l1-case1").validate("l1-adaptive", {"inner.Gama": 1.0})
    with pytest.raises(ConfigError, match=r"\(did you mean 'inner\.Gamma'\?\)"):
        load_scenario("ch8-l1-case1").validate("l1-adaptive", {"inner.Gama": 1.0})


def test_a_mistyped_runner_setting_is_an_error_with_the_closest_key() -> None:
    scn = load_scenario("ch5-uncertain-below")
    message = r"uncertain\.amplitud: unknown key .*\(did you mean 'uncertain\.amplitude'\?\)"
    with pytest.raises(UnknownNameError, match=message):
        scn.options({"uncertain.amplitud": 0.3})


def test_the_old_extra_table_points_at_the_runner_table() -> None:
    scn = load_scenario("ch5-uncertain-below")
    with pytest.raises(UnknownNameError) as exc:
        scn.validate(scn.variant_names()[0], {"extra.amplitud": 0.3})
    assert "extra: unknown key (allowed keys of the configuration: " in one_line(exc)
    assert "(did you mean 'uncertain.amplitude'?)" in str(exc.value)


def test_a_runner_table_in_a_scenario_of_another_runner_says_whose_it_is() -> None:
    with pytest.raises(UnknownNameError, match=r"\[uncertain\] holds the settings of runner 'uncertain'; "
                       r"this scenario's runner is 'variants'"):  # fmt: skip
        load_scenario("ch5-nominal").validate("ii", {"uncertain.amplitude": 0.3})


def test_a_near_miss_of_an_allowed_word_is_named() -> None:
    with pytest.raises(ConfigError, match=r"^inner\.controller: Input should be 'ii', .*\(got 'backsteping'\) "
                       r"\(did you mean 'backstepping'\?\)$"):  # fmt: skip
        validate_quadrotor({"inner": {"controller": "backsteping"}})
    with pytest.raises(ConfigError, match=r"^inner: Input tag 'l1-adaptiv' .*\(did you mean 'l1-adaptive'\?\)$"):
        validate_config({"inner": {"controller": "l1-adaptiv"}})


def test_near_misses_of_scenarios_variants_controllers_and_runners() -> None:
    with pytest.raises(UnknownNameError, match=r"unknown scenario 'ch5-nominl' \(did you mean 'ch5-nominal'\?\)"):
        load_scenario("ch5-nominl")
    with pytest.raises(UnknownNameError, match=r"unknown variant 'backsteping' of ch5-nominal \(did you mean "):
        load_scenario("ch5-nominal").resolve("backsteping")
    with pytest.raises(UnknownNameError, match=r"unknown controller 'backstep' \(did you mean 'backstepping'\?\)"):
        load_scenario("ch5-nominal").with_controller_variant("backstep")
    assert did_you_mean("zzz", ["ii", "backstepping"]) == ""


# --------------------------------------------------------------------------- the drilling distance is not rounded
def test_the_drilling_duration_must_be_a_whole_number_of_steps() -> None:
    with pytest.raises(ConfigError, match=r"^sim: duration 20\.0 must be a whole number of steps ds = 0\.007") as exc:
        validate_config({"sim": {"ds": 0.007, "duration": 20.0, "metrics_window": [0.0, 20.0]}})
    one_line(exc)
    with pytest.raises(ConfigError, match=r"ch8-ii-case1/ii-adaptive: sim: duration 20\.0 must be a whole number"):
        load_scenario("ch8-ii-case1").validate("ii-adaptive", {"sim.ds": 0.007, "sim.duration": 20.0})
    cfg = validate_config({"sim": {"ds": 0.008, "duration": 20.0, "metrics_window": [0.0, 20.0]}})
    assert cfg.sim.duration / cfg.sim.ds == pytest.approx(2500)


# --------------------------------------------------------------------------- assignment
def test_assigning_a_bad_value_to_a_quadrotor_config_raises_config_error() -> None:
    cfg = validate_quadrotor({})
    with pytest.raises(ConfigError, match=r"^plant\.m: Input should be greater than 0 \(got -1\)$"):
        cfg.plant.m = -1
    with pytest.raises(ConfigError, match=r"^plant\.m: Input should be a valid number \(got 'x'\)$"):
        cfg.plant.m = "x"
    with pytest.raises(UnknownNameError, match=r"^plant\.mm: unknown key .*\(did you mean 'plant\.m'\?\)$"):
        cfg.plant.mm = 1.0
    with pytest.raises(ConfigError, match=r"^plant\.m: Input should be greater than 0"):
        cfg.plant = {"m": -2.0}
    with pytest.raises(ConfigError, match=r"^uncertainty\.<key>\.amplitude: Input should be a valid number"):
        validate_quadrotor({"uncertainty": {"k_r": {}}}).uncertainty["k_r"].amplitude = "big"
    assert cfg.plant.m == 0.52
    cfg.plant.m = 0.6
    assert cfg.plant.m == 0.6


def test_a_drilling_config_is_immutable() -> None:
    cfg = validate_config({})
    with pytest.raises(ConfigError, match=r"^plant\.K_anis: cannot assign 3: this configuration is immutable"):
        cfg.plant.K_anis = 3


# --------------------------------------------------------------------------- API misuse
MISUSE = {
    "overrides as a string": (
        lambda: api.run_scenario("ch5-nominal", overrides="sim.duration=1"),
        r"^overrides: must be a mapping of dotted keys to values .*\(got str 'sim\.duration=1'\)$",
    ),
    "overrides with a non-string key": (
        lambda: api.run("ch5-nominal", overrides={3: 1.0}),
        r"^overrides: keys must be dotted strings such as 'inner\.mu' \(got 3 of type int\)$",
    ),
    "malformed override key": (
        lambda: api.make_config("ch5-nominal", **{"inner..mu": 1}),
        r"^overrides: malformed key 'inner\.\.mu'",
    ),
    "simulate a dict": (
        lambda: api.simulate({"inner.mu": 3.0}),
        r"^simulate: configs must be a QuadrotorConfig \(make_config\) .*got dict .*make_config",
    ),
    "simulate nothing": (lambda: api.simulate([]), r"^simulate: configs must be .*\(got list \[\]\)$"),
    "simulate a list holding a dict": (
        lambda: api.simulate([api.make_config(), {}]),
        r"^simulate: configs must be .*element 1 is dict",
    ),
    "names as a string": (
        lambda: api.simulate(api.make_config(), names="x"),
        r"^names: must be a sequence of strings",
    ),
    "trajectory without methods": (
        lambda: api.simulate(api.make_config(), trajectory=3),
        r"^trajectory: must have the methods position, velocity, acceleration and yaw",
    ),
    "scenario of the wrong type": (lambda: api.run(5), r"^scenario: must be a scenario name or a path .*\(got int 5\)"),
    "variant of the wrong type": (
        lambda: api.make_config("ch5-nominal", variant=["ii"]),
        r"^variant: must be a string",
    ),
    "out of the wrong type": (lambda: api.run("ch5-nominal", out=3), r"^out: must be a name or a path"),
    "bound with a string": (lambda: api.bound(mu="x"), r"^mu: must be a number \(got str 'x'\)$"),
    "bound with a boolean": (lambda: api.bound(gamma=True), r"^gamma: must be a number \(got bool True\)$"),
    "sweep grid as a string": (
        lambda: api.sweep("ch5-nominal", "inner.mu=1,2"),
        r"^grid: must be a list of axes such as \['inner\.mu=4:12:3'\] \(got str",
    ),
    "sweep overrides as a string": (
        lambda: api.sweep("ch5-nominal", ["inner.mu=1,2"], overrides="x"),
        r"^overrides: must be a mapping",
    ),
}


@pytest.mark.parametrize("case", list(MISUSE))
def test_api_misuse_is_a_config_error_naming_the_argument(case: str) -> None:
    call, message = MISUSE[case]
    with pytest.raises(ConfigError, match=message) as exc:
        call()
    one_line(exc)


def test_the_package_exports_the_api_lazily() -> None:
    for name in ("simulate", "make_config", "bound", "sweep", "run", "run_scenario"):
        assert getattr(iicontrol, name) is getattr(api, name)
        assert name in iicontrol.__all__
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        iicontrol.nope  # noqa: B018

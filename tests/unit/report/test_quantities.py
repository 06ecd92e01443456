"""The quantity table: every column and metric a run writes has a unit and a description, and the files carry them.

Coverage is checked on real short runs of every shipped scenario (every controller, observer,
uncertainty and runner that the scenarios select), so a new column or metric without an entry fails
here. Units are checked against dimensional analysis of the metrics' definitions (docs/model.md,
Metrics), not against the table itself.
"""

from __future__ import annotations

import csv
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import scipy.io

from iicontrol.api import load_scenario, run_scenario, scenario_names
from iicontrol.report.quantities import lookup, plant_table, quantities_markdown, unit_of
from iicontrol.sim.result import write_timeseries

DOC = Path(__file__).resolve().parents[3] / "docs" / "quantities.md"

#: Runner settings that keep each scenario to a fraction of a second (the horizon is set below).
SHORT = {
    "ch5-uncertain-below": {"uncertain.amplitude": 0.5},
    "ch5-uncertain-above": {"uncertain.amplitude": 0.5},
    "ch5-stability-map": {"stability_map.n_amplitudes": 2, "stability_map.frequency_multipliers": [1.0]},
    "ch5-robustness-bound": {"robustness_bound.amplitudes": [0.0, 0.1]},
    "ch5-k-sensitivity": {"k_sensitivity.k_factors": [1.0, 2.0]},
    "ch6-observers": {"observers.tradeoff_lambda": [5.0]},
    "ch7-adaptive": {"adaptive.l1_gamma_sweep": [1e3]},
    "ch8-cf-readings": {"cf_readings.cases": ["ch8-l1-nominal"]},
}


@pytest.fixture(scope="module")
def outcomes():
    """Every shipped scenario, run in memory over 0.3 s (quadrotor) or 6 m (drilling)."""
    runs = {}
    for name in scenario_names():
        plant = load_scenario(name).plant
        horizon = {"sim.duration": 6.0 if plant == "drilling" else 0.3}
        runs[name] = (plant, run_scenario(name, overrides={**horizon, **SHORT.get(name, {})}))
    return runs


def test_every_column_and_metric_of_every_shipped_scenario_has_an_entry(outcomes):
    missing = []
    for name, (plant, outcome) in outcomes.items():
        written = [(v, k) for v, r in outcome.results.items() for k in [*r.columns, *r.metrics]]
        variants = outcome.summary.get("variants") or {}
        written += [(v, k) for v, m in variants.items() if isinstance(m, dict) for k in m]
        for variant, key in written:
            q = lookup(key, plant)
            if q is None or not q.unit or not q.description:
                missing.append(f"{name}/{variant}: {key}")
    assert not missing, "add these to the quantity declarations (docs/quantities.md): " + ", ".join(missing)
    columns = {k for _, o in outcomes.values() for r in o.results.values() for k in r.columns}
    assert {"t", "tau_p", "z_phi", "X1_phi", "Omega", "k_r_p_hat", "theta_p_hat", "s", "F_pad"} <= columns


def test_results_carry_the_entries_of_their_own_columns(outcomes):
    for _, (plant, outcome) in outcomes.items():
        for result in outcome.results.values():
            assert set(result.columns) <= set(result.quantities)
            for name in result.columns:
                assert result.quantities[name].unit == lookup(name, plant).unit


def test_a_name_two_controllers_use_reads_as_each_controller_declares_it(outcomes):
    ii = outcomes["ch8-ii-case1"][1].results["ii-adaptive"].quantities["theta1"]
    l1 = outcomes["ch8-l1-case1"][1].results["l1-adaptive"].quantities["theta1"]
    assert "C_f (1/b − 1/d)" in ii.description and "A1" in l1.description  # (8.3)-(8.4) vs (8.20)
    assert "ii-adaptive:" in lookup("theta1", "drilling").description


def _dimensions(unit: str) -> Counter:
    """Exponents of the base symbols of a unit written like ``N^2 m^2 s`` or ``m/s^2``."""
    out: Counter = Counter()
    numerator, _, denominator = unit.partition("/")
    for part, sign in ((numerator, 1), (denominator, -1)):
        for token in part.split():
            symbol, _, power = token.partition("^")
            if symbol != "1":
                out[symbol] += sign * int(power or 1)
    return Counter({k: v for k, v in out.items() if v})


@pytest.mark.parametrize(
    ("metric", "plant", "made_of"),
    [  # definitions of docs/model.md, Metrics: (column, power) factors times the integration variable
        ("effort_tau", "quadrotor", [("tau_p", 2), ("t", 1)]),  # ∫ |τ|² dt
        ("effort_thrust", "quadrotor", [("thrust", 2), ("t", 1)]),  # ∫ u_T² dt
        ("tv_tau", "quadrotor", [("tau_p", 1)]),  # Σ |Δτ|
        ("pos_err_rms", "quadrotor", [("x", 1)]),  # sqrt(∫ e² dt / t_end)
        ("att_err_max", "quadrotor", [("phi", 1)]),
        ("rotor_force_min", "quadrotor", [("f1", 1)]),
        ("vel_est_err_std", "quadrotor", [("vx_hat", 1)]),
        ("diverged_at", "quadrotor", [("t", 1)]),
        ("effort_F_pad", "drilling", [("F_pad", 2), ("s", 1)]),  # ∫ F_pad² ds
        ("tv_F_pad", "drilling", [("F_pad", 1)]),
        ("H_err_max_150_200", "drilling", [("H", 1)]),
        ("diverged_at", "drilling", [("s", 1)]),  # drilled distance
        ("hover_rotor_speed", "quadrotor", [("omega1", 1)]),
        ("tau_max", "quadrotor", [("tau_q", 1)]),
    ],
)
def test_metric_units_follow_from_their_definitions(metric, plant, made_of):
    expected: Counter = Counter()
    for column, power in made_of:
        for symbol, exponent in _dimensions(lookup(column, plant).unit).items():
            expected[symbol] += power * exponent
    assert _dimensions(lookup(metric, plant).unit) == Counter({k: v for k, v in expected.items() if v})


def test_window_and_per_axis_names_are_found():
    assert lookup("H_err_max_100_120", "drilling").unit == "m"
    assert "100, 120" in lookup("H_err_max_100_120", "drilling").description
    assert lookup("vel_est_err_std_y", "quadrotor").unit == "m/s"
    assert lookup("no_such_metric") is None
    assert unit_of("status") == "" and unit_of("tv_tau") == "N m" and unit_of("effort_F_pad", None) == "N^2 m"


def test_the_documentation_is_up_to_date():
    assert DOC.read_text(encoding="utf-8") == quantities_markdown(), (
        "docs/quantities.md is out of date: run `python -m iicontrol.report.quantities docs/quantities.md`"
    )
    text = DOC.read_text(encoding="utf-8")
    assert all(f"| `{name}` |" in text for plant in ("quadrotor", "drilling") for name in plant_table(plant))


@pytest.mark.parametrize("fmt", ["parquet", "csv", "mat"])
def test_run_files_carry_units_and_descriptions(outcomes, tmp_path, fmt):
    result = outcomes["ch7-adaptive"][1].results["ii-adaptive"]
    path = tmp_path / f"timeseries.{fmt}"
    write_timeseries(path, result.columns, fmt, result.quantities)
    expected = {k: (result.quantities[k].unit, result.quantities[k].description) for k in result.columns}
    if fmt == "parquet":
        schema = pq.read_schema(path)
        got = {f.name: (f.metadata[b"unit"].decode(), f.metadata[b"description"].decode()) for f in schema}
        assert json.loads(schema.metadata[b"iicontrol.quantities"])["tau_p"]["unit"] == "N m"
    elif fmt == "csv":
        with open(tmp_path / "timeseries.units.csv", newline="", encoding="utf-8") as fh:
            got = {r["name"]: (r["unit"], r["description"]) for r in csv.DictReader(fh)}
    else:
        data = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
        units, descriptions = data["units"], data["description"]
        got = {k: (str(getattr(units, k)), str(getattr(descriptions, k))) for k in result.columns}
        np.testing.assert_array_equal(data["tau_p"], result.columns["tau_p"])
    assert got == expected

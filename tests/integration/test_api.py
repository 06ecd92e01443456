"""The public Python API: run, make_config, simulate, simulate_batch, Result files, scenario files by path."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import scipy.io

import iicontrol
from iicontrol import api
from iicontrol.errors import ConfigError, UnknownNameError
from iicontrol.sim.result import Result


def test_run_one_variant_in_memory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = iicontrol.run("ch5-nominal", variant="ii", overrides={"sim.duration": 2.0})
    assert isinstance(res, Result)
    assert res.status == "ok" and res.diverged_at is None
    assert res.config["inner"]["controller"] == "ii"
    frame = res.to_dataframe()
    assert len(frame) == 2001 and frame["t"].iloc[-1] == pytest.approx(2.0)
    assert list(tmp_path.iterdir()) == []  # no out: nothing written
    with pytest.raises(KeyError, match="unknown column 'nope'; columns are: t, x"):
        res["nope"]


def test_headline_numbers_of_ch5_nominal():
    """At the pinned defaults (continuous RK4, 1 ms, 30 s; docs/model.md): max error over [20, 30] s."""
    results = api.run("ch5-nominal")
    assert set(results) == {"ii", "backstepping", "backstepping-matched"}
    # docs/tutorial.md and docs/model.md (inner loops): 1.29e-3 m (ii) and 1.41e-3 m (backstepping), three
    # significant digits; the tolerance is half a unit of the last digit (exact values: tests/regression)
    assert results["ii"].metrics["pos_err_max_20_30"] == pytest.approx(1.29e-3, abs=5e-6)
    assert results["backstepping"].metrics["pos_err_max_20_30"] == pytest.approx(1.41e-3, abs=5e-6)
    for res in results.values():
        assert res.status == "ok" and res.metrics["clipped_steps"] == 0
        assert set(("pos_err_rms", "pos_err_rms_after_10", "att_err_rms", "effort_tau", "tv_tau")) <= set(
            res.metrics
        )
        assert "vel_est_err_rms" not in res.metrics  # no observer: the metric is absent, not zero


def test_make_config_defaults_scenarios_and_overrides():
    assert api.make_config() == api.make_config(scenario=None)
    cfg = api.make_config(inner__mu=10, sim__duration=3.0, initial__position=[0.5, 0, 0])
    assert cfg.inner.mu == [10.0] * 3 and cfg.sim.duration == 3.0 and cfg.initial.position == [0.5, 0.0, 0.0]
    bs = api.make_config("ch5-offset", "backstepping", inner__T=40)
    assert (
        bs.inner.controller == "backstepping"
        and bs.initial.position == [1.5, 0.0, 0.0]
        and bs.inner.T == [40.0] * 3
    )
    with pytest.raises(ConfigError, match=r"^inner\.bogus: unknown key \(allowed keys of \[inner\]: controller, "):
        api.make_config(inner__bogus=1)
    with pytest.raises(ConfigError, match=r"^ch5-nominal/ii: outer\.kp: kp must be > 0"):
        api.make_config("ch5-nominal", "ii", outer__kp=0)


def test_simulate_single_batch_and_metrics_table():
    cfgs = [
        api.make_config(sim__duration=2.0, inner__controller=c) for c in ("ii", "backstepping", "ii-literal")
    ]
    single = api.simulate(cfgs[0])
    assert isinstance(single, Result)
    batch = api.simulate(cfgs, names=["a", "b", "c"])
    assert [r.name for r in batch] == ["a", "b", "c"]
    np.testing.assert_array_equal(batch[0]["x"], single["x"])
    table = api.simulate_batch(cfgs)
    assert isinstance(table, pd.DataFrame) and len(table) == 3
    for row, res in zip(table.itertuples(), batch, strict=True):
        assert row.status == res.status == "ok"
        assert row.pos_err_rms == res.metrics["pos_err_rms"]
        assert row.clipped_steps == res.metrics["clipped_steps"]


def test_batch_elements_must_share_the_step():
    cfgs = [api.make_config(sim__duration=2.0), api.make_config(sim__duration=2.0, sim__dt=5e-4)]
    with pytest.raises(ConfigError, match=r"^sim\.dt: must be the same for every element of a batch$"):
        api.simulate(cfgs)


@pytest.mark.parametrize("fmt", ["parquet", "csv", "mat"])
def test_result_save_round_trips_every_format(tmp_path, fmt):
    res = api.simulate(api.make_config(sim__duration=0.5, observer__kind="ii", sensor__position_sigma=0.01))
    out = res.save(tmp_path / "run", fmt=fmt)
    units = ["timeseries.units.csv"] if fmt == "csv" else []  # the columns' units beside a CSV file
    expected = [".iicontrol-run.json", "config.toml", "metrics.json", f"timeseries.{fmt}", *units]
    assert sorted(p.name for p in out.iterdir()) == sorted(expected)
    if fmt == "parquet":
        back = pd.read_parquet(out / "timeseries.parquet")
    elif fmt == "csv":
        back = pd.read_csv(out / "timeseries.csv")
    else:
        mat = scipy.io.loadmat(out / "timeseries.mat")
        back = pd.DataFrame({k: mat[k].ravel() for k in res.columns})
        assert sorted(k for k in mat if not k.startswith("__")) == sorted([*res.columns, "units", "description"])
    assert list(back.columns) == list(res.columns) or fmt == "mat"
    for name, values in res.columns.items():
        np.testing.assert_allclose(back[name].to_numpy(), values, rtol=1e-15, atol=0, err_msg=name)
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # written atomically: no temporary leftovers
    with pytest.raises(ConfigError, match=r"^--format: unknown format 'xlsx'; allowed: parquet, csv, mat$"):
        res.save(tmp_path / "bad", fmt="xlsx")
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


SCENARIO_FILE = """
[scenario]
name = "my-hover"
description = "hover at a set-point with a noisy sensor"

[sim]
duration = 1.0

[reference]
kind = "setpoint"
position = [1.0, 0.0, 0.0]

[variants.quiet]
"sensor.position_sigma" = 0.0

[variants.noisy]
"sensor.position_sigma" = 0.01
"observer.kind" = "ii"
"""


def test_scenario_file_by_path(tmp_path):
    path = tmp_path / "my-hover.toml"
    path.write_text(SCENARIO_FILE)
    outcome = api.run_scenario(path)
    assert set(outcome.results) == {"quiet", "noisy"}
    quiet = outcome.results["quiet"]
    np.testing.assert_allclose(quiet["x"], 1.0, atol=1e-14)  # hover is an equilibrium
    assert outcome.results["noisy"].metrics["pos_err_max"] > 1e-4  # the noise moves the vehicle
    assert outcome.summary["variants"]["quiet"]["status"] == "ok"
    assert math.isclose(
        api.run(path, "noisy").metrics["pos_err_rms"], outcome.results["noisy"].metrics["pos_err_rms"]
    )


def test_bad_scenario_files_and_names(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[sim\nduration = 1")
    with pytest.raises(ConfigError, match=r"broken\.toml: invalid TOML"):
        api.run_scenario(bad)
    with pytest.raises(UnknownNameError, match=r"^unknown scenario 'nope'; allowed: .*ch5-nominal") as info:
        api.run("nope")
    assert isinstance(info.value, ConfigError)
    with pytest.raises(UnknownNameError, match=r"^--variant: unknown variant 'x' of ch5-nominal"):
        api.run("ch5-nominal", "x")

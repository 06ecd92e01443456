"""Drilling runs through the shared scenario machinery: run directories, figures, metrics, the C_f table."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from iicontrol.drilling.simulate import simulate_drilling
from iicontrol.experiments.drilling import cf_reading_table
from iicontrol.experiments.registry import run_scenario
from iicontrol.scenarios.registry import load_scenario


def test_run_directory_and_figures(tmp_path):
    out = tmp_path / "ch8-ii-case2"
    run_scenario("ch8-ii-case2", overrides={"sim.duration": 10.0}, out=out)
    assert {p.name for p in out.iterdir() if p.is_dir()} == {"ii-adaptive", "matched", "figures"}
    for variant in ("ii-adaptive", "matched"):
        d = out / variant
        assert (d / "config.toml").is_file() and (d / "metrics.json").is_file()
        frame = pd.read_parquet(d / "timeseries.parquet")
        for col in ("s", "H", "H_ref", "Psi", "Psi_ref", "F_pad", "H_err", "theta4_hat", "theta4"):
            assert col in frame.columns
        metrics = json.loads((d / "metrics.json").read_text())
        assert metrics["status"] == "ok" and metrics["diverged_at"] is None
        assert (d / "figures" / "H.png").is_file()
    for stem in ("H", "H_err", "Psi", "F_pad", "estimates"):
        assert (out / "figures" / f"{stem}.png").stat().st_size > 0
        assert (out / "figures" / f"{stem}.svg").stat().st_size > 0


def test_effort_metric_is_the_trapezoid_of_f_pad_squared():
    cfg = load_scenario("ch8-l1-nominal").validate("l1-adaptive", {"sim.duration": 20.0, "sim.save_every": 1})
    r = simulate_drilling(cfg, "l1-adaptive")
    assert np.isclose(r.metrics["effort_F_pad"], np.trapezoid(r["F_pad"] ** 2, r["s"]), rtol=1e-12)
    assert r.metrics["F_pad_max"] == np.max(np.abs(r["F_pad"]))


def test_cf_reading_table_has_both_readings():
    table = cf_reading_table(
        ["ch8-ii-case1", "ch8-l1-case2"], overrides={"sim.duration": 30.0, "sim.save_every": 1000}
    )
    assert list(table.columns[:3]) == ["scenario", "variant", "cf_formula"]
    assert len(table) == 6
    assert set(table["cf_formula"]) == {"regularized", "literal"}
    l1 = table[(table.scenario == "ch8-l1-case2")]
    assert l1.set_index("cf_formula").loc["regularized", "l1_condition"] < 1.0
    assert np.isinf(l1.set_index("cf_formula").loc["literal", "l1_condition"])

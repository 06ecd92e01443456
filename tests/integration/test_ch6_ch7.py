"""``iicontrol run ch6-observers`` / ``ch7-adaptive`` and ``iicontrol l1-check`` end to end (files, exits).

The runs are shortened with ``--set sim.duration=...`` to keep the suite fast; the
shipped 30 s runs are exercised by ``iicontrol reproduce``.
"""

from __future__ import annotations

import json
import math
import tomllib

import pandas as pd
import pytest

from iicontrol.cli import main

CH6_VARIANTS = ("ii-observer", "luenberger")
CH7_VARIANTS = (
    "ii-adaptive",
    "l1-adaptive",
    "l1-adaptive-matched",
    "ii-adaptive-offset",
    "l1-adaptive-offset",
)
VERDICTS = {"confirmed", "refuted", "depends on tuning"}


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _variant_files_ok(directory, name):
    run = directory / name
    for f in ("config.toml", "timeseries.parquet", "metrics.json"):
        assert (run / f).is_file(), f"{name}/{f}"
    assert (run / "figures" / "path_3d.png").is_file()
    return json.loads((run / "metrics.json").read_text())


@pytest.fixture(scope="module")
def ch6_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch6") / "ch6-observers"
    assert main(["run", "ch6-observers", "--out", str(out), "--set", "sim.duration=8.0"]) == 0
    return out


def test_ch6_writes_both_observers_figures_tables_and_the_claim(ch6_dir):
    for name in CH6_VARIANTS:
        m = _variant_files_ok(ch6_dir, name)
        assert m["status"] == "ok"
        for key in ("vel_est_err_mean", "vel_est_err_std", "vel_est_err_rms"):
            assert len(m[key]) == 3 and all(math.isfinite(v) for v in m[key])
        assert (ch6_dir / name / "figures" / "estimation_error.png").is_file()
    for stem in ("path_3d", "estimation_error", "euler_angles", "tradeoff"):
        assert (ch6_dir / "figures" / f"{stem}.png").is_file()
        assert (ch6_dir / "figures" / f"{stem}.svg").is_file()
    table = pd.read_parquet(ch6_dir / "table.parquet")
    assert set(table["run"]) == {"ii-observer", "luenberger", "luenberger-matched"}
    assert len(table) == 9 and set(table["axis"]) == {"x", "y", "z"}
    tradeoff = pd.read_parquet(ch6_dir / "tradeoff.parquet")
    assert set(tradeoff["observer"]) == {"I&I", "Luenberger"}
    assert (tradeoff["status"] == "ok").all()
    summary = json.loads((ch6_dir / "summary.json").read_text())
    (claim,) = summary["claims"]
    assert claim["verdict"] in VERDICTS
    matched = claim["matched_tuning"]
    assert matched["decay_time_ii"] == pytest.approx(matched["decay_time_luenberger"])  # equal decay rates
    assert matched["luenberger_poles"][1] == pytest.approx(1.5 * matched["luenberger_poles"][0])
    assert set(summary["variants"]) == set(CH6_VARIANTS)


def test_ch6_one_variant_skips_the_comparison(tmp_path, capsys):
    out = tmp_path / "one"
    code, _, _ = _run(["run", "ch6-observers", "--variant", "luenberger", "--out", str(out),
                       "--set", "sim.duration=6.0"], capsys)  # fmt: skip
    assert code == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["figures", "luenberger"]
    assert "claims" not in json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize(
    ("setting", "field"),
    [("observers.pole_ratio=0.5", "observers.pole_ratio"),
     ("observers.tradeoff_lambda=[-1.0]", "observers.tradeoff_lambda.0"), ("observer.kind=none", "observer.kind")],
)  # fmt: skip
def test_ch6_bad_settings_exit_2_and_write_nothing(tmp_path, capsys, setting, field):
    out = tmp_path / "bad"
    code, _, err = _run(["run", "ch6-observers", "--out", str(out), "--set", "sim.duration=6.0",
                         "--set", setting], capsys)  # fmt: skip
    assert code == 2
    assert field in err and err.startswith("error:")
    assert not out.exists()


@pytest.fixture(scope="module")
def ch7_outcome():
    from iicontrol.api import run_scenario

    return run_scenario("ch7-adaptive", overrides={"sim.duration": 5.0})


def test_ch7_runs_every_variant_with_adaptive_metrics_and_the_claim(ch7_outcome):
    summary = ch7_outcome.summary
    assert set(summary["variants"]) == set(CH7_VARIANTS)
    for name in CH7_VARIANTS:
        m = ch7_outcome.results[name].metrics
        assert m["status"] == "ok"
        assert m["tv_tau"] > 0 and m["effort_tau"] > 0 and m["tau_max"] > 0
        assert "estimates_final" in m
        if name.startswith("l1"):
            assert 0 < m["l1_condition"] < 1
            assert summary["variants"][name]["l1_condition"] == m["l1_condition"]
            assert set(m["estimates_final"]) == {f"{p}_{a}" for p in ("theta", "sigma") for a in "pqr"}
            assert "true_final" not in m
        else:
            assert "l1_condition" not in m
            assert set(m["true_final"]) == {"k_r_p", "k_r_q", "k_r_r"}
    (claim,) = summary["claims"]
    assert claim["verdict"] in VERDICTS and claim["verdict_at_shipped_tuning"] in VERDICTS
    assert {c["l1"] for c in claim["comparisons"] if "l1" in c} == {
        "l1-adaptive",
        "l1-adaptive-matched",
        "l1-adaptive-offset",
    }
    assert [r["Gamma"] for r in claim["sensitivity_Gamma"]] == [1e3, 1e4, 1e5, 1e6]
    assert summary["dt"] == 1e-3


@pytest.mark.slow
def test_ch7_cli_writes_runs_figures_and_metrics(tmp_path, capsys):
    out = tmp_path / "ch7-adaptive"
    code, stdout, _ = _run(["run", "ch7-adaptive", "--out", str(out), "--set", "sim.duration=3.0"], capsys)
    assert code == 0 and "ch7-adaptive" in stdout
    for name in CH7_VARIANTS:
        m = _variant_files_ok(out, name)
        assert m["status"] == "ok" and ("l1_condition" in m) == name.startswith("l1")
        assert tomllib.loads((out / name / "config.toml").read_text())["sim"]["dt"] == 1e-3
        assert (out / name / "figures" / "parameter_estimates.png").is_file()
    for stem in ("path_3d", "path_xy", "euler_angles", "control_inputs", "parameter_estimates"):
        assert (out / "figures" / f"{stem}.png").is_file()
    assert "claims" in json.loads((out / "summary.json").read_text())


def test_ch7_variants_with_different_steps_are_rejected(tmp_path, capsys):
    from importlib import resources

    text = resources.files("iicontrol.scenarios").joinpath("data/ch7-adaptive.toml").read_text()
    text += '\n[variants.fine]\n"inner.controller" = "l1-adaptive"\n"sim.dt" = 1e-4\n'
    path = tmp_path / "ch7-mixed.toml"
    path.write_text(text)
    code, _, err = _run(["run", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "sim.dt" in err
    assert not (tmp_path / "o").exists()


def test_l1_check_prints_the_shipped_condition(capsys):
    code, out, _ = _run(["l1-check", "--json"], capsys)
    assert code == 0
    result = json.loads(out)
    assert set(result) == {"l1-adaptive", "l1-adaptive-matched", "l1-adaptive-offset"}
    for res in result.values():
        assert res["satisfied"] is True and res["product"] == pytest.approx(res["norm"] * res["L"])
    code, out, _ = _run(["l1-check", "--variant", "l1-adaptive"], capsys)
    assert code == 0 and "l1-adaptive" in out and "True" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["l1-check", "--rho", "0"], "--rho"),
        (["l1-check", "--omega-max", "-5"], "--omega-max"),
        (["l1-check", "ch5-nominal"], "l1-adaptive"),
        (["l1-check", "--variant", "ii-adaptive"], "does not use"),
        (["l1-check", "--set", "inner.k=-1"], "inner.k"),
        (["l1-check", "no-such-scenario"], "unknown scenario"),
    ],
)
def test_l1_check_rejects_bad_input_with_exit_code_2(capsys, argv, message):
    code, _, err = _run(argv, capsys)
    assert code == 2
    assert message in err

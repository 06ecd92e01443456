"""``iicontrol bound`` and the chapter 5 robustness scenarios, end to end (shortened runs)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from iicontrol.cli import main


def test_bound_json_matches_f8(capsys) -> None:
    assert main(["bound", "--mu", "8", "--gamma", "20", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["lambda_max_P"] == pytest.approx(2.9625, rel=1e-4)
    assert rep["lambda_min_P"] == pytest.approx(0.017965, rel=1e-4)
    assert rep["delta1_admissible"] == pytest.approx(1 / (2 * 2.9625), rel=1e-4)  # δ1 < 1/(2 λmax(P))
    assert rep["certified"] and rep["b"] > 0


def test_bound_with_an_amplitude_reports_alpha_and_certification(capsys) -> None:
    assert main(["bound", "--amplitude", "0.5", "--omega-max", "0", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["alpha_norm"] == pytest.approx(0.5 * 0.105 / 0.0069, rel=1e-12)
    assert rep["certified"] is False and rep["b"] is None
    assert main(["bound", "--amplitude", "0.005", "--theta", "0.3", "--Q", "[[2, 0], [0, 1]]"]) == 0
    text = capsys.readouterr().out
    assert "ultimate bound b" in text and "certified" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--theta", "1.5"], "error: --theta: must be in (0, 1)"),
        (["--mu", "0"], "error: --mu: must be > 0"),
        (["--Q", "[[1, 2], [2, 1]]"], "error: --Q: must be positive definite"),
        (["--Q", "abc"], "error: --Q: expected a number or a matrix"),
        (["--amplitude", "-1"], "error: --amplitude: must be >= 0"),
        (["--gamma", "abc"], "Invalid value for '--gamma'"),
    ],
)
def test_bound_rejects_bad_input_with_exit_code_2(args: list[str], message: str, capsys) -> None:
    assert main(["bound", *args]) == 2
    assert message in capsys.readouterr().err


SHORT = ["--set", "sim.duration=12.0"]


def test_uncertain_above_records_a_star(tmp_path: Path) -> None:
    out = tmp_path / "above"
    assert main(["run", "ch5-uncertain-above", "--out", str(out), *SHORT]) == 0
    summary = json.loads((out / "summary.json").read_text())
    a_star = summary["A_star"]
    assert a_star is not None and 0 < a_star <= 50
    search = summary["a_star_search"]
    assert search["a_stable"] < a_star and (a_star - search["a_stable"]) <= 0.01 * a_star
    # the search's verdicts agree with the criterion of docs/model.md, Stability criterion and A*, at the bracket ends
    verdict = {e["amplitude"]: e["stable"] for e in search["evaluations"]}
    assert verdict[search["a_stable"]] and not verdict[a_star]
    assert summary["amplitude"] == pytest.approx(1.2 * a_star)
    for variant in ("ii", "backstepping"):
        metrics = json.loads((out / variant / "metrics.json").read_text())
        assert metrics["A_star"] == a_star and metrics["amplitude"] == pytest.approx(1.2 * a_star)
        assert metrics["status"] in ("ok", "diverged")
        cfg = (out / variant / "config.toml").read_text()
        assert f"amplitude = {1.2 * a_star!r}" in cfg
    # backstepping is not stable above A* (same seed, same frequencies) by definition
    assert summary["stable"]["backstepping"] is False
    for stem in ("path_3d", "path_yz", "euler_angles", "control_inputs"):
        assert (out / "figures" / f"{stem}.png").stat().st_size > 0


def test_uncertain_says_so_when_backstepping_never_fails(tmp_path: Path) -> None:
    out = tmp_path / "below"
    args = ["--set", "uncertain.a_max=0.3", "--set", "uncertain.fallback_amplitude=0.25", "--set", "uncertain.coarse=3"]
    args += ["--variant", "backstepping"]
    assert main(["run", "ch5-uncertain-below", "--out", str(out), *SHORT, *args]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["A_star"] is None and summary["amplitude"] == 0.25
    assert "stayed stable for every A <= 0.3" in summary["note"]
    assert json.loads((out / "backstepping" / "metrics.json").read_text())["A_star"] is None


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("uncertain.rel_tol=2", "uncertain.rel_tol: Input should be less than or equal to 0.5 (got 2)"),
        ("uncertain.a_maxx=3", "uncertain.a_maxx: unknown key (allowed keys of [uncertain]: amplitude_factor,"),
        ("uncertain.a_star_controller=pid", "a_star_controller: unknown controller 'pid'; allowed:"),
        ("extra.a_max=3", "extra: unknown key"),
        ("scenario.figures=chapter9", "scenario.figures: unknown figure set 'chapter9' for a quadrotor scenario"),
    ],
)
def test_uncertain_rejects_bad_settings_before_running(tmp_path: Path, capsys, setting: str, message: str) -> None:
    assert main(["run", "ch5-uncertain-below", "--out", str(tmp_path / "x"), "--set", setting]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_stability_map_writes_table_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "map"
    args = ["--set", "sim.duration=4.0", "--set", "stability_map.n_amplitudes=3",
            "--set", "stability_map.amplitude_max=20.0",
            "--set", "stability_map.frequency_multipliers=[1.0, 2.0]"]  # fmt: skip
    assert main(["run", "ch5-stability-map", "--out", str(out), *args]) == 0
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == 4 * 3 * 2
    assert set(table["controller"]) == {"ii", "ii-literal", "backstepping", "backstepping-matched"}
    assert sorted(table["amplitude"].unique()) == pytest.approx([0.5, math.sqrt(10.0), 20.0])
    assert (table["stable"] == (table["status"] == "ok") & (table["pos_err_max_last_10"] < 0.5)).all()
    assert not table.loc[table["amplitude"] == 20.0, "stable"].any()  # far beyond every boundary
    for stem in ("stability_ii", "stability_ii-literal", "stability_backstepping", "boundaries"):
        assert (out / "figures" / f"{stem}.png").stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["boundaries"]["ii"]["1"] is not None


def test_robustness_bound_scenario(tmp_path: Path) -> None:
    out = tmp_path / "bound"
    args = ["--set", "robustness_bound.amplitudes=[0.0, 0.005, 1.0]"]
    assert main(["run", "ch5-robustness-bound", "--out", str(out), *SHORT, *args]) == 0
    table = pd.read_parquet(out / "table.parquet")
    assert table["certified"].tolist() == [True, True, False]
    certified = table[table["certified"]]
    assert (certified["b"] > certified["limsup_e"]).all()  # the (sufficient) bound holds, loosely
    assert (table["alpha_norm_realised"] <= table["alpha_norm"] * (1 + 1e-9)).all()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["certified_amplitude"] == pytest.approx(summary["theorem"]["certified_amplitude"])
    assert summary["tolerated_amplitude"] > summary["certified_amplitude"]
    assert (out / "figures" / "bound_vs_simulation.png").stat().st_size > 0


def test_k_sensitivity_consistent_k_is_invisible(tmp_path: Path) -> None:
    # With the same k in plant and controllers, k only rescales Ω and the yaw lever, both inverted
    # exactly by the controller (no clipping): the closed loop is unchanged.
    out = tmp_path / "k"
    assert main(["run", "ch5-k-sensitivity", "--out", str(out), "--set", "sim.duration=4.0"]) == 0
    table = pd.read_parquet(out / "table.parquet")
    assert len(table) == 2 * 5
    assert set(table["assumption"]) == {"baseline", "consistent", "mismatched"}
    for variant, rows in table.groupby("variant"):
        base = rows[rows["assumption"] == "baseline"]["pos_err_rms"].iloc[0]
        consistent = rows[rows["assumption"] == "consistent"]["pos_err_rms"]
        assert consistent.to_numpy() == pytest.approx(base, rel=1e-7), variant
        hover = rows.groupby("k_factor")["hover_rotor_speed"].first()
        assert hover[0.5] == pytest.approx(math.sqrt(2.0) * hover[1.0])

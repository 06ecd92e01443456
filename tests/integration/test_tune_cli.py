"""``iicontrol tune``: the run directory, `iicontrol run DIR/tuned.toml`, exit codes, Dask, the reproduce step."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from iicontrol.analysis.tune import plan_tuning, run_tuning
from iicontrol.cli import main

QUICK = ["--budget", "10", "--horizon", "1", "--set", "sim.duration=2", "--holdout-seeds", "1"]


def test_tune_writes_a_scenario_that_iicontrol_run_accepts(tmp_path: Path) -> None:
    out = tmp_path / "tune"
    code = main(["tune", "ch5-nominal", "--variant", "ii", "--param", "inner.mu=decade", *QUICK, "--no-run",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    for name in ("tune.json", "history.parquet", "checks.json", "tuned.toml", "figures/convergence.png"):
        assert (out / name).is_file(), name
    manifest = json.loads((out / "tune.json").read_text())
    best = manifest["outcome"]["best"]["inner.mu"]
    history = pd.read_parquet(out / "history.parquet")
    assert len(history) == manifest["outcome"]["evaluations"]
    assert best == history.loc[history["score"].idxmin(), "inner.mu"]
    scenario = tomllib.loads((out / "tuned.toml").read_text())
    assert scenario["variants"]["ii-tuned"] == {"inner.mu": best} and scenario["variants"]["ii"] == {}
    # `iicontrol run DIR/tuned.toml` loads it through the same path (in memory here: no figures to draw)
    import iicontrol

    results = iicontrol.run(str(out / "tuned.toml"), overrides={"sim.duration": 1.0})
    assert list(results) == ["ii-tuned", "ii"]
    assert results["ii-tuned"].config["inner"]["mu"] == pytest.approx([best] * 3)
    assert results["ii"].config["inner"]["mu"] == pytest.approx([8.0] * 3)
    assert all(r.status == "ok" for r in results.values())


def test_two_objectives_give_a_pareto_front(tmp_path: Path) -> None:
    pytest.importorskip("optuna")
    out = tmp_path / "pareto"
    code = main(["tune", "ch5-nominal", "--variant", "ii", "--param", "inner.gamma=decade", "--objective",
                 "pos_err_rms", "--objective", "tv_tau", *QUICK, "--no-run", "--out", str(out)])  # fmt: skip
    assert code == 0
    front = pd.read_parquet(out / "pareto.parquet")
    assert len(front) >= 1 and (out / "figures" / "pareto.png").is_file()
    # no point of the front is dominated by another candidate
    h = pd.read_parquet(out / "history.parquet")
    ok = h[h["feasible"]]
    for _, row in front.iterrows():
        better = (ok["pos_err_rms"] <= row["pos_err_rms"]) & (ok["tv_tau"] <= row["tv_tau"])
        strictly = (ok["pos_err_rms"] < row["pos_err_rms"]) | (ok["tv_tau"] < row["tv_tau"])
        assert not (better & strictly).any()


@pytest.mark.parametrize(
    ("args", "match"),
    [(["--param", "inner.mu=3:1"], "--param inner.mu=3:1: low must be smaller"),
     (["--param", "inner.mu=decade", "--objective", "nope"], "--objective: unknown metric 'nope'"),
     (["--param", "inner.mu=decade", "--robust", "median:3"], "--robust median:3"),
     (["--param", "inner.mu=decade", "--executor", "spark"], "--executor: unknown executor")],
)  # fmt: skip
def test_bad_input_exits_2_with_one_line(args: list[str], match: str, tmp_path: Path, capsys) -> None:
    code = main(["tune", "ch5-nominal", *args, *QUICK, "--out", str(tmp_path / "t")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and match in err and len(err.splitlines()) == 1
    assert not (tmp_path / "t").exists()


def test_no_feasible_candidate_exits_1(tmp_path: Path, capsys) -> None:
    code = main(["tune", "ch5-nominal", "--param", "outer.kp=400:5000:log", *QUICK, "--out", str(tmp_path / "t")])
    assert code == 1 and "none of the" in capsys.readouterr().err


def test_dask_executor_gives_the_same_tuning_as_local() -> None:
    distributed = pytest.importorskip("dask.distributed")

    def plan():
        return plan_tuning("ch5-nominal", ["inner.mu=decade"], variant="ii", budget=10, horizon=1.0,
                           overrides={"sim.duration": 1.0}, holdout_seeds=1)  # fmt: skip

    local = run_tuning(plan(), chunk_size=3)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        remote = run_tuning(plan(), executor="dask", scheduler=cl.scheduler_address, chunk_size=4)
    assert remote.history.equals(local.history) and remote.checks == local.checks


def test_reproduce_step_writes_the_tuned_scenario_and_tuning_json(tmp_path: Path, monkeypatch) -> None:
    from iicontrol.experiments import tuning

    study = tuning.Study("ch5-nominal", "ii", ("inner.mu",), "pos_err_rms", 1.0)
    monkeypatch.setattr(tuning, "STUDIES", (study,))
    data = tuning.run_each_tuned(tmp_path, budget=10, chapters=[5])
    saved = json.loads((tmp_path / tuning.TUNING_JSON).read_text())
    assert saved["fingerprint"] == data["fingerprint"] and saved["budget"] == 10 and saved["doubled_budget"] == 20
    (entry,) = saved["studies"]
    assert entry["tuned_scenario"] == "ch5-nominal-tuned" and entry["heldout_seed"] == 10_000
    assert entry["params"][0] == {"key": "inner.mu", "low": 0.8, "high": 80.0, "log": True, "thesis": 8.0}
    assert entry["training_objective"]["tuned"] <= entry["training_objective"]["thesis"]
    metrics = json.loads((tmp_path / "ch5-nominal-tuned" / "ii" / "metrics.json").read_text())
    assert metrics["pos_err_rms"] == pytest.approx(entry["metrics"]["pos_err_rms"])
    summary = json.loads((tmp_path / "ch5-nominal-tuned" / "summary.json").read_text())
    assert list(summary["variants"]) == ["ii"]
    # an unchanged rerun simulates nothing
    monkeypatch.setattr(tuning, "_tune", lambda *a, **k: pytest.fail("rerun simulated a tuning"))
    assert tuning.run_each_tuned(tmp_path, budget=10, chapters=[5]) == saved

"""Sweeps: one row per run, identical for any chunking and executor, resumable.

Small on purpose: 24 runs of 2 s simulated time per sweep.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd
import pytest

import iicontrol.analysis.sweep.runner as sweep_runner
from iicontrol.analysis.sweep import SweepError, SweepInterrupted, run_chunk, run_sweep
from iicontrol.cli import main
from iicontrol.errors import ConfigError

GRID = ["uncertainty.k_r.amplitude=0,2.5,30", "inner.mu=6,8"]
OVERRIDES = {
    "sim.duration": 2.0,
    "uncertainty.k_r.kind": "sine",
    "uncertainty.k_r.frequency": 2.0,
    "uncertainty.I_R.kind": "sine",
    "uncertainty.I_R.amplitude": 1.0,
    "uncertainty.I_R.frequency": 3.0,
    "disturbance.kind": "uniform",
}
N_RUNS = 2 * 3 * 2 * 2  # variants x amplitudes x mu x seeds
THESIS_PAIR = ["ii", "backstepping"]  # the two thesis-tuned variants (the scenario also ships a matched tuning)


def sweep(**kwargs):
    args = {"seeds": 2, "variants": THESIS_PAIR, "overrides": OVERRIDES, "chunk_size": 5, **kwargs}
    return run_sweep("ch5-nominal", GRID, **args)


class FailingChunks:
    """A chunk function that fails for the chunks listed and simulates the others (picklable for Dask)."""

    def __init__(self, failing: set[int]) -> None:
        self.failing = set(failing)

    def __call__(self, k, configs, meta, **kwargs):
        if k in self.failing:
            raise RuntimeError(f"chunk {k}: failure injected by the test")
        return run_chunk(k, configs, meta, **kwargs)


@pytest.fixture(scope="module")
def reference() -> pd.DataFrame:
    return sweep().table


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    yield cluster
    cluster.close()


def test_one_row_per_run_with_grid_values_seed_controller_metrics(reference: pd.DataFrame) -> None:
    t = reference
    assert len(t) == N_RUNS and t["run"].tolist() == list(range(N_RUNS))
    for col in (
        "uncertainty.k_r.amplitude",
        "inner.mu",
        "seed",
        "controller",
        "status",
        "stable",
        "pos_err_rms",
    ):
        assert col in t.columns
    assert sorted(t["seed"].unique()) == [0, 1]
    assert set(t["controller"]) == {"ii", "backstepping"}
    # a diverging run is a result with a time and a reason, never a crash
    big = t[t["uncertainty.k_r.amplitude"] == 30]
    assert (big["status"] == "diverged").all() and big["diverged_at"].between(0, 2).all()
    assert big["diverged_reason"].notna().all()
    calm = t[t["uncertainty.k_r.amplitude"] == 0]
    assert (calm["status"] == "ok").all() and calm["diverged_at"].isna().all()
    # different seeds draw different disturbances; the same seed repeats the same numbers
    pair = t[(t["uncertainty.k_r.amplitude"] == 0) & (t["inner.mu"] == 8) & (t["variant"] == "ii")]
    assert pair["pos_err_rms"].nunique() == 2


@pytest.mark.parametrize("chunk_size", [1, 7, 100])
def test_identical_for_any_chunk_size(reference: pd.DataFrame, chunk_size: int) -> None:
    pd.testing.assert_frame_equal(sweep(chunk_size=chunk_size).table, reference, check_exact=True)


def test_files_and_resume_after_an_injected_failure(reference: pd.DataFrame, tmp_path: Path) -> None:
    out = tmp_path / "sw"
    with pytest.raises(SweepError, match=r"2 of 5 chunks failed \(first: chunk 1: RuntimeError: chunk 1: failure"):
        sweep(out=out, chunk_function=FailingChunks({1, 3}))
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [f"chunk-0000{k}.parquet" for k in (0, 2, 4)]
    assert not (out / "results.parquet").exists()
    assert json.loads((out / "sweep.json").read_text())["status"] == "running"
    again = sweep(out=out)
    assert again.chunks_run == [1, 3] and again.chunks_skipped == [0, 2, 4]
    pd.testing.assert_frame_equal(again.table, reference, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), reference, check_exact=True)
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["status"] == "complete" and manifest["runs"] == N_RUNS
    done = sweep(out=out)
    assert done.chunks_run == [] and done.chunks_skipped == [0, 1, 2, 3, 4]


def test_interrupt_keeps_finished_chunks(reference: pd.DataFrame, tmp_path: Path) -> None:
    out = tmp_path / "sw"

    def interrupt(k: int, table) -> None:
        if k == 1:
            raise KeyboardInterrupt

    with pytest.raises(SweepInterrupted, match=r"2 of 5 chunks finished"):
        sweep(out=out, on_chunk=interrupt)
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [
        "chunk-00000.parquet",
        "chunk-00001.parquet",
    ]
    resumed = sweep(out=out)
    assert resumed.chunks_skipped == [0, 1]
    pd.testing.assert_frame_equal(resumed.table, reference, check_exact=True)


def test_a_directory_holding_another_sweep_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "sw"
    run_sweep("ch5-nominal", ["inner.mu=8"], overrides={"sim.duration": 0.5}, out=out)
    with pytest.raises(ConfigError, match=r"--out: .* holds a different sweep"):
        run_sweep("ch5-nominal", ["inner.mu=6"], overrides={"sim.duration": 0.5}, out=out)


def test_dask_local_cluster_matches_local(reference: pd.DataFrame, dask_cluster, tmp_path: Path) -> None:
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers need not import this test module
    address = dask_cluster.scheduler_address
    out = tmp_path / "sw"
    with pytest.raises(SweepError, match=r"1 of 5 chunks failed"):
        sweep(out=out, executor="dask", scheduler=address, chunk_function=FailingChunks({2}))
    res = sweep(out=out, executor="dask", scheduler=address, chunk_size=5)
    assert res.chunks_run == [2]
    pd.testing.assert_frame_equal(res.table, reference, check_exact=True)
    fresh = sweep(executor="dask", scheduler=address, chunk_size=3)
    pd.testing.assert_frame_equal(fresh.table, reference, check_exact=True)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"executor": "spark"}, r"--executor: unknown executor 'spark'"),
        ({"scheduler": "tcp://x:1"}, r"--scheduler: needs --executor dask"),
        ({"workers": 0}, r"--workers: must be an integer >= 1"),
    ],
)
def test_bad_executor_options(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        sweep(**kwargs)


def test_cli_sweep_exit_codes(tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "cli"
    args = [
        "sweep",
        "ch5-nominal",
        "--grid",
        "inner.mu=6,8",
        "--set",
        "sim.duration=0.5",
        "--chunk-size",
        "1",
        "--variant",
        "ii",
        "--variant",
        "backstepping",
    ]
    monkeypatch.setattr(sweep_runner, "run_chunk", FailingChunks({1}))
    assert main([*args, "--out", str(out)]) == 1
    assert "error: 1 of 4 chunks failed" in capsys.readouterr().err
    monkeypatch.undo()
    assert main([*args, "--out", str(out)]) == 0
    assert "4 runs in 4 chunks (1 run now, 3 already finished)" in capsys.readouterr().out.replace("\n", " ")
    assert len(pd.read_parquet(out / "results.parquet")) == 4
    assert main(["sweep", "ch5-nominal", "--grid", "inner.mu=1:2", "--out", str(tmp_path / "bad")]) == 2
    assert "error: --grid inner.mu=1:2: expected start:stop:num" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()

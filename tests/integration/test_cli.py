"""The command line on good and bad input: run directories (docs/model.md), formats, show, list, exit codes."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

from iicontrol.cli import main
from iicontrol.quadrotor.config import validate_quadrotor
from iicontrol.scenarios.registry import load_scenario

SHORT = ["--set", "sim.duration=2"]
RUN_FILES = ("config.toml", "timeseries.parquet", "metrics.json")


def all_entries(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def hidden_entries(root: Path) -> list[str]:
    """Temporary or staging leftovers (iicontrol.io names them ``.<name>.tmp-*``); the run's marker is not one."""
    return [
        name for name in all_entries(root)
        if any(part.startswith(".") for part in Path(name).parts) and Path(name).name != ".iicontrol-run.json"
    ]  # fmt: skip


@pytest.fixture(scope="module")
def full_run(tmp_path_factory) -> Path:
    """``iicontrol run ch5-nominal --set sim.duration=2 --out DIR`` (both variants), run once."""
    out = tmp_path_factory.mktemp("cli") / "nominal"
    assert main(["run", "ch5-nominal", *SHORT, "--out", str(out)]) == 0
    return out


@pytest.fixture
def quick_figures(monkeypatch) -> list[Path]:
    """Replace the (slow, matplotlib) figure drawing by stubs that record the directories asked for.

    The real figures are checked once, on ``full_run``; runs that test formats and variant selection use this.
    """
    import iicontrol.experiments.common
    import iicontrol.plots.runs

    asked: list[Path] = []

    def stub(_results, figures_dir, *_args, **_kwargs):
        figures_dir = Path(figures_dir)
        figures_dir.mkdir(parents=True, exist_ok=True)
        asked.append(figures_dir)
        return []

    monkeypatch.setattr(iicontrol.plots.runs, "plot_run", stub)
    monkeypatch.setattr(
        iicontrol.experiments.common, "draw_comparison", lambda _scn, res, fdir, title: stub(res, fdir)
    )
    return asked


# --------------------------------------------------------------------------- good input
def test_run_writes_the_documented_run_directory(full_run):
    names = sorted(p.name for p in full_run.iterdir())
    assert names == [".iicontrol-run.json", "backstepping", "backstepping-matched", "figures", "ii", "summary.json"]
    for variant in ("ii", "backstepping", "backstepping-matched"):
        vdir = full_run / variant
        for name in RUN_FILES:
            assert (vdir / name).is_file() and (vdir / name).stat().st_size > 0
        figures = list((vdir / "figures").iterdir())
        assert {p.suffix for p in figures} == {".png", ".svg"}
    comparison = sorted(p.name for p in (full_run / "figures").iterdir())
    stems = {Path(n).stem for n in comparison}
    assert {f"{s}.png" for s in stems} | {f"{s}.svg" for s in stems} == set(comparison)
    assert {"path_3d", "euler_angles", "control_inputs"} <= stems
    assert hidden_entries(full_run.parent) == []


def test_run_outputs_are_consistent(full_run):
    summary = json.loads((full_run / "summary.json").read_text())
    assert summary["scenario"] == "ch5-nominal"
    assert set(summary["variants"]) == {"ii", "backstepping", "backstepping-matched"}
    for variant in ("ii", "backstepping", "backstepping-matched"):
        metrics = json.loads((full_run / variant / "metrics.json").read_text())
        assert metrics["status"] == "ok" and metrics["diverged_at"] is None
        for key, value in summary["variants"][variant].items():
            assert metrics[key] == value
        frame = pd.read_parquet(full_run / variant / "timeseries.parquet")
        assert len(frame) == 2001
        np.testing.assert_allclose(frame["t"], np.arange(2001) * 1e-3, atol=1e-12)
        for column in ("x", "y", "z", "phi", "theta", "psi", "x_ref", "thrust", "tau_p", "omega1"):
            assert column in frame.columns
        # the metric in the file is the one the time series gives (trapezoid rule, docs/model.md, Error definitions)
        err2 = sum((frame[f"{a}_ref"] - frame[a]) ** 2 for a in "xyz").to_numpy()
        rms = np.sqrt(np.trapezoid(err2, frame["t"]) / 2.0)
        assert metrics["pos_err_rms"] == pytest.approx(rms, rel=1e-12)


@pytest.mark.parametrize("variant", ["ii", "backstepping"])
def test_resolved_config_toml_reloads_to_the_same_config(full_run, variant):
    data = tomllib.loads((full_run / variant / "config.toml").read_text())
    again = validate_quadrotor(data)
    expected = load_scenario("ch5-nominal").validate(variant, {"sim.duration": 2})
    assert again == expected
    assert again.inner.controller == variant and again.sim.duration == 2.0


@pytest.mark.parametrize("sub", ["", "ii"])
def test_show_prints_the_metrics(full_run, capsys, sub):
    assert main(["show", str(full_run / sub)]) == 0
    out = capsys.readouterr().out
    assert "pos_err_rms" in out and "status" in out and "ok" in out
    assert ("backstepping" in out) == (sub == "")


def test_list_names_the_shipped_scenarios(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("ch5-nominal", "ch5-offset"):
        assert name in out


def test_variant_with_mat_format(full_run, tmp_path, quick_figures):
    out = tmp_path / "one"
    assert main(["run", "ch5-nominal", "--variant", "ii", "--format", "mat", *SHORT, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".iicontrol-run.json", "figures", "ii", "summary.json"]
    assert [p.name for p in quick_figures] == ["figures", "figures"]  # the run's own, then the comparison set
    assert quick_figures[0].parent.name == "ii"
    assert not (out / "backstepping").exists()
    assert sorted(p.name for p in (out / "ii").iterdir()) == [
        "config.toml",
        "figures",
        "metrics.json",
        "timeseries.mat",
    ]
    mat = scipy.io.loadmat(out / "ii" / "timeseries.mat")
    reference = pd.read_parquet(full_run / "ii" / "timeseries.parquet")
    assert sorted(k for k in mat if not k.startswith("__")) == sorted([*reference.columns, "units", "description"])
    for column in reference.columns:  # same config, same numbers
        np.testing.assert_array_equal(mat[column].ravel(), reference[column].to_numpy())


def test_controller_alias_with_csv_format(full_run, tmp_path, quick_figures):
    out = tmp_path / "bs"
    args = [
        "run",
        "ch5-nominal",
        "--controller",
        "backstepping",
        "--format",
        "csv",
        *SHORT,
        "--out",
        str(out),
    ]
    assert main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == [".iicontrol-run.json", "backstepping", "figures", "summary.json"]
    frame = pd.read_csv(out / "backstepping" / "timeseries.csv")
    reference = pd.read_parquet(full_run / "backstepping" / "timeseries.parquet")
    assert list(frame.columns) == list(reference.columns)
    np.testing.assert_allclose(frame.to_numpy(), reference.to_numpy(), rtol=1e-15, atol=0)


# --------------------------------------------------------------------------- bad input
BAD = {
    "unknown scenario": (["run", "nope"], r"unknown scenario 'nope'; allowed: .*ch5-nominal"),
    "unknown variant": (
        ["run", "ch5-nominal", "--variant", "foo"],
        r"--variant: unknown variant 'foo' of ch5-nominal",
    ),
    "unknown controller": (
        ["run", "ch5-nominal", "--controller", "pid"],
        r"--controller: unknown controller 'pid'",
    ),
    "unknown key": (
        ["run", "ch5-nominal", "--set", "inner.foo=1"],
        r"ch5-nominal/ii: inner\.foo: unknown key",
    ),
    "out of range": (["run", "ch5-nominal", "--set", "inner.mu=-1"], r"inner\.mu: mu must be > 0"),
    "malformed set": (["run", "ch5-nominal", "--set", "inner.mu"], r"--set: expected dotted\.key=value"),
    "malformed key": (["run", "ch5-nominal", "--set", "inner..mu=1"], r"--set: malformed key 'inner\.\.mu'"),
    "bad format": (
        ["run", "ch5-nominal", "--format", "xlsx"],
        r"--format: unknown format 'xlsx'; allowed: parquet",
    ),
    "bad step": (
        ["run", "ch5-nominal", "--set", "sim.dt=0.003", *SHORT],
        r"sim: duration 2\.0 must be a whole number",
    ),
    "two variants": (
        ["run", "ch5-nominal", "--variant", "ii", "--controller", "backstepping"],
        r"--variant and --controller",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, case):
    args, message = BAD[case]
    out = tmp_path / "deep" / "nested" / "out"
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert re.search(message, lines[0]), lines[0]
    assert all_entries(tmp_path) == []  # not even the parent directories


def test_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    out = blocker / "sub" / "out"
    assert main(["run", "ch5-nominal", *SHORT, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert (
        len(lines) == 1
        and lines[0].startswith("error: --out: cannot create directory")
        and "a-file" in lines[0]
    )
    assert all_entries(tmp_path) == ["a-file"]


def test_out_naming_an_existing_file_exits_2(tmp_path, capsys):
    target = tmp_path / "results"
    target.write_text("keep me")
    assert main(["run", "ch5-nominal", *SHORT, "--out", str(target)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"error: --out: {target} exists and is not a directory"
    ]
    assert all_entries(tmp_path) == ["results"] and target.read_text() == "keep me"


def test_show_of_a_directory_without_results_exits_2(tmp_path, capsys):
    assert main(["show", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: show: {tmp_path} holds neither summary.json nor metrics.json"]


def test_failure_while_writing_leaves_no_partial_directory(tmp_path, monkeypatch, capsys, quick_figures):
    import iicontrol.plots.runs

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(iicontrol.plots.runs, "plot_run", broken)
    out = tmp_path / "out"
    assert main(["run", "ch5-nominal", *SHORT, "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"error: --out: cannot write {out}: disk full"]
    assert all_entries(tmp_path) == []


def test_installed_script_exit_code_and_message(tmp_path):
    script = Path(sys.executable).with_name("iicontrol")
    command = [str(script)] if script.exists() else [shutil.which("iicontrol") or "iicontrol"]
    out = tmp_path / "out"
    proc = subprocess.run(
        [*command, "run", "ch5-nominal", "--set", "inner.mu=-1", "--out", str(out)],
        capture_output=True, text=True, timeout=120, env={**os.environ, "COLUMNS": "120"},
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [
        "error: ch5-nominal/ii: inner.mu: mu must be > 0 and finite on every axis (got -1)"
    ]
    assert all_entries(tmp_path) == []

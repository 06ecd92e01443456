"""Figures drawn over the cores: the same files, byte for byte, and the same paths in the same order."""

from __future__ import annotations

import multiprocessing
import sys
from pathlib import Path

import numpy as np
import pytest
from test_figures import diverged_run, make_run  # the synthetic runs of the figure tests (same folder)

from iicontrol.errors import ConfigError
from iicontrol.plots import _parallel, sets
from iicontrol.plots._parallel import FigureJob, draw_jobs, figure_workers

STEMS = ("path_3d", "control_inputs", "path_yz")


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="figures are drawn in forked processes on Linux")
def test_forked_workers_write_the_serial_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    runs = {"ii": make_run("ii"), "backstepping": diverged_run("backstepping")}
    monkeypatch.setattr(_parallel, "figure_workers", lambda jobs: 1)
    serial = sets.draw_figures(runs, tmp_path / "serial", "Scenario", STEMS)
    monkeypatch.setattr(_parallel, "figure_workers", lambda jobs: 2)
    forked = sets.draw_figures(runs, tmp_path / "forked", "Scenario", STEMS)
    assert [p.relative_to(tmp_path / "forked") for p in forked] == [p.relative_to(tmp_path / "serial") for p in serial]
    assert len(serial) == 2 * len(STEMS)
    assert _files(tmp_path / "forked") == _files(tmp_path / "serial")


def _fails(path: Path) -> list[Path]:
    raise ValueError(f"cannot draw {path.name}")


def _writes(path: Path) -> list[Path]:
    path.write_text("drawn")
    return [path]


def test_a_failing_figure_raises_after_the_others(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_parallel, "figure_workers", lambda jobs: 2)
    jobs = [FigureJob(_writes, (tmp_path / "a",)), FigureJob(_fails, (tmp_path / "b",))]
    jobs.append(FigureJob(_writes, (tmp_path / "c",)))
    with pytest.raises(ValueError, match="cannot draw b"):
        draw_jobs(jobs)
    assert (tmp_path / "a").read_text() == "drawn" and (tmp_path / "c").read_text() == "drawn"


def test_workers_one_job_one_core_and_inside_a_worker(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(_parallel.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(_parallel, "available_cores", lambda: 4)
    assert figure_workers(1) == 1
    expected = 3 if sys.platform.startswith("linux") else 1
    assert figure_workers(3) == expected
    assert figure_workers(9) == (4 if expected > 1 else 1)
    monkeypatch.setattr(_parallel, "available_cores", lambda: 1)
    assert figure_workers(9) == 1
    monkeypatch.setattr(_parallel, "available_cores", lambda: 4)
    monkeypatch.setattr(multiprocessing, "parent_process", lambda: object())  # as in a reproduce --jobs worker
    assert figure_workers(9) == 1


def test_job_order_is_kept_whatever_the_weights(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_parallel, "figure_workers", lambda jobs: 2)
    weights = np.array([1.0, 5.0, 2.0, 4.0])
    jobs = [FigureJob(_writes, (tmp_path / f"f{i}",), float(w)) for i, w in enumerate(weights)]
    assert draw_jobs(jobs) == [[tmp_path / f"f{i}"] for i in range(len(weights))]


def test_the_environment_variable_caps_the_workers(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_parallel, "available_cores", lambda: 4)
    monkeypatch.setenv(_parallel.WORKERS_VARIABLE, "2")
    assert figure_workers(9) == (2 if sys.platform.startswith("linux") else 1)
    monkeypatch.setenv(_parallel.WORKERS_VARIABLE, "1")
    assert figure_workers(9) == 1
    for bad in ("0", "two", "-3"):
        monkeypatch.setenv(_parallel.WORKERS_VARIABLE, bad)
        with pytest.raises(ConfigError, match=f"IICONTROL_FIGURE_WORKERS='{bad}': expected a whole number >= 1"):
            figure_workers(9)

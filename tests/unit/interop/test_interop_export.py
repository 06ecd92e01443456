"""Time-series exports : ``--format csv|parquet|mat`` round trips with the column names.

``.mat`` files are read back with ``scipy.io.loadmat``: every column is a variable of the same
name holding the same numbers. Every name the engine can write is a valid MATLAB identifier, so
``savemat`` never drops a column (it skips names that start with ``_`` or a digit).
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
import scipy.io

from iicontrol.api import make_config, simulate
from iicontrol.cli import main
from iicontrol.errors import ConfigError
from iicontrol.quadrotor import layout as L
from iicontrol.quadrotor.params import PLANT_PARAM_NAMES
from iicontrol.rundir import MARKER
from iicontrol.sim.result import write_timeseries

MATLAB_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,62}$")


@pytest.fixture(scope="module")
def result():
    cfg = make_config(
        sim__duration=0.3, observer__kind="ii", disturbance__kind="uniform", uncertainty__k_r__amplitude=0.5,
        uncertainty__k_r__frequency=2.0,
    )  # fmt: skip
    return simulate(cfg)


def read_back(path, fmt: str) -> dict[str, np.ndarray]:
    if fmt == "mat":
        data = scipy.io.loadmat(path)
        return {k: v.ravel() for k, v in data.items() if not k.startswith("__") and k not in ("units", "description")}
    frame = pd.read_parquet(path) if fmt == "parquet" else pd.read_csv(path)
    return {k: frame[k].to_numpy() for k in frame.columns}


@pytest.mark.parametrize("fmt", ["mat", "parquet", "csv"])
def test_result_save_round_trips_every_column(result, tmp_path, fmt):
    out = result.save(tmp_path / "run", fmt=fmt)
    back = read_back(out / f"timeseries.{fmt}", fmt)
    assert set(back) == set(result.columns)
    assert {"t", "x", "phi", "tau_p", "x_hat", "d_p", "k_r_true", "z_phi"} <= set(back)
    for name, values in result.columns.items():  # CSV too: pandas writes round-trip float reprs
        np.testing.assert_array_equal(back[name], values, err_msg=name)
    units = ["timeseries.units.csv"] if fmt == "csv" else []  # the columns' units beside a CSV file
    written = sorted(p.name for p in out.iterdir() if p.name != MARKER)  # the marker says the folder is ours
    assert written == sorted(["config.toml", "metrics.json", f"timeseries.{fmt}", *units])


def test_mat_variables_are_columns_of_samples(result, tmp_path):
    path = tmp_path / "ts.mat"
    write_timeseries(path, result.columns, "mat")
    data = scipy.io.loadmat(path)
    n = len(result["t"])
    assert data["t"].shape == (n, 1)
    assert data["t"][-1, 0] == pytest.approx(0.3)


def test_every_engine_column_name_is_a_matlab_identifier():
    names = set(L.COLUMNS) | {f"{p}_true" for p in PLANT_PARAM_NAMES} | {f"k_r_{a}_true" for a in "pqr"}
    for slots in L.CONTROLLER_LOG_NAMES.values():
        names |= set(slots)
    bad = sorted(n for n in names if not MATLAB_NAME.match(n))
    assert bad == []


def test_cli_run_format_mat_writes_loadable_files(tmp_path):
    out = tmp_path / "nominal"
    code = main(
        [
            "run",
            "ch5-nominal",
            "--variant",
            "ii",
            "--set",
            "sim.duration=0.2",
            "--format",
            "mat",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    data = scipy.io.loadmat(out / "ii" / "timeseries.mat")
    assert {"t", "x", "y", "z", "phi", "theta", "psi", "thrust", "tau_p"} <= set(data)
    assert data["t"].shape == (201, 1)
    assert not (out / "ii" / "timeseries.parquet").exists()


def test_cli_rejects_an_unknown_format_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "nominal"
    code = main(["run", "ch5-nominal", "--set", "sim.duration=0.2", "--format", "hdf5", "--out", str(out)])
    assert code == 2
    assert "--format: unknown format 'hdf5'; allowed: parquet, csv, mat" in capsys.readouterr().err
    assert not out.exists()


def test_write_into_rejects_an_unknown_format(result, tmp_path):
    with pytest.raises(ConfigError, match="--format: unknown format 'xlsx'"):
        result.save(tmp_path / "run", fmt="xlsx")
    assert not (tmp_path / "run").exists()

"""Figure sets of the quadrotor scenarios on small synthetic runs."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from iicontrol.plots import quadrotor, sets
from iicontrol.plots._common import decimate
from iicontrol.plots.runs import draw_run_figures, plot_run, run_figure_stems
from iicontrol.sim.result import Result

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def helix_columns(n: int = 400, duration: float = 10.0, *, offset: float = 0.05) -> dict[str, np.ndarray]:
    t = np.linspace(0.0, duration, n)
    cols = {
        "t": t,
        "x_ref": np.cos(0.5 * t),
        "y_ref": np.sin(0.5 * t),
        "z_ref": 0.1 * t,
        "vx_ref": -0.5 * np.sin(0.5 * t),
        "vy_ref": 0.5 * np.cos(0.5 * t),
        "vz_ref": np.full(n, 0.1),
    }
    decay = np.exp(-t)
    for axis in "xyz":
        cols[axis] = cols[f"{axis}_ref"] + offset * decay
        cols[f"v{axis}"] = cols[f"v{axis}_ref"] - offset * decay
    for angle, amp in (("phi", 0.05), ("theta", -0.04), ("psi", 0.0)):
        cols[f"{angle}_ref"] = amp * np.sin(0.5 * t)
        cols[angle] = cols[f"{angle}_ref"] + 0.01 * decay
    for rate in "pqr":
        cols[rate] = 0.01 * np.cos(t)
    cols["thrust"] = 5.1 + 0.1 * np.sin(t)
    for axis in "pqr":
        cols[f"tau_{axis}"] = 0.01 * np.sin(2 * t)
    for i in range(1, 5):
        cols[f"f{i}"] = 1.27 + 0.2 * np.sin(t + i) - (0.5 if i == 3 else 0.0)
        cols[f"omega{i}"] = np.sqrt(np.clip(cols[f"f{i}"], 0.0, None) / 3.13e-5)
    return cols


def make_run(name: str, **extra: np.ndarray) -> Result:
    cols = helix_columns()
    cols.update(extra)
    return Result(name=name, config={}, columns=cols, metrics={"status": "ok", "diverged_at": None})


def diverged_run(name: str, at_index: int = 250) -> Result:
    cols = helix_columns(offset=0.2)
    t = cols["t"]
    growth = np.exp(np.clip(t - t[at_index // 2], 0.0, None))
    for key in ("x", "y", "z", "phi", "theta"):
        cols[key] = cols[key] * growth
    cols = {k: v[: at_index + 1].copy() for k, v in cols.items()}
    cols["x"][-1] = np.nan  # the step that went non-finite
    return Result(
        name=name,
        config={},
        columns=cols,
        metrics={
            "status": "diverged",
            "diverged_at": float(t[at_index]),
            "diverged_reason": "non-finite state",
        },
    )


def observer_run(name: str, rng: np.random.Generator) -> Result:
    cols = helix_columns()
    for axis in "xyz":
        cols[f"v{axis}_hat"] = cols[f"v{axis}"] + 0.02 * rng.standard_normal(cols["t"].size)
        cols[f"{axis}_hat"] = cols[axis] + 0.005 * rng.standard_normal(cols["t"].size)
    return make_run(name, **{k: v for k, v in cols.items() if k.endswith("_hat")})


def adaptive_runs() -> dict[str, Result]:
    t = helix_columns()["t"]
    k_r_true = 1.0 + 0.1 * np.sin(t)
    ii = make_run(
        "ii-adaptive",
        k_r_p_hat=1.0 + 0.1 * (1 - np.exp(-t)),
        k_r_q_hat=1.0 + 0.05 * (1 - np.exp(-t)),
        d_p_hat=0.1 * np.tanh(t),
        k_r_true=k_r_true,
    )
    l1 = make_run(
        "l1-adaptive", theta_p_hat=np.tanh(t), sigma_p_hat=0.01 * np.cos(t), I_R_true=np.ones_like(t)
    )
    return {"ii-adaptive": ii, "l1-adaptive": l1}


def check_written(paths: list[Path], directory: Path, stems: tuple[str, ...]) -> None:
    assert paths, "no figure written"
    assert [p.name for p in paths] == [f"{s}.{ext}" for s in stems for ext in ("png", "svg")]
    for path in paths:
        assert path.parent == directory
        assert path.is_file() and path.stat().st_size > 0
    for path in paths:
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_SIGNATURE
        else:
            head = path.read_bytes()[:400]
            assert b"<svg" in head or b"<?xml" in head
    leftovers = [p.name for p in directory.iterdir() if p.name.startswith(".") or ".tmp" in p.name]
    assert leftovers == []


SET_CASES = [
    ("chapter5_comparison", lambda rng: {"ii": make_run("ii"), "backstepping": make_run("backstepping")}),
    ("chapter5_uncertain", lambda rng: {"ii": make_run("ii"), "backstepping": diverged_run("backstepping")}),
    (
        "chapter6_observers",
        lambda rng: {"ii": observer_run("ii", rng), "luenberger": observer_run("luenberger", rng)},
    ),
    ("chapter7_adaptive", lambda rng: adaptive_runs()),
]


@pytest.fixture(scope="module")
def set_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, list[Path]]]:
    """Each figure set drawn once into its own directory: set name -> (directory, paths)."""
    rng = np.random.default_rng(0)
    outputs = {}
    for set_name, build in SET_CASES:
        out = tmp_path_factory.mktemp(set_name) / "figures" / "nested"
        outputs[set_name] = (out, getattr(sets, set_name)(build(rng), out, "Scenario"))
    return outputs


@pytest.mark.parametrize("set_name", [c[0] for c in SET_CASES])
def test_set_writes_every_figure(set_outputs, set_name: str) -> None:
    out, paths = set_outputs[set_name]
    check_written(paths, out, sets.SETS[set_name])


def test_diverged_run_is_marked(set_outputs) -> None:
    out, _ = set_outputs["chapter5_uncertain"]  # backstepping diverges there
    for stem in ("euler_angles", "control_inputs", "path_3d", "path_yz"):  # t[250] = 250 · 10/399 s
        assert "backstepping: diverged (non-finite state) at t = 6.266 s" in (out / f"{stem}.svg").read_text()
    _, paths = set_outputs["chapter5_comparison"]
    assert "diverged" not in paths[1].read_text()


def test_output_is_deterministic(set_outputs, tmp_path: Path) -> None:
    out, _ = set_outputs["chapter5_uncertain"]
    runs = SET_CASES[1][1](np.random.default_rng(0))
    stems = ("path_3d", "euler_angles")
    again = sets.draw_figures(runs, tmp_path, "Scenario", stems)
    for path in again:
        assert path.read_bytes() == (out / path.name).read_bytes(), path.name


def test_only_diverged_run_is_drawn(tmp_path: Path) -> None:
    run = diverged_run("backstepping", at_index=5)
    run.metrics["diverged_at"] = None  # falls back to the last time sample
    stems = ("path_xy", "rotor_forces")
    paths = sets.draw_figures({"backstepping": run}, tmp_path, "", stems)
    check_written(paths, tmp_path, stems)
    # t[5] = 5 · 10/399 s
    assert "diverged (non-finite state) at t = 0.125 s" in (tmp_path / "path_xy.svg").read_text()


def test_missing_columns_skip_figures(tmp_path: Path) -> None:
    cols = helix_columns()
    keep = ("t", "x", "y", "z", "x_ref", "y_ref", "z_ref")
    runs = {"ii": Result(name="ii", config={}, columns={k: cols[k] for k in keep}, metrics={"status": "ok"})}
    paths = sets.chapter5_comparison(runs, tmp_path, "partial")
    check_written(paths, tmp_path, ("path_3d", "path_xy", "position_error"))
    assert sets.chapter6_observers(runs, tmp_path / "obs", "x") == [
        tmp_path / "obs" / "path_3d.png",
        tmp_path / "obs" / "path_3d.svg",
    ]
    empty = {"none": Result(name="none", config={}, columns={}, metrics={"status": "ok"})}
    assert sets.chapter7_adaptive(empty, tmp_path / "empty", "x") == []
    assert sets.chapter5_comparison({}, tmp_path / "empty", "x") == []


def test_partial_panels_and_unknown_figure(tmp_path: Path) -> None:
    cols = helix_columns()
    runs = {
        "ii": Result(name="ii", config={}, columns={k: cols[k] for k in ("t", "phi", "thrust")}, metrics={})
    }
    assert quadrotor.euler_angles(runs, tmp_path / "euler", "t")[0].is_file()
    assert quadrotor.control_inputs(runs, tmp_path / "inputs", "t")[0].is_file()
    assert quadrotor.path_3d(runs, tmp_path / "p3", "t") == []
    with pytest.raises(KeyError, match="unknown figure 'nope'"):
        sets.draw_figures(runs, tmp_path, "t", ["nope"])


def test_plot_run_adds_estimate_figures(tmp_path: Path) -> None:
    base = ["path_3d", "euler_angles", "control_inputs"]
    observed = observer_run("ii", np.random.default_rng(1))
    assert run_figure_stems(make_run("ii")) == base
    assert run_figure_stems(observed) == [*base, "estimation_error"]
    assert run_figure_stems(adaptive_runs()["l1-adaptive"]) == [*base, "parameter_estimates"]
    check_written(plot_run(observed, tmp_path / "obs"), tmp_path / "obs", (*base, "estimation_error"))
    drilling = Result(name="d", config={}, columns={"s": np.arange(3.0), "H": np.zeros(3)}, metrics={})
    assert plot_run(drilling, tmp_path / "drilling") == []


def test_a_result_writes_data_and_the_caller_draws_its_figures(tmp_path: Path) -> None:
    result = make_run("ii")
    directory = result.save(tmp_path / "run", fmt="csv")
    names = {p.name for p in directory.iterdir()}
    assert {"config.toml", "metrics.json", "timeseries.csv"} <= names and "figures" not in names
    draw_run_figures(result, directory / "figures")
    stems = ("path_3d", "euler_angles", "control_inputs")
    check_written(
        sorted((directory / "figures").iterdir(), key=lambda p: (stems.index(p.stem), p.suffix)),
        directory / "figures",
        stems,
    )


def test_true_column_matching() -> None:
    columns = {"k_r_true": 0, "I_R_true": 0, "d_p_true": 0}
    assert quadrotor.true_column_for("k_r_p_hat", columns) == "k_r_true"
    assert quadrotor.true_column_for("d_p_hat", columns) == "d_p_true"
    assert quadrotor.true_column_for("I_R_hat", columns) == "I_R_true"
    assert quadrotor.true_column_for("theta_p_hat", columns) is None
    runs = adaptive_runs()
    assert quadrotor.adaptive_estimate_columns(runs) == [
        "d_p_hat",
        "k_r_p_hat",
        "k_r_q_hat",
        "sigma_p_hat",
        "theta_p_hat",
    ]


def test_existing_figure_is_replaced(tmp_path: Path) -> None:
    (tmp_path / "path_3d.png").write_bytes(b"old")
    quadrotor.path_3d({"ii": make_run("ii")}, tmp_path / "path_3d", "new")
    assert (tmp_path / "path_3d.png").read_bytes()[:8] == PNG_SIGNATURE


def test_import_is_cheap() -> None:
    import subprocess

    code = "import iicontrol.plots, iicontrol.plots.sets, iicontrol.plots.runs, iicontrol.plots.maps, sys;"
    code += "import iicontrol.plots.animation, iicontrol.plots.captions, iicontrol.plots.drilling;"
    code += "print(any(m.startswith(('matplotlib', 'pandas')) for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_decimate_keeps_extremes_and_ends() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 30.0, 30001)
    v = rng.standard_normal(t.size)
    v[12345] = 50.0
    v[20000] = np.nan
    td, vd = decimate(t, v, max_points=2000)
    assert td.size <= 2002
    assert td[0] == t[0] and td[-1] == t[-1]
    assert np.nanmax(vd) == 50.0 and np.nanmin(vd) == np.nanmin(v)
    assert np.isin(td, t).all() and np.all(np.diff(td) > 0)
    short_t, short_v = decimate(t[:10], v[:10])
    assert np.array_equal(short_t, t[:10]) and np.array_equal(short_v, v[:10])

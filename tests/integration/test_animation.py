"""`iicontrol animate` and `iicontrol plot` on run directories: decoded videos, overlaid figures, errors."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from iicontrol.cli import main
from iicontrol.experiments.animations import read_runs
from iicontrol.plots.runs import plot_results
from iicontrol.sim.result import Result

DURATION = 2.0
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _run(name: str, controller: str, scenario: str, offset: float) -> Result:
    t = np.linspace(0.0, DURATION, 201)
    cols = {
        "t": t, "x": np.cos(0.5 * t) + offset * np.exp(-t), "y": np.sin(0.5 * t), "z": 0.1 * t,
        "x_ref": np.cos(0.5 * t), "y_ref": np.sin(0.5 * t), "z_ref": 0.1 * t,
        "phi": 0.05 * np.sin(t), "theta": -0.04 * np.sin(t), "psi": np.zeros_like(t),
    }  # fmt: skip
    config = {
        "scenario": {"name": scenario},
        "plant": {"l": 0.205},
        "inner": {"controller": controller},
        "observer": {"kind": "none"},
    }
    return Result(name=name, config=config, columns=cols, metrics={"status": "ok", "diverged_at": None})


@pytest.fixture(scope="module")
def scenario_dirs(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("runs")
    first, second = root / "first", root / "second"
    for directory, scenario, offset in ((first, "ch5-nominal", 0.0), (second, "ch5-offset", 0.3)):
        for name, controller in (("ii", "ii"), ("backstepping", "backstepping")):
            _run(name, controller, scenario, offset).save(directory / name, fmt="csv")
    return first, second


def test_mp4_has_the_frames_and_size_asked_for(scenario_dirs, tmp_path) -> None:
    iio = pytest.importorskip("imageio.v3")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "flight.mp4"
    assert main(["animate", str(scenario_dirs[0]), "--out", str(out), "--fps", "5", "--speed", "1"]) == 0
    frames = iio.imread(out, index=None)
    # 2 s at 5 fps and real time: frames at t = 0, 0.2, ..., 2.0; two variants side by side
    assert frames.shape == (11, 320, 640, 3)
    assert frames.dtype == np.uint8


def test_gif_of_one_variant_overlaid_and_faster(scenario_dirs, tmp_path) -> None:
    from PIL import Image

    out = tmp_path / "one.gif"
    args = ["animate", str(scenario_dirs[1]), "--variant", "ii", "--out", str(out), "--fps", "5", "--speed", "2"]
    assert main([*args, "--overlay"]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == 6  # t = 0, 0.4, ..., 2.0 s
        assert gif.size == (320, 320)
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert last.shape == (320, 320, 3) and (last < 128).any()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--variant", "nope", "--out", "x.gif"], "--variant: no variant 'nope'"),
        (["--out", "x.avi"], "--out: unknown animation type '.avi'; allowed: .mp4, .gif"),
        (["--out", "x.gif", "--fps", "0"], "--fps: must be a number in (0, 120]"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(scenario_dirs, tmp_path, capsys, args, message) -> None:
    assert main(["animate", str(scenario_dirs[0]), *[a if "." not in a else str(tmp_path / a) for a in args]]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not list(tmp_path.iterdir())  # nothing written


def test_mp4_without_the_extra_names_it(scenario_dirs, tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails as if not installed
    assert main(["animate", str(scenario_dirs[0]), "--out", str(tmp_path / "f.mp4")]) == 2
    err = capsys.readouterr().err.strip()
    assert "pip install iicontrol[anim]" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "f.mp4").exists()


def test_plot_overlays_folders_with_labels_from_their_configs(scenario_dirs, tmp_path) -> None:
    out = tmp_path / "overlay.png"
    args = ["plot", *map(str, scenario_dirs), "-q", "x", "-q", "phi", "--out", str(out)]
    assert main(args) == 0
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    runs = {}
    for directory in scenario_dirs:
        for name, run in read_runs(directory).items():
            runs[f"{run.config['scenario']['name']}/{name}"] = run
    fig = plot_results(runs, ["x", "phi"])
    top, bottom = fig.axes
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert labels == [
        "ch5-nominal/backstepping", "reference", "ch5-nominal/ii", "ch5-offset/backstepping", "ch5-offset/ii",
    ]  # fmt: skip
    assert bottom.get_xlabel() == "time t [s]"


def test_plot_names_a_missing_column(scenario_dirs, tmp_path, capsys) -> None:
    assert main(["plot", str(scenario_dirs[0]), "-q", "zz", "--out", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "--quantity: no run has a column 'zz' (did you mean 'z'?)" in err
    assert main(["plot", str(scenario_dirs[0]), "--out", str(tmp_path / "p.txt")]) == 2
    assert "--out: unknown figure type '.txt'" in capsys.readouterr().err

"""Figure conventions: a colour per controller and distinct line styles, no offset labels, units, captions."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from iicontrol.plots import captions, drilling, quadrotor
from iicontrol.plots._common import (
    MIN_RELATIVE_SPAN,
    ensure_min_span,
    figure,
    method_of,
    styles_for,
    transient_end,
)
from iicontrol.sim.result import Result


def _run(name: str, controller: str | None, observer: str = "none", duration: float = 10.0, **cols) -> Result:
    t = np.linspace(0.0, duration, 301)
    columns = {"t": t, "phi": 0.01 * np.sin(t), "phi_ref": 0.01 * np.sin(t), **cols}
    config = {"inner": {"controller": controller}, "observer": {"kind": observer}} if controller else {}
    return Result(name=name, config=config, columns=columns, metrics={"status": "ok"})


def _svg_texts(path: Path) -> list[str]:
    """The texts of an SVG written with ``svg.fonttype = path`` (matplotlib keeps each one as a comment)."""
    return re.findall(r"<!-- (.*?) -->", path.read_text())


def test_one_colour_per_controller_and_a_distinct_line_style_per_run() -> None:
    runs = {
        "ii": _run("ii", "ii"),
        "backstepping": _run("backstepping", "backstepping"),
        "ii-offset": _run("ii-offset", "ii"),
        "luenberger": _run("luenberger", "ii", observer="luenberger"),
    }
    styles = styles_for(runs)
    colours = {name: s["color"] for name, s in styles.items()}
    assert colours["ii"] == colours["ii-offset"]
    assert len({colours["ii"], colours["backstepping"], colours["luenberger"]}) == 3
    assert len({str(s["linestyle"]) for s in styles.values()}) == len(runs)
    reordered = styles_for(dict(reversed(list(runs.items()))))
    assert {n: s["color"] for n, s in reordered.items()} == colours  # the colour follows the controller
    assert method_of(runs["luenberger"]) == "ii + luenberger observer"
    assert method_of(_run("backstepping", None)) == "backstepping"  # no configuration: the run's name
    assert styles["ii"]["linewidth"] > styles["backstepping"]["linewidth"]  # the first line shows under the others


def test_a_constant_estimate_with_round_off_noise_stays_flat_and_has_no_offset() -> None:
    noise = 1e-13 * np.random.default_rng(0).standard_normal(500)
    with figure() as fig:
        ax = fig.add_subplot()
        ax.plot(np.arange(500.0), 2.923506202 + noise)
        ensure_min_span(ax)
        fig.canvas.draw()
        lo, hi = ax.get_ylim()
        assert hi - lo >= MIN_RELATIVE_SPAN * 2.923506202 * (1 - 1e-9)
        assert ax.yaxis.get_offset_text().get_text() == ""
        ax2 = fig.add_subplot()
        ax2.plot(np.arange(500.0), noise)  # round-off around zero
        ensure_min_span(ax2, floor=1e-3)
        assert np.diff(ax2.get_ylim())[0] >= 1e-3 * (1 - 1e-9)


def _drilling_run(name: str, controller: str) -> Result:
    s = np.linspace(0.0, 200.0, 401)
    noise = 1e-13 * np.sin(37.0 * s)
    cols = {
        "s": s, "H": 0.1 * np.sin(0.05 * s), "H_ref": 0.1 * np.sin(0.05 * s), "H_err": 1e-3 * np.cos(s),
        "Psi": 0.005 * np.cos(0.05 * s), "Psi_ref": 0.005 * np.cos(0.05 * s), "F_pad": 1e5 * np.sin(s),
        "theta0_hat": 2.923506202 + noise, "theta0": np.full_like(s, 2.923506202),
        "sigma_hat": noise, "sigma": np.zeros_like(s),
    }  # fmt: skip
    config = {"scenario": {"name": "ch8-l1-nominal"}, "inner": {"controller": controller}}
    return Result(name=name, config=config, columns=cols, metrics={"status": "ok"})


def test_drilling_figures_use_square_bracket_units_and_no_offset(tmp_path: Path) -> None:
    paths = drilling.plot_drilling_comparison({"l1-adaptive": _drilling_run("l1-adaptive", "l1-adaptive")},
                                              tmp_path, "ch8-l1-nominal")  # fmt: skip
    assert [p.name for p in paths[::2]] == [f"{stem}.png" for stem in drilling.STEMS]
    texts = [t for stem in drilling.STEMS for t in _svg_texts(tmp_path / f"{stem}.svg")]
    assert "distance drilled s [m]" in texts and r"$\theta_0$ [1/m]" in texts and r"$\sigma$ [-]" in texts
    assert not [t for t in texts if "(m)" in t or "(N)" in t or "(rad)" in t]
    assert not [t for t in texts if re.search(r"1e[−-]\d", t)]  # no offset or multiplier text
    assert any("thesis Fig. 8.5" in t for t in _svg_texts(tmp_path / "estimates.svg"))


def test_estimate_labels_carry_symbols_and_the_declared_units() -> None:
    from iicontrol.quadrotor.controllers import adaptive_ii, adaptive_l1

    declared = {q.name: q.unit for q in (*adaptive_ii.LOGS, *adaptive_l1.LOGS)}
    for family, (_, unit, _) in quadrotor.ESTIMATE_FAMILIES.items():
        for axis in "pqr":
            column = f"{family}_{axis}_hat"
            assert declared[column].replace("^2", "²") == unit
            label = quadrotor.estimate_label(column)
            assert label.endswith(f"[{unit}]") and label.startswith("$\\hat")
    assert quadrotor.estimate_label("k_r_q_hat") == r"$\hat k_{r,q}$ [N m s/rad]"


def test_estimate_grid_rotor_forces_and_transient_panels(tmp_path: Path) -> None:
    t = np.linspace(0.0, 30.0, 3001)
    long = {
        "f1": 1.3 - 2.0 * np.exp(-5 * t), "f2": np.full_like(t, 1.3), "k_r_p_hat": 0.1 + 0.01 * np.exp(-t),
        "k_r_true": np.full_like(t, 0.105), "theta_kr_p_hat": np.exp(-t),
    }  # fmt: skip
    runs = {"ii-adaptive": _run("ii-adaptive", "ii-adaptive", duration=30.0, **long)}
    runs["ii-adaptive"].columns["t"] = t
    quadrotor.parameter_estimates(runs, tmp_path / "estimates", "ch7")
    texts = _svg_texts(tmp_path / "estimates.svg")
    assert r"$\hat k_{r,p}$ [N m s/rad]" in texts and "true value" in texts
    assert not [x for x in texts if "value [SI]" in x or "theta kr" in x]  # the law's states are left out
    quadrotor.rotor_forces(runs, tmp_path / "forces", "ch5")
    texts = _svg_texts(tmp_path / "forces.svg")
    assert "ii-adaptive: commanded (before clipping)" in texts and "ii-adaptive: applied" in texts
    assert "rotor force $f_1$ [N]" in texts and "first 1.5 s" in texts
    assert transient_end(runs) == pytest.approx(1.5)
    assert transient_end({"short": _run("short", "ii", duration=10.0)}) is None


def test_captions_name_the_thesis_figures() -> None:
    assert captions.caption("ch5-nominal", "path_3d", "x") == "x (thesis Figs 5.2, 5.3)"
    assert captions.caption("ch5-nominal", "path_3d", "x", ["ii"]) == "x (thesis Fig. 5.2)"
    assert captions.caption("ch7-adaptive", "euler_angles", "x", ["l1-adaptive", "ii-adaptive"]) == (
        "x (thesis Figs 7.5, 7.10)"
    )
    assert captions.caption("ch5-nominal", "rotor_forces", "x") == "x (not in the thesis)"
    assert captions.caption(None, "path_3d", "x") == "x"


def test_every_caption_points_at_a_shipped_scenario_variant_and_figure() -> None:
    from iicontrol.plots.sets import SETS
    from iicontrol.scenarios.registry import load_scenario

    scenarios_of: dict[str, set[str]] = {}
    for name, stems in captions.THESIS_FIGURES.items():
        scenario = load_scenario(name)
        written = drilling.STEMS if name.startswith("ch8-") else SETS[scenario.figures]
        for stem, by_variant in stems.items():
            assert stem in written, (name, stem)
            assert set(by_variant) <= set(scenario.variant_names()), (name, stem)
            for number in by_variant.values():
                scenarios_of.setdefault(number, set()).add(name)
    # each thesis figure of chapters 5-8 that shows a simulation is reproduced by one scenario
    assert all(len(names) == 1 for names in scenarios_of.values()), scenarios_of
    numbers = set(scenarios_of)
    expected = {f"5.{i}" for i in range(2, 20)} | {f"6.{i}" for i in range(2, 8)}
    expected |= {f"7.{i}" for i in range(3, 13)} | {f"8.{i}" for i in range(2, 9)}
    assert set(numbers) == expected


def test_result_plot_returns_a_figure_with_units_and_references() -> None:
    from iicontrol.sim.blocks import Quantity

    run = _run("ii", "ii", x=np.ones(301), x_ref=np.ones(301) * 1.1, y=np.zeros(301), z=np.zeros(301))
    run.quantities = {"x": Quantity("x", "m", "position, world x")}
    fig = run.plot("x", "phi")
    top, bottom = fig.axes
    assert top.get_ylabel() == "x [m]" and bottom.get_ylabel() == "phi"
    assert [t.get_text() for t in top.get_legend().get_texts()] == ["ii", "reference"]
    assert len(run.plot().axes) == 3  # x, y, z

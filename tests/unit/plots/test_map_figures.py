"""Stability-map and observer trade-off figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from iicontrol.plots import maps

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def stability_table(seeds: int = 1) -> pd.DataFrame:
    rows = []
    limits = {"ii": 0.6, "backstepping": 0.25, "ii-literal": 10.0}
    for controller, limit in limits.items():
        for mult in (0.5, 1.0, 2.0):
            for amp in np.geomspace(0.05, 2.0, 8):
                for seed in range(seeds):
                    stable = amp < limit * mult ** (-0.3) or (seeds > 1 and seed == 0 and amp < 1.5 * limit)
                    rows.append(
                        {
                            "controller": controller,
                            "amplitude": amp,
                            "frequency_multiplier": mult,
                            "stable": bool(stable),
                            "diverged_at": np.nan if stable else 10.0 / amp,
                        }
                    )
    rows.append({"controller": "ii", "amplitude": 0.0, "frequency_multiplier": 1.0, "stable": True})
    return pd.DataFrame(rows)


def assert_pair(paths: list[Path]) -> None:
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert paths[0].read_bytes()[:8] == PNG_SIGNATURE
    assert all(p.stat().st_size > 0 for p in paths)
    assert not [p for p in paths[0].parent.iterdir() if ".tmp" in p.name]


@pytest.mark.parametrize(("controller", "seeds"), [("ii", 1), ("backstepping", 3), ("ii-literal", 1)])
def test_stability_heatmap(tmp_path: Path, controller: str, seeds: int) -> None:
    assert_pair(maps.stability_heatmap(stability_table(seeds), controller, tmp_path / "map", controller))


def test_heatmap_single_point_and_absent_controller(tmp_path: Path) -> None:
    table = stability_table().iloc[:1]
    assert_pair(maps.stability_heatmap(table, "ii", tmp_path / "one", "one point"))
    assert maps.stability_heatmap(table, "nope", tmp_path / "none", "x") == []
    assert maps.stability_heatmap(table.drop(columns="stable"), "ii", tmp_path / "none", "x") == []


def test_boundary_is_smallest_unstable_amplitude() -> None:
    table = stability_table()
    rows = table[table["controller"] == "backstepping"]
    edge = maps.boundary(rows)
    for mult, amp in edge.items():
        own = rows[rows["frequency_multiplier"] == mult]
        assert amp == own.loc[~own["stable"], "amplitude"].min()
    assert maps.boundary(table[table["controller"] == "ii-literal"]).isna().all()


def test_stability_boundaries(tmp_path: Path) -> None:
    paths = maps.stability_boundaries(stability_table(), tmp_path / "boundaries", "boundaries")
    assert_pair(paths)
    assert "ii-literal: stable up to A" in paths[1].read_text()
    assert maps.stability_boundaries(pd.DataFrame({"controller": []}), tmp_path / "x", "x") == []


def test_tradeoff(tmp_path: Path) -> None:
    table = pd.DataFrame(
        {
            "observer": ["ii"] * 3 + ["luenberger"] * 3,
            "decay_time": [0.1, 0.3, 1.0, 0.12, 0.35, 1.1],
            "vel_err_std": [0.3, 0.1, 0.03, [0.5, 0.4, 0.45], 0.2, 0.05],
        }
    )
    assert_pair(maps.tradeoff(table, tmp_path / "tradeoff", "trade-off"))
    assert maps.tradeoff(table.drop(columns="observer"), tmp_path / "none", "x") == []

"""Grid syntax (docs/model.md, Grids and sweeps) and sweep planning (nothing simulated)."""

from __future__ import annotations

import numpy as np
import pytest

from iicontrol.analysis.sweep import GridAxis, grid_points, parse_grid, plan_sweep
from iicontrol.errors import ConfigError


def test_linear_grid_is_inclusive() -> None:
    axis = parse_grid("uncertainty.k_r.amplitude=0:1:5")
    assert axis == GridAxis("uncertainty.k_r.amplitude", (0.0, 0.25, 0.5, 0.75, 1.0))


def test_log_grid_is_geometric() -> None:
    axis = parse_grid("inner.mu=1:1000:4:log")
    np.testing.assert_allclose(axis.values, [1.0, 10.0, 100.0, 1000.0], rtol=1e-12)
    ratios = np.diff(np.log(axis.values))
    np.testing.assert_allclose(ratios, ratios[0])


def test_explicit_values_are_toml_literals() -> None:
    assert parse_grid("inner.controller=ii,backstepping,ii-literal").values == (
        "ii",
        "backstepping",
        "ii-literal",
    )
    assert parse_grid("inner.mu=6, 8.5").values == (6, 8.5)
    assert parse_grid("initial.position=[0.5, 0, 0],[1, 0, 0]").values == ([0.5, 0, 0], [1, 0, 0])
    assert parse_grid("sim.seed=3").values == (3,)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("inner.mu", r"--grid: expected key=start:stop:num"),
        ("=1,2", r"malformed key"),
        ("inner.mu=1:2", r"expected start:stop:num or start:stop:num:log"),
        ("inner.mu=1:2:3:lin", r"expected start:stop:num or start:stop:num:log"),
        ("inner.mu=a:2:3", r"start must be a number"),
        ("inner.mu=1:2:0", r"num must be an integer >= 1"),
        ("inner.mu=1:2:x", r"num must be an integer >= 1"),
        ("inner.mu=0:2:3:log", r"a log grid needs start > 0"),
        ("inner.mu=", r"no values"),
    ],
)
def test_bad_grids(text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_grid(text)


def test_product_order_and_duplicates() -> None:
    pts = grid_points([parse_grid("a.b=1,2"), parse_grid("c.d=x,y,z")])
    assert pts[:4] == [
        {"a.b": 1, "c.d": "x"},
        {"a.b": 1, "c.d": "y"},
        {"a.b": 1, "c.d": "z"},
        {"a.b": 2, "c.d": "x"},
    ]
    assert len(pts) == 6
    with pytest.raises(ConfigError, match=r"key 'a.b' is given twice"):
        grid_points([parse_grid("a.b=1"), parse_grid("a.b=2")])


PAIR = ["ii", "backstepping"]  # the thesis-tuned variants of ch5-nominal
SEED = {"sim.seed": 10}


def test_plan_numbers_runs_and_seeds() -> None:
    plan = plan_sweep("ch5-nominal", ["inner.mu=6,8"], seeds=3, variants=PAIR, overrides=SEED, chunk_size=4)
    assert len(plan.configs) == 2 * 2 * 3 and plan.n_chunks == 3
    assert [m["seed"] for m in plan.meta[:6]] == [10, 11, 12, 10, 11, 12]  # base_seed + 0..N-1 per point
    assert [m["variant"] for m in plan.meta] == ["ii"] * 6 + ["backstepping"] * 6
    assert all(not c.sim.keep_timeseries for c in plan.configs)
    assert plan.configs[3].inner.mu == [8.0] * 3
    again = plan_sweep("ch5-nominal", ["inner.mu=6,8"], seeds=3, variants=PAIR, overrides=SEED, chunk_size=4)
    assert again.fingerprint == plan.fingerprint
    other = plan_sweep("ch5-nominal", ["inner.mu=6,8"], seeds=2, variants=PAIR, overrides=SEED, chunk_size=4)
    assert other.fingerprint != plan.fingerprint


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"grid": ["inner.mu=-1,8"]}, r"ch5-nominal/ii at inner.mu=-1: inner.mu: mu must be > 0"),
        ({"grid": ["inner.nonsense=1"]}, r"inner.nonsense: unknown key"),
        ({"grid": [], "seeds": 0}, r"--seeds: must be an integer >= 1"),
        ({"grid": [], "chunk_size": 0}, r"--chunk-size: must be an integer >= 1"),
        ({"grid": [], "variants": ["nope"]}, r"--variant: unknown variant 'nope'"),
    ],
)
def test_plan_rejects_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        plan_sweep("ch5-nominal", **kwargs)

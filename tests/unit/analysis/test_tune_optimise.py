"""The tuning's building blocks against mathematics: optimisers on known minima, settling times, aggregation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from iicontrol.analysis.tune.constraints import ii_settling_time, luenberger_settling_time
from iicontrol.analysis.tune.objective import PENALTY, RobustSpec, Scored, parse_robust, score_population
from iicontrol.analysis.tune.optimise import differential_evolution, nsga2, pareto_mask
from iicontrol.analysis.tune.space import SearchSpace, TunedParam, parse_param
from iicontrol.errors import ConfigError


def _scored(values: np.ndarray) -> Scored:
    n = len(values)
    zeros = np.zeros(n)
    return Scored(np.asarray(values, dtype=float).reshape(n, -1), zeros, zeros, zeros, np.full(n, np.nan))


def test_differential_evolution_finds_a_known_minimum_through_the_batch_interface() -> None:
    # f(k) = (log10 k1 - log10 3)^2 + (k2 - 0.7)^2 on k1 in [0.1, 100] (log), k2 in [-2, 2]: minimum at (3, 0.7)
    space = SearchSpace((TunedParam("a", 0.1, 100.0, True), TunedParam("b", -2.0, 2.0)), (1.0, 0.0))
    calls: list[int] = []

    def evaluate(unit: np.ndarray) -> Scored:
        calls.append(len(unit))
        k = space.values(unit)
        return _scored((np.log10(k[:, 0]) - math.log10(3.0)) ** 2 + (k[:, 1] - 0.7) ** 2)

    seen: list[np.ndarray] = []

    def recording(unit: np.ndarray) -> Scored:
        seen.append(space.values(unit))
        return evaluate(unit)

    settings = differential_evolution(recording, 2, 600, seed=3, x0=space.default_unit())
    points = np.vstack(seen)
    f = (np.log10(points[:, 0]) - math.log10(3.0)) ** 2 + (points[:, 1] - 0.7) ** 2
    best = points[int(np.argmin(f))]
    assert best[0] == pytest.approx(3.0, rel=0.02) and best[1] == pytest.approx(0.7, abs=0.01)
    assert sum(calls) == settings.evaluations <= 600  # every generation was one batch call
    assert len(calls) == settings.generations and len(set(calls)) == 1
    np.testing.assert_allclose(seen[0][0], [1.0, 0.0])  # the scenario's gains are a member of the first batch


def test_nsga2_front_lies_on_the_known_pareto_set() -> None:
    pytest.importorskip("optuna")

    # f1 = u0, f2 = 1 - sqrt(u0) + u1: the Pareto set is u1 = 0, front f2 = 1 - sqrt(f1)
    def evaluate(unit: np.ndarray) -> Scored:
        return _scored(np.c_[unit[:, 0], 1.0 - np.sqrt(unit[:, 0]) + unit[:, 1]])

    seen: list[np.ndarray] = []

    def recording(unit: np.ndarray) -> Scored:
        seen.append(unit.copy())
        return evaluate(unit)

    nsga2(recording, 2, 400, seed=1, x0=None)
    u = np.vstack(seen)
    values = evaluate(u).values
    front = pareto_mask(values, np.ones(len(u), bool))
    assert front.sum() >= 5
    gap = values[front, 1] - (1.0 - np.sqrt(values[front, 0]))
    assert np.all(gap >= -1e-12) and np.median(gap) < 0.05


def test_pareto_mask_of_a_small_set() -> None:
    v = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [2.5, 2.5], [1.0, 3.5], [0.5, 5.0]])
    feasible = np.array([True, True, True, True, True, False])
    assert pareto_mask(v, feasible).tolist() == [True, True, True, False, False, False]


def test_settling_times_equal_the_closed_forms() -> None:
    # I&I: z0 e^{-(λ+κ)t} reaches 2 % at ln(50)/(λ+κ)
    assert ii_settling_time(5.0, 1.827) == pytest.approx(math.log(50.0) / 6.827)
    # Luenberger, error state (e1, e2) from (0, 1), poles p1 < p2, l1 = p1 + p2 - κ:
    # e1 = (e^{-p1 t} - e^{-p2 t})/(p2 - p1), e2 = ė1 + l1 e1 = ((p2 - κ) e^{-p1 t} + (κ - p1) e^{-p2 t})/(p2 - p1)
    for kappa in (0.0, 1.827):
        def e2(t: float, k: float = kappa) -> float:
            return ((12.0 - k) * math.exp(-8.0 * t) + (k - 8.0) * math.exp(-12.0 * t)) / 4.0 - 0.02

        assert luenberger_settling_time(8.0, 12.0, kappa) == pytest.approx(brentq(e2, 0.1, 2.0), abs=1e-3)


@pytest.mark.parametrize(
    ("spec", "expected"),
    [("mean:4", 2.5), ("worst:4", 4.0), ("cvar:0.5:4", 3.5), ("cvar:0.1:4", 4.0), ("cvar:1:4", 2.5)],
)
def test_robust_aggregates(spec: str, expected: float) -> None:
    assert parse_robust(spec).reduce(np.array([3.0, 1.0, 4.0, 2.0])) == pytest.approx(expected)


@pytest.mark.parametrize("bad", ["mean", "mean:0", "worst:x", "cvar:0:4", "cvar:1.5:4", "median:4", "cvar:4"])
def test_bad_robust_specs_name_the_option(bad: str) -> None:
    with pytest.raises(ConfigError, match=r"--robust"):
        parse_robust(bad)


def _row(status: str, t_end: float, value: float) -> dict:
    return {"status": status, "t_end": t_end, "pos_err_rms": value}


def test_infeasible_candidates_rank_after_feasible_ones_and_by_time_of_divergence() -> None:
    rows = [_row("ok", 10.0, 5.0), _row("diverged", 8.0, 0.1), _row("diverged", 2.0, 0.01), _row("ok", 10.0, 1.0)]
    s = score_population(rows, 4, ["pos_err_rms"], RobustSpec(), 10.0)
    score = s.score()
    assert list(np.argsort(score)) == [3, 0, 1, 2]
    assert score[1] == pytest.approx(PENALTY * 1.2) and score[2] == pytest.approx(PENALTY * 1.8)
    # with two seeds per candidate, one diverged seed makes the candidate infeasible
    rows2 = [_row("ok", 10.0, 1.0), _row("diverged", 5.0, 1.0), _row("ok", 10.0, 2.0), _row("ok", 10.0, 4.0)]
    s2 = score_population(rows2, 2, ["pos_err_rms"], RobustSpec("worst", 2), 10.0)
    assert s2.feasible.tolist() == [False, True] and s2.values[1, 0] == 4.0
    assert s2.divergence[0] == pytest.approx(0.25)


def test_constraint_violation_is_relative_to_the_limit() -> None:
    rows = [_row("ok", 1.0, 1.0), _row("ok", 1.0, 2.0)]
    s = score_population(rows, 2, ["pos_err_rms"], RobustSpec(), 1.0, constraint=np.array([0.9, 1.5]), limit=1.0)
    assert s.feasible.tolist() == [True, False] and s.violation[1] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("text", "match"),
    [("inner.mu", "expected key=low"), ("inner.mu=3:1", "low must be smaller"), ("inner.mu=0:5:log", "low > 0"),
     ("inner.mu=a:5", "low must be a number"), ("inner.mu=1:2:lin", "expected key=low:high"),
     ("inner..mu=1:2", "malformed key")],
)  # fmt: skip
def test_bad_params_name_the_option(text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_param(text)


def test_unit_cube_map_round_trips_and_indexed_keys_parse() -> None:
    p = parse_param("observer.poles[1]=1:100:log")
    assert (p.key, p.index, p.log, p.name) == ("observer.poles", 1, True, "observer.poles[1]")
    space = SearchSpace((p, parse_param("inner.gamma=2:4")), (12.0, 3.0))
    np.testing.assert_allclose(space.values(np.array([[0.5, 0.25]])), [[10.0, 2.5]])
    np.testing.assert_allclose(space.unit([10.0, 2.5]), [0.5, 0.25])
    ov, attrs = space.overrides([20.0, 3.0], {"observer": {"poles": [8.0, 12.0]}})
    assert ov == {"observer.poles": [8.0, 20.0], "inner.gamma": 3.0} and attrs == {}

"""Tuning on the engine: tuned gains beat the thesis gains, determinism, diverging bounds, a Python controller."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from iicontrol.analysis.tune import TuningError, plan_tuning, run_tuning
from iicontrol.errors import ConfigError

SHORT = {"sim.duration": 4.0}  # the checks' "full length" in these tests


def _plan(**kwargs):
    args = {"variant": "ii", "budget": 16, "horizon": 2.0, "overrides": SHORT, "holdout_seeds": 2}
    args.update(kwargs)
    return plan_tuning("ch5-nominal", args.pop("params", ["inner.mu=decade", "inner.gamma=decade"]), **args)


@pytest.fixture(scope="module")
def ii_tuning():
    return run_tuning(_plan(), chunk_size=7)


def test_tuned_ii_beats_the_thesis_gains_on_training_and_held_out_runs(ii_tuning) -> None:
    checks = ii_tuning.checks
    for name in ("training", "full", "holdout_seeds", "holdout_trajectory"):
        tuned, default = checks[name]["tuned"], checks[name]["default"]
        assert tuned["feasible"] and default["feasible"]
        assert tuned["objectives"]["pos_err_rms"] < default["objectives"]["pos_err_rms"], name
    assert checks["holdout_seeds"]["seeds"] == [10_000, 10_001]
    assert checks["holdout_trajectory"]["overrides"]["reference.radius"] == 1.5
    h = ii_tuning.history
    assert len(h) == ii_tuning.evaluations <= 16
    # the first candidate is the thesis tuning; the tuned value is the history's minimum
    assert (h.loc[0, "inner.mu"], h.loc[0, "inner.gamma"]) == pytest.approx((8.0, 20.0))
    assert ii_tuning.best_objectives["pos_err_rms"] == h["pos_err_rms"].min()
    assert 0.8 <= ii_tuning.best["inner.mu"] <= 80.0 and 2.0 <= ii_tuning.best["inner.gamma"] <= 200.0


def test_identical_for_any_chunk_size_and_resumed_from_the_directory(ii_tuning, tmp_path: Path) -> None:
    again = run_tuning(_plan(), chunk_size=64, out=tmp_path / "t")
    assert again.history.equals(ii_tuning.history) and again.best == ii_tuning.best
    assert again.checks == ii_tuning.checks
    resumed = run_tuning(_plan(), chunk_size=64, out=tmp_path / "t")
    assert resumed.runs_simulated == 0 and resumed.runs_reused == again.runs_simulated
    assert resumed.history.equals(again.history)
    with pytest.raises(ConfigError, match="holds a different tuning"):
        run_tuning(_plan(seed=1), out=tmp_path / "t")


def test_bounds_where_most_candidates_diverge_still_give_a_stable_tuning() -> None:
    # K_P above about 55 1/s^2 makes the outer loop leave the pitch limit within 2 s: ~80 % of this log range
    plan = _plan(params=["outer.kp=20:2000:log"], horizon=2.0, overrides={"sim.duration": 2.0}, holdout_seeds=1,
                 budget=24)  # fmt: skip
    outcome = run_tuning(plan)
    h = outcome.history
    assert (~h["feasible"]).mean() > 0.5
    assert outcome.checks["training"]["tuned"]["feasible"] and outcome.checks["full"]["tuned"]["feasible"]
    infeasible = h[~h["feasible"]]
    assert (infeasible["score"] > h[h["feasible"]]["score"].max()).all()


def test_bounds_where_every_candidate_diverges_give_a_clear_message() -> None:
    plan = _plan(params=["outer.kp=400:5000:log"], horizon=1.0, overrides={"sim.duration": 2.0})
    with pytest.raises(TuningError, match=r"none of the \d+ candidates was feasible.*narrow the --param bounds"):
        run_tuning(plan)


class _PD:
    """Euler-angle PD attitude law with exact cancellation (a user's Python controller, docs/extending.md)."""

    state_names: tuple[str, ...] = ()

    def __init__(self, kp: float = 100.0, kd: float = 20.0) -> None:
        from iicontrol.quadrotor.params import QuadrotorParams

        self.kp, self.kd, self.p = kp, kd, QuadrotorParams()

    def initial_state(self, x0):
        return np.zeros(0)

    def derivative(self, t, xc, y, ref):
        return np.zeros(0)

    def output(self, t, xc, y, ref):
        from iicontrol.quadrotor import model

        p, (phi, theta, _), nu = self.p, y.eta, np.asarray(y.nu)
        eta_dot = np.array(model.euler_rates(phi, theta, *nu))
        e, e_dot = np.subtract(y.eta, ref.eta_d), eta_dot - ref.rate
        a_des = np.asarray(ref.acceleration) - self.kd * e_dot - self.kp * e
        jdot_nu = model.euler_rate_matrix_dot_times(phi, theta, eta_dot[0], eta_dot[1], *nu)
        nu_dot = model.body_rates_from_euler_rates(phi, theta, *(a_des - np.asarray(jdot_nu)))
        comp = model.torque_compensation(*nu, y.Omega, p.I_x, p.I_y, p.I_z, p.I_R, p.k_r)
        return np.array([p.I_x, p.I_y, p.I_z]) * nu_dot + comp


def test_a_python_controller_is_tuned_through_the_api() -> None:
    import iicontrol

    outcome = iicontrol.tune(
        "ch5-nominal", ["controller.kp=10:1000:log"], variant="ii", objectives="att_err_rms", budget=8,
        horizon=0.1, overrides={"sim.duration": 0.1}, holdout_seeds=1, controller=_PD,
    )  # fmt: skip
    h = outcome.history
    assert h.loc[0, "controller.kp"] == pytest.approx(100.0)  # the factory's default is the first candidate
    assert h["att_err_rms"].nunique() == len(h)  # every candidate's gain reached the controller
    assert outcome.best_objectives["att_err_rms"] <= h.loc[0, "att_err_rms"]
    t, d = outcome.checks["training"]["tuned"], outcome.checks["training"]["default"]
    assert t["objectives"]["att_err_rms"] == pytest.approx(outcome.best_objectives["att_err_rms"])
    assert t["objectives"]["att_err_rms"] <= d["objectives"]["att_err_rms"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"params": ["inner.nope=1:2"]}, "no such key"), ({"objectives": ["nope"]}, "unknown metric"),
     ({"horizon": 5.0}, "--horizon"), ({"budget": 3}, None), ({"params": ["inner.mu=-1:2"]}, "is not allowed"),
     ({"limits": {"observer_settling_time": 0.5}}, "no observer"), ({"params": ["controller.kp=1:2"]}, "factory")],
)  # fmt: skip
def test_bad_input_is_refused_before_anything_runs(kwargs: dict, match: str | None) -> None:
    with pytest.raises(ConfigError, match=match or "--budget"):
        plan = _plan(**kwargs)
        run_tuning(plan)

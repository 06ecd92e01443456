"""The examples of docs/tutorial.md run, and do what the tutorial says they do.

* ``own_controller.py`` (the tutorial's own-controller section, under 50 lines): on the exact
  model its Euler PID imposes ``ë + k_d ė + k_p e + k_i ∫e = 0``; the simulated error equals the
  closed-form solution ``expm(A t)`` of that third-order system.
* ``linearize_hover.py``: the hover spectrum is the closed form of docs/model.md, Quadrotor plant and the LQR brings
  the nonlinear plant back to hover.
* ``gym_pd_agent.py``: a PD policy flies a whole episode of ``iicontrol/QuadrotorTrack-v0``;
  ``vector_env.py``: its vectorised PD policy tracks better than random actions on the vector environment.
"""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from iicontrol.api import make_config
from iicontrol.quadrotor.params import QuadrotorParams
from iicontrol.quadrotor.python_loop import AttitudeController, simulate_python

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def load(name: str) -> dict:
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_own_controller_example_is_under_50_lines_and_runs(capsys):
    path = EXAMPLES / "own_controller.py"
    assert len(path.read_text().splitlines()) < 50
    runpy.run_path(str(path), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in lines] == [["EulerPID", "ok:"], ["ii", "ok:"]]


def test_own_controller_imposes_its_third_order_error_dynamics():
    ns = load("own_controller.py")
    ctrl = ns["EulerPID"](kp=300.0, kd=30.0, ki=1000.0)
    assert isinstance(ctrl, AttitudeController)
    offset = np.array([0.1, -0.08, 0.015])  # small enough yaw step that no rotor force clips
    cfg = make_config(
        sim__duration=1.0, reference__kind="setpoint", inner__attitude_reference="analytic",
        inner__att_offset=offset.tolist(), inner__att_thrust=QuadrotorParams().m * 9.8,
    )  # fmt: skip
    res = simulate_python(cfg, ctrl)
    assert res.status == "ok" and res.metrics["clipped_steps"] == 0
    # state (∫e, e, ė) of ë + k_d ė + k_p e + k_i ∫e = 0 from e(0) = −offset, ė(0) = 0, ∫e(0) = 0
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1000.0, -300.0, -30.0]])
    t = res["t"]
    for axis, name in enumerate(("phi", "theta", "psi")):
        z0 = np.array([0.0, -offset[axis], 0.0])
        expected = np.array([(expm(A * tk) @ z0)[1] for tk in t[::20]])
        np.testing.assert_allclose(res[name][::20] - offset[axis], expected, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(res[f"int_e_{name}"][-1], (expm(A * t[-1]) @ z0)[0], atol=1e-9)


def test_linearize_hover_example_recovers_hover():
    ns = load("linearize_hover.py")
    spectrum, K, resp = ns["main"](duration=5.0)
    p = QuadrotorParams()
    expected = np.sort([0.0] * 6 + [-p.k_t / p.m] * 3 + [-p.k_r / p.I_x, -p.k_r / p.I_y, -p.k_r / p.I_z])
    np.testing.assert_allclose(spectrum, expected, atol=2e-5)
    assert K.shape == (4, 12)
    error = resp.outputs - np.array([0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0])[:, None]
    assert np.linalg.norm(error[:, -1]) < 0.02 * np.linalg.norm(error[:, 0])


@pytest.mark.parametrize("seed", [0, 1])
def test_gym_pd_agent_example_flies_an_episode(seed):
    ns = load("gym_pd_agent.py")
    mean_error, info = ns["main"](seed=seed, duration=10.0)
    assert info["status"] == "ok" and info["t"] == pytest.approx(10.0)
    # the PD policy has no drag or feed-forward terms: it lags the helix by about κ v/K_P ≈ 0.23 m
    assert mean_error < 0.3


def test_vector_env_example_pd_policy_beats_random_actions():
    results = load("vector_env.py")["main"](num_envs=32, steps=100)
    assert set(results) == {"random", "pd"}
    assert all(rate > 0 for rate, _ in results.values())
    assert results["pd"][1] > results["random"][1]  # the PD policy tracks better (mean reward per sample)

"""The controller registry is the one list of inner loops; the worked example of docs/extending.md runs compiled."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from iicontrol.errors import ConfigError
from iicontrol.quadrotor import layout as L
from iicontrol.quadrotor.config import CONTROLLER_NAMES, InnerSection
from iicontrol.quadrotor.controllers import euler_pid
from iicontrol.quadrotor.controllers.registry import (
    CTRL_SIZE,
    ROWS,
    Controller,
    controller_names,
    controller_row,
    gain_records,
)
from iicontrol.quadrotor.simulate import build_element, simulate

ANGLES = ("phi", "theta", "psi")


# --------------------------------------------------------------------------- one source of truth
def test_registry_rows_have_distinct_codes_names_and_fit_the_layout():
    assert sorted(int(r.code) for r in ROWS) == list(range(len(ROWS)))
    assert {r.code for r in ROWS} == set(Controller)
    assert len(set(controller_names())) == len(ROWS)
    assert max(r.n_states for r in ROWS) == CTRL_SIZE == L.CTRL_SIZE
    assert max(len(r.logs) for r in ROWS) == L.N_CTRL_LOG


def test_config_takes_controller_names_and_gains_from_the_registry():
    assert CONTROLLER_NAMES == controller_names()
    fields = InnerSection.model_fields
    for name, gain in gain_records().items():
        assert name in fields
        default = fields[name].default
        assert default == (list(gain.default) if gain.size == 3 else gain.default)
    with pytest.raises(ConfigError, match=r"unknown controller 'nope'; allowed: ii, ii-literal"):
        controller_row("nope")


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_build_element_writes_each_controllers_gains_from_its_record(make_short_config, row):
    overrides = {}
    for p in row.gains:
        if p.choices:
            overrides[f"inner.{p.name}"] = p.choices[-1]
        else:
            overrides[f"inner.{p.name}"] = [2.5, 3.5, 4.5] if p.size == 3 else 7.5
    prm, opt = build_element(make_short_config(**{"inner.controller": row.name, **overrides}))[1:]
    assert opt[L.O.controller] == row.code
    g = prm[L.P.controller :]
    offsets = row.gain_offsets()
    for p in row.gains:
        got = g[getattr(offsets, p.name) : getattr(offsets, p.name) + p.size]
        want = float(len(p.choices) - 1) if p.choices else (overrides[f"inner.{p.name}"])
        np.testing.assert_array_equal(got, np.broadcast_to(want, (p.size,)))


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_every_controller_runs_and_names_its_log_slots(make_short_config, row):
    res = simulate([make_short_config(0.5, **{"inner.controller": row.name})])[0]
    assert res.status == "ok"
    for q in row.logs:
        assert q.name in res.columns
    assert not any(name.startswith("ctrl") for name in res.columns)


# --------------------------------------------------------------------------- the worked example
def designed_error(t, e0, e_dot0, kp, kd, ki):
    """Solution e(t) of e⃛ + K_D ë + K_P ė + K_I e = 0 with s = ∫e, s(0) = 0 (docs/extending.md)."""
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki, -kp, -kd]])  # state (s, e, ė)
    z0 = np.array([0.0, e0, e_dot0])
    return np.array([(expm(a * tk) @ z0)[1] for tk in t])


def test_euler_pid_error_obeys_its_designed_dynamics(make_short_config):
    """On the exact model with an analytic η2d, each axis follows the designed third-order error dynamics."""
    kp, kd, ki = np.array([300.0, 200.0, 120.0]), np.array([30.0, 25.0, 18.0]), np.array([1000.0, 400.0, 150.0])
    amp, freq, att0 = np.array([0.1, 0.08, 0.3]), np.array([1.0, 1.5, 0.5]), np.array([0.05, -0.04, 0.2])
    cfg = make_short_config(
        3.0,
        **{
            "inner.controller": "euler-pid", "inner.kp_att": kp.tolist(), "inner.kd_att": kd.tolist(),
            "inner.ki_att": ki.tolist(), "inner.attitude_reference": "analytic",
            "inner.att_amplitude": amp.tolist(), "inner.att_frequency": freq.tolist(), "inner.att_thrust": 5.096,
            "initial.attitude": att0.tolist(), "plant.l": 1.0, "plant.c_d": 2e-5,
        },
    )  # fmt: skip
    res = simulate([cfg])[0]
    assert res.status == "ok" and res.metrics["clipped_steps"] == 0
    t = res["t"]
    for a, axis in enumerate(ANGLES):
        e = res[axis] - res[f"{axis}_ref"]
        # η2d(t) = A sin(ωt): e(0) = η2(0), ė(0) = −A ω (the vehicle starts at rest)
        want = designed_error(t, att0[a], -amp[a] * freq[a], kp[a], kd[a], ki[a])
        np.testing.assert_allclose(e, want, atol=2e-7)
        np.testing.assert_allclose(res[f"e_{axis}"], e, atol=1e-12)  # the law logs the error it sees
    assert res.columns.keys() >= {f"int_e_{a}" for a in ANGLES}


def test_euler_pid_declares_what_the_engine_needs():
    assert euler_pid.STATES and euler_pid.LOGS[: len(euler_pid.STATES)] == euler_pid.STATES
    assert [p.name for p in euler_pid.GAINS] == ["kp_att", "kd_att", "ki_att"]
    assert controller_row("euler-pid").gyroscopic

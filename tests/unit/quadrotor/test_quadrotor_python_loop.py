"""Python-controller path: wrappers of built-in laws reproduce the compiled engine; user state integrates."""

from __future__ import annotations

import numpy as np
import pytest

import iicontrol.quadrotor.python_loop as python_loop
from iicontrol import api
from iicontrol.api import make_config, simulate
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.controllers import backstepping, ii
from iicontrol.quadrotor.layout import P
from iicontrol.quadrotor.python_loop import AttitudeController, simulate_python
from iicontrol.quadrotor.references import Helix
from iicontrol.quadrotor.simulate import build_element

COMPARED = (
    "x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r", "phi_ref", "theta_ref", "psi_ref",
    "thrust", "tau_p", "tau_q", "tau_r", "f1", "f2", "f3", "f4", "omega1", "Omega", "X1_phi", "X2_theta",
)  # fmt: skip
#: Python path vs compiled engine, relative to each column's scale (measured: <= 1e-14).
AGREEMENT = 1e-12


class IIWrapper:
    """The built-in ``ii`` law in Python: ``ii.torque`` plus the gyroscopic term I_R(ν2×e3)Ω."""

    def __init__(self, cfg):
        prm = build_element(cfg)[1]
        self.gains, self.nominal = prm[P.controller :], prm[P.nominal :]
        self.i_r = cfg.plant.I_R

    def initial_state(self, x0):
        return np.zeros(0)

    def output(self, t, xc, y, ref):
        tau, _ = ii.torque(self.gains, self.nominal, y.eta, y.nu, ref.eta_d, ref.rate, ref.acceleration)
        return (tau[0] + self.i_r * y.nu[1] * y.Omega, tau[1] - self.i_r * y.nu[0] * y.Omega, tau[2])

    def derivative(self, t, xc, y, ref):
        return np.zeros(0)


class BacksteppingWrapper(IIWrapper):
    """Command-filtered backstepping (5.32) with its states ν2d, ε held by the Python loop."""

    state_names = ("nu2d_p", "nu2d_q", "nu2d_r", "eps_phi", "eps_theta", "eps_psi")

    def initial_state(self, x0):
        return np.zeros(6)

    def _law(self, xc, y, ref):
        return backstepping.torque(
            self.gains, self.nominal, y.eta, y.nu, ref.eta_d, ref.rate, tuple(xc[:3]), tuple(xc[3:])
        )

    def output(self, t, xc, y, ref):
        tau = self._law(xc, y, ref)[0]
        return (tau[0] + self.i_r * y.nu[1] * y.Omega, tau[1] - self.i_r * y.nu[0] * y.Omega, tau[2])

    def derivative(self, t, xc, y, ref):
        _, nu_d_dot, eps_dot = self._law(xc, y, ref)
        return np.concatenate([nu_d_dot, eps_dot])


def assert_agrees(python, compiled, names):
    for name in names:
        scale = max(1.0, np.abs(compiled[name]).max())
        np.testing.assert_allclose(python[name], compiled[name], atol=AGREEMENT * scale, rtol=0, err_msg=name)


SETPOINT = {"reference.kind": "setpoint", "reference.position": [0.5, -0.3, 1.0]}
CASES = {
    "nominal": ("ii", {}),
    "noisy": (
        "ii",
        {
            "sensor.position_sigma": 0.01,
            "sensor.attitude_sigma": 0.002,
            "sensor.body_rate_sigma": 0.01,
            "observer.kind": "ii",
            "disturbance.kind": "uniform",
            "sim.seed": 4,
            "uncertainty.k_r.amplitude": 0.5,
            "uncertainty.k_r.frequency": 2.0,
        },
    ),
    "gauss-uncertainty-heun": (
        "ii",
        {
            "uncertainty.I_x.kind": "gauss", "uncertainty.I_x.amplitude": 0.2, "uncertainty.m.kind": "offset",
            "uncertainty.m.amplitude": 0.05, "disturbance.kind": "constant", "disturbance.offset": [0.2, 0.0, -0.1],
            "sim.integrator": "heun", "plant.omega_sign": "physical",
        },
    ),
    "sampled-quaternion": ("ii", {"sim.control": "sampled", "plant.attitude": "quaternion"}),
    "setpoint-luenberger": ("ii", {**SETPOINT, "observer.kind": "luenberger", "sensor.position_sigma": 0.005}),
    "setpoint-analytic-attitude": (
        "ii",
        {
            **SETPOINT, "inner.attitude_reference": "analytic", "inner.att_offset": [0.05, -0.04, 0.1],
            "inner.att_amplitude": [0.1, 0.05, 0.0], "inner.att_frequency": [3.0, 2.0, 0.0],
        },
    ),
    "backstepping-luenberger": (
        "backstepping",
        {"observer.kind": "luenberger", "sensor.position_sigma": 0.01, "initial.position": [1.2, 0, 0]},
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_python_wrapper_reproduces_the_compiled_engine(case):
    controller, overrides = CASES[case]
    dotted = {k.replace(".", "__"): v for k, v in overrides.items()}
    cfg = make_config("ch5-nominal", controller, sim__duration=1.0, **dotted)
    compiled = simulate(cfg)
    wrapper = BacksteppingWrapper(cfg) if controller == "backstepping" else IIWrapper(cfg)
    assert isinstance(wrapper, AttitudeController)
    python = simulate_python(cfg, wrapper)
    assert python.status == compiled.status == "ok"
    assert len(python["t"]) == len(compiled["t"]) == 1001
    shown = [name for name in compiled.columns if name in python.columns]
    assert set(COMPARED) <= set(shown)
    assert cfg.observer.kind == "none" or {"x_hat", "vx_hat", "x_meas"} <= set(shown)
    assert_agrees(python, compiled, shown)
    if controller == "backstepping":
        for name in BacksteppingWrapper.state_names:
            np.testing.assert_allclose(python[name], compiled[name], atol=AGREEMENT, rtol=0, err_msg=name)
    for key in ("pos_err_rms", "att_err_rms", "effort_tau", "clipped_steps"):
        assert python.metrics[key] == pytest.approx(compiled.metrics[key], rel=AGREEMENT, abs=1e-15)
    assert python.extras["python_controller"].endswith("Wrapper")


def test_python_path_follows_a_user_trajectory_like_the_engine():
    cfg = make_config(sim__duration=1.0, initial__position=[0.0, 0.0, 0.0])
    line = Helix(radius=0.5, omega=1.0, climb_rate=-0.2, yaw=0.3)
    compiled = api.simulate(cfg, trajectory=line)
    python = simulate_python(cfg, IIWrapper(cfg), trajectory=line)
    assert_agrees(python, compiled, COMPARED + ("x_ref", "vx_ref", "z_ref"))
    np.testing.assert_allclose(python["psi_ref"], 0.3, atol=1e-15)


class DecayingState(IIWrapper):
    """The ii law plus a free controller state with ẋc = −2 xc: checks that xc is integrated with the loop."""

    def initial_state(self, x0):
        return np.array([1.0, float(x0[0])])  # x0 is the plant state: x0[0] = x(0)

    def derivative(self, t, xc, y, ref):
        return np.array([-2.0 * xc[0], 1.0])


def test_controller_state_is_integrated_jointly():
    cfg = make_config(sim__duration=2.0)
    res = simulate_python(cfg, DecayingState(cfg))
    t = res["t"]
    np.testing.assert_allclose(res["xc0"], np.exp(-2 * t), atol=1e-12)
    np.testing.assert_allclose(res["xc1"], 1.0 + t, atol=1e-12)


def _docstring_example() -> str:
    doc = python_loop.__doc__
    block = doc.split("triple pole at −10 rad/s)::", 1)[1]
    lines = [ln[4:] if ln.startswith("    ") else ln for ln in block.splitlines()]
    return "\n".join(lines).strip().replace("sim__duration=5.0", "sim__duration=1.5").replace("print(", "(")


def test_docstring_example_runs_and_tracks():
    code = _docstring_example()
    assert len(code.splitlines()) < 50
    namespace: dict = {}
    exec(compile(code, "python_loop-example", "exec"), namespace)  # the documented example, verbatim
    result = namespace["result"]
    assert result.status == "ok"
    final_error = [result[a][-1] - result[f"{a}_ref"][-1] for a in ("phi", "theta", "psi")]
    assert np.abs(final_error).max() < 5e-3  # the start's 0.19 rad attitude error is gone after 1.5 s
    assert {"int_phi", "int_theta", "int_psi"} <= set(result.columns)


class NoDerivative:
    def initial_state(self, x0):
        return np.zeros(0)

    def output(self, t, xc, y, ref):
        return (0.0, 0.0, 0.0)


class WrongTorque(IIWrapper):
    def output(self, t, xc, y, ref):
        return (0.0, 0.0)


class WrongStateSize(IIWrapper):
    def derivative(self, t, xc, y, ref):
        return np.zeros(2)


@pytest.mark.parametrize(
    ("controller", "message"),
    [
        (NoDerivative(), r"controller: NoDerivative lacks derivative"),
        ("WrongTorque", r"controller\.output: must return 3 finite torques"),
        ("WrongStateSize", r"controller\.derivative: must return shape \(0,\)"),
    ],
)
def test_bad_controllers_raise_config_errors(controller, message):
    cfg = make_config(sim__duration=0.1)
    if isinstance(controller, str):
        controller = {"WrongTorque": WrongTorque, "WrongStateSize": WrongStateSize}[controller](cfg)
    with pytest.raises(ConfigError, match=message):
        simulate_python(cfg, controller)


def test_python_loop_reports_divergence_like_the_engine():
    cfg = make_config(
        sim__duration=1.0, reference__kind="setpoint", reference__position=[1.0, 0.0, -50.0], outer__kp=100.0
    )
    res = simulate_python(cfg, IIWrapper(cfg))
    assert res.status == "diverged"
    assert "U'3 <= 0" in res.metrics["diverged_reason"]
    assert res.metrics["diverged_at"] == 0.0
    assert np.isfinite(res.to_dataframe().to_numpy()).all()

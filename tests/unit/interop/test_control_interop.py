"""python-control interop: the plant and the compiled closed loop as NonlinearIOSystems.

Checks: hover is an equilibrium; ``control.linearize`` at hover gives the closed-form spectrum of
the plant (six integrators, ``−k_t/m`` three times, ``−k_r/I_x``, ``−k_r/I_y``, ``−k_r/I_z``) and the
closed-form input matrix; the rotor-force input is the thrust/torque input times the mixer (4.15)
(chain rule); the plant of ``plant_system`` equals the plant block of the compiled closed loop;
``control.input_output_response`` of ``closed_loop_system`` agrees with the fixed-step engine.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

control = pytest.importorskip("control")

from iicontrol.api import make_config, simulate  # noqa: E402
from iicontrol.errors import ConfigError  # noqa: E402
from iicontrol.interop.control import (  # noqa: E402
    PLANT_STATES,
    closed_loop_system,
    compile_closed_loop,
    hover_equilibrium,
    joint_state_names,
    plant_system,
)
from iicontrol.quadrotor import layout as L  # noqa: E402
from iicontrol.quadrotor import model  # noqa: E402
from iicontrol.quadrotor.params import QuadrotorParams  # noqa: E402

P0 = QuadrotorParams()
P1 = QuadrotorParams(m=0.7, k_t=1.4, k_r=0.2, I_x=0.008, I_y=0.011, I_z=0.02)
# control.linearize differences with eps = 1e-6: the cosines of (4.10) leave O(g·eps) = 1e-5 entries
FD_TOL = 2e-5


def expected_spectrum(p: QuadrotorParams) -> np.ndarray:
    kappa = p.k_t / p.m
    return np.sort(np.array([0.0] * 6 + [-kappa] * 3 + [-p.k_r / p.I_x, -p.k_r / p.I_y, -p.k_r / p.I_z]))


@pytest.mark.parametrize("inputs", ["thrust", "rotor_forces"])
@pytest.mark.parametrize("yaw", [0.0, 1.1])
def test_hover_is_an_equilibrium(inputs, yaw):
    sys = plant_system(inputs=inputs)
    x, u = hover_equilibrium(inputs=inputs, position=(0.4, -2.0, 3.0), yaw=yaw)
    np.testing.assert_allclose(sys.dynamics(0.0, x, u), 0.0, atol=1e-13)
    total_thrust = u[0] if inputs == "thrust" else sum(u)
    assert total_thrust == pytest.approx(P0.m * P0.g, rel=1e-14)


@pytest.mark.parametrize("params", [P0, P1], ids=["table4.1", "modified"])
def test_linearisation_at_hover_has_the_drag_poles_and_integrators(params):
    sys = plant_system(params)
    x, u = hover_equilibrium(params)
    lin = control.linearize(sys, x, u)
    eig = np.sort(np.linalg.eigvals(lin.A).real)
    np.testing.assert_allclose(eig, expected_spectrum(params), atol=FD_TOL)
    assert np.max(np.abs(np.linalg.eigvals(lin.A).imag)) < FD_TOL
    A, B = lin.A, lin.B
    # kinematics: position integrates velocity; Euler angles integrate body rates (J2(0) = I)
    np.testing.assert_allclose(A[0:3, 3:6], np.eye(3), atol=FD_TOL)
    np.testing.assert_allclose(A[6:9, 9:12], np.eye(3), atol=FD_TOL)
    # small-angle thrust tilt at ψ = 0: ẍ = g θ, ÿ = −g φ
    assert A[3, 7] == pytest.approx(params.g, abs=FD_TOL)
    assert A[4, 6] == pytest.approx(-params.g, abs=FD_TOL)
    # inputs: v̇z = u_T/m, ν̇2 = I_M⁻¹ τ
    expected_B = np.zeros((12, 4))
    expected_B[5, 0] = 1.0 / params.m
    expected_B[9, 1], expected_B[10, 2], expected_B[11, 3] = 1 / params.I_x, 1 / params.I_y, 1 / params.I_z
    np.testing.assert_allclose(B, expected_B, atol=FD_TOL, rtol=1e-6)


def test_linearise_passes_python_control_params():
    sys = plant_system()  # default parameters, changed for one call through python-control's params
    x, u = hover_equilibrium(P1)
    lin = control.linearize(sys, x, u, params=P1._asdict())
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(lin.A).real), expected_spectrum(P1), atol=FD_TOL)


def test_rotor_force_input_is_the_thrust_input_times_the_mixer():
    lin_u = control.linearize(plant_system(), *hover_equilibrium(), copy_names=True)
    lin_f = control.linearize(
        plant_system(inputs="rotor_forces"), *hover_equilibrium(inputs="rotor_forces"), copy_names=True
    )
    # columns of (4.15): (τ_p, τ_q, τ_r, u_T) per unit rotor force, reordered to (u_T, τ_p, τ_q, τ_r)
    mix = np.array([model.mixer(*np.eye(4)[i], P0.l, P0.d_y) for i in range(4)]).T
    mix = mix[[3, 0, 1, 2], :]
    np.testing.assert_allclose(lin_f.B, lin_u.B @ mix, atol=FD_TOL, rtol=1e-6)
    np.testing.assert_allclose(lin_f.A, lin_u.A, atol=FD_TOL)
    assert list(lin_f.input_labels) == ["f1", "f2", "f3", "f4"]
    assert list(lin_u.state_labels) == list(PLANT_STATES)


def test_plant_system_equals_the_plant_block_of_the_compiled_closed_loop():
    """Two compositions of the plant: numpy ``plant_derivative`` and the compiled ``closed_loop_rhs``."""
    from iicontrol.quadrotor.closed_loop import closed_loop_rhs, make_work

    cfg = make_config(sim__duration=1.0)
    loop = compile_closed_loop(cfg)
    sys = plant_system(cfg.plant.params())
    rng = np.random.default_rng(7)
    euler = [L.POS, L.POS + 1, L.POS + 2, L.VEL, L.VEL + 1, L.VEL + 2, L.ATT, L.ATT + 1, L.ATT + 2]
    euler += [L.RATE, L.RATE + 1, L.RATE + 2]
    checked = 0
    for _ in range(20):
        x = loop.x0.copy()
        x[euler] += rng.normal(0.0, [0.05] * 6 + [0.03] * 3 + [0.05] * 3)
        dx, log = np.zeros(L.STATE_SIZE), np.zeros(L.LOG_SIZE)
        closed_loop_rhs(0.3, 0.3, x, loop.inputs, make_work(), dx, log, True)
        if log[L.C.clipped]:
            continue
        u = log[[L.C.thrust, L.C.tau_p, L.C.tau_q, L.C.tau_r]]
        np.testing.assert_allclose(sys.dynamics(0.3, x[euler], u), dx[euler], rtol=1e-12, atol=1e-12)
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize(
    ("controller", "observer", "duration"),
    [("ii", "none", 2.0), ("backstepping", "luenberger", 1.0)],
)
def test_input_output_response_agrees_with_the_engine(controller, observer, duration):
    """Adaptive RK45 (rtol 1e-9) and the engine's RK4 at dt = 1 ms integrate the same vector field.

    On the fastest closed-loop modes (|λ| ≤ 2Λ = 30 s⁻¹, λ·dt = 0.03) RK4's relative error
    constant is (λ·dt)⁴/120 ≈ 7e-9, and the solver adds about rtol; the two agree to ~1e-9
    (measured). A 1e-7 tolerance leaves that margin yet catches any modelling difference (a
    one-sample lag of Ω alone gives 6.7e-5).
    """
    cfg = make_config(sim__duration=duration, inner__controller=controller, observer__kind=observer)
    ref = simulate(cfg)
    sys = closed_loop_system(cfg)
    assert sys.ninputs == 0 and sys.nstates == L.STATE_SIZE
    stride = 10
    times = ref["t"][::stride]
    resp = control.input_output_response(
        sys, times, 0.0, sys.x0, solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12}
    )
    for i, name in enumerate(sys.output_labels):
        np.testing.assert_allclose(resp.outputs[i], ref[name][::stride], atol=1e-7, rtol=0, err_msg=name)
    # the response really moved: the helix pulls the vehicle through a quarter of a metre
    assert np.ptp(resp.outputs[sys.output_labels.index("y")]) > 0.1 * duration


def test_closed_loop_initial_state_follows_spec_6_11():
    cfg = make_config(observer__kind="ii", initial__attitude=[0.1, -0.05, 0.2])
    sys = closed_loop_system(cfg, outputs=("phi_ref", "theta_ref", "psi_ref"))
    names = joint_state_names()
    x0 = dict(zip(names, sys.x0, strict=True))
    eta_d0 = sys.output(0.0, sys.x0, [])
    np.testing.assert_allclose(
        [x0["X1_phi"], x0["X1_theta"], x0["X1_psi"]], eta_d0, atol=1e-15
    )  # X1(0) = η2d(0)
    assert [x0["X2_phi"], x0["X2_theta"], x0["X2_psi"]] == [0.0, 0.0, 0.0]
    lam = cfg.observer.lambda_
    np.testing.assert_allclose([x0["obs0"], x0["obs1"], x0["obs2"]], -np.asarray(lam) * cfg.initial.position)
    assert x0["phi"] == 0.1 and math.isclose(x0["psi"], 0.2)


def test_bad_arguments_raise_config_errors():
    with pytest.raises(ConfigError, match="inputs: unknown value 'rpm'"):
        plant_system(inputs="rpm")
    with pytest.raises(ConfigError, match="omega_sign"):
        plant_system(omega_sign="left")
    with pytest.raises(ConfigError, match="params: unknown plant parameter"):
        plant_system({"mass": 1.0})
    with pytest.raises(ConfigError, match=r"plant\.m: must be > 0"):
        plant_system({"m": -1.0})
    with pytest.raises(ConfigError, match="outputs: unknown column"):
        closed_loop_system(make_config(), outputs=("x", "altitude"))
    with pytest.raises(ConfigError, match="sim.control: closed_loop_system needs 'continuous'"):
        closed_loop_system(make_config(sim__control="sampled"))


def test_interop_imports_without_gymnasium_and_imports_python_control_lazily():
    """``import iicontrol.interop[.control]`` pulls in neither library; gym_env says what is missing."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['gymnasium'] = None\n"  # as if Gymnasium were not installed
        "import iicontrol, iicontrol.interop, iicontrol.interop.control, iicontrol.api\n"
        "assert 'control' not in sys.modules, 'python-control imported eagerly'\n"
        "try:\n"
        "    import iicontrol.interop.gym_env\n"
        "except ImportError as exc:\n"
        "    print(exc)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert "needs Gymnasium: pip install 'iicontrol[gym]'" in out.stdout

"""The compiled closed-loop engine: batches, seeds, exit status, clipping, timing modes, convergence order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iicontrol.api import make_config, simulate
from iicontrol.quadrotor import layout as L
from iicontrol.quadrotor.simulate import run_kernel

STATE_COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")


def batch_elements(make):
    """Elements differing in controller, parameters, initial conditions, seeds, noise and disturbance."""
    return [
        make(2.0, **{"sensor.position_sigma": 0.01, "observer.kind": "ii", "sim.seed": 3}),
        make(2.0, **{"inner.controller": "backstepping", "disturbance.kind": "uniform", "plant.m": 0.6}),
        make(
            2.0, **{"inner.controller": "ii-literal", "initial.attitude": [0.1, -0.05, 0.0], "sim.seed": 11}
        ),
        make(
            2.0,
            **{"observer.kind": "luenberger", "sensor.position_sigma": 0.02, "disturbance.kind": "uniform"},
            **{"sim.seed": 5, "initial.position": [1.2, 0.1, -0.1], "uncertainty.k_r.amplitude": 0.5},
            **{"uncertainty.k_r.frequency": 2.0},
        ),
    ]


# --------------------------------------------------------------------------- batch = loop, seeds
def test_batch_equals_loop_of_single_runs(make_short_config):
    configs = batch_elements(make_short_config)
    batch = run_kernel(configs)
    for b, cfg in enumerate(configs):
        single = run_kernel([cfg])
        np.testing.assert_array_equal(batch.timeseries[b], single.timeseries[0])
        np.testing.assert_array_equal(batch.metrics[b], single.metrics[0])
    reverse = run_kernel(configs[::-1])
    np.testing.assert_array_equal(reverse.timeseries[::-1], batch.timeseries)
    np.testing.assert_array_equal(reverse.metrics[::-1], batch.metrics)
    # the elements really differ
    assert len({float(ts[-1, L.C.x]) for ts in batch.timeseries}) == len(configs)


def test_same_seed_same_numbers_other_seed_other_numbers(make_short_config):
    noisy = {"sensor.position_sigma": 0.01, "observer.kind": "ii", "disturbance.kind": "uniform"}
    runs = run_kernel([make_short_config(2.0, **noisy, **{"sim.seed": s}) for s in (7, 7, 8)])
    np.testing.assert_array_equal(runs.timeseries[0], runs.timeseries[1])
    np.testing.assert_array_equal(runs.metrics[0], runs.metrics[1])
    assert not np.array_equal(runs.timeseries[0], runs.timeseries[2])
    # the plant state, not only the measurement, depends on the seed
    assert np.abs(runs.timeseries[0][:, L.C.x] - runs.timeseries[2][:, L.C.x]).max() > 1e-6


def test_sensor_noise_is_held_gaussian_with_the_configured_sigma(make_short_config):
    cfg = make_short_config(
        4.0, **{"sensor.position_sigma": 0.01, "sensor.rate": 100.0, "observer.kind": "ii"}
    )
    res = simulate(cfg)
    noise = np.column_stack([res[f"{a}_meas"] - res[a] for a in "xyz"])
    held = noise[:-1].reshape(-1, 10, 3)  # 100 Hz samples held over ten 1 ms steps
    np.testing.assert_allclose(held, np.broadcast_to(held[:, :1], held.shape), atol=1e-12)
    samples = held[:, 0].ravel()
    assert abs(samples.mean()) < 3 * 0.01 / math.sqrt(samples.size)
    assert samples.std() == pytest.approx(0.01, rel=0.1)


def test_uniform_disturbance_is_bounded_and_held(make_short_config):
    cfg = make_short_config(4.0, **{"disturbance.kind": "uniform", "disturbance.bound": [0.5, 0.2, 0.1]})
    res = simulate(cfg)
    d = np.column_stack([res[f"d_{a}"] for a in "pqr"])
    bound = np.array([0.5, 0.2, 0.1])
    assert np.all(np.abs(d) <= bound)
    held = d[:-1].reshape(-1, 10, 3)  # hold 10 ms at dt = 1 ms
    np.testing.assert_array_equal(held, np.broadcast_to(held[:, :1], held.shape))
    # uniform on [−b, b]: variance b²/3
    np.testing.assert_allclose(held[:, 0].std(axis=0), bound / math.sqrt(3), rtol=0.2)


# --------------------------------------------------------------------------- exit status
class OverflowingLine:
    """A finite reference that jumps to 1e308 m at t = 1 s: the PD law overflows (a non-finite state)."""

    def position(self, t):
        return (1e308 if t >= 1.0 else 1.0, 0.0, 0.0)

    def velocity(self, t):
        return (0.0, 0.0, 0.0)

    def acceleration(self, t):
        return (0.0, 0.0, 0.0)

    def yaw(self, t):
        return 0.0


def _assert_diverged_without_nan(res, reason_part: str, duration: float):
    assert res.status == "diverged"
    assert reason_part in res.metrics["diverged_reason"]
    t_div = res.metrics["diverged_at"]
    assert 0.0 <= t_div < duration
    frame = res.to_dataframe()
    assert len(frame) >= 1
    assert np.isfinite(frame.to_numpy()).all()
    assert frame["t"].iloc[-1] <= t_div + 1e-12
    assert res.metrics["t_end"] == pytest.approx(t_div)


def test_diverging_elements_stop_while_the_others_finish(make_short_config):
    configs = [
        make_short_config(3.0),
        # command filter T·dt = 2.79 > 2.785, outside RK4's stability interval: grows until f_i > 100 N
        make_short_config(3.0, **{"inner.controller": "backstepping", "inner.T": 2790.0}),
        make_short_config(3.0, **{"inner.controller": "backstepping"}),
        # a stiff vertical loop overshooting from an upward start: the commanded U'3 turns negative mid-run
        make_short_config(
            3.0,
            **{
                "reference.kind": "setpoint",
                "reference.position": [1.0, 0.0, 0.0],
                "initial.velocity": [0, 0, 1.0],
            },
            **{"outer.kp": [4.0, 4.0, 400.0]},
        ),
    ]
    res = simulate(configs, ["ok", "unstable-gain", "ok2", "u3"])
    for r in (res[0], res[2]):
        assert r.status == "ok"
        assert r.metrics["diverged_at"] is None and r.metrics["diverged_reason"] is None
        assert len(r["t"]) == 3001
    _assert_diverged_without_nan(res[1], "rotor force exceeds limit", 3.0)
    _assert_diverged_without_nan(res[3], "U'3 <= 0", 3.0)
    assert res[3].metrics["diverged_at"] > 0.0
    # divergence is a state exceeding the rule, recorded at the step where it first holds
    forces = np.column_stack([res[1][f"f{i}"] for i in range(1, 5)])
    assert forces[-1].max() > 100.0 and forces[:-1].max() <= 100.0


def test_overflow_ends_with_non_finite_status_and_no_nan_rows(make_short_config):
    res = simulate(make_short_config(2.0), trajectory=OverflowingLine())
    _assert_diverged_without_nan(res, "non-finite state", 2.0)
    assert res.metrics["diverged_at"] == pytest.approx(1.0, abs=1.5e-3)


def test_negative_vertical_command_is_a_divergence_not_nan(make_short_config):
    """U'3 <= 0 (set-point far below, huge K_P): (5.41) has no direction; status diverged at t = 0."""
    cfg = make_short_config(
        2.0, **{"reference.kind": "setpoint", "reference.position": [1.0, 0.0, -50.0], "outer.kp": 100.0}
    )
    res = simulate(cfg)
    _assert_diverged_without_nan(res, "U'3 <= 0", 2.0)
    assert res.metrics["diverged_at"] == 0.0


def test_clipped_rotor_forces_are_counted_and_applied_as_zero():
    """ch5-offset starts 0.2 rad off: commanded forces go below 0, are clipped, and each such step counted."""
    cfg = make_config("ch5-offset", "ii", sim__duration=2.0)
    res = simulate(cfg)
    assert res.status == "ok"
    forces = np.column_stack([res[f"f{i}"] for i in range(1, 5)])  # commanded forces
    clipped_rows = (forces < 0).any(axis=1)
    assert clipped_rows.sum() > 0
    assert res.metrics["clipped_steps"] == clipped_rows.sum() == res["clipped"].sum()
    assert res.metrics["rotor_force_min"] == pytest.approx(forces.min()) and forces.min() < 0
    applied = np.maximum(forces, 0.0)
    l_arm, d_y = 0.205, 7.5e-7 / 3.13e-5
    np.testing.assert_allclose(res["thrust"], applied.sum(axis=1), rtol=1e-12)
    np.testing.assert_allclose(res["tau_p"], l_arm * (applied[:, 1] - applied[:, 3]), atol=1e-13)
    np.testing.assert_allclose(res["tau_q"], l_arm * (applied[:, 0] - applied[:, 2]), atol=1e-13)
    np.testing.assert_allclose(
        res["tau_r"], d_y * (applied[:, 0] - applied[:, 1] + applied[:, 2] - applied[:, 3]), atol=1e-13
    )
    for i in range(4):
        np.testing.assert_allclose(res[f"omega{i + 1}"], np.sqrt(applied[:, i] / 3.13e-5), rtol=1e-12)


# --------------------------------------------------------------------------- timing modes and convergence
def _final_state(res) -> np.ndarray:
    return np.array([res[c][-1] for c in STATE_COLUMNS])


def test_sampled_control_differs_from_continuous_by_order_dt():
    gaps, sampled_finals, continuous_finals = [], [], []
    for dt in (2e-3, 1e-3, 5e-4):
        runs = [simulate(make_config("ch5-nominal", "ii", sim__duration=2.0, sim__dt=dt, sim__control=c))
                for c in ("continuous", "sampled")]  # fmt: skip
        continuous_finals.append(_final_state(runs[0]))
        sampled_finals.append(_final_state(runs[1]))
        gaps.append(np.abs(continuous_finals[-1] - sampled_finals[-1]).max())
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    np.testing.assert_allclose(ratios, 2.0, rtol=0.15)  # first order in dt
    # both converge: successive differences shrink (sampled like dt, continuous like dt⁴)
    ds = [np.abs(sampled_finals[i] - sampled_finals[i + 1]).max() for i in range(2)]
    dc = [np.abs(continuous_finals[i] - continuous_finals[i + 1]).max() for i in range(2)]
    assert ds[0] / ds[1] == pytest.approx(2.0, rel=0.2)
    assert dc[0] / dc[1] == pytest.approx(16.0, rel=0.2)
    assert dc[1] < 1e-9 < gaps[-1]


@pytest.mark.parametrize("controller", ["ii", "backstepping"])
def test_rk4_closed_loop_converges_with_order_four(controller):
    """Continuous control: the joint state (plant, TD, controller) converges at RK4's order."""
    reference = _final_state(
        simulate(make_config("ch5-nominal", controller, sim__duration=2.0, sim__dt=2.5e-4, sim__save_every=8))
    )
    errors = [
        np.abs(_final_state(simulate(make_config("ch5-nominal", controller, sim__duration=2.0, sim__dt=dt)))
               - reference).max()
        for dt in (4e-3, 2e-3, 1e-3)
    ]  # fmt: skip
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 4.0, atol=0.3)


@pytest.mark.parametrize(("integrator", "order", "dts"), [
    ("euler", 1, (1e-2, 5e-3, 2.5e-3)), ("heun", 2, (2e-2, 1e-2, 5e-3)), ("rk4", 4, (0.04, 0.02, 0.01)),
])  # fmt: skip
def test_engine_integrators_have_their_order_on_the_linear_position_loop(integrator, order, dts):
    """Ideal inner loop: the position error solves ë + 4ė + 4e = 0 exactly (F4); each scheme's order shows."""
    position, velocity = np.array([1.5, -0.3, 0.4]), np.array([0.2, 0.0, -0.3])
    t_end = 2.0
    errors = []
    for dt in dts:
        cfg = make_config(
            sim__duration=t_end, sim__dt=dt, sim__integrator=integrator, inner__controller="ideal",
            initial__position=position.tolist(), initial__velocity=velocity.tolist(),
        )  # fmt: skip
        res = simulate(cfg)
        e0 = position - np.array([1.0, 0.0, 0.0])
        ed0 = velocity - np.array([0.0, 0.5, 0.1])
        exact = (e0 + (ed0 + 2 * e0) * t_end) * math.exp(-2 * t_end)
        got = np.array([res[a][-1] - res[f"{a}_ref"][-1] for a in "xyz"])
        errors.append(np.abs(got - exact).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, order, atol=0.15)

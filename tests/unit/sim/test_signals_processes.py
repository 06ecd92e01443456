"""Uncertainty and disturbance signals: bounded, seeded, independent of batching.

See docs/model.md, Uncertainty and disturbances, and Random streams.
"""

from __future__ import annotations

import numpy as np
import pytest

from iicontrol.errors import ConfigError
from iicontrol.quadrotor.config import validate_quadrotor
from iicontrol.quadrotor.simulate import simulate
from iicontrol.sim.signals import gauss_process, uncertain_parameter, uniform_disturbance

T = np.linspace(0.0, 60.0, 6001)


@pytest.mark.parametrize(
    ("amplitude", "interval", "tau"), [(0.2, 1.0, 0.2), (1.5, 0.1, 0.0), (0.05, 2.0, 1.0)]
)
def test_gauss_process_is_bounded_and_seeded(amplitude: float, interval: float, tau: float) -> None:
    a = gauss_process(T, 7, "uncertainty.k_r", amplitude, interval, tau)
    assert np.abs(a).max() <= 3.0 * amplitude  # clipped samples, convex low-pass combinations
    assert a[0] == 0.0  # the filter starts at 0
    np.testing.assert_array_equal(a, gauss_process(T, 7, "uncertainty.k_r", amplitude, interval, tau))
    assert not np.array_equal(a, gauss_process(T, 8, "uncertainty.k_r", amplitude, interval, tau))
    assert not np.array_equal(a, gauss_process(T, 7, "uncertainty.I_R", amplitude, interval, tau))
    if tau == 0.0:  # held samples: piecewise constant inside each interval
        phase = T / interval - np.floor(T / interval)
        inside = (phase > 1e-6) & (phase < 1 - 1e-6)
        k = np.floor(T / interval).astype(int)
        for j in range(0, 5):
            assert np.unique(a[(k == j) & inside]).size == 1


def test_gauss_process_does_not_depend_on_the_evaluation_grid() -> None:
    full = gauss_process(T, 3, "uncertainty.k_r", 0.2, 1.0, 0.2)
    sub = gauss_process(T[::7], 3, "uncertainty.k_r", 0.2, 1.0, 0.2)
    np.testing.assert_array_equal(full[::7], sub)


def test_uniform_disturbance_bounded_uniform_and_held() -> None:
    t = np.arange(0.0, 200.0, 0.01)  # one sample per hold interval
    d = uniform_disturbance(t, 0, [0.5, 0.2, 0.1], 0.01)
    bound = np.array([0.5, 0.2, 0.1])
    assert np.all(np.abs(d) <= bound)
    # uniform on [-b, b]: mean 0 (std b/sqrt(3 n)), variance b²/3
    n = len(t)
    assert np.all(np.abs(d.mean(axis=0)) < 5 * bound / np.sqrt(3 * n))
    np.testing.assert_allclose(d.var(axis=0), bound**2 / 3, rtol=0.03)
    fine = uniform_disturbance(np.arange(0.0, 0.1, 0.001), 0, 0.5, 0.01)
    for j in range(10):
        assert np.unique(fine[j * 10 : (j + 1) * 10, 0]).size == 1
    assert not np.array_equal(d, uniform_disturbance(t, 1, [0.5, 0.2, 0.1], 0.01))


def test_uncertain_parameter_forms() -> None:
    t = np.linspace(0.0, 5.0, 11)
    np.testing.assert_allclose(
        uncertain_parameter(t, 0.105, kind="sine", amplitude=0.5, frequency=2.0),
        0.105 * (1 + 0.5 * np.sin(2 * t)),
    )
    np.testing.assert_allclose(
        uncertain_parameter(t, 0.105, kind="offset", amplitude=-0.01, relative=False), 0.095
    )
    np.testing.assert_array_equal(uncertain_parameter(t, 0.105, kind="none"), 0.105)
    with pytest.raises(ConfigError, match=r"kind: unknown uncertainty kind 'ramp'"):
        uncertain_parameter(t, 1.0, kind="ramp")


def _config(seed: int, **extra) -> dict:
    data = {
        "sim": {"duration": 1.0, "seed": seed},
        "uncertainty": {
            "k_r": {"kind": "gauss", "amplitude": 0.3, "interval": 0.1, "tau": 0.05},
            "I_R": {"kind": "sine", "amplitude": 0.5, "frequency": 3.0},
        },
        "disturbance": {"kind": "uniform", "bound": 0.5, "hold": 0.01},
    }
    data.update(extra)
    return data


def test_plant_sees_the_documented_signals() -> None:
    (res,) = simulate([validate_quadrotor(_config(5))])
    t = res["t"]
    np.testing.assert_allclose(
        res["k_r_true"],
        uncertain_parameter(
            t, 0.105, kind="gauss", amplitude=0.3, interval=0.1, tau=0.05, seed=5, name="k_r"
        ),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        res["I_R_true"],
        uncertain_parameter(t, 3.36e-5, kind="sine", amplitude=0.5, frequency=3.0),
        rtol=1e-12,
    )
    d = uniform_disturbance(t, 5, 0.5, 0.01)
    np.testing.assert_array_equal(np.stack([res["d_p"], res["d_q"], res["d_r"]], axis=1), d)


def test_element_does_not_depend_on_its_batch() -> None:
    alone = simulate([validate_quadrotor(_config(5))])[0]
    others = [validate_quadrotor(_config(s, inner={"controller": "backstepping"})) for s in (1, 2)]
    batch = simulate([others[0], validate_quadrotor(_config(5)), others[1]])
    for name in ("x", "y", "z", "phi", "tau_p", "k_r_true", "d_q"):
        np.testing.assert_array_equal(alone[name], batch[1][name])
    assert alone.metrics == batch[1].metrics
    assert not np.array_equal(batch[0]["d_p"], batch[2]["d_p"])  # different seeds, different disturbances

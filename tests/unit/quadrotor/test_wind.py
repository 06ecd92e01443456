"""Wind through the drag of (4.10) (docs/model.md, Wind).

Dryden turbulence against MIL-F-8785C: the low-altitude scale lengths and intensities, the forming
filters' transfer functions (an independent ZOH simulation of H_u, H_v, H_w with scipy reproduces the
signal), the variance σ² and the correlations exp(−Vτ/L) (u) and exp(−Vτ/L)(1 − Vτ/(2L)) (v, w).
Constant and sinusoidal wind against the closed forms of the outer loop's error dynamics. Seeding,
the Python-controller path, the Gymnasium environment and configuration errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from iicontrol.api import make_config, simulate
from iicontrol.errors import ConfigError
from iicontrol.quadrotor.config import WindSection
from iicontrol.quadrotor.model import plant_derivative
from iicontrol.quadrotor.params import QuadrotorParams
from iicontrol.quadrotor.wind import dryden_scales, wind_series
from iicontrol.sim.signals import KEY_WIND, standard_normal

FT = 0.3048
SETPOINT = {"reference__kind": "setpoint", "reference__position": [1.0, 0.0, 0.0]}
KP = 4.0  # the outer loop's default K_P = K_D (docs/model.md, Pinned defaults)


def mil_low_altitude(h_m: float, w20: float) -> tuple[float, float, float, float]:
    """MIL-F-8785C low-altitude model written out in feet: (L_u, L_w) in m, (σ_u, σ_w) in m/s."""
    h = h_m / FT
    l_u_ft = h / (0.177 + 0.000823 * h) ** 1.2
    sigma_w = 0.1 * w20
    return l_u_ft * FT, h * FT, sigma_w / (0.177 + 0.000823 * h) ** 0.4, sigma_w


@pytest.mark.parametrize(("h", "w20"), [(10.0, 5.0), (3.048, 15.0), (300.0, 7.7)])
def test_low_altitude_scales_follow_the_standard(h, w20):
    np.testing.assert_allclose(dryden_scales(h, w20), mil_low_altitude(h, w20), rtol=1e-14)
    # at 1000 ft the standard's scale lengths meet: L_u = L_w = h and σ_u = σ_w (0.177 + 0.823 = 1)
    np.testing.assert_allclose(dryden_scales(1000 * FT, w20), (1000 * FT, 1000 * FT, 0.1 * w20, 0.1 * w20))


def turbulence_axes(wind: np.ndarray, chi: float, mean: np.ndarray) -> np.ndarray:
    """(u_g, v_g, w_g) of world winds: e_u = (cos χ, sin χ, 0), e_v = (sin χ, −cos χ, 0), w_g positive down."""
    gust = wind - mean
    e_u = np.array([math.cos(chi), math.sin(chi), 0.0])
    e_v = np.array([math.sin(chi), -math.cos(chi), 0.0])
    return np.stack([gust @ e_u, gust @ e_v, -gust[:, 2]], axis=1)


def test_dryden_signal_is_the_zoh_response_of_the_standard_filters():
    """scipy's lsim of the MIL transfer functions, driven by the same held noise, gives the same wind.

    The realisations start from different filter states; that difference decays as t e^{−Vt/L}
    (below 1e-11 after 30 L_u/V), so the comparison starts there. Evaluated between knots too.
    """
    section = WindSection(kind="dryden", velocity=[4.0, 3.0, 0.5], mean_speed=20.0, altitude=5.0, speed_6m=8.0,
                          sample_interval=0.02)  # fmt: skip
    l_u, l_w, s_u, s_w = mil_low_altitude(5.0, 8.0)
    v = 20.0
    duration = 40.0 * l_u / v
    dt = section.sample_interval
    times = np.arange(0.0, duration, dt / 4)  # four points per hold interval
    wind = wind_series(times, section, seed=3, duration=duration)
    gusts = turbulence_axes(wind, math.atan2(3.0, 4.0), np.array([4.0, 3.0, 0.5]))
    # the held white noise of docs/model.md, Wind: n_k = g_k/√Δ, g_k standard normal of stream "wind", channel = axis
    k = np.floor(times / dt + 1e-9).astype(int)
    held = np.array([[standard_normal(3, KEY_WIND, axis, int(i)) for axis in range(3)] for i in range(k[-1] + 1)])
    held = held[k] / math.sqrt(dt)

    def mil_u(length, sigma):
        tau = length / v  # σ sqrt(2L/(πV)) / (1 + (L/V) s), input of unit PSD on [0, ∞): √π times unit white noise
        return signal.lti([sigma * math.sqrt(2 * length / (math.pi * v)) * math.sqrt(math.pi)], [tau, 1.0])

    def mil_vw(length, sigma):
        tau = length / v  # σ sqrt(L/(πV)) (1 + √3 (L/V) s) / (1 + (L/V) s)²
        k = sigma * math.sqrt(length / (math.pi * v)) * math.sqrt(math.pi)
        return signal.lti([k * math.sqrt(3) * tau, k], [tau * tau, 2 * tau, 1.0])

    systems = (mil_u(l_u, s_u), mil_vw(l_u, s_u), mil_vw(l_w, s_w))
    settled = times > 30.0 * l_u / v
    for axis, system in enumerate(systems):
        _t, expected, _x = signal.lsim(system, held[:, axis], times, interp=False)
        scale = np.abs(expected[settled]).max()
        np.testing.assert_allclose(gusts[settled, axis], expected[settled], atol=1e-9 * scale, rtol=0)


def per_seed_statistics(section, seeds, duration, spacing, lags):
    """Sample variance (seeds, 3) and autocorrelations at ``lags`` (3, n_lags; multiples of ``spacing``, s)."""
    times = np.arange(0.0, duration, spacing)
    shifts = np.rint(np.asarray(lags) / spacing).astype(int)
    var, rho = [], []
    for seed in seeds:
        c = turbulence_axes(wind_series(times, section, seed=seed), 0.0, np.zeros(3))  # zero mean by construction
        v0 = (c * c).mean(axis=0)
        var.append(v0)
        rho.append([[(c[:-k, a] * c[k:, a]).mean() / v0[a] for k in shifts[a]] for a in range(3)])
    return np.array(var), np.array(rho)


def test_dryden_variance_and_correlation_match_the_filters():
    """σ² and R(τ)/σ² = e^{−aτ} (u), e^{−aτ}(1 − aτ/2) (v, w), a = V/L, over independent seeds.

    Sampled at the knots (Δ = 0.5 s, aΔ <= 0.05). The tolerance is four standard errors of the mean
    over the seeds (each realisation is stationary from t = 0), plus the bias of the held input: from
    the discrete Lyapunov equation of the held-input filters, below 5e-4 on σ² and 3e-5 on the
    correlations at aΔ = 0.05.
    """
    h, w20, v, spacing = 100.0, 10.0, 10.0, 0.5
    section = WindSection(kind="dryden", mean_speed=v, altitude=h, speed_6m=w20, sample_interval=spacing)
    l_u, l_w, s_u, s_w = mil_low_altitude(h, w20)
    a = np.array([v / l_u, v / l_u, v / l_w])
    sigma2 = np.array([s_u, s_u, s_w]) ** 2
    lags = spacing * np.rint(np.array([0.5, 1.0, 2.0])[None, :] / a[:, None] / spacing)  # near aτ = 0.5, 1, 2
    seeds = range(12)
    var, rho = per_seed_statistics(section, seeds, 66000.0, spacing, lags)  # a_u T = 2500 per seed
    n = len(seeds)
    rel = var / sigma2
    se = rel.std(axis=0, ddof=1) / math.sqrt(n)
    assert np.all(np.abs(rel.mean(axis=0) - 1.0) < 4 * se + 5e-4), (rel.mean(axis=0), se)
    assert np.all(se < 0.01)  # the check resolves σ² to within 4 %
    x = a[:, None] * lags
    shapes = (np.exp(-x[0]), np.exp(-x[1]) * (1.0 - x[1] / 2.0), np.exp(-x[2]) * (1.0 - x[2] / 2.0))
    for axis, expected in enumerate(shapes):
        est = rho[:, axis, :]
        se = est.std(axis=0, ddof=1) / math.sqrt(n)
        assert np.all(np.abs(est.mean(axis=0) - expected) < 4 * se + 3e-5), (axis, est.mean(axis=0), expected, se)
        assert np.all(se < 0.015)
    # the resolution separates the shapes: near aτ = 2 the u correlation is e^{−2} = 0.135, the v, w ones 0
    assert abs(shapes[1][2]) < 0.01 and abs(shapes[2][2]) < 0.01 and shapes[0][2] > 8 * 0.015


def test_drag_acts_on_the_air_relative_velocity():
    p = QuadrotorParams()
    state = np.zeros(12)
    state[3:6] = [0.5, -0.2, 0.1]
    hover = [p.m * p.g / 4] * 4
    wind = np.array([2.0, 1.0, -0.3])
    xdot = plant_derivative(state, hover, p, wind=wind)
    np.testing.assert_allclose(xdot[3:6], -(p.k_t / p.m) * (state[3:6] - wind), rtol=1e-15, atol=1e-15)
    still = plant_derivative(state, hover, p, wind=np.zeros(3))
    np.testing.assert_array_equal(still, plant_derivative(state, hover, p))


@pytest.mark.parametrize("controller", ["ideal", "ii", "backstepping"])
def test_constant_wind_gives_the_closed_form_steady_offset(controller):
    """Steady hover in a wind W: U = −κW, so η1 − η1d = κW/K_P; the thrust cancels gravity and the drag k_t W.

    Error dynamics ë + K_D ė + K_P e = κW (double pole −2 s⁻¹): after 15 s the transient is below 1e-11.
    """
    wind = [1.0, -0.5, 0.2]
    cfg = make_config(sim__duration=15.0, inner__controller=controller, wind__kind="constant", wind__velocity=wind,
                      **SETPOINT)  # fmt: skip
    res = simulate(cfg)
    p = QuadrotorParams()
    kappa = p.k_t / p.m
    offset = kappa * np.array(wind) / KP
    final = np.array([res[c][-1] - res[f"{c}_ref"][-1] for c in ("x", "y", "z")])
    np.testing.assert_allclose(final, offset, atol=1e-9)
    force = p.m * np.array([0.0, 0.0, p.g]) - p.k_t * np.array(wind)  # thrust vector J1 e3 u_T
    assert res["thrust"][-1] == pytest.approx(np.linalg.norm(force), rel=1e-9)
    assert res["theta"][-1] == pytest.approx(math.atan2(force[0], force[2]), abs=1e-9)
    assert res["phi"][-1] == pytest.approx(math.asin(-force[1] / np.linalg.norm(force)), abs=1e-9)
    np.testing.assert_array_equal(res["wind_x"], wind[0])


def test_sinusoidal_wind_has_its_amplitude_frequency_and_the_linear_response():
    """With the ideal inner loop the translational error obeys ë + K_D ė + K_P e = κ w(t) exactly, so the
    steady response to A sin(ωt + φ) is κA |G(jω)| sin(ωt + φ + arg G(jω)), G(s) = 1/(s² + K_D s + K_P)."""
    amp, omega, phase = np.array([0.8, 0.0, 0.3]), np.array([2.0, 0.0, 5.0]), np.array([0.3, 0.0, -1.0])
    cfg = make_config(sim__duration=15.0, inner__controller="ideal", wind__kind="sine", wind__velocity=[0.5, 0, 0],
                      wind__amplitude=amp.tolist(), wind__frequency=omega.tolist(), wind__phase=phase.tolist(),
                      **SETPOINT)  # fmt: skip
    res = simulate(cfg)
    t = res["t"]
    np.testing.assert_allclose(res["wind_x"], 0.5 + amp[0] * np.sin(omega[0] * t + phase[0]), atol=1e-14)
    np.testing.assert_allclose(res["wind_z"], amp[2] * np.sin(omega[2] * t + phase[2]), atol=1e-14)
    kappa = QuadrotorParams().k_t / QuadrotorParams().m
    late = t >= 12.0
    for axis, col, mean in ((0, "x", 0.5), (2, "z", 0.0)):
        g = 1.0 / complex(KP - omega[axis] ** 2, KP * omega[axis])
        expected = kappa * mean / KP + kappa * amp[axis] * abs(g) * np.sin(omega[axis] * t + phase[axis] + np.angle(g))
        np.testing.assert_allclose((res[col] - res[f"{col}_ref"])[late], expected[late], atol=1e-9)


def test_turbulence_is_seeded_per_element_and_independent_of_the_step():
    gust = {"wind__kind": "dryden", "wind__velocity": [2.0, 0.0, 0.0], "wind__mean_speed": 2.0}
    a = simulate(make_config(sim__duration=2.0, sim__seed=5, **gust))
    b = simulate(make_config(sim__duration=2.0, sim__seed=5, **gust))
    c = simulate(make_config(sim__duration=2.0, sim__seed=6, **gust))
    for col in ("wind_x", "wind_y", "wind_z", "x", "theta"):
        np.testing.assert_array_equal(a[col], b[col])
    assert np.abs(a["wind_x"] - c["wind_x"]).max() > 1e-3
    batch = simulate([make_config(sim__duration=2.0, sim__seed=s, **gust) for s in (6, 5)])
    np.testing.assert_array_equal(batch[1]["x"], a["x"])
    np.testing.assert_array_equal(batch[0]["wind_z"], c["wind_z"])
    coarse = simulate(make_config(sim__duration=2.0, sim__seed=5, sim__dt=2e-3, **gust))
    np.testing.assert_allclose(coarse["wind_y"], a["wind_y"][::2], atol=1e-12, rtol=0)  # a function of time
    # wind off: no wind columns, and the default section leaves the run as it was
    plain = simulate(make_config(sim__duration=0.5))
    assert not any(c.startswith("wind_") for c in plain.columns)


def test_every_controller_flies_in_the_same_turbulence():
    from iicontrol.quadrotor.controllers.registry import controller_names

    gust = {"wind__kind": "dryden", "wind__velocity": [1.0, 0.5, 0.0], "wind__mean_speed": 1.2, "sim__seed": 9}
    names = controller_names()
    results = simulate([make_config(sim__duration=1.0, inner__controller=n, **gust) for n in names])
    for name, res in zip(names, results, strict=True):
        assert res.status == "ok", name
        for col in ("wind_x", "wind_y", "wind_z"):  # the wind is a function of time and seed only
            np.testing.assert_array_equal(res[col], results[0][col], err_msg=f"{name} {col}")
    assert len({round(float(r["x"][-1]), 12) for r in results}) > 1  # and the controllers respond differently


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"wind__kind": "gale"}, r"wind\.kind: Input should be 'none', 'constant', 'sine' or 'dryden' \(got 'gale'\)"),
        ({"wind__altitude": 1.0}, r"wind\.altitude: Input should be greater than or equal to 3\.048 \(got 1\.0\)"),
        ({"wind__mean_speed": 0.0}, r"wind\.mean_speed: Input should be greater than 0 \(got 0\.0\)"),
        ({"wind__velocity": [1.0, 2.0]}, r"wind\.velocity: must be a number or a list of 3 numbers \(got \[1\.0, 2"),
        ({"wind__gust": 1.0}, r"wind\.gust: unknown key"),
        (
            {"wind__kind": "dryden", "wind__sample_interval": 0.5},
            r"wind: sample_interval must be <= 0\.1 L_w/V = 0\.2 s at altitude 10\.0 m and mean_speed 5\.0 m/s "
            r"\(got 0\.5\)",
        ),
        (
            {"wind__kind": "dryden", "wind__sample_interval": 1e-6, "sim__duration": 3000.0},
            r"wind\.sample_interval: 1e-06 s over sim\.duration 3000\.0 s needs 178\.8 GiB",
        ),
    ],
)
def test_bad_wind_settings_name_field_value_and_allowed(overrides, message):
    with pytest.raises(ConfigError, match=message):
        make_config(**overrides)


def test_python_controller_path_sees_the_same_wind():
    from test_quadrotor_python_loop import IIWrapper, assert_agrees  # the built-in ii law in Python

    from iicontrol.quadrotor.python_loop import simulate_python

    cfg = make_config("ch5-nominal", "ii", sim__duration=1.0, wind__kind="dryden", wind__velocity=[1.0, 1.0, 0.0],
                      wind__mean_speed=1.5, wind__speed_6m=6.0, sim__seed=2)  # fmt: skip
    compiled = simulate(cfg)
    python = simulate_python(cfg, IIWrapper(cfg))
    assert_agrees(python, compiled, ["x", "y", "z", "vx", "vy", "theta", "thrust", "wind_x", "wind_y", "wind_z"])


def test_gym_environment_feels_a_constant_wind():
    """Torque-mode hover (level, u_T = m g) in a wind W: v̇ = −κ(v − W), so v(t) = W (1 − e^{−κt})."""
    pytest.importorskip("gymnasium")
    from iicontrol.interop.gym_env import QuadrotorTrackEnv

    wind = np.array([1.5, -1.0, 0.0])
    env = QuadrotorTrackEnv(mode="torque", overrides={"reference.kind": "setpoint", "reference.position": [1, 0, 0],
                                                      "wind.kind": "constant", "wind.velocity": wind.tolist()})
    x0 = np.zeros(12)
    x0[0] = 1.0
    env.reset(seed=0, options={"state": x0})
    kappa = QuadrotorParams().k_t / QuadrotorParams().m
    for _ in range(30):
        *_, info = env.step(np.zeros(4))
    t = info["t"]
    np.testing.assert_allclose(info["state"][3:6], wind * (1 - math.exp(-kappa * t)), atol=1e-10)
    np.testing.assert_allclose(info["state"][0:3] - [1, 0, 0], wind * (t - (1 - math.exp(-kappa * t)) / kappa),
                               atol=1e-10)  # fmt: skip

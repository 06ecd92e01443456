"""A user trajectory sets the initial position from trajectory.position(0) unless the config is off its reference."""

import math

import numpy as np
import pytest

from iicontrol import api
from iicontrol.quadrotor.python_loop import simulate_python
from iicontrol.quadrotor.simulate import initial_position, reference_start


class FigureEight:
    """Lemniscate of Gerono at height h: (A sin ωt, A sin ωt cos ωt, h), starting at (0, 0, h)."""

    def __init__(self, amplitude=1.0, omega=0.5, height=1.0):
        self.a, self.w, self.h = amplitude, omega, height

    def position(self, t):
        s, c = math.sin(self.w * t), math.cos(self.w * t)
        return (self.a * s, self.a * s * c, self.h)

    def velocity(self, t):
        a, w = self.a, self.w
        return (a * w * math.cos(w * t), a * w * math.cos(2 * w * t), 0.0)

    def acceleration(self, t):
        a, w = self.a, self.w
        return (-a * w * w * math.sin(w * t), -2 * a * w * w * math.sin(2 * w * t), 0.0)

    def yaw(self, t):
        return 0.0


def _start_error(res):
    return math.dist([res[k][0] for k in ("x", "y", "z")], [res[f"{k}_ref"][0] for k in ("x", "y", "z")])


@pytest.mark.parametrize("scenario", [None, "ch5-nominal"])
def test_figure_eight_starts_on_the_trajectory(scenario):
    cfg = api.make_config(scenario, "ii" if scenario else None, sim__duration=0.2)
    # the helix starts at (1, 0, 0), the figure-8 at (0, 0, 1): sqrt(2) m apart
    assert math.dist(reference_start(cfg), FigureEight().position(0.0)) == pytest.approx(math.sqrt(2.0))
    res = api.simulate(cfg, trajectory=FigureEight())
    assert res.status == "ok"
    assert (res["x"][0], res["y"][0], res["z"][0]) == (0.0, 0.0, 1.0)
    assert _start_error(res) == 0.0


class ZeroTorque:
    """An attitude controller without state that commands no torque (only the start is looked at)."""

    def initial_state(self, x0):
        return np.zeros(0)

    def output(self, t, xc, y, ref):
        return (0.0, 0.0, 0.0)

    def derivative(self, t, xc, y, ref):
        return np.zeros(0)


def test_python_controller_path_starts_on_the_trajectory_too():
    cfg = api.make_config("ch5-nominal", "ii", sim__duration=0.05)
    res = simulate_python(cfg, ZeroTorque(), trajectory=FigureEight())
    assert (res["x"][0], res["y"][0], res["z"][0]) == (0.0, 0.0, 1.0)
    assert _start_error(res) == 0.0


def test_config_that_starts_off_its_reference_keeps_its_initial_position():
    offset = api.make_config("ch5-offset", "ii", sim__duration=0.2)  # starts 0.5 m off the helix
    assert offset.initial.position == [1.5, 0.0, 0.0]
    res = api.simulate(offset, trajectory=FigureEight())
    assert (res["x"][0], res["y"][0], res["z"][0]) == (1.5, 0.0, 0.0)
    explicit = api.make_config(sim__duration=0.2, initial__position=[0.0, 2.0, 0.5])
    assert api.simulate(explicit, trajectory=FigureEight())["y"][0] == 2.0


def test_without_a_user_trajectory_the_initial_position_is_the_configs():
    cfg = api.make_config(sim__duration=0.2, reference__radius=2.0, reference__center=[0.0, 1.0, 0.0])
    assert reference_start(cfg) == [2.0, 1.0, 0.0]
    assert initial_position(cfg) == [1.0, 0.0, 0.0]  # the [initial] default, not moved onto the helix
    table = np.zeros((5, 10))
    table[0, :3] = (3.0, -1.0, 2.0)
    assert initial_position(cfg, table) == [3.0, -1.0, 2.0]

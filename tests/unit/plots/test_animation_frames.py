"""Flight frames: the body-frame geometry against the plant's conventions, and one drawing code for env and video."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iicontrol.errors import ConfigError
from iicontrol.plots import animation
from iicontrol.quadrotor.model import mixer, quaternion_from_euler, thrust_axis
from iicontrol.sim.result import Result

ANGLES = [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-1.0, 0.7, -2.5), (0.05, 1.2, 3.0)]


@pytest.mark.parametrize("angles", ANGLES)
def test_rotations_follow_the_plant_conventions(angles) -> None:
    r_euler = animation.rotation_from_euler(*angles)
    r_quat = animation.rotation_from_quaternion(quaternion_from_euler(*angles))
    np.testing.assert_allclose(r_quat, r_euler, atol=1e-12)
    np.testing.assert_allclose(r_euler @ r_euler.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r_euler) == pytest.approx(1.0)
    # the body z-axis in world coordinates is J1(η2) e3 of (4.3)
    np.testing.assert_allclose(r_euler[:, 2], thrust_axis(*angles), atol=1e-12)


def test_the_rotor_positions_reproduce_the_mixer() -> None:
    arm = 0.205
    forces = np.array([1.1, 0.7, 1.6, 0.4])
    centres = animation.rotor_positions(arm)
    torque = sum(np.cross(c, (0.0, 0.0, f)) for c, f in zip(centres, forces, strict=True))
    tau_p, tau_q, _, thrust = mixer(*forces, arm, 0.01)
    np.testing.assert_allclose(torque[:2], (tau_p, tau_q), atol=1e-15)
    assert np.linalg.norm(centres, axis=1) == pytest.approx(np.full(4, arm))


def test_the_outline_is_the_rotated_body() -> None:
    position = np.array([1.0, -2.0, 3.0])
    rot = animation.rotation_from_euler(0.2, -0.4, 0.9)
    arms, discs = animation.body_outline(position, rot, 0.2)
    centres = animation.rotor_positions(0.2) @ rot.T + position
    np.testing.assert_allclose(arms[[0, 1, 3, 4]], centres[[0, 2, 1, 3]])
    assert np.isnan(arms[2]).all()
    for disc, centre in zip(discs, centres, strict=True):
        np.testing.assert_allclose(np.linalg.norm(disc - centre, axis=1), animation.ROTOR_RADIUS * 0.2)
        np.testing.assert_allclose((disc - centre) @ rot[:, 2], 0.0, atol=1e-12)  # in the rotor plane


def test_render_rgb_frame_shape_and_content() -> None:
    q = quaternion_from_euler(0.1, 0.2, 0.3)
    trail = np.column_stack([np.linspace(0, 1, 20), np.zeros(20), np.linspace(0, 0.5, 20)])
    frame = animation.render_rgb_frame((1.0, 0.0, 0.5), q, trail, (1.0, 0.0, 1.0), 2.5, arm_length=0.205)
    assert frame.dtype == np.uint8 and frame.shape == (320, 320, 3)
    wide = animation.render_rgb_frame((1.0, 0.0, 0.5), q, trail[:0], np.zeros((0, 3)) + (1, 0, 1), 2.5,
                                      arm_length=0.205, size=(160, 96))  # fmt: skip
    assert wide.shape == (96, 160, 3)
    again = animation.render_rgb_frame((1.0, 0.0, 0.5), q, trail, (1.0, 0.0, 1.0), 2.5, arm_length=0.205)
    assert np.array_equal(frame, again)  # deterministic
    moved = animation.render_rgb_frame((1.0, 0.0, 0.2), q, trail, (1.0, 0.0, 1.0), 2.5, arm_length=0.205)
    assert not np.array_equal(frame, moved)
    assert (frame < 128).any() and (frame == 255).any()  # dark body lines on a white background


def _hover_run(name: str = "ii") -> Result:
    t = np.arange(0, 17) * 0.125  # 0 .. 2 s, exact binary fractions
    cols = {
        "t": t, "x": 0.5 * t, "y": np.sin(t), "z": 1.0 + 0.1 * t, "phi": 0.1 * t, "theta": -0.05 * t,
        "psi": 0.2 * t, "x_ref": 0.5 * t, "y_ref": np.sin(t), "z_ref": np.full_like(t, 1.2),
    }  # fmt: skip
    config = {"plant": {"l": 0.205}, "inner": {"controller": "ii"}, "observer": {"kind": "none"}}
    return Result(name=name, config=config, columns=cols, metrics={"status": "ok"})


def test_the_environment_frame_is_the_animation_frame() -> None:
    run = _hover_run()
    frames = list(animation.animation_frames({"ii": run}, fps=4.0, speed=1.0))
    assert len(frames) == 9  # t = 0, 0.25, ..., 2 s
    c = run.columns
    pos = np.column_stack([c["x"], c["y"], c["z"]])
    ref = np.column_stack([c["x_ref"], c["y_ref"], c["z_ref"]])
    bounds = animation.scene_bounds(pos, ref, margin=2 * 0.205)
    i = 6  # frame 3 shows t = 0.75 s, sample 6
    q = quaternion_from_euler(c["phi"][i], c["theta"][i], c["psi"][i])
    env_frame = animation.render_rgb_frame(pos[i], q, pos[: i + 1], ref, 0.75, arm_length=0.205, bounds=bounds,
                                           title="ii")  # fmt: skip
    assert np.array_equal(env_frame, frames[3])


def test_frames_side_by_side_and_overlaid() -> None:
    runs = {"ii": _hover_run("ii"), "backstepping": _hover_run("backstepping")}
    side = next(animation.animation_frames(runs, fps=2.0, speed=2.0))
    over = next(animation.animation_frames(runs, fps=2.0, speed=2.0, overlay=True))
    assert side.shape == (320, 640, 3) and over.shape == (320, 320, 3)
    assert np.array_equal(animation.frame_times(0.0, 2.0, 2.0, 2.0), [0.0, 1.0, 2.0])
    assert math.isclose(animation.frame_times(0.0, 30.0, 10.0, 3.0)[-1], 30.0)


def test_bad_settings_are_one_line_errors() -> None:
    run = _hover_run()
    with pytest.raises(ConfigError, match="--fps"):
        next(animation.animation_frames({"ii": run}, fps=0.0))
    with pytest.raises(ConfigError, match="--speed"):
        next(animation.animation_frames({"ii": run}, speed=-1.0))
    with pytest.raises(ConfigError, match=r"unknown animation type '\.avi'; allowed: \.mp4, \.gif"):
        animation.check_output("flight.avi")
    run.config = {}
    with pytest.raises(ConfigError, match="plant.l"):
        next(animation.animation_frames({"ii": run}))
    empty = Result(name="d", config={"plant": {"l": 0.2}}, columns={"s": np.arange(3.0)}, metrics={})
    with pytest.raises(ConfigError, match="d is not a quadrotor flight"):
        next(animation.animation_frames({"d": empty}))


def test_a_run_that_stopped_keeps_its_last_state_and_says_so() -> None:
    run = _hover_run("backstepping")
    run.columns = {k: v[:9] for k, v in run.columns.items()}  # stopped at t = 1 s
    run.columns["x"] = run.columns["x"].copy()
    run.columns["x"][-1] = np.nan  # the step that went non-finite is not drawn
    run.metrics = {"status": "diverged", "diverged_at": 1.0}
    track = animation._Track("backstepping", run)
    pos, rot, trail, note = track.at(1.5, animation.TRAIL_S)
    np.testing.assert_allclose(pos, [0.5 * 0.875, np.sin(0.875), 1.0875])
    assert note == "diverged at t = 1.00 s" and len(trail) == 8
    assert track.at(0.5, animation.TRAIL_S)[3] == ""
    frames = list(animation.animation_frames({"ii": _hover_run(), "backstepping": run}, fps=2.0))
    assert len(frames) == 5  # the longer run sets the length

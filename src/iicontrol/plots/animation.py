"""Flight animations: the vehicle as a body frame with four rotors, its trail and the reference.

One drawing code serves both the animations of runs (:func:`animate_runs`; of run
directories: ``iicontrol animate``, :func:`iicontrol.experiments.animations.animate_run_directory`)
and the Gymnasium environment's
``render_mode="rgb_array"`` (:func:`render_rgb_frame`), so the environment's frames are the
animation's frames.

**Geometry.** The scene is drawn in an orthographic projection of the world frame (z up)
seen from azimuth :data:`AZIMUTH_DEG` and elevation :data:`ELEVATION_DEG`. The body frame is
rotated by ``R`` = Rz(ψ) Ry(θ) Rx(φ) (the ZYX convention of the plant, docs/model.md), or by
the rotation of the unit quaternion ``(w, x, y, z)`` of the plant's quaternion attitude. The
rotors sit where the mixer (4.15) puts them: rotor 1 at ``(−l, 0, 0)``, rotor 2 at
``(0, l, 0)``, rotor 3 at ``(l, 0, 0)`` and rotor 4 at ``(0, −l, 0)`` in body coordinates
(``τ_p = l (f2 − f4)``, ``τ_q = l (f1 − f3)``), ``l`` the arm length ``plant.l``; rotor 3,
on the body's +x axis, is drawn in red to show the heading. Lengths are drawn to scale.

**Frames.** Frame ``k`` shows the run at ``t0 + k · speed / fps`` (the samples are picked,
not interpolated); a run that diverged keeps its last state and says so. Frames are drawn
with matplotlib's Agg canvas into ``uint8`` RGB arrays; ``.mp4`` is written with
``imageio-ffmpeg`` (H.264, the extra ``iicontrol[anim]``), ``.gif`` with Pillow.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import atomic_write_path
from ._common import controller_colour, method_of

AZIMUTH_DEG = -60.0
"""Azimuth of the viewing direction, degrees from the world x axis."""
ELEVATION_DEG = 25.0
"""Elevation of the viewing direction above the x-y plane, degrees."""
ROTOR_RADIUS = 0.45
"""Rotor disc radius as a fraction of the arm length."""
TRAIL_S = 10.0
"""Length of the trail behind the vehicle in an animation, s."""
SUFFIXES = (".mp4", ".gif")
"""Animation file types."""
PANEL_SIZE = (320, 320)
"""Default size of one panel, pixels (width, height); a multiple of 16, as H.264 encoders want."""
_DPI = 80
_ROTOR_COLOURS = ("#333333", "#333333", "#d62728", "#333333")

ANIMATION_FILE = "flight.gif"
"""File name of a scenario's animation inside its folder (GIF: Pillow only, shown by every browser)."""


def rotation_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-world rotation Rz(ψ) Ry(θ) Rx(φ) of ZYX Euler angles (rad), shape (3, 3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def rotation_from_quaternion(quaternion: Sequence[float]) -> np.ndarray:
    """Body-to-world rotation of a quaternion ``(w, x, y, z)`` (normalised first), shape (3, 3)."""
    w, x, y, z = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotor_positions(arm_length: float) -> np.ndarray:
    """Rotor centres in body coordinates from the mixer (4.15), shape (4, 3), m."""
    l = float(arm_length)
    return np.array([[-l, 0.0, 0.0], [0.0, l, 0.0], [l, 0.0, 0.0], [0.0, -l, 0.0]])


def _view_axes() -> np.ndarray:
    a, e = math.radians(AZIMUTH_DEG), math.radians(ELEVATION_DEG)
    right = (-math.sin(a), math.cos(a), 0.0)
    up = (-math.sin(e) * math.cos(a), -math.sin(e) * math.sin(a), math.cos(e))
    return np.array([right, up]).T


_VIEW = _view_axes()


def project(points: np.ndarray) -> np.ndarray:
    """Orthographic projection of world points, shape (..., 3) -> (..., 2)."""
    return np.asarray(points, dtype=float) @ _VIEW


def body_outline(position: np.ndarray, rotation: np.ndarray, arm_length: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """World coordinates of the two arms and of the four rotor discs.

    Returns:
        ``(arms, discs)``: arms shape (5, 3) (rotor 1, rotor 3, NaN break, rotor 2, rotor 4, as one
        polyline with a gap), and one closed circle of shape (25, 3) per rotor, m.

    """
    centres = rotor_positions(arm_length)
    angles = np.linspace(0.0, 2.0 * math.pi, 25)
    circle = ROTOR_RADIUS * arm_length * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    gap = np.full(3, np.nan)
    arms_body = np.stack([centres[0], centres[2], gap, centres[1], centres[3]])
    to_world = np.asarray(rotation, dtype=float)
    arms = arms_body @ to_world.T + position
    discs = [(c + circle) @ to_world.T + position for c in centres]
    return arms, discs


class FlightView:
    """One panel: reference, trail, the vehicle and a time stamp, redrawn by :meth:`update`.

    Args:
        ax: A 2D matplotlib axes (its frame is hidden).
        bounds: World box shown, shape (2, 3) (lower, upper corner), m; its floor is outlined.
        colour: Colour of the trail.
        title: Title of the panel (None: none).

    """

    def __init__(self, ax: Any, bounds: np.ndarray, colour: str, title: str | None) -> None:
        self.ax = ax
        lo, hi = _projected_limits(bounds)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_axis_off()
        floor = np.array([[bounds[0, 0], bounds[0, 1]], [bounds[1, 0], bounds[0, 1]],
                          [bounds[1, 0], bounds[1, 1]], [bounds[0, 0], bounds[1, 1]], [bounds[0, 0], bounds[0, 1]]])
        (self.floor,) = ax.plot(*project(np.column_stack([floor, np.full(5, bounds[0, 2])])).T,
                                color="#bbbbbb", linewidth=0.8)  # fmt: skip
        (self.reference,) = ax.plot([], [], color="black", linestyle="--", linewidth=0.9)
        (self.target,) = ax.plot([], [], color="black", marker="+", markersize=8, linestyle="none")
        (self.trail,) = ax.plot([], [], color=colour, linewidth=1.4, alpha=0.8)
        (self.drop,) = ax.plot([], [], color="#999999", linewidth=0.8, linestyle=":")
        (self.arms,) = ax.plot([], [], color="#222222", linewidth=2.0, solid_capstyle="round")
        self.floor_z = float(bounds[0, 2])
        self.rotors = [ax.plot([], [], color=c, linewidth=1.4)[0] for c in _ROTOR_COLOURS]
        self.clock = ax.text(0.02, 0.02, "", transform=ax.transAxes, fontsize=9, family="monospace")
        self.note = ax.text(0.98, 0.02, "", transform=ax.transAxes, fontsize=8, ha="right", color="#d62728")
        # what update() changes: drawn over the still scene each frame (FrameRenderer.render)
        self.moving = [self.trail, self.drop, self.arms, *self.rotors, self.clock, self.note]
        for artist in self.moving:
            artist.set_animated(True)
        if title:
            ax.set_title(title, fontsize=9)

    def set_reference(self, reference: np.ndarray) -> None:
        """Draw the reference: a path of shape (j, 3) as a dashed line, a point of shape (3,) as a cross, m."""
        ref2 = project(_thin(np.atleast_2d(np.asarray(reference, dtype=float)).reshape(-1, 3)))
        path, point = (ref2, ref2[:0]) if len(ref2) > 1 else (ref2[:0], ref2)
        self.reference.set_data(path[:, 0], path[:, 1])
        self.target.set_data(point[:, 0], point[:, 1])

    def update(
        self, position: np.ndarray, rotation: np.ndarray, trail: np.ndarray, time: float, arm_length: float,
        note: str = "",
    ) -> None:  # fmt: skip
        """Draw the vehicle at ``position`` (3,) m with body-to-world ``rotation`` (3, 3) and its ``trail`` (k, 3)."""
        trail2 = project(_thin(np.asarray(trail, dtype=float).reshape(-1, 3)))
        self.trail.set_data(trail2[:, 0], trail2[:, 1])
        position = np.asarray(position, dtype=float)
        drop2 = project(np.array([position, [position[0], position[1], self.floor_z]]))
        self.drop.set_data(drop2[:, 0], drop2[:, 1])
        arms, discs = body_outline(position, rotation, arm_length)
        arms2 = project(arms)
        self.arms.set_data(arms2[:, 0], arms2[:, 1])
        for line, disc in zip(self.rotors, discs, strict=True):
            d2 = project(disc)
            line.set_data(d2[:, 0], d2[:, 1])
        self.clock.set_text(f"t = {time:6.2f} s")
        self.note.set_text(note)


MAX_PATH_POINTS = 500
"""Trails and reference paths are drawn through at most this many of their samples (evenly strided, ends kept)."""


def _thin(points: np.ndarray) -> np.ndarray:
    if len(points) <= MAX_PATH_POINTS:
        return points
    keep = np.unique(np.linspace(0, len(points) - 1, MAX_PATH_POINTS).round().astype(int))
    return points[keep]


def _projected_limits(bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([[bounds[i, 0], bounds[j, 1], bounds[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    c2 = project(corners)
    lo, hi = c2.min(axis=0), c2.max(axis=0)
    pad = 0.06 * max(float(np.max(hi - lo)), 1e-6)
    return lo - pad, hi + pad


def scene_bounds(*points: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Axis-aligned box around all finite ``points`` (each (..., 3)), widened by ``margin``; shape (2, 3), m."""
    stacked = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 3) for p in points])
    stacked = stacked[np.all(np.isfinite(stacked), axis=1)]
    if stacked.size == 0:
        stacked = np.zeros((1, 3))
    lo, hi = stacked.min(axis=0) - margin, stacked.max(axis=0) + margin
    small = hi - lo < 1e-6
    lo[small] -= 0.5
    hi[small] += 0.5
    return np.stack([lo, hi])


class FrameRenderer:
    """An Agg figure of ``n`` panels side by side, each ``size`` pixels, rendered to RGB arrays."""

    def __init__(self, n_panels: int, size: tuple[int, int] = PANEL_SIZE) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        width, height = int(size[0]) * n_panels, int(size[1])
        if width <= 0 or height <= 0:
            raise ConfigError(f"size: must be positive pixels, got {size!r}")
        self.figure = Figure(figsize=(width / _DPI, height / _DPI), dpi=_DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        self.figure.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.92, wspace=0.02)
        self.axes = [self.figure.add_subplot(1, n_panels, i + 1) for i in range(n_panels)]
        self.shape = (height, width, 3)
        self._still: Any = None

    def render(self, views: Sequence[FlightView]) -> np.ndarray:
        """Draw the frame and return its pixels, ``uint8`` of shape (height, width, 3).

        The still scene (floor, reference, titles) is drawn once and kept; each frame restores
        it and draws the moving artists of ``views`` over it, in the same order every frame.
        """
        if self._still is None:
            self.canvas.draw()  # animated (moving) artists are left out of a full draw
            self._still = self.canvas.copy_from_bbox(self.figure.bbox)
        else:
            self.canvas.restore_region(self._still)
        for view in views:
            for artist in view.moving:
                self.figure.draw_artist(artist)
        rgba = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[: self.shape[0], : self.shape[1], :3])


def render_rgb_frame(
    position: Sequence[float],
    quaternion: Sequence[float],
    trail: np.ndarray,
    reference: np.ndarray,
    time: float,
    *,
    arm_length: float,
    size: tuple[int, int] = PANEL_SIZE,
    bounds: np.ndarray | None = None,
    title: str | None = None,
) -> np.ndarray:
    """One frame of the vehicle, as the animations draw it (the Gymnasium environment's ``rgb_array``).

    Args:
        position: Vehicle position (x, y, z), shape (3,), m.
        quaternion: Attitude as the unit quaternion (w, x, y, z) of the plant's quaternion state
            (body to world; docs/model.md, Quadrotor plant), shape (4,).
        trail: Past positions, shape (k, 3), m (k may be 0).
        reference: Desired position, shape (3,), or a reference path, shape (j, 3), m.
        time: Time stamp, s.
        arm_length: Arm length l of the mixer (4.15), m.
        size: Image size (width, height), pixels.
        bounds: World box to show, shape (2, 3) (lower, upper corner), m; default: around the
            position, trail and reference, two arm lengths wider.
        title: Title above the scene (an animation's panel shows its variant's name).

    Returns:
        The image, ``uint8`` of shape (height, width, 3).

    """
    position = np.asarray(position, dtype=float).reshape(3)
    trail = np.asarray(trail, dtype=float).reshape(-1, 3)
    reference = np.asarray(reference, dtype=float).reshape(-1, 3)
    if bounds is None:
        bounds = scene_bounds(position, trail, reference, margin=2.0 * float(arm_length))
    renderer = FrameRenderer(1, size)
    try:
        view = FlightView(renderer.axes[0], np.asarray(bounds, dtype=float), controller_colour("ii"), title)
        view.set_reference(reference)
        view.update(position, rotation_from_quaternion(quaternion), trail, float(time), float(arm_length))
        return renderer.render([view])
    finally:
        renderer.figure.clear()


# --------------------------------------------------------------------------- animations of runs
def _columns(run: Any, *names: str) -> np.ndarray | None:
    cols = run.columns
    if not all(n in cols and np.size(cols[n]) for n in names):
        return None
    arrays = [np.asarray(cols[n], dtype=float).ravel() for n in names]
    n = min(a.size for a in arrays)
    return np.stack([a[:n] for a in arrays], axis=1)


def arm_length_of(run: Any) -> float:
    """Arm length ``plant.l`` of a run's configuration, m."""
    value = ((getattr(run, "config", None) or {}).get("plant") or {}).get("l")
    if value is None:
        raise ConfigError(f"{run.name}: the configuration has no plant.l (arm length); not a quadrotor run")
    return float(value)


class _Track:
    """What the animation needs of one run: times, positions, attitudes, reference, arm length."""

    def __init__(self, name: str, run: Any) -> None:
        state = _columns(run, "t", "x", "y", "z", "phi", "theta", "psi")
        if state is None:
            raise ConfigError(
                f"animate: {name} is not a quadrotor flight (it has no t, x, y, z, phi, theta, psi columns)"
            )
        finite = np.all(np.isfinite(state), axis=1)
        state = state[finite] if finite.any() else state[:1]
        self.name, self.t, self.pos, self.euler = name, state[:, 0], state[:, 1:4], state[:, 4:7]
        ref = _columns(run, "x_ref", "y_ref", "z_ref")
        self.reference = ref[np.all(np.isfinite(ref), axis=1)] if ref is not None else self.pos[:1]
        self.arm = arm_length_of(run)
        self.colour = controller_colour(method_of(run))
        status = str(run.metrics.get("status", "ok"))
        at = run.metrics.get("diverged_at")
        at = float(at) if at is not None and math.isfinite(float(at)) else float(self.t[-1])
        self.stopped = f"{status} at t = {at:.2f} s" if status != "ok" else ""

    def at(self, time: float, trail_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
        """Position, rotation, trail and note of the last sample at or before ``time``."""
        i = max(int(np.searchsorted(self.t, time, side="right")) - 1, 0)
        j = int(np.searchsorted(self.t, self.t[i] - trail_s, side="left"))
        note = self.stopped if time > self.t[-1] and self.stopped else ""
        return self.pos[i], rotation_from_euler(*self.euler[i]), self.pos[j : i + 1], note


def frame_times(t_start: float, t_end: float, fps: float, speed: float) -> np.ndarray:
    """Return the simulation time of every frame, ``t_start + k · speed / fps`` up to ``t_end``, s."""
    n = int(math.floor((t_end - t_start) * fps / speed + 1e-9)) + 1
    return t_start + np.arange(max(n, 1)) * speed / fps


def animation_frames(
    runs: Mapping[str, Any], *, fps: float = 20.0, speed: float = 1.0, overlay: bool = False,
    size: tuple[int, int] = PANEL_SIZE, trail_s: float = TRAIL_S,
) -> Iterator[np.ndarray]:  # fmt: skip
    """Yield the frames of an animation of ``runs`` (variant name -> run), ``uint8`` (H, W, 3).

    Args:
        runs: Quadrotor runs with ``t x y z phi theta psi`` (and ``x_ref y_ref z_ref``) columns.
        fps: Frames per second of the video.
        speed: Simulated seconds per second of video.
        overlay: All runs in one panel (else one panel per run, side by side).
        size: Size of one panel (width, height), pixels.
        trail_s: Length of the trail, s.

    """
    _check_rates(fps, speed)
    tracks = [_Track(name, run) for name, run in runs.items()]
    if not tracks:
        raise ConfigError("animate: no runs to animate")
    bounds = scene_bounds(*(tr.pos for tr in tracks), *(tr.reference for tr in tracks),
                          margin=2.0 * max(tr.arm for tr in tracks))  # fmt: skip
    renderer = FrameRenderer(1 if overlay else len(tracks), size)
    try:
        if overlay:
            views = [FlightView(renderer.axes[0], bounds, tr.colour, None) for tr in tracks]
            renderer.axes[0].set_title(", ".join(tr.name for tr in tracks), fontsize=9)
        else:
            views = [FlightView(ax, bounds, tr.colour, tr.name) for ax, tr in zip(renderer.axes, tracks, strict=True)]
        for view, tr in zip(views, tracks, strict=True):
            view.set_reference(tr.reference)
        t_start = min(float(tr.t[0]) for tr in tracks)
        t_end = max(float(tr.t[-1]) for tr in tracks)
        for time in frame_times(t_start, t_end, fps, speed):
            for view, tr in zip(views, tracks, strict=True):
                pos, rot, trail, note = tr.at(time, trail_s)
                view.update(pos, rot, trail, float(time), tr.arm, note)
            yield renderer.render(views)
    finally:
        renderer.figure.clear()


def _check_rates(fps: float, speed: float) -> None:
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 120):
        raise ConfigError(f"--fps: must be a number in (0, 120], got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ConfigError(f"--speed: must be a positive number, got {speed!r}")


def check_output(out_path: str | Path) -> Path:
    """Return ``out_path`` if its suffix is an animation type (``.mp4``, ``.gif``), else raise ConfigError."""
    out_path = Path(out_path)
    if out_path.suffix.lower() not in SUFFIXES:
        raise ConfigError(f"--out: unknown animation type {out_path.suffix or out_path.name!r}; allowed: .mp4, .gif")
    if out_path.suffix.lower() == ".mp4":
        _ffmpeg_writer()
    return out_path


def _ffmpeg_writer() -> Any:
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise ConfigError(
            "--out: writing .mp4 needs imageio and imageio-ffmpeg: pip install iicontrol[anim] (or write a .gif)"
        ) from None
    return imageio


def write_animation(frames: Iterator[np.ndarray], out_path: str | Path, fps: float) -> tuple[Path, int]:
    """Write ``frames`` to ``out_path`` (``.mp4`` or ``.gif``) atomically.

    Returns:
        The path written and the number of frames.

    Raises:
        ConfigError: For an unknown suffix, or ``.mp4`` without the ``anim`` extra.

    """
    out_path = check_output(out_path)
    count = 0
    with atomic_write_path(out_path) as tmp:
        if out_path.suffix.lower() == ".mp4":
            imageio = _ffmpeg_writer()
            writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                        pixelformat="yuv420p", macro_block_size=16, quality=7)  # fmt: skip
            try:
                for frame in frames:
                    writer.append_data(frame)
                    count += 1
            finally:
                writer.close()
        else:
            from PIL import Image

            # each frame gets its own palette (a trail's colour may be absent from the first frames)
            images = [
                Image.fromarray(frame).quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
                for frame in frames
            ]
            count = len(images)
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=max(int(round(1000.0 / fps)), 20), loop=0, optimize=False)  # fmt: skip
    return out_path, count


def animate_runs(
    runs: Mapping[str, Any], out_path: str | Path, *, fps: float = 20.0, speed: float = 1.0, overlay: bool = False,
    size: tuple[int, int] = PANEL_SIZE,
) -> tuple[Path, int]:  # fmt: skip
    """Write an animation of ``runs`` (variant name -> run) to ``out_path`` (see :func:`animation_frames`).

    Returns:
        The path written and its number of frames.

    """
    check_output(out_path)
    return write_animation(animation_frames(runs, fps=fps, speed=speed, overlay=overlay, size=size), out_path, fps)

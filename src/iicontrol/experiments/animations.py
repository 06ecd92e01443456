"""Runs read back from their folders (``iicontrol plot``, ``iicontrol animate``) and the reproduction's animations.

A *variant folder* holds ``config.toml``, ``metrics.json`` and ``timeseries.{parquet,csv,mat}``
(docs/model.md, Run directories); a *scenario folder* holds one variant folder per variant.
:func:`read_runs` accepts either. Nothing is written into the folders read, except by
:func:`animate_reproduction`, which adds :data:`ANIMATION_FILE` to the scenario folders of
:data:`REPRODUCE_ANIMATIONS` that ``reproduce`` itself wrote.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from ..errors import ConfigError
from ..plots.animation import ANIMATION_FILE
from ..sim.result import TIMESERIES_FORMATS, Result, load_result

REPRODUCE_ANIMATIONS = ("ch5-nominal", "ch5-offset")
"""Scenarios whose flight ``reproduce`` animates (thesis 5.4.1: nominal and non-zero initial conditions)."""
REPRODUCE_FPS = 10.0
"""Frames per second of the reproduction's animations."""
REPRODUCE_SPEED = 3.0
"""Simulated seconds per second of video in the reproduction's animations (30 s of flight in 10 s)."""


def is_variant_folder(directory: Path) -> bool:
    """Return whether ``directory`` holds a run (``config.toml`` and a time series)."""
    return (directory / "config.toml").is_file() and any(
        (directory / f"timeseries.{fmt}").is_file() for fmt in TIMESERIES_FORMATS
    )


def variant_folders(directory: Path) -> list[Path]:
    """Return the variant folders of a scenario folder by name (``directory`` itself when it is one).

    Raises:
        ConfigError: When ``directory`` does not exist or holds no run.

    """
    if is_variant_folder(directory):
        return [directory]
    if not directory.is_dir():
        raise ConfigError(f"{directory}: no such directory")
    found = sorted(p for p in directory.iterdir() if p.is_dir() and is_variant_folder(p))
    if not found:
        raise ConfigError(f"{directory}: holds no runs (variant folders with config.toml and a time series)")
    return found


def read_runs(directory: str | Path, variants: Sequence[str] | None = None) -> dict[str, Result]:
    """Read a scenario folder (or one variant folder) as variant name -> :class:`~iicontrol.sim.result.Result`.

    Args:
        directory: Scenario or variant folder.
        variants: Only these variants, in this order (None: all, by name).

    Raises:
        ConfigError: No runs, or an unknown variant (the message lists the variants there).
        InputFileError: A run's files cannot be read.

    """
    found = {p.name: p for p in variant_folders(Path(directory))}
    if variants:
        unknown = [v for v in variants if v not in found]
        if unknown:
            raise ConfigError(f"--variant: no variant {unknown[0]!r} in {directory}; variants: {', '.join(found)}")
        found = {v: found[v] for v in variants}
    return {name: load_result(path) for name, path in found.items()}


def animate_run_directory(
    directory: str | Path, out_path: str | Path, *, variants: Sequence[str] | None = None, fps: float = 20.0,
    speed: float = 1.0, overlay: bool = False, size: tuple[int, int] | None = None,
) -> tuple[Path, int]:  # fmt: skip
    """Animate the variants of a scenario folder (or one variant folder) into ``out_path``.

    Args:
        directory: Scenario or variant folder.
        out_path: ``.mp4`` or ``.gif`` file to write.
        variants: Only these variants (None: all).
        fps: Frames per second.
        speed: Simulated seconds per second of video.
        overlay: All variants in one panel (else side by side).
        size: Size of one panel (width, height), pixels (None: the default).

    Returns:
        The path written and its number of frames.

    Raises:
        ConfigError: No runs, an unknown variant, an unknown suffix or a missing extra.

    """
    from ..plots.animation import PANEL_SIZE, animate_runs, check_output

    check_output(out_path)
    runs = read_runs(directory, variants)
    return animate_runs(runs, out_path, fps=fps, speed=speed, overlay=overlay, size=size or PANEL_SIZE)


def animate_reproduction(out: str | Path, scenarios: Iterable[str]) -> list[Path]:
    """Write :data:`ANIMATION_FILE` into ``out/<name>/`` for the :data:`REPRODUCE_ANIMATIONS` among ``scenarios``.

    An animation newer than the scenario's ``summary.json`` is kept (the scenario was not rerun). The
    animations are encoded at once, one process per core (:func:`iicontrol.plots._parallel.draw_jobs`);
    each file is the same as when encoded alone.

    Returns:
        The animations written.

    """
    from ..plots._parallel import FigureJob, draw_jobs

    jobs = []
    for name in REPRODUCE_ANIMATIONS:
        folder = Path(out) / name
        target = folder / ANIMATION_FILE
        summary = folder / "summary.json"
        if name not in scenarios or not summary.is_file():
            continue
        if target.is_file() and target.stat().st_mtime >= summary.stat().st_mtime:
            continue
        jobs.append(FigureJob(_animate_into, (folder, target)))
    return [path for paths in draw_jobs(jobs) for path in paths]


def _animate_into(folder: Path, target: Path) -> list[Path]:
    """Encode the reproduction's animation of scenario folder ``folder`` into ``target``; return ``[target]``."""
    animate_run_directory(folder, target, fps=REPRODUCE_FPS, speed=REPRODUCE_SPEED)
    return [target]

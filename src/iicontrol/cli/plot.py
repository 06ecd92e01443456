"""Commands ``iicontrol plot`` and ``iicontrol animate``: figures and videos of run directories.

``plot`` overlays columns of runs from any number of scenario or variant folders, labelled
``<scenario>/<variant>`` from their configurations; ``animate`` writes a flight video
(docs/cli.md). Both only read the folders they are given and write the one ``--out`` file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import ConfigError
from .common import console

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _labelled_runs(directories: list[Path], variants: list[str] | None) -> dict[str, Any]:
    """Return the runs of every folder, labelled ``<scenario>/<variant>`` (with the folder when two labels collide)."""
    from ..experiments.animations import read_runs

    runs: dict[str, Any] = {}
    for directory in directories:
        for name, run in read_runs(directory, _present(directory, variants)).items():
            scenario = (run.config.get("scenario") or {}).get("name")
            label = f"{scenario}/{name}" if scenario else name
            if label in runs:
                label = f"{label} ({directory})"
            runs[label] = run
    if not runs:
        raise ConfigError("--variant: none of the variants is in the folders given")
    return runs


def _present(directory: Path, variants: list[str] | None) -> list[str] | None:
    """Return the requested variants that ``directory`` holds (all of them when it holds none)."""
    if not variants:
        return None
    from ..experiments.animations import variant_folders

    names = {p.name for p in variant_folders(directory)}
    present = [v for v in variants if v in names]
    return present or variants  # none there: read_runs names the missing one and the ones there


def _described(runs: dict[str, Any]) -> dict[str, Any]:
    from ..report.quantities import lookup, plant_of_config

    described: dict[str, Any] = {}
    for run in runs.values():
        plant = plant_of_config(run.config)
        for name in run.columns:
            if name not in described and (q := lookup(name, plant)) is not None:
                described[name] = q
    return described


def plot_command(
    directories: Annotated[list[Path], typer.Argument(help="scenario or variant run directories")],
    quantity: Annotated[
        list[str] | None,
        typer.Option("--quantity", "-q", help="column to plot (repeat; default x y z, or H H_err F_pad)"),
    ] = None,
    variant: Annotated[list[str] | None, typer.Option("--variant", help="only this variant (repeat)")] = None,
    out: Annotated[Path, typer.Option("--out", help="figure file: .png, .svg or .pdf")] = Path("plot.png"),
) -> None:
    """Overlay columns of runs from any folders, one panel per column, labelled from their configurations."""
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise ConfigError(f"--out: unknown figure type {out.suffix or out.name!r}; allowed: .png, .svg, .pdf")
    from ..io import atomic_write_path
    from ..plots.runs import plot_results

    runs = _labelled_runs(directories, variant)
    fig = plot_results(runs, quantity or None, described=_described(runs))
    with atomic_write_path(out) as tmp:
        fig.savefig(tmp, format=out.suffix.lower().lstrip("."), dpi=120)
    console().print(f"wrote {out} ({len(runs)} runs)")


def animate_command(
    directory: Annotated[Path, typer.Argument(help="a scenario or variant run directory of a quadrotor scenario")],
    variant: Annotated[list[str] | None, typer.Option("--variant", help="only this variant (repeat)")] = None,
    out: Annotated[Path, typer.Option("--out", help="video file: .mp4 (needs the anim extra) or .gif")] = Path(
        "flight.mp4"
    ),
    fps: Annotated[float, typer.Option("--fps", help="frames per second")] = 20.0,
    speed: Annotated[float, typer.Option("--speed", help="simulated seconds per second of video")] = 1.0,
    overlay: Annotated[
        bool, typer.Option("--overlay", help="all variants in one panel (default: side by side)")
    ] = False,
) -> None:
    """Write a video of the flight: each vehicle's body frame and rotors, its trail, the reference and the time."""
    from ..experiments.animations import animate_run_directory

    path, frames = animate_run_directory(directory, out, variants=variant, fps=fps, speed=speed, overlay=overlay)
    console().print(f"wrote {path} ({frames} frames at {fps:g} fps)")

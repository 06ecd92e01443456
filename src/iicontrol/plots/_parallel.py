"""Independent figures drawn at once, one process per core, with the files and their order unchanged.

A figure is a :class:`FigureJob` (a figure function and its arguments). :func:`draw_jobs` draws a
list of them in a pool of processes forked from this one (so the runs are not copied, only the
written paths come back) and returns each job's paths in the order of the jobs, so the caller sees
what the serial loop would return. Each figure is drawn by the same code on the same data in
either case, so the files are byte-identical (the SVG ids are salted with a fixed string,
:mod:`iicontrol.plots._common`).

The jobs are drawn here, one after another, when there is one job or one core, on platforms
without ``fork`` (only Linux forks here), and inside a worker process (``reproduce --jobs``, a
pool of someone else's): a worker does not start a pool of its own.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from ..errors import ConfigError


class FigureJob(NamedTuple):
    """One figure: ``function(*args)`` draws it and returns the paths written.

    Attributes:
        function: A figure function (e.g. :func:`iicontrol.plots.quadrotor.path_3d`).
        args: Its arguments.
        weight: Relative cost, used to start the dearest figures first (the result does not depend on it).

    """

    function: Callable[..., list[Path]]
    args: tuple[Any, ...]
    weight: float = 1.0


_JOBS: list[FigureJob] = []
"""The jobs of the pool being run; the forked workers inherit them, so they are never pickled."""


def available_cores() -> int:
    """Return the cores this process may run on (its CPU affinity where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


WORKERS_VARIABLE = "IICONTROL_FIGURE_WORKERS"
"""Environment variable capping the figure processes (a whole number >= 1; 1 draws every figure here).

For callers that already keep every core busy, e.g. a test suite run by ``pytest -n``.
"""


def _worker_cap() -> int | None:
    text = os.environ.get(WORKERS_VARIABLE)
    if text is None or not text.strip():
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ConfigError(f"{WORKERS_VARIABLE}={text!r}: expected a whole number >= 1 (1: no figure processes)")
    return value


def figure_workers(jobs: int) -> int:
    """Return the number of processes that draw ``jobs`` figures (1: here, one after another).

    One per core, at most one per figure and at most :data:`WORKERS_VARIABLE` when set; 1 for one job
    or one core, without ``fork``, and inside a worker process.

    Raises:
        ConfigError: When :data:`WORKERS_VARIABLE` is set to anything but a whole number >= 1.

    """
    import multiprocessing

    cap = _worker_cap()
    if jobs < 2 or not sys.platform.startswith("linux") or multiprocessing.parent_process() is not None:
        return 1
    return max(1, min(jobs, available_cores(), cap or jobs))


def _draw(index: int) -> list[Path]:
    job = _JOBS[index]
    return job.function(*job.args)


def _load_figure_modules() -> None:
    """Import matplotlib and the 3D axes and build the mathtext grammar before forking, for every worker at once."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    from matplotlib.mathtext import MathTextParser
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401

    MathTextParser("path").parse(r"$\phi$")  # the parser's grammar is built once per process, on first use


def draw_jobs(jobs: Sequence[FigureJob]) -> list[list[Path]]:
    """Draw ``jobs`` (over the cores when :func:`figure_workers` allows) and return each job's paths, in order.

    Raises:
        Exception: The first failing job's exception (in job order), after the others have finished.

    """
    jobs = list(jobs)
    workers = figure_workers(len(jobs))
    if workers <= 1:
        return [job.function(*job.args) for job in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    global _JOBS
    _load_figure_modules()
    _JOBS = jobs
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork")) as pool:
            order = sorted(range(len(jobs)), key=lambda i: -jobs[i].weight)
            futures = {i: pool.submit(_draw, i) for i in order}
            return [futures[i].result() for i in range(len(jobs))]
    finally:
        _JOBS = []

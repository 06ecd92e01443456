"""Reproduce the thesis in one command: ``iicontrol reproduce`` / ``make reproduce``.

Runs every shipped scenario (discovered with
:func:`~iicontrol.scenarios.registry.scenario_names`, filtered by chapter: the
``[scenario] chapter`` key, else the ``chN-`` name prefix), each with its own
runner, into ``out/<scenario>/``, then writes

- ``out/summary.csv`` and ``out/summary.md``: one row per run (scenario, variant,
  status, key metrics, ``wall_s`` = the scenario's wall time);
- ``out/provenance.json``: package version, git commit, machine, library versions;
- ``out/errors.txt``: tracebacks of scenarios that could not run (only if any);
- ``out/report.html``: :func:`iicontrol.report.build_report`.

**Skipping.** Each finished scenario directory gets ``fingerprint.json``: a
SHA-256 of its resolved, validated configurations (every variant, after the
``--set`` overrides), the time-series format, the package version and the git
commit. A scenario whose fingerprint is unchanged is not rerun (``force=True``
reruns it); uncommitted code changes do not change the fingerprint. What is reused
is checked first (:func:`reuse_problem`): every file as its marker lists it (size,
SHA-256), ``summary.json`` and each ``metrics.json`` parse as JSON objects, every
Parquet file reads with the rows and columns it was written with, and the
fingerprint's package version is this one; anything else is rerun.

**The tree.** ``out`` is held by one reproduction at a time (a second one is refused) and
marked as a reproduction tree (docs/run-directories.md); each scenario directory is a run
directory published whole by its runner; files the user put in ``out`` are left alone.

**Failures.** A diverging simulation is a result (status ``diverged``). A scenario
that cannot run at all (bad configuration, a runner error) is recorded with status
``error`` and the others carry on; :attr:`ReproduceOutcome.failed` lists them.

**Parallelism.** ``jobs > 1`` runs scenarios in a process pool (``spawn``), each
worker limited to ``cores // jobs`` numba threads; results do not depend on it
(every random signal is keyed by the element's seed). The compiled kernels already use every core for a batch, so the
default is 1.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import rundir
from ..errors import ConfigError, UnknownNameError
from ..io import atomic_file, write_json
from ..report.claims import evaluate_claims
from ..report.collect import chapter_of, collect_outputs
from ..report.each_tuned import doubled_outputs
from ..report.provenance import collect_provenance, git_commit, package_version
from ..report.summary import summary_markdown, summary_rows, write_summary_csv, write_summary_md
from ..scenarios.registry import load_scenario, scenario_names
from ..sim.result import TIMESERIES_FORMATS
from .animations import animate_reproduction
from .common import ProgressFactory
from .registry import run_scenario

CHAPTERS = (5, 6, 7, 8)
"""Thesis chapters with shipped scenarios."""

FINGERPRINT_FILE = "fingerprint.json"
WORK_SHARE = 0.8
"""Share of a scenario's progress given to its runner's steps (the rest: writing outputs and figures)."""
MAX_JOBS = 64

EventHook = Callable[[str], None]


@dataclass
class ScenarioRun:
    """What happened to one scenario.

    Attributes:
        name: Scenario name.
        chapter: Thesis chapter.
        variants: Its variants (the progress weight).
        fingerprint: SHA-256 of configuration, version and commit (None if it could not be computed).
        state: ``ran``, ``cached`` (fingerprint unchanged, not rerun) or ``error``.
        wall_s: Wall time of the run, seconds (for ``cached``: of the run that produced the outputs).
        error: One-line reason for ``error``.
        traceback: Full traceback for ``error``.

    """

    name: str
    chapter: int | None
    variants: list[str] = field(default_factory=list)
    fingerprint: str | None = None
    state: str = "pending"
    wall_s: float | None = None
    error: str | None = None
    traceback: str | None = None


@dataclass
class ReproduceOutcome:
    """Result of :func:`reproduce`.

    Attributes:
        out: Output directory.
        runs: One entry per selected scenario, in run order.
        rows: Rows of ``summary.csv``.
        report: Path of ``report.html`` (None when not built).
        wall_s: Total wall time, seconds.

    """

    out: Path
    runs: list[ScenarioRun]
    rows: list[dict[str, Any]]
    report: Path | None
    wall_s: float

    @property
    def failed(self) -> list[ScenarioRun]:
        """Scenarios that could not run."""
        return [r for r in self.runs if r.state == "error"]


# --------------------------------------------------------------------------- selection
def parse_chapters(value: str | Sequence[int] | None) -> list[int] | None:
    """``"5,6"`` or ``[5, 6]`` -> ``[5, 6]``; None means every chapter.

    Raises:
        ConfigError: For a value that is not a comma-separated list of chapters 5 to 8.

    """
    if value is None:
        return None
    items = [p.strip() for p in value.split(",")] if isinstance(value, str) else list(value)
    allowed = ", ".join(map(str, CHAPTERS))
    chapters: list[int] = []
    for item in items:
        if item == "":
            continue
        try:
            number = int(item)
        except (TypeError, ValueError):
            raise ConfigError(f"--chapters: {item!r} is not a chapter number; allowed: {allowed}") from None
        if number not in CHAPTERS:
            raise ConfigError(
                f"--chapters: chapter {number} has no scenarios; allowed: {allowed} (comma-separated)"
            )
        if number not in chapters:
            chapters.append(number)
    if not chapters:
        raise ConfigError(f"--chapters: no chapter given; allowed: {allowed} (comma-separated)")
    return sorted(chapters)


def scenario_chapter(name: str) -> int | None:
    """Chapter of a shipped scenario (``[scenario] chapter``, else its ``chN-`` prefix or thesis section)."""
    return chapter_of(name, load_scenario(name).meta)


def select_scenarios(
    chapters: Sequence[int] | None = None, names: Sequence[str] | None = None
) -> list[tuple[str, int | None]]:
    """Shipped scenarios to run, as ``(name, chapter)`` in chapter then name order.

    Args:
        chapters: Keep scenarios of these chapters (None: all).
        names: Keep only these scenarios (validated against the shipped names).

    Raises:
        UnknownNameError: For a name that is not a shipped scenario.

    """
    shipped = scenario_names()
    if names:
        unknown = [n for n in names if n not in shipped]
        if unknown:
            raise UnknownNameError(
                f"--scenario: unknown scenario {unknown[0]!r}; allowed: {', '.join(shipped)}"
            )
        shipped = [n for n in shipped if n in names]
    picked = [(n, scenario_chapter(n)) for n in shipped]
    if chapters is not None:
        picked = [(n, c) for n, c in picked if c in chapters]
    return sorted(picked, key=lambda nc: (nc[1] if nc[1] is not None else 99, nc[0]))


# --------------------------------------------------------------------------- fingerprints
def _plain_config(scn: Any, variant: str, overrides: Mapping[str, Any]) -> Any:
    try:
        cfg = scn.validate(variant, dict(overrides))
    except Exception:  # noqa: BLE001 - the run itself reports the problem; fingerprint the raw resolution
        return {"unvalidated": scn.resolve(variant, dict(overrides))}
    dump = getattr(cfg, "model_dump", None)
    return dump(mode="json") if callable(dump) else cfg


def scenario_fingerprint(name: str, overrides: Mapping[str, Any], fmt: str) -> tuple[str, list[str]]:
    """SHA-256 of a scenario's resolved configurations, format, package version and git commit.

    Returns:
        The hex digest and the scenario's variant names.

    """
    scn = load_scenario(name)
    variants = scn.variant_names()
    payload = {
        "scenario": name,
        "runner": scn.runner,
        "configs": {v: _plain_config(scn, v, overrides) for v in variants},
        "overrides": dict(overrides),
        "format": fmt,
        "package_version": package_version(),
        "git_commit": git_commit(),
    }
    text = json.dumps(payload, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest(), variants


def read_fingerprint(directory: Path) -> dict[str, Any]:
    """Content of ``directory/fingerprint.json`` (``{}`` if absent or unreadable)."""
    try:
        data = json.loads((directory / FINGERPRINT_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def reuse_problem(directory: Path, digest: str) -> str | None:
    """Why the outputs in ``directory`` cannot be reused for fingerprint ``digest`` (None: they can).

    Checks the fingerprint and its package version, the marker's file list (size and SHA-256 of every file),
    that ``summary.json`` and every ``metrics.json`` parse as JSON objects, and that every Parquet file reads
    with the rows and columns it was written with.
    """
    if not directory.is_dir():
        return "no outputs yet"
    fingerprint = read_fingerprint(directory)
    if fingerprint.get("fingerprint") != digest:
        return "inputs changed" if fingerprint else "no fingerprint"
    if fingerprint.get("package_version") != package_version():
        return f"written by iicontrol {fingerprint.get('package_version')}, this is {package_version()}"
    return rundir.run_problem(directory)


# --------------------------------------------------------------------------- running
def _run_one(
    name: str, out_dir: str, overrides: dict[str, Any], fmt: str, progress: ProgressFactory | None = None
) -> tuple[float, str | None, str | None]:
    """Run one scenario into ``out_dir``; returns (wall seconds, error line or None, traceback or None)."""
    start = time.perf_counter()
    try:
        run_scenario(name, overrides=overrides, out=out_dir, fmt=fmt, progress=progress)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the others
        line = (str(exc).strip().splitlines() or [""])[0]
        return time.perf_counter() - start, f"{type(exc).__name__}: {line}", traceback.format_exc()
    return time.perf_counter() - start, None, None


def _worker_init(threads: int) -> None:
    """Give a worker process its share of the cores for the kernels' parallel loops.

    ``numba.set_num_threads``, not the ``NUMBA_NUM_THREADS`` variable: numba rereads its environment
    whenever it compiles, and a variable changed after its thread pool started makes the first
    compilation fail (a worker compiles when the kernel cache is empty). The numbers do not depend
    on the thread count.
    """
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


class _Bar:
    """The reproduce progress bar (rich, on stderr) or a silent stand-in; units are runs (variants)."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.progress = None
        self.task = 0
        if enabled:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            self.progress = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(),
                TextColumn("{task.completed:.0f}/{task.total:.0f} runs"), TextColumn("elapsed"),
                TimeElapsedColumn(), TextColumn("remaining"), TimeRemainingColumn(),
                console=Console(stderr=True),
            )  # fmt: skip
            self.task = self.progress.add_task("reproduce", total=max(total, 1))

    def __enter__(self) -> _Bar:
        if self.progress is not None:
            self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.stop()

    def show(self, description: str | None = None, completed: float | None = None) -> None:
        if self.progress is not None:
            kwargs: dict[str, Any] = {}
            if description is not None:
                kwargs["description"] = description
            if completed is not None:
                kwargs["completed"] = completed
            self.progress.update(self.task, **kwargs)


class _RunnerProgress:
    """The progress factory given to a runner (:data:`~iicontrol.experiments.common.ProgressFactory`).

    The runner's own bar moves the reproduce bar instead of drawing a second one.
    """

    def __init__(self, bar: _Bar, scenario: str, base: float, weight: float) -> None:
        self.bar, self.scenario, self.base, self.weight = bar, scenario, base, weight
        self.total, self.done = 1.0, 0.0

    def __call__(self, description: str, total: int) -> _RunnerProgress:
        self.total = float(max(total, 1))
        self.done = 0.0
        return self

    def __enter__(self) -> _RunnerProgress:
        return self

    def __exit__(self, *exc: object) -> bool:
        return False

    def add_task(self, description: str = "", total: float | None = None, **_: Any) -> int:
        if total:
            self.total = float(total)
        self._push(description)
        return 0

    def update(self, task_id: int = 0, *, description: str | None = None, total: float | None = None,
               completed: float | None = None, advance: float | None = None, **_: Any) -> None:  # fmt: skip
        if total:
            self.total = float(total)
        if completed is not None:
            self.done = float(completed)
        if advance:
            self.done += float(advance)
        self._push(description)

    def advance(self, task_id: int = 0, advance: float = 1) -> None:
        self.done += float(advance)
        self._push(None)

    def _push(self, description: str | None) -> None:
        text = None
        if description:
            text = (
                description if description.startswith(self.scenario) else f"{self.scenario} / {description}"
            )
        frac = min(max(self.done / self.total, 0.0), 1.0)
        if frac >= 1.0:
            text = f"{self.scenario}: writing outputs and figures"
        # the runner's own steps fill WORK_SHARE of the scenario; writing its outputs, the rest
        self.bar.show(text, self.base + self.weight * WORK_SHARE * frac)


def reproduce(
    out: str | Path = "out",
    *,
    chapters: str | Sequence[int] | None = None,
    scenarios: Sequence[str] | None = None,
    jobs: int = 1,
    force: bool = False,
    overrides: Mapping[str, Any] | None = None,
    fmt: str = "parquet",
    progress: bool = False,
    report: bool = True,
    on_event: EventHook | None = None,
    tune_budget: int | None = None,
) -> ReproduceOutcome:
    """Run every selected scenario into ``out`` and write the summaries and the report.

    Args:
        out: Output directory (created).
        chapters: Chapters to run (``"5,6"`` or a list; None: all of 5 to 8).
        scenarios: Only these shipped scenarios (None: all of the chapters).
        jobs: Scenarios run at once (process pool when > 1).
        force: Rerun scenarios whose fingerprint is unchanged.
        overrides: Dotted ``--set`` overrides applied to every scenario (e.g. ``{"sim.duration": 1.0}``).
        fmt: Time-series format (``parquet``, ``csv``, ``mat``).
        progress: Draw a progress bar on stderr (scenario / variant, runs done, elapsed, remaining).
        report: Build ``out/report.html``.
        on_event: Called with one line per scenario started, finished, reused or failed.
        tune_budget: Candidates per controller of the each-tuned step (chapters 5-7,
            :mod:`~iicontrol.experiments.tuning`); None or 0: no tuning; skipped with ``overrides``.

    Returns:
        A :class:`ReproduceOutcome`.

    Raises:
        ConfigError: For bad chapters, job count, format, scenario name, or an unwritable ``out``.

    """
    t0 = time.perf_counter()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= MAX_JOBS:
        raise ConfigError(f"--jobs: must be an integer from 1 to {MAX_JOBS}, got {jobs!r}")
    if fmt not in TIMESERIES_FORMATS:
        raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
    selected = select_scenarios(parse_chapters(chapters), scenarios)
    overrides = dict(overrides or {})
    emit = on_event or (lambda _line: None)
    with rundir.claim_directory(out, "reproduce"):
        return _reproduce(
            Path(out), selected, jobs=jobs, force=force, overrides=overrides, fmt=fmt, progress=progress,
            report=report, emit=emit, chapters=chapters, t0=t0, tune_budget=tune_budget,
        )  # fmt: skip


def _reproduce(
    out: Path, selected: list[tuple[str, int | None]], *, jobs: int, force: bool, overrides: dict[str, Any],
    fmt: str, progress: bool, report: bool, emit: EventHook, chapters: Any, t0: float, tune_budget: int | None = None,
) -> ReproduceOutcome:  # fmt: skip

    runs: list[ScenarioRun] = []
    todo: list[ScenarioRun] = []
    for name, chapter in selected:
        run = ScenarioRun(name, chapter)
        try:
            run.fingerprint, run.variants = scenario_fingerprint(name, overrides, fmt)
        except Exception as exc:  # noqa: BLE001 - an unloadable scenario file is that scenario's error
            run.state, run.error, run.traceback = (
                "error",
                f"{type(exc).__name__}: {exc}",
                traceback.format_exc(),
            )
            emit(f"{name}: error: {run.error}")
        runs.append(run)
        if run.state == "error":
            continue
        problem = "rerun asked for" if force else reuse_problem(out / name, run.fingerprint or "")
        if problem is None:
            run.state, run.wall_s = "cached", read_fingerprint(out / name).get("wall_s")
            emit(f"{name}: unchanged since the last run (fingerprint {(run.fingerprint or '')[:12]}), not rerun")
        else:
            if (out / name).exists() and problem not in ("inputs changed", "no fingerprint", "rerun asked for"):
                emit(f"{name}: earlier outputs not reused: {problem}")
            todo.append(run)

    total = sum(max(len(r.variants), 1) for r in runs)
    done = float(sum(max(len(r.variants), 1) for r in runs if r.state != "pending"))
    with _Bar(progress, total) as bar:
        bar.show("reproduce", done)
        if jobs == 1 or len(todo) <= 1:
            _run_serial(todo, out, overrides, fmt, bar, done, emit)
        else:
            _run_parallel(todo, out, overrides, fmt, bar, done, emit, jobs)
    if tune_budget and overrides:
        emit("each tuned: skipped (it tunes the shipped scenarios as they are; --set overrides were given)")
    elif tune_budget:
        from .tuning import run_each_tuned

        run_each_tuned(out, budget=tune_budget, chapters=sorted({c for _, c in selected if c}), emit=emit, fmt=fmt)
    wall = time.perf_counter() - t0
    return _finish(out, runs, wall, jobs=jobs, overrides=overrides, report=report, chapters=chapters)


def _record(
    run: ScenarioRun, out: Path, result: tuple[float, str | None, str | None], emit: EventHook
) -> None:
    run.wall_s, run.error, run.traceback = result
    if run.error is None:
        run.state = "ran"
        with rundir.DirectoryLock(out / run.name, wait=True):
            write_json(
                out / run.name / FINGERPRINT_FILE,
                {
                    "fingerprint": run.fingerprint,
                    "scenario": run.name,
                    "variants": run.variants,
                    "package_version": package_version(),
                    "git_commit": git_commit(),
                    "wall_s": run.wall_s,
                },
            )
        emit(f"{run.name}: done in {run.wall_s:.1f} s ({_plural(len(run.variants), 'variant')})")
    else:
        run.state = "error"
        emit(f"{run.name}: error after {run.wall_s:.1f} s: {run.error}")


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _clear_fingerprint(out: Path, name: str) -> None:
    if rundir.read_marker(out / name) is None:
        return  # not a directory written with a file list: never touched here
    with rundir.DirectoryLock(out / name, wait=True):
        (out / name / FINGERPRINT_FILE).unlink(missing_ok=True)


def _run_serial(
    todo: list[ScenarioRun],
    out: Path,
    overrides: dict[str, Any],
    fmt: str,
    bar: _Bar,
    done: float,
    emit: EventHook,
) -> None:
    for run in todo:
        weight = float(max(len(run.variants), 1))
        _clear_fingerprint(out, run.name)
        emit(f"{run.name}: running {_plural(len(run.variants), 'variant')}")
        bar.show(run.name, done)
        progress = _RunnerProgress(bar, run.name, done, weight) if bar.progress is not None else None
        result = _run_one(run.name, str(out / run.name), overrides, fmt, progress)
        _record(run, out, result, emit)
        done += weight
        bar.show(None, done)


def _run_parallel(
    todo: list[ScenarioRun], out: Path, overrides: dict[str, Any], fmt: str, bar: _Bar, done: float,
    emit: EventHook, jobs: int,
) -> None:  # fmt: skip
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    todo = sorted(todo, key=lambda r: -(read_fingerprint(out / r.name).get("wall_s") or 0.0))
    cores = os.cpu_count() or 1
    workers = min(jobs, len(todo))
    running: set[str] = set()
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(max(1, cores // workers),),
    ) as pool:
        futures = {}
        for run in todo:
            _clear_fingerprint(out, run.name)
            futures[pool.submit(_run_one, run.name, str(out / run.name), overrides, fmt)] = run
            running.add(run.name)
        emit(f"running {len(todo)} scenarios in {workers} processes")
        bar.show("running: " + ", ".join(sorted(running)[:3]), done)
        for future in as_completed(futures):
            run = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died (e.g. out of memory)
                result = (0.0, f"{type(exc).__name__}: {exc}", traceback.format_exc())
            _record(run, out, result, emit)
            running.discard(run.name)
            done += float(max(len(run.variants), 1))
            bar.show("running: " + ", ".join(sorted(running)[:3]) if running else "finishing", done)


def _finish(
    out: Path, runs: list[ScenarioRun], wall: float, *, jobs: int, overrides: dict[str, Any], report: bool,
    chapters: Any,
) -> ReproduceOutcome:  # fmt: skip
    animate_reproduction(out, [r.name for r in runs if r.state != "error"])  # ch5-nominal/, ch5-offset/flight.gif
    outputs = collect_outputs(out)
    info: dict[str, dict[str, Any]] = {
        r.name: {"chapter": r.chapter, "wall_s": r.wall_s, "cached": r.state == "cached", "error": r.error}
        for r in runs
    }
    for o in outputs:  # earlier outputs under out/ that this run did not select
        if o.name not in info:
            fp = read_fingerprint(o.path)
            info[o.name] = {"chapter": o.chapter, "wall_s": fp.get("wall_s"), "cached": True, "error": None}
    rows = summary_rows(outputs, info)
    provenance = collect_provenance(
        wall_s=round(wall, 3),
        jobs=jobs,
        chapters=str(chapters) if chapters is not None else "5,6,7,8",
        scenarios=[r.name for r in runs],
        overrides={k: str(v) for k, v in overrides.items()},
        reran=[r.name for r in runs if r.state == "ran"],
        cached=[r.name for r in runs if r.state == "cached"],
        failed=[r.name for r in runs if r.state == "error"],
    )
    write_json(out / "provenance.json", provenance)
    write_summary_csv(out / "summary.csv", rows)
    claims = evaluate_claims(outputs, checks=doubled_outputs(out))
    write_summary_md(out / "summary.md", summary_markdown(rows, provenance=provenance, claims=claims))
    errors = [r for r in runs if r.state == "error"]
    if errors:
        with atomic_file(out / "errors.txt") as fh:
            for r in errors:
                fh.write(f"== {r.name}: {r.error}\n{r.traceback or ''}\n")
    else:
        (out / "errors.txt").unlink(missing_ok=True)
    path = None
    if report:
        from ..report.builder import build_report

        path = build_report(out)
    return ReproduceOutcome(out=out, runs=runs, rows=rows, report=path, wall_s=wall)

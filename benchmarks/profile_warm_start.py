"""Where the warm start of ``iicontrol run`` goes: interpreter, imports, kernel cache load, simulation, files, figures.

Writes ``benchmarks/results/warm_start_profile.json``. The command profiled is the warm-start case
of ``bench_engine.py``: ``iicontrol run ch5-nominal --set sim.duration=1 --variant ii --out DIR`` on a
warm compiled-kernel cache (a fresh ``DIR`` each time).

How it is measured:

- ``process_wall_s``: median of ``--repeats`` whole CLI processes (figures drawn as the CLI draws them,
  over the cores), with the CPU seconds of each (``process_cpu_s``, the figure workers included);
- ``interpreter_s``: median wall of ``python -c pass``;
- the phases: one instrumented process (``--child``) runs the same command through
  :func:`iicontrol.cli.main` with ``-X importtime``, wrapping the functions of each phase in timers and
  drawing the figures one after another (so that each figure's PNG and SVG can be timed); the
  imports a phase triggers are taken out of its own time (``imports_s``) and summed by top-level
  package in ``imports_by_package_s`` (``-X importtime`` self times, so they include its small
  overhead);
- ``kernel_cache_load_s``: the first kernel call (which loads the compiled kernels from the cache)
  minus the same call repeated in that process (``simulation_s``).

The machine is shared: the load average is recorded before and after.

Usage::

    python benchmarks/profile_warm_start.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from machine import load_average, machine_info  # noqa: E402

SCENARIO_ARGS = ["run", "ch5-nominal", "--set", "sim.duration=1", "--variant", "ii"]
MARK = "@@phase"


def _mark(event: str, name: str) -> None:
    print(f"{MARK} {event} {time.perf_counter():.9f} {name}", file=sys.stderr, flush=True)


def _timed(name_of, function):
    """Wrap ``function`` so that each call is one phase named ``name_of(*args, **kwargs)``."""

    def wrapper(*args, **kwargs):
        name = name_of(*args, **kwargs)
        _mark("start", name)
        try:
            return function(*args, **kwargs)
        finally:
            _mark("end", name)

    return wrapper


def _child(out: Path, record: Path) -> None:
    """Run the CLI once with every phase wrapped in a timer; write the kernel timings to ``record``."""
    _mark("start", "import iicontrol.cli")
    import iicontrol.cli as cli

    _mark("end", "import iicontrol.cli")
    _mark("start", "profiler: the imports the command makes on demand")
    import iicontrol.experiments.common as common
    import iicontrol.experiments.variants as variants
    import iicontrol.plots._parallel as parallel
    import iicontrol.quadrotor.simulate as simulate
    import iicontrol.sim.result as result
    from iicontrol.cli import run as cli_run

    kernel_walls: list[float] = []
    run_kernel = simulate.run_kernel

    def recorded_kernel(*args, **kwargs):
        out = run_kernel(*args, **kwargs)
        kernel_walls.append(out.wall_seconds)
        return out

    import iicontrol.quadrotor.kernel as kernel

    simulate.run_kernel = _timed(lambda *a, **k: "simulate: run_kernel", recorded_kernel)
    for name in ("run_batch", "run_batch_serial"):
        setattr(kernel, name, _timed(lambda *a, **k: "kernel call", getattr(kernel, name)))
    variants.validate_variants = _timed(lambda *a, **k: "validate", variants.validate_variants)
    variants.simulate_configs = _timed(lambda *a, **k: "simulate (run_kernel and columns)", variants.simulate_configs)
    variants.write_variant_outputs = _timed(lambda *a, **k: "write run directory", variants.write_variant_outputs)
    import iicontrol.rundir as rundir

    for name in ("describe_files", "write_marker", "publish"):
        setattr(rundir, name, _timed(lambda *a, _n=name, **k: f"run marker: {_n}", getattr(rundir, name)))
    result.write_config_toml = _timed(lambda *a, **k: "data: config.toml", result.write_config_toml)
    result.write_timeseries = _timed(lambda *a, **k: "data: timeseries.parquet", result.write_timeseries)
    result.write_json = _timed(lambda *a, **k: "data: metrics.json", result.write_json)
    common.write_json = _timed(lambda path, *a, **k: f"data: {path.name}", common.write_json)
    cli_run.print_summary = _timed(lambda *a, **k: "print summary", cli_run.print_summary)
    parallel.figure_workers = lambda jobs: 1  # one after another, so that each figure is timed on its own

    import iicontrol.plots.sets as sets

    def figure_name(runs, path_stem, title):
        folder = path_stem.parent.parent
        return f"figure: {folder.name if (folder / 'config.toml').is_file() else 'comparison'}/{path_stem.name}"

    for stem, function in list(sets.FIGURES.items()):
        sets.FIGURES[stem] = _timed(figure_name, function)

    import matplotlib.figure

    savefig = matplotlib.figure.Figure.savefig

    def timed_savefig(self, fname, *args, format=None, **kwargs):  # noqa: A002 - matplotlib's keyword
        _mark("start", f"savefig {format}")
        try:
            return savefig(self, fname, *args, format=format, **kwargs)
        finally:
            _mark("end", f"savefig {format}")

    matplotlib.figure.Figure.savefig = timed_savefig
    import matplotlib.layout_engine as layout

    engine = layout.ConstrainedLayoutEngine
    engine.execute = _timed(lambda *a, **k: "figure layout", engine.execute)
    _mark("end", "profiler: the imports the command makes on demand")
    _mark("start", "cli main")
    code = cli.main(["run", *SCENARIO_ARGS[1:], "--out", str(out)])
    _mark("end", "cli main")
    if code != 0:
        raise SystemExit(code)
    from iicontrol import api

    cfg = api.make_config("ch5-nominal", "ii", sim__duration=1.0)
    again = min(run_kernel([cfg], keep_timeseries=True).wall_seconds for _ in range(5))
    record.write_text(json.dumps({"kernel_first_s": kernel_walls[0], "simulation_s": again}))


def _parse(stderr: str) -> tuple[list[dict], dict[str, float]]:
    """Phases (wall, own imports, parent) and import self time by top-level package from the child's stderr."""
    stack: list[dict] = []
    phases: list[dict] = []
    packages: dict[str, float] = defaultdict(float)
    for line in stderr.splitlines():
        if line.startswith(MARK):
            _, event, stamp, name = line.split(" ", 3)
            if event == "start":
                parent = stack[-1] if stack else None
                phase = {
                    "name": name, "start": float(stamp), "imports_s": 0.0,
                    "parent": parent["name"] if parent else None, "parent_index": parent["index"] if parent else None,
                    "index": len(phases),
                }  # fmt: skip
                stack.append(phase)
                phases.append(phase)
            else:
                phase = stack.pop()
                phase["wall_s"] = float(stamp) - phase["start"]
        elif line.startswith("import time:") and "|" in line and "self [us]" not in line:
            self_us, _, name = line.removeprefix("import time:").split("|")
            seconds = int(self_us) * 1e-6
            packages[name.strip().split(".")[0]] += seconds
            if stack:
                stack[-1]["imports_s"] += seconds
    for phase in phases:
        phase.pop("start")
    return phases, dict(packages)


def _wall(cmd: list[str], env: dict, cpu: list[float] | None = None) -> float:
    """Wall seconds of one run of ``cmd``; its CPU seconds (with its workers') are appended to ``cpu``."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if cpu is not None:
        cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return wall


def profile(repeats: int) -> dict:
    """Measure the warm start and break it down (see the module docstring)."""
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "nbcache-warm-start"))
    machine = machine_info()
    with tempfile.TemporaryDirectory(prefix="iicontrol-warm-") as tmp:
        root = Path(tmp)
        if repeats:  # one run first, so that the file cache is warm
            _wall([sys.executable, "-m", "iicontrol.cli", *SCENARIO_ARGS, "--out", str(root / "first")], env)
        cpu: list[float] = []
        walls = [
            _wall([sys.executable, "-m", "iicontrol.cli", *SCENARIO_ARGS, "--out", str(root / f"w{k}")], env, cpu)
            for k in range(repeats)
        ]
        interpreter = statistics.median(_wall([sys.executable, "-c", "pass"], env) for _ in range(max(repeats, 1)))
        record = root / "kernel.json"
        t0 = time.perf_counter()
        child = subprocess.run(
            [sys.executable, "-X", "importtime", str(Path(__file__).resolve()), "--child", str(root / "p"),
             str(record)],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
        child_wall = time.perf_counter() - t0
        kernel = json.loads(record.read_text())
    phases, packages = _parse(child.stderr)
    children: dict[int, float] = defaultdict(float)
    for p in phases:
        if p["parent_index"] is not None:
            children[p["parent_index"]] += p["wall_s"]
    for i, p in enumerate(phases):
        p["self_s"] = p["wall_s"] - children[i] - p["imports_s"]

    def category(p: dict) -> str:
        """The part of the breakdown a phase's own time goes to (its nearest categorised ancestor's)."""
        while p is not None:
            name = p["name"]
            if name == "import iicontrol.cli":
                return "imports_at_start"
            if name.startswith("profiler: "):
                return "profiler"
            if name == "kernel call":
                return "kernel_cache_load_and_simulation"
            if name.startswith("savefig "):
                return f"figures_{name.split()[1]}"
            if name == "figure layout":
                return "figures_layout"
            if name.startswith("figure: "):
                return "figures_build"
            if name.startswith("data: "):
                return "data_files"
            if name.startswith("run marker: "):
                return "run_marker_and_publish"
            if name.startswith("simulate"):
                return "simulate_setup_and_columns"
            if name in ("validate", "print summary"):
                return name.replace(" ", "_")
            p = phases[p["parent_index"]] if p["parent_index"] is not None else None
        return "other"

    command = [p for p in phases if p["parent_index"] is None and p["name"] != "kernel call"]  # not the repeats
    inside = {p["index"] for p in command}
    for p in phases:
        if p["parent_index"] in inside:
            inside.add(p["index"])
    own: dict[str, float] = defaultdict(float)
    imports: dict[str, float] = defaultdict(float)
    for p in phases:
        if p["index"] in inside:
            own[category(p)] += p["self_s"]
            imports[category(p)] += p["imports_s"]
    cache_load = own.pop("kernel_cache_load_and_simulation") - kernel["simulation_s"]
    parts = {"interpreter_s": interpreter, "imports_at_start_s": own.pop("imports_at_start") + imports.pop(
        "imports_at_start", 0.0)}
    parts["imports_on_demand_s"] = sum(v for k, v in imports.items() if k != "kernel_cache_load_and_simulation")
    parts["kernel_cache_load_s"] = cache_load + imports.pop("kernel_cache_load_and_simulation", 0.0)
    parts["simulation_s"] = kernel["simulation_s"]
    for key, value in sorted(own.items()):
        parts[f"{key}_s"] = value
    parts["total_s"] = interpreter + sum(p["wall_s"] for p in command)
    where = {k: v for k, v in sorted(imports.items()) if k != "kernel_cache_load_and_simulation"}
    figures: dict[str, dict[str, float]] = {}
    for i, p in enumerate(phases):
        if p["name"].startswith("figure: "):
            inner = [q for q in phases if q["parent_index"] == i]
            entry = {"total_s": p["wall_s"], "imports_s": p["imports_s"] + sum(q["imports_s"] for q in inner)}
            for q in inner:
                entry[f"{q['name'].split()[-1]}_s"] = q["wall_s"] - q["imports_s"]
            figures[p["name"].removeprefix("figure: ")] = entry
    data = {p["name"].removeprefix("data: "): p["wall_s"] for p in phases if p["name"].startswith("data: ")}
    return {
        "command": "iicontrol " + " ".join(SCENARIO_ARGS) + " --out DIR (warm compiled-kernel cache)",
        "process_wall_s": statistics.median(walls) if walls else None,
        "process_walls_s": walls,
        "process_cpu_s": cpu,
        "warm_start_s": statistics.median(walls) - kernel["simulation_s"] if walls else None,
        "interpreter_s": interpreter,
        "instrumented": {
            "process_wall_s": child_wall,
            "note": "one process under -X importtime, figures drawn one after another; the parts below are its "
            "times (imports taken out of the phase that triggered them and counted in imports_on_demand_s, "
            "except those numba makes while loading the cached kernels, counted in kernel_cache_load_s); "
            "profiler_s is the profiler's own patching; other_s is the rest of the command (scenario loading "
            "and validation, staging and publishing the folder, typer)",
            "parts_s": parts,
            "imports_on_demand_by_phase_s": where,
            "data_files_s": data,
            "figures_s": figures,
            "imports_by_package_s": dict(sorted(packages.items(), key=lambda kv: -kv[1])[:20]),
            "phases": [
                {k: p[k] for k in ("name", "parent", "wall_s", "imports_s")} for p in phases
            ],
        },
        "machine": {**machine, "load_average_end": load_average()},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="whole CLI processes timed (0: the breakdown only)")
    ap.add_argument("--output", type=Path, default=HERE / "results" / "warm_start_profile.json")
    ap.add_argument("--child", nargs=2, type=Path, metavar=("OUT", "RECORD"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        _child(*a.child)
        return
    report = profile(a.repeats)
    from iicontrol.io import write_json

    write_json(a.output, report)
    print(json.dumps({k: report[k] for k in ("process_wall_s", "warm_start_s", "interpreter_s")}, indent=2))
    print(json.dumps(report["instrumented"]["parts_s"], indent=2))


if __name__ == "__main__":
    main()

"""Compile-time profile of a cold ``iicontrol run ch5-nominal``: which kernels numba compiles and for how long.

A fresh subprocess with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary
folder) runs ``iicontrol run ch5-nominal --out <tmp>`` with a listener on numba's
``numba:compile`` and ``numba:run_pass`` events. Compilations nest (a kernel's type inference
compiles its callees): a function's exclusive time is its compile event's duration minus the
compile events nested in it, a pass's exclusive time its duration minus every event nested in it.
Recorded per compiled function: inclusive and exclusive seconds, its signatures and its three
costliest passes; per pass (``native_lowering`` is LLVM optimisation and code generation,
``nopython_type_inference`` typing, ``inline_inlinables`` numba's IR inlining of
``inline="always"`` callees): exclusive seconds summed over the functions. Numba links every
callee into each caller's LLVM module, so a caller's ``native_lowering`` includes optimising and
emitting its whole call tree again. A kernel called from Python is saved to the cache after its
compile event ends, so that save counts in the process time only.

Writes ``results/compile_profile.json``: totals (top-level compile seconds, wall and CPU; the
whole child process's wall and CPU seconds measured from outside), the outermost compiled
functions, the top functions, the passes, the machine and the load average before and after
(the machine is shared: other processes lengthen every wall-clock number; CPU seconds less so).

::

    .venv/bin/python benchmarks/profile_compile.py                 # 1-3 minutes on 2 cores
    .venv/bin/python benchmarks/profile_compile.py --out other.json --repeats 2
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
COMMAND = ["run", "ch5-nominal"]


def _child(record: str, argv: list[str]) -> None:
    """Run the command line ``argv`` in this process with the event listener; write the record at exit."""
    from numba.core import event

    # stack entries: [kind, name, key, started, nested (all events directly inside), nested compiles, passes]
    stack: list[list] = []
    functions: dict[str, dict] = {}
    passes: dict[str, float] = {}
    top_level = [0.0, 0.0]  # wall and CPU seconds of the outermost compilations

    class Recorder(event.Listener):
        def on_start(self, ev) -> None:
            if ev.kind == "numba:compile":
                func = ev.data["dispatcher"].py_func
                name = f"{func.__module__}.{func.__qualname__}"
                signature = str(tuple(str(a) for a in ev.data["args"]))
                stack.append(["compile", name, signature, time.perf_counter(), 0.0, 0.0, {}, time.process_time()])
            else:
                name = ev.data["name"].split(" [", 1)[0]
                stack.append(["pass", name, None, time.perf_counter(), 0.0, 0.0, None, None])

        def on_end(self, ev) -> None:
            kind, name, signature, started, nested, nested_compiles, own_passes, cpu_started = stack.pop()
            duration = time.perf_counter() - started
            if stack:
                stack[-1][4] += duration
            owner = next((entry for entry in reversed(stack) if entry[0] == "compile"), None)
            if kind == "compile":
                row = functions.setdefault(
                    name, {"inclusive_s": 0.0, "exclusive_s": 0.0, "signatures": [], "passes": {}}
                )
                row["inclusive_s"] += duration
                row["exclusive_s"] += duration - nested_compiles
                row["signatures"].append(signature)
                for pass_name, seconds in own_passes.items():
                    row["passes"][pass_name] = row["passes"].get(pass_name, 0.0) + seconds
                if owner is None:
                    top_level[0] += duration
                    top_level[1] += time.process_time() - cpu_started
                    row["top_level"] = True
                else:
                    owner[5] += duration
            else:
                exclusive = duration - nested
                passes[name] = passes.get(name, 0.0) + exclusive
                if owner is not None:
                    owner[6][name] = owner[6].get(name, 0.0) + exclusive

    for kind in ("numba:compile", "numba:run_pass"):
        event.register(kind, Recorder())

    def dump() -> None:
        Path(record).write_text(
            json.dumps(
                {"compile_s": top_level[0], "compile_cpu_s": top_level[1], "functions": functions, "passes": passes}
            ),
            encoding="utf-8",
        )

    sys.argv = ["iicontrol", *argv]
    from iicontrol.cli import main

    try:
        code = main()
    finally:
        dump()
    sys.exit(code)


def profile_once(python: str, extra_env: dict[str, str]) -> dict:
    """One cold run in a fresh subprocess with an empty cache; return its record and wall time."""
    with tempfile.TemporaryDirectory(prefix="iicontrol-profile-") as tmp:
        env = {**os.environ, **extra_env, "NUMBA_CACHE_DIR": str(Path(tmp) / "cache")}
        record = Path(tmp) / "record.json"
        cmd = [python, str(Path(__file__).resolve()), "--child", str(record), "--", *COMMAND, "--out", f"{tmp}/out"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise RuntimeError(f"child failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
        out = json.loads(record.read_text(encoding="utf-8"))
        out["wall_s"] = wall
        out["process_cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        out["stderr_tail"] = proc.stderr.strip().splitlines()[-2:]
        return out


def summarise(runs: list[dict], top: int) -> dict:
    """Totals (median over runs), the top functions by exclusive time and the passes, from the median run."""
    median_run = sorted(runs, key=lambda r: r["compile_s"])[len(runs) // 2]
    functions = sorted(median_run["functions"].items(), key=lambda kv: -kv[1]["exclusive_s"])
    passes = sorted(median_run["passes"].items(), key=lambda kv: -kv[1])
    return {
        "compile_s": statistics.median(r["compile_s"] for r in runs),
        "compile_cpu_s": statistics.median(r["compile_cpu_s"] for r in runs),
        "wall_s": statistics.median(r["wall_s"] for r in runs),
        "process_cpu_s": statistics.median(r["process_cpu_s"] for r in runs),
        "runs": [{k: round(r[k], 3) for k in ("compile_s", "compile_cpu_s", "wall_s", "process_cpu_s")} for r in runs],
        "n_functions_compiled": len(median_run["functions"]),
        "n_signatures_compiled": sum(len(v["signatures"]) for v in median_run["functions"].values()),
        "top_functions": [
            {
                "function": name,
                "exclusive_s": round(row["exclusive_s"], 3),
                "inclusive_s": round(row["inclusive_s"], 3),
                "signatures": len(row["signatures"]),
                "top_passes_s": {k: round(v, 3) for k, v in sorted(row["passes"].items(), key=lambda kv: -kv[1])[:3]},
            }
            for name, row in functions[:top]
        ],
        "passes": {name: round(seconds, 3) for name, seconds in passes[:15]},
        "top_level": sorted(
            (
                {"function": name, "inclusive_s": round(row["inclusive_s"], 3), "signatures": row["signatures"]}
                for name, row in median_run["functions"].items()
                if row.get("top_level")
            ),
            key=lambda r: -r["inclusive_s"],
        ),
        "cli_stderr": median_run["stderr_tail"],
    }


def main() -> None:
    """Profile the cold start and write the JSON."""
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[4:])
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=RESULTS / "compile_profile.json")
    ap.add_argument("--repeats", type=int, default=1, help="cold runs (median); each compiles everything")
    ap.add_argument("--top", type=int, default=25, help="functions listed")
    ap.add_argument("--label", default="", help="free text stored with the result (e.g. the code state)")
    args = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from machine import load_average, machine_info

    info = machine_info()
    runs = [profile_once(sys.executable, {}) for _ in range(args.repeats)]
    info["load_average_end"] = load_average()
    package = Path(importlib.util.find_spec("iicontrol").origin).parent  # the code profiled (PYTHONPATH wins)
    git = ["git", "-C", str(package)]
    commit = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    edited = subprocess.run([*git, "status", "--porcelain", "--", "."], capture_output=True, text=True).stdout.strip()
    report = {
        "command": "iicontrol " + " ".join(COMMAND) + " --out <tmp>",
        "label": args.label,
        "package": str(package),
        "commit": commit + (" (with uncommitted edits)" if edited else ""),
        "machine": info,
        **summarise(runs, args.top),
        "note": "empty numba cache per run; compile_s (compile_cpu_s: CPU seconds, less sensitive to the load): "
        "top-level numba:compile events (callees nested inside "
        "their caller's typing count once); wall_s: the whole child process seen from outside (interpreter, "
        "imports, compile, cache saves, simulation, files, figures); exclusive: duration minus nested compile "
        "and pass events. The machine is shared (see the load averages).",
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    print(
        f"compile {report['compile_s']:.1f} s ({report['compile_cpu_s']:.1f} s CPU), whole process "
        f"{report['wall_s']:.1f} s ({report['process_cpu_s']:.1f} s CPU); top:"
    )
    for row in report["top_functions"][:10]:
        excl, incl, n = row["exclusive_s"], row["inclusive_s"], row["signatures"]
        print(f"  {excl:7.2f} s excl {incl:7.2f} s incl  x{n}  {row['function']}")


if __name__ == "__main__":
    main()

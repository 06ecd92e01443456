"""iicontrol against RotorPy, measured side by side in one invocation.

RotorPy (``pip install rotorpy``) is never a dependency of iicontrol: this script creates
its own virtual environment (``benchmarks/.rotorpy-venv``, gitignored) and runs RotorPy
there through a worker subprocess (:mod:`rotorpy_worker`), alternating its ``simulate()``
(SE3 controller, Hummingbird parameters, no wind) with iicontrol's ``ch5-nominal`` / ``ii``
run (RK4, the project environment) on the same helix (radius 1 m, 0.5 rad/s, climb 0.1 m/s;
RotorPy gets it through its trajectory interface) for 30 s at ``dt = 1e-3 s`` and ``1e-2 s``.
Each case is repeated ``--repeats`` times, alternating the two simulators, and the best
run of each is compared. ``--batched`` adds RotorPy's batched simulator (it needs
``pip install torch==2.13.0`` in that environment; not for CI) at B = 100 and 1000.

Both sides keep what a user gets by default: RotorPy returns full histories; iicontrol keeps
time series for B <= 100 and metrics only above (docs/model.md#run-directories).

Usage::

    python benchmarks/compare_rotorpy.py [--repeats 2] [--batched] [--out results/compare_rotorpy.json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import venv
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from machine import load_average, machine_info  # noqa: E402

DEFAULT_VENV = HERE / ".rotorpy-venv"
TORCH = "torch==2.13.0"


def ensure_venv(path: Path, batched: bool) -> tuple[Path | None, str | None]:
    """Create the RotorPy environment if needed; returns (python, None) or (None, reason)."""
    py = path / "bin" / "python"
    if not py.exists():
        venv.EnvBuilder(with_pip=True, clear=True).create(path)
    have = subprocess.run([str(py), "-c", "import rotorpy"], capture_output=True)
    if have.returncode != 0:
        r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", "rotorpy"], capture_output=True, text=True)
        if r.returncode != 0:
            return None, "pip install rotorpy failed: " + (r.stderr or r.stdout).strip()[-2000:]
    if batched:
        have = subprocess.run([str(py), "-c", "import torch, roma"], capture_output=True)
        if have.returncode != 0:
            r = subprocess.run(
                [str(py), "-m", "pip", "install", "--quiet", TORCH, "roma"], capture_output=True, text=True
            )
            if r.returncode != 0:
                return py, f"pip install {TORCH} roma failed: " + (r.stderr or r.stdout).strip()[-2000:]
    return py, None


class RotorPy:
    """The worker subprocess in the RotorPy environment (one JSON line per request)."""

    def __init__(self, python: Path):
        self.proc = subprocess.Popen(
            [str(python), str(HERE / "rotorpy_worker.py")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.hello = json.loads(self.proc.stdout.readline())

    def ask(self, **req) -> dict:
        """Send one request and wait for its reply."""
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            return {"ok": False, "error": f"worker exited with {self.proc.wait()}"}
        return json.loads(line)

    def close(self) -> None:
        """Ask the worker to quit."""
        try:
            self.proc.stdin.write(json.dumps({"case": "quit"}) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass
        self.proc.wait(timeout=60)


def ours(batch: int, dt: float, t_final: float) -> dict:
    """iicontrol ``ch5-nominal`` / ``ii`` through the public API (configs, kernel, results)."""
    from iicontrol import api
    from iicontrol.quadrotor.simulate import metrics_from_row, run_kernel

    cfg = api.make_config("ch5-nominal", "ii", sim__dt=dt, sim__duration=t_final)
    configs = [cfg] * batch
    n_steps = int(round(t_final / dt))
    t0 = time.perf_counter()
    if batch == 1:
        res = api.simulate(cfg)
        wall = time.perf_counter() - t0
        metrics = res.metrics
        kernel_s = None
    else:
        out = run_kernel(configs)
        wall = time.perf_counter() - t0
        metrics = metrics_from_row(out.metrics[0], cfg)
        kernel_s = out.wall_seconds
    return {
        "steps": n_steps,
        "wall_seconds": wall,
        "kernel_seconds": kernel_s,
        "vehicle_steps_per_s": batch * n_steps / wall,
        "status": metrics["status"],
        "pos_err_max_20_30": metrics.get("pos_err_max_20_30"),
    }


def main() -> None:
    from iicontrol.io import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--dt", type=float, nargs="+", default=[1e-3, 1e-2])
    ap.add_argument("--batched", action="store_true", help=f"also RotorPy's batched simulator ({TORCH})")
    ap.add_argument("--batch-sizes", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--out", type=Path, default=HERE / "results" / "compare_rotorpy.json")
    a = ap.parse_args()

    report: dict = {
        "benchmark": "iicontrol ch5-nominal/ii (RK4) vs RotorPy simulate() (SE3Control, Hummingbird)",
        "trajectory": {"kind": "helix", "radius": 1.0, "omega": 0.5, "climb_rate": 0.1, "yaw": 0.0},
        "t_final": a.t_final,
        "repeats": a.repeats,
        "machine": machine_info(),
        "runs": [],
    }
    python, reason = ensure_venv(a.venv, a.batched)
    if python is None:
        report["rotorpy_error"] = reason
        write_json(a.out, report)
        print(reason, file=sys.stderr)
        raise SystemExit(1)
    ours(1, a.dt[0], 0.1)  # load the compiled kernels before timing
    rp = RotorPy(python)
    report["rotorpy"] = rp.hello
    cases = [("single", 1, dt) for dt in a.dt]
    if a.batched:
        if reason:
            report["batched_error"] = reason
        else:
            cases += [("batched", b, dt) for b in a.batch_sizes for dt in a.dt]
    try:
        for case, batch, dt in cases:
            best_ours, best_rp, rp_runs, our_runs = None, None, [], []
            for _ in range(a.repeats):
                mine = ours(batch, dt, a.t_final)
                our_runs.append(mine)
                if best_ours is None or mine["wall_seconds"] < best_ours["wall_seconds"]:
                    best_ours = mine
                if case == "single":
                    theirs = rp.ask(case="single", dt=dt, t_final=a.t_final)
                else:
                    theirs = rp.ask(case="batched", B=batch, dt=dt, t_final=a.t_final)
                rp_runs.append(theirs)
                if theirs.get("ok") and (best_rp is None or theirs["wall_seconds"] < best_rp["wall_seconds"]):
                    best_rp = theirs
                print(
                    f"{case} B={batch} dt={dt}: ours {mine['vehicle_steps_per_s']:,.0f}, "
                    f"rotorpy {theirs.get('vehicle_steps_per_s', float('nan')):,.1f} vehicle-steps/s",
                    flush=True,
                )
            run = {
                "case": case,
                "B": batch,
                "dt": dt,
                "sim_seconds": a.t_final,
                "ours_vehicle_steps_per_s": best_ours["vehicle_steps_per_s"],
                "rotorpy_vehicle_steps_per_s": best_rp["vehicle_steps_per_s"] if best_rp else None,
                "ratio": best_ours["vehicle_steps_per_s"] / best_rp["vehicle_steps_per_s"] if best_rp else None,
                "ours": our_runs,
                "rotorpy_runs": rp_runs,
            }
            report["runs"].append(run)
            write_json(a.out, report)  # keep what is finished
    finally:
        rp.close()
        report["machine"]["load_average_end"] = load_average()
        write_json(a.out, report)
    for r in report["runs"]:
        ratio = f"{r['ratio']:,.0f}x" if r["ratio"] else "n/a"
        print(f"{r['case']:8s} B={r['B']:<5d} dt={r['dt']:g}: ratio {ratio}")


if __name__ == "__main__":
    main()

"""A batch gives the same bits on one or two numba threads, on the parallel or the serial kernel, and alone.

The quadrotor engine runs a batch with the ``prange`` kernel when it has more than one element and more than
one thread, else with the serial kernel on the calling thread (``iicontrol.quadrotor.simulate.run_kernel``).
Each mode runs in its own subprocess, because numba fixes the thread pool size (``NUMBA_NUM_THREADS``) at
import:

* ``serial``: ``NUMBA_NUM_THREADS=1``, so the engine picks the serial kernel;
* ``parallel-1``: ``NUMBA_NUM_THREADS=1`` with the engine told there are two threads, so the ``prange``
  kernel runs on one thread (this exercises the parallel kernel on a one-core host too);
* ``parallel-2``: ``NUMBA_NUM_THREADS=2`` (numba allows more threads than cores), the ``prange`` kernel on
  two threads.

Every mode also runs each element alone (a batch of one). All of them must agree bit for bit, NaN payloads
included: batch elements never interact and the arithmetic does not depend on the thread count.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

DURATION = 1.0  # s: 1000 RK4 steps of 1 ms
#: (scenario, variant, overrides): controllers, observers, random uncertainty, several seeds, one divergence.
BATCH = (
    ("ch5-nominal", "ii", {}),
    ("ch5-nominal", "backstepping", {}),
    ("ch5-stability-map", "ii-literal", {}),
    ("ch7-adaptive", "ii-adaptive", {}),
    ("ch7-adaptive", "l1-adaptive", {"sim.seed": 5}),
    ("ch6-observers", "luenberger", {"sim.seed": 2}),
    # relative amplitude 10 at four times the default frequencies: leaves the stable region before 1 s
    (
        "ch5-stability-map",
        "backstepping",
        {
            "uncertainty.k_r.amplitude": 10.0,
            "uncertainty.k_r.frequency": 8.0,
            "uncertainty.I_R.amplitude": 10.0,
            "uncertainty.I_R.frequency": 12.0,
        },
    ),
)
MODES = {"serial": "1", "parallel-1": "1", "parallel-2": "2"}


def _engine_modules():
    """The public API and the kernel module whose ``run_batch`` is the parallel kernel (imports to update)."""
    from iicontrol import api
    from iicontrol.quadrotor import kernel

    return api, kernel


def _worker(mode: str, out: Path) -> None:
    """Run the batch and each element alone in this process; save columns, metrics and the kernel used."""
    import numba

    api, kernel = _engine_modules()
    if mode == "parallel-1":
        numba.get_num_threads = lambda: 2  # the engine then takes the prange kernel; the pool has one thread
    calls = {"parallel": 0}
    parallel_kernel = kernel.run_batch

    def counted(*args):
        calls["parallel"] += 1
        return parallel_kernel(*args)

    kernel.run_batch = counted
    configs = [api.make_config(s, v, **{"sim.duration": DURATION, **ov}) for s, v, ov in BATCH]
    batch = api.simulate(configs)
    batch_calls = calls["parallel"]
    alone = [api.simulate(c) for c in configs]
    arrays, metrics = {}, {}
    for label, results in (("batch", batch), ("alone", alone)):
        for i, res in enumerate(results):
            metrics[f"{label}/{i}"] = json.dumps(res.metrics, sort_keys=True)  # repr of floats: exact, NaN too
            for name, col in res.columns.items():
                arrays[f"{label}/{i}/{name}"] = np.asarray(col)
    np.savez(out, **arrays)
    info = {"threads": numba.config.NUMBA_NUM_THREADS, "parallel_calls_batch": batch_calls, "metrics": metrics}
    out.with_suffix(".json").write_text(json.dumps(info))


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[dict[str, np.ndarray], dict]]:
    tmp = tmp_path_factory.mktemp("threads")
    out = {}
    for mode, threads in MODES.items():
        path = tmp / f"{mode}.npz"
        env = {**os.environ, "NUMBA_NUM_THREADS": threads}
        proc = subprocess.run(
            [sys.executable, __file__, mode, str(path)], env=env, capture_output=True, text=True, timeout=600
        )
        assert proc.returncode == 0, proc.stderr[-4000:]
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        out[mode] = (arrays, json.loads(path.with_suffix(".json").read_text()))
    return out


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_each_mode_ran_the_kernel_it_names(runs) -> None:
    assert runs["serial"][1]["threads"] == 1 and runs["serial"][1]["parallel_calls_batch"] == 0
    assert runs["parallel-1"][1]["threads"] == 1 and runs["parallel-1"][1]["parallel_calls_batch"] == 1
    assert runs["parallel-2"][1]["threads"] == 2 and runs["parallel-2"][1]["parallel_calls_batch"] == 1


def test_batch_has_a_divergence_and_random_signals(runs) -> None:
    metrics = runs["serial"][1]["metrics"]
    statuses = [json.loads(metrics[f"batch/{i}"])["status"] for i in range(len(BATCH))]
    assert statuses[:-1] == ["ok"] * (len(BATCH) - 1) and statuses[-1] == "diverged"


@pytest.mark.parametrize("mode", ["parallel-1", "parallel-2"])
def test_parallel_kernel_matches_serial_kernel_bit_for_bit(runs, mode: str) -> None:
    ref_arrays, ref_info = runs["serial"]
    arrays, info = runs[mode]
    assert arrays.keys() == ref_arrays.keys()
    differ = [k for k in ref_arrays if not _same_bits(ref_arrays[k], arrays[k])]
    assert not differ, f"{mode} differs from the serial kernel in {differ[:10]}"
    assert info["metrics"] == ref_info["metrics"]


@pytest.mark.parametrize("mode", list(MODES))
def test_batch_equals_a_loop_of_single_runs(runs, mode: str) -> None:
    arrays, info = runs[mode]
    for i in range(len(BATCH)):
        keys = [k.split("/", 2)[2] for k in arrays if k.startswith(f"batch/{i}/")]
        assert keys
        differ = [k for k in keys if not _same_bits(arrays[f"batch/{i}/{k}"], arrays[f"alone/{i}/{k}"])]
        assert not differ, f"{mode}: element {i} in the batch differs from its run alone in {differ[:10]}"
        assert info["metrics"][f"batch/{i}"] == info["metrics"][f"alone/{i}"]


if __name__ == "__main__":
    _worker(sys.argv[1], Path(sys.argv[2]))

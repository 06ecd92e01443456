"""Golden metrics of every variant of every shipped scenario, on a short horizon.

The expected values in ``golden_metrics.json`` are the one exception to the rule that a test never checks
the code against its own earlier output: they were recorded once from version 0.1.0 *before* the redesign
(commit and date in the file's ``provenance``; ``make_golden.py`` says how), and the redesign must keep every
number (floats to 1e-12 relative, exit status and exit time exactly). Each entry replays one public-API call:
``iicontrol.api.make_config`` + ``iicontrol.api.simulate`` for the quadrotor, ``iicontrol.api.run`` for
drilling.

Drilling entries marked ``"stochastic_drilling": true`` draw K_anis / WOB from random signals whose
realisation changes when the drilling plant moves to the counter-based stream; while their recorded
``realisation`` is the old ``"numpy-generator"`` one, only their deterministic parts (reference columns and
the L1 condition (8.29), which depend on the configuration only) are compared. Entries of variants shipped
after 0.1.0 (``"added_after_baseline"``) and re-recorded stochastic entries carry the commit and date they
were recorded from.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytestmark = pytest.mark.regression

GOLDEN_PATH = Path(__file__).resolve().parent / "golden_metrics.json"
QUADROTOR_HORIZON_S = 3.0
"""Simulated time of the quadrotor entries, s (3000 RK4 steps of 1 ms)."""
DRILLING_HORIZON_M = 6.0
"""Drilled distance of the drilling entries, m (6000 steps of 1 mm; longer than both delays b, d)."""
RTOL = 1e-12
#: Metrics compared exactly (strings, exit status, exit time).
EXACT_METRICS = ("status", "diverged_at", "stable", "clipped_steps", "l1_condition_satisfied")
#: Free-text metrics that are recorded for information only (their wording may change).
TEXT_METRICS = ("diverged_reason",)
#: Parts of a stochastic drilling entry that do not depend on the random realisation.
DETERMINISTIC_DRILLING_METRICS = ("l1_condition", "l1_condition_satisfied")
DETERMINISTIC_DRILLING_COLUMNS = ("s", "H_ref", "Psi_ref")


def run_entry(entry: dict[str, Any]):
    """Run one golden entry through the public API; the only place that imports the package.

    Keep this function's imports in step with the package's public API (it must also run against the
    baseline checkout when the golden file is recorded).
    """
    from iicontrol import api

    overrides = dict(entry["overrides"])
    if entry["plant"] == "drilling":
        return api.run(entry["scenario"], entry["variant"], overrides=overrides)
    return api.simulate(api.make_config(entry["scenario"], entry["variant"], **overrides))


def _flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}/"))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _number(value: Any) -> Any:
    """JSON-safe scalar: numpy scalars to Python, non-finite floats to strings."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, list | tuple):
        return [_number(v) for v in value]
    return value


def fingerprint(result) -> dict[str, Any]:
    """Metrics (flattened) and, per time-series column, its final value and sum of absolute values."""
    columns = {}
    for name, data in result.columns.items():
        arr = np.asarray(data, dtype=np.float64)
        if arr.size:
            columns[name] = {"final": _number(float(arr[-1])), "abs_sum": _number(float(np.abs(arr).sum()))}
    return {
        "metrics": {k: _number(v) for k, v in _flatten(result.metrics).items()},
        "n_samples": int(max((np.asarray(c).size for c in result.columns.values()), default=0)),
        "columns": columns,
    }


def _as_float(value: Any) -> float:
    return float(value)  # also parses the "nan" / "inf" strings of non-finite values


def _close(expected: Any, actual: Any) -> bool:
    if isinstance(expected, bool) or expected is None or isinstance(actual, bool) or actual is None:
        return expected == actual
    if isinstance(expected, list):
        return isinstance(actual, list) and len(actual) == len(expected) and all(map(_close, expected, actual))
    if isinstance(expected, str) and expected not in ("nan", "inf", "-inf"):
        return expected == actual
    e, a = _as_float(expected), _as_float(actual)
    if math.isnan(e) or math.isnan(a):
        return math.isnan(e) and math.isnan(a)
    return e == a or math.isclose(e, a, rel_tol=RTOL, abs_tol=0.0)


def _differences(golden: dict[str, Any], actual: dict[str, Any], entry: dict[str, Any]) -> list[str]:
    partial = entry.get("stochastic_drilling", False) and entry.get("realisation") != "counter-based"
    diffs = []
    for key, want in golden["metrics"].items():
        if key in TEXT_METRICS or (partial and key not in DETERMINISTIC_DRILLING_METRICS):
            continue
        if key not in actual["metrics"]:
            diffs.append(f"metric {key}: missing (expected {want!r})")
            continue
        got = actual["metrics"][key]
        same = want == got if key in EXACT_METRICS else _close(want, got)
        if not same:
            diffs.append(f"metric {key}: expected {want!r}, got {got!r}")
    if not partial and golden["n_samples"] != actual["n_samples"]:
        diffs.append(f"samples: expected {golden['n_samples']}, got {actual['n_samples']}")
    for name, want in golden["columns"].items():
        if partial and name not in DETERMINISTIC_DRILLING_COLUMNS:
            continue
        got = actual["columns"].get(name)
        if got is None:
            diffs.append(f"column {name}: missing")
            continue
        for part in ("final", "abs_sum"):
            if not _close(want[part], got[part]):
                diffs.append(f"column {name} {part}: expected {want[part]!r}, got {got[part]!r}")
    return diffs


def _golden() -> dict[str, Any]:
    if not GOLDEN_PATH.is_file():  # make_golden.py imports this module before the file exists
        return {"provenance": {}, "entries": []}
    return json.loads(GOLDEN_PATH.read_text())


GOLDEN = _golden()
ENTRIES = GOLDEN["entries"]


@pytest.mark.parametrize("entry", ENTRIES, ids=[e["id"] for e in ENTRIES])
def test_variant_matches_golden_metrics(entry: dict[str, Any]) -> None:
    actual = fingerprint(run_entry(entry))
    diffs = _differences(entry["golden"], actual, entry)
    assert not diffs, f"{entry['id']} differs from the pre-redesign golden values:\n" + "\n".join(diffs)


def test_every_shipped_variant_has_a_golden_entry() -> None:
    from iicontrol.api import load_scenario, scenario_names

    covered = {(e["scenario"], e["variant"]) for e in ENTRIES}
    missing = []
    for name in scenario_names():
        scn = load_scenario(name)
        if scn.runner == "drilling-cf-table":
            table = scn.base["cf_readings"]
            readings = {e["overrides"].get("plant.cf_formula") for e in ENTRIES if e["scenario"] in table["cases"]}
            wanted = [r for r in table["readings"] if r != "regularized"]  # regularized: the cases themselves
            missing += [f"{name}: reading {r}" for r in wanted if r not in readings]
            continue
        missing += [f"{name}/{v}" for v in scn.variant_names() if (name, v) not in covered]
    assert not missing, f"shipped variants without a golden entry (make_golden.py --add-missing): {missing}"


def test_golden_file_states_its_provenance() -> None:
    assert GOLDEN_PATH.is_file(), f"{GOLDEN_PATH} is missing: record it with make_golden.py"
    prov = GOLDEN["provenance"]
    assert prov["version"] == "0.1.0"
    assert len(prov["git_commit"]) == 40
    assert prov["horizon"] == {"quadrotor_s": QUADROTOR_HORIZON_S, "drilling_m": DRILLING_HORIZON_M}

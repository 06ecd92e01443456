"""Record the golden metrics of every variant of every shipped scenario (short horizon).

The golden file ``golden_metrics.json`` beside this script is recorded ONCE from the code *before* the
redesign (version 0.1.0) and then only read by ``test_golden_metrics.py``. To record it from the baseline
checkout at ``/tmp/base`` (not the working tree)::

    PYTHONPATH=/tmp/base/src /work/main/.venv/bin/python tests/regression/make_golden.py --record

The drilling cases whose random parameters come from the old NumPy-generator signals (entries marked
``"stochastic_drilling": true``, ``"realisation": "numpy-generator"``) change realisation when the
drilling plant moves to the counter-based stream of ``iicontrol.sim.signals``; the test then compares only
their deterministic parts. Once that change is in, re-record only those entries from the working tree::

    .venv/bin/python tests/regression/make_golden.py --restochastic "drilling counter-based RNG"

which recomputes them, sets ``"realisation": "counter-based"`` and notes the commit and date in the entry,
after which the test compares them in full. A scenario or variant shipped after 0.1.0 has no baseline value;
add its entry (and only the missing ones) from the working tree, stamped the same way::

    .venv/bin/python tests/regression/make_golden.py --add-missing "variant euler-pid added"

Nothing else in the file is ever re-recorded.

The run itself goes through :func:`run_entry`, the same helper the test uses (imported from the test
module), so the golden values and the test replay exactly the same public-API calls.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from test_golden_metrics import (  # noqa: E402  (the script sits beside the test)
    DRILLING_HORIZON_M,
    GOLDEN_PATH,
    QUADROTOR_HORIZON_S,
    fingerprint,
    run_entry,
)

#: Drilling scenarios whose K_anis / WOB come from the drilling module's NumPy-generator signals.
STOCHASTIC_DRILLING = ("ch8-ii-case2", "ch8-ii-case3", "ch8-l1-case2", "ch8-l1-case3")

#: Extra entries that exercise what the special runners vary (k scaling, large uncertainty amplitudes,
#: matched observer poles, an L1 gain of the smoothness sweep); each is scenario, variant, label, overrides.
#: The numbers are inputs of the runs, copied from the scenario files' ``[extra]`` tables or chosen to make
#: a run leave the stable region within the horizon (exit status and time are then part of the golden data).
RUNNER_ENTRIES: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    # ch5-k-sensitivity: k_factors 0.5 and 2 of the default k = 3.13e-5 N s^2, consistent and mismatched
    ("ch5-k-sensitivity", "ii", "k2-consistent", {"plant.k": 6.26e-5, "inner.nominal.k": 6.26e-5}),
    ("ch5-k-sensitivity", "ii", "k2-mismatched", {"plant.k": 6.26e-5, "inner.nominal.k": 3.13e-5}),
    ("ch5-k-sensitivity", "backstepping", "k0.5-mismatched", {"plant.k": 1.565e-5, "inner.nominal.k": 3.13e-5}),
    # ch5-stability-map: the grid's largest amplitude (10) at frequency multipliers 1 and 4
    *(
        (
            "ch5-stability-map",
            v,
            f"A10-m{m:g}",
            {
                "uncertainty.k_r.amplitude": 10.0,
                "uncertainty.k_r.frequency": 2.0 * m,
                "uncertainty.I_R.amplitude": 10.0,
                "uncertainty.I_R.frequency": 3.0 * m,
            },
        )
        for v in ("ii", "ii-literal", "backstepping")
        for m in (1.0, 4.0)
    ),
    # ch5-uncertain-above: a_max = 50 of the A* search, where the fallback amplitude runs
    *(
        ("ch5-uncertain-above", v, "A50", {"uncertainty.k_r.amplitude": 50.0, "uncertainty.I_R.amplitude": 50.0})
        for v in ("ii", "backstepping")
    ),
    # ch6-observers: the thesis poles (8, 12) scaled to the matched ratio 1.5 around a slower pole 2
    ("ch6-observers", "luenberger", "poles-2-3", {"observer.poles": [2.0, 3.0]}),
    ("ch6-observers", "ii-observer", "lambda-50", {"observer.lambda": 50.0}),
    # ch7-adaptive: the largest L1 gain of extra.l1_gamma_sweep
    ("ch7-adaptive", "l1-adaptive", "Gamma1e6", {"inner.Gamma": 1e6}),
    # engine options that no shipped file selects: other integrators, sampled control, attitude models
    ("ch5-nominal", "ii", "heun", {"sim.integrator": "heun"}),
    ("ch5-nominal", "backstepping", "euler", {"sim.integrator": "euler"}),
    ("ch5-nominal", "ii", "sampled", {"sim.control": "sampled"}),
    ("ch5-offset", "ii", "quaternion", {"plant.attitude": "quaternion"}),
    ("ch5-offset", "backstepping", "physical-omega-sign", {"plant.omega_sign": "physical"}),
    ("ch5-nominal", "ii", "save-every-7", {"sim.save_every": 7}),
    # the wind kinds that no shipped file selects (ch5-wind-gusts selects dryden)
    ("ch5-nominal", "ii", "wind-constant", {"wind.kind": "constant", "wind.velocity": [1.0, -0.5, 0.2]}),
    (
        "ch5-nominal",
        "backstepping",
        "wind-sine",
        {"wind.kind": "sine", "wind.amplitude": [0.8, 0.4, 0.2], "wind.frequency": [2.0, 3.0, 5.0]},
    ),
    # exit statuses other than the rotor-force limit: position-error and pitch limits below what the
    # nominal and offset runs reach (pos_err_max 0.148 m; the offset run starts at 0.2 rad = 11.46 deg)
    ("ch5-nominal", "backstepping", "position-limit", {"limits.position_error": 0.12}),
    ("ch5-offset", "ii", "pitch-limit", {"limits.theta_deg": 11.0}),
    # drilling: the non-smooth Psi_ref of case 3 with its breakpoints (50, 120 m) moved into the horizon,
    # on the constant-parameter case 1 plant, and a tracking-error limit below case 1's H_err_max (5e-3 m)
    *(
        (
            case,
            v,
            "psi-breaks-2-4",
            {
                "reference.kind": "piecewise-psi",
                "reference.psi_breakpoints": [2.0, 4.0],
                "reference.psi_values": [0.0, 0.02, 0.01],
            },
        )
        for case, v in (("ch8-ii-case1", "ii-adaptive"), ("ch8-ii-case1", "matched"), ("ch8-l1-case1", "l1-adaptive"))
    ),
    ("ch8-ii-case1", "ii-adaptive", "tracking-limit", {"sim.divergence_error": 2e-3}),
    ("ch8-ii-case3", "ii-adaptive", "psi-breaks-2-4", {"reference.psi_breakpoints": [2.0, 4.0]}),
    ("ch8-l1-case3", "l1-adaptive", "psi-breaks-2-4", {"reference.psi_breakpoints": [2.0, 4.0]}),
)


def shipped_entries() -> list[dict[str, Any]]:
    """One entry per variant of every shipped scenario, plus the C_f readings and the runner entries."""
    from iicontrol.api import load_scenario, scenario_names

    entries: list[dict[str, Any]] = []
    for name in scenario_names():
        scn = load_scenario(name)
        if scn.plant == "drilling" and scn.runner == "drilling-cf-table":
            # ch8-cf-readings: every listed case under every reading; the default reading is the case itself
            extra = scn.base.get("cf_readings") or scn.base.get("extra", {})  # working tree or baseline
            for case in extra["cases"]:
                for variant in load_scenario(case).variant_names():
                    for reading in extra["readings"]:
                        if reading == "regularized":
                            continue  # the shipped case entry
                        label = f"{name}/{case}/{variant}/{reading}"
                        entries.append(_entry(case, variant, {"plant.cf_formula": reading}, label=label))
            continue
        for variant in scn.variant_names():
            entries.append(_entry(name, variant, {}))
    for scenario, variant, label, overrides in RUNNER_ENTRIES:
        entries.append(_entry(scenario, variant, overrides, label=f"{scenario}/{variant}/{label}"))
    return entries


def _entry(scenario: str, variant: str, overrides: dict[str, Any], label: str | None = None) -> dict[str, Any]:
    from iicontrol.api import load_scenario

    plant = load_scenario(scenario).plant
    horizon = DRILLING_HORIZON_M if plant == "drilling" else QUADROTOR_HORIZON_S
    entry: dict[str, Any] = {
        "id": label or f"{scenario}/{variant}",
        "scenario": scenario,
        "variant": variant,
        "plant": plant,
        "overrides": {"sim.duration": horizon, **overrides},
    }
    if plant == "drilling" and scenario in STOCHASTIC_DRILLING:
        entry["stochastic_drilling"] = True
        entry["realisation"] = "numpy-generator"
    return entry


def _commit(path: Path) -> str:
    out = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def _source_root() -> Path:
    import iicontrol

    return Path(iicontrol.__file__).resolve().parents[2]


def record() -> None:
    """Record every entry from the imported package (meant to be the baseline, see the module docstring)."""
    import iicontrol

    root = _source_root()
    entries = shipped_entries()
    for entry in entries:
        entry["golden"] = fingerprint(run_entry(entry))
        print(f"{entry['id']}: {entry['golden']['metrics'].get('status')}", file=sys.stderr)
    doc = {
        "provenance": {
            "what": "metrics and per-column final value / sum of |x| of every shipped scenario variant, "
            "recorded once from the code before the redesign; the only expected numbers of the test suite "
            "that are the code's own earlier output",
            "version": iicontrol.__version__,
            "source": str(root),
            "git_commit": _commit(root),
            "horizon": {"quadrotor_s": QUADROTOR_HORIZON_S, "drilling_m": DRILLING_HORIZON_M},
            "date": dt.date.today().isoformat(),
            "command": "PYTHONPATH=/tmp/base/src .venv/bin/python tests/regression/make_golden.py --record",
            "comparison": "floats at 1e-12 relative; status and diverged_at exactly",
        },
        "entries": entries,
    }
    GOLDEN_PATH.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")


def restochastic(note: str) -> None:
    """Re-record only the stochastic drilling entries from the imported package (the working tree)."""
    doc = json.loads(GOLDEN_PATH.read_text())
    root = _source_root()
    stamp = {"note": note, "git_commit": _commit(root), "date": dt.date.today().isoformat()}
    for entry in doc["entries"]:
        if entry.get("stochastic_drilling"):
            entry["golden"] = fingerprint(run_entry(entry))
            entry["realisation"] = "counter-based"
            entry["rerecorded"] = stamp
    GOLDEN_PATH.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")


def add_missing(note: str) -> None:
    """Record the entries of variants that the file lacks from the imported package (the working tree)."""
    doc = json.loads(GOLDEN_PATH.read_text())
    known = {entry["id"] for entry in doc["entries"]}
    stamp = {"note": note, "git_commit": _commit(_source_root()), "date": dt.date.today().isoformat()}
    for entry in shipped_entries():
        if entry["id"] not in known:
            entry["golden"] = fingerprint(run_entry(entry))
            entry["added_after_baseline"] = stamp
            doc["entries"].append(entry)
    GOLDEN_PATH.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")


def main() -> None:
    """Command line: ``--record`` (baseline, once), ``--restochastic NOTE`` or ``--add-missing NOTE``."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--record", action="store_true", help="record every entry (baseline only)")
    group.add_argument("--restochastic", metavar="NOTE", help="re-record the stochastic drilling entries")
    group.add_argument("--add-missing", metavar="NOTE", help="record entries of variants shipped after 0.1.0")
    args = parser.parse_args()
    if args.record:
        record()
    elif args.restochastic:
        restochastic(args.restochastic)
    else:
        add_missing(args.add_missing)


if __name__ == "__main__":
    main()

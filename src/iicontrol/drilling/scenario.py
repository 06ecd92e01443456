"""Drilling scenarios: load a shipped TOML, resolve a variant, run, save (SPEC section 5, 6.13-6.14).

The registry of the package may do the same steps itself (load the TOML,
apply ``[variants.<name>]`` and ``--set`` overrides, then
``DrillingConfig.model_validate`` and :func:`simulate_drilling`); this module
is the self-contained path used by the tests, the benchmarks and the C_f table.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError, UnknownNameError
from ..sim.result import Result
from .config import resolve_variant, validate_config
from .simulate import simulate_drilling

DATA_DIR = Path(__file__).resolve().parent.parent / "scenarios" / "data"

II_SCENARIOS = ("ch8-ii-case1", "ch8-ii-case2", "ch8-ii-case3")
L1_SCENARIOS = ("ch8-l1-nominal", "ch8-l1-case1", "ch8-l1-case2", "ch8-l1-case3")
DRILLING_SCENARIOS = II_SCENARIOS + L1_SCENARIOS
"""The chapter 8 scenarios shipped with the package."""


def scenario_path(name: str) -> Path:
    """Path of a shipped drilling scenario file.

    Raises:
        UnknownNameError: For a name that is not shipped.

    """
    path = DATA_DIR / f"{name}.toml"
    if name not in DRILLING_SCENARIOS or not path.is_file():
        allowed = ", ".join(DRILLING_SCENARIOS)
        raise UnknownNameError(f"scenario: unknown drilling scenario {name!r}; allowed: {allowed}")
    return path


def load_raw(scenario: str | Path | Mapping[str, Any]) -> dict[str, Any]:
    """Plain data of a scenario: a shipped name, a TOML path, or a mapping (copied)."""
    if isinstance(scenario, Mapping):
        return dict(scenario)
    path = Path(scenario)
    if not path.suffix:
        path = scenario_path(str(scenario))
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"scenario: file {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"scenario: {path} is not valid TOML: {exc}") from None


def variant_names(raw: Mapping[str, Any]) -> list[str]:
    """Variants of a scenario in file order (``["run"]`` when it has none)."""
    names = list((raw.get("variants") or {}).keys())
    return names or ["run"]


def run_drilling_scenario(
    scenario: str | Path | Mapping[str, Any],
    *,
    variants: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
    out_dir: Path | str | None = None,
    figures: bool = True,
    fmt: str = "parquet",
) -> dict[str, Result]:
    """Run the variants of a drilling scenario; optionally write the run directories.

    Args:
        scenario: Shipped name (e.g. ``"ch8-ii-case1"``), TOML path, or plain data.
        variants: Variants to run (default: all of the file).
        overrides: Dotted-key overrides applied after the variant (``{"sim.duration": 20.0}``).
        out_dir: If given, write ``out_dir/<variant>/`` (config, time series, metrics,
            figures) and the comparison figures in ``out_dir/figures/``.
        figures: Draw figures when writing.
        fmt: Time-series format.

    Returns:
        Variant name -> :class:`Result`.

    """
    raw = load_raw(scenario)
    names = list(variants) if variants is not None else variant_names(raw)
    results: dict[str, Result] = {}
    for nm in names:
        data = resolve_variant(raw, None if nm == "run" and not raw.get("variants") else nm, overrides)
        cfg = validate_config(data)
        results[nm] = simulate_drilling(cfg, nm)
    if out_dir is not None:
        from .figures import plot_drilling_comparison, plot_drilling_run

        out = Path(out_dir)
        title = str(raw.get("scenario", {}).get("name", "drilling"))
        for nm, res in results.items():
            res.save(out / nm, fmt=fmt)
            if figures:
                plot_drilling_run(res, out / nm / "figures", f"{title} / {nm}")
        if figures:
            plot_drilling_comparison(results, out / "figures", title)
    return results

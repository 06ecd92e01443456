"""``iicontrol l1-check``: the L1 design condition ``‖G‖_L1 L < 1`` for a scenario's L1 gains.

Quadrotor (SPEC 3.9, F16, chapter 7): per axis ``G_a = H_a(C_a − 1)`` with
``H_a = 1/(s + a)`` and ``C_a = (k/I_a)/(s + k/I_a)``; L is the Lipschitz bound of
``F(ν2, Ω) − A_m ν2`` over ``‖ν2‖∞ <= ρ`` and ``|Ω| <= Ω_max`` (the scenario's
``extra.l1_rate_bound`` / ``extra.l1_omega_max``, or ``--rho`` / ``--omega-max``).
Drilling (chapter 8, (8.29) as SPEC 6.8 binds it): ``max_ω ‖G_ω‖_L1 Σθmax,i`` over
the range of the true ω = θ4. Both are evaluated by :mod:`iicontrol.adaptive.l1_norm`.

The command prints one row per ``l1-adaptive`` variant (exit code 0 whether or
not the condition holds; ``--json`` prints the full result); bad input (unknown
scenario or variant, a scenario without an L1 variant, a non-positive bound or
gain) prints one ``error:`` line and exits with code 2.
"""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

from .errors import ConfigError

DEFAULT_SCENARIO = "ch7-adaptive"


def _positive_option(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    if not (value > 0 and value < float("inf")):
        raise ConfigError(f"{name}: must be a finite number > 0, got {value!r}")
    return float(value)


def _validate(scn, name: str, overrides: dict[str, Any]):
    """Return the validated configuration of one variant (drilling: the drilling package's validator)."""
    if scn.plant != "drilling":
        return scn.validate(name, overrides)
    from .drilling import config as drilling_config

    validate = getattr(drilling_config, "validate_drilling", None) or drilling_config.validate_config
    try:
        return validate(scn.resolve(name, overrides))
    except ConfigError as exc:
        raise ConfigError(f"{scn.name}/{name}: {exc}") from None


def l1_check(
    scenario: str = DEFAULT_SCENARIO,
    *,
    variant: str | None = None,
    overrides: dict[str, Any] | None = None,
    rho: float | None = None,
    omega_max: float | None = None,
) -> dict[str, dict[str, Any]]:
    """Evaluate the L1 condition for every ``l1-adaptive`` variant of ``scenario``.

    Args:
        scenario: Scenario name or TOML path (quadrotor or drilling).
        variant: Only this variant.
        overrides: Dotted-key overrides (``{"inner.k": 4}``).
        rho: Quadrotor rate bound ρ, rad/s (default ``extra.l1_rate_bound``, else 3).
        omega_max: Quadrotor bound on ``|Ω|``, rad/s (default ``extra.l1_omega_max``, else 400).

    Returns:
        Variant name -> result dict (``product``, ``satisfied`` and the details of
        :func:`~iicontrol.adaptive.l1_norm.quadrotor_l1_condition` or
        :func:`~iicontrol.adaptive.l1_norm.drilling_l1_condition`).

    Raises:
        ConfigError: On bad input or when no variant uses ``l1-adaptive``.

    """
    from .scenarios.registry import load_scenario

    rho = _positive_option("--rho", rho)
    omega_max = _positive_option("--omega-max", omega_max)
    scn = load_scenario(scenario)
    names = [variant] if variant is not None else scn.variant_names()
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        cfg = _validate(scn, name, overrides or {})
        if cfg.inner.controller != "l1-adaptive":
            continue
        if scn.plant == "drilling":
            from .adaptive.l1_norm import drilling_l1_condition

            inner = cfg.inner
            res = drilling_l1_condition(a_m=inner.a_m, k=inner.k, cf_formula=cfg.plant.cf_formula)
            out[name] = {"plant": "drilling", **res}
        else:
            from .scenarios.runners_adaptive import l1_condition_for

            out[name] = {"plant": "quadrotor", **l1_condition_for(cfg, rho=rho, omega_max=omega_max)}
    if not out:
        if variant is not None:
            which = f"variant {variant!r} of {scn.name} does not use"
        else:
            which = f"no variant of {scn.name} uses"
        raise ConfigError(
            f"l1-check: {which} inner.controller = 'l1-adaptive' (try ch7-adaptive or a ch8-l1-* scenario)"
        )
    return out


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def register(app: typer.Typer) -> None:
    """Add ``l1-check`` to the CLI."""

    @app.command("l1-check")
    def l1_check_command(
        scenario: Annotated[
            str, typer.Argument(help="scenario with an l1-adaptive variant (quadrotor or drilling)")
        ] = DEFAULT_SCENARIO,
        variant: Annotated[str | None, typer.Option("--variant", help="check one variant only")] = None,
        set_: Annotated[list[str] | None, typer.Option("--set", help="dotted.key=value override")] = None,
        rho: Annotated[float | None, typer.Option("--rho", help="quadrotor rate bound, rad/s")] = None,
        omega_max: Annotated[
            float | None, typer.Option("--omega-max", help="quadrotor |Omega| bound, rad/s")
        ] = None,
        as_json: Annotated[bool, typer.Option("--json", help="print the full result as JSON")] = False,
    ) -> None:
        """Print the L1 design condition ||G||_L1 * L < 1 (SPEC 3.9, F16; drilling (8.29))."""
        from rich.console import Console
        from rich.table import Table

        from .cli import parse_overrides

        result = l1_check(
            scenario, variant=variant, overrides=parse_overrides(set_), rho=rho, omega_max=omega_max
        )
        console = Console()
        if as_json:
            console.print_json(json.dumps(result))
            return
        table = Table(title=f"L1 condition ||G||_L1 * L < 1: {scenario}")
        for col in ("variant", "||G||_L1", "L (or sum theta_max)", "product", "satisfied", "set"):
            table.add_column(col)
        for name, res in result.items():
            if res["plant"] == "drilling":
                where = f"omega in {_fmt(res['omega_range'])} (max at {_fmt(res['omega_at_max'])})"
                table.add_row(
                    name, _fmt(res["norm_max"]), _fmt(res["theta_max_sum"]), _fmt(res["product"]),
                    str(res["satisfied"]), where,
                )  # fmt: skip
            else:
                where = f"a = {_fmt(res['a'])}, k = {_fmt(res['k'])}, rho = {_fmt(res['rho'])} rad/s, "
                where += f"|Omega| <= {_fmt(res['Omega_max'])} rad/s"
                table.add_row(
                    name,
                    _fmt(res["norm"]),
                    _fmt(res["L"]),
                    _fmt(res["product"]),
                    str(res["satisfied"]),
                    where,
                )
        console.print(table)

"""``iicontrol l1-check``: the L1 design condition ``‖G‖_L1 L < 1`` for a scenario's L1 gains.

Quadrotor (thesis (7.21)-(7.22), chapter 7): per axis ``G_a = H_a(C_a − 1)`` with
``H_a = 1/(s + a)`` and ``C_a = (k/I_a)/(s + k/I_a)``; L is the Lipschitz bound of
``F(ν2, Ω) − A_m ν2`` over ``‖ν2‖∞ <= ρ`` and ``|Ω| <= Ω_max`` (the scenario's
``adaptive.l1_rate_bound`` / ``adaptive.l1_omega_max``, or ``--rho`` / ``--omega-max``).
Drilling (chapter 8, (8.29)): ``max_ω ‖G_ω‖_L1 Σθmax,i`` over the range of the true
ω = θ4. Both are evaluated by :func:`iicontrol.experiments.adaptive.l1_check`.

The command prints one row per ``l1-adaptive`` variant (exit code 0 whether or
not the condition holds; ``--json`` prints the full result); bad input (unknown
scenario or variant, a scenario without an L1 variant, a non-positive bound or
gain) prints one ``error:`` line and exits with code 2.
"""

from __future__ import annotations

import json
from typing import Annotated

import typer

from .common import console, format_value, parse_overrides

DEFAULT_SCENARIO = "ch7-adaptive"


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
    """Print the L1 design condition ||G||_L1 * L < 1 (thesis (7.21)-(7.22); drilling (8.29))."""
    from rich.table import Table

    from ..experiments.adaptive import l1_check

    result = l1_check(scenario, variant=variant, overrides=parse_overrides(set_), rho=rho, omega_max=omega_max)
    screen = console()
    if as_json:
        screen.print_json(json.dumps(result))
        return
    table = Table(title=f"L1 condition ||G||_L1 * L < 1: {scenario}")
    for col in ("variant", "||G||_L1", "L (or sum theta_max)", "product", "satisfied", "set"):
        table.add_column(col)
    fmt = format_value
    for name, res in result.items():
        if res["plant"] == "drilling":
            where = f"omega in {fmt(res['omega_range'])} (max at {fmt(res['omega_at_max'])})"
            table.add_row(
                name, fmt(res["norm_max"]), fmt(res["theta_max_sum"]), fmt(res["product"]),
                str(res["satisfied"]), where,
            )  # fmt: skip
        else:
            where = f"a = {fmt(res['a'])}, k = {fmt(res['k'])}, rho = {fmt(res['rho'])} rad/s, "
            where += f"|Omega| <= {fmt(res['Omega_max'])} rad/s"
            table.add_row(
                name, fmt(res["norm"]), fmt(res["L"]), fmt(res["product"]), str(res["satisfied"]), where
            )
    screen.print(table)

"""Commands ``iicontrol bound`` (Theorem 5.2, corrected) and ``iicontrol sweep`` (parameter sweeps).

``bound`` prints P, λmin(P), λmax(P), λmin(Q), the admissible δ1, the corrected ultimate
bound b ((5.58), docs/errata.md chapter 5) and, given an uncertainty amplitude, the ‖α‖ it implies and
whether the theorem certifies it. ``sweep`` runs every grid combination as batch elements
in chunks, resumable, on the local machine or a Dask cluster. Bad input exits with code 2;
a failed chunk with code 1 (finished chunks kept); Ctrl-C with code 130 (finished chunks kept).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .common import EXIT_FAILED, EXIT_INTERRUPTED, console, format_value, parse_overrides


def _fmt(value) -> str:
    return format_value(value, digits=6, missing="-", yes_no=True)


def _parse_q(text: str | None):
    if text is None:
        return None
    from ..overrides import parse_value

    value = parse_value(text)
    if isinstance(value, str):
        raise ConfigError(f"--Q: expected a number or a matrix such as [[1, 0], [0, 1]] (got {text!r})")
    return value


def bound_command(
    mu: Annotated[float, typer.Option("--mu", help="I&I gain mu > 0, 1/s")] = 8.0,
    gamma: Annotated[float, typer.Option("--gamma", help="I&I gain gamma > 0, 1/s")] = 20.0,
    q: Annotated[
        str | None, typer.Option("--Q", help="weight Q: number, 2x2 or 6x6 TOML matrix (default I)")
    ] = None,
    amplitude: Annotated[
        float | None, typer.Option("--amplitude", help="relative amplitude A of k_r(t) and I_R(t), >= 0")
    ] = None,
    amplitude_ir: Annotated[
        float | None, typer.Option("--amplitude-ir", help="relative amplitude of I_R(t) if it differs")
    ] = None,
    omega_max: Annotated[float, typer.Option("--omega-max", help="bound on |Omega|, rad/s")] = 50.0,
    delta1: Annotated[float | None, typer.Option("--delta1", help="delta1 without --amplitude, 1/s")] = None,
    delta2: Annotated[
        float | None,
        typer.Option("--delta2", help="delta2 >= ||alpha nu2d + d||_2, rad/s^2 (default computed)"),
    ] = None,
    theta: Annotated[float, typer.Option("--theta", help="theta in (0, 1) of (5.57)")] = 0.5,
    nu2d_max: Annotated[float, typer.Option("--nu2d-max", help="bound on ||nu2d|| for delta2, rad/s")] = 1.0,
    disturbance_bound: Annotated[
        float, typer.Option("--disturbance-bound", help="per-axis bound on d(t) for delta2, rad/s^2")
    ] = 0.5,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Theorem 5.2 (corrected, docs/model.md): admissible uncertainty and ultimate bound of the I&I loop."""
    from ..analysis.robustness import bound_report

    rep = bound_report(
        mu, gamma, Q=_parse_q(q), amplitude=amplitude, amplitude_ir=amplitude_ir, omega_max=omega_max,
        delta1=delta1, delta2=delta2, theta=theta, nu2d_max=nu2d_max, disturbance_bound=disturbance_bound,
    )  # fmt: skip
    if as_json:
        print(json.dumps(rep.to_dict(), indent=2))
        return
    from rich.table import Table

    table = Table(title=f"Theorem 5.2 (corrected): mu = {mu:g}, gamma = {gamma:g}")
    table.add_column("quantity")
    table.add_column("value")
    P = rep.P
    rows = [
        ("gamma1 = gamma mu, gamma2 = gamma + mu", f"{rep.gamma1:g}, {rep.gamma2:g}"),
        ("P (per axis; P6 = P (x) I3)", f"[[{P[0][0]:.6g}, {P[0][1]:.6g}], [{P[1][0]:.6g}, {P[1][1]:.6g}]]"),
        ("lambda_min(P)", _fmt(rep.lambda_min_P)),
        ("lambda_max(P)", _fmt(rep.lambda_max_P)),
        ("lambda_min(Q)", _fmt(rep.lambda_min_Q)),
        ("admissible delta1 < lambda_min(Q)/(2 lambda_max(P)) [1/s]", _fmt(rep.delta1_admissible)),
        ("||alpha|| per unit amplitude (|Omega| <= omega_max) [1/s]", _fmt(rep.alpha_norm_per_amplitude)),
        ("largest certified amplitude A", _fmt(rep.certified_amplitude)),
        ("amplitude A", _fmt(rep.amplitude)),
        ("||alpha|| implied by A [1/s]", _fmt(rep.alpha_norm)),
        ("delta1 used [1/s]", _fmt(rep.delta1)),
        (f"delta2 ({rep.delta2_source}) [rad/s^2]", _fmt(rep.delta2)),
        ("lambda_M = lambda_min(Q) - 2 lambda_max(P) delta1", _fmt(rep.lambda_M)),
        ("certified", _fmt(rep.certified)),
        ("kappa (5.57)", _fmt(rep.kappa)),
        ("ultimate bound b (5.58, corrected)", _fmt(rep.b)),
        ("b as printed in the thesis (wrong)", _fmt(rep.b_thesis)),
    ]
    for name, value in rows:
        table.add_row(name, value)
    screen = console()
    screen.print(table)
    if not rep.certified:
        screen.print(
            f"not certified: delta1 = {rep.delta1:.4g} 1/s >= admissible {rep.delta1_admissible:.4g} 1/s "
            "(the theorem is a sufficient condition; the loop may still be stable)"
        )


def sweep_command(
    scenario: Annotated[str, typer.Argument(help="scenario name or path to a .toml file")],
    grid: Annotated[
        list[str] | None,
        typer.Option("--grid", help="key=start:stop:num[:log] or key=v1,v2,... (repeat for a product)"),
    ] = None,
    seeds: Annotated[int, typer.Option("--seeds", help="seeds per grid point: base_seed + 0..N-1")] = 1,
    variant: Annotated[
        list[str] | None, typer.Option("--variant", help="variant(s) to run (default all)")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="dotted.key=value applied to every run")
    ] = None,
    executor: Annotated[str, typer.Option("--executor", help="local or dask")] = "local",
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="LocalCluster workers (default: CPUs)")
    ] = None,
    chunk_size: Annotated[int, typer.Option("--chunk-size", help="runs per chunk")] = 100,
    out: Annotated[
        Path | None, typer.Option("--out", help="sweep directory (default out/SCENARIO-sweep)")
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="start over in a directory holding a different sweep")
    ] = False,
) -> None:
    """Run a parameter sweep (docs/model.md, Grids and sweeps): one Parquet row per run; resumable; local or Dask."""
    from ..analysis.sweep import RESULTS, SweepError, SweepInterrupted, run_sweep

    target = out if out is not None else Path("out") / f"{Path(scenario).stem}-sweep"
    try:
        outcome = run_sweep(
            scenario, grid or [], seeds=seeds, variants=variant, overrides=parse_overrides(set_), out=target,
            executor=executor, scheduler=scheduler, workers=workers, chunk_size=chunk_size,
            progress=sys.stderr.isatty(), force=force,
        )  # fmt: skip
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_FAILED) from None
    except SweepInterrupted as exc:
        print(
            f"interrupted: {exc.done} of {exc.total} chunks finished and kept in {target}; "
            "rerun the same command to resume",
            file=sys.stderr,
        )
        raise typer.Exit(EXIT_INTERRUPTED) from None
    from rich.table import Table

    s = outcome.summary()
    table = Table(title=f"sweep {outcome.plan.scenario} -> {target / RESULTS}")
    table.add_column("variant")
    table.add_column("runs")
    table.add_column("stable")
    table.add_column("diverged")
    for name, rows in outcome.table.groupby("variant", sort=False):
        table.add_row(str(name), str(len(rows)), str(int(rows["stable"].sum())),
                      str(int((rows["status"] == "diverged").sum())))  # fmt: skip
    screen = console()
    screen.print(table)
    rate = s["runs_per_second"]
    chunks = f"{s['chunks_run']} run now, {s['chunks_skipped']} already finished"
    screen.print(
        f"{s['runs']} runs in {outcome.plan.n_chunks} chunks ({chunks}); {s['wall_seconds']:.1f} s"
        + (f", {rate:.1f} runs/s" if rate else "")
    )


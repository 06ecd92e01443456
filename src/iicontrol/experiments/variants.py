"""Runner ``variants`` (the default): simulate each variant, save it, draw the comparison figures."""

from __future__ import annotations

from .common import (
    RunRequest,
    ScenarioOutcome,
    progress_bar,
    simulate_configs,
    summarise,
    validate_variants,
    write_variant_outputs,
)


def run_variants(request: RunRequest) -> ScenarioOutcome:
    """Run each requested variant, save it and draw the comparison figures."""
    scn = request.scenario
    configs = validate_variants(request)
    results = {}
    with progress_bar(request.progress, scn.name, len(configs)) as prog:
        task = prog.add_task(scn.name, total=len(configs))
        for name, cfg in configs.items():
            prog.update(task, description=f"{scn.name} / {name}")
            results.update(simulate_configs(request, {name: cfg}))
            prog.advance(task)
    summary = summarise(scn.name, results)
    write_variant_outputs(request, results, summary)
    return ScenarioOutcome(scn.name, results=results, summary=summary, out=request.out)

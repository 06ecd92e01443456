"""Build ``out/report.html`` from a reproduction's output tree.

Sections (``id`` in brackets, in order):

1. overview (``overview``): counts and one row per run (from ``out/summary.csv``
   when ``iicontrol reproduce`` wrote it, else from the scenario directories);
2. claims (``claims``): :mod:`iicontrol.report.claims`;
3. one section per thesis chapter 5 to 8 (``chapter-5`` ... ``chapter-8``), with a
   block per scenario (``scn-<name>``): metrics of every variant, runner summary
   entries, ``table.parquet``, the comparison figure set (``DIR/figures/*.png``,
   embedded), and for quadrotor scenarios an interactive 3D view (plotly, inline,
   when installed and the browser has WebGL);
4. sensitivity (``sensitivity``): the assumed constants ``k`` and ``C_f`` reading;
5. quantities (``quantities``): unit, description and thesis reference of every metric the
   runs report (:mod:`iicontrol.report.quantities`; all columns in docs/quantities.md);
6. errata (``errata``): ``docs/errata.md`` rendered, its links to the other documents of
   ``docs/`` written out as references, or a built-in summary of it;
7. provenance (``provenance``): package version, git commit, machine, library
   versions, and the seed, step and integrator of every run.

Chapters with no scenario output still get their section, saying so.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import atomic_file
from . import html as h
from .claim_types import tuning_phrase
from .claims import ClaimResult, TuningResult, evaluate_claims, fmt_number
from .collect import ScenarioOutput, collect_outputs, read_json, read_table
from .each_tuned import doubled_outputs, read_tuning, tuning_section
from .markdown import cite_relative_links, markdown_to_html
from .provenance import collect_provenance
from .quantities import labelled, lookup, unit_of, with_unit
from .sensitivity import SensitivityTable, cf_sensitivity, k_sensitivity
from .summary import MD_METRICS, read_summary_csv, summary_rows

CHAPTERS: dict[int, str] = {
    5: "I&I and backstepping attitude control (uncertainty, robustness)",
    6: "Velocity observers: I&I reduced-order vs Luenberger",
    7: "Adaptive attitude control of the quadrotor: I&I adaptive vs L1",
    8: "Directional drilling (EFFSZM): I&I adaptive vs L1",
}
"""Thesis chapters with shipped scenarios, with their report headings."""

TABLE_ROWS = 40
"""Rows of a scenario's ``table.parquet`` shown in its block."""

BUILTIN_ERRATA = (
    ("(4.5)", "Entry (3,2) of the Euler-rate matrix J2 is sφ/cθ, not cφ/cθ."),
    (
        "Table 4.1 / (4.15)",
        "d = 7.5e-7 is the rotor drag-torque coefficient c_d; the mixer needs d_y = c_d/k.",
    ),
    ("(5.50)", "The closed loop is ė2 = −γμ e1 − (γ+μ) e2 + …, so γ1 = γμ."),
    ("Ch. 6", "Drag is k_t/m; (6.7) needs J1; the observer (6.16) needs −λ(ξ+λy)."),
    ("(7.6)", "Gyroscopic regressors: wrong sign, missing 1/I_x, 1/I_y; drag regressor lacks I_M⁻¹."),
    ("Ch. 7, (8.9)", "θ̂_j+β_j−z_j is the true θ_j: the printed update laws cannot be implemented."),
    ("(5.39)/(5.40)", "Sign typo in (5.39) (1,3); row 3 of (5.40) garbled; (5.41)–(5.43) are correct."),
    ("(5.47), (5.58)", "ΔI_RR lacks Ω and has a sign error; the ultimate bound (5.58) is wrong."),
    ("(3.27)", "Projection case 3 needs ∇fᵀy > 0; the smooth form multiplies by f(θ)."),
    (
        "(8.1), (8.35)",
        "C_f is dimensionally inconsistent and singular at K_anis = 1.7656; (8.35) implausible.",
    ),
    ("(5.10)–(5.18)", "The literal I&I loop never feeds back the attitude: permanent ≈0.05 rad offsets."),
)
"""Fallback errata list when ``docs/errata.md`` is not available."""


def default_errata_path() -> Path | None:
    """``docs/errata.md`` of the checkout the package runs from (or of the working directory)."""
    here = Path(__file__).resolve()
    for candidate in (here.parents[3] / "docs" / "errata.md", Path.cwd() / "docs" / "errata.md"):
        if candidate.is_file():
            return candidate
    return None


# --------------------------------------------------------------------------- sections
def overview_rows(out: Path, outputs: Sequence[ScenarioOutput]) -> list[dict[str, Any]]:
    """Build the overview rows: the scenario directories as they are now.

    Wall time, reuse and errors come from ``out/summary.csv`` when ``iicontrol reproduce``
    wrote one; scenarios that failed there appear as ``error`` rows.
    """
    info: dict[str, dict[str, Any]] = {}
    for row in read_summary_csv(out / "summary.csv"):
        name = row.get("scenario", "")
        if name and name not in info:
            chapter = row.get("chapter", "")
            info[name] = {
                "chapter": int(chapter) if chapter.isdigit() else None,
                "wall_s": float(row["wall_s"]) if row.get("wall_s") else None,
                "cached": row.get("cached") == "true",
                "error": row.get("error") or None,
            }
    names = {o.name: o.chapter for o in outputs}
    names.update({n: i["chapter"] for n, i in info.items() if n not in names})
    order = sorted(names, key=lambda n: (names[n] if names[n] is not None else 99, n))
    return summary_rows(outputs, {n: info.get(n, {"chapter": names[n]}) for n in order})


def _overview(out: Path, outputs: Sequence[ScenarioOutput]) -> str:
    rows = overview_rows(out, outputs)
    statuses: dict[str, int] = {}
    for row in rows:
        statuses[str(row.get("status") or "ok")] = statuses.get(str(row.get("status") or "ok"), 0) + 1
    counts = " ".join(h.badge(f"{n} {s}", f"s-{h.slug(s)}") for s, n in sorted(statuses.items()))
    present = {k for row in rows for k, v in row.items() if v not in (None, "")}
    metrics = [m for m in MD_METRICS if m in present]
    header = ["scenario", "variant", "status", *[labelled(m, None) for m in metrics], "wall_s [s]"]
    plants = {o.name: o.plant for o in outputs}
    body = []
    for row in rows:
        scn = str(row.get("scenario", ""))
        status = str(row.get("status") or "ok")
        label = status
        if status == "diverged" and row.get("diverged_at") not in (None, ""):
            at_unit = unit_of("diverged_at", plants.get(scn, "quadrotor"))
            label += f" at {with_unit(_num(row.get('diverged_at')), at_unit)}"
        cells = [f'<a href="#scn-{h.esc(h.slug(scn))}">{h.esc(scn)}</a>', h.esc(row.get("variant", "")),
                 h.badge(label, f"s-{h.slug(status)}")]  # fmt: skip
        cells += [h.esc(_num(row.get(m))) for m in metrics]
        wall = _num(row.get("wall_s"))
        if str(row.get("cached", "")).lower() == "true":
            wall += " (cached)"
        cells.append(h.esc(wall))
        if status == "error" and row.get("error"):
            cells[2] += f'<br><span class="muted">{h.esc(row.get("error"))}</span>'
        body.append(cells)
    runs = (
        h.table(header, body, raw=True, cls="runs") if rows else '<p class="note">No run outputs found.</p>'
    )
    return (
        f'<section class="part" id="overview"><h2>Overview</h2><p>{len(rows)} runs in '
        f"{len({r.get('scenario') for r in rows})} scenarios: {counts}</p>{runs}</section>"
    )


def _num(value: Any) -> str:
    if isinstance(value, str):
        try:
            return fmt_number(float(value)) if value.strip() not in ("", "nan") else "—"
        except ValueError:
            if value.startswith("["):
                try:
                    return fmt_number(json.loads(value))
                except ValueError:
                    return value
            return value
    return fmt_number(value)


def _tuning_cell(tuning: TuningResult) -> str:
    links = ", ".join(
        f'<a href="#scn-{h.esc(h.slug(s.run.split("/")[0]))}">{h.esc(s.run)}</a>' for s in tuning.sides
    )
    extra = f'<br><span class="muted">runs: {links}</span>' if links else ""
    state = h.badge(tuning.state, f"t-{h.slug(tuning.state)}")
    text = f": {h.esc(tuning.text)}" if tuning.text not in ("", tuning.state) else ""
    return (
        f'<div class="tuning" data-tuning="{h.esc(tuning.label)}" data-state="{h.esc(tuning.state)}">'
        f"<em>{h.esc(tuning_phrase(tuning.label))}</em> {state}{text}{extra}</div>"
    )


CLAIMS_LEGEND = (
    "Each claim is measured at each of its tunings: the thesis's own gains, the <em>matched</em> tuning "
    "(the compared controllers given the same error dynamics) and <em>each controller's own tuning</em>. "
    "A tuning <em>holds</em>, <em>fails</em> (ordering reversed, bound exceeded, or the claimed stability "
    "outcome not met), is a <em>tie</em> (the two values within 1 %), is <em>not comparable</em> (the runs "
    "lack the metric) or is <em>not run</em>. The verdict reads only the tunings that were measured, so a "
    "tuning not yet run never changes it: <em>confirmed</em>: holds at every measured tuning; "
    "<em>refuted</em>: fails at every one (a measured failure at the only tuning run is a refutation); "
    "<em>no difference</em>: a tie at every one; <em>depends on tuning</em>: otherwise, and the line under the "
    "verdict says which tuning gave what; <em>not run</em> / <em>not comparable</em>: nothing measured. "
    "A run that ends <code>ok</code> beats one that diverged, whatever the metric; of two diverged runs the "
    "later divergence is better. Each controller's own tuning is checked by the same tuning at twice the "
    "budget, shown beside it; that check does not enter the verdict, and the verdict cell says whether the "
    "each-tuned result survives it. Values carry their units (docs/quantities.md)."
)
"""The claims section's legend: the verdict rules of :mod:`iicontrol.report.claims`."""


def _claims(claims: Sequence[ClaimResult], tuning: str = "") -> str:
    rows = []
    for c in claims:
        desc = f'<strong>{h.esc(c.text)}</strong><br><span class="muted">'
        desc += f"thesis {h.esc(c.thesis)} · {h.esc(c.id)}"
        if c.source != "built-in":
            desc += f" · from {h.esc(c.source)}/summary.json"
        desc += "</span>"
        if c.note:
            desc += f'<br><span class="muted">{h.esc(c.note)}</span>'
        metric = f"<code>{h.esc(c.metric)}</code>" + (f" [{h.esc(c.unit)}]" if c.unit else "")
        measured = "".join(_tuning_cell(t) for t in c.tunings) or '<span class="muted">—</span>'
        verdict = h.badge(c.verdict, f"v-{h.slug(c.verdict)}")
        if c.detail:
            verdict += f'<br><span class="muted detail">{h.esc(c.detail)}</span>'
        if c.budget_check:
            verdict += f'<br><span class="budget-check">each tuned: {h.esc(c.budget_check)}</span>'
        rows.append([desc, metric, measured, verdict])
    tally: dict[str, int] = {}
    for c in claims:
        tally[c.verdict] = tally.get(c.verdict, 0) + 1
    counts = " ".join(h.badge(f"{n} {v}", f"v-{h.slug(v)}") for v, n in tally.items())
    legend = f'<p class="note legend" id="claims-legend">{CLAIMS_LEGEND}</p>'
    return (
        '<section class="part" id="claims"><h2>Thesis claims beside our '
        f"measurements</h2><p>{counts}</p>{legend}{tuning}"
        + h.table(["claim", "metric [unit]", "measured at each tuning", "verdict"], rows, raw=True, cls="claims")
        + "</section>"
    )


def _metrics_table(out: ScenarioOutput) -> str:
    keys: list[str] = []
    for metrics in out.metrics.values():
        for k in metrics:
            if k not in keys:
                keys.append(k)
    if not keys:
        return ""
    rows = [[k, (q.unit if (q := lookup(k, out.plant)) else "?"),
             *[fmt_number(out.metrics[v].get(k)) if not isinstance(out.metrics[v].get(k), dict)
               else ", ".join(f"{a}={fmt_number(b)}" for a, b in out.metrics[v][k].items())
               for v in out.variants]] for k in keys]  # fmt: skip
    return h.table(["metric", "unit", *out.variants], rows, cls="metrics")


def _summary_extras(out: ScenarioOutput) -> str:
    skip = {"scenario", "variants", "claims"}
    items = [(k, v) for k, v in out.summary.items() if k not in skip]
    if not items:
        return ""
    rows = []
    for k, v in items:
        text = _compact(v)
        rows.append([k, text if len(text) < 600 else text[:600] + " …"])
    return "<h4>Scenario summary</h4>" + h.table(["entry", "value"], rows)


def _compact(value: Any, depth: int = 0) -> str:
    """Readable one-line text of a summary entry (nested mappings as ``key = value``; records counted)."""
    if isinstance(value, dict):
        if depth >= 2:
            return "{…}"
        return "; ".join(f"{k} = {_compact(v, depth + 1)}" for k, v in value.items()) or "{}"
    if isinstance(value, list):
        if value and all(isinstance(v, dict) for v in value):
            return f"{len(value)} records"
        shown = ", ".join(_compact(v, depth + 1) for v in value[:12])
        if len(value) > 12:
            return f"[{shown}, …] ({len(value)} values)"
        return f"[{shown}]"
    return fmt_number(value)


def _table_block(out: ScenarioOutput) -> str:
    if out.table is None:
        return ""
    frame = read_table(out.table)
    if frame is None:
        return '<p class="note">table.parquet could not be read.</p>'
    shown = frame.head(TABLE_ROWS)
    rows = [
        [fmt_number(v.item() if hasattr(v, "item") else v) for v in rec]
        for rec in shown.itertuples(index=False)
    ]
    note = f" (first {TABLE_ROWS} of {len(frame)} rows)" if len(frame) > TABLE_ROWS else ""
    header = [labelled(str(c), out.plant) for c in frame.columns]
    return f"<h4>Table{h.esc(note)}</h4>" + h.table(header, rows)


def _caption(out: ScenarioOutput, stem: str) -> str:
    """Caption of a figure: what it shows and the thesis figure it reproduces (or that it is not in the thesis)."""
    from ..plots.captions import caption
    from ..plots.sets import FIGURE_TITLES

    return caption(out.name, stem, f"{out.name}: {FIGURE_TITLES.get(stem, stem.replace('_', ' '))}")


def _animation_block(out: ScenarioOutput) -> str:
    """Return the scenario's flight animation, linked to its file beside the report, or an empty string."""
    from ..plots.animation import ANIMATION_FILE

    if not (out.path / ANIMATION_FILE).is_file():
        return ""
    href = f"{out.path.name}/{ANIMATION_FILE}"
    return (
        f'<h4>Animation</h4><figure class="fig anim" data-scenario="{h.esc(out.name)}">'
        f'<img alt="{h.esc(out.name)}: flight animation" src="{h.esc(href)}" loading="lazy">'
        f'<figcaption>{h.esc(out.name)}: the flight of every variant (<a href="{h.esc(href)}">'
        f"{h.esc(href)}</a>)</figcaption></figure>"
    )


def _scenario_block(out: ScenarioOutput, interactive: bool) -> str:
    statuses: dict[str, int] = {}
    for m in out.metrics.values():
        s = str(m.get("status", "ok"))
        statuses[s] = statuses.get(s, 0) + 1
    badges = " ".join(h.badge(f"{n} {s}", f"s-{h.slug(s)}") for s, n in statuses.items())
    meta = []
    if out.meta.get("thesis"):
        meta.append(f"thesis {h.esc(out.meta['thesis'])}")
    if out.meta.get("description"):
        meta.append(h.esc(out.meta["description"]))
    meta.append(f"<code>{h.esc(out.path.name)}/</code>")
    parts = [
        f'<section class="scenario" id="scn-{h.esc(h.slug(out.name))}" data-scenario="{h.esc(out.name)}">',
        f"<h3>{h.esc(out.name)} {badges}</h3>",
        f'<p class="muted">{" · ".join(meta)}</p>',
        _metrics_table(out),
        _summary_extras(out),
        _table_block(out),
    ]
    if out.figures:
        figs = "".join(h.figure(p, _caption(out, p.stem), scenario=out.name) for p in out.figures)
        parts.append(f'<h4>Figures</h4><div class="figures">{figs}</div>')
    else:
        parts.append('<p class="note">No comparison figures in this directory.</p>')
    parts.append(_animation_block(out))
    if interactive:
        from .trajectory import figure_json, trajectory_figure

        fig = trajectory_figure(out)
        if fig is not None:
            data_id = f"traj-data-{h.slug(out.name)}"
            parts.append(
                '<h4>Interactive 3D path</h4><script type="application/json" '
                f'id="{data_id}">{figure_json(fig)}'
                f'</script><div class="traj3d" id="traj-{h.slug(out.name)}" data-source="{data_id}">'
                '<div class="fallback">Loading the interactive view…</div></div>'
            )
    parts.append("</section>")
    return "".join(parts)


def _chapter(chapter: int, title: str, outputs: Sequence[ScenarioOutput], interactive: bool) -> str:
    mine = [o for o in outputs if o.chapter == chapter]
    body = "".join(_scenario_block(o, interactive) for o in mine)
    if not mine:
        body = f'<p class="note">No chapter {chapter} scenario has been run (or landed) yet.</p>'
    heading = f"<h2>Chapter {chapter}: {h.esc(title)}</h2>"
    return f'<section class="part chapter" id="chapter-{chapter}">{heading}{body}</section>'


def _sens_tables(tables: Sequence[SensitivityTable], missing: str) -> str:
    if not tables:
        return f'<p class="note">{h.esc(missing)}</p>'
    parts = []
    for t in tables:
        parts.append(f"<h4>{h.esc(t.title)}</h4>" + h.table(t.columns, t.rows))
        if t.note:
            parts.append(f'<p class="note">{h.esc(t.note)}</p>')
    return "".join(parts)


def _sensitivity(outputs: Sequence[ScenarioOutput]) -> str:
    k = _sens_tables(
        k_sensitivity(outputs),
        "No k-sensitivity output found (a scenario such as ch5-k-sensitivity writes it).",
    )
    cf = _sens_tables(
        cf_sensitivity(outputs), "No chapter 8 output found: the C_f readings have not been run."
    )
    return (
        '<section class="part" id="sensitivity"><h2>Sensitivity to the assumed constants</h2>'
        '<p class="note">The thesis gives neither the rotor thrust coefficient <code>k</code> '
        "(assumed 3.13e-5 N s², docs/model.md, Rotor mixer) nor a dimensionally consistent "
        "<code>C_f</code> (reading B, regularised, by default; reading A, literal, singular at "
        "K_anis = 1.7656; docs/model.md, Readings of the flex coefficient).</p>"
        f'<h3 id="sensitivity-k">Thrust coefficient k</h3>{k}<h3 id="sensitivity-cf">C_f '
        f"reading</h3>{cf}</section>"
    )


def _quantities(outputs: Sequence[ScenarioOutput]) -> str:
    rows: dict[tuple[str, str], list[str]] = {}
    for o in outputs:
        for key in (k for metrics in o.metrics.values() for k in metrics):
            q = lookup(key, o.plant)
            if q is not None and (o.plant, key) not in rows:
                rows[(o.plant, key)] = [o.plant, key, q.unit, q.description, q.thesis_ref or "—"]
    table = h.table(["plant", "metric", "unit", "description", "thesis"], list(rows.values()), cls="quantities")
    return (
        '<section class="part" id="quantities"><h2>Quantities</h2><p class="note">Every metric of the runs above '
        "with its unit (SI; <code>-</code>: dimensionless, a count or a flag) and the thesis equation or figure "
        "it reproduces. The time-series columns are listed in docs/quantities.md; each run directory carries "
        f"them with its data.</p>{table if rows else ''}</section>"
    )


def _errata(errata: Path | None) -> str:
    if errata is not None and errata.is_file():
        folder = errata.resolve().parent
        text = cite_relative_links(errata.read_text(encoding="utf-8"), folder, folder.name)
        body = markdown_to_html(text, heading_offset=2)
        name = f"{folder.name}/{errata.name}"
        source = (
            f'<p class="note">From <code>{h.esc(name)}</code> of the iicontrol repository; the files it '
            f"refers to are in the same folder (<code>{h.esc(folder.name)}/</code>).</p>"
        )
    else:
        body = h.table(["where", "correction"], [list(r) for r in BUILTIN_ERRATA])
        source = (
            '<p class="note">docs/errata.md was not found; its main entries are listed '
            "(the equations as implemented are in docs/model.md of the iicontrol repository).</p>"
        )
    return f'<section class="part errata" id="errata"><h2>Errata we corrected</h2>{source}{body}</section>'


def _provenance(out: Path, outputs: Sequence[ScenarioOutput]) -> str:
    prov = read_json(out / "provenance.json")
    origin = "of the reproduce run (provenance.json)"
    if not prov:
        prov = collect_provenance()
        origin = "at report time (no provenance.json)"
    items = "".join(f"<dt>{h.esc(k)}</dt><dd>{h.esc(_num(v) if not isinstance(v, str) else v)}</dd>"
                    for k, v in prov.items())  # fmt: skip
    rows = []
    for o in outputs:
        for variant in o.variants:
            sim = o.configs.get(variant, {}).get("sim", {})
            step = sim.get("dt", sim.get("ds"))
            rows.append(
                [
                    o.name,
                    variant,
                    fmt_number(sim.get("seed")),
                    fmt_number(step),
                    str(sim.get("integrator", "—")),
                    str(sim.get("control", "—")),
                    fmt_number(sim.get("duration")),
                ]
            )
    runs = h.table(
        ["scenario", "variant", "seed", "step (dt or ds)", "integrator", "control", "duration"], rows
    )
    return (
        '<section class="part" id="provenance"><h2>Provenance</h2><p class="note">Recorded '
        f"{h.esc(origin)}.</p>"
        f'<dl class="prov">{items}</dl><h3>Seeds and step sizes</h3>{runs}</section>'
    )


# --------------------------------------------------------------------------- entry point
def build_report(
    out: str | Path,
    path: str | Path | None = None,
    *,
    interactive: bool | None = None,
    errata: str | Path | None = None,
    title: str = "iicontrol: reproduction of Koesdwiady (2013), I&I control design for UAV",
) -> Path:
    """Write the self-contained HTML report of the outputs under ``out``.

    Args:
        out: Output tree of ``iicontrol reproduce`` (or of ``iicontrol run`` into subdirectories).
        path: Report file (default ``out/report.html``); written atomically.
        interactive: Include the plotly 3D views (default: when plotly is installed).
        errata: Markdown file of the errata (default ``docs/errata.md`` of the checkout).
        title: Page title.

    Returns:
        The path written.

    Raises:
        ConfigError: If ``out`` is not a directory.

    """
    out = Path(out)
    if not out.is_dir():
        raise ConfigError(f"report: {out} is not a directory (run `iicontrol reproduce --out {out}` first)")
    target = Path(path) if path is not None else out / "report.html"
    outputs = collect_outputs(out)
    js = None
    if interactive is not False:
        from .trajectory import plotly_js

        js = plotly_js()
    use_views = js is not None
    tuning = read_tuning(out)
    claims = evaluate_claims(outputs, checks=doubled_outputs(out, tuning))
    prov = read_json(out / "provenance.json")
    commit = prov.get("git_commit") or collect_provenance().get("git_commit")
    subtitle = h.esc(
        f"{len(outputs)} scenario outputs under {out.resolve()} · commit {commit} · "
        "corrected equations of docs/model.md; thesis figure numbers in each scenario"
    )
    nav = [("overview", "Overview"), ("claims", "Claims")]
    nav += [(f"chapter-{c}", f"Chapter {c}") for c in CHAPTERS]
    others = [o for o in outputs if o.chapter not in CHAPTERS]
    if others:
        nav.append(("chapter-other", "Other"))
    nav += [("sensitivity", "Sensitivity"), ("quantities", "Quantities"), ("errata", "Errata")]
    nav += [("provenance", "Provenance")]
    body = [_overview(out, outputs), _claims(claims, tuning_section(tuning))]
    body += [_chapter(c, t, outputs, use_views) for c, t in CHAPTERS.items()]
    if others:
        blocks = "".join(_scenario_block(o, use_views) for o in others)
        body.append(
            f'<section class="part chapter" id="chapter-other"><h2>Other scenarios</h2>{blocks}</section>'
        )
    errata_path = Path(errata) if errata is not None else default_errata_path()
    body += [_sensitivity(outputs), _quantities(outputs), _errata(errata_path), _provenance(out, outputs)]
    document = h.page(title, subtitle, nav, "\n".join(body), plotly_js=js)
    with atomic_file(target) as fh:
        fh.write(document)
    return target

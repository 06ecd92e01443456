"""HTML building blocks of the report: escaping, tables, embedded figures, the page shell.

The page is one self-contained file: styles and scripts inline, figures as
``data:image/png;base64`` URIs, no external resource of any kind (no CDN, no web
fonts), so it opens offline and in a sandboxed browser.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

CSS = """
:root { --fg:#1b1f24; --muted:#5b6470; --line:#d8dee4; --bg:#ffffff; --soft:#f6f8fa; --accent:#0b5cad; }
* { box-sizing: border-box; }
body { margin:0; font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color:var(--fg); background:var(--bg); }
header.top { background:#102a43; color:#fff; padding:18px 28px 10px; }
header.top h1 { margin:0 0 4px; font-size:24px; }
header.top p { margin:2px 0 8px; color:#d9e2ec; }
nav.toc { display:flex; flex-wrap:wrap; gap:6px 14px; padding:6px 0 4px; }
nav.toc a { color:#bcccdc; text-decoration:none; font-weight:600; }
nav.toc a:hover { color:#fff; text-decoration:underline; }
main { max-width:1280px; margin:0 auto; padding:8px 28px 60px; }
section.part { border-top:1px solid var(--line); margin-top:28px; padding-top:6px; }
h2 { font-size:21px; margin:14px 0 8px; }
h3 { font-size:17px; margin:18px 0 6px; }
h4 { font-size:15px; margin:14px 0 4px; }
a { color:var(--accent); }
p.note, .muted { color:var(--muted); }
table { border-collapse:collapse; margin:8px 0 14px; font-size:13px; }
th, td { border:1px solid var(--line); padding:4px 8px; text-align:left; vertical-align:top; }
th { background:var(--soft); font-weight:600; }
td.num { text-align:right; font-variant-numeric: tabular-nums; white-space:nowrap; }
.scroll { overflow-x:auto; }
code { background:var(--soft); padding:0 3px; border-radius:3px; font-size:92%; }
pre { background:var(--soft); padding:8px; overflow-x:auto; }
.badge { display:inline-block; border-radius:10px; padding:0 8px; font-size:12px; font-weight:600;
         border:1px solid transparent; white-space:nowrap; }
.v-confirmed, .s-ok { background:#e3f9e5; color:#0e5a1c; border-color:#a3d9a5; }
.v-refuted, .s-diverged, .s-error { background:#ffe3e3; color:#8a1c1c; border-color:#f1a9a9; }
.v-depends-on-tuning { background:#fff3c4; color:#7a4d00; border-color:#f0d37a; }
.v-partial { background:#e6f0ff; color:#1d3f73; border-color:#a9c4f1; }
.v-no-difference { background:#f0ebff; color:#47307a; border-color:#cbbdf0; }
.v-not-run, .v-not-comparable, .s-not-run { background:#eef0f3; color:#5b6470; border-color:#d8dee4; }
.t-holds { background:#e3f9e5; color:#0e5a1c; }
.t-fails { background:#ffe3e3; color:#8a1c1c; }
.t-tie { background:#f0ebff; color:#47307a; }
.t-not-run, .t-not-comparable { background:#eef0f3; color:#5b6470; }
div.tuning { margin:0 0 6px; }
span.detail { font-size:12px; }
.scenario { border:1px solid var(--line); border-radius:6px; padding:4px 16px 10px; margin:14px 0; }
.figures { display:grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr)); gap:12px; }
figure.fig { margin:0; border:1px solid var(--line); border-radius:4px; padding:6px; background:#fff; }
figure.fig img { width:100%; height:auto; display:block; }
figure.fig figcaption { font-size:12px; color:var(--muted); padding-top:4px; }
.traj3d { width:100%; min-height:520px; border:1px solid var(--line); border-radius:4px; margin:10px 0; }
.traj3d .fallback { padding:16px; color:var(--muted); }
dl.prov { display:grid; grid-template-columns: max-content 1fr; gap:2px 16px; font-size:14px; }
dl.prov dt { font-weight:600; }
dl.prov dd { margin:0; font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size:13px; }
.errata table { font-size:12.5px; }
@media print { .traj3d { display:none; } header.top { background:none; color:#000; } }
"""

VIEW_SCRIPT = """
(function () {
  function webglAvailable() {
    try {
      var c = document.createElement('canvas');
      var ctx = c.getContext('webgl') || c.getContext('experimental-webgl');
      return !!(window.WebGLRenderingContext && ctx);
    } catch (e) { return false; }
  }
  var views = document.querySelectorAll('.traj3d[data-source]');
  var gl = webglAvailable();
  views.forEach(function (el) {
    var fallback = el.querySelector('.fallback');
    if (typeof Plotly === 'undefined' || !gl) {
      if (fallback) {
        fallback.textContent = gl ? 'Interactive view unavailable (plotly not bundled).'
                                  : 'This browser has no WebGL: see the static 3D path figure above.';
      }
      el.setAttribute('data-rendered', 'no');
      return;
    }
    var fig = JSON.parse(document.getElementById(el.getAttribute('data-source')).textContent);
    if (fallback) { fallback.remove(); }
    Plotly.newPlot(el, fig.data, fig.layout, {responsive: true, displaylogo: false})
      .then(function () { el.setAttribute('data-rendered', 'yes'); });
  });
})();
"""


def esc(value: object) -> str:
    """HTML-escaped text of ``value``."""
    return html.escape(str(value), quote=True)


def slug(text: str) -> str:
    """Return an ``id``-safe slug of ``text``."""
    out = "".join(ch if ch.isalnum() else "-" for ch in text.lower())
    while "--" in out:
        out = out.replace("--", "-")
    return out.strip("-") or "x"


def badge(text: str, kind: str) -> str:
    """Return a coloured label; ``kind`` picks the CSS class (``v-<verdict>`` or ``s-<status>``)."""
    return f'<span class="badge {esc(kind)}">{esc(text)}</span>'


def table(header: Sequence[str], rows: Sequence[Sequence[str]], *, raw: bool = False, cls: str = "") -> str:
    """Return an HTML table; cells are escaped unless ``raw`` (then they are trusted HTML fragments)."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for cell in row:
            text = str(cell) if raw else esc(cell)
            numeric = not raw and _looks_numeric(str(cell))
            cells.append(f'<td class="num">{text}</td>' if numeric else f"<td>{text}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    klass = f' class="{esc(cls)}"' if cls else ""
    rows_html = "".join(body)
    inner = f"<thead><tr>{head}</tr></thead><tbody>{rows_html}</tbody>"
    return f'<div class="scroll"><table{klass}>{inner}</table></div>'


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def png_data_uri(path: Path) -> str:
    """Return a ``data:image/png;base64`` URI of a PNG file."""
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def figure(path: Path, caption: str, *, scenario: str) -> str:
    """Return an embedded figure (PNG as data URI) with its caption."""
    return (
        f'<figure class="fig" data-scenario="{esc(scenario)}" data-stem="{esc(path.stem)}">'
        f'<img alt="{esc(caption)}" '
        f'src="{png_data_uri(path)}"><figcaption>{esc(caption)}</figcaption></figure>'
    )


def page(
    title: str, subtitle: str, nav: Sequence[tuple[str, str]], body: str, *, plotly_js: str | None
) -> str:
    """Return the complete HTML document."""
    links = "".join(f'<a href="#{esc(anchor)}">{esc(label)}</a>' for anchor, label in nav)
    script = f"<script>{plotly_js}</script>" if plotly_js else ""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        '<link rel="icon" href="data:,">'
        f"<title>{esc(title)}</title><style>{CSS}</style>{script}</head>\n"
        f'<body><header class="top"><h1>{esc(title)}</h1><p>{subtitle}</p><nav '
        f'class="toc">{links}</nav></header>\n'
        f"<main>{body}</main>\n<script>{VIEW_SCRIPT}</script></body></html>\n"
    )

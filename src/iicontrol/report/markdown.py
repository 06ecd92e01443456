"""A small Markdown to HTML converter for the report's errata section (``docs/errata.md``).

Supports what the project's documents use: ATX headings (``#`` to ``######``),
paragraphs, unordered (``-``, ``*``) and ordered (``1.``) lists, pipe tables
with a ``|---|`` separator row, fenced code blocks, block quotes, horizontal
rules, and inline code, bold, italic and links. Everything is HTML-escaped
first, so the output can never carry markup from the source; link targets are
kept only for ``http(s)``, ``mailto`` and relative/fragment addresses.
:func:`cite_relative_links` turns links to the files beside a document into plain
references before the document is embedded alone in a page.

This avoids a dependency (``markdown``) for one section of one file.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_ULIST = re.compile(r"^(\s*)[-*+]\s+(.*)$")
_OLIST = re.compile(r"^(\s*)\d+[.)]\s+(.*)$")
_TABLE_SEP = re.compile(r"^\s*\|?\s*:?-{2,}:?\s*(\|\s*:?-{2,}:?\s*)*\|?\s*$")
_FENCE = re.compile(r"^\s*(```|~~~)")
_RULE = re.compile(r"^\s*([-*_])(\s*\1){2,}\s*$")
_SAFE_HREF = re.compile(r"^(https?://|mailto:|#|\.{0,2}/|[\w.-]+(/|\.|#|$))", re.IGNORECASE)
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
_SCHEME = re.compile(r"^[a-z][a-z0-9+.-]*:", re.IGNORECASE)
_CODE_SPAN = re.compile(r"(`[^`\n]+`)")


def github_anchor(title: str) -> str:
    """Return the anchor GitHub gives a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")


def _heading_titles(path: Path) -> dict[str, str]:
    """Map the GitHub anchor of every heading of the Markdown file ``path`` to its title (empty if unreadable)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError:
        return {}
    titles: dict[str, str] = {}
    for line in lines:
        heading = _HEADING.match(line)
        if heading:
            titles.setdefault(github_anchor(heading.group(2)), heading.group(2))
    return titles


def cite_relative_links(text: str, folder: Path, shown_as: str) -> str:
    """Replace the links of Markdown ``text`` to files beside it by plain references.

    A page that embeds one document alone cannot follow its links to the other files of
    its folder. Each such link ``[label](model.md#anchor)`` becomes
    ``label (`docs/model.md`, Section title)``, the title read from the target's
    headings (the anchor when the file or heading is missing); a label that only names
    the file becomes the reference itself. Absolute (``https:``, ``mailto:``) and
    in-page (``#...``) links, and anything inside code spans, are kept.

    Args:
        text: Markdown source.
        folder: Folder of the document, where its relative links point.
        shown_as: How the folder is named in the references (e.g. ``docs``).

    Returns:
        The Markdown source with relative links written out.

    """
    titles: dict[str, dict[str, str]] = {}

    def cite(match: re.Match[str]) -> str:
        label, href = match.group(1), match.group(2)
        if _SCHEME.match(href) or href.startswith("#"):
            return match.group(0)
        target, _, anchor = href.partition("#")
        reference = f"`{shown_as}/{target}`" if shown_as else f"`{target}`"
        if anchor:
            if target not in titles:
                titles[target] = _heading_titles(folder / target)
            reference += f", {titles[target].get(anchor, '#' + anchor)}"
        if label.strip("`") in (target, Path(target).name):
            return reference
        return f"{label} ({reference})"

    parts = _CODE_SPAN.split(text)
    return "".join(part if i % 2 else _LINK.sub(cite, part) for i, part in enumerate(parts))


def _inline(text: str) -> str:
    """Convert inline markup of one (unescaped) line fragment to HTML."""
    parts = re.split(r"(`[^`]+`)", text)
    out: list[str] = []
    for part in parts:
        if len(part) > 1 and part.startswith("`") and part.endswith("`"):
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
            continue
        s = html.escape(part, quote=True)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<em>\1</em>", s)
        s = re.sub(r"(?<![\w])_(?!\s)(.+?)(?<!\s)_(?![\w])", r"<em>\1</em>", s)
        s = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", _link, s)
        out.append(s)
    return "".join(out)


def _link(match: re.Match[str]) -> str:
    label, href = match.group(1), html.unescape(match.group(2))
    if not _SAFE_HREF.match(href) or href.lower().startswith(("javascript:", "data:")):
        return label
    return f'<a href="{html.escape(href, quote=True)}">{label}</a>'


def _split_row(line: str) -> list[str]:
    r"""Return the cells of a pipe-table row (``\\|`` is a literal bar; bars inside backticks are kept)."""
    s = line.strip()
    if s.startswith("|"):
        s = s[1:]
    if s.endswith("|") and not s.endswith("\\|"):
        s = s[:-1]
    cells, cur, in_code, i = [], [], False, 0
    while i < len(s):
        ch = s[i]
        if ch == "\\" and i + 1 < len(s) and s[i + 1] == "|":
            cur.append("|")
            i += 2
            continue
        if ch == "`":
            in_code = not in_code
        if ch == "|" and not in_code:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
        i += 1
    cells.append("".join(cur).strip())
    return cells


def markdown_to_html(text: str, *, heading_offset: int = 0) -> str:
    """Convert Markdown ``text`` to an HTML fragment (no ``<html>``/``<body>``).

    Args:
        text: Markdown source.
        heading_offset: Added to every heading level (capped at 6), to nest a document in a page.

    Returns:
        HTML fragment; headings carry ``id`` slugs prefixed ``md-``.

    """
    lines = text.replace("\r\n", "\n").split("\n")
    out: list[str] = []
    para: list[str] = []
    i = 0

    def flush_para() -> None:
        if para:
            out.append("<p>" + " ".join(_inline(p.strip()) for p in para) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        if _FENCE.match(line):
            flush_para()
            fence = _FENCE.match(line).group(1)  # type: ignore[union-attr]
            lang = line.strip()[3:].strip()
            body: list[str] = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith(fence):
                body.append(lines[i])
                i += 1
            cls = f' class="language-{html.escape(lang)}"' if lang else ""
            out.append(f"<pre><code{cls}>{html.escape(chr(10).join(body))}</code></pre>")
            i += 1
            continue
        if not line.strip():
            flush_para()
            i += 1
            continue
        heading = _HEADING.match(line)
        if heading:
            flush_para()
            level = min(len(heading.group(1)) + heading_offset, 6)
            content = heading.group(2)
            slug = re.sub(r"[^a-z0-9]+", "-", content.lower()).strip("-") or "section"
            out.append(f'<h{level} id="md-{slug}">{_inline(content)}</h{level}>')
            i += 1
            continue
        if _RULE.match(line):
            flush_para()
            out.append("<hr>")
            i += 1
            continue
        if "|" in line and i + 1 < len(lines) and _TABLE_SEP.match(lines[i + 1]):
            flush_para()
            header = _split_row(line)
            rows: list[list[str]] = []
            i += 2
            while i < len(lines) and "|" in lines[i] and lines[i].strip():
                rows.append(_split_row(lines[i]))
                i += 1
            head = "".join(f"<th>{_inline(c)}</th>" for c in header)
            body_rows = []
            for row in rows:
                cells = (row + [""] * len(header))[: len(header)]
                body_rows.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body_rows)}</tbody></table>")
            continue
        if line.lstrip().startswith(">"):
            flush_para()
            quote: list[str] = []
            while i < len(lines) and lines[i].lstrip().startswith(">"):
                quote.append(lines[i].lstrip()[1:].lstrip())
                i += 1
            inner = markdown_to_html(chr(10).join(quote), heading_offset=heading_offset)
            out.append(f"<blockquote>{inner}</blockquote>")
            continue
        if _ULIST.match(line) or _OLIST.match(line):
            flush_para()
            i = _list(lines, i, out)
            continue
        para.append(line)
        i += 1
    flush_para()
    return "\n".join(out)


def _list(lines: list[str], i: int, out: list[str]) -> int:
    """Convert the list starting at ``lines[i]`` (nested by indentation); return the next index."""
    first = _ULIST.match(lines[i]) or _OLIST.match(lines[i])
    if first is None:
        return i + 1
    indent = len(first.group(1))
    tag = "ul" if _ULIST.match(lines[i]) else "ol"
    same = _ULIST if tag == "ul" else _OLIST
    items: list[str] = []
    while i < len(lines):
        line = lines[i]
        m = _ULIST.match(line) or _OLIST.match(line)
        if m and len(m.group(1)) == indent and not same.match(line):
            break
        if m and len(m.group(1)) == indent:
            items.append(_inline(m.group(2).strip()))
            i += 1
        elif m and len(m.group(1)) > indent and items:
            nested: list[str] = []
            i = _list(lines, i, nested)
            items[-1] += "".join(nested)
        elif line.strip() and not m and items and line.startswith(" " * (indent + 2)):
            items[-1] += " " + _inline(line.strip())  # continuation line
            i += 1
        else:
            break
    out.append(f"<{tag}>" + "".join(f"<li>{it}</li>" for it in items) + f"</{tag}>")
    return i

"""MkDocs hooks: links to the example scripts, and the docstrings' roles as cross-references.

* The pages link the example scripts by their repository path (``../examples/own_controller.py``),
  which works when the Markdown is read in the repository; the built site has no such file, so the
  links are rewritten to the script's section of ``examples.md``, which includes each script whole.
* The docstrings name other objects with roles (``:func:`~iicontrol.api.simulate```), which
  mkdocstrings leaves as text: a fully qualified name becomes a cross-reference (resolved by
  mkdocs-autorefs when the object has a page, plain code otherwise; ``~`` shows the last
  component only), any other name plain code.
"""

from __future__ import annotations

import re

_EXAMPLE_LINK = re.compile(r"\]\(\.\./examples/([A-Za-z0-9_]+)\.py\)")
_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|data|attr|exc|obj|const):<code>(~?)([^<]+)</code>")


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Rewrite ``](../examples/NAME.py)`` to ``](examples.md#NAME)`` (the section id of that script)."""
    return _EXAMPLE_LINK.sub(lambda m: f"](examples.md#{m.group(1).replace('_', '-')})", markdown)


def _reference(match: re.Match) -> str:
    short, target = match.group(1) == "~", match.group(2).strip()
    shown = target.rsplit(".", 1)[-1] if short else target
    if target.startswith("iicontrol."):
        return f'<autoref identifier="{target}" optional><code>{shown}</code></autoref>'
    return f"<code>{shown}</code>"


def on_page_content(html: str, page, config, files) -> str:
    """Turn the roles left in the rendered docstrings into cross-references or code."""
    return _ROLE.sub(_reference, html)

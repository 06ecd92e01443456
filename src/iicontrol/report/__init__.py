"""The reproduction report: one self-contained HTML file.

- :func:`build_report` (:mod:`.builder`): ``out/report.html`` from an output tree;
- :mod:`.claims`: each thesis claim beside our measurement at each tuning (confirmed, refuted,
  no difference, depends on tuning);
- :mod:`.quantities`: the unit, description and thesis reference of every column and metric
  (docs/quantities.md);
- :mod:`.summary`: ``out/summary.csv`` and ``out/summary.md``;
- :mod:`.collect`: reading the run directories (docs/model.md, Run directories);
- :mod:`.sensitivity`, :mod:`.trajectory`, :mod:`.markdown`, :mod:`.provenance`, :mod:`.html`.

Heavy libraries (pandas, plotly) are imported only while a report is built.
"""

from __future__ import annotations

from typing import Any

__all__ = ["build_report", "evaluate_claims", "collect_outputs"]


def __getattr__(name: str) -> Any:
    if name == "build_report":
        from .builder import build_report

        return build_report
    if name == "evaluate_claims":
        from .claims import evaluate_claims

        return evaluate_claims
    if name == "collect_outputs":
        from .collect import collect_outputs

        return collect_outputs
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

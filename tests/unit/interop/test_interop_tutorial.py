"""Every Python block of docs/tutorial.md runs as written (in a scratch directory), in order.

The tutorial is user-facing: if an API it shows changes, this test fails. The printed numbers
are checked where the text states them.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parents[3] / "docs" / "tutorial.md"
BLOCK = re.compile(r"```python\n(.*?)```", re.DOTALL)


def python_blocks() -> list[str]:
    return BLOCK.findall(TUTORIAL.read_text(encoding="utf-8"))


def test_tutorial_has_the_sections_the_issue_asks_for():
    text = TUTORIAL.read_text(encoding="utf-8")
    for heading in ("Run a scenario", "Change gains", "Run a sweep", "Write your own controller"):
        assert heading in text
    assert len(python_blocks()) >= 6


@pytest.mark.slow
def test_tutorial_python_blocks_run(tmp_path, monkeypatch, capsys):
    pytest.importorskip("gymnasium")
    pytest.importorskip("control")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "tutorial"}
    for i, block in enumerate(python_blocks()):
        try:
            exec(compile(block, f"tutorial-block-{i}", "exec"), namespace)  # noqa: S102 - our own document
        except Exception as exc:  # pragma: no cover - the message names the failing block
            raise AssertionError(f"tutorial block {i} failed: {exc!r}\n{block}") from exc
    out = capsys.readouterr().out
    assert "(1001, 1) True" in out  # the .mat round trip of section 8
    assert (tmp_path / "out" / "tutorial-mat" / "timeseries.mat").is_file()
    assert namespace["res"].status == "ok"

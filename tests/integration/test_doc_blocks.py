"""Every code block of the README and the docs pages runs on its own.

Each ```python block runs in a fresh namespace, in a temporary working directory (the blocks write
``out/...`` relative to it). Each ``iicontrol ...`` line of a ```bash block is parsed by the real
command-line application (every option name and value type checked); the commands that finish in
seconds are also run, page by page in order in one temporary directory (so ``show`` finds what
``run`` wrote), with ``--set sim.duration=0.5`` appended to ``run`` and ``sweep`` and figures saved
as empty files (the figures have their own tests). A line whose comment says ``exit code N`` must
exit with N. ``docs/cli.md`` must have a section and an example for every registered command.

A block preceded by ``<!-- docs-test: skip ... -->`` (an excerpt of a package module, not a
program) is not run; the marker must give a reason.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = ("README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md")))
SKIP = re.compile(r"<!--\s*docs-test:\s*skip\b(?P<reason>[^>]*)-->\s*$")
FENCE = re.compile(r"^```(?P<lang>[A-Za-z0-9_+-]*)\s*$")
#: Commands that are only parsed: they take minutes (every scenario, an optimisation, a video) or need
#: what ``reproduce`` wrote; their own tests run them.
PARSE_ONLY = {"reproduce", "report", "tune", "animate"}
#: Appended to commands that simulate, so that a documented 30 s flight runs 0.5 s here.
SHORT = ("--set", "sim.duration=0.5")
SIMULATING = {"run", "sweep"}


@dataclass(frozen=True)
class Block:
    page: str
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    skip_reason: str | None

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"


def code_blocks(page: str) -> list[Block]:
    """The fenced blocks of a Markdown page, with the skip marker on the line before each (if any)."""
    lines = (ROOT / page).read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if opening is None:
            i += 1
            continue
        start, body = i, []
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        marker = SKIP.search(lines[start - 1]) if start > 0 else None
        reason = marker.group("reason").strip(" :,-") if marker else None
        blocks.append(Block(page, start + 1, opening.group("lang"), "\n".join(body) + "\n", reason))
        i += 1
    return blocks


ALL_BLOCKS = [b for page in PAGES for b in code_blocks(page)]
PYTHON = [b for b in ALL_BLOCKS if b.lang == "python"]
SHELL = [b for b in ALL_BLOCKS if b.lang in ("bash", "sh", "console")]


def command_lines(block: Block) -> list[tuple[list[str], int]]:
    """The ``iicontrol`` command lines of a shell block: (argv after ``iicontrol``, expected exit code)."""
    joined = block.code.replace("\\\n", " ")
    commands = []
    for raw in joined.splitlines():
        words = shlex.split(raw, comments=True)
        if not words or words[0] != "iicontrol":
            continue
        code = re.search(r"exit code (\d+)", raw.partition(" #")[2])
        commands.append((words[1:], int(code.group(1)) if code else 0))
    return commands


def test_the_pages_have_blocks_and_every_skip_gives_a_reason():
    assert {b.page for b in PYTHON} >= {"README.md", "docs/tutorial.md"}
    assert any(command_lines(b) for b in SHELL if b.page == "docs/cli.md")
    for block in ALL_BLOCKS:
        assert block.skip_reason is None or block.skip_reason, f"{block.id}: docs-test skip without a reason"


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """A temporary working directory, figures saved as empty files, no interactive backend."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    def placeholder(self, fname, *args, **kwargs):
        if isinstance(fname, (str, os.PathLike)):
            Path(fname).write_bytes(b"")

    def empty_figure(runs, path_stem, *args, **kwargs):
        paths = [Path(f"{path_stem}.png"), Path(f"{path_stem}.svg")]
        for path in paths:
            path.write_bytes(b"")
        return paths

    from iicontrol.plots import sets

    monkeypatch.setattr(Figure, "savefig", placeholder)
    for stem in list(sets.FIGURES):  # the run and comparison figures: not even laid out
        monkeypatch.setitem(sets.FIGURES, stem, empty_figure)
    monkeypatch.chdir(tmp_path)
    return tmp_path


NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|True|False")


def _tolerance(token: str) -> float:
    """Half a unit in the last written digit: ``-15.22`` -> 0.005, ``1001`` -> 0.5, ``1.29e-3`` -> 5e-6."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def check_printed_claim(comment: str, printed: str) -> str | None:
    """Compare a ``print(...)  # CLAIM`` comment with what was printed; return the mismatch, or None.

    The claim is the comment up to its first ``": "``. ``~X`` claims a value of about X: at most 10 X.
    Otherwise, when the claim holds as many numbers (and True/False) as the output, each must match to
    the digits written. A comment without numbers (a unit, a remark) claims nothing.
    """
    claim = comment.partition(": ")[0].strip()
    values = NUMBER.findall(printed)
    if claim.startswith("~"):
        bound = float(NUMBER.findall(claim)[0])
        if len(values) != 1 or abs(float(values[0])) > 10 * abs(bound):
            return f"printed {printed!r}, documented about {claim[1:]}"
        return None
    expected = NUMBER.findall(claim)
    if not expected or len(expected) != len(values):
        return None
    for want, got in zip(expected, values, strict=True):
        if want in ("True", "False") or got in ("True", "False"):
            if want != got:
                return f"printed {printed!r}, documented {claim!r}"
        elif abs(float(got) - float(want)) > _tolerance(want):
            return f"printed {printed!r}, documented {claim!r}"
    return None


@pytest.mark.parametrize("block", [b for b in PYTHON if b.skip_reason is None], ids=lambda b: b.id)
def test_python_block_runs_on_its_own(block, in_tmp):
    """The block runs in a fresh namespace, and what each ``print(...)  # CLAIM`` prints matches its claim."""
    import sys

    source = block.code.splitlines()
    printed: list[tuple[int, str]] = []

    def recording_print(*args, **kwargs):
        out = io.StringIO()
        print(*args, **{**kwargs, "file": out})
        printed.append((sys._getframe(1).f_lineno, out.getvalue().strip()))

    namespace = {"__name__": "__doc_block__", "print": recording_print}
    exec(compile(block.code, block.id, "exec"), namespace)  # noqa: S102
    mismatches = []
    for line, text in printed:
        code, hash_, comment = source[line - 1].partition("  #")
        problem = check_printed_claim(comment, text) if hash_ and "print(" in code else None
        if problem:
            mismatches.append(f"{block.page}:{block.line + line}: {problem}")
    assert not mismatches, "\n".join(mismatches)


def test_printed_claims_are_checked_to_the_digits_written():
    assert check_printed_claim(" (1001, 1) True", "(1001, 1) True") is None
    assert check_printed_claim(" (1001, 1) True", "(1001, 1) False") is not None
    assert check_printed_claim(" [-15.22 -8.14 0]", "[-15.2173913  -8.13953488  -1.2e-16]") is None
    assert check_printed_claim(" [-15.22 -8.14 0]", "[-15.2273913  -8.13953488  0.]") is not None
    assert check_printed_claim(" ~1e-11 m", "1.5e-12") is None
    assert check_printed_claim(" ~1e-11 m", "3e-10") is not None
    assert check_printed_claim(" 0.0 0.0 1.0: starts on the figure-8", "0.0 0.0 1.0") is None
    assert check_printed_claim(" m", "0.0641") is None  # a unit claims nothing


def _parse(argv: list[str]) -> None:
    """Parse ``iicontrol ARGV`` with the real application, running nothing (option names and types checked)."""
    import typer

    from iicontrol.cli import app

    group = typer.main.get_command(app)
    with group.context_class(group, info_name="iicontrol") as ctx:
        command = group.get_command(ctx, argv[0])
        assert command is not None, f"unknown command {argv[0]!r}"
        command.make_context(argv[0], list(argv[1:]), parent=ctx).close()


SHELL_PAGES = sorted({b.page for b in SHELL if b.skip_reason is None and command_lines(b)})


@pytest.mark.parametrize("page", SHELL_PAGES)
def test_shell_commands_of_a_page_parse_and_run(page, in_tmp):
    """The page's command lines in order, in one folder, as a reader following the page would type them."""
    from iicontrol.cli import main

    not_written: list[str] = []  # the --out folders of commands only parsed
    for block in (b for b in SHELL if b.page == page and b.skip_reason is None):
        for argv, expected in command_lines(block):
            shown = "iicontrol " + " ".join(argv)
            if argv and not argv[0].startswith("-"):
                if expected == 0:
                    _parse(argv)
                if argv[0] in PARSE_ONLY:
                    not_written += [argv[i + 1] for i, word in enumerate(argv[:-1]) if word == "--out"]
                    continue
                if any(word.startswith(folder) for word in argv for folder in not_written):
                    continue  # reads what a command only parsed would have written
                if argv[0] in SIMULATING:
                    argv = [*argv, *SHORT]
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
                code = main(argv)
            assert code == expected, f"{block.id}: `{shown}` exited {code}, expected {expected}: {err.getvalue()}"


def test_the_command_line_page_documents_every_command_with_an_example():
    import typer

    from iicontrol.cli import app

    group = typer.main.get_command(app)
    with group.context_class(group, info_name="iicontrol") as ctx:
        names = group.list_commands(ctx)
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    examples = {argv[0] for b in SHELL if b.page == "docs/cli.md" for argv, _ in command_lines(b) if argv}
    for name in names:
        assert f"## iicontrol {name}\n" in text, f"docs/cli.md has no section for `iicontrol {name}`"
        assert name in examples, f"docs/cli.md has no example of `iicontrol {name}`"

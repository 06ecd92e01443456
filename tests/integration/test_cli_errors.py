"""Every error of the command line is one line: bad values, near misses, unreadable files, Ctrl-C, internal errors.

Also: ``show`` reads sweep folders, and ``list`` never shortens a name at 80 columns.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from iicontrol.cli import main
from iicontrol.cli.common import INTERRUPTED_MESSAGE
from iicontrol.scenarios.registry import list_scenarios

SHORT = ["--set", "sim.duration=0.05"]


def entries(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def error_line(capsys) -> str:
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


# --------------------------------------------------------------------------- bad values and near misses
BAD_RUNS = {
    "boolean mass": (
        ["ch5-nominal", "--set", "plant.m=true"],
        "error: ch5-nominal/ii: plant.m: must be a number, not a boolean (got True)",
    ),
    "mistyped runner setting": (
        ["ch5-uncertain-below", "--set", "uncertain.amplitud=0.3"],
        "error: ch5-uncertain-below: uncertain.amplitud: unknown key (allowed keys of [uncertain]: ",
    ),
    "old extra table": (
        ["ch5-uncertain-below", "--set", "extra.amplitud=0.3"],
        "(did you mean 'uncertain.amplitude'?)",
    ),
    "rounded drilling distance": (
        ["ch8-ii-case1", "--set", "sim.ds=0.007", "--set", "sim.duration=20"],
        "sim: duration 20.0 must be a whole number of steps ds = 0.007",
    ),
    "scenario near miss": (
        ["ch5-nominl"],
        "error: unknown scenario 'ch5-nominl' (did you mean 'ch5-nominal'?); allowed:",
    ),
    "variant near miss": (["ch5-nominal", "--variant", "backsteping"], "(did you mean 'backstepping'?)"),
}


@pytest.mark.parametrize("case", list(BAD_RUNS))
def test_bad_run_input_is_one_line_exit_2_and_nothing_written(tmp_path: Path, capsys, case: str) -> None:
    args, expected = BAD_RUNS[case]
    out = tmp_path / "out"
    assert main(["run", args[0], *SHORT, *args[1:], "--out", str(out)]) == 2  # the case's --set comes last
    line = error_line(capsys)
    assert line.startswith("error: ") and expected in line, line
    assert entries(tmp_path) == []


# --------------------------------------------------------------------------- show: files read are checked
BAD_FILES = {
    "truncated summary": ("summary.json", b'{"variants": {"ii": {"pos_err_rms": 0.0', "is not valid JSON"),
    "not UTF-8": ("metrics.json", b'{"status": "\xff\xfe"}', "is not UTF-8 text"),
    "empty metrics": ("metrics.json", b"", "is not valid JSON"),
    "metrics as a list": ("metrics.json", b"[1, 2, 3]", "expected an object of metric name -> value (got list)"),
    "summary without variants": ("summary.json", b'{"scenario": "x"}', "expected 'variants'"),
    "variant as a number": ("summary.json", b'{"variants": {"ii": 3}}', "variant 'ii': expected an object"),
    "metric as an object": ("metrics.json", b'{"pos_err_rms": {"a": 1}}', "metric 'pos_err_rms' is a dict"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_show_of_a_damaged_file_names_it(tmp_path: Path, capsys, case: str) -> None:
    name, content, expected = BAD_FILES[case]
    (tmp_path / name).write_bytes(content)
    assert main(["show", str(tmp_path)]) == 2
    line = error_line(capsys)
    assert line.startswith(f"error: show: {tmp_path / name}") and expected in line, line


def test_show_of_a_damaged_config_toml_names_it(tmp_path: Path, capsys) -> None:
    (tmp_path / "summary.json").write_text(json.dumps({"variants": {"ii": {"pos_err_rms": 0.1}}}))
    (tmp_path / "ii").mkdir()
    (tmp_path / "ii" / "config.toml").write_bytes(b"[sim\nduration = ")
    assert main(["show", str(tmp_path)]) == 2
    assert error_line(capsys).startswith(f"error: show: {tmp_path / 'ii' / 'config.toml'} is not valid TOML")


def test_show_of_a_file_or_a_missing_path(tmp_path: Path, capsys) -> None:
    (tmp_path / "file").write_text("x")
    assert main(["show", str(tmp_path / "file")]) == 2
    assert "is not a directory" in error_line(capsys)
    assert main(["show", str(tmp_path / "missing")]) == 2
    assert error_line(capsys) == f"error: show: {tmp_path / 'missing'} does not exist"


def test_show_reads_a_sweep_folder(tmp_path: Path, capsys) -> None:
    out = tmp_path / "mu-sweep"
    grid = ["--grid", "inner.mu=4:12:3"]
    assert main(["sweep", "ch5-nominal", "--variant", "ii", *grid, *SHORT, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "sweep of ch5-nominal" in text and "complete, 3 runs in 1 chunks" in text
    assert "grid inner.mu: 3 values, [4, 8, 12]" in text
    row = next(line for line in text.splitlines() if line.strip("│ ").startswith("ii "))
    assert row.split("│")[1:5] == [" ii      ", " 3    ", " 3      ", " 0        "]


def test_show_of_a_damaged_sweep_manifest(tmp_path: Path, capsys) -> None:
    (tmp_path / "sweep.json").write_text('{"fingerprint": "abc", "status": "runn')
    assert main(["show", str(tmp_path)]) == 2
    assert error_line(capsys).startswith(f"error: show: {tmp_path / 'sweep.json'} is not valid JSON")


# --------------------------------------------------------------------------- list
def test_list_never_shortens_a_name_at_80_columns(monkeypatch, capsys) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    assert max(len(line) for line in text.splitlines()) <= 80
    words = {word.strip("│┃,") for line in text.splitlines() for word in line.split()}
    for row in list_scenarios():
        assert row["name"] in words
        for variant in row["variants"].split(", "):
            assert variant in words, variant


def test_list_plain_prints_one_line_per_scenario(capsys) -> None:
    assert main(["list", "--plain"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = list_scenarios()
    assert [line.split("\t") for line in lines] == [
        [row["name"], row["thesis"], row["variants"], row["description"]] for row in rows
    ]


# --------------------------------------------------------------------------- Ctrl-C and internal errors
def test_ctrl_c_says_what_was_kept_and_exits_130(tmp_path: Path, monkeypatch, capsys) -> None:
    import iicontrol.experiments.registry

    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(iicontrol.experiments.registry, "run_scenario", interrupted)
    assert main(["run", "ch5-nominal", "--out", str(tmp_path / "out")]) == 130
    assert error_line(capsys) == INTERRUPTED_MESSAGE
    assert INTERRUPTED_MESSAGE.startswith("interrupted: ") and "nothing partial was published" in INTERRUPTED_MESSAGE


def test_an_internal_error_prints_one_line_and_where_the_traceback_is(tmp_path: Path, monkeypatch, capsys) -> None:
    import iicontrol.compile_cache
    import iicontrol.experiments.registry

    def broken(*_args, **_kwargs):
        raise RuntimeError("something\nunexpected")

    monkeypatch.setattr(iicontrol.experiments.registry, "run_scenario", broken)
    monkeypatch.setattr(iicontrol.compile_cache, "CACHE_ROOT", tmp_path / "cache")
    assert main(["run", "ch5-nominal", "--out", str(tmp_path / "out")]) == 1
    line = error_line(capsys)
    prefix = "internal error: RuntimeError: something; unexpected; full traceback in "
    assert line.startswith(prefix)
    log = Path(line.removeprefix(prefix))
    assert log.parent == tmp_path / "cache" / "logs"
    text = log.read_text()
    assert "Traceback (most recent call last)" in text and "RuntimeError: something" in text and "broken" in text


def test_the_traceback_goes_to_a_temporary_folder_when_the_cache_is_a_file(tmp_path: Path, monkeypatch, capsys) -> None:
    import iicontrol.compile_cache
    import iicontrol.experiments.registry

    def broken(*_args, **_kwargs):
        raise RuntimeError("boom")

    blocker = tmp_path / "cache"
    blocker.write_text("a file")
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(iicontrol.compile_cache.tempfile, "tempdir", None)
    monkeypatch.setattr(iicontrol.experiments.registry, "run_scenario", broken)
    monkeypatch.setattr(iicontrol.compile_cache, "CACHE_ROOT", blocker)
    assert main(["run", "ch5-nominal"]) == 1
    log = Path(error_line(capsys).split("full traceback in ")[1])
    assert log.is_relative_to(tmp_path / "tmp") and "RuntimeError: boom" in log.read_text()

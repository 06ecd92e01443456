"""Fuzzing ``iicontrol run``: any ``--set`` key and value, any ``--out`` path gives exit code 0 or 2, never a traceback.

The command line runs in-process (:func:`iicontrol.cli.main`) for 50 steps of ch5-nominal's ``ii``
variant and of ch8-l1-case1's ``l1-adaptive`` variant; the figures are replaced by a stub (drawing
them is tested in test_cli.py), so each example costs a fraction of a second once the kernels are
loaded. Keys are real dotted keys of the
configuration and the runner, near misses of them, and garbage; values are numbers, booleans,
strings, nan, inf, huge, empty and lists. ``--out`` paths are files, folders under files,
``/proc``, ``/sys`` and ``/dev`` entries, over-long names and paths (every one of them, not a
sample) and names of odd characters.
"""

from __future__ import annotations

import tempfile
import types
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from iicontrol.cli import main
from iicontrol.drilling.config import DrillingConfig
from iicontrol.quadrotor.config import QuadrotorConfig
from iicontrol.quadrotor.params import PLANT_PARAM_NAMES
from iicontrol.validation import ConfigTable

QUADROTOR = ["ch5-nominal", "--variant", "ii", "--set", "sim.duration=0.05", "--set", "sim.dt=0.001"]
DRILLING = ["ch8-l1-case1", "--variant", "l1-adaptive", "--set", "sim.duration=0.05", "--set", "sim.ds=0.001"]
"""Scenario and settings appended last, so that every example simulates 50 steps whatever the fuzzed keys say."""


def tables_of(annotation) -> list[type[ConfigTable]]:
    """The tables a field's type holds (the members of a tagged union too)."""
    if typing.get_origin(annotation) is typing.Annotated:
        return tables_of(typing.get_args(annotation)[0])
    if isinstance(annotation, type) and issubclass(annotation, ConfigTable):
        return [annotation]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [t for arg in typing.get_args(annotation) for t in tables_of(arg)]
    return []


def dotted_keys(model: type[ConfigTable], prefix: str = "") -> list[str]:
    """Every dotted key of a configuration model (``uncertainty.<parameter>.<field>`` for three plant parameters)."""
    keys = []
    for name, field in model.model_fields.items():
        key = f"{prefix}{field.alias or name}"
        annotation = field.annotation
        if tables_of(annotation):
            keys += [k for table in tables_of(annotation) for k in dotted_keys(table, key + ".")]
        elif typing.get_origin(annotation) is dict and tables_of(typing.get_args(annotation)[1]):
            entry = tables_of(typing.get_args(annotation)[1])[0]
            keys += [k for p in PLANT_PARAM_NAMES[:3] for k in dotted_keys(entry, f"{key}.{p}.")]
        else:
            keys.append(key)
    return sorted(set(keys))


QUADROTOR_KEYS = dotted_keys(QuadrotorConfig) + ["uncertain.amplitude", "extra.amplitud"]
DRILLING_KEYS = dotted_keys(DrillingConfig) + ["cf_readings.cases", "inner.gama"]


@st.composite
def near_miss(draw, real_keys: list[str]) -> str:
    key = draw(st.sampled_from(real_keys))
    i = draw(st.integers(0, len(key) - 1))
    edit = draw(st.sampled_from(["drop", "double", "swap"]))
    if edit == "drop":
        return key[:i] + key[i + 1 :]
    if edit == "double":
        return key[: i + 1] + key[i:]
    return key[:i] + key[i + 1 : i + 2] + key[i : i + 1] + key[i + 2 :]


def keys(real_keys: list[str]) -> st.SearchStrategy[str]:
    """Real keys, near misses of them, and garbage."""
    garbage = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_.=[]\"' 0123456789-", max_size=24)
    return st.one_of(st.sampled_from(real_keys), near_miss(real_keys), garbage)


NUMBERS = st.one_of(
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=4).map(lambda v: "[" + ", ".join(map(repr, v)) + "]"),
)
WORDS = st.sampled_from(
    ["true", "false", "nan", "inf", "-inf", "+inf", "1e400", "-1e400", "", '""', "''", "[]", "{}", "[true, 1, 1]",
     "9" * 400, "0", "-0.0", "1e-320", "helix", "setpoint", "quaternion", "physical", "sampled", "none", "sine",
     "gauss", "ii", "luenberger", "l1-adaptive", "backstepping", "heun", "euler", "{a = 1}", "[[1, 2], [3]]"]
)  # fmt: skip
VALUES = st.one_of(NUMBERS, WORDS, st.text(max_size=16))


@pytest.fixture(scope="module")
def no_figures():
    """Figures replaced by a stub for the whole module (hypothesis reruns the test body many times)."""
    import iicontrol.experiments.common
    import iicontrol.plots.runs

    def stub(*_args, **_kwargs):
        return []

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(iicontrol.plots.runs, "draw_run_figures", stub)
        patch.setattr(iicontrol.experiments.common, "draw_comparison", stub)
        yield


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def check(code: int, out: str, err: str) -> None:
    assert code in (0, 2), (code, err)
    assert "Traceback" not in out + err, err
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip()]
        # one ``error:`` line, or click's usage message (its last line is ``Error: ...``)
        assert len(lines) == 1 and lines[0].startswith("error: ") or lines[-1].startswith("Error: "), err


def fuzz(examples: int):
    """Settings of a fuzz test: a bounded number of examples, no deadline, no example database on disk."""
    return settings(
        max_examples=examples, deadline=None, database=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture],
    )  # fmt: skip


def check_sets(assignments: list[tuple[str, str]], fixed: list[str], root: Path, capsys) -> None:
    out = Path(tempfile.mkdtemp(dir=root)) / "out"
    sets = [arg for key, value in assignments for arg in ("--set", f"{key}={value}")]
    code, stdout, stderr = run_cli(["run", fixed[0], *sets, *fixed[1:], "--out", str(out)], capsys)
    check(code, stdout, stderr)
    if code == 2:
        assert not out.exists()


@fuzz(15)
@given(assignments=st.lists(st.tuples(keys(QUADROTOR_KEYS), VALUES), min_size=1, max_size=3))
def test_any_quadrotor_set_gives_0_or_2(assignments, tmp_path: Path, capsys, no_figures) -> None:
    check_sets(assignments, QUADROTOR, tmp_path, capsys)


@fuzz(10)
@given(assignments=st.lists(st.tuples(keys(DRILLING_KEYS), VALUES), min_size=1, max_size=3))
def test_any_drilling_set_gives_0_or_2(assignments, tmp_path: Path, capsys, no_figures) -> None:
    check_sets(assignments, DRILLING, tmp_path, capsys)


SPECIAL_OUT = [
    "{root}/a-file", "{root}/a-file/sub", "/proc/self/status/x", "/proc/version", "/proc/new-dir", "/dev/null",
    "/dev/null/x", "/sys/kernel/x", "{root}/" + "n" * 300, "{root}/" + "d" * 200 + "/" + "e" * 200 + "/f",
    "{root}/x/../a-file", "{root}/..", "{root}/trailing-slash/", "{root}/" + "/".join(["p" * 250] * 20),
]  # fmt: skip
"""``--out`` values that are not plain new folders (``{root}``: a fresh folder holding the user's ``a-file``)."""


def out_root(tmp_path: Path) -> Path:
    root = Path(tempfile.mkdtemp(dir=tmp_path))
    (root / "a-file").write_text("the user's file")
    return root


@pytest.mark.parametrize("template", SPECIAL_OUT, ids=lambda t: t.replace("{root}", "ROOT")[:40])
def test_a_special_out_gives_0_or_2(template: str, tmp_path: Path, capsys, no_figures) -> None:
    root = out_root(tmp_path)
    code, stdout, stderr = run_cli(["run", *QUADROTOR, "--out", template.format(root=root)], capsys)
    check(code, stdout, stderr)
    assert (root / "a-file").read_text() == "the user's file"


# odd characters, kept inside the root folder (no ``/``, so no absolute path and no ``..`` component)
ODD_NAMES = st.text(min_size=1, max_size=30).filter(lambda t: not set(t) & {"\0", "/"} and t not in (".", ".."))


@fuzz(10)
@given(name=ODD_NAMES)
def test_an_out_with_odd_characters_gives_0_or_2(name: str, tmp_path: Path, capsys, no_figures) -> None:
    root = out_root(tmp_path)
    code, stdout, stderr = run_cli(["run", *QUADROTOR, "--out", str(root / "odd" / name)], capsys)
    check(code, stdout, stderr)
    assert (root / "a-file").read_text() == "the user's file"

"""The command line says when it compiles kernels (first run on a fresh cache) and how long it took; else nothing."""

from __future__ import annotations

import re

from numba import njit

from iicontrol import compile_cache
from iicontrol.cli.compile_notice import compile_notice


def test_a_compilation_is_announced_with_its_duration(capsys):
    compile_cache.configure_numba_cache()  # registers the compile timer (idempotent)

    @njit
    def fresh(x):  # never compiled before: compiling it fires numba's compile event
        return x * 2.0 + 1.0

    before = compile_cache.compile_seconds()
    with compile_notice():
        assert fresh(2.0) == 5.0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "compiling the simulation kernels (first run only" in err[0]
    seconds = float(re.fullmatch(r"iicontrol: compiled the kernels in ([0-9.]+) s", err[1]).group(1))
    assert compile_cache.compile_seconds() > before
    assert abs(seconds - compile_cache.compile_seconds()) < 0.05 + 1e-9


def test_nothing_is_printed_when_nothing_compiles(capsys):
    compile_cache.configure_numba_cache()

    @njit
    def ready(x):
        return x + 1.0

    ready(1.0)  # compiled before the command
    with compile_notice():
        assert ready(2.0) == 3.0
    assert capsys.readouterr().err == ""

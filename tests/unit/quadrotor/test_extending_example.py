"""docs/extending.md, section 6: the ``euler-pid`` example in plain Python agrees with the compiled registry row.

The code block of the section is executed as printed (with a shorter duration); its
:class:`EulerPID` runs through :func:`~iicontrol.quadrotor.python_loop.simulate_python` and must
reproduce the compiled ``euler-pid`` controller to 1e-12 on every shared column, the controller
states included, on the nominal loop and on one with sensor noise, an observer, a disturbance,
uncertain parameters and sampled control.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from iicontrol.api import make_config, simulate
from iicontrol.quadrotor.python_loop import AttitudeController, simulate_python

DOC = Path(__file__).resolve().parents[3] / "docs" / "extending.md"
SECTION = "## 6. The same controller in plain Python"
#: Python path vs compiled engine, relative to each column's scale.
AGREEMENT = 1e-12


def _example_code() -> str:
    text = DOC.read_text(encoding="utf-8")
    assert SECTION in text
    block = text.split(SECTION, 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    return block.replace("sim__duration=3.0", "sim__duration=1.0").replace("print(", "(")


@pytest.fixture(scope="module")
def example() -> dict:
    namespace: dict = {}
    exec(compile(_example_code(), "docs/extending.md-section-6", "exec"), namespace)  # as printed
    return namespace


def assert_paths_agree(python, compiled) -> None:
    assert python.status == compiled.status == "ok"
    shown = [name for name in compiled.columns if name in python.columns]
    assert {"phi", "tau_p", "Omega", "int_e_phi", "int_e_theta", "int_e_psi"} <= set(shown)
    for name in shown:
        scale = max(1.0, np.abs(compiled[name]).max())
        np.testing.assert_allclose(python[name], compiled[name], atol=AGREEMENT * scale, rtol=0, err_msg=name)
    for key in ("pos_err_rms", "att_err_rms", "effort_tau"):
        assert python.metrics[key] == pytest.approx(compiled.metrics[key], rel=AGREEMENT)


def test_the_documented_python_controller_reproduces_the_compiled_row(example):
    assert isinstance(example["EulerPID"](), AttitudeController)
    assert example["cfg"].inner.controller == "euler-pid"
    assert len(example["python"]["t"]) == 1001
    assert_paths_agree(example["python"], example["compiled"])
    # it is a controller that does something: the 0.19 rad roll error of the start is mostly gone after 1 s
    error = np.abs(example["compiled"]["phi"] - example["compiled"]["phi_ref"])
    assert error[0] > 0.1 > 10 * error[-1]


def test_the_paths_agree_with_noise_observer_disturbance_and_sampled_control(example):
    cfg = make_config(
        "ch5-nominal", "ii", inner__controller="euler-pid", sim__duration=1.0, sim__control="sampled",
        sensor__position_sigma=0.01, sensor__attitude_sigma=0.002, sensor__body_rate_sigma=0.01,
        observer__kind="luenberger", disturbance__kind="uniform", sim__seed=5,
        uncertainty__k_r__amplitude=0.3, uncertainty__k_r__frequency=2.0,
    )  # fmt: skip
    assert_paths_agree(simulate_python(cfg, example["EulerPID"]()), simulate(cfg))

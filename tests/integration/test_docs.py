"""The documentation site builds with warnings as errors, and its API reference holds the public API."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _require_docs_extra() -> None:
    missing = [m for m in ("mkdocs", "mkdocstrings_handlers") if importlib.util.find_spec(m) is None]
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"the docs extra is not installed ({', '.join(missing)}): pip install -e '.[docs]'")
        pytest.skip("the docs extra is not installed: pip install -e '.[docs]'")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """``mkdocs build --strict`` (as ``make docs``) into a temporary folder, once."""
    _require_docs_extra()
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out), "--config-file", "mkdocs.yml"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-4000:]
    return out


def _ids(page: Path) -> set[str]:
    return set(re.findall(r'id="([^"]+)"', page.read_text(encoding="utf-8")))


def test_every_docs_page_is_in_the_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = [p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")]
    assert pages
    for page in pages:
        assert re.search(rf":\s*{re.escape(page)}\s*$", nav, re.MULTILINE), f"docs/{page} is not in mkdocs.yml's nav"


def test_the_site_has_every_page_and_the_api_reference(site):
    assert (site / "index.html").is_file()
    for page in ("tutorial", "cli", "model", "errata", "design", "extending", "examples"):
        assert (site / page / "index.html").is_file(), page
    api = site / "api"
    expected = {
        "api": ["iicontrol.api.run", "iicontrol.api.make_config", "iicontrol.api.simulate", "iicontrol.api.bound"],
        "quadrotor": [
            "iicontrol.quadrotor.config.QuadrotorConfig", "iicontrol.quadrotor.simulate.simulate",
            "iicontrol.quadrotor.simulate.initial_position", "iicontrol.quadrotor.references.Trajectory",
            "iicontrol.quadrotor.python_loop.simulate_python",
        ],
        "controllers": [
            "iicontrol.quadrotor.controllers.registry.controller_names",
            "iicontrol.quadrotor.controllers.interface.AttitudeInputs",
        ],
        "analysis": ["iicontrol.analysis.robustness.bound_report", "iicontrol.analysis.sweep.run_sweep"],
        "interop-control": ["iicontrol.interop.control.closed_loop_system", "iicontrol.interop.control.plant_system"],
        "interop-gym": ["iicontrol.interop.gym_env.QuadrotorTrackEnv"],
        "result": ["iicontrol.sim.result.Result"],
        "errors": ["iicontrol.errors.ConfigError", "iicontrol.errors.UnknownNameError"],
        "drilling": ["iicontrol.drilling.simulate.simulate_drilling"],
        "scenarios": ["iicontrol.scenarios.registry.load_scenario"],
    }  # fmt: skip
    for page, objects in expected.items():
        ids = _ids(api / page / "index.html")
        missing = [name for name in objects if name not in ids]
        assert not missing, f"api/{page}: {missing} not documented"
    # docstrings are rendered, not just the names: the Args section of make_config
    text = (api / "api" / "index.html").read_text(encoding="utf-8")
    assert "ConfigError" in text and "Parameters" in text


def test_example_links_point_at_the_examples_page(site):
    tutorial = (site / "tutorial" / "index.html").read_text(encoding="utf-8")
    assert "../examples/#own-controller" in tutorial
    examples = (site / "examples" / "index.html").read_text(encoding="utf-8")
    assert "EulerPID" in examples and "pd_policy" in examples  # the scripts are included whole
    assert "--8&lt;--" not in examples


def test_docstring_roles_become_cross_references(site):
    pages = sorted((site / "api").rglob("index.html"))
    role = re.compile(r":(func|class|mod|meth|data|attr|exc):<code>")
    left = [p.parent.name for p in pages if role.search(p.read_text(encoding="utf-8"))]
    assert not left, f"roles left as text in api/{left}"
    api = (site / "api" / "api" / "index.html").read_text(encoding="utf-8")
    assert 'href="../quadrotor/#iicontrol.quadrotor.simulate.initial_position"' in api

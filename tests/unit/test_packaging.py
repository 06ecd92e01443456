"""Licence, version and typing marker: what a user of the installed package sees."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import iicontrol
from iicontrol.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_license_is_mit_with_the_contributors_as_holder():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License\n")
    assert "Copyright (c) 2026 iicontrol contributors" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND' in text
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["license"] == {"text": "MIT"}


def test_version_option_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"iicontrol {iicontrol.__version__}\n"
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert iicontrol.__version__ == project["version"]


def test_version_option_goes_before_the_command_and_commands_still_run(capsys):
    assert main(["--version", "list"]) == 0  # eager: prints the version, runs nothing
    assert capsys.readouterr().out == f"iicontrol {iicontrol.__version__}\n"
    assert main(["bound", "--json"]) == 0
    assert '"certified"' in capsys.readouterr().out


def test_py_typed_marker_ships_with_the_package():
    assert resources.files("iicontrol").joinpath("py.typed").is_file()
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    assert "py.typed" in setuptools["package-data"]["iicontrol"]

"""Packaging: one version, the metadata a package index needs."""

from __future__ import annotations

import importlib.metadata
import sys
from pathlib import Path

import fsvs

ROOT = Path(__file__).resolve().parents[1]

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - depends on the interpreter
    import tomli as tomllib


def test_the_version_is_written_once_in_cargo_toml() -> None:
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in pyproject["project"]
    assert "version" in pyproject["project"]["dynamic"]
    version = cargo["workspace"]["package"]["version"]
    assert fsvs.__version__ == version
    assert importlib.metadata.version("fsvs") == version


def test_the_metadata_a_package_index_needs() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["authors"] and project["license"] == {"text": "MIT"}
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    classifiers = set(project["classifiers"])
    assert "License :: OSI Approved :: MIT License" in classifiers
    assert any(c.startswith("Development Status ::") for c in classifiers)
    assert any(c.startswith("Operating System ::") for c in classifiers)
    low = project["requires-python"].removeprefix(">=")
    for minor in range(int(low.split(".")[1]), 14):
        assert f"Programming Language :: Python :: 3.{minor}" in classifiers
    # tomli where tomllib is missing
    assert any(
        d.startswith("tomli") and "python_version < '3.11'" in d for d in project["dependencies"]
    )
    # the README has no relative links (they die on a package index page)
    readme = (ROOT / "README.md").read_text()
    assert "](docs/" not in readme and "](./" not in readme

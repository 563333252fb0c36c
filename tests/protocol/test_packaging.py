"""The installed distribution carries every package and the spec files."""

from __future__ import annotations

import tomllib
from pathlib import Path

import groundspec

ROOT = Path(__file__).resolve().parents[2]


def test_every_package_directory_is_listed_in_pyproject() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(config["tool"]["setuptools"]["packages"])
    mapping = config["tool"]["setuptools"]["package-dir"]
    found = set()
    for name, directory in mapping.items():
        base = ROOT / directory
        for init in base.rglob("__init__.py"):
            rel = init.parent.relative_to(base)
            found.add(".".join((name, *rel.parts)) if rel.parts else name)
    # directories of data files only are listed too, so that setuptools installs them
    # without warning; each must exist and have its files declared as package data
    data_only = listed - found
    package_data = config["tool"]["setuptools"]["package-data"]
    for name in data_only:
        assert name.rpartition(".")[0] in listed, name
        directory = ROOT / mapping[name.split(".")[0]] / Path(*name.split(".")[1:])
        assert directory.is_dir() and not (directory / "__init__.py").exists(), name
        assert package_data.get(name), f"{name} is listed but has no package data"
    assert found <= listed, f"missing {found - listed}"


def test_spec_files_load_from_package() -> None:
    assert groundspec.message_schema()["$id"] == "urn:groundcomm:spec:messages:1"
    assert groundspec.port_schema()["$id"] == "urn:groundcomm:spec:port:2"
    assert groundspec.parameters()["epsilon"] == 0.5

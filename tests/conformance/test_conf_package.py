"""The conformance package's surface, and its independence from the reference agent."""

from __future__ import annotations

import ast
from pathlib import Path

import conformance

PACKAGE = Path(conformance.__file__).resolve().parent


def test_every_exported_name_exists() -> None:
    assert sorted(conformance.__all__) == sorted(set(conformance.__all__))
    for name in conformance.__all__:
        assert hasattr(conformance, name), name


def test_conformance_never_imports_the_reference_agent_or_the_simulator() -> None:
    # A bug in the reference must not hide a bug in the checker (design.md).
    for path in sorted(PACKAGE.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                assert top not in ("refagent", "sim"), f"{path.name} imports {name}"

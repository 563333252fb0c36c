"""Fixtures of the conformance tests."""

from __future__ import annotations

from pathlib import Path

import pytest

import groundconformance.__main__ as cli


@pytest.fixture(autouse=True)
def _reports_in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """`python -m groundconformance run` writes its reports under ./conformance-report by
    default; in tests they go to the test's own folder instead of the checkout."""
    folder = tmp_path / "conformance-report"
    monkeypatch.setattr(cli, "DEFAULT_REPORTS", str(folder))
    return folder


@pytest.fixture(scope="session")
def default_run():  # type: ignore[no-untyped-def]
    """The suite's default run against the reference agent, in process: every case, the
    default sizes, seed 0 (the run docs/reference/coverage.md is measured on). Run once
    per session; the coverage, report and suite tests share it."""
    from docs_coverage_tool import gen_coverage

    return gen_coverage.default_run()

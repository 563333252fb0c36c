"""docs/_tools/gen_coverage.py (not a package), loaded for the conformance tests."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_PATH = Path(__file__).resolve().parents[2] / "docs" / "_tools" / "gen_coverage.py"
_NAME = "docs_gen_coverage"

if _NAME in sys.modules:
    gen_coverage = sys.modules[_NAME]
else:
    _spec = importlib.util.spec_from_file_location(_NAME, _PATH)
    assert _spec is not None and _spec.loader is not None
    gen_coverage = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = gen_coverage
    _spec.loader.exec_module(gen_coverage)

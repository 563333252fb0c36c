"""Generate the spec coverage page (docs/reference/coverage.md) from the suite's default run.

    .venv/bin/python docs/_tools/gen_coverage.py           # run the suite, (re)write the page
    .venv/bin/python docs/_tools/gen_coverage.py --check   # exit 1 if the page is stale

The page is `groundconformance.coverage.coverage_page` of the default conformance run
(every case, the default sizes, seed 0) against the reference agent in process, which
schedules exactly as the run over stdio does. tests/conformance/test_conf_coverage.py
compares the committed page with the same run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

PAGE = Path(__file__).resolve().parents[1] / "reference" / "coverage.md"
"""The generated page."""

REGENERATE_COMMAND = ".venv/bin/python docs/_tools/gen_coverage.py"
REFERENCE_AGENT = "refagent.agent:make_protocol_agent"


def default_run() -> Any:
    """The suite's default run against the reference agent, in process."""
    from groundconformance import load_factory, run_suite
    from groundconformance.adapters import in_process

    factory = in_process(load_factory(REFERENCE_AGENT), name="refagent")
    return run_suite(factory, name="refagent")


def render(result: Any) -> str:
    """The page for a run (a `groundconformance.SuiteResult` of the default run)."""
    from groundconformance.coverage import coverage_page

    run = {
        "command": f"docs/_tools/gen_coverage.py ({REGENERATE_COMMAND})",
        "agent": f"the reference agent (`{REFERENCE_AGENT}`)",
        "schedules": result.examples,
        "seed": result.seed,
        "hypothesis": result.environment.get("hypothesis", "?"),
        "settings": json.dumps(
            {k: result.settings[k] for k in ("examples", "steps", "convergence_examples")},
            sort_keys=True,
        ),
    }
    rows = result.coverage()
    text: str = coverage_page(rows, run)
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report a stale page")
    args = parser.parse_args(argv)
    text = render(default_run())
    if args.check:
        if not PAGE.is_file() or PAGE.read_text(encoding="utf-8") != text:
            print(f"stale: {PAGE}; run {REGENERATE_COMMAND}")
            return 1
        print("the coverage page is up to date")
        return 0
    PAGE.write_text(text, encoding="utf-8")
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

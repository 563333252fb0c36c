"""Reports of a suite run: a JSON index, JUnit XML for CI, and a readable Markdown page.

`write_reports(result, directory)` writes all three:

- `index.json`: the run (agent, seed, settings, exit code, timing) and one entry per
  case with its verdict, clause, link, how often it was exercised and, for a failure,
  the violations, the replay and the message trace;
- `junit.xml`: one `<testcase>` per case (a failure element for `fail`/`xpass`, a
  skipped element for `inconclusive`/`n/a`), one `<testsuite>` for the run; characters
  XML cannot hold (an agent's colour codes, say) are written as `\\x{1b}`;
- `report.md`: a summary table linking each case to its clause
  (`docs/reference/protocol.md#LM-6`, the anchor being the clause ID) and, for each
  failure, its violations, the replay and the message sequence.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from conformance.cases import clause_anchor
from conformance.runner import CaseResult, SuiteResult

__all__ = ["to_index", "to_junit", "to_markdown", "write_reports"]

_ICON = {
    "pass": "pass",
    "fail": "**FAIL**",
    "xfail": "xfail (known)",
    "xpass": "**XPASS** (listed as failing)",
    "inconclusive": "inconclusive",
    "n/a": "n/a",
}


def _case_entry(c: CaseResult, docs: str) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "id": c.id,
        "clause": c.clause,
        "title": c.title,
        "verdict": c.verdict,
        "exercised": c.exercised,
        "link": clause_anchor(c.clause, docs),
    }
    if c.failure is not None:
        entry["failure"] = {
            "scenario": c.failure.scenario,
            "violations": [v.to_dict() for v in c.failure.violations],
            "replay": c.failure.replay,
            "trace": c.failure.trace,
        }
    return entry


def to_index(result: SuiteResult, docs: str = "docs/reference/protocol.md") -> dict[str, Any]:
    """The JSON index of a run."""
    return {
        "suite": "groundcomm conformance",
        "agent": result.agent,
        "seed": result.seed,
        "schedules": result.examples,
        "seconds": round(result.seconds, 3),
        "exit_code": result.exit_code,
        "adapter_error": result.adapter_error,
        "settings": result.settings,
        "verdicts": result.verdicts(),
        "cases": [_case_entry(c, docs) for c in result.cases],
    }


# Characters XML 1.0 cannot hold even escaped: the C0 controls other than tab, newline
# and carriage return, lone surrogates, and U+FFFE/U+FFFF. An agent's own words reach
# the report (its standard error, its error frames, its exception messages), and
# colour codes (ESC) in a log are common: left in, they make the file unreadable to
# every JUnit consumer.
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml_text(text: str) -> str:
    return _NOT_XML.sub(lambda m: f"\\x{{{ord(m.group()):x}}}", text)


def _xml_safe(root: ET.Element) -> None:
    """Make every text and attribute of the tree representable in XML 1.0."""
    for el in root.iter():
        if el.text:
            el.text = _xml_text(el.text)
        if el.tail:
            el.tail = _xml_text(el.tail)
        for key, value in el.attrib.items():
            el.attrib[key] = _xml_text(value)


def to_junit(result: SuiteResult) -> str:
    """JUnit XML of a run (one testcase per case)."""
    failures = sum(c.verdict in ("fail", "xpass") for c in result.cases)
    skipped = sum(c.verdict in ("inconclusive", "n/a", "xfail") for c in result.cases)
    suites = ET.Element("testsuites")
    suite = ET.SubElement(
        suites,
        "testsuite",
        name=f"conformance[{result.agent}]",
        tests=str(len(result.cases)),
        failures=str(failures),
        errors="1" if result.adapter_error else "0",
        skipped=str(skipped),
        time=f"{result.seconds:.3f}",
    )
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", name="seed", value=str(result.seed))
    ET.SubElement(props, "property", name="schedules", value=str(result.examples))
    for c in result.cases:
        tc = ET.SubElement(suite, "testcase", classname=f"conformance.{c.clause}", name=c.id)
        if c.verdict == "fail" and c.failure is not None:
            first = c.failure.violations[0].detail
            el = ET.SubElement(tc, "failure", message=first[:500], type="violation")
            el.text = "\n".join(v.detail for v in c.failure.violations)
            el.text += "\n\nreplay:\n" + c.failure.replay + "\n\ntrace:\n" + c.failure.trace
        elif c.verdict == "xpass":
            ET.SubElement(tc, "failure", message="listed as known failing but passed", type="xpass")
        elif c.verdict in ("inconclusive", "n/a", "xfail"):
            ET.SubElement(tc, "skipped", message=c.verdict)
    if result.adapter_error:
        tc = ET.SubElement(suite, "testcase", classname="conformance.PORT", name="adapter")
        err = ET.SubElement(tc, "error", message=result.adapter_error.splitlines()[0])
        err.text = result.adapter_error
    _xml_safe(suites)
    ET.indent(suites)
    return ET.tostring(suites, encoding="unicode", xml_declaration=True) + "\n"


def to_markdown(result: SuiteResult, docs: str = "docs/reference/protocol.md") -> str:
    """The readable report: summary table, then each failure with its message sequence."""
    lines = [
        f"# Conformance report: {result.agent}",
        "",
        f"- exit code **{result.exit_code}**; {len(result.cases)} cases, "
        f"{result.examples} schedules in {result.seconds:.1f} s; seed {result.seed}",
        f"- settings: `{json.dumps(result.settings, sort_keys=True)}`",
    ]
    if result.adapter_error:
        lines += ["", "## Adapter error", "", "```", result.adapter_error, "```"]
    lines += ["", "| case | verdict | exercised | what it checks |", "| --- | --- | --- | --- |"]
    for c in result.cases:
        link = clause_anchor(c.clause, docs)
        lines.append(
            f"| [{c.id}]({link}) | {_ICON.get(c.verdict, c.verdict)} | {c.exercised} | {c.title} |"
        )
    failed = [c for c in result.cases if c.failure is not None]
    if failed:
        lines += ["", "## Failures"]
    for c in failed:
        assert c.failure is not None
        link = clause_anchor(c.clause, docs)
        lines += ["", f"### {c.id} ({c.verdict})", "", f"Clause: [{c.clause}]({link}). {c.title}."]
        lines += [""]
        for v in c.failure.violations:
            who = f"A{v.agent}" if v.agent is not None else "the population"
            lines.append(f"- t={v.t:.2f}, {who}: {v.detail}")
        lines += ["", "Replay:", "", "```", c.failure.replay.strip(), "```"]
        lines += ["", "Message sequence (last events before the violation):", "", "```"]
        lines += [c.failure.trace, "```"]
    return "\n".join(lines) + "\n"


def write_reports(
    result: SuiteResult, directory: str | Path, docs: str = "docs/reference/protocol.md"
) -> dict[str, Path]:
    """Write index.json, junit.xml and report.md into `directory`; their paths by kind."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "json": out / "index.json",
        "junit": out / "junit.xml",
        "markdown": out / "report.md",
    }
    # A lone surrogate (an agent can send one as a JSON escape, "\\udc80") cannot be
    # encoded in UTF-8; it is written as its escape rather than failing the report.
    paths["json"].write_text(json.dumps(to_index(result, docs), indent=2) + "\n", "utf-8")
    paths["junit"].write_text(to_junit(result), "utf-8")
    paths["markdown"].write_text(to_markdown(result, docs), "utf-8", "backslashreplace")
    return paths

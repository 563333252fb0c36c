"""Reports of a suite run: a JSON index, JUnit XML for CI, and a readable Markdown page.

`write_reports(result, directory)` writes all three:

- `index.json`: the run (suite, spec and port versions, the installed spec files, the
  agent's command and handshake name, start time, seed, Python and hypothesis versions,
  settings, exit code, timing) and one entry per case with its verdict, clause, link,
  how often it was exercised, why it did not pass and, for a failure, the violations,
  the replay command and blob, and the message trace as a list of events (and
  rendered, as `trace_text`); and `coverage`, one entry per clause of the spec
  (`groundconformance.coverage`): its key word, whom a MUST binds, the cases that
  check it and how many schedules reached them;
- `junit.xml`: one `<testcase>` per case: a `failure` element for `fail` (type
  `violation`) and `xpass`, an `error` element of type `inconclusive` for a case no
  schedule reached (a CI view must not show it green), a `skipped` element only for
  `n/a` and known failures (`xfail`), one `<testsuite>` for the run; characters XML
  cannot hold (an agent's colour codes, say) are written as `\\x{1b}`;
- `report.md`: a summary table linking each case to its clause on the published
  documentation site (`groundconformance.cases.DOCS_URL`, anchors as docs/reference/anchors.md
  describes) and, for each failure, its violations, the replay command and the message
  sequence, and the spec coverage table.

Links never point at a path relative to the report: a report is read wherever it was
copied to (a CI artefact, a ticket).
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
import shlex
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import groundspec
import groundspec.version
from groundconformance.cases import DOCS_URL, clause_anchor
from groundconformance.coverage import to_markdown_table
from groundconformance.runner import CaseResult, SuiteResult
from groundconformance.schemas import PORT_VERSION, PORT_VERSIONS

__all__ = [
    "replay_command",
    "suite_versions",
    "to_index",
    "to_junit",
    "to_markdown",
    "write_reports",
]

_ICON = {
    "pass": "pass",
    "fail": "**FAIL**",
    "xfail": "xfail (known)",
    "xpass": "**XPASS** (listed as failing)",
    "inconclusive": "inconclusive",
    "n/a": "n/a",
}


def replay_command(directory: str | Path, case_id: str) -> str:
    """The command that reruns the failing schedule of `case_id` stored in `directory`."""
    return f"python -m groundconformance replay {shlex.quote(str(directory))} {case_id}"


@functools.cache
def suite_versions() -> dict[str, Any]:
    """What a report names the suite and spec by: the suite's version (the installed
    `groundcomm` distribution), the protocol version (`v` of the message schema), the
    port version this suite speaks, where the spec files are installed, and a digest of
    them (so that two reports can be told to have used the same spec)."""
    suite = groundspec.version.version()
    spec_dir = groundspec.SPEC_DIR
    digest = hashlib.sha256()
    for path in sorted(spec_dir.rglob("*")):
        if path.is_file() and path.suffix in (".json", ".yaml", ".md"):
            digest.update(path.relative_to(spec_dir).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return {
        "suite": "groundcomm conformance",
        "suite_version": suite,
        "spec_version": groundspec.message_schema()["properties"]["v"]["const"],
        "port_version": PORT_VERSION,
        "port_versions": list(PORT_VERSIONS),
        "spec_files": str(spec_dir),
        "spec_digest": "sha256:" + digest.hexdigest(),
        "docs": DOCS_URL,
    }


def _case_entry(c: CaseResult, docs: str, directory: str | Path | None) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "id": c.id,
        "clause": c.clause,
        "title": c.title,
        "verdict": c.verdict,
        "exercised": c.exercised,
        "schedules_reached": c.schedules,
        "reason": c.reason,
        "link": clause_anchor(c.clause, docs),
    }
    if c.failure is not None:
        f = c.failure
        entry["failure"] = {
            "scenario": f.scenario,
            "violations": [v.to_dict() for v in f.violations],
            "replay": f.replay,
            "replay_command": (
                replay_command(directory, c.id) if directory is not None and f.blob else None
            ),
            "blob": f.blob,
            "hypothesis_version": f.hypothesis_version,
            "active": f.active,
            "shrunk": f.shrunk,
            "trace": f.events,
            "trace_text": f.trace,
        }
    return entry


def to_index(
    result: SuiteResult,
    docs: str = DOCS_URL,
    directory: str | Path | None = None,
    invocation: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The JSON index of a run; `directory` is where it is written (for the replay
    commands), `invocation` how the agent was named (`agent` command or `factory`), so
    that `python -m groundconformance replay` can start it again."""
    return {
        **suite_versions(),
        "agent": result.agent,
        "agent_handshake": dict(result.handshake),
        "invocation": dict(invocation or {}),
        "started_at": result.started_at,
        "seed": result.seed,
        "schedules": result.examples,
        "seconds": round(result.seconds, 3),
        "exit_code": result.exit_code,
        "adapter_error": result.adapter_error,
        "agent_stderr": list(result.agent_stderr),
        "budget_note": result.budget_note,
        "environment": dict(result.environment),
        "settings": result.settings,
        "verdicts": result.verdicts(),
        "cases": [_case_entry(c, docs, directory) for c in result.cases],
        "coverage": result.coverage(docs),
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
    """JUnit XML of a run (one testcase per case; see the module docstring)."""
    failures = sum(c.verdict in ("fail", "xpass") for c in result.cases)
    errors = sum(c.verdict == "inconclusive" for c in result.cases)
    skipped = sum(c.verdict in ("n/a", "xfail") for c in result.cases)
    suites = ET.Element("testsuites")
    suite = ET.SubElement(
        suites,
        "testsuite",
        name=f"conformance[{result.agent}]",
        tests=str(len(result.cases)),
        failures=str(failures),
        errors=str(errors + (1 if result.adapter_error else 0)),
        skipped=str(skipped),
        time=f"{result.seconds:.3f}",
    )
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", name="seed", value=str(result.seed))
    ET.SubElement(props, "property", name="schedules", value=str(result.examples))
    versions = suite_versions()
    for key in ("suite_version", "spec_version", "port_version"):
        ET.SubElement(props, "property", name=key, value=str(versions[key]))
    ET.SubElement(props, "property", name="agent", value=result.handshake.get("name", ""))
    speaks = result.handshake.get("port_version", "")
    ET.SubElement(props, "property", name="agent_port_version", value=speaks)
    ET.SubElement(props, "property", name="started_at", value=result.started_at)
    if result.budget_note:
        ET.SubElement(props, "property", name="budget_note", value=result.budget_note)
    for c in result.cases:
        tc = ET.SubElement(suite, "testcase", classname=f"conformance.{c.clause}", name=c.id)
        if c.verdict == "fail" and c.failure is not None:
            first = c.failure.violations[0].detail
            el = ET.SubElement(tc, "failure", message=first[:500], type="violation")
            el.text = "\n".join(v.detail for v in c.failure.violations)
            el.text += "\n\nreplay:\n" + c.failure.replay + "\n\ntrace:\n" + c.failure.trace
        elif c.verdict == "xpass":
            ET.SubElement(tc, "failure", message="listed as known failing but passed", type="xpass")
        elif c.verdict == "inconclusive":
            el = ET.SubElement(tc, "error", message=c.reason[:500], type="inconclusive")
            el.text = f"{c.id} ({c.clause}) was not judged: {c.reason}"
        elif c.verdict in ("n/a", "xfail"):
            ET.SubElement(tc, "skipped", message=f"{c.verdict}: {c.reason}"[:500])
    if result.adapter_error:
        tc = ET.SubElement(suite, "testcase", classname="conformance.PORT", name="adapter")
        err = ET.SubElement(
            tc, "error", message=result.adapter_error.splitlines()[0], type="adapter-error"
        )
        err.text = result.adapter_error
    _xml_safe(suites)
    ET.indent(suites)
    return ET.tostring(suites, encoding="unicode", xml_declaration=True) + "\n"


def to_markdown(
    result: SuiteResult, docs: str = DOCS_URL, directory: str | Path | None = None
) -> str:
    """The readable report: summary table, then each failure with its message sequence."""
    ver = suite_versions()
    who = result.handshake.get("name") or result.agent
    lines = [
        f"# Conformance report: {who}",
        "",
        f"- exit code **{result.exit_code}**; {len(result.cases)} cases, "
        f"{result.examples} schedules in {result.seconds:.1f} s; seed {result.seed}; "
        f"started {result.started_at}",
        f"- agent: `{result.agent}`",
        f"- {ver['suite']} {ver['suite_version']}, protocol version {ver['spec_version']}, "
        f"port versions {', '.join(map(str, ver['port_versions']))} (the agent speaks "
        f"{result.handshake.get('port_version', '?')}); spec {ver['spec_digest'][:19]}... "
        f"([reference]({docs.rstrip('/')}/reference/protocol/))",
        f"- Python {result.environment.get('python', '?')}, "
        f"hypothesis {result.environment.get('hypothesis', '?')}",
        f"- settings: `{json.dumps(result.settings, sort_keys=True)}`",
    ]
    if result.budget_note:
        lines += ["", f"**Stopped early:** {result.budget_note}."]
    if result.adapter_error:
        lines += ["", "## Adapter error", "", "```", result.adapter_error, "```"]
    lines += [
        "",
        "| case | verdict | exercised | what it checks | why not a pass |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in result.cases:
        link = clause_anchor(c.clause, docs)
        why = c.reason.replace("|", "\\|")
        lines.append(
            f"| [{c.id}]({link}) | {_ICON.get(c.verdict, c.verdict)} | {c.exercised} "
            f"| {c.title} | {why} |"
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
        if directory is not None and c.failure.blob:
            lines += ["", "Replay exactly this schedule:", "", "```sh"]
            lines += [replay_command(directory, c.id), "```"]
        if not c.failure.shrunk:
            lines += ["", "(Shrinking was cut short by the run's budget.)"]
        lines += ["", "How hypothesis found it:", "", "```", c.failure.replay.strip(), "```"]
        lines += ["", "Message sequence (last events before the violation):", "", "```"]
        lines += [c.failure.trace, "```"]
    lines += [
        "",
        "## Spec coverage",
        "",
        "Every clause of the spec with its strongest key word, whom a MUST binds, the "
        "cases of this run that check it and in how many schedules they applied.",
        "",
        *to_markdown_table(result.coverage(docs)),
    ]
    return "\n".join(lines) + "\n"


def write_reports(
    result: SuiteResult,
    directory: str | Path,
    docs: str = DOCS_URL,
    invocation: dict[str, Any] | None = None,
) -> dict[str, Path]:
    """Write index.json, junit.xml and report.md into `directory`; their paths by kind.
    `invocation` is stored for `python -m groundconformance replay` (see `to_index`)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "json": out / "index.json",
        "junit": out / "junit.xml",
        "markdown": out / "report.md",
    }
    # A lone surrogate (an agent can send one as a JSON escape, "\\udc80") cannot be
    # encoded in UTF-8; it is written as its escape rather than failing the report.
    index = to_index(result, docs, directory, invocation)
    paths["json"].write_text(json.dumps(index, indent=2) + "\n", "utf-8", "backslashreplace")
    paths["junit"].write_text(to_junit(result), "utf-8")
    paths["markdown"].write_text(
        to_markdown(result, docs, directory), "utf-8", "backslashreplace"
    )
    return paths

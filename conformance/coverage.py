"""Spec coverage: which cases check each clause of the spec, and how often a run reached it.

The clauses are read from the spec files installed with the package
(`groundspec.SPEC_DIR`: protocol.md and port.md): every bullet `- **ID** ...` up to the
next bullet or heading is one clause, and so is each numbered item of port.md's stdio
binding (`stdio 1` ..., which carry no clause ID of their own). Each clause gets its
strongest RFC 2119 key word (MUST, MUST NOT, SHOULD, SHOULD NOT, MAY, or none).

A case covers its own clause (the part of its ID before the dot) and the clauses it
declares in `Case.also`. `obligations.yaml` beside this module says whom each MUST
clause binds: the **agent** (a case must check it, and the default run must reach the
case), the **host** (tests of this repository must check the harness honours it), or
**both**. `coverage_rows(result)` is the table of one run; `coverage_problems` what it
lacks; `to_markdown_table` the table as a report shows it.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

import groundspec
from groundconformance.cases import CASES, DOCS_URL, Case, clause_anchor

__all__ = [
    "OBLIGATIONS",
    "Clause",
    "Obligation",
    "clause_link",
    "coverage_page",
    "coverage_problems",
    "coverage_rows",
    "load_obligations",
    "spec_clauses",
    "to_markdown_table",
]

OBLIGATIONS = Path(__file__).resolve().parent / "obligations.yaml"
"""Whom each MUST clause binds, and the tests that check the harness's part."""

KEYWORDS = ("MUST NOT", "MUST", "SHOULD NOT", "SHOULD", "MAY")
"""RFC 2119 key words the spec uses, matched longest first."""
_STRENGTH = {"MUST": 3, "MUST NOT": 3, "SHOULD": 2, "SHOULD NOT": 2, "MAY": 1}
_KEYWORD_RE = re.compile(r"\b(MUST NOT|MUST|SHOULD NOT|SHOULD|MAY)\b")
_CLAUSE_RE = re.compile(r"^- \*\*((?:[A-Z]+)-\d+)\*\*")
_ITEM_RE = re.compile(r"^(\d+)\. ")
_STDIO_HEADING = "## Stdio binding"


@dataclass(frozen=True)
class Clause:
    """One clause of the spec: its ID, the file it is in, its text and key word."""

    id: str
    source: str
    text: str
    keywords: tuple[str, ...]

    @property
    def keyword(self) -> str:
        """The strongest key word ("MUST" when it has both MUST and MUST NOT); "" for none."""
        if not self.keywords:
            return ""
        top = max(_STRENGTH[k] for k in self.keywords)
        strongest = [k for k in KEYWORDS if k in self.keywords and _STRENGTH[k] == top]
        plain = [k for k in strongest if " NOT" not in k]
        return plain[0] if plain else strongest[0]

    @property
    def must(self) -> bool:
        return self.keyword in ("MUST", "MUST NOT")


@dataclass(frozen=True)
class Obligation:
    """Whom a MUST clause binds (`agent`, `host` or `both`) and the harness tests."""

    clause: str
    party: str
    tests: tuple[str, ...] = ()
    note: str = ""


def _strip_code(text: str) -> str:
    """The text without code spans: a key word quoted as code is not one."""
    return re.sub(r"`[^`]*`", "", text)


def _parse(source: str, text: str) -> list[Clause]:
    """The clauses of one file: a clause bullet (or a stdio item) and its indented
    continuation lines; anything else ends it."""
    clauses: list[Clause] = []
    current: list[str] = []
    ident = ""
    in_stdio = False
    in_fence = False

    def close() -> None:
        if current:
            body = " ".join(line.strip() for line in current)
            found = tuple(dict.fromkeys(_KEYWORD_RE.findall(_strip_code(body))))
            clauses.append(Clause(ident, source, body, found))
            current.clear()

    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
            close()
            continue
        if in_fence:
            continue
        if line.startswith("#"):
            in_stdio = line.startswith(_STDIO_HEADING)
        clause = _CLAUSE_RE.match(line)
        item = _ITEM_RE.match(line) if in_stdio else None
        if clause is not None or item is not None:
            close()
            ident = clause.group(1) if clause is not None else f"stdio {item.group(1)}"  # type: ignore[union-attr]
            current.append(line)
        elif current and line.startswith(" ") and line.strip():
            current.append(line)
        else:
            close()
    close()
    return clauses


@functools.cache
def spec_clauses(spec_dir: str | None = None) -> tuple[Clause, ...]:
    """Every clause of protocol.md and port.md (installed with the package, or in
    `spec_dir`), in document order. ValueError when an ID appears twice."""
    root = Path(spec_dir) if spec_dir is not None else groundspec.SPEC_DIR
    out: list[Clause] = []
    for name in ("protocol.md", "port.md"):
        out += _parse(name, (root / name).read_text(encoding="utf-8"))
    ids = [c.id for c in out]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise ValueError(f"clauses defined twice in the spec: {twice}")
    return tuple(out)


def load_obligations(path: str | Path = OBLIGATIONS) -> dict[str, Obligation]:
    """The obligations file, by clause; ValueError naming a malformed entry."""
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("version") != 1:
        raise ValueError(f"{path}: expected a version 1 obligations file")
    out: dict[str, Obligation] = {}
    for clause, entry in (data.get("clauses") or {}).items():
        if not isinstance(entry, dict) or entry.get("party") not in ("agent", "host", "both"):
            raise ValueError(f"{path}: {clause}: party must be agent, host or both")
        tests = tuple(str(t) for t in entry.get("tests") or ())
        note = str(entry.get("note", ""))
        out[str(clause)] = Obligation(str(clause), entry["party"], tests, note)
    return out


def clause_link(clause: str, base: str = DOCS_URL) -> str:
    """Where a clause is published (stdio items: the port page's stdio section)."""
    if clause.startswith("stdio"):
        return f"{base.rstrip('/')}/reference/port/#stdio-binding-ndjson"
    return clause_anchor(clause, base)


def coverage_rows(
    reached: Mapping[str, int],
    clause_schedules: Mapping[str, int] | None = None,
    cases: Iterable[str] | None = None,
    docs: str = DOCS_URL,
) -> list[dict[str, Any]]:
    """The coverage table of a run, one row per clause in spec order.

    `reached` is, per case ID of the run, in how many schedules it applied; `cases`
    the case IDs the run selected (default: those of `reached`); `clause_schedules`,
    per clause, in how many schedules any of its cases applied (when a run recorded
    it; otherwise the most of its cases' counts, a lower bound). Each row: `clause`,
    `source` file, `keyword`, `party` (MUST clauses only), `cases`, `schedules`,
    `tests` (for host obligations), `note`, `link`."""
    chosen = list(cases) if cases is not None else list(reached)
    obligations = load_obligations()
    rows: list[dict[str, Any]] = []
    by_clause: dict[str, list[Case]] = {}
    for cid in chosen:
        case = CASES.get(cid)
        if case is None:
            continue
        for clause in case.clauses:
            by_clause.setdefault(clause, []).append(case)
    for c in spec_clauses():
        mine = by_clause.get(c.id, [])
        if clause_schedules is not None and c.id in clause_schedules:
            n = int(clause_schedules[c.id])
        else:
            n = max((int(reached.get(k.id, 0)) for k in mine), default=0)
        ob = obligations.get(c.id)
        rows.append(
            {
                "clause": c.id,
                "source": c.source,
                "keyword": c.keyword,
                "party": ob.party if ob is not None and c.must else "",
                "cases": [k.id for k in mine],
                "schedules": n,
                "tests": list(ob.tests) if ob is not None else [],
                "note": ob.note if ob is not None else "",
                "link": clause_link(c.id, docs),
            }
        )
    return rows


def coverage_problems(
    rows: Sequence[Mapping[str, Any]],
    root: str | Path | None = None,
    obligations: Mapping[str, Obligation] | None = None,
) -> list[str]:
    """What the table lacks, one line each: an agent-side MUST clause that no case
    checks or that the run never reached, a host-side MUST clause naming no test (or,
    with `root`, the repository, a test that does not exist there), a MUST clause the
    obligations file leaves out, an entry for a clause that states no MUST, and a
    case declaring a clause the spec does not have. `obligations` defaults to the
    file's."""
    out: list[str] = []
    if obligations is None:
        obligations = load_obligations()
    known = {c.id: c for c in spec_clauses()}
    for row in rows:
        clause = known[row["clause"]]
        if not clause.must:
            continue
        ob = obligations.get(clause.id)
        if ob is None:
            out.append(f"{clause.id} states {clause.keyword}; {OBLIGATIONS.name} has no entry")
            continue
        if ob.party in ("agent", "both"):
            if not row["cases"]:
                out.append(f"{clause.id} ({ob.party}): no case checks it")
            elif row["schedules"] == 0:
                out.append(f"{clause.id} ({ob.party}): no schedule reached {row['cases']}")
        if ob.party in ("host", "both"):
            if not ob.tests:
                out.append(f"{clause.id} ({ob.party}): names no test of the harness")
            for test in ob.tests if root is not None else ():
                problem = _missing_test(Path(str(root)), test)
                if problem:
                    out.append(f"{clause.id}: {problem}")
    for name in obligations:
        if name not in known:
            out.append(f"{OBLIGATIONS.name} names {name}, which is no clause of the spec")
        elif not known[name].must:
            out.append(f"{OBLIGATIONS.name} names {name}, which states no MUST")
    for case in CASES.values():
        for extra in case.also:
            if extra not in known:
                out.append(f"case {case.id} declares {extra}, which is no clause of the spec")
    return out


def _missing_test(root: Path, node: str) -> str:
    path, _, name = node.partition("::")
    file = root / path
    if not file.is_file():
        return f"test file {path} does not exist"
    if not re.search(rf"^def {re.escape(name)}\(", file.read_text(encoding="utf-8"), re.M):
        return f"{path} has no test {name}"
    return ""


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def to_markdown_table(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The coverage table as Markdown lines: clause (linked), key word, who it binds,
    the cases that check it, the schedules that reached them, the harness tests."""
    lines = [
        "| clause | key word | binds | checked by cases | schedules | harness tests |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        cases = ", ".join(f"`{c}`" for c in row["cases"]) or "none"
        tests = "<br>".join(f"`{t.split('::')[-1]}`" for t in row["tests"])
        keyword = row["keyword"] or "none"
        lines.append(
            f"| [{row['clause']}]({row['link']}) | {keyword} | {row['party'] or ''} "
            f"| {_cell(cases)} | {row['schedules'] if row['cases'] else ''} | {_cell(tests)} |"
        )
    return lines


def _page_link(clause: str) -> str:
    """A clause's anchor as a link between the docs' reference pages."""
    if clause.startswith("stdio"):
        return "port.md#stdio-binding-ndjson"
    return f"{'port' if clause.startswith('PORT-') else 'protocol'}.md#{clause}"


def coverage_page(rows: Sequence[Mapping[str, Any]], run: Mapping[str, Any]) -> str:
    """The docs page of the spec coverage (docs/reference/coverage.md): how it is
    measured, the run it was measured on (`run`: agent, schedules, seed, settings,
    hypothesis version, the command that regenerates it) and the table, with links
    between the reference pages."""
    local = [{**row, "link": _page_link(str(row["clause"]))} for row in rows]
    must = [r for r in rows if r["keyword"] in ("MUST", "MUST NOT")]
    agent_side = [r for r in must if r["party"] in ("agent", "both")]
    reached = [r for r in agent_side if r["cases"] and r["schedules"] > 0]
    host_side = [r for r in must if r["party"] in ("host", "both")]
    lines = [
        f"<!-- Generated by {run['command']}; do not edit by hand. -->",
        "# Spec coverage",
        "",
        "Which conformance cases check each clause of the [normative text](protocol.md) "
        "and the [agent port](port.md), and in how many schedules of the suite's default "
        "run they applied. A case checks its own clause (the part of its ID before the "
        "dot) and those it declares (`Case.also` in `groundconformance.cases`), each only "
        "where its check fails when the clause is broken. The key word is the clause's "
        "strongest (RFC 2119). A MUST clause binds the agent, the host or both "
        "(`conformance/obligations.yaml`): an agent's MUST must be checked by a case that "
        "the default run reaches, and a host's MUST names the tests of this repository "
        "that check the conformance harness honours it; a test "
        "(`tests/conformance/test_conf_coverage.py`) fails otherwise, and when this page "
        "differs from what the code computes.",
        "",
        f"Measured on {run['agent']}, in process: {run['schedules']} schedules, seed "
        f"{run['seed']}, hypothesis {run['hypothesis']}, settings "
        f"`{run['settings']}`. Of {len(must)} MUST clauses, {len(agent_side)} bind the "
        f"agent ({len(reached)} reached by a case) and {len(host_side)} the host. Every "
        "run's report (`index.json`, `report.md`) holds the same table for the agent it "
        "ran.",
        "",
        *to_markdown_table(local),
    ]
    notes = [r for r in rows if r["note"]]
    if notes:
        lines += ["", "Notes:", ""]
        lines += [f"- **{r['clause']}**: {r['note']}" for r in notes]
    return "\n".join(lines) + "\n"

"""`python -m conformance run/list`: exit codes, known-failing lists and the reports."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

from conf_puppets import BROKEN_AGENT

from conformance.__main__ import main

REF = "refagent.agent:make_protocol_agent"
COOLDOWN_BUG = "conformance.quality.agents:ignores_cooldown"
FAST = ["--steps", "20", "--convergence-examples", "0", "--no-shrink"]


def test_list_prints_cases_with_their_clause_links(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["list", "CR-*"]) == 0
    out = capsys.readouterr().out
    assert "CR-4.case1" in out and "docs/reference/protocol.md#CR-4" in out
    assert "KB-7" not in out
    assert main(["list", "--json", "CV-1.*"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["id"] == "CV-1.converge"


def test_a_passing_run_exits_0() -> None:
    assert main(["run", "--factory", REF, "--cases", "KB-2.unique", "--examples", "3", *FAST]) == 0


def test_a_violation_exits_1_and_writes_every_report(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    code = main(
        [
            "run",
            "--factory",
            COOLDOWN_BUG,
            "--cases",
            "AG-5.*",
            "--examples",
            "60",
            *FAST,
            "--report-dir",
            str(out),
        ]
    )
    assert code == 1
    index = json.loads((out / "index.json").read_text())
    assert index["exit_code"] == 1 and index["verdicts"] == {"AG-5.cooldown": "fail"}
    entry = index["cases"][0]
    assert entry["link"] == "docs/reference/protocol.md#AG-5"
    assert entry["failure"]["violations"][0]["case"] == "AG-5.cooldown"
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("failures") == "1"
    case = suite.find("testcase")
    assert case is not None and case.find("failure") is not None
    md = (out / "report.md").read_text()
    assert "### AG-5.cooldown (fail)" in md and "Message sequence" in md
    assert "](docs/reference/protocol.md#AG-5)" in md
    sequence = md.split("Message sequence", 1)[1]
    assert " -> A" in sequence
    assert "LABEL_MEETING_START" in sequence or "DEMO_LOC" in sequence


def test_known_failing_cases_pass_the_run_and_stale_entries_fail_it(tmp_path: Path) -> None:
    listed = tmp_path / "known.txt"
    listed.write_text("# expected to fail\nAG-5.cooldown\n")
    args = ["--cases", "AG-5.cooldown", "--examples", "60", *FAST]
    assert main(["run", "--factory", COOLDOWN_BUG, "--known-failing", str(listed), *args]) == 0
    assert main(["run", "--factory", REF, "--known-failing", str(listed), *args]) == 1
    listed.write_text("NOT-A.case\n")
    assert main(["run", "--factory", REF, "--known-failing", str(listed), *args]) == 4


def test_a_case_never_reached_is_inconclusive_exit_2() -> None:
    assert (
        main(["run", "--factory", REF, "--cases", "CV-1.converge", "--examples", "2", *FAST]) == 2
    )


def test_an_agent_that_breaks_the_port_exits_3() -> None:
    command = " ".join([*BROKEN_AGENT, "crash_mid"])
    code = main(["run", "--agent", command, "--cases", "KB-*", "--examples", "3", *FAST])
    assert code == 3


def test_bad_selections_are_usage_errors() -> None:
    assert main(["run", "--factory", REF, "--cases", "NOPE-*"]) == 4
    assert main(["run", "--factory", "no.such.module:x", "--examples", "1"]) == 4
    assert main(["run", "--factory", REF, "--params", "[1]"]) == 4
    assert main(["run", "--factory", REF, "--params", '{"protocol": {"nope": 1}}']) == 4
    assert main(["run", "--factory", REF, "--params", '{"protocol": [1]}']) == 4

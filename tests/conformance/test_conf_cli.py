"""`python -m groundconformance run/list`: exit codes, known-failing lists and the reports."""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conf_puppets import BROKEN_AGENT, HERE

from groundconformance.__main__ import main
from groundconformance.report import write_reports
from groundconformance.runner import SuiteResult

REF = "refagent.agent:make_protocol_agent"
COOLDOWN_BUG = "groundconformance.quality.agents:ignores_cooldown"
FAST = ["--steps", "20", "--convergence-examples", "0", "--no-shrink"]


def test_list_prints_cases_with_their_clause_links(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["list", "CR-*"]) == 0
    out = capsys.readouterr().out
    assert "CR-4.case1" in out
    assert "<https://groundcomm.github.io/groundcomm/reference/protocol/#CR-4>" in out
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
    assert entry["link"] == "https://groundcomm.github.io/groundcomm/reference/protocol/#AG-5"
    assert entry["failure"]["violations"][0]["case"] == "AG-5.cooldown"
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("failures") == "1"
    case = suite.find("testcase")
    assert case is not None and case.find("failure") is not None
    md = (out / "report.md").read_text()
    assert "### AG-5.cooldown (fail)" in md and "Message sequence" in md
    assert "](https://groundcomm.github.io/groundcomm/reference/protocol/#AG-5)" in md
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


def test_an_agent_that_cannot_be_started_exits_3_and_still_writes_every_report(
    tmp_path: Path,
) -> None:
    out = tmp_path / "rep"
    args = ["run", "--agent", "/nonexistent/agent", "--examples", "1", *FAST]
    assert main([*args, "--report-dir", str(out)]) == 3
    index = json.loads((out / "index.json").read_text())
    assert index["exit_code"] == 3 and "cannot start" in index["adapter_error"]
    assert set(index["verdicts"].values()) == {"inconclusive"}
    assert (out / "junit.xml").exists() and (out / "report.md").exists()
    # --pool 0 starts each agent on demand, inside the run: the OSError escaped it
    assert main([*args, "--pool", "0"]) == 3


@pytest.mark.parametrize("command", ["python 'unclosed", ""])
def test_an_agent_command_that_does_not_parse_is_a_usage_error(command: str) -> None:
    assert main(["run", "--agent", command, "--examples", "1", *FAST]) == 4
    assert main(["smoke", "--agent", command]) == 4  # a ValueError traceback before


def test_an_in_process_agent_calling_sys_exit_fails_the_run_instead_of_passing_it() -> None:
    # sys.exit(0) inside an agent used to end the command with status 0: all passed.
    factory = "conf_puppets:make_quitter"
    assert main(["run", "--factory", factory, "--cases", "KB-*", "--examples", "3", *FAST]) == 3
    assert main(["smoke", "--factory", factory]) == 3


def test_a_factory_module_failing_on_import_exits_3_with_reports(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "conf_broken_module.py").write_text('raise RuntimeError("no config")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "rep"
    factory = "conf_broken_module:make"
    args = ["run", "--factory", factory, "--examples", "1", *FAST, "--report-dir", str(out)]
    assert main(args) == 3  # a RuntimeError traceback before
    assert "RuntimeError: no config" in json.loads((out / "index.json").read_text())[
        "adapter_error"
    ]
    assert main(["smoke", "--factory", factory]) == 3


def test_the_timeout_bounds_an_in_process_agent_too(capsys: pytest.CaptureFixture[str]) -> None:
    from conf_puppets import Sleeper

    args = ["--cases", "KB-*", "--examples", "3", "--timeout", "0.3", *FAST]
    assert main(["run", "--factory", "conf_puppets:make_sleeper", *args]) == 3
    # the run gave up on the sleeping step at its timeout: no sleep had ended
    assert Sleeper.woke == 0
    assert "agent hung" in capsys.readouterr().out  # the summary names why


def test_sigterm_stops_the_run_and_every_agent_it_started(tmp_path: Path) -> None:
    # Agents run in sessions of their own, so a killed harness left a hung one behind:
    # out of reach of its process group, it slept on after the command had gone.
    pids = tmp_path / "pids"
    agent = shlex.join([*BROKEN_AGENT, "hang_start"])
    options = ["--timeout", "30", "--pool", "1", "--cases", "KB-2.unique", "--examples", "1"]
    cli = subprocess.Popen(
        [sys.executable, "-m", "groundconformance", "run", "--agent", agent, *options, *FAST],
        env={**os.environ, "CONF_BROKEN_PIDS": str(pids)},
        cwd=HERE.parents[1],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 20
        while not (pids.exists() and pids.read_text().strip()):  # an agent got init
            assert time.monotonic() < deadline and cli.poll() is None
            time.sleep(0.05)
        cli.send_signal(signal.SIGTERM)
        _, err = cli.communicate(timeout=10)
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 128 + signal.SIGTERM
    assert b"every agent was stopped" in err
    for pid in [int(line) for line in pids.read_text().split()]:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_reports_survive_what_an_agent_wrote(tmp_path: Path) -> None:
    # Colour codes from an agent's log (ESC), a NUL, and a lone surrogate (a JSON
    # escape an agent may send): junit.xml was not well-formed, and report.md could
    # not be written at all (UnicodeEncodeError).
    said = "agent crashed (x): boom\n  last lines on stderr:\n    | \x1b[31mERR\x1b[0m \x00 \udc80"
    result = SuiteResult("x\x07", [], seed=0, examples=0, seconds=0.0, adapter_error=said)
    paths = write_reports(result, tmp_path)
    suite = ET.parse(paths["junit"]).getroot().find("testsuite")
    assert suite is not None and suite.get("name") == "conformance[x\\x{7}]"
    error = suite.find("testcase/error")
    assert error is not None and "\\x{1b}[31mERR" in (error.text or "")
    assert json.loads(paths["json"].read_text())["adapter_error"] == said
    assert "\\udc80" in paths["markdown"].read_text()

"""The JavaScript example agent (docs/examples/js/agent.mjs) passes the conformance suite.

The agent was written from the specification alone, in another language than the
reference agent, as a check that the specification is complete enough to implement
from. These tests run the conformance suite against it over stdio and exchange a few
frames with it by hand. They need Node.js; without ``node`` on the PATH they are skipped.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from groundconformance import minimal_observation

NODE = shutil.which("node")
if NODE is None:
    pytest.skip("node is not installed: the JavaScript agent cannot run", allow_module_level=True)

ROOT = Path(__file__).resolve().parents[2]
AGENT = "docs/examples/js/agent.mjs"
# Fewer schedules than the suite's default (100) keep this test short on 2 cores while
# every case is still exercised (30 left LM-7.taken and CR-5.case2 unreached once the
# timer schedules of issue 16 joined the scheduler's rules).
EXAMPLES = "45"


def exchange(lines: list[str]) -> tuple[list[dict[str, Any]], int]:
    """Write the lines to a fresh agent process; return its answers and exit status."""
    proc = subprocess.run(
        [NODE or "node", AGENT],
        input="".join(line + "\n" for line in lines),
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=30,
    )
    answers = [json.loads(line) for line in proc.stdout.splitlines()]
    return answers, proc.returncode


INIT = json.dumps({"port": "init", "port_version": 1, "agent_id": 2, "seed": 7, "params": {}})
SHUTDOWN = json.dumps({"port": "shutdown"})


def test_conformance_suite_passes(tmp_path: Path) -> None:
    command = [
        sys.executable,
        "-m",
        "groundconformance",
        "run",
        "--agent",
        f"node {AGENT}",
        "--examples",
        EXAMPLES,
        "--seed",
        "0",
        "--report-dir",
        str(tmp_path),
    ]
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    index = json.loads((tmp_path / "index.json").read_text())
    assert index["exit_code"] == 0
    verdicts = {case["id"]: case["verdict"] for case in index["cases"]}
    assert set(verdicts.values()) <= {"pass", "n/a"}, verdicts
    assert verdicts["CV-1.converge"] == "pass"


def test_init_answers_ready_and_shutdown_exits_zero() -> None:
    answers, status = exchange([INIT, SHUTDOWN])
    assert status == 0
    assert len(answers) == 1
    ready = answers[0]
    assert ready["port"] == "ready" and ready["port_version"] == 1
    assert isinstance(ready["name"], str)


def test_malformed_line_gets_an_error_and_the_agent_carries_on() -> None:
    bad_message = {  # an unknown envelope field: invalid, dropped in silence (AG-8)
        "v": 1,
        "type": "LABEL_MEETING_START",
        "sender": 1,
        "receiver": 2,
        "conv": "c1",
        "msg_id": 7,
        "in_reply_to": None,
        "body": {},
        "extra": True,
    }
    inbox = [bad_message, "{not json either"]
    step = {"port": "step", "obs": minimal_observation(0.5, messages=inbox)}
    answers, status = exchange([INIT, "this is not json", json.dumps(step), SHUTDOWN])
    assert status == 0
    assert [a["port"] for a in answers] == ["ready", "error", "action"]
    assert isinstance(answers[1]["error"], str)
    assert answers[2]["action"] == {"messages": [], "motion": None}


def test_a_meeting_grounds_the_midpoint() -> None:
    start = {
        "v": 1,
        "type": "LABEL_MEETING_START",
        "sender": 1,
        "receiver": 2,
        "conv": "1.1000.1",
        "msg_id": 1000000,
        "in_reply_to": None,
        "body": {},
    }
    peer = [{"id": 1, "x": 3.0, "y": 0.0}]
    first = {"port": "step", "obs": minimal_observation(1.0, peers=peer, messages=[start])}
    answers, _ = exchange([INIT, json.dumps(first)])
    proposal = answers[1]["action"]["messages"][0]
    assert answers[1]["action"]["motion"] == {"kind": "stop"}  # LM.R01
    assert proposal["type"] == "LABEL_MEETING_LOC_NAME"
    assert proposal["conv"] == "1.1000.1" and proposal["in_reply_to"] == 1000000
    label = proposal["body"]["label"]

    accept = {
        **start,
        "type": "LABEL_MEETING_ACCEPT",
        "msg_id": 1000001,
        "in_reply_to": proposal["msg_id"],
        "body": {"label": label},
    }
    second = {"port": "step", "obs": minimal_observation(1.1, peers=peer, messages=[accept])}
    listing = json.dumps({"port": "hook", "hook": "list_groundings"})
    answers, status = exchange([INIT, json.dumps(first), json.dumps(second), listing, SHUTDOWN])
    assert status == 0
    assert answers[1]["action"]["messages"][0]["body"]["label"] == label  # same seed, same label
    assert answers[2]["action"] == {"messages": [], "motion": {"kind": "resume"}}  # LM.R03
    assert answers[3] == {
        "port": "hook_result",
        "groundings": [{"label": label, "x": 1.5, "y": 0.0, "refcount": 2}],
    }

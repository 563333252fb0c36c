"""The goal_understood hook (PORT-15) and the port-version handshake (PORT-16) of the
reference agent."""

from __future__ import annotations

import io
import json
from typing import Any

import numpy as np
import pytest

from refagent.agent import ProtocolAgent
from refagent.stdio import serve


def _goal(msg_id: int, ref: dict[str, Any]) -> dict[str, Any]:
    return {
        "v": 1,
        "type": "GOAL",
        "sender": 7,
        "receiver": "*",
        "conv": f"g{msg_id}",
        "msg_id": msg_id,
        "in_reply_to": None,
        "body": {"ref": ref},
    }


def _obs(t: float, messages: list[Any]) -> dict[str, Any]:
    return {
        "t": t,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [],
        "markers": [],
        "sonar": None,
        "messages": messages,
        "motion": {"status": "idle"},
    }


def test_the_latest_understood_reference_counts_and_begin_iteration_forgets_it() -> None:
    agent = ProtocolAgent(1, np.random.default_rng(3), {"autonomous": False})
    assert agent.port_version == 2
    for label, x in ((10, 1.0), (20, 3.0), (30, 3.3)):  # 20 and 30: one place (KB-5)
        agent.hook({"hook": "create_grounding", "x": x, "y": 0.0, "label": label, "refcount": 2})

    def told(t: float, msg_id: int, ref: dict[str, Any]) -> dict[str, Any]:
        agent.step(_obs(t, [_goal(msg_id, ref)]))
        return agent.hook({"hook": "goal_understood"})

    assert agent.hook({"hook": "goal_understood"}) == {"understood": False}
    assert told(0.0, 1, {"kind": "indexical", "label": 99}) == {"understood": False}
    here = {"understood": True, "kind": "indexical", "point": {"x": 1.0, "y": 0.0}}
    assert told(0.1, 2, {"kind": "indexical", "label": 10}) == here
    same_place = {"kind": "symbolic", "p1": 20, "p2": 30, "a": 0.25, "d": 1.0}
    assert told(0.2, 3, same_place) == here  # not understood: nothing changes (GR-5)
    turned = told(0.3, 4, {"kind": "symbolic", "p1": 10, "p2": 20, "a": 0.25, "d": 1.0})
    assert turned["kind"] == "symbolic"  # from 20, 2 m at a quarter turn from 10 -> 20
    assert turned["point"] == pytest.approx({"x": 3.0, "y": 2.0})
    assert agent.hook({"hook": "begin_iteration"}) == {}
    assert agent.hook({"hook": "goal_understood"}) == {"understood": False}


def _session(frames: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = io.StringIO()
    serve(io.StringIO("".join(json.dumps(f) + "\n" for f in frames)), out, io.StringIO())
    return [json.loads(line) for line in out.getvalue().splitlines()]


INIT = {"port": "init", "port_version": 1, "agent_id": 3, "seed": 1, "params": {}}
ASK = {"port": "hook", "hook": "goal_understood"}
RESET = {"port": "reset", "agent_id": 4, "seed": 2, "params": {}}


def test_the_stdio_agent_chooses_the_highest_version_offered() -> None:
    both = _session([{**INIT, "port_versions": [1, 2]}, ASK, RESET, ASK])
    assert [a.get("port_version") for a in both if a["port"] == "ready"] == [2, 2]
    assert both[1] == {"port": "hook_result", "understood": False} == both[3]
    only_two = _session([{**INIT, "port_version": 2, "port_versions": [2]}])
    assert only_two[0]["port_version"] == 2


def test_a_host_of_version_1_gets_a_version_1_agent() -> None:
    answers = _session([INIT, ASK, RESET, ASK])  # no port_versions: the version 1 init
    assert [a["port"] for a in answers] == ["ready", "error", "ready", "error"]
    assert answers[0]["port_version"] == 1 == answers[2]["port_version"]
    assert "port version 2" in answers[1]["error"]
    refused = _session([{**INIT, "port_versions": [3]}])
    assert refused[0]["port"] == "error" and "port versions" in refused[0]["error"]

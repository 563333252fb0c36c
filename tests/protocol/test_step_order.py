"""AG-15: a step's messages are processed before the timers that expire at its time."""

from __future__ import annotations

from typing import Any

import numpy as np

from refagent.agent import ProtocolAgent

START = {
    "v": 1,
    "type": "LABEL_MEETING_START",
    "sender": 1,
    "receiver": 2,
    "conv": "1.1000.1",
    "msg_id": 1000000,
    "in_reply_to": None,
    "body": {},
}


def obs(t: float, messages: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "t": t,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [{"id": 1, "x": 3.0, "y": 0.0}],
        "markers": [],
        "sonar": None,
        "messages": messages,
        "motion": {"status": "idle"},
    }


def proposed() -> tuple[ProtocolAgent, dict[str, Any]]:
    """A responder that has proposed a label at t = 1 (its meeting times out at 16)."""
    agent = ProtocolAgent(2, np.random.default_rng(7), {})
    (proposal,) = agent.step(obs(1.0, [START]))["messages"]
    assert proposal["type"] == "LABEL_MEETING_LOC_NAME"
    accept = {
        **START,
        "type": "LABEL_MEETING_ACCEPT",
        "msg_id": 1000001,
        "in_reply_to": proposal["msg_id"],
        "body": {"label": proposal["body"]["label"]},
    }
    return agent, accept


def labels(agent: ProtocolAgent) -> list[int]:
    return [g["label"] for g in agent.hook({"hook": "list_groundings"})["groundings"]]


def test_a_reply_in_the_step_of_its_timeout_is_processed() -> None:
    agent, accept = proposed()
    agent.step(obs(17.5, [accept]))  # the timer (t = 16) expired before this step
    assert labels(agent) == [accept["body"]["label"]]


def test_the_timer_fires_when_no_reply_came_in_time() -> None:
    agent, accept = proposed()
    agent.step(obs(17.5, []))
    agent.step(obs(17.6, [accept]))  # too late: the meeting has ended
    assert labels(agent) == []

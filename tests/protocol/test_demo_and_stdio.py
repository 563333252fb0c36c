"""The demo shows each protocol step; the stdio wrapper speaks the port's NDJSON."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

import jsonschema
import pytest
from referencing import Registry, Resource

import groundspec
from refagent import demo

REGISTRY = Registry().with_resources(
    (s["$id"], Resource.from_contents(s))
    for s in (groundspec.message_schema(), groundspec.port_schema())
)


def _agent_frame_validator() -> jsonschema.Draft202012Validator:
    schema = {"$ref": "urn:groundcomm:spec:port:2#/$defs/agent_frame"}
    return jsonschema.Draft202012Validator(schema, registry=REGISTRY)


def test_demo_shows_meeting_every_case_and_goal(capsys: pytest.CaptureFixture[str]) -> None:
    demo.main(["--seed", "7"])
    out = capsys.readouterr().out
    assert "LABEL_MEETING_ACCEPT" in out
    for row in (
        "CR.NONE",
        "CR.C1.HIGHER",
        "CR.C1.TIE",
        "CR.C2.LOWER",
        "CR.C2.HIGHER",
        "CR.C3S.LOWER",
        "CR.C3D.HIGHER",
        "CR.C3D.LOWER",
    ):
        assert f"row {row} " in out, row
    assert out.count("understood it") == 4
    assert "off by 0.32 m" in out  # indexical: the label's place, not the goal itself


def test_demo_is_deterministic(capsys: pytest.CaptureFixture[str]) -> None:
    demo.main(["--seed", "3"])
    first = capsys.readouterr().out
    demo.main(["--seed", "3"])
    assert capsys.readouterr().out == first


OBS = {
    "t": 0.0,
    "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
    "peers": [{"id": 4, "x": 2.0, "y": 0.0}],
    "markers": [],
    "sonar": None,
    "messages": ["{oops"],
    "motion": {"status": "idle"},
}


def test_stdio_session() -> None:
    frames = [
        {"port": "init", "port_version": 1, "agent_id": 3, "seed": 1, "params": {}},
        {"port": "hook", "hook": "create_grounding", "x": 1.0, "y": 0.5},
        {"port": "step", "obs": OBS},
        {"port": "hook", "hook": "list_groundings"},
        {"port": "bogus"},
        {"port": "hook", "hook": "create_grounding", "x": "far"},
        {"port": "shutdown"},
    ]
    text = "".join(json.dumps(f) + "\n" for f in frames)
    proc = subprocess.run(
        [sys.executable, "-m", "refagent.stdio"],
        input=text,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    answers = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(answers) == len(frames) - 1  # shutdown is not answered
    validator = _agent_frame_validator()
    for answer in answers:
        validator.validate(answer)
    assert answers[0]["port"] == "ready"
    assert answers[2]["action"]["messages"][0]["type"] == "DEMO_LOC"
    assert len(answers[3]["groundings"]) == 1
    assert answers[4]["port"] == "error" and "bogus" in answers[4]["error"]
    assert answers[5]["port"] == "error" and "x must be a finite number" in answers[5]["error"]


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"port_version": 3}, "port versions"),  # PORT-16: a version it does not speak
        ({"params": {"protocol": {"epsilon": "wide"}}}, "epsilon"),  # PORT-10
        ({"params": {"colour": "red"}}, "colour"),
    ],
)
def test_stdio_answers_an_init_it_cannot_honour_with_an_error(
    change: dict[str, Any], named: str
) -> None:
    frame = {"port": "init", "port_version": 1, "agent_id": 3, "seed": 1, "params": {}, **change}
    proc = subprocess.run(
        [sys.executable, "-m", "refagent.stdio"],
        input=json.dumps(frame) + "\n",
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    (answer,) = [json.loads(line) for line in proc.stdout.splitlines()]
    assert answer["port"] == "error" and named in answer["error"]


def test_agent_rejects_bad_parameters() -> None:
    import numpy as np

    from refagent.agent import AgentConfigError, ProtocolAgent

    rng = np.random.default_rng(0)
    with pytest.raises(AgentConfigError, match="strategy"):
        ProtocolAgent(1, rng, {"strategy": "label_at_random"})
    with pytest.raises(AgentConfigError, match="unknown agent parameter"):
        ProtocolAgent(1, rng, {"stratgy": "none"})
    with pytest.raises(AgentConfigError, match="protocol: unknown protocol parameter"):
        ProtocolAgent(1, rng, {"protocol": {"eps": 1}})
    with pytest.raises(AgentConfigError, match="autonomous must be true or false"):
        ProtocolAgent(1, rng, {"autonomous": "yes"})  # PORT-10: a boolean


def test_actions_validate_against_the_port_schema() -> None:
    """Every action the agent returns over a run is a valid port action."""
    import numpy as np

    from refagent.agent import ProtocolAgent
    from refagent.bus import Bus, Frame

    action_validator = jsonschema.Draft202012Validator(
        {"$ref": "urn:groundcomm:spec:port:2#/$defs/action"}, registry=REGISTRY
    )
    obs_validator = jsonschema.Draft202012Validator(
        {"$ref": "urn:groundcomm:spec:port:2#/$defs/observation"}, registry=REGISTRY
    )
    bus = Bus()
    rng = np.random.default_rng(5)
    for i, x in enumerate((0.0, 3.0, 6.0), start=1):
        inner = ProtocolAgent(i, np.random.default_rng(i))

        class Checked:
            def __init__(self, agent: ProtocolAgent) -> None:
                self.agent = agent

            def step(self, obs):  # type: ignore[no-untyped-def]
                obs_validator.validate(obs)
                action = self.agent.step(obs)
                action_validator.validate(action)
                return action

            def hook(self, request):  # type: ignore[no-untyped-def]
                return self.agent.hook(request)

        bus.add(i, Checked(inner), x, 0.0, Frame.random(rng))
    bus.run(60.0)
    assert len(bus.trace) > 5

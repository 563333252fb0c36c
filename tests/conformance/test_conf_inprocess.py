"""The in-process adapter and the schema helpers it relies on."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from conf_puppets import Puppet, action, message

from conformance import (
    AgentCrashed,
    AgentSchemaInvalid,
    AgentWrongFrame,
    InProcessHandle,
    in_process,
    message_problems,
    minimal_observation,
    port_problems,
)


def handle_with(script: list[Any]) -> tuple[InProcessHandle, Puppet]:
    puppet = Puppet(1, np.random.default_rng(0), {})
    puppet.script = list(script)
    return InProcessHandle(puppet, 1), puppet


def test_valid_actions_pass_through_as_copies() -> None:
    sent = action(message(1, 2), motion={"kind": "goto", "x": 1.0, "y": 2.0})
    handle, _ = handle_with([sent])
    got = handle.step(minimal_observation(0.0))
    assert got == sent
    sent["messages"].clear()  # the agent mutating what it returned changes nothing
    assert len(got["messages"]) == 1


def test_the_agent_gets_a_copy_of_the_observation() -> None:
    handle, puppet = handle_with([])
    obs = minimal_observation(0.5, messages=["raw"])
    handle.step(obs)
    puppet.observations[0]["messages"].append("tampered")
    assert obs["messages"] == ["raw"]


def test_an_exception_is_a_crash_with_its_traceback() -> None:
    class Exploding(Puppet):
        def step(self, obs: dict[str, Any]) -> Any:
            raise KeyError("no such grounding")

    handle = InProcessHandle(Exploding(1, np.random.default_rng(0), {}), 1)
    with pytest.raises(AgentCrashed) as info:
        handle.step(minimal_observation(0.0))
    err = info.value
    assert err.exit_code is None
    assert "KeyError" in err.detail and "no such grounding" in err.detail
    assert "in step" in err.traceback and "raise KeyError" in err.traceback
    assert "traceback:" in err.report()
    assert handle.closed
    with pytest.raises(AgentCrashed, match="closed"):
        handle.hook({"hook": "list_groundings"})


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        ({"messages": []}, "'motion' is a required property"),
        ({"messages": [{"type": "GOAL"}], "motion": None}, "messages/0"),
        ({"messages": [], "motion": {"kind": "goto", "x": 1.0}}, "'y' is a required"),
        ({"messages": [], "motion": {"kind": "goto", "x": float("nan"), "y": 0}}, "JSON"),
        ({"messages": [], "motion": {"kind": "follow", "peer": np.int64(3)}}, "JSON"),
        ({"messages": [], "motion": None, "extra": 1}, "extra"),
    ],
)
def test_invalid_actions_are_schema_invalid(bad: dict[str, Any], needle: str) -> None:
    handle, _ = handle_with([bad])
    with pytest.raises(AgentSchemaInvalid) as info:
        handle.step(minimal_observation(0.0))
    assert needle in str(info.value)
    assert handle.closed


def test_a_non_object_action_is_the_wrong_frame() -> None:
    handle, _ = handle_with([["messages"]])
    with pytest.raises(AgentWrongFrame):
        handle.step(minimal_observation(0.0))


def test_hooks_are_validated() -> None:
    handle, puppet = handle_with([])
    made = handle.hook({"hook": "create_grounding", "x": 0.5, "y": 0.5, "label": 9})
    assert made == {"grounding": {"label": 9, "x": 0.5, "y": 0.5, "refcount": 1}}
    assert handle.hook({"hook": "initiate", "protocol": "label_at_meeting", "peer": 2}) == {
        "accepted": True
    }
    with pytest.raises(ValueError, match="invalid hook request"):
        handle.hook({"hook": "forget_everything"})
    puppet.groundings.append({"label": 10001, "x": 0, "y": 0, "refcount": 1})
    with pytest.raises(AgentSchemaInvalid, match="10001"):
        handle.hook({"hook": "list_groundings"})


def test_a_hook_result_missing_its_key_is_invalid() -> None:
    class Forgetful(Puppet):
        def hook(self, request: dict[str, Any]) -> Any:
            return {}

    handle = InProcessHandle(Forgetful(1, np.random.default_rng(0), {}), 1)
    with pytest.raises(AgentSchemaInvalid, match="lacks the key 'groundings'"):
        handle.hook({"hook": "list_groundings"})


def test_factory_gives_a_generator_from_the_seed_and_reports_failures() -> None:
    made: list[Puppet] = []

    def factory(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
        p = Puppet(agent_id, rng, params)
        made.append(p)
        return p

    make = in_process(factory)
    make(1, 42, {"epsilon": 0.5})
    make(2, 42, {})
    make(3, 43, {})
    assert made[0].params == {"epsilon": 0.5}
    assert made[0].first_draw == made[1].first_draw != made[2].first_draw

    def broken(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
        raise RuntimeError("no config")

    with pytest.raises(AgentCrashed, match="factory raised RuntimeError"):
        in_process(broken)(1, 0, {})


def test_schema_helpers() -> None:
    assert port_problems("observation", minimal_observation(0.0)) == []
    assert port_problems("observation", minimal_observation(-1.0))
    assert message_problems(message(1, 2, "LOC_LABELLED", {"label": 4})) == []
    problems = message_problems(message(1, "*", "LOC_LABELLED", {"label": 4}))
    assert problems and "receiver" in problems[0]

"""PORT-13: agents check each observation first and refuse a bad one without any change
of state; the hand-written check agrees with the port schema where the schema can tell."""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
import sys
from collections.abc import Callable
from typing import Any

import jsonschema
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from referencing import Registry, Resource

import groundspec
from groundconformance import minimal_observation
from refagent.agent import make_protocol_agent
from refagent.observation import ObservationError, _explain, check_observation, looks_valid
from refagent.robot import make_robot_agent

REGISTRY = Registry().with_resources(
    (s["$id"], Resource.from_contents(s))
    for s in (groundspec.message_schema(), groundspec.port_schema())
)
SCHEMA = jsonschema.Draft202012Validator(
    {"$ref": "urn:groundcomm:spec:port:2#/$defs/observation"}, registry=REGISTRY
)


def full_observation(t: float = 1.0) -> dict[str, Any]:
    """An observation with something in every field."""
    obs = minimal_observation(
        t,
        peers=[{"id": 2, "x": 3.0, "y": 0.5}],
        messages=[{"v": 1}, "{not json"],
        status="moving",
    )
    obs["pose"] = {"x": 0.5, "y": -1.0, "theta": 0.3}
    obs["markers"] = [{"id": 9, "kind": "feature", "x": 1.0, "y": 1.0}]
    obs["sonar"] = {
        "angles": [0.0, 0.5, -0.5],
        "ranges": [1.2, None, 0.0],
        "max_range": 5.0,
        "offset": 0.2,
    }
    return obs


def test_valid_observations_pass_both_the_check_and_the_schema() -> None:
    for obs in (minimal_observation(0.0), full_observation()):
        assert SCHEMA.is_valid(obs)
        check_observation(obs)
        check_observation(obs, last_t=obs["t"])  # the same time again is allowed


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def change(obs: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = obs
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        node[int(last) if last.isdigit() else last] = value

    return change


def _drop(path: str) -> Callable[[dict[str, Any]], None]:
    def change(obs: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = obs
        for part in parents:
            node = node[part]
        del node[last]

    return change


# (change, words of the error, whether the schema rejects it too)
BAD = [
    (_drop("peers"), "missing peers", True),
    (_set("extra", 1), "unknown extra", True),
    (_set("t", -1.0), "t must be >= 0", True),
    (_set("t", "1.0"), "t must be a number", True),
    (_set("t", True), "t must be a number", True),
    (_set("pose", [0.0, 0.0, 0.0]), "pose must be an object", True),
    (_set("peers.0.id", -1), "peers[0].id must be an integer 0..", True),
    (_set("peers.0.id", 2.5), "peers[0].id must be an integer", True),
    (_set("markers.0.kind", "door"), "markers[0].kind", True),
    (_set("sonar.offset", -0.1), "sonar.offset must be >= 0", True),
    (_drop("sonar.max_range"), "missing max_range", True),
    (_set("messages.0", 7), "messages[0] must be an object or a string", True),
    (_set("motion.status", "flying"), "motion.status", True),
    # what the schema cannot say (PORT-13)
    (_set("t", math.nan), "t must be a finite number", False),
    (_set("pose.x", math.nan), "pose.x must be a finite number", False),
    (_set("pose.theta", math.inf), "pose.theta must be a finite number", False),
    (_set("peers.0.y", -math.inf), "peers[0].y must be a finite number", False),
    (_set("markers.0.x", math.nan), "markers[0].x must be a finite number", False),
    (_set("sonar.angles.1", math.nan), "sonar.angles[1] must be a finite number", False),
    (_set("sonar.ranges.0", -0.5), "sonar.ranges[0] must be >= 0", False),
    (_set("sonar.ranges.0", math.nan), "sonar.ranges[0] must be a finite number", False),
    (_set("sonar.ranges", [1.0]), "3 angles but 1 ranges", False),
    (_set("sonar.max_range", 0.0), "sonar.max_range must be > 0", False),
]


@pytest.mark.parametrize(("change", "words", "schema_rejects"), BAD)
def test_a_bad_observation_is_refused_with_a_message_naming_the_field(
    change: Callable[[dict[str, Any]], None], words: str, schema_rejects: bool
) -> None:
    obs = full_observation()
    change(obs)
    with pytest.raises(ObservationError, match=re.escape(words)):
        check_observation(obs)
    assert SCHEMA.is_valid(obs) is not schema_rejects
    assert not looks_valid(obs)


def test_integers_for_numbers_take_the_slow_path_and_pass() -> None:
    obs = full_observation()
    obs["t"], obs["pose"]["x"], obs["sonar"]["max_range"] = 2, 0, 5
    assert SCHEMA.is_valid(obs) and not looks_valid(obs)
    check_observation(obs)


# values a host might put anywhere: valid and invalid numbers, other JSON types
ODD_VALUES = st.sampled_from(
    [0, 1, -1, 0.5, -0.5, 2**40, math.nan, math.inf, True, None, "1", [], {}, [1.0], (1.0,)]
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The path of every value inside `node` (containers included)."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    out = []
    for key, value in items:
        out.append((*prefix, key))
        if isinstance(value, dict | list):
            out.extend(_paths(value, (*prefix, key)))
    return out


PATHS = _paths(full_observation())


@st.composite
def mutated(draw: st.DrawFn) -> dict[str, Any]:
    """A full observation with one to three values replaced by odd ones."""
    obs = full_observation()
    for path in draw(st.lists(st.sampled_from(PATHS), min_size=1, max_size=3)):
        node: Any = obs
        try:
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = draw(ODD_VALUES)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier replacement removed this path
    return obs


@settings(max_examples=500, deadline=None)
@given(mutated())
def test_the_quick_test_accepts_only_what_the_full_check_accepts(obs: dict[str, Any]) -> None:
    if looks_valid(obs):
        _explain(obs, None)  # raises when the quick test was wrong


def _objects(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The path of every object (dict) inside `node`, `node` itself included."""
    out = [prefix] if isinstance(node, dict) else []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        if isinstance(value, dict | list):
            out.extend(_objects(value, (*prefix, key)))
    return out


# message items are any objects here: the agent checks each one itself (PORT-6)
@pytest.mark.parametrize(
    "path", [p for p in _objects(full_observation()) if p[:1] != ("messages",)]
)
def test_the_quick_test_refuses_an_object_with_a_field_missing_renamed_or_added(
    path: tuple[Any, ...],
) -> None:
    # the quick test knows an object's fields by their number and by looking each up
    for key in list(_node(full_observation(), path)):
        for change in ("drop", "rename"):
            obs = full_observation()
            node = _node(obs, path)
            value = node.pop(key)
            if change == "rename":
                node[key + "_"] = value
            assert not looks_valid(obs), (path, key, change)
            with pytest.raises(ObservationError):
                check_observation(obs)
    obs = full_observation()
    _node(obs, path)["extra"] = 1.0
    assert not looks_valid(obs)


def _node(obs: dict[str, Any], path: tuple[Any, ...]) -> Any:
    node: Any = obs
    for key in path:
        node = node[key]
    return node


def test_time_going_back_is_refused() -> None:
    with pytest.raises(ObservationError, match=re.escape("t went back from 2.0 to 1.5")):
        check_observation(minimal_observation(1.5), last_t=2.0)


def _in_range(t: float, peer: dict[str, Any]) -> dict[str, Any]:
    obs = full_observation(t)
    obs["peers"] = [peer]
    obs["messages"] = []
    return obs


AGENTS = {
    "protocol": lambda: make_protocol_agent(1, np.random.default_rng(5), {}),
    "robot": lambda: make_robot_agent(1, np.random.default_rng(5), {}),
}


@pytest.mark.parametrize("kind", sorted(AGENTS))
def test_an_agent_refuses_a_bad_step_without_any_change_of_state(kind: str) -> None:
    # The bad step carries a sonar reading and a peer in meeting range, so an agent that
    # acted on part of it would have fused the reading or invited the peer.
    good = [_in_range(t, {"id": 2, "x": 3.0, "y": 0.0}) for t in (1.0, 1.1, 1.2)]
    bad_peer = _in_range(1.05, {"id": 3, "x": math.nan, "y": 0.0})
    bad_time = _in_range(0.5, {"id": 2, "x": 3.0, "y": 0.0})

    plain, disturbed = AGENTS[kind](), AGENTS[kind]()
    expected = [plain.step(copy.deepcopy(o)) for o in good]
    got = [disturbed.step(copy.deepcopy(good[0]))]
    for bad in (bad_peer, bad_time):
        given = json.dumps(bad)  # as text, since NaN != NaN
        with pytest.raises(ObservationError):
            disturbed.step(bad)
        assert json.dumps(bad) == given  # the observation is left as it was given too
    got += [disturbed.step(copy.deepcopy(o)) for o in good[1:]]
    assert got == expected
    assert disturbed.hook({"hook": "list_groundings"}) == plain.hook({"hook": "list_groundings"})


def test_stdio_answers_a_frame_spelling_nan_with_an_error_and_carries_on() -> None:
    init = {"port": "init", "port_version": 1, "agent_id": 2, "seed": 1, "params": {}}
    good = {"port": "step", "obs": minimal_observation(1.0)}
    lines = [
        json.dumps(init),
        json.dumps({"port": "step", "obs": minimal_observation(math.nan)}),  # writes NaN
        json.dumps(good),
        json.dumps({"port": "shutdown"}),
    ]
    assert "NaN" in lines[1]
    proc = subprocess.run(
        [sys.executable, "-m", "refagent.stdio"],
        input="\n".join(lines) + "\n",
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    answers = [json.loads(line) for line in proc.stdout.splitlines()]
    assert [a["port"] for a in answers] == ["ready", "error", "action"]
    assert "NaN is not a JSON number" in answers[1]["error"]

"""The compiled message checks (groundspec.validation.typed_checks) decide exactly as the
schema validators do, on valid messages of every type and on messages broken anywhere."""

from __future__ import annotations

import copy
import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from groundspec.validation import (
    _TYPES,
    check_message,
    message_validator,
    typed_checks,
    typed_validators,
)

ENVELOPE = {"v": 1, "sender": 1, "receiver": 2, "conv": "c.1", "msg_id": 5, "in_reply_to": None}
BODIES: dict[str, dict[str, Any]] = {
    "LABEL_MEETING_START": {},
    "LABEL_MEETING_DECLINE": {},
    "LABEL_MEETING_LOC_NAME": {"label": 7},
    "LABEL_MEETING_ACCEPT": {"label": 7},
    "DEMO_LOC": {},
    "WILL_FOLLOW": {},
    "DEMO_DECLINE": {},
    "THIS_IS_LOC": {"label": 7, "refcount": 2},
    "LOC_LABELLED": {"label": 7},
    "LOC_OVERRIDE": {"label": 7, "refcount": 2},
    "LOC_FORGET": {"label": 7},
    "GOAL": {"ref": {"kind": "symbolic", "p1": 1, "p2": 2, "a": 0.25, "d": 1.5}},
}


def valid_messages() -> list[dict[str, Any]]:
    out = []
    for kind, body in BODIES.items():
        message = {**ENVELOPE, "type": kind, "body": copy.deepcopy(body)}
        if kind == "GOAL":
            message["receiver"] = "*"
            out.append({**message, "body": {"ref": {"kind": "indexical", "label": 3}}})
        out.append(message)
    return out


# values that sit on every edge the schema draws: integral floats, booleans for numbers,
# bounds and one past them, other JSON types, a string with a final newline
ODD = st.sampled_from(
    [0, 1, -1, 7.0, 7.5, True, False, None, "", "*", "c1\n", "x" * 65, 10000, 10001,
     2**31 - 1, 2**31, 2**53 - 1, 2**53, 1.0, 0.0, -0.0, 1e6, 1e6 + 1, [], {}, [1], {"a": 1},
     "indexical", "symbolic", "GOAL", "DEMO_LOC", {"kind": "indexical", "label": 3}]
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    items = node.items() if isinstance(node, dict) else enumerate(node)
    out = []
    for key, value in items:
        out.append((*prefix, key))
        if isinstance(value, dict | list):
            out.extend(_paths(value, (*prefix, key)))
    return out


@st.composite
def broken(draw: st.DrawFn) -> dict[str, Any]:
    """A valid message with one to three values replaced, fields dropped or added."""
    message = copy.deepcopy(draw(st.sampled_from(valid_messages())))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(message)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        node: Any = message
        for key in path[:-1]:
            node = node[key]
        how = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if how == "replace":
            node[path[-1]] = copy.deepcopy(draw(ODD))
        elif how == "drop" and isinstance(node, dict):
            del node[path[-1]]
        elif isinstance(node, dict):
            key = draw(st.sampled_from(["extra", "label", "ref", "kind", "p2"]))
            node[key] = copy.deepcopy(draw(ODD))
    return message


def _agree(message: Any) -> bool:
    expected = message_validator().is_valid(message)
    kind = message.get("type") if isinstance(message, dict) else None
    if isinstance(kind, str) and kind in typed_checks():
        assert typed_checks()[kind](message) is expected, message
        assert typed_validators()[kind].is_valid(message) is expected, message
    assert (check_message(message) is None) is expected, message
    return expected


def test_every_message_type_has_a_compiled_check() -> None:
    assert set(typed_checks()) == set(BODIES)
    assert set(typed_checks()) == set(message_validator().schema["properties"]["type"]["enum"])


def test_the_valid_messages_pass() -> None:
    for message in valid_messages():
        assert _agree(message)


@settings(max_examples=1500, deadline=None)
@given(broken())
def test_the_compiled_check_decides_as_the_validator(message: dict[str, Any]) -> None:
    _agree(message)


def test_edge_cases_are_decided_as_the_validator() -> None:
    goal = [m for m in valid_messages() if m["type"] == "GOAL"][-1]  # the symbolic one
    indexical = {**goal, "body": {"ref": {"kind": "indexical", "label": 3}}}
    cases = [
        {**indexical, "msg_id": 5.0},  # an integral float is an integer
        {**indexical, "msg_id": True},  # a boolean is not
        {**indexical, "v": 1.0},  # const 1 is met by 1.0, not by True
        {**indexical, "v": True},
        {**indexical, "conv": "c1\n"},  # the pattern's final newline
        {**indexical, "receiver": 3},  # a goal is broadcast
        {**indexical, "body": {"ref": {"kind": "indexical", "label": 10001}}},
        {**goal, "body": {"ref": {**goal["body"]["ref"], "a": 1.0}}},  # exclusive maximum
        {**goal, "body": {"ref": {**goal["body"]["ref"], "label": 1}}},  # in neither branch
    ]
    verdicts = [_agree(message) for message in cases]
    assert verdicts == [True, False, True, False, False, False, False, False, False]


def test_the_json_types_are_those_of_the_validator() -> None:
    checker = Draft202012Validator.TYPE_CHECKER
    values = [0, 1, -3, 2**70, 7.0, 7.5, -0.0, math.inf, math.nan, True, False, None, "", "a",
              [], [1], (), {}, {"a": 1}, b"x", 1j, object()]
    for name, test in _TYPES.items():
        for value in values:
            assert test(value) == checker.is_type(value, name), (name, value)

"""Validation of port values and messages against the schemas in spec/.

The conformance suite reads the schemas through `groundspec` only. Both schemas sit in
one `referencing` registry, because the port schema refers to the message schema by its
URN (`urn:groundcomm:spec:messages:1`). Each validator checks one definition of the
port schema (`observation`, `action`, `host_frame`, ...) by wrapping a `$ref` to it.

Every function here returns a list of readable problems (empty when the value is
valid) rather than raising, so that callers decide whether a problem is an adapter
error, a violation or something to count.
"""

from __future__ import annotations

import json
from functools import cache, lru_cache
from typing import Any

from jsonschema import Draft202012Validator
from jsonschema.exceptions import ValidationError, best_match
from referencing import Registry, Resource
from referencing.jsonschema import DRAFT202012

import groundspec

__all__ = [
    "MESSAGES_URN",
    "PORT_URN",
    "PORT_VERSION",
    "PORT_VERSIONS",
    "cached_port_problems",
    "frame_problems",
    "hook_result_problems",
    "message_problems",
    "port_problems",
    "registry",
]

PORT_URN = "urn:groundcomm:spec:port:2"
MESSAGES_URN = "urn:groundcomm:spec:messages:1"
PORT_VERSIONS = (1, 2)
"""The agent-port versions this suite speaks (`port_versions` of the handshake, PORT-16):
an agent of version 1 is driven as before, and the cases that need version 2 (the
`goal_understood` hook, PORT-15) are not applicable to it."""
PORT_VERSION = PORT_VERSIONS[-1]
"""The newest agent-port version this suite speaks."""

# At most this many problems are reported per value: a garbage answer can break
# hundreds of rules, and the first few say what is wrong.
_MAX_PROBLEMS = 5


@cache
def registry() -> Registry[Any]:
    """A registry holding the port and message schemas under their `$id`s."""
    port = Resource.from_contents(groundspec.port_schema(), default_specification=DRAFT202012)
    messages = Resource.from_contents(
        groundspec.message_schema(), default_specification=DRAFT202012
    )
    return Registry().with_resources([(PORT_URN, port), (MESSAGES_URN, messages)])


@cache
def _frame_pointer(side: str, port: str) -> str:
    """The JSON pointer of the branch of `side`'s oneOf whose `port` is `port`."""
    branches = groundspec.port_schema()["$defs"][side]["oneOf"]
    for i, branch in enumerate(branches):
        if branch["properties"]["port"].get("const") == port:
            return f"{side}/oneOf/{i}"
    raise KeyError(f"no {port!r} frame in {side}")


def frame_problems(side: str, value: Any) -> list[str]:
    """Problems of a stdio frame; `side` is `host_frame` or `agent_frame`.

    The frame is checked against the branch its `port` names, so that the problems
    point into that frame rather than saying it matches none of the kinds.
    """
    port = value.get("port") if isinstance(value, dict) else None
    try:
        pointer = _frame_pointer(side, str(port))
    except KeyError:
        return [f"at port: {port!r} is not a frame of {side}"]
    # Hook requests and their results repeat (list_groundings of an unchanged
    # knowledge base, say): remember the verdicts as for actions.
    return cached_port_problems(pointer, value)


@cache
def _validator(definition: str) -> Draft202012Validator:
    """A validator for one `$defs` entry of the port schema ("" for a message)."""
    if definition:
        schema: dict[str, Any] = {"$ref": f"{PORT_URN}#/$defs/{definition}"}
    else:
        schema = {"$ref": MESSAGES_URN}
    return Draft202012Validator(schema, registry=registry())


def _problems(validator: Draft202012Validator, value: Any) -> list[str]:
    out: list[str] = []
    for error in validator.iter_errors(value):
        where = "/".join(str(p) for p in error.absolute_path) or "(top)"
        text = _short(error.message)
        if error.context:
            text += f" ({_closest(error)})"
        out.append(f"at {where}: {text}")
        if len(out) >= _MAX_PROBLEMS:
            break
    return out


def _closest(error: ValidationError) -> str:
    """What most likely went wrong in a failed oneOf/anyOf, which by itself only says
    "not valid under any of the given schemas".

    A branch is ruled out when the value has the wrong type for it or a discriminating
    constant (like a motion's `kind`) differs. If one branch is left, its first error is
    the problem; if none is, the constants that were expected are listed.
    """
    branches: dict[Any, list[ValidationError]] = {}
    for sub in error.context:
        branches.setdefault(sub.relative_schema_path[0], []).append(sub)
    plausible = [
        errs
        for errs in branches.values()
        if not any(
            e.validator == "const" or (e.validator == "type" and not e.relative_path) for e in errs
        )
    ]
    if len(plausible) == 1:
        sub = plausible[0][0]
    elif not plausible:
        consts = [e for e in error.context if e.validator == "const"]
        if consts:
            where = "/".join(str(p) for p in consts[0].absolute_path) or "(top)"
            wanted = ", ".join(json.dumps(e.validator_value) for e in consts)
            return f"at {where}: expected one of {wanted}"
        sub = best_match(error.context)
    else:
        sub = best_match(error.context)
    where = "/".join(str(p) for p in sub.absolute_path) or "(top)"
    return f"closest: at {where}: {_short(sub.message)}"


def _short(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def port_problems(definition: str, value: Any) -> list[str]:
    """Problems of `value` against `$defs/<definition>` of the port schema.

    `definition` is one of `observation`, `action`, `motion`, `grounding`, `host_frame`,
    `agent_frame`, or a JSON pointer below `$defs` like `agent_frame/oneOf/2`.
    Returns an empty list when the value is valid.
    """
    return _problems(_validator(definition), value)


def cached_port_problems(definition: str, value: Any) -> list[str]:
    """`port_problems`, remembered for values seen before (by canonical JSON text).

    Most steps of most agents return the same few actions (nothing to send, keep the
    motion), and schema validation dominates the cost of a step; remembering the
    verdict for recently seen values makes those steps cheap. `value` must be
    JSON-shaped (the adapters copy it through JSON text first). A large value is not
    remembered: the cache keeps its text, and an agent answering a different
    megabyte-long action at every step would otherwise fill memory with them.
    """
    try:
        text = json.dumps(value, sort_keys=True)
    except (TypeError, ValueError):  # not JSON-shaped: judged afresh, and not remembered
        return port_problems(definition, value)
    if len(text) > _CACHED_TEXT:
        return port_problems(definition, value)
    return list(_problems_of_text(definition, text))


_CACHED_TEXT = 1 << 14  # characters; the actions of a normal step are far shorter


@lru_cache(maxsize=4096)
def _problems_of_text(definition: str, text: str) -> tuple[str, ...]:
    return tuple(port_problems(definition, json.loads(text)))


def message_problems(value: Any) -> list[str]:
    """Problems of `value` against the message schema; empty when it is a valid message."""
    return _problems(_validator(""), value)


def hook_result_problems(request: dict[str, Any], result: Any) -> list[str]:
    """Problems of an in-process hook result (a `hook_result` frame without `port`).

    Beyond the frame schema, the result must carry the key its hook returns (PORT-11,
    PORT-15): `groundings` for list_groundings, `grounding` for create_grounding,
    `accepted` for initiate, `understood` for goal_understood.
    """
    if not isinstance(result, dict):
        return [f"hook result is {type(result).__name__}, not an object"]
    if "port" in result:
        return ["an in-process hook result must not carry the 'port' key"]
    problems = frame_problems("agent_frame", {"port": "hook_result", **result})
    if problems:
        return problems
    needed = {
        "list_groundings": "groundings",
        "create_grounding": "grounding",
        "initiate": "accepted",
        "goal_understood": "understood",
    }.get(str(request.get("hook")))
    if needed is not None and needed not in result:
        return [f"result of hook {request.get('hook')!r} lacks the key {needed!r}"]
    return []

"""Validators of protocol messages, built from the message schema of this package.

`message_validator` checks a message against the whole schema. `typed_validators`
gives one equivalent validator per message type, about four times quicker: the agents
and the simulator's radio check every message they handle, and in a 16-robot trial
that check was a noticeable share of the time. Callers check with the typed validator
of the message's ``type`` and, when it rejects the message (or there is none), ask the
full validator for the error to report; `check_message` does exactly that.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from jsonschema import Draft202012Validator, ValidationError
from jsonschema.exceptions import best_match

from . import message_schema

__all__ = ["check_message", "message_validator", "non_finite_path", "typed_validators"]


@cache
def message_validator() -> Draft202012Validator:
    """The validator of protocol messages, built once per process."""
    schema = message_schema()
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


@cache
def typed_validators() -> dict[str, Draft202012Validator]:
    """One validator per message type, equivalent to ``message_validator`` for it.

    The message schema selects each body schema with ``allOf`` items of the form
    ``if {type: T} then ... else ...``. For a message whose ``type`` is T, every such
    ``if`` is decided by T alone, so the schema with each item replaced by the branch
    it selects (and its local references resolved in place) accepts exactly the same
    messages of type T, and is about four times quicker to check. When an ``if`` looks
    at anything but ``type``, or a reference cannot be resolved in place, this returns
    {} and only the full validator is used.
    """
    schema = message_schema()
    clauses = schema.get("allOf", [])
    types = schema.get("properties", {}).get("type", {}).get("enum", [])
    out: dict[str, Draft202012Validator] = {}
    for name in types:
        branches = []
        for clause in clauses:
            condition = clause.get("if")
            if condition is None or not _decided_by_type(condition):
                return {}
            holds = Draft202012Validator(condition).is_valid({"type": name})
            branch = clause.get("then" if holds else "else")
            if branch is not None:
                branches.append(branch)
        special = {key: value for key, value in schema.items() if key not in ("allOf", "$id")}
        special["allOf"] = branches
        special["properties"] = {**schema["properties"], "type": {"const": name}}
        try:
            flat = _inline_refs(special, schema, depth=0)
        except _CannotInline:
            return {}
        flat.pop("$defs", None)
        out[name] = Draft202012Validator(flat)
    return out


class _CannotInline(Exception):
    pass


def _inline_refs(node: Any, root: dict[str, Any], depth: int) -> Any:
    """``node`` with every local ``$ref`` replaced by what it points to.

    Reference lookups are the dearest part of a jsonschema check; the message schema
    has no recursive references, so they can be resolved once, here. A ``$ref`` beside
    other keywords becomes ``allOf`` of both when they share a keyword.
    """
    if depth > 32:
        raise _CannotInline("reference chain too deep (recursive schema?)")
    if isinstance(node, list):
        return [_inline_refs(item, root, depth) for item in node]
    if not isinstance(node, dict):
        return node
    rest = {key: _inline_refs(value, root, depth) for key, value in node.items() if key != "$ref"}
    if "$ref" not in node:
        return rest
    pointer = node["$ref"]
    if not isinstance(pointer, str) or not pointer.startswith("#/"):
        raise _CannotInline(f"non-local reference {pointer!r}")
    target: Any = root
    for part in pointer[2:].split("/"):
        target = target[part.replace("~1", "/").replace("~0", "~")]
    resolved = _inline_refs(target, root, depth + 1)
    if not rest:
        return resolved
    if isinstance(resolved, dict) and not set(resolved) & set(rest):
        return {**resolved, **rest}
    return {"allOf": [resolved, rest]}


def _decided_by_type(condition: dict[str, Any]) -> bool:
    keys = set(condition)
    return (
        keys <= {"properties", "required"}
        and set(condition.get("properties", {})) <= {"type"}
        and set(condition.get("required", [])) <= {"type"}
    )


def non_finite_path(value: Any) -> list[str | int] | None:
    """The path to the first NaN or infinite number inside ``value`` (nested objects
    and arrays), or None. JSON has no such numbers, but Python's decoder reads the
    spellings NaN and Infinity and an in-process host can hand them over, and a schema
    cannot reject them: NaN passes every ``minimum`` and ``maximum`` (MSG-1)."""
    if isinstance(value, float):
        return None if math.isfinite(value) else []
    if isinstance(value, dict):
        items: Any = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        inner = non_finite_path(item)
        if inner is not None:
            return [key, *inner]
    return None


def check_message(message: Any) -> ValidationError | None:
    """The most relevant schema error of ``message``, or None when it is valid. A NaN
    or infinite number anywhere in it is an error too (MSG-1)."""
    bad = non_finite_path(message)
    if bad is not None:
        return ValidationError("is not a finite number (MSG-1)", path=bad)
    kind = message.get("type") if isinstance(message, dict) else None
    fast = typed_validators().get(kind) if isinstance(kind, str) else None
    if fast is not None and fast.is_valid(message):
        return None
    errors = list(message_validator().iter_errors(message))
    if not errors:
        return None
    best: ValidationError | None = best_match(errors)
    return best

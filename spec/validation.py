"""Validators of protocol messages, built from the message schema of this package.

`message_validator` checks a message against the whole schema. `typed_validators`
gives one equivalent validator per message type, about four times quicker: the agents
and the simulator's radio check every message they handle, and in a 16-robot trial
that check was a noticeable share of the time. `typed_checks` goes further: each typed
schema compiled once into nested Python predicates (`_compile`), for the keywords the
message schema uses, each written as jsonschema evaluates it, a hundred times quicker
than a validator. `check_message` asks the predicate of the message's ``type`` first,
and the full validator, for the error to report, only when it says no.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable
from functools import cache
from typing import Any

from jsonschema import Draft202012Validator, ValidationError
from jsonschema.exceptions import best_match

from . import message_schema

__all__ = [
    "check_message",
    "message_validator",
    "non_finite_path",
    "typed_checks",
    "typed_validators",
]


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


Check = Callable[[Any], bool]


@cache
def typed_checks() -> dict[str, Check]:
    """One predicate per message type: True exactly when its typed validator (and so the
    full one) accepts the message. Empty when the typed schemas cannot be compiled (a
    keyword `_compile` does not know); then the validators alone are used."""
    out: dict[str, Check] = {}
    for name, validator in typed_validators().items():
        try:
            out[name] = _compile(validator.schema)
        except _CannotCompile:
            return {}
    return out


class _CannotCompile(Exception):
    pass


#: Keywords that say nothing about validity.
_ANNOTATIONS = frozenset(("$schema", "$comment", "title", "description", "examples", "default"))


def _is_number(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, numbers.Number)


#: The JSON types as the type checker of Draft202012Validator defines them
#: (jsonschema/_types.py; tests/protocol/test_message_checks.py holds them to it).
_TYPES: dict[str, Check] = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "null": lambda v: v is None,
    "boolean": lambda v: isinstance(v, bool),
    "number": _is_number,
    "integer": lambda v: not isinstance(v, bool)
    and (isinstance(v, int) or (isinstance(v, float) and v.is_integer())),
}


def _compile(schema: Any) -> Check:
    """A predicate that holds exactly for the instances valid under ``schema`` (no
    ``$ref`` left), built from the keywords the message schema uses. Each keyword's test
    follows jsonschema's own (jsonschema/_keywords.py): a bound applies to numbers only,
    ``properties``, ``required`` and ``additionalProperties`` to objects only,
    ``pattern`` to strings only, and ``const`` and ``enum`` compare as its ``equal``
    does (``True`` is not ``1``). Raises `_CannotCompile` for anything else;
    tests/protocol/test_message_checks.py holds the predicates to the validator."""
    if schema is True:
        return lambda v: True
    if schema is False:
        return lambda v: False
    if not isinstance(schema, dict):
        raise _CannotCompile(f"schema {schema!r}")
    tests: list[Check] = []
    for keyword, value in schema.items():
        if keyword in _ANNOTATIONS:
            continue
        maker = _KEYWORDS.get(keyword)
        if maker is None:
            raise _CannotCompile(f"keyword {keyword!r}")
        tests.append(maker(value, schema))
    if len(tests) == 1:
        return tests[0]

    def every(v: Any) -> bool:
        for test in tests:  # noqa: SIM110 - a loop is quicker than all() of a generator
            if not test(v):
                return False
        return True

    return every


def _type(value: Any, schema: dict[str, Any]) -> Check:
    names = [value] if isinstance(value, str) else list(value)
    if any(name not in _TYPES for name in names):
        raise _CannotCompile(f"type {value!r}")
    if len(names) == 1:
        one = _TYPES[names[0]]
        if names[0] == "object":  # the usual cases first: exact types, one test
            return lambda v: type(v) is dict or one(v)
        if names[0] == "integer":
            return lambda v: type(v) is int or one(v)
        if names[0] == "string":
            return lambda v: type(v) is str or one(v)
        return one
    tests = [_TYPES[name] for name in names]
    return lambda v: any(test(v) for test in tests)


def _equal_to(constant: Any) -> Check:
    """``jsonschema._utils.equal(v, constant)`` for a string or a number constant."""
    if isinstance(constant, str):
        return lambda v: v == constant
    if isinstance(constant, int | float) and not isinstance(constant, bool):
        # equal() compares True and False as themselves, never as 1 and 0
        return lambda v: v is not True and v is not False and v == constant
    raise _CannotCompile(f"constant {constant!r}")


def _const(value: Any, schema: dict[str, Any]) -> Check:
    return _equal_to(value)


def _enum(value: Any, schema: dict[str, Any]) -> Check:
    tests = [_equal_to(each) for each in value]
    strings = frozenset(each for each in value if isinstance(each, str))
    if len(strings) == len(value):  # a plain str is in the enum when it is in the set
        return lambda v: v in strings if type(v) is str else any(t(v) for t in tests)
    return lambda v: any(t(v) for t in tests)


def _bound(fails: Callable[[Any, Any], bool]) -> Callable[[Any, dict[str, Any]], Check]:
    def make(limit: Any, schema: dict[str, Any]) -> Check:
        return lambda v: not _is_number(v) or not fails(v, limit)

    return make


def _required(value: Any, schema: dict[str, Any]) -> Check:
    names = list(value)

    def check(v: Any) -> bool:
        if not isinstance(v, dict):
            return True
        for name in names:  # noqa: SIM110 - as above
            if name not in v:
                return False
        return True

    return check


def _properties(value: Any, schema: dict[str, Any]) -> Check:
    checks = [(name, _compile(sub)) for name, sub in value.items()]

    def check(v: Any) -> bool:
        if not isinstance(v, dict):
            return True
        for name, test in checks:  # noqa: SIM110 - as above
            if name in v and not test(v[name]):
                return False
        return True

    return check


def _additional(value: Any, schema: dict[str, Any]) -> Check:
    if value is True:
        return lambda v: True
    if value is not False or "patternProperties" in schema:
        raise _CannotCompile("additionalProperties other than true or false")
    known = frozenset(schema.get("properties", {}))
    return lambda v: not isinstance(v, dict) or known.issuperset(v)


def _pattern(value: Any, schema: dict[str, Any]) -> Check:
    regex = re.compile(value)
    return lambda v: not isinstance(v, str) or regex.search(v) is not None


def _not(value: Any, schema: dict[str, Any]) -> Check:
    check = _compile(value)
    return lambda v: not check(v)


def _all_of(value: Any, schema: dict[str, Any]) -> Check:
    checks = [_compile(sub) for sub in value]
    return lambda v: all(check(v) for check in checks)


def _any_of(value: Any, schema: dict[str, Any]) -> Check:
    checks = [_compile(sub) for sub in value]
    return lambda v: any(check(v) for check in checks)


def _one_of(value: Any, schema: dict[str, Any]) -> Check:
    checks = [_compile(sub) for sub in value]
    return lambda v: sum(1 for check in checks if check(v)) == 1


_KEYWORDS: dict[str, Callable[[Any, dict[str, Any]], Check]] = {
    "type": _type,
    "const": _const,
    "enum": _enum,
    "minimum": _bound(lambda v, m: v < m),
    "maximum": _bound(lambda v, m: v > m),
    "exclusiveMinimum": _bound(lambda v, m: v <= m),
    "exclusiveMaximum": _bound(lambda v, m: v >= m),
    "required": _required,
    "properties": _properties,
    "additionalProperties": _additional,
    "pattern": _pattern,
    "not": _not,
    "allOf": _all_of,
    "anyOf": _any_of,
    "oneOf": _one_of,
}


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
    quick = typed_checks().get(kind) if isinstance(kind, str) else None
    if quick is not None and quick(message):
        return None
    fast = typed_validators().get(kind) if isinstance(kind, str) else None
    if quick is None and fast is not None and fast.is_valid(message):
        return None
    errors = list(message_validator().iter_errors(message))
    if not errors:
        return None
    best: ValidationError | None = best_match(errors)
    return best

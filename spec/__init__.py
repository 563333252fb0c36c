"""The grounding protocols' specification, installed as data.

The files beside this module are the single source of truth for the protocols: the
message and agent-port schemas, the state machines, the conflict-resolution decision
table, the protocol parameters and the normative prose. This module only locates and
loads them, and `groundspec.validation` builds message validators from the schema; they
hold no protocol logic, so that the reference agent, the conformance suite and the
simulator, which all read them, share data and nothing else.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "SPEC_DIR",
    "decision_table",
    "machine",
    "machine_names",
    "message_schema",
    "parameters",
    "port_schema",
    "read_json",
    "read_yaml",
]

SPEC_DIR = Path(__file__).resolve().parent
"""Directory holding the specification files."""


def read_json(relative: str) -> Any:
    """Parse a JSON file of the specification, given its path relative to SPEC_DIR."""
    with (SPEC_DIR / relative).open(encoding="utf-8") as fh:
        return json.load(fh)


def read_yaml(relative: str) -> Any:
    """Parse a YAML file of the specification, given its path relative to SPEC_DIR."""
    with (SPEC_DIR / relative).open(encoding="utf-8") as fh:
        return yaml.safe_load(fh)


@cache
def message_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of every protocol message."""
    result: dict[str, Any] = read_json("schemas/messages.schema.json")
    return result


@cache
def port_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of the agent port and its stdio frames."""
    result: dict[str, Any] = read_json("schemas/port.schema.json")
    return result


@cache
def parameters() -> dict[str, float]:
    """Default value of every protocol parameter, by name."""
    table = read_yaml("parameters.yaml")["parameters"]
    return {name: entry["value"] for name, entry in table.items()}


def machine_names() -> list[str]:
    """Names of the protocol state machines (one file each under machines/)."""
    return sorted(p.stem for p in (SPEC_DIR / "machines").glob("*.yaml"))


@cache
def machine(name: str) -> dict[str, Any]:
    """The state machine of one protocol, as data."""
    result: dict[str, Any] = read_yaml(f"machines/{name}.yaml")
    return result


@cache
def decision_table() -> dict[str, Any]:
    """The conflict-resolution decision table, as data."""
    result: dict[str, Any] = read_yaml("decision_table.yaml")
    return result

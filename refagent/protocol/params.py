"""Protocol parameters: the numbers of spec/parameters.yaml as one validated value."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import groundspec

__all__ = ["ParameterError", "ProtocolParams"]


class ParameterError(ValueError):
    """A protocol parameter is unknown or has a value it cannot take."""


@dataclass(frozen=True, slots=True)
class ProtocolParams:
    """Every number the protocols use; defaults come from spec/parameters.yaml.

    Build with `ProtocolParams.default()` or `ProtocolParams.from_mapping(overrides)`,
    which reject unknown names and bad values with an error naming the parameter.
    """

    label_min: int
    label_max: int
    epsilon: float
    flood_radius: float
    meeting_range: float
    meeting_refcount: int
    meeting_timeout: float
    reinvite_backoff: float
    cooldown: float
    demo_range: float
    demo_grounding_radius: float
    offer_timeout: float
    demo_drive_timeout: float
    verdict_timeout: float
    follow_timeout: float
    perception_max_age: float
    duplicate_window: int
    symbolic_min_separation: float

    @classmethod
    def default(cls) -> ProtocolParams:
        """The specification's defaults."""
        return cls.from_mapping({})

    @classmethod
    def from_mapping(cls, overrides: Mapping[str, Any]) -> ProtocolParams:
        """The defaults with `overrides` applied; every value is checked."""
        values: dict[str, Any] = dict(groundspec.parameters())
        names = {f.name for f in fields(cls)}
        if set(values) != names:
            raise ParameterError(
                f"spec/parameters.yaml and ProtocolParams disagree: {sorted(set(values) ^ names)}"
            )
        for name, value in overrides.items():
            if name not in names:
                raise ParameterError(f"unknown protocol parameter {name!r}")
            values[name] = value
        return cls(**{name: _checked(name, values[name], f.type) for name, f in _FIELDS.items()})

    def with_(self, **changes: Any) -> ProtocolParams:
        """A copy with some parameters changed (checked like from_mapping)."""
        return replace(self, **{k: _checked(k, v, _FIELDS[k].type) for k, v in changes.items()})

    def __post_init__(self) -> None:
        if self.label_max < self.label_min:
            raise ParameterError("label_max must not be smaller than label_min")
        schema_max = _schema_label_max()
        if self.label_max > schema_max:
            raise ParameterError(
                f"label_max must be at most {schema_max}, the largest label the message "
                f"schema allows (KB-3), got {self.label_max}"
            )
        if self.meeting_refcount < 1:
            raise ParameterError("meeting_refcount must be at least 1")


def _schema_label_max() -> int:
    """The largest label a message may carry, from the message schema (one place)."""
    maximum: int = groundspec.message_schema()["$defs"]["label"]["maximum"]
    return maximum


def _checked(name: str, value: Any, annotation: object) -> Any:
    integral = annotation in (int, "int")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"parameter {name!r} must be a number, got {value!r}")
    if integral and not float(value).is_integer():
        raise ParameterError(f"parameter {name!r} must be an integer, got {value!r}")
    if value != value or value in (float("inf"), float("-inf")):
        raise ParameterError(f"parameter {name!r} must be finite, got {value!r}")
    if value < 0:
        raise ParameterError(f"parameter {name!r} must not be negative, got {value!r}")
    return int(value) if integral else float(value)


_FIELDS = {f.name: f for f in fields(ProtocolParams)}

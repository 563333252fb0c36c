"""The check an agent makes of each observation before it acts on it (PORT-13).

The port schema (`$defs/observation` of spec/schemas/port.schema.json) gives the shape
of an observation; PORT-13 adds what a schema cannot say: every number is finite,
`t` does not go back (PORT-3), a sonar gives one range per transducer, and its ranges
and maximum range are not negative. A host in the same process can hand an agent a
NaN from a faulty sensor, and a NaN peer position would otherwise open a meeting with
a place no one can drive to, so both reference agents run this check first and refuse
the whole step, before any change of state.

The check is hand-written rather than a jsonschema validation because it runs at
every control step of every robot; `tests/protocol/test_observation.py` holds it to
the schema on valid and invalid observations alike. Message items are not checked
here: PORT-6 has the agent validate each one and discard an invalid one (AG-8).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["ObservationError", "check_observation"]

_KEYS = frozenset(("t", "pose", "peers", "markers", "sonar", "messages", "motion"))
_POSE_KEYS = frozenset(("x", "y", "theta"))
_PEER_KEYS = frozenset(("id", "x", "y"))
_MARKER_KEYS = frozenset(("id", "kind", "x", "y"))
_SONAR_KEYS = frozenset(("angles", "ranges", "max_range", "offset"))
_MARKER_KINDS = frozenset(("feature", "goal"))
_STATUSES = frozenset(("idle", "moving", "arrived", "blocked"))
_ID_MAX = 2**31 - 1


class ObservationError(ValueError):
    """An observation the agent refuses (PORT-13); the message names the field."""


def check_observation(obs: Any, last_t: float | None = None) -> None:
    """Raise `ObservationError` unless `obs` is a valid observation (PORT-13) for an
    agent whose previous step was at host time `last_t` (None before its first)."""
    fields = _object(obs, "observation", _KEYS)
    t = _number(fields["t"], "t")
    if t < 0:
        raise ObservationError(f"t must be >= 0, got {t!r}")
    if last_t is not None and t < last_t:
        raise ObservationError(f"t went back from {last_t!r} to {t!r} (PORT-3)")
    pose = _object(fields["pose"], "pose", _POSE_KEYS)
    for key in ("x", "y", "theta"):
        _number(pose[key], f"pose.{key}")
    for k, peer in enumerate(_array(fields["peers"], "peers")):
        where = f"peers[{k}]"
        p = _object(peer, where, _PEER_KEYS)
        _identifier(p["id"], f"{where}.id", _ID_MAX)
        _number(p["x"], f"{where}.x")
        _number(p["y"], f"{where}.y")
    for k, marker in enumerate(_array(fields["markers"], "markers")):
        where = f"markers[{k}]"
        m = _object(marker, where, _MARKER_KEYS)
        _identifier(m["id"], f"{where}.id", None)
        if not isinstance(m["kind"], str) or m["kind"] not in _MARKER_KINDS:
            raise ObservationError(f"{where}.kind must be 'feature' or 'goal', got {m['kind']!r}")
        _number(m["x"], f"{where}.x")
        _number(m["y"], f"{where}.y")
    if fields["sonar"] is not None:
        _check_sonar(fields["sonar"])
    for k, item in enumerate(_array(fields["messages"], "messages")):
        if not isinstance(item, Mapping | str):
            raise ObservationError(
                f"messages[{k}] must be an object or a string, got {type(item).__name__}"
            )
    motion = _object(fields["motion"], "motion", frozenset(("status",)))
    if not isinstance(motion["status"], str) or motion["status"] not in _STATUSES:
        raise ObservationError(
            f"motion.status must be one of {sorted(_STATUSES)}, got {motion['status']!r}"
        )


def _check_sonar(value: Any) -> None:
    sonar = _object(value, "sonar", _SONAR_KEYS)
    angles = _array(sonar["angles"], "sonar.angles")
    ranges = _array(sonar["ranges"], "sonar.ranges")
    if len(angles) != len(ranges):
        raise ObservationError(
            f"sonar has {len(angles)} angles but {len(ranges)} ranges; they must match"
        )
    for k, a in enumerate(angles):
        _number(a, f"sonar.angles[{k}]")
    for k, r in enumerate(ranges):
        if r is not None and _number(r, f"sonar.ranges[{k}]") < 0:
            raise ObservationError(f"sonar.ranges[{k}] must be >= 0 or null, got {r!r}")
    if _number(sonar["max_range"], "sonar.max_range") <= 0:
        raise ObservationError(f"sonar.max_range must be > 0, got {sonar['max_range']!r}")
    if _number(sonar["offset"], "sonar.offset") < 0:
        raise ObservationError(f"sonar.offset must be >= 0, got {sonar['offset']!r}")


def _object(value: Any, where: str, keys: frozenset[str]) -> Mapping[str, Any]:
    """`value` as an object with exactly the fields `keys` (the schema allows no other)."""
    if not isinstance(value, Mapping):
        raise ObservationError(f"{where} must be an object, got {type(value).__name__}")
    if value.keys() != keys:
        missing = sorted(keys - value.keys())
        extra = sorted(str(k) for k in value.keys() - keys)
        detail = "; ".join(
            part
            for part in (
                f"missing {', '.join(missing)}" if missing else "",
                f"unknown {', '.join(extra)}" if extra else "",
            )
            if part
        )
        raise ObservationError(f"{where} has the wrong fields: {detail}")
    return value


def _array(value: Any, where: str) -> list[Any] | tuple[Any, ...]:
    if not isinstance(value, list | tuple):
        raise ObservationError(f"{where} must be an array, got {type(value).__name__}")
    return value


def _number(value: Any, where: str) -> float:
    """`value` as a float, when it is a finite JSON number (bool is not one)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ObservationError(f"{where} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ObservationError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _identifier(value: Any, where: str, maximum: int | None) -> None:
    """An agent id (0..2^31 - 1) or a marker id (any integer >= 0)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ObservationError(f"{where} must be an integer, got {value!r}")
    if value < 0 or (maximum is not None and value > maximum):
        bound = f"0..{maximum}" if maximum is not None else ">= 0"
        raise ObservationError(f"{where} must be an integer {bound}, got {value!r}")

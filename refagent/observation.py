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

__all__ = ["ObservationError", "check_observation", "looks_valid"]

_KEYS = frozenset(("t", "pose", "peers", "markers", "sonar", "messages", "motion"))
_POSE_KEYS = frozenset(("x", "y", "theta"))
_PEER_KEYS = frozenset(("id", "x", "y"))
_MARKER_KEYS = frozenset(("id", "kind", "x", "y"))
_SONAR_KEYS = frozenset(("angles", "ranges", "max_range", "offset"))
_MOTION_KEYS = frozenset(("status",))
_MARKER_KINDS = frozenset(("feature", "goal"))
_STATUSES = frozenset(("idle", "moving", "arrived", "blocked"))
_ID_MAX = 2**31 - 1
_INF = math.inf


class ObservationError(ValueError):
    """An observation the agent refuses (PORT-13); the message names the field."""


def check_observation(obs: Any, last_t: float | None = None) -> None:
    """Raise `ObservationError` unless `obs` is a valid observation (PORT-13) for an
    agent whose previous step was at host time `last_t` (None before its first)."""
    if not looks_valid(obs, last_t):
        _explain(obs, last_t)


def _finite(v: Any) -> bool:
    """A float that is neither NaN nor infinite (for those, v - v is NaN)."""
    return type(v) is float and v - v == 0.0


def looks_valid(obs: Any, last_t: float | None = None) -> bool:
    """A quick test that accepts only valid observations, and all the usual ones.

    It runs at every step of every robot, so it asks for exact types (a float where the
    port has a number, a dict where it has an object) and builds no message. What it
    does not accept is handed to `_explain`, which accepts every valid observation
    (integers for numbers included) and names the first fault of the rest. Only its
    soundness matters for correctness: True must mean valid (a test holds it to that).

    For the same reason it is written for speed (`_quick_test` says how); a missing
    field raises KeyError there, which is a fault like any other.
    """
    try:
        return _quick_test(obs, last_t)
    except KeyError:
        return False


def _quick_test(obs: Any, last_t: float | None) -> bool:
    """The body of `looks_valid`. Two shortcuts, each several times quicker than the
    plain test it replaces (the test was a tenth of a robot's step):

    - a dict has exactly the fields F when it has len(F) fields and each of F is looked
      up without a KeyError (comparing ``d.keys()`` with a set goes over the dict in a
      slower, generic way);
    - floats ``a, b, ...`` are all finite exactly when ``a - a + b - b + ... == 0.0``,
      since ``v - v`` is 0.0 for a finite float and NaN for a NaN or an infinity, and
      NaN spreads through the sum; inline, this saves a call of `_finite` per number.
    """
    if type(obs) is not dict or len(obs) != len(_KEYS):
        return False
    t, pose, peers, markers = obs["t"], obs["pose"], obs["peers"], obs["markers"]
    sonar, messages, motion = obs["sonar"], obs["messages"], obs["motion"]
    if not (_finite(t) and t >= 0.0 and (last_t is None or t >= last_t)):
        return False
    if type(pose) is not dict or len(pose) != 3:
        return False
    x, y, theta = pose["x"], pose["y"], pose["theta"]
    if not (
        type(x) is float
        and type(y) is float
        and type(theta) is float
        and x - x + y - y + theta - theta == 0.0
    ):
        return False
    if type(peers) is not list:
        return False
    for p in peers:
        if type(p) is not dict or len(p) != 3:
            return False
        pid, x, y = p["id"], p["x"], p["y"]
        if not (
            type(pid) is int
            and 0 <= pid <= _ID_MAX
            and type(x) is float
            and type(y) is float
            and x - x + y - y == 0.0
        ):
            return False
    if type(markers) is not list:
        return False
    for m in markers:
        if type(m) is not dict or len(m) != 4:
            return False
        mid, kind, x, y = m["id"], m["kind"], m["x"], m["y"]
        if not (
            type(mid) is int
            and mid >= 0
            and type(kind) is str
            and kind in _MARKER_KINDS
            and type(x) is float
            and type(y) is float
            and x - x + y - y == 0.0
        ):
            return False
    if sonar is not None and not _sonar_looks_valid(sonar):
        return False
    if type(messages) is not list:
        return False
    for item in messages:
        if type(item) is not dict and type(item) is not str:
            return False
    if type(motion) is not dict or len(motion) != 1:
        return False
    status = motion["status"]
    return type(status) is str and status in _STATUSES


def _sonar_looks_valid(sonar: Any) -> bool:
    """The sonar part of `_quick_test` (which catches the KeyError of a missing field)."""
    if type(sonar) is not dict or len(sonar) != 4:
        return False
    angles, ranges = sonar["angles"], sonar["ranges"]
    max_range, offset = sonar["max_range"], sonar["offset"]
    if type(angles) is not list or type(ranges) is not list or len(angles) != len(ranges):
        return False
    # the two lists hold most of the numbers of an observation: one pass over each,
    # with the tests inline; a range lies in [0, inf) unless it is None
    for a in angles:
        if not (type(a) is float and a - a == 0.0):
            return False
    for r in ranges:
        if not (type(r) is float and 0.0 <= r < _INF) and r is not None:
            return False
    return _finite(max_range) and max_range > 0.0 and _finite(offset) and offset >= 0.0


def _explain(obs: Any, last_t: float | None) -> None:
    """The full check, naming the first fault it finds; returns for a valid `obs`."""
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
    motion = _object(fields["motion"], "motion", _MOTION_KEYS)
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

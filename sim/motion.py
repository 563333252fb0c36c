"""Carrying out motion requests (PORT-8) and reporting their status (PORT-7).

``MotionRequest`` is a checked copy of an action's ``motion`` value. ``plan`` turns
the current request and the robot's state into a wheel command (v, w) and a status
before the physics runs; after it, the world downgrades ``moving`` to ``blocked`` when
the robot was touching something and did not move as commanded.

- ``stop`` and ``resume`` (there is no task behaviour in the world itself): stand still,
  ``idle``.
- ``drive``: the wheel command as given (clipped to the limits); ``moving``, or ``idle``
  for a zero command.
- ``goto``: turn on the spot towards the point, then drive straight at it, steering;
  ``arrived`` within ``arrive_tolerance``.
- ``face``: turn on the spot towards the peer; ``arrived`` when within
  ``face_tolerance`` of its bearing.
- ``follow``: drive towards the peer until ``follow_distance`` from it, facing it;
  ``arrived`` while within ``follow_distance + follow_slack`` and facing it.

A request that names a peer not in the arena cannot be carried out: ``blocked``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

from .frames import wrap_angle

__all__ = ["MotionConfig", "MotionError", "MotionRequest", "Plan", "plan"]

_KINDS = {
    "stop": (),
    "resume": (),
    "goto": ("x", "y"),
    "face": ("peer",),
    "follow": ("peer",),
    "drive": ("v", "w"),
}


class MotionError(ValueError):
    """An action's motion value does not follow the port schema."""


class MotionRequest(NamedTuple):
    """A motion request from an action: its kind and its numbers (own frame for goto)."""

    kind: str
    x: float = 0.0
    y: float = 0.0
    peer: int = -1
    v: float = 0.0
    w: float = 0.0

    @classmethod
    def from_json(cls, value: Any) -> MotionRequest:
        """Check an action's non-null ``motion`` against the port schema's shapes."""
        if not isinstance(value, dict):
            raise MotionError(f"motion must be an object or null, not {type(value).__name__}")
        kind = value.get("kind")
        if kind == "drive" and len(value) == 3:  # the common case, checked inline
            v, w = value.get("v"), value.get("w")
            if type(v) is float and type(w) is float and math.isfinite(v + w):
                # tuple.__new__ skips the generated __new__'s Python call (once per robot
                # and step); the fields are the same, in the declared order.
                return tuple.__new__(cls, ("drive", 0.0, 0.0, -1, v, w))
        if kind not in _KINDS:
            raise MotionError(f"motion kind {kind!r} is not one of {sorted(_KINDS)}")
        fields = _KINDS[kind]
        extra = set(value) - {"kind", *fields}
        if extra:
            raise MotionError(f"motion {kind!r} has unknown keys {sorted(extra)}")
        numbers: dict[str, Any] = {}
        for name in fields:
            item: Any = value.get(name)
            if name == "peer":
                if type(item) is not int or not 0 <= item <= 2147483647:
                    raise MotionError(f"motion {kind!r} needs an integer peer id, got {item!r}")
            elif type(item) not in (int, float) or not math.isfinite(item):
                raise MotionError(f"motion {kind!r} needs a finite number {name!r}, got {item!r}")
            numbers[name] = float(item) if name != "peer" else item
        return cls(kind, **numbers)


@dataclass(frozen=True)
class MotionConfig:
    """Gains and tolerances of the host's simple motion controllers."""

    arrive_tolerance: float = 0.15
    face_tolerance: float = 0.1
    turn_first_angle: float = 0.35
    heading_gain: float = 2.0
    speed_gain: float = 1.0
    follow_distance: float = 1.0
    follow_slack: float = 0.25
    follow_gain: float = 2.0
    blocked_progress: float = 0.3


class Plan(NamedTuple):
    """The wheel command for one control step and the status to report."""

    v: float
    w: float
    status: str


_IDLE = Plan(0.0, 0.0, "idle")


def plan(
    request: MotionRequest | None,
    pose: tuple[float, float, float],
    target: tuple[float, float] | None,
    config: MotionConfig,
    max_speed: float,
    max_turn_rate: float,
) -> Plan:
    """Wheel command and status for ``request`` from the world ``pose``.

    ``target`` is the world point the request aims at: the goto point, or the peer's
    position for face and follow (None when that peer is not in the arena).
    """
    if request is None or request.kind in ("stop", "resume"):
        return _IDLE
    if request.kind == "drive":
        v = min(max(request.v, -max_speed), max_speed)
        w = min(max(request.w, -max_turn_rate), max_turn_rate)
        return Plan(v, w, "moving" if (v != 0.0 or w != 0.0) else "idle")
    if target is None:
        return Plan(0.0, 0.0, "blocked")
    x, y, theta = pose
    dx, dy = target[0] - x, target[1] - y
    dist = math.hypot(dx, dy)
    err = wrap_angle(math.atan2(dy, dx) - theta) if dist > 1e-9 else 0.0
    w = min(max(config.heading_gain * err, -max_turn_rate), max_turn_rate)
    if request.kind == "goto":
        if dist <= config.arrive_tolerance:
            return Plan(0.0, 0.0, "arrived")
        if abs(err) > config.turn_first_angle:
            return Plan(0.0, w, "moving")
        v = min(max_speed, config.speed_gain * dist + 0.05)
        return Plan(v, w, "moving")
    if request.kind == "face":
        if abs(err) <= config.face_tolerance:
            return Plan(0.0, 0.0, "arrived")
        return Plan(0.0, w, "moving")
    # follow
    gap = dist - config.follow_distance
    facing = abs(err) <= config.turn_first_angle
    if gap <= 0.0:
        status = "arrived" if facing else "moving"
        return Plan(0.0, w if not facing or abs(err) > config.face_tolerance else 0.0, status)
    v = min(max_speed, config.follow_gain * gap + 0.05) if facing else 0.0
    status = "arrived" if (gap <= config.follow_slack and facing) else "moving"
    return Plan(v, w, status)

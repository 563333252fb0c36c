"""Motion requests of the port turned into IR-SIM velocity commands (PORT-7, PORT-8).

An IR-SIM differential robot takes ``[v, w]`` each step (forward m/s, turn rad/s) and
clips it to its own ``vel_min`` / ``vel_max``. The host clips first, to the same limits,
so that what it reports as commanded is what IR-SIM runs:

- ``drive``: the wheel command, clipped; ``moving`` (``idle`` for a zero command).
- ``stop``: ``[0, 0]``; ``idle``.
- ``resume`` hands motion back to the robot's own task behaviour, which on IR-SIM is
  the ``behavior`` of the robot's YAML entry (``dash``, ``rvo``, ...): the host passes
  no command, and IR-SIM's behaviour drives (a robot without one stands still); ``idle``.
- ``goto``, ``face`` and ``follow`` are intent-level requests for a stack with a
  navigation layer of its own. This host has none (the reference robot never sends
  them: it plans and sends ``drive``), so it holds the robot still and reports
  ``blocked``, as PORT-8 asks of a host that cannot carry out a request.

After IR-SIM's step, a ``moving`` robot that touched something (IR-SIM's contact
sensor) and covered less than ``blocked_progress`` of what its command asked is
``blocked`` at its next observation (PORT-7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["IDLE", "Command", "MotionError", "check_motion", "command_for"]

_FIELDS = {
    "stop": (),
    "resume": (),
    "goto": ("x", "y"),
    "face": ("peer",),
    "follow": ("peer",),
    "drive": ("v", "w"),
}


class MotionError(ValueError):
    """An action's ``motion`` does not follow the port schema; names what is wrong."""


@dataclass(frozen=True)
class Command:
    """What the host does with a request this step: the velocity for IR-SIM (None
    hands the robot to IR-SIM's own behaviour) and the status it reports (PORT-7)."""

    velocity: tuple[float, float] | None
    status: str

    @property
    def moves(self) -> bool:
        """Whether the command asks the wheels to turn."""
        return self.velocity is not None and self.velocity != (0.0, 0.0)


IDLE = Command((0.0, 0.0), "idle")


def check_motion(value: Any) -> dict[str, Any]:
    """A non-null action ``motion`` checked against the port schema's shapes."""
    if not isinstance(value, dict):
        raise MotionError(f"motion must be an object or null, not {type(value).__name__}")
    kind = value.get("kind")
    if kind not in _FIELDS:
        raise MotionError(f"motion kind must be one of {sorted(_FIELDS)}, got {kind!r}")
    extra = set(value) - {"kind", *_FIELDS[kind]}
    missing = set(_FIELDS[kind]) - set(value)
    if extra or missing:
        raise MotionError(f"{kind}: unknown keys {sorted(extra)} or missing {sorted(missing)}")
    for key in _FIELDS[kind]:
        v = value[key]
        if key == "peer":
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 2**31 - 1:
                raise MotionError(f"{kind}.peer must be an agent id, got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise MotionError(f"{kind}.{key} must be a finite number, got {v!r}")
    return value


def command_for(
    request: dict[str, Any] | None,
    vel_min: tuple[float, float],
    vel_max: tuple[float, float],
) -> Command:
    """The command and status for the request in force (None: no request yet)."""
    if request is None:
        return IDLE
    kind = request["kind"]
    if kind == "drive":
        v = min(max(float(request["v"]), vel_min[0]), vel_max[0])
        w = min(max(float(request["w"]), vel_min[1]), vel_max[1])
        return Command((v, w), "moving" if (v != 0.0 or w != 0.0) else "idle")
    if kind == "stop":
        return IDLE
    if kind == "resume":
        return Command(None, "idle")
    return Command((0.0, 0.0), "blocked")  # goto, face, follow: no navigation layer here

"""The test hooks of the agent port (PORT-11, PORT-12, PORT-15), answered the same way by
every reference agent."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from .opening import OpeningPolicy
from .protocol import IndexicalRef, ProtocolCore

__all__ = ["answer_hook", "goal_understood"]


def answer_hook(
    core: ProtocolCore,
    opening: OpeningPolicy,
    request: Mapping[str, Any],
    begin_iteration: Callable[[], None],
) -> dict[str, Any]:
    """The result of one hook request. Raises ValueError for a request it cannot honour,
    naming what is wrong."""
    store = core.store
    name = request.get("hook")
    if name == "list_groundings":
        return {"groundings": [g.to_json() for g in store]}
    if name == "create_grounding":
        x, y = _number(request, "x"), _number(request, "y")
        if "label" in request:
            label = request["label"]
            if label in store:
                raise ValueError(f"label {label} is already grounded")
            grounding = store.insert(label, x, y, int(request.get("refcount", 1)))
        else:
            grounding, _ = store.make(x, y, core.rng)  # KB-6
            if "refcount" in request:
                grounding = store.set_count(grounding.label, int(request["refcount"]))
        return {"grounding": grounding.to_json()}
    if name == "initiate":
        protocol, peer = request.get("protocol"), request.get("peer")
        if protocol not in ("label_at_meeting", "location_exchanger"):
            raise ValueError(f"initiate: unknown protocol {protocol!r}")
        if isinstance(peer, bool) or not isinstance(peer, int):
            raise ValueError("initiate: peer must be an agent id")
        return {"accepted": opening.request(core, protocol, peer)}
    if name == "begin_iteration":
        core.forget_goal()
        begin_iteration()
        return {}
    if name == "goal_understood":
        return goal_understood(core)
    raise ValueError(f"unknown hook {name!r}")


def goal_understood(core: ProtocolCore) -> dict[str, Any]:
    """The result of the goal_understood hook (PORT-15): the latest goal reference the
    agent understood in this task, its kind and the point it decoded to."""
    heard = core.understood
    if heard is None or heard.point is None:
        return {"understood": False}
    kind = "indexical" if isinstance(heard.ref, IndexicalRef) else "symbolic"
    x, y = heard.point
    return {"understood": True, "kind": kind, "point": {"x": x, "y": y}}


def _number(request: Mapping[str, Any], key: str) -> float:
    value = request.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{key} must be a finite number, got {value!r}")
    return float(value)

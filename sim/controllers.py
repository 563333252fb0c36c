"""Plain scripted controllers for tests, checks and the benchmark.

They speak the agent port like any agent but hold no groundings: ``WanderAgent``
wanders and avoids obstacles by sonar and now and then sends a schema-valid message
(an invitation to the nearest peer it sees, or a goal broadcast); ``ScriptedAgent``
replays a fixed timetable of motion requests and messages.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["ScriptedAgent", "WanderAgent"]

_FRONT = (2, 3, 4, 5)  # Pioneer ring: +30, +10, -10, -30 degrees
_LEFT = (0, 1)  # +90, +50
_RIGHT = (6, 7)  # -50, -90


def _nearest(ranges: list[float | None], indices: Sequence[int]) -> float:
    """Nearest echo among the given transducers (inf when none, or no sonar)."""
    best = math.inf
    if len(ranges) > max(indices):
        for i in indices:
            value = ranges[i]
            if value is not None and value < best:
                best = value
    return best


class WanderAgent:
    """Wander, turn away from what the front sonars see, talk to peers now and then.

    Made by the port's factory signature: ``WanderAgent(agent_id, rng, params)``.
    Params (all optional): ``speed`` (m/s, 0.4), ``avoid_range`` (m, 0.6),
    ``message_interval`` ((low, high) seconds between messages, (5, 15)),
    ``goal_share`` (share of messages that are goal broadcasts, 0.1).
    """

    def __init__(self, agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> None:
        self.agent_id = agent_id
        self.rng = rng
        self.speed = float(params.get("speed", 0.4))
        self.avoid_range = float(params.get("avoid_range", 0.6))
        low, high = params.get("message_interval", (5.0, 15.0))
        self.interval = (float(low), float(high))
        self.goal_share = float(params.get("goal_share", 0.1))
        self.turn = 0.0
        self.w = 0.0
        self.next_message = float(rng.uniform(*self.interval))
        self.msg_id = 0
        self.sent = 0

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        """One control step of the port (PORT-2)."""
        sonar = obs["sonar"]
        ranges: list[float | None] = sonar["ranges"] if sonar is not None else []
        front = _nearest(ranges, _FRONT)
        blocked = obs["motion"]["status"] == "blocked"
        if blocked or front < self.avoid_range:
            if self.turn == 0.0:
                left, right = _nearest(ranges, _LEFT), _nearest(ranges, _RIGHT)
                self.turn = 1.0 if left >= right else -1.0
            v = -0.1 if (blocked or front < 0.25) else 0.0
            w = 1.2 * self.turn
        else:
            self.turn = 0.0
            self.w = min(max(self.w + 0.15 * float(self.rng.standard_normal()), -0.5), 0.5)
            v, w = self.speed, self.w
        messages: list[dict[str, Any]] = []
        if obs["t"] >= self.next_message:
            self.next_message = obs["t"] + float(self.rng.uniform(*self.interval))
            message = self._message(obs)
            if message is not None:
                messages.append(message)
        return {"messages": messages, "motion": {"kind": "drive", "v": v, "w": w}}

    def _message(self, obs: dict[str, Any]) -> dict[str, Any] | None:
        self.msg_id += 1
        conv = f"w{self.agent_id}.{self.msg_id}"
        base = {
            "v": 1,
            "sender": self.agent_id,
            "conv": conv,
            "msg_id": self.msg_id,
            "in_reply_to": None,
        }
        if self.rng.random() < self.goal_share:
            label = int(self.rng.integers(0, 10001))
            self.sent += 1
            return {
                **base,
                "type": "GOAL",
                "receiver": "*",
                "body": {"ref": {"kind": "indexical", "label": label}},
            }
        peers = obs["peers"]
        if not peers:
            return None
        x, y = obs["pose"]["x"], obs["pose"]["y"]
        nearest = min(peers, key=lambda p: (math.hypot(p["x"] - x, p["y"] - y), p["id"]))
        self.sent += 1
        return {**base, "type": "LABEL_MEETING_START", "receiver": nearest["id"], "body": {}}

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        """Test hooks (PORT-11): this controller holds no groundings."""
        name = request.get("hook")
        if name == "list_groundings":
            return {"groundings": []}
        if name == "create_grounding":
            return {"grounding": None}
        return {"accepted": False}


class ScriptedAgent:
    """Replays a timetable: at each listed time, one motion request and/or messages.

    ``timetable`` is a sequence of ``(t, motion, messages)``; at the first step whose
    host time reaches ``t`` the entry is acted on (motion None keeps the current
    request). Every observation is kept in ``observations`` for inspection.
    """

    def __init__(
        self,
        timetable: Sequence[tuple[float, dict[str, Any] | None, list[Any]]] = (),
    ) -> None:
        self.timetable = sorted(timetable, key=lambda e: e[0])
        self.next = 0
        self.observations: list[dict[str, Any]] = []

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        """One control step of the port (PORT-2)."""
        self.observations.append(obs)
        motion: dict[str, Any] | None = None
        messages: list[Any] = []
        while self.next < len(self.timetable) and self.timetable[self.next][0] <= obs["t"] + 1e-9:
            _, entry_motion, entry_messages = self.timetable[self.next]
            if entry_motion is not None:
                motion = entry_motion
            messages.extend(entry_messages)
            self.next += 1
        return {"messages": messages, "motion": motion}

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        """Test hooks (PORT-11): a scripted controller holds no groundings."""
        del request
        return {"groundings": []}

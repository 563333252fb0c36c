"""An in-memory bus: a few agents on a plane, exact perception, a perfect radio.

This is the smallest host of the agent port (spec/port.md): enough to run both
protocols end to end for the demo and the tests, with every agent in its own random
private frame. It carries out intent-level motion (stop, goto, follow, face, resume)
kinematically at a fixed speed; there are no obstacles. Messages sent in one step are
delivered at the next. The simulator (sim/) is the full host.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

__all__ = ["Bus", "Frame", "PortAgent", "TraceLine"]


class PortAgent(Protocol):
    def step(self, obs: Mapping[str, Any]) -> dict[str, Any]: ...

    def hook(self, request: Mapping[str, Any]) -> dict[str, Any]: ...


@dataclass(frozen=True, slots=True)
class Frame:
    """An agent's private frame: its origin and heading in world coordinates."""

    ox: float
    oy: float
    heading: float

    @classmethod
    def random(cls, rng: np.random.Generator, extent: float = 50.0) -> Frame:
        return cls(
            float(rng.uniform(-extent, extent)),
            float(rng.uniform(-extent, extent)),
            float(rng.uniform(-math.pi, math.pi)),
        )

    def to_own(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.heading), math.sin(self.heading)
        dx, dy = x - self.ox, y - self.oy
        return (c * dx + s * dy, -s * dx + c * dy)

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.heading), math.sin(self.heading)
        return (self.ox + c * x - s * y, self.oy + s * x + c * y)


@dataclass
class _Body:
    agent: PortAgent
    frame: Frame
    x: float
    y: float
    theta: float
    motion: dict[str, Any] | None = None
    status: str = "idle"
    inbox: list[Any] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class TraceLine:
    t: float
    sender: int
    receiver: int | str
    message: dict[str, Any]

    def __str__(self) -> str:
        body = self.message.get("body", {})
        if "ref" in body:
            text = ", ".join(f"{k}={v}" for k, v in body["ref"].items())
        else:
            text = ", ".join(f"{k}={v}" for k, v in body.items())
        return f"t={self.t:6.1f}  A{self.sender} -> {self.receiver}  {self.message['type']} {text}"


class Bus:
    """Agents, their world poses and frames, and one clock. Step with `step()`.

    With `task_speed` > 0 an agent left to its task (no motion request, or `resume`)
    drives straight ahead at that speed, so that agents leave a conversation moving.
    """

    def __init__(
        self,
        dt: float = 0.1,
        speed: float = 0.5,
        perception_range: float = 8.0,
        follow_distance: float = 1.0,
        task_speed: float = 0.0,
    ) -> None:
        self.dt = dt
        self.speed = speed
        self.perception_range = perception_range
        self.follow_distance = follow_distance
        self.task_speed = task_speed  # agents left to their task drive straight on
        self.t = 0.0
        self.bodies: dict[int, _Body] = {}
        self.goal: tuple[float, float] | None = None
        self.trace: list[TraceLine] = []
        self.on_message: Callable[[TraceLine], None] | None = None

    def add(
        self, agent_id: int, agent: PortAgent, x: float, y: float, frame: Frame, theta: float = 0.0
    ) -> None:
        self.bodies[agent_id] = _Body(agent, frame, x, y, theta)

    def place(self, agent_id: int, x: float, y: float) -> None:
        body = self.bodies[agent_id]
        body.x, body.y = x, y

    def world_groundings(self, agent_id: int) -> list[tuple[int, float, float, int]]:
        """(label, world x, world y, refcount) of every grounding the agent holds."""
        body = self.bodies[agent_id]
        out = []
        for g in body.agent.hook({"hook": "list_groundings"})["groundings"]:
            wx, wy = body.frame.to_world(g["x"], g["y"])
            out.append((g["label"], wx, wy, g["refcount"]))
        return out

    def hook(self, agent_id: int, request: Mapping[str, Any]) -> dict[str, Any]:
        return self.bodies[agent_id].agent.hook(request)

    def own_point(self, agent_id: int, x: float, y: float) -> tuple[float, float]:
        """A world point in the agent's frame."""
        return self.bodies[agent_id].frame.to_own(x, y)

    def step(self) -> None:
        """One control step of every agent, in id order (PORT-2)."""
        outgoing: list[tuple[int, dict[str, Any]]] = []
        for agent_id in sorted(self.bodies):
            body = self.bodies[agent_id]
            action = body.agent.step(self._observation(agent_id, body))
            if action["motion"] is not None:
                body.motion = action["motion"]
                body.status = "moving" if body.motion["kind"] in ("goto", "follow") else "idle"
            outgoing.extend((agent_id, m) for m in action["messages"])
        for sender, message in outgoing:
            line = TraceLine(self.t, sender, message["receiver"], message)
            self.trace.append(line)
            if self.on_message is not None:
                self.on_message(line)
            receivers = (
                [i for i in sorted(self.bodies) if i != sender]
                if message["receiver"] == "*"
                else [message["receiver"]]
            )
            for r in receivers:
                if r in self.bodies:
                    self.bodies[r].inbox.append(message)
        for agent_id in sorted(self.bodies):
            self._move(self.bodies[agent_id])
        self.t = round(self.t + self.dt, 9)

    def run(self, seconds: float, until: Callable[[], bool] | None = None) -> None:
        end = self.t + seconds
        while self.t < end - 1e-9:
            self.step()
            if until is not None and until():
                return

    # ---- internals -------------------------------------------------------------
    def _observation(self, agent_id: int, body: _Body) -> dict[str, Any]:
        x, y = body.frame.to_own(body.x, body.y)
        peers = []
        for other_id, other in sorted(self.bodies.items()):
            if other_id == agent_id:
                continue
            if math.hypot(other.x - body.x, other.y - body.y) <= self.perception_range:
                ox, oy = body.frame.to_own(other.x, other.y)
                peers.append({"id": other_id, "x": ox, "y": oy})
        markers = []
        goal = self.goal
        if goal is not None and math.hypot(goal[0] - body.x, goal[1] - body.y) <= 1.0:
            gx, gy = body.frame.to_own(*goal)
            markers.append({"id": 0, "kind": "goal", "x": gx, "y": gy})
        inbox, body.inbox = body.inbox, []
        return {
            "t": self.t,
            "pose": {"x": x, "y": y, "theta": body.theta - body.frame.heading},
            "peers": peers,
            "markers": markers,
            "sonar": None,
            "messages": inbox,
            "motion": {"status": body.status},
        }

    def _move(self, body: _Body) -> None:
        motion = body.motion
        if motion is None or motion["kind"] in ("resume", "drive"):
            body.x += self.task_speed * self.dt * math.cos(body.theta)
            body.y += self.task_speed * self.dt * math.sin(body.theta)
            body.status = "idle"
            return
        if motion["kind"] == "stop":
            body.status = "idle"
            return
        if motion["kind"] == "face":
            peer = self.bodies.get(motion["peer"])
            if peer is not None:
                body.theta = math.atan2(peer.y - body.y, peer.x - body.x)
            body.status = "arrived"
            return
        if motion["kind"] == "goto":
            tx, ty = body.frame.to_world(motion["x"], motion["y"])
            stop_at = 0.0
        else:  # follow
            peer = self.bodies.get(motion["peer"])
            if peer is None:
                body.status = "blocked"
                return
            tx, ty, stop_at = peer.x, peer.y, self.follow_distance
        dx, dy = tx - body.x, ty - body.y
        distance = math.hypot(dx, dy)
        if distance > 1e-12:
            body.theta = math.atan2(dy, dx)
        travel = min(self.speed * self.dt, max(0.0, distance - stop_at))
        if travel > 0.0:
            body.x += travel * dx / distance
            body.y += travel * dy / distance
        body.status = "arrived" if distance - travel <= stop_at + 1e-9 else "moving"

"""One conversation: an instance of one role of one protocol's machine (AG-1).

A conversation runs the outputs of each transition it takes, in order. The outputs
common to both protocols (motion, timers, back-off, ending) are carried out here; the
protocol modules add the sends and knowledge-base changes of their own.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol

import numpy as np

from .machine import Machine, Transition
from .messages import Message
from .params import ProtocolParams
from .store import GroundingStore

__all__ = ["Conversation", "CoreServices", "MotionRequest"]

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class MotionRequest:
    """A motion request of the agent port (PORT-8), in the agent's frame."""

    kind: Literal["stop", "resume", "goto", "follow", "face"]
    x: float | None = None
    y: float | None = None
    peer: int | None = None

    def to_json(self) -> dict[str, Any]:
        if self.kind == "goto":
            return {"kind": "goto", "x": self.x, "y": self.y}
        if self.kind in ("follow", "face"):
            return {"kind": self.kind, "peer": self.peer}
        return {"kind": self.kind}


class CoreServices(Protocol):
    """What a conversation needs from the agent that holds it."""

    agent_id: int
    params: ProtocolParams
    store: GroundingStore
    rng: np.random.Generator

    @property
    def now(self) -> float: ...

    def position(self) -> Point: ...

    def peer_position(self, peer: int, max_age: float | None = None) -> Point | None: ...

    def send(
        self, conversation: Conversation, message_type: type[Message], **body: Any
    ) -> None: ...

    def request_motion(self, request: MotionRequest) -> None: ...

    def start_backoff(self, protocol: str) -> None: ...

    def may_initiate(self, protocol: str) -> bool: ...

    def available(self) -> bool: ...

    def record(self, event: object) -> None: ...


class Conversation:
    """Base of the two protocols' conversations."""

    MACHINE: ClassVar[Machine]
    PROTOCOL: ClassVar[str]
    INITIATOR: ClassVar[str]
    OPENING_STATE: ClassVar[str]

    def __init__(self, core: CoreServices, role: str, peer: int, conv_id: str) -> None:
        self.core = core
        self.role = role
        self.peer = peer
        self.conv_id = conv_id
        self.state = "IDLE"
        self.timer: str | None = None
        self.deadline: float | None = None
        self.last_sent_id: int | None = None
        self.last_received_id: int | None = None
        self.ended: Literal["engaged", "unengaged"] | None = None
        self.message: Message | None = None  # the message being handled, if any
        self.history: list[Transition] = []

    @property
    def is_initiator(self) -> bool:
        return self.role == self.INITIATOR

    @property
    def awaiting_first_answer(self) -> bool:
        """Sent an invitation and had no answer yet (the crossing case of AG-4)."""
        return self.is_initiator and self.state == self.OPENING_STATE

    def handle(self, input: str, message: Message | None = None) -> Transition:
        """Take the transition for `input` (raising ProtocolError if there is none)."""
        self.message = message
        t = self.MACHINE.select(self.role, self.state, input, self._guard)
        for output in t.outputs:
            self._output(output)
        self.history.append(t)
        self.state = t.target
        if t.target == "IDLE":
            self.deadline = None
            self.timer = None
        return t

    def accepts(self, input: str) -> bool:
        return self.MACHINE.accepts(self.role, self.state, input)

    # ---- guards ----------------------------------------------------------------
    def _guard(self, name: str) -> bool:
        guard: Callable[[], bool] = getattr(self, f"guard_{name}")
        return guard()

    def guard_may_initiate(self) -> bool:
        return self.core.may_initiate(self.PROTOCOL)

    def guard_available(self) -> bool:
        return self.core.available()

    def guard_unavailable(self) -> bool:
        return not self.core.available()

    # ---- outputs ---------------------------------------------------------------
    def _output(self, output: str) -> None:
        kind, name = output.split(":", 1)
        special: Callable[[], None] | None = getattr(self, f"out_{kind}_{name}", None)
        if special is not None:
            special()
        elif kind == "motion" and name in ("stop", "resume"):
            self.core.request_motion(MotionRequest(name))  # type: ignore[arg-type]
        elif kind == "timer":
            self.timer = name
            self.deadline = self.core.now + getattr(self.core.params, self.MACHINE.timers[name])
        elif kind == "backoff":
            self.core.start_backoff(name)
        elif kind == "end":
            self.ended = "engaged" if name == "engaged" else "unengaged"
        else:
            raise AssertionError(f"{self.PROTOCOL} has no handler for output {output}")

    def send(self, message_type: type[Message], **body: Any) -> None:
        self.core.send(self, message_type, **body)

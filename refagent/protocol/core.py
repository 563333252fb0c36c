"""The protocol core of one agent: routing, engagement and timers above the machines.

Sans-IO in the manner of h11 and aioquic: the core reads no clock and does no I/O.
Every input carries the host time `now`; outputs (messages to send, a motion request,
events) accumulate until the host takes them with `take_output()`. `next_deadline()`
says when the core next needs `handle_timers` to be called.

Implements clauses AG-1..AG-14 (routing and engagement), and GR-1/GR-5/GR-6 (goal
broadcasts) of spec/protocol.md.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .conversation import Conversation, MotionRequest
from .events import ConversationEnded, Discarded, Event, GoalHeard, Sent, TransitionTaken, Violation
from .exchanger import Demonstration
from .machine import LocalProtocolError, RemoteProtocolError, Transition
from .meeting import Meeting
from .messages import (
    DemoDecline,
    DemoLoc,
    Goal,
    GoalReference,
    LabelMeetingDecline,
    LabelMeetingStart,
    Message,
    MessageError,
    parse_message,
)
from .params import ProtocolParams
from .references import choose_reference, decode_reference
from .store import GroundingStore

__all__ = ["CoreOutput", "ProtocolCore"]

Point = tuple[float, float]
PROTOCOLS: dict[str, type[Conversation]] = {
    "label_at_meeting": Meeting,
    "location_exchanger": Demonstration,
}
_INVITATIONS: dict[type[Message], tuple[str, type[Message]]] = {
    LabelMeetingStart: ("label_at_meeting", LabelMeetingDecline),
    DemoLoc: ("location_exchanger", DemoDecline),
}
_RESPONDER = {"label_at_meeting": "responder", "location_exchanger": "observer"}
_OPENING_DECISION = {"label_at_meeting": "decision:invite", "location_exchanger": "decision:offer"}


@dataclass
class CoreOutput:
    """What the core produced since the last `take_output()`."""

    messages: list[Message] = field(default_factory=list)
    motion: MotionRequest | None = None
    events: list[Event] = field(default_factory=list)


class _SeenIds:
    """The last `window` message ids of one sender (AG-9)."""

    def __init__(self, window: int) -> None:
        self.order: deque[int] = deque()
        self.ids: set[int] = set()
        self.window = window

    def __contains__(self, msg_id: int) -> bool:
        return msg_id in self.ids

    def add(self, msg_id: int) -> None:
        self.ids.add(msg_id)
        self.order.append(msg_id)
        if len(self.order) > self.window:
            self.ids.discard(self.order.popleft())


class ProtocolCore:
    """One agent's side of both protocols and of the goal broadcast.

    `rng` is the agent's only source of randomness (PORT-10); `store` its knowledge base.
    """

    def __init__(
        self,
        agent_id: int,
        rng: np.random.Generator,
        params: ProtocolParams | None = None,
        store: GroundingStore | None = None,
    ) -> None:
        self.agent_id = agent_id
        self.rng = rng
        self.params = params or ProtocolParams.default()
        self.store = store if store is not None else GroundingStore(self.params)
        self.conversation: Conversation | None = None
        self.cooldown_until = -np.inf
        self.backoff_until: dict[str, float] = {p: -np.inf for p in PROTOCOLS}
        self.willing = True  # the brain may set False to give its task priority (AG-5)
        self._now = 0.0
        self._pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._seen_peers: dict[int, tuple[float, Point]] = {}
        self._seen_ids: dict[int, _SeenIds] = {}
        self._epoch: int | None = None
        self._next_msg_id = 0
        self._next_conv = 0
        self._out = CoreOutput()
        self.understood: GoalHeard | None = None
        """The latest goal reference understood in this task (GR-5, PORT-15)."""

    # ---- services for conversations (CoreServices) -------------------------------
    @property
    def now(self) -> float:
        return self._now

    def position(self) -> Point:
        return (self._pose[0], self._pose[1])

    def peer_position(self, peer: int, max_age: float | None = None) -> Point | None:
        """Latest perceived position of `peer`, if perceived at most `max_age` ago."""
        seen = self._seen_peers.get(peer)
        if seen is None or (max_age is not None and self._now - seen[0] > max_age):
            return None
        return seen[1]

    def send(self, conversation: Conversation, message_type: type[Message], **body: Any) -> None:
        message = self._message(
            message_type,
            conversation.peer,
            conversation.conv_id,
            conversation.last_received_id,
            **body,
        )
        conversation.last_sent_id = message.msg_id
        self._emit(message)

    def request_motion(self, request: MotionRequest) -> None:
        self._out.motion = request

    def start_backoff(self, protocol: str) -> None:
        self.backoff_until[protocol] = self._now + self.params.reinvite_backoff

    def may_initiate(self, protocol: str) -> bool:
        """AG-2: no conversation held, not cooling down, not backing off."""
        return (
            self.conversation is None
            and not self.cooling_down()
            and self._now >= self.backoff_until[protocol]
        )

    def available(self) -> bool:
        """AG-5: not cooling down and willing."""
        return self.willing and not self.cooling_down()

    def cooling_down(self) -> bool:
        return self._now < self.cooldown_until

    def record(self, event: object) -> None:
        self._out.events.append(event)  # type: ignore[arg-type]

    # ---- inputs --------------------------------------------------------------------
    def observe(
        self, now: float, pose: tuple[float, float, float], peers: Mapping[int, Point]
    ) -> None:
        """The agent's own pose and the peers it perceives now (PORT-4)."""
        self._advance(now)
        self._pose = (float(pose[0]), float(pose[1]), float(pose[2]))
        for peer, (x, y) in peers.items():
            self._seen_peers[int(peer)] = (now, (float(x), float(y)))

    def receive(self, raw: str | bytes | Mapping[str, Any], now: float) -> None:
        """One item of the inbox (PORT-6): validated, deduplicated and routed."""
        self._advance(now)
        try:
            message = parse_message(raw)
        except MessageError as exc:
            self.record(Discarded("invalid", str(exc)))  # AG-8
            return
        if not self._addressed_to_me(message):
            self.record(Discarded("not addressed to this agent", message.describe()))  # AG-8
            return
        seen = self._seen_ids.get(message.sender)
        if seen is not None and message.msg_id in seen:
            self.record(Discarded("duplicate", message.describe()))  # AG-9
            return
        if isinstance(message, Goal):
            self._hear_goal(message)  # GR-6
        elif type(message) in _INVITATIONS:
            self._invited(message)
        elif not self._route(message):
            return  # ignored (AG-7, AG-10): not even remembered, so nothing changed
        if seen is None:
            seen = self._seen_ids[message.sender] = _SeenIds(self.params.duplicate_window)
        seen.add(message.msg_id)

    def _addressed_to_me(self, message: Message) -> bool:
        """AG-8: a message for this agent (or everyone), and not from this agent itself."""
        return message.sender != self.agent_id and message.receiver in ("*", self.agent_id)

    def invite(self, peer: int, now: float) -> None:
        """Open a meeting with `peer` (LM.I01). Raises LocalProtocolError if AG-2 forbids."""
        self._open("label_at_meeting", peer, now)

    def offer(self, peer: int, now: float) -> None:
        """Offer `peer` a demonstration (LX.D01). Raises LocalProtocolError if not allowed."""
        self._open("location_exchanger", peer, now)

    def abort(self, now: float) -> None:
        """Abort the held conversation (AG-12)."""
        self._advance(now)
        if self.conversation is None:
            raise LocalProtocolError("-", "-", "IDLE", "decision:abort", "no conversation held")
        self._feed(self.conversation, "decision:abort")

    def motion_arrived(self, now: float) -> None:
        """The host reports that the current motion request is done (PORT-7)."""
        self._advance(now)
        conv = self.conversation
        if conv is not None and conv.accepts("perception:arrived"):
            self._feed(conv, "perception:arrived")

    def handle_timers(self, now: float) -> None:
        """Fire the held conversation's timer if it has expired (LM-8, LX-9)."""
        self._advance(now)
        conv = self.conversation
        if conv is not None and conv.deadline is not None and now >= conv.deadline:
            self._feed(conv, f"timer:{conv.timer}")

    def next_deadline(self) -> float | None:
        """When `handle_timers` must next be called, or None."""
        conv = self.conversation
        return None if conv is None else conv.deadline

    def broadcast_goal(self, goal: Point, kind: str, now: float) -> GoalReference | None:
        """Broadcast where the goal is (GR-1); returns the reference, or None when this
        agent holds no grounding to refer by."""
        self._advance(now)
        ref = choose_reference(self.store, goal, kind)
        if ref is not None:
            self._emit(self._message(Goal, "*", self._new_conv_id(), None, ref=ref))
        return ref

    def take_output(self) -> CoreOutput:
        """Everything produced since the previous call."""
        out, self._out = self._out, CoreOutput()
        return out

    # ---- routing ---------------------------------------------------------------------
    def _invited(self, message: Message) -> None:
        protocol, decline = _INVITATIONS[type(message)]
        held = self.conversation
        if held is not None:
            if held.awaiting_first_answer and held.peer == message.sender:
                if message.sender > self.agent_id:  # AG-4: the smaller id goes ahead
                    self.record(
                        Discarded("crossing invitation, ours goes ahead", message.describe())
                    )
                    return
                self._end(held, yielded=True)
            else:  # AG-3
                self._emit(self._message(decline, message.sender, message.conv, message.msg_id))
                return
        conv = PROTOCOLS[protocol](self, _RESPONDER[protocol], message.sender, message.conv)
        conv.last_received_id = message.msg_id
        self._feed(conv, f"msg:{message.TYPE}", message)
        if conv.state != "IDLE":
            self.conversation = conv

    def _route(self, message: Message) -> bool:
        """Feed a message to the held conversation (AG-7); False if it was ignored."""
        conv = self.conversation
        if (
            conv is None
            or message.sender != conv.peer
            or message.conv != conv.conv_id
            or message.in_reply_to != conv.last_sent_id
        ):
            self.record(Discarded("stray", message.describe()))  # AG-7
            return False
        previous = conv.last_received_id
        conv.last_received_id = message.msg_id
        try:
            self._feed(conv, f"msg:{message.TYPE}", message)
        except RemoteProtocolError as exc:
            conv.last_received_id = previous
            self.record(Violation(exc))  # AG-10: ignored
            return False
        return True

    def _open(self, protocol: str, peer: int, now: float) -> None:
        self._advance(now)
        conv = PROTOCOLS[protocol](self, PROTOCOLS[protocol].INITIATOR, peer, self._new_conv_id())
        self._feed(conv, _OPENING_DECISION[protocol])  # its guard applies AG-2
        self.conversation = conv

    def _feed(self, conv: Conversation, input: str, message: Message | None = None) -> Transition:
        t = conv.handle(input, message)
        self.record(TransitionTaken(conv.PROTOCOL, conv.role, conv.peer, t))
        if conv.state == "IDLE":
            self._end(conv)
        return t

    def _end(self, conv: Conversation, yielded: bool = False) -> None:
        if self.conversation is conv:
            self.conversation = None
        engaged = conv.ended == "engaged" and not yielded
        if engaged:
            self.cooldown_until = self._now + self.params.cooldown  # AG-5
        last = conv.history[-1].id if conv.history else "-"
        self.record(
            ConversationEnded(
                conv.PROTOCOL,
                conv.role,
                conv.peer,
                conv.conv_id,
                "yielded" if yielded else last,
                engaged,
            )
        )

    def _hear_goal(self, message: Goal) -> None:
        heard = GoalHeard(message.sender, message.ref, decode_reference(self.store, message.ref))
        if heard.point is not None:  # one not understood changes nothing (GR-5)
            self.understood = heard
        self.record(heard)

    def forget_goal(self) -> None:
        """A new task begins (PORT-12): what the goal references said is forgotten."""
        self.understood = None

    # ---- message numbering (MSG-4, MSG-5) ----------------------------------------
    def _advance(self, now: float) -> None:
        if now < self._now:
            raise ValueError(f"time went backwards: {now} after {self._now} (PORT-3)")
        self._now = float(now)
        if self._epoch is None:
            self._epoch = int(now * 1000)
            self._next_msg_id = self._epoch * 1000

    def _new_conv_id(self) -> str:
        self._next_conv += 1
        return f"{self.agent_id}.{self._epoch}.{self._next_conv}"

    def _message(
        self,
        message_type: type[Message],
        receiver: int | Literal["*"],
        conv: str,
        in_reply_to: int | None,
        **body: Any,
    ) -> Message:
        msg_id = self._next_msg_id
        self._next_msg_id += 1
        return message_type(
            sender=self.agent_id,
            receiver=receiver,
            conv=conv,
            msg_id=msg_id,
            in_reply_to=in_reply_to,
            **body,
        )

    def _emit(self, message: Message) -> None:
        self._out.messages.append(message)
        self.record(Sent(message))

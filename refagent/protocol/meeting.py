"""Label-at-meeting (LM-*): two agents that meet name the point halfway between them.

The table below mirrors spec/machines/label_at_meeting.yaml transition for
transition (a test holds them equal).
"""

from __future__ import annotations

from typing import ClassVar

from .conversation import Conversation, CoreServices
from .events import Grounded
from .machine import Machine, Transition
from .messages import (
    LabelMeetingAccept,
    LabelMeetingDecline,
    LabelMeetingLocName,
    LabelMeetingStart,
    Message,
)

__all__ = ["MEETING", "Meeting"]

_T = Transition
_RESUME_ENGAGED = ("motion:resume", "end:engaged")
_ACCEPT = ("send:LABEL_MEETING_ACCEPT", "kb:ground_meeting_place", *_RESUME_ENGAGED)
_GROUND = ("kb:ground_meeting_place", *_RESUME_ENGAGED)
_COUNTER = ("send:LABEL_MEETING_LOC_NAME",)


def _negotiating(role: str, prefix: str, first: int) -> list[Transition]:
    """The NEGOTIATING rows, the same for both roles (LM-6..LM-8, AG-12)."""
    n = [f"LM.{prefix}{i:02d}" for i in range(first, first + 5)]
    return [
        _T(
            n[0],
            role,
            "NEGOTIATING",
            "msg:LABEL_MEETING_ACCEPT",
            "label_is_proposal",
            "IDLE",
            "LM-6",
            _GROUND,
        ),
        _T(
            n[1],
            role,
            "NEGOTIATING",
            "msg:LABEL_MEETING_LOC_NAME",
            "label_free",
            "IDLE",
            "LM-6",
            _ACCEPT,
        ),
        _T(
            n[2],
            role,
            "NEGOTIATING",
            "msg:LABEL_MEETING_LOC_NAME",
            "label_taken",
            "NEGOTIATING",
            "LM-7",
            _COUNTER,
        ),
        _T(n[3], role, "NEGOTIATING", "timer:meeting", None, "IDLE", "LM-8", _RESUME_ENGAGED),
        _T(n[4], role, "NEGOTIATING", "decision:abort", None, "IDLE", "AG-12", _RESUME_ENGAGED),
    ]


MEETING = Machine(
    "label_at_meeting",
    {"meeting": "meeting_timeout"},
    [
        _T(
            "LM.I01",
            "initiator",
            "IDLE",
            "decision:invite",
            "may_initiate",
            "INVITING",
            "LM-2",
            ("motion:stop", "send:LABEL_MEETING_START", "timer:meeting"),
        ),
        _T(
            "LM.I02",
            "initiator",
            "INVITING",
            "msg:LABEL_MEETING_DECLINE",
            None,
            "IDLE",
            "LM-4",
            ("backoff:label_at_meeting", "motion:resume", "end:unengaged"),
        ),
        _T(
            "LM.I03",
            "initiator",
            "INVITING",
            "msg:LABEL_MEETING_LOC_NAME",
            "label_free",
            "IDLE",
            "LM-6",
            _ACCEPT,
        ),
        _T(
            "LM.I04",
            "initiator",
            "INVITING",
            "msg:LABEL_MEETING_LOC_NAME",
            "label_taken",
            "NEGOTIATING",
            "LM-7",
            _COUNTER,
        ),
        _T(
            "LM.I05",
            "initiator",
            "INVITING",
            "timer:meeting",
            None,
            "IDLE",
            "LM-8",
            ("motion:resume", "end:unengaged"),
        ),
        _T(
            "LM.I06",
            "initiator",
            "INVITING",
            "decision:abort",
            None,
            "IDLE",
            "AG-12",
            ("motion:resume", "end:unengaged"),
        ),
        *_negotiating("initiator", "I", 7),
        _T(
            "LM.R01",
            "responder",
            "IDLE",
            "msg:LABEL_MEETING_START",
            "available",
            "NEGOTIATING",
            "LM-3",
            ("motion:stop", "send:LABEL_MEETING_LOC_NAME", "timer:meeting"),
        ),
        _T(
            "LM.R02",
            "responder",
            "IDLE",
            "msg:LABEL_MEETING_START",
            "unavailable",
            "IDLE",
            "LM-4",
            ("send:LABEL_MEETING_DECLINE",),
        ),
        *_negotiating("responder", "R", 3),
    ],
)


class Meeting(Conversation):
    """One label-at-meeting conversation, in the initiator or the responder role."""

    MACHINE: ClassVar[Machine] = MEETING
    PROTOCOL: ClassVar[str] = "label_at_meeting"
    INITIATOR: ClassVar[str] = "initiator"
    OPENING_STATE: ClassVar[str] = "INVITING"

    def __init__(self, core: CoreServices, role: str, peer: int, conv_id: str) -> None:
        super().__init__(core, role, peer, conv_id)
        self.proposed: list[int] = []  # every label this agent proposed here (LM-5)
        self.agreed: int | None = None
        self.place_at_proposal: tuple[float, float] | None = None

    def handle(self, input: str, message: Message | None = None) -> Transition:
        if (
            isinstance(message, LabelMeetingLocName)
            and self._taken(message.label)
            and not self.core.store.has_fresh_label(self.proposed)
        ):
            # LM-7 asks for a counter-proposal, and no label is left to propose (KB-3):
            # the agent gives the meeting up instead (AG-12)
            return super().handle("decision:abort")
        return super().handle(input, message)

    def _taken(self, label: int) -> bool:
        """Whether this agent holds `label` or proposed it in this meeting (LM-6, LM-7)."""
        return label in self.core.store or label in self.proposed

    def _incoming_label(self) -> int:
        assert isinstance(self.message, LabelMeetingLocName | LabelMeetingAccept)
        return self.message.label

    # ---- guards ----------------------------------------------------------------
    def guard_available(self) -> bool:
        # an agent with no fresh label left could not propose one (LM.R01): KB-3
        return super().guard_available() and self.core.store.has_fresh_label()

    def guard_unavailable(self) -> bool:
        return not self.guard_available()

    def guard_label_free(self) -> bool:
        return not self._taken(self._incoming_label())

    def guard_label_taken(self) -> bool:
        return not self.guard_label_free()

    def guard_label_is_proposal(self) -> bool:
        return bool(self.proposed) and self._incoming_label() == self.proposed[-1]

    # ---- outputs ---------------------------------------------------------------
    def out_send_LABEL_MEETING_START(self) -> None:
        self.send(LabelMeetingStart)

    def out_send_LABEL_MEETING_DECLINE(self) -> None:
        self.send(LabelMeetingDecline)

    def out_send_LABEL_MEETING_LOC_NAME(self) -> None:
        label = self.core.store.fresh_label(self.core.rng, reserved=self.proposed)
        self.proposed.append(label)
        self.place_at_proposal = self._midpoint()  # both stand still now (LM-6)
        self.send(LabelMeetingLocName, label=label)

    def out_send_LABEL_MEETING_ACCEPT(self) -> None:
        self.agreed = self._incoming_label()
        self.send(LabelMeetingAccept, label=self.agreed)

    def out_kb_ground_meeting_place(self) -> None:
        label = self._incoming_label()
        self.agreed = label
        accepted_ours = isinstance(self.message, LabelMeetingAccept)
        place = self.place_at_proposal if accepted_ours else self._midpoint()
        if place is None:
            # LM-6 needs a perception of the peer; one was had to start the meeting,
            # so this only happens when a host never reported the peer at all.
            return
        grounding = self.core.store.insert(label, *place, self.core.params.meeting_refcount)
        self.core.record(Grounded("meeting", self.peer, grounding))

    def _midpoint(self) -> tuple[float, float] | None:
        """The midpoint between this agent and its latest perception of the peer (LM-6)."""
        peer = self.core.peer_position(self.peer)
        if peer is None:
            return None
        own = self.core.position()
        return ((own[0] + peer[0]) / 2.0, (own[1] + peer[1]) / 2.0)
